"""The RadarScenes on-disk format: fields, dtypes, labels and the format error.

The one definition of the format shared by the reader (:mod:`saferad.radarscenes.reader`),
the framing (:mod:`saferad.radarscenes.framing`), the only writer
(:mod:`saferad.radarscenes.writer`) and the simulator's exporter (:mod:`sim.recording`).
See ``research/radarscenes-format.md`` (sections 2 and 6).
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any

import numpy as np

#: Fields of ``radar_data`` the replay needs, with the numpy kinds accepted ("i"/"u" ints,
#: "f" floats, "S"/"O" byte or string ids).
RADAR_FIELDS: dict[str, str] = {
    "timestamp": "iu", "sensor_id": "iu", "rcs": "f", "vr": "f", "vr_compensated": "f",
    "x_seq": "f", "y_seq": "f", "track_id": "SOU", "label_id": "iu",
}
#: Fields of ``odometry`` the replay needs.
ODOMETRY_FIELDS: dict[str, str] = {
    "timestamp": "iu", "x_seq": "f", "y_seq": "f", "yaw_seq": "f", "vx": "f", "yaw_rate": "f",
}
#: A row with NaN (or inf) in any of these is dropped before framing, and counted.
PIPELINE_FIELDS: tuple[str, ...] = ("x_seq", "y_seq", "vr", "vr_compensated", "rcs")
#: The 14 ``radar_data`` fields in the official order, as :func:`write_sequence` writes them.
RADAR_DTYPE = np.dtype([
    ("timestamp", "<i8"), ("sensor_id", "u1"), ("range_sc", "<f4"), ("azimuth_sc", "<f4"),
    ("rcs", "<f4"), ("vr", "<f4"), ("vr_compensated", "<f4"), ("x_cc", "<f4"), ("y_cc", "<f4"),
    ("x_seq", "<f4"), ("y_seq", "<f4"), ("uuid", "S36"), ("track_id", "S36"), ("label_id", "u1"),
])
ODOMETRY_DTYPE = np.dtype([
    ("timestamp", "<i8"), ("x_seq", "<f8"), ("y_seq", "<f8"), ("yaw_seq", "<f8"),
    ("vx", "<f8"), ("yaw_rate", "<f8"),
])
FRAME_MODES: tuple[str, ...] = ("merged", "per-scan")


class Label(IntEnum):
    """RadarScenes' raw ``label_id`` (format notes section 6). Only moving objects are
    annotated; parked cars, standing pedestrians, ghosts and clutter are STATIC."""

    CAR = 0
    LARGE_VEHICLE = 1
    TRUCK = 2
    BUS = 3
    TRAIN = 4
    BICYCLE = 5
    MOTORIZED_TWO_WHEELER = 6
    PEDESTRIAN = 7
    PEDESTRIAN_GROUP = 8
    ANIMAL = 9
    OTHER = 10
    STATIC = 11


#: The official ``ClassificationLabel`` groups of the raw ids (``other`` is dropped there).
LABEL_GROUPS: dict[str, tuple[Label, ...]] = {
    "car": (Label.CAR,),
    "large_vehicle": (Label.LARGE_VEHICLE, Label.TRUCK, Label.BUS, Label.TRAIN),
    "two_wheeler": (Label.BICYCLE, Label.MOTORIZED_TWO_WHEELER),
    "pedestrian": (Label.PEDESTRIAN,),
    "pedestrian_group": (Label.PEDESTRIAN_GROUP,),
    "other": (Label.ANIMAL, Label.OTHER),
    "static": (Label.STATIC,),
}
#: Vulnerable road users, in the order the reachability ground truth prefers them.
VRU_LABELS: tuple[Label, ...] = (Label.PEDESTRIAN, Label.PEDESTRIAN_GROUP, Label.BICYCLE)


class RadarScenesFormatError(ValueError):
    """Malformed RadarScenes data; the message names sequence, file and field."""

    def __init__(self, sequence: str, file: str, field: str, problem: str) -> None:
        super().__init__(f"{sequence}: {file}: {field}: {problem}")
        self.sequence, self.file, self.field, self.problem = sequence, file, field, problem

    def __reduce__(self) -> tuple[Any, tuple[str, str, str, str]]:
        # picklable, so a worker process can hand the error back to the parent
        return (type(self), (self.sequence, self.file, self.field, self.problem))

