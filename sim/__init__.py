"""The simulated world: a parking lot with parked cars, pedestrians and cyclists (on
highway-env's road, vehicle and graphics machinery), a calibrated synthetic radar producing
RadarScenes-style scans and ``saferad.PointCloud``s, the ``saferad/ParkingVRU-v0``
gymnasium environment, recordings exported in the RadarScenes layout, and rendering.

Importing ``sim`` registers ``saferad/ParkingVRU-v0`` with gymnasium.
"""

from __future__ import annotations

import gymnasium

from sim.actors import (
    CHILD,
    CYCLIST,
    GROUP,
    PARKED_CAR,
    PEDESTRIAN,
    PILLAR,
    VRU,
    WALL,
    ActorSet,
    ActorStates,
    SpeedProfile,
    TargetClass,
)
from sim.env import EnvConfig, ParkingVRUEnv  # noqa: E402  (after the world it wraps)
from sim.radar import (
    RADARSCENES_MOUNTINGS,
    REAR_MOUNTINGS,
    Mounting,
    RadarParams,
    detection_probability,
)
from sim.scan import RadarScan, merge_cycle
from sim.scenario import EgoSpec, LotLayout, Scenario, StaticObject, lively_lot
from sim.truth import Conflicts, GroundTruth
from sim.world import Contact, EgoState, StepResult, World

ENV_ID = "saferad/ParkingVRU-v0"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="sim.env:ParkingVRUEnv")

__all__ = [
    "CHILD", "CYCLIST", "ENV_ID", "GROUP", "PARKED_CAR", "PEDESTRIAN", "PILLAR",
    "RADARSCENES_MOUNTINGS", "REAR_MOUNTINGS", "VRU", "WALL", "ActorSet", "ActorStates",
    "Conflicts", "Contact", "EgoSpec", "EgoState", "EnvConfig", "GroundTruth", "LotLayout",
    "Mounting", "ParkingVRUEnv", "RadarParams", "RadarScan", "Scenario", "SpeedProfile",
    "StaticObject", "StepResult", "TargetClass", "World", "detection_probability", "lively_lot",
    "merge_cycle",
]
