"""The ego's planners: a pure-pursuit route follower that publishes the 15-state plan, a
planner that brakes for clusters in its drive tube, and the never-braking baseline.

Agents see the world only through ``saferad`` types (``Path``, ``ClusterSummaries``) and an
ego state with ``x, y, yaw, v``; they import nothing from ``sim`` or ``scenarios``.
"""

from agents.brake import BlindPlanner, BrakeParams, ClusterBrakePlanner, obstacle_distance
from agents.follower import Command, EgoLike, FollowerParams, PathFollower
from agents.planner import Planner
from agents.route import Route

__all__ = [
    "BlindPlanner",
    "BrakeParams",
    "ClusterBrakePlanner",
    "Command",
    "EgoLike",
    "FollowerParams",
    "PathFollower",
    "Planner",
    "Route",
    "obstacle_distance",
]
