"""A planner that brakes for clusters in its drive tube, and the never-braking baseline
(both follow :class:`agents.planner.Planner`).

Each perception cycle :class:`ClusterBrakePlanner` takes the cluster summaries (vehicle
frame). Obstacles are looked for in the tube of the route the ego means to drive — the
follower's nominal plan, not the braking plan it publishes, which stops short of them. A
cluster is an obstacle when any of nine samples of its extent box (corners, edge midpoints,
centre) lies ahead of the leading edge and within ``ego_width / 2 + tube_margin`` of the
plan's leading polyline (the same geometry as SAFERad's criticality, SPEC 3). Stopping
``gap`` before the nearest obstacle at path distance ``d`` needs ``a_req = v^2 / (2 (d -
gap))``. The planner brakes when ``a_req`` reaches ``a_trigger`` or the obstacle is within
``gap + hold_margin`` (so a stopped ego stays stopped), at up to ``a_max``, with the
deceleration ramped at ``jerk`` and an exact stop (never creeping backwards). It releases
once the tube has held no obstacle at all for ``release_time``.

Confirmation (k of n): an obstacle triggers braking when, in at least k of the last n
cycles, an obstacle was seen within ``confirm_radius`` (world frame) of where the nearest
one is now.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from agents.aeb import BrakeEvent
from agents.follower import Command, EgoLike, PathFollower
from saferad import ClusterSummaries, Path, SaferadParams, point_criticality
from saferad.frames import vehicle_to_world
from saferad.validation import positive_float, positive_int
from saferad.vehicle import DEFAULT_VEHICLE, VehicleGeometry


@dataclass(frozen=True)
class BrakeParams:
    """Parameters of :class:`ClusterBrakePlanner`.

    Parameters
    ----------
    tube_margin : float, default 0.3
        Added to half the ego width for the obstacle tube, m.
    stop_gap : float, default 1.0
        Distance to keep before the obstacle when stopped, m.
    a_trigger : float, default 0.5
        Braking starts once stopping needs at least this deceleration, m/s^2.
    a_max : float, default 6.0
        Largest deceleration, m/s^2 (the simulator's ego brakes at up to 6).
    jerk : float, default 15.0
        Rate at which the deceleration may change, m/s^3.
    release_time : float, default 0.5
        The tube must be clear this long before braking is released, s.
    hold_margin : float, default 2.0
        An obstacle closer than ``stop_gap + hold_margin`` along the path always brakes
        (and holds a stopped ego), m.
    confirm_k, confirm_n : int, default 1, 1
        An obstacle triggers braking when it was seen in k of the last n cycles.
    confirm_radius : float, default 1.5
        How far (m, world frame) an earlier sighting may lie from the obstacle now to count
        as the same one.
    geometry : saferad.vehicle.VehicleGeometry, default RadarScenes' test vehicle
        The ego's footprint (the episode hands it the scenario's, as to the perception).
    """

    tube_margin: float = 0.3
    stop_gap: float = 1.0
    a_trigger: float = 0.5
    a_max: float = 6.0
    jerk: float = 15.0
    release_time: float = 0.5
    hold_margin: float = 2.0
    confirm_k: int = 1
    confirm_n: int = 1
    confirm_radius: float = 1.5
    geometry: VehicleGeometry = DEFAULT_VEHICLE

    def __post_init__(self) -> None:
        for name in ("tube_margin", "stop_gap", "a_trigger", "release_time", "hold_margin",
                     "confirm_radius"):
            positive_float(name, getattr(self, name), allow_zero=True)
        for name in ("a_max", "jerk"):
            positive_float(name, getattr(self, name))
        k, n = positive_int("confirm_k", self.confirm_k), positive_int("confirm_n", self.confirm_n)
        if k > n:
            raise ValueError(f"confirm_k must be <= confirm_n, got {k} of {n}")
        if not isinstance(self.geometry, VehicleGeometry):
            raise TypeError(f"geometry must be a VehicleGeometry, got "
                            f"{type(self.geometry).__name__}")
        # the tube geometry of SPEC 3 for this footprint (only its geometric parts are used)
        object.__setattr__(self, "_tube", SaferadParams(vehicle=self.geometry))


def obstacle_distance(clusters: ClusterSummaries, plan: Path, params: BrakeParams
                      ) -> np.ndarray:
    """Per cluster, the path distance (m) from the leading edge to the cluster where it is in
    the obstacle tube ahead, else ``inf``. Shape (k,)."""
    k = len(clusters)
    if k == 0:
        return np.empty(0)
    xs = np.stack([clusters.x_min, (clusters.x_min + clusters.x_max) / 2, clusters.x_max])
    ys = np.stack([clusters.y_min, (clusters.y_min + clusters.y_max) / 2, clusters.y_max])
    sx = np.repeat(xs, 3, axis=0).ravel()  # 9 samples per cluster, cluster-minor order
    sy = np.tile(ys, (3, 1)).ravel()
    geo = point_criticality(sx, sy, plan, params._tube)
    half = params.geometry.width / 2 + params.tube_margin
    inside = geo.in_scope & (geo.d_tube <= half)
    d = np.where(inside, geo.d_dist, np.inf).reshape(9, k)
    return d.min(axis=0)


@dataclass
class BrakeState:
    """What the planner remembers between cycles."""

    braking: bool = False
    decel: float = 0.0  # current commanded deceleration, m/s^2
    target: float = 0.0  # deceleration it ramps towards, m/s^2
    clear_for: float = 0.0  # s the tube has been clear while braking
    seen: deque = field(default_factory=deque)  # world (x, y) of the nearest obstacle, or None
    events: int = 0  # brake events started
    nearest: float = math.inf  # path distance of the nearest obstacle last cycle, m


class ClusterBrakePlanner:
    """Wraps a :class:`PathFollower`; brakes for clusters in the drive tube (module doc)."""

    def __init__(self, follower: PathFollower, params: BrakeParams | None = None) -> None:
        self.follower = follower
        self.params = params or BrakeParams()
        self.reset()

    def reset(self) -> None:
        self.state = BrakeState()
        self.triggers: list[BrakeEvent] = []  # what started each brake event

    @property
    def braking(self) -> bool:
        return self.state.braking

    @property
    def events(self) -> int:
        """Brake events started since the last reset."""
        return self.state.events

    def plan(self, ego: EgoLike) -> Path:
        """The plan to publish this cycle: the follower's, braking (ramped at the jerk
        limit towards the target deceleration) when the planner brakes."""
        st, p = self.state, self.params
        if st.braking:
            return self.follower.plan(ego, decel=max(st.target, 1e-3), decel_now=st.decel,
                                      jerk=p.jerk)
        return self.follower.plan(ego)

    def act(self, ego: EgoLike, clusters: ClusterSummaries, plan: Path, dt: float) -> Command:
        """The command for the next ``dt`` s after perceiving ``clusters``; ``plan`` is the
        plan published for this cycle (the nominal one unless the planner was braking)."""
        p, st = self.params, self.state
        dt = positive_float("dt", dt)
        nominal = self.follower.plan(ego) if st.braking else plan
        d = obstacle_distance(clusters, nominal, p)
        nearest = float(d.min()) if d.size else math.inf
        st.nearest = nearest
        if math.isfinite(nearest):
            i = int(np.argmin(d))
            st.seen.append(vehicle_to_world(clusters.centroid_x[i], clusters.centroid_y[i],
                                            (ego.x, ego.y, ego.yaw)))
        else:
            st.seen.append(None)
        while len(st.seen) > p.confirm_n:
            st.seen.popleft()
        confirmed = False
        if math.isfinite(nearest):
            wx, wy = st.seen[-1]
            r2 = p.confirm_radius ** 2
            hits = sum(1 for q in st.seen
                       if q is not None and (q[0] - wx) ** 2 + (q[1] - wy) ** 2 <= r2)
            confirmed = hits >= p.confirm_k
        speed = abs(ego.v)
        if confirmed:
            free = nearest - p.stop_gap
            a_req = p.a_max if free <= 0 else min(p.a_max, speed * speed / (2 * free))
            if st.braking or a_req >= p.a_trigger or free <= p.hold_margin:
                if not st.braking:
                    st.events += 1
                    wx, wy = st.seen[-1]
                    self.triggers.append(BrakeEvent(-1, "cluster", -1, None, wx, wy,
                                                    0.0, 0.0, math.nan, "brake"))
                st.braking, st.clear_for = True, 0.0
                st.target = max(a_req, p.a_trigger) if speed > 0 else max(st.target,
                                                                           p.a_trigger)
        elif st.braking:
            if math.isfinite(nearest):  # something in the tube, not yet confirmed: not clear
                st.clear_for = 0.0
            else:
                st.clear_for += dt
                if st.clear_for >= p.release_time:
                    st.braking, st.decel, st.target, st.clear_for = False, 0.0, 0.0, 0.0
        steer = self.follower.steer(ego.x, ego.y, ego.yaw, ego.v)
        if not st.braking:
            return Command(self.follower.nominal_accel(ego.x, ego.y, ego.v), steer)
        step = p.jerk * dt
        st.decel = min(max(st.target, st.decel - step), st.decel + step)
        if speed <= st.decel * dt:  # stop exactly at the end of this step, never reverse
            return Command(-ego.v / dt, steer)
        return Command(-math.copysign(st.decel, ego.v), steer)


class BlindPlanner:
    """The lower bound: follows its route and never brakes for anything it perceives."""

    def __init__(self, follower: PathFollower) -> None:
        self.follower = follower
        self.reset()

    def reset(self) -> None:
        self.state = BrakeState()
        self.triggers: list[BrakeEvent] = []  # what started each brake event

    @property
    def braking(self) -> bool:
        return False

    @property
    def events(self) -> int:
        return 0

    def plan(self, ego: EgoLike) -> Path:
        return self.follower.plan(ego)

    def act(self, ego: EgoLike, clusters: ClusterSummaries, plan: Path, dt: float) -> Command:
        return self.follower.command(ego)
