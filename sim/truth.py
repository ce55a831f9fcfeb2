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
from saferad.frames import vehicle_to_world
from saferad.vehicle import VehicleGeometry
from sim.geometry import box_corners, box_distance, boxes_overlap

if TYPE_CHECKING:
    from sim.actors import ActorSet
    from sim.scan import RadarScan


@dataclass
class GroundTruth:
    """The world at time ``t`` (s). Ego: rear-axle pose (world), speed, yaw rate, footprint
    corners (4, 2). VRUs (arrays of shape (A,)): centre ``x, y``, ``heading``, velocity
    ``vx, vy`` (world), ``footprints`` (A, 4, 2), ``track_ids``, RadarScenes ``labels``, and
    ``distance`` from the ego footprint (m, 0 on contact), half sizes ``half_length,
    half_width`` (m). ``static_footprints`` (M, 4, 2): parked cars, walls, pillars."""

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
    half_length: np.ndarray
    half_width: np.ndarray

    @property
    def vru_boxes(self) -> tuple[np.ndarray, ...]:
        """The VRUs' boxes ``(cx, cy, heading, half_length, half_width)`` (world)."""
        return (self.x, self.y, self.heading, self.half_length, self.half_width)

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


def ground_truth(t: float, ego, geometry: VehicleGeometry, actors: ActorSet,
                 track_ids: tuple[str, ...], labels: np.ndarray,
                 static_footprints: np.ndarray) -> GroundTruth:
    """The :class:`GroundTruth` at time ``t`` for an ego state ``ego`` (rear-axle ``pose``,
    ``v``, ``yaw_rate``) of footprint ``geometry`` among ``actors`` (the VRUs)."""
    st = actors.states(t)
    la, wa = actors.length / 2, actors.width / 2
    corners = box_corners(st.x, st.y, st.heading, la, wa)
    ebox = geometry.box(ego.x, ego.y, ego.yaw)
    dist = box_distance(ebox, (st.x, st.y, st.heading, la, wa)) if len(actors) else \
        np.empty(0)
    return GroundTruth(
        t=t, ego_pose=ego.pose, ego_speed=ego.v, ego_yaw_rate=ego.yaw_rate,
        ego_footprint=box_corners(*ebox), x=st.x, y=st.y, heading=st.heading, vx=st.vx,
        vy=st.vy, footprints=corners, track_ids=track_ids, labels=labels, distance=dist,
        static_footprints=static_footprints, half_length=la, half_width=wa)


def conflicts_for_path(actors: ActorSet, track_ids: tuple[str, ...], geometry: VehicleGeometry,
                       path: Path, t: float, pose: tuple[float, float, float],
                       margin: float) -> Conflicts:
    """VRUs of ``actors`` whose true footprint overlaps the footprint ``geometry`` of the ego
    driving ``path`` (vehicle frame of ``pose`` at ``t``), inflated by ``margin`` m, at a
    common plan time (see :meth:`sim.world.World.conflicts`)."""
    if not isinstance(path, Path):
        raise TypeError(f"path must be a saferad.Path, got {type(path).__name__}")
    if not margin >= 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    pose = tuple(float(v) for v in pose)
    xv = np.concatenate(([0.0], path.x))
    yv = np.concatenate(([0.0], path.y))
    yaw = np.concatenate(([0.0], path.yaw)) + pose[2]
    xw, yw = vehicle_to_world(xv, yv, pose)
    times = t + path.dt * np.arange(len(path) + 1)
    if len(actors) == 0:
        return Conflicts(np.zeros(0, bool), np.zeros(0), ())
    ebox = geometry.box(xw[:, None], yw[:, None], yaw[:, None], margin)
    st = actors.states(times)
    hit = boxes_overlap(ebox, (st.x, st.y, st.heading, actors.length / 2,
                               actors.width / 2))  # (N+1, A)
    any_hit = hit.any(axis=0)
    first = np.where(any_hit, times[np.argmax(hit, axis=0)], np.nan)
    return Conflicts(any_hit, first, track_ids)
