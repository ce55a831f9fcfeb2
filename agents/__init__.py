"""The ego's planners: a path follower publishing the 15-state plan, a planner that brakes on
clusters in its drive tube, and oracle / blind baselines. (Not yet built.)
"""
