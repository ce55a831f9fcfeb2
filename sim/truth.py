"""Ground truth: actor states now and which VRUs are in conflict with an ego plan (set B).

A VRU is *in conflict* with a plan when its true footprint at some plan time overlaps the
ego's planned footprint at the same time, inflated by a margin (0.3 m, issue #3). Plan
times are the current pose (k = 0) and the plan's states k = 1..N at ``t + k dt``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from saferad import Path, PointCloud
from sim.geometry import boxes_overlap

if TYPE_CHECKING:
    from sim.scan import RadarScan
    from sim.world import World


@dataclass
class GroundTruth:
    """The world at time ``t`` (s). Ego: rear-axle pose (world), speed, yaw rate, footprint
    corners (4, 2). VRUs (arrays of shape (A,)): centre ``x, y``, ``heading``, velocity
    ``vx, vy`` (world), ``footprints`` (A, 4, 2), ``track_ids``, RadarScenes ``labels``, and
    ``distance`` from the ego footprint (m, 0 on contact). ``static_footprints`` (M, 4, 2):
    parked cars, walls, pillars."""

    t: float
    ego_pose: tuple[float, float, float]
    ego_speed: float
    ego_yaw_rate: float
    ego_footprint: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    footprints: np.ndarray
    track_ids: tuple[str, ...]
    labels: np.ndarray
    distance: np.ndarray
    static_footprints: np.ndarray

    @property
    def min_distance(self) -> float:
        """Smallest ego-VRU footprint distance (m); inf with no VRUs."""
        return float(self.distance.min()) if self.distance.size else float("inf")


@dataclass
class Conflicts:
    """Per VRU (shape (A,)): ``in_conflict`` and ``first_time`` (s, the first plan time of
    overlap; NaN when none). ``track_ids`` of all VRUs."""

    in_conflict: np.ndarray
    first_time: np.ndarray
    track_ids: tuple[str, ...]

    @property
    def actors(self) -> np.ndarray:
        """Indices of the VRUs in conflict."""
        return np.flatnonzero(self.in_conflict)

    @property
    def conflict_track_ids(self) -> tuple[str, ...]:
        return tuple(self.track_ids[i] for i in self.actors)

    def detection_mask(self, scan: RadarScan) -> np.ndarray:
        """Per detection of a :class:`~sim.scan.RadarScan`: from a VRU in conflict (set B)."""
        a = scan.actor
        if not self.in_conflict.size:
            return np.zeros(a.shape[0], dtype=bool)
        return (a >= 0) & self.in_conflict[np.maximum(a, 0)]

    def cloud_mask(self, cloud: PointCloud) -> np.ndarray:
        """Per point of a ``saferad.PointCloud`` with ``track_id``: from a VRU in conflict."""
        if cloud.track_id is None:
            raise ValueError("cloud_mask needs a PointCloud with track_id")
        ids = np.array([t.encode() for t in self.conflict_track_ids], dtype="S36")
        tid = np.asarray(cloud.track_id)
        if tid.dtype.kind == "U":
            tid = np.char.encode(tid)
        return np.isin(tid, ids) & (tid != b"")


def conflicts_for_path(world: World, path: Path, t: float, pose: tuple[float, float, float],
                       margin: float) -> Conflicts:
    """See :meth:`World.conflicts`."""
    if not isinstance(path, Path):
        raise ValueError(f"path must be a saferad.Path, got {type(path).__name__}")
    if not margin >= 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    px, py, pyaw = (float(v) for v in pose)
    c, s = np.cos(pyaw), np.sin(pyaw)
    xv = np.concatenate(([0.0], path.x))
    yv = np.concatenate(([0.0], path.y))
    yaw = np.concatenate(([0.0], path.yaw)) + pyaw
    xw, yw = px + c * xv - s * yv, py + s * xv + c * yv
    times = t + path.dt * np.arange(len(path) + 1)
    a = len(world.actors)
    if a == 0:
        return Conflicts(np.zeros(0, bool), np.zeros(0), ())
    ebox = world._ego_box(xw[:, None], yw[:, None], yaw[:, None], margin)
    st = world.actors.states(times)
    hit = boxes_overlap(ebox, (st.x, st.y, st.heading, world.actors.length / 2,
                               world.actors.width / 2))  # (N+1, A)
    any_hit = hit.any(axis=0)
    first = np.where(any_hit, times[np.argmax(hit, axis=0)], np.nan)
    return Conflicts(any_hit, first, world.track_ids)
