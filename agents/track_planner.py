"""The tracking AEB planner: tracker + static occupancy grid + TTC staging on the nominal plan.

Each cycle :class:`TrackPlanner` (1) tracks the perception's clusters in the world frame
(:mod:`agents.tracker`) -- or takes perfect tracks from a ground-truth stack --, (2) adds the
cycle's static points to its occupancy grid (:mod:`agents.grid`, unless ``static`` is off),
(3) sweeps the ego's footprint along the follower's *nominal* plan and finds the first
conflict with an eligible track -- confirmed, old enough and moving by Doppler
(:func:`agents.aeb.eligible_tracks`; a Doppler-static object is the grid's) -- or an
occupied cell (:mod:`agents.aeb`), (4) stages,
holds and releases braking by that TTC, and records every brake event with its trigger.
While braking, it publishes the follower's braking plan and commands the stage's
deceleration, ramped at the staging's jerk; the world adds the actuation dead time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from agents.aeb import (
    FULL,
    NONE,
    PARTIAL,
    STAGES,
    WARNING,
    AebParams,
    BrakeEvent,
    Decision,
    cell_ttc,
    decide,
    eligible_tracks,
    sample_times,
    sweep_kernel,
)
from agents.follower import Command, EgoLike, PathFollower
from agents.grid import GridParams, OccupancyGrid
from agents.tracker import Tracker, TrackerParams, Tracks
from saferad import ClusterSummaries, Path
from saferad.validation import positive_float

_NO_COV = np.empty((0, 4, 4))


@dataclass(frozen=True)
class TrackPlannerParams:
    """Parameters of :class:`TrackPlanner`: its tracker, grid and decision, and ``static``
    (False: no grid, the dynamic path alone)."""

    tracker: TrackerParams = field(default_factory=TrackerParams)
    grid: GridParams = field(default_factory=GridParams)
    aeb: AebParams = field(default_factory=AebParams)
    static: bool = True

    def __post_init__(self) -> None:
        for name, kind in (("tracker", TrackerParams), ("grid", GridParams),
                           ("aeb", AebParams)):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"{name} must be {kind.__name__}")
        if not isinstance(self.static, bool):
            raise TypeError(f"static must be a bool, got {self.static!r}")


@dataclass
class TrackPlannerState:
    """What the planner remembers between cycles besides its tracker and grid."""

    decision: Decision = field(default_factory=Decision)
    decel: float = 0.0  # commanded deceleration, m/s^2
    cycle: int = 0
    events: int = 0  # brake events started
    warnings: int = 0  # warnings issued (stage none -> warning)
    published_nominal: bool = True
    tracks: Tracks = field(default_factory=Tracks.empty)


class TrackPlanner:
    """Wraps a :class:`PathFollower`; brakes for predicted conflicts (module doc)."""

    def __init__(self, follower: PathFollower, params: TrackPlannerParams | None = None
                 ) -> None:
        self.follower = follower
        self.params = params or TrackPlannerParams()
        if not isinstance(self.params, TrackPlannerParams):
            raise TypeError("params must be TrackPlannerParams")
        self.tracker = Tracker(self.params.tracker)
        a, g = self.params.aeb, self.params.aeb.geometry
        # the footprint's numbers for the sweep (sweep_kernel): box centre offset, half
        # length and width with the track margin, front, rear and half width
        self._footprint = (g.centre_offset, g.length / 2 + a.track_margin,
                           g.width / 2 + a.track_margin, g.d_front, g.d_rear, g.width / 2)
        self.grid = OccupancyGrid(self.params.grid)
        self.reset()

    def reset(self) -> None:
        self.tracker.reset()
        self.grid.reset()
        self.state = TrackPlannerState()
        self.triggers: list[BrakeEvent] = []  # what started each brake event

    @property
    def braking(self) -> bool:
        return self.state.decision.braking

    @property
    def events(self) -> int:
        """Brake events started since the last reset."""
        return self.state.events

    def _target(self) -> float:
        a = self.params.aeb
        return a.a_full if self.state.decision.stage >= FULL else a.a_partial

    def plan(self, ego: EgoLike) -> Path:
        """The plan to publish: the follower's, braking at the stage's deceleration (ramped
        at the staging's jerk) while the planner brakes."""
        st = self.state
        st.published_nominal = not self.braking
        if st.published_nominal:
            return self.follower.plan(ego)
        return self.follower.plan(ego, decel=self._target(), decel_now=st.decel,
                                  jerk=self.params.aeb.jerk)

    def act(self, ego: EgoLike, clusters: ClusterSummaries, plan: Path, dt: float, *,
            static_points: tuple[np.ndarray, ...] | None = None,
            tracks: Tracks | None = None) -> Command:
        """The command for the next ``dt`` s.

        ``clusters`` (vehicle frame) feed the tracker unless ``tracks`` (world frame, e.g.
        perfect tracks from ground truth) are given; ``static_points`` (x, y in the vehicle
        frame, m, and optionally their RCS, dBsm) are the cycle's static points for the
        grid; ``plan`` is the plan published this cycle.
        """
        p, st = self.params, self.state
        a = p.aeb
        dt = positive_float("dt", dt)
        pose = (ego.x, ego.y, ego.yaw)
        nominal = plan if st.published_nominal else self.follower.plan(ego)
        if tracks is None:
            tracks = self.tracker.step(dt, clusters, pose)
            # the covariances for the lateral gate (AebParams.lateral_gate)
            cov = self.tracker.covariance(copy=False) if a.lateral_gate > 0 else _NO_COV
        else:  # ground-truth tracks: every velocity is known
            cov = _NO_COV
        st.tracks = tracks
        eligible = eligible_tracks(tracks, a)  # those the dynamic path brakes for
        c, s = math.cos(ego.yaw), math.sin(ego.yaw)
        g = a.geometry
        if p.static and static_points is not None:
            sx, sy = static_points[0], static_points[1]
            rcs = static_points[2] if len(static_points) > 2 else None
            # into the world, without those next to an eligible moving track
            wx, wy, far = _static_world_kernel(
                sx, sy, ego.x, ego.y, c, s, tracks.x, tracks.y, tracks.vx, tracks.vy,
                eligible, a.moving_speed, a.track_exclusion ** 2)
            self.grid.update(wx, wy, (ego.x, ego.y), None if rcs is None else rcs[far],
                             (ego.x, ego.y, ego.yaw, -g.d_rear, g.d_front, -g.width / 2,
                              g.width / 2))
        # the swept footprint and, per track (inf: not eligible, eligible_tracks), the TTC
        # of its prediction (footprint_samples, eligible_ttc_kernel): one compiled call
        t, tk = sample_times(len(nominal), nominal.dt, a.sample_dt)
        box, _, index, best = sweep_kernel(
            t, tk, nominal.states, ego.x, ego.y, ego.yaw, c, s, *self._footprint, tracks.x,
            tracks.y, tracks.off_x, tracks.off_y, tracks.vx, tracks.vy, tracks.heading,
            tracks.half_length, tracks.half_width, eligible, cov, a.lateral_gate)
        source = "track" if index >= 0 else ""
        cells = None
        if p.static:
            cells = self._cells(box, tracks, eligible)
            if cells[0].size:
                t_cell = cell_ttc(nominal, pose, cells[0], cells[1], a)
                if t_cell.min() < best:
                    index = int(np.argmin(t_cell))
                    best, source = float(t_cell[index]), "grid"
        stage_before = st.decision.stage
        started = decide(st.decision, best, ego.v, dt, a)
        if st.decision.stage == WARNING and stage_before == NONE:
            st.warnings += 1
        if started:
            st.events += 1
            self.triggers.append(self._event(source, index, tracks, cells, best))
        st.cycle += 1
        arc = self.follower.route.project(ego.x, ego.y)
        steer = self.follower.steer(ego.x, ego.y, ego.yaw, ego.v, arc=arc)
        if not self.braking:
            st.decel = 0.0
            return Command(self.follower.nominal_accel(ego.x, ego.y, ego.v, arc=arc), steer)
        target = self._target()
        step = a.jerk * dt
        st.decel = min(max(target, st.decel - step), st.decel + step)
        if ego.v == 0.0:  # stopped: the brakes hold
            return Command(0.0, steer)
        return Command(-math.copysign(st.decel, ego.v), steer)

    def _cells(self, box: tuple[float, float, float, float], tracks: Tracks,
               eligible: np.ndarray):
        """Occupied cells that can lie in the drive tube -- within the bounding box ``box``
        (x0, x1, y0, y1) of the swept footprint's corners, widened by the tube margin and
        two cells --, without those next to ``eligible`` moving tracks."""
        a = self.params.aeb
        x0, x1, y0, y1 = box
        pad = a.grid_margin + 2 * self.params.grid.cell
        cx, cy, ij = self.grid.occupied_cells(x0 - pad, x1 + pad, y0 - pad, y1 + pad)
        if cx.size:
            keep = ~_near_kernel(cx, cy, tracks.x, tracks.y, tracks.vx, tracks.vy, eligible,
                                 a.moving_speed, a.track_exclusion ** 2)
            cx, cy, ij = cx[keep], cy[keep], ij[keep]
        return cx, cy, ij

    def _event(self, source: str, index: int, tracks: Tracks, cells, ttc: float
               ) -> BrakeEvent:
        stage = STAGES[self.state.decision.stage]
        cycle = self.state.cycle
        if source == "track":
            return BrakeEvent(cycle, "track", int(tracks.ids[index]), None,
                              float(tracks.x[index]), float(tracks.y[index]),
                              float(tracks.vx[index]), float(tracks.vy[index]), ttc, stage)
        cx, cy, ij = cells
        return BrakeEvent(cycle, "grid", -1, (int(ij[index, 0]), int(ij[index, 1])),
                          float(cx[index]), float(cy[index]), 0.0, 0.0, ttc, stage)


@numba.njit(cache=True, nogil=True)
def _near_kernel(x, y, tx, ty, tvx, tvy, eligible, moving_speed, radius2):
    """Per point, whether a track that is ``eligible`` (:func:`agents.aeb.eligible_tracks`)
    and moving (``hypot(tvx, tvy) >= moving_speed``) lies within ``sqrt(radius2)`` of it:
    a walker's returns look static to the cascade when it moves across the line of
    sight."""
    out = np.zeros(x.shape[0], np.bool_)
    for j in range(tx.shape[0]):
        if not eligible[j] or not math.hypot(tvx[j], tvy[j]) >= moving_speed:
            continue
        for i in range(x.shape[0]):
            if not out[i]:
                dx, dy = x[i] - tx[j], y[i] - ty[j]
                out[i] = dx * dx + dy * dy <= radius2
    return out


@numba.njit(cache=True, nogil=True)
def _static_world_kernel(sx, sy, ex, ey, c, s, tx, ty, tvx, tvy, eligible, moving_speed,
                         radius2):
    """Static points from the vehicle frame of ``(ex, ey)``, heading ``(c, s)``, into the
    world, without those :func:`_near_kernel` finds: their world ``x, y`` and which of the
    input points they are (mask)."""
    n = sx.shape[0]
    wx, wy = np.empty(n), np.empty(n)
    for i in range(n):
        wx[i] = ex + c * sx[i] - s * sy[i]
        wy[i] = ey + s * sx[i] + c * sy[i]
    far = ~_near_kernel(wx, wy, tx, ty, tvx, tvy, eligible, moving_speed, radius2)
    return wx[far], wy[far], far


__all__ = ["BrakeEvent", "PARTIAL", "TrackPlanner", "TrackPlannerParams", "TrackPlannerState"]
