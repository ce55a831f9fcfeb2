"""The simulated world: a parking lot with parked cars, pedestrians and cyclists (on
highway-env's road, vehicle and graphics machinery), a calibrated synthetic radar producing
RadarScenes-style scans and ``saferad.PointCloud``s, the ``saferad/ParkingVRU-v0``
gymnasium environment, recordings exported in the RadarScenes layout, and rendering.

Importing ``sim`` registers ``saferad/ParkingVRU-v0`` with gymnasium.
"""

from __future__ import annotations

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
from sim.radar import (
                        RADARSCENES_MOUNTINGS,
                        REAR_MOUNTINGS,
                        Mounting,
                        RadarParams,
                        detection_probability,
)
from sim.scan import RadarScan
from sim.scenario import EgoSpec, LotLayout, Scenario, lively_lot
from sim.truth import Conflicts, GroundTruth
from sim.world import Contact, EgoState, StepResult, World

__all__ = [
    "CHILD", "CYCLIST", "GROUP", "PARKED_CAR", "PEDESTRIAN", "PILLAR", "RADARSCENES_MOUNTINGS",
    "REAR_MOUNTINGS", "WALL", "ActorSet", "ActorStates", "Conflicts", "Contact", "EgoSpec",
    "EgoState", "GroundTruth", "LotLayout", "Mounting", "RadarParams", "RadarScan", "Scenario",
    "SpeedProfile", "StepResult", "TargetClass", "VRU", "World", "detection_probability",
    "lively_lot",
]
