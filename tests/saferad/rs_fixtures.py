"""Build small RadarScenes-format sequences by hand, in a tmp folder.

A scan is described in its own car frame (the test's hand derivations live there); the
builder turns points into ``x_seq, y_seq`` with the scan's odometry pose and writes
``radar_data.h5`` + ``scenes.json`` through :func:`saferad.radarscenes.write_sequence`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from saferad.radarscenes import ODOMETRY_DTYPE, RADAR_DTYPE, write_sequence

STATIC = 11
PEDESTRIAN = 7


@dataclass
class Pt:
    """One detection in the car frame of its scan."""

    x: float
    y: float
    vr: float = 0.0
    vr_comp: float = 0.0
    rcs: float = 0.0
    label: int = STATIC
    track: bytes = b""


@dataclass
class Scan:
    """One radar scan: time (µs), sensor, ego pose (sequence frame) and motion, points."""

    t: int
    sensor: int
    points: list[Pt] = field(default_factory=list)
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    vx: float = 0.0
    yaw_rate: float = 0.0


def records(scans: list[Scan]) -> tuple[np.ndarray, np.ndarray, list[tuple]]:
    """The ``radar_data`` and ``odometry`` arrays and the scan table of ``scans``."""
    n = sum(len(s.points) for s in scans)
    radar = np.zeros(n, dtype=RADAR_DTYPE)
    odo = np.zeros(len(scans), dtype=ODOMETRY_DTYPE)
    table = []
    row = 0
    for k, s in enumerate(scans):
        X, Y, yaw = s.pose
        odo[k] = (s.t, X, Y, yaw, s.vx, s.yaw_rate)
        c, sn = math.cos(yaw), math.sin(yaw)
        for j, p in enumerate(s.points):
            radar[row] = (s.t, s.sensor, math.hypot(p.x, p.y), math.atan2(p.y, p.x), p.rcs,
                          p.vr, p.vr_comp, p.x, p.y, X + c * p.x - sn * p.y,
                          Y + sn * p.x + c * p.y, f"{s.t}-{j}".encode(), p.track, p.label)
            row += 1
        table.append((s.t, s.sensor, row - len(s.points), row, k))
    return radar, odo, table


def write(folder: Path, scans: list[Scan]) -> Path:
    """Write ``scans`` as the sequence ``folder`` (its name is the sequence name)."""
    radar, odo, table = records(scans)
    write_sequence(folder, radar, odo, table)
    return folder
