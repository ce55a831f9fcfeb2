"""The ego's planners: a pure-pursuit route follower that publishes the 15-state plan, the
tracking AEB (tracker, static grid, TTC staging on the nominal plan), a planner that brakes
for clusters in its drive tube, and the never-braking baseline.

Agents see the world only through ``saferad`` types (``Path``, ``ClusterSummaries``) and an
ego state with ``x, y, yaw, v``; they import nothing from ``sim`` or ``scenarios``.
"""

from agents.aeb import AebParams, BrakeEvent
from agents.brake import BlindPlanner, BrakeParams, ClusterBrakePlanner, obstacle_distance
from agents.follower import Command, EgoLike, FollowerParams, PathFollower
from agents.grid import GridParams, OccupancyGrid
from agents.planner import Planner
from agents.route import Route
from agents.track_planner import TrackPlanner, TrackPlannerParams
from agents.tracker import Tracker, TrackerParams, Tracks

__all__ = [
    "AebParams",
    "BlindPlanner",
    "BrakeEvent",
    "BrakeParams",
    "ClusterBrakePlanner",
    "Command",
    "EgoLike",
    "FollowerParams",
    "GridParams",
    "OccupancyGrid",
    "PathFollower",
    "Planner",
    "Route",
    "TrackPlanner",
    "TrackPlannerParams",
    "Tracker",
    "TrackerParams",
    "Tracks",
    "obstacle_distance",
]
