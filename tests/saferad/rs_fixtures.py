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

from saferad.radarscenes import ODOMETRY_DTYPE, RADAR_DTYPE, Frames, write_sequence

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


def frames_of(clouds: list[list[Pt]], vx: list[float] | None = None,
              yaw_rate: list[float] | None = None) -> Frames:
    """:class:`Frames` straight from per-frame point lists (car frame), poses at the origin."""
    n = len(clouds)
    pts = [p for c in clouds for p in c]
    tracks = sorted({p.track for p in pts if p.track})
    code = {t: i for i, t in enumerate(tracks)}
    arr = lambda vals, dt=np.float64: np.array(vals, dtype=dt)  # noqa: E731
    return Frames(
        mode="per-scan",
        offsets=np.concatenate(([0], np.cumsum([len(c) for c in clouds]))).astype(np.int64),
        x=arr([p.x for p in pts]), y=arr([p.y for p in pts]), vr=arr([p.vr for p in pts]),
        vr_comp=arr([p.vr_comp for p in pts]), rcs=arr([p.rcs for p in pts]),
        label=arr([p.label for p in pts], np.int64),
        track=arr([code[p.track] if p.track else -1 for p in pts], np.int64),
        row=np.arange(len(pts), dtype=np.int64),
        frame=np.repeat(np.arange(n), [len(c) for c in clouds]).astype(np.int64),
        timestamp=np.arange(n, dtype=np.int64) * 70000, n_scans=np.ones(n, dtype=np.int64),
        pose_x=np.zeros(n), pose_y=np.zeros(n), pose_yaw=np.zeros(n),
        vx=arr(vx if vx is not None else [0.0] * n),
        yaw_rate=arr(yaw_rate if yaw_rate is not None else [0.0] * n))
