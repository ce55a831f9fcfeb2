"""The parking-lot world: ego kinematics, parked cars, walls, scripted VRUs, radar timing,
ego-only contact detection; ground truth is :mod:`sim.truth` (given the actors and the ego's
geometry).

The world's numpy state is authoritative and stepped without highway-env's all-pairs
collision loop (which costs 5x at 25 actors, highway-env notes section 7): only the ego's
footprint is tested, against every VRU and obstacle, vectorised. The renderer
(:mod:`sim.render`) owns the highway-env mirror of the state (:mod:`sim.hwenv`).

Usage::

    world = World(lively_lot(np.random.default_rng(0)), seed=0)
    while not world.crashed and world.t < 20:
        step = world.step(accel=0.5, steer=0.0)      # advances world.dt (0.1 s)
        for scan in step.scans:                      # each radar cycle, in time order
            cloud = scan.to_pointcloud()             # car frame at the scan's own time
            truth = world.conflicts(plan, t=scan.time_s, pose=scan.ego_pose)
            b_mask = truth.detection_mask(scan)      # set B per detection
"""

from __future__ import annotations

import math
import uuid as uuidlib
from dataclasses import dataclass

import numba
import numpy as np

from saferad.kinematics import advance_kernel
from saferad.radarscenes import Label
from sim import boxkernels
from sim.actors import WALL, ActorSet, ActorStates
from sim.actuation import DelayedActuator, effective_kernel
from sim.cfar_lift import ThresholdLift
from sim.geometry import box_corners, box_distance
from sim.lot import build_statics
from sim.radar import RadarParams, ScanRequests, Targets, simulate_scans
from sim.radar.scatterers import MODELS
from sim.scan import RadarScan, merge_cycle
from sim.scenario import Scenario
from sim.truth import (
    ActorStatesCache,
    Conflicts,
    GroundTruth,
    conflicts_for_path,
    ground_truth,
    states_rows,
)

#: Origin of the microsecond clock of timestamps (arbitrary, as in RadarScenes).
TIME_ORIGIN_US = 1_000_000_000


@dataclass
class EgoState:
    """Rear-axle centre pose (world, m, rad), signed speed (m/s), yaw rate (rad/s), the
    applied acceleration (m/s^2) and steering angle (rad)."""

    x: float
    y: float
    yaw: float
    v: float
    yaw_rate: float = 0.0
    accel: float = 0.0
    steer: float = 0.0

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.yaw)


@dataclass(frozen=True)
class Contact:
    """First ego contact with a VRU: time (s), ego speed then (impact speed, m/s), the VRU's
    index and track id."""

    time: float
    impact_speed: float
    actor: int
    track_id: str


@dataclass
class StepResult:
    """What one :meth:`World.step` produced: the scans completed in the step (time order),
    odometry at every physics sub-step (arrays ``t, x, y, yaw, v, yaw_rate``) and a
    :class:`Contact` if the first one happened in this step."""

    scans: list[RadarScan]
    odometry: dict[str, np.ndarray]
    contact: Contact | None = None
    obstacle_contact: bool = False


class World:
    """A running parking lot built from a :class:`~sim.scenario.Scenario`.

    ``seed`` (an int or a ``numpy.random.Generator``, used as is) drives everything random
    (parked cars, RCS draws, radar phases and noise), so a world is reproducible bit for
    bit. ``dt`` is the step length (s), ``physics_dt`` the sub-step (s) of ego integration,
    contact checks and odometry (100 Hz, as RadarScenes' odometry); ``radar=False`` skips
    the radar entirely.
    """

    def __init__(self, scenario: Scenario, seed: int | np.random.Generator | None = None, *,
                 dt: float = 0.1, physics_dt: float = 0.01, radar: bool = True) -> None:
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario must be a sim.Scenario, got {type(scenario).__name__}")
        if not dt > 0 or not physics_dt > 0 or physics_dt > dt:
            raise ValueError(f"need 0 < physics_dt <= dt, got dt={dt}, physics_dt={physics_dt}")
        self.scenario = scenario
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.dt = float(dt)
        self.n_sub = max(1, int(round(dt / physics_dt)))
        self.radar_on = bool(radar)
        rp = scenario.radar if scenario.radar is not None else RadarParams()
        if not isinstance(rp, RadarParams):
            raise TypeError(f"scenario.radar must be RadarParams or None, got {type(rp).__name__}")
        self.radar_params: RadarParams = rp
        spec = scenario.ego
        self.ego_spec = spec
        x, y, yaw, v = scenario.ego_start
        self.ego = EgoState(float(x), float(y), float(yaw), float(v))
        self.actuator = DelayedActuator(spec.actuation_delay)
        self.t = 0.0
        self.actors = ActorSet(scenario.vrus)
        self._vru_states = ActorStatesCache(self.actors)  # one evaluation per time
        self._vru_half = (self.actors.length / 2, self.actors.width / 2)
        self._no_vrus = np.zeros((1, 0))
        self.track_ids = tuple(
            vru.track_id or str(uuidlib.UUID(bytes=self.rng.bytes(16), version=4))
            for vru in scenario.vrus)
        # the radar's own stream (RCS draws, timing, noise): spawned, so the world's stream
        # is the same whether the radar runs or not
        self.radar_rng = self.rng.spawn(1)[0]
        self._build_statics()
        self._build_targets()
        # free-running radars: own period and phase each
        n_s = len(rp.mountings)
        self._period = rp.cycle_time * (1 + self.radar_rng.uniform(
            -rp.cycle_spread, rp.cycle_spread, n_s))
        self._next_scan = self.radar_rng.uniform(0.0, 1.0, n_s) * self._period
        # (Python floats from here: the step's clock loop is scalar)
        self._period, self._next_scan = self._period.tolist(), self._next_scan.tolist()
        self._last_us = -1
        self._uuid = 0
        self.last_scans: list[RadarScan] = []  # the scans completed in the last step
        self.contact: Contact | None = None
        self.threshold_lift: ThresholdLift | None = None  # SPEC 14.5, set by the stack
        self.obstacle_contact = False

    # -- construction ----------------------------------------------------------------------
    def _build_statics(self) -> None:
        self.statics, self.parked_spots = build_statics(self.scenario, self.rng)
        self.n_parked = int(self.parked_spots.size)
        self._static_corners = box_corners(*self.statics.box)
        sb = self.statics.box
        self._static_cs = (np.cos(sb[2]), np.sin(sb[2]))
        # the statics' columns of the radar's target boxes (S, A + M, 5) and velocities
        self._static_box = np.stack([np.asarray(c, dtype=float) for c in sb], axis=-1) \
            if sb[0].size else np.zeros((0, 5))

    def _build_targets(self) -> None:
        """Radar targets (VRUs, then statics); their RCS and gait phases come from the radar
        stream, so the world's own stream does not depend on the radar."""
        kinds = [v.kind for v in self.scenario.vrus] + self.statics.kinds
        rng = self.radar_rng
        a = len(self.scenario.vrus)
        if kinds:
            mean = np.array([k.rcs_mean for k in kinds])
            std = np.array([k.rcs_std for k in kinds])
            lo = np.array([k.rcs_clip[0] for k in kinds])
            hi = np.array([k.rcs_clip[1] for k in kinds])
            rcs = np.clip(rng.normal(mean, std), lo, hi)
            phase = rng.random(len(kinds))
        else:
            rcs = phase = np.empty(0)
        # every vehicle has its own track id; walls, kerbs, poles and plants none
        n_veh = sum(k.label != Label.STATIC for k in self.statics.kinds)
        veh_ids = [str(uuidlib.UUID(bytes=rng.bytes(16), version=4)) for _ in range(n_veh)]
        ids = [t.encode() for t in self.track_ids]
        for k in self.statics.kinds:
            ids.append(veh_ids.pop(0).encode() if k.label != Label.STATIC else b"")
        self.targets = Targets(
            rcs_db=rcs,
            swerling=np.array([k.swerling for k in kinds], dtype=int),
            model=np.array([MODELS[k.model] for k in kinds], dtype=int),
            spacing=np.array([k.spacing for k in kinds], dtype=float),
            z_lo=np.array([k.z_range[0] for k in kinds], dtype=float),
            z_hi=np.array([min(k.z_range[1], k.height) for k in kinds], dtype=float),
            aspect_db=np.array([k.aspect_db for k in kinds], dtype=float),
            height=np.array([k.height for k in kinds], dtype=float),
            phase=phase,
            label=np.array([k.label for k in kinds], dtype=int),
            actor=np.concatenate([np.arange(a), np.full(len(kinds) - a, -1)]).astype(int),
            track_id=np.array(ids, dtype="S36"),
            mirror=np.array([k is WALL for k in kinds], dtype=bool),
            centres=np.array([k.centres for k in kinds], dtype=float),
            wheels=np.array([(k.wheelbase, k.hub_height) for k in kinds], dtype=float),
        )
        self._target_tables = self.targets.tables()

    # -- state queries ---------------------------------------------------------------------
    @property
    def crashed(self) -> bool:
        """True once the ego has touched a VRU (sticky)."""
        return self.contact is not None

    @property
    def ego_box(self) -> tuple[float, float, float, float, float]:
        """The ego's footprint now, ``(cx, cy, heading, half_length, half_width)``."""
        return self.ego_spec.geometry.box(self.ego.x, self.ego.y, self.ego.yaw)

    def vru_states(self, t=None) -> ActorStates:
        """True VRU states at time(s) ``t`` (default: now), arrays ``shape(t) + (A,)``."""
        return self.actors.states(self.t if t is None else t)

    def min_distance(self) -> float:
        """Smallest distance (m) between the ego's and any VRU's footprint now; inf if none."""
        if not len(self.actors):
            return float("inf")
        st = self.vru_states()
        return float(box_distance(self.ego_box, (st.x, st.y, st.heading, self.actors.length / 2,
                                                 self.actors.width / 2)).min())

    def ground_truth(self) -> GroundTruth:
        """Poses, velocities and footprints of every actor now, and the ego's distances."""
        return ground_truth(self.t, self.ego, self.ego_spec.geometry, self.actors,
                            self.track_ids, self.targets.label[: len(self.actors)],
                            self._static_corners, self._vru_states.at(self.t))

    def conflicts(self, path, *, t: float | None = None,
                  pose: tuple[float, float, float] | None = None,
                  margin: float = 0.3) -> Conflicts:
        """VRUs whose true future footprint overlaps the ego's planned footprint (inflated
        by ``margin`` m) at a common time of the plan (states k = 0..N at ``t + k dt``).

        ``path`` is a ``saferad.Path`` in the vehicle frame of the ego at ``pose`` and
        ``t`` (defaults: now). This is set B of the closed-loop evaluation.
        """
        t = self.t if t is None else float(t)
        pose = self.ego.pose if pose is None else pose
        return conflicts_for_path(self.actors, self.track_ids, self.ego_spec.geometry, path, t,
                                  pose, margin, self._vru_states)

    # -- stepping --------------------------------------------------------------------------
    def step(self, accel: float, steer: float) -> StepResult:
        """Advance ``dt`` seconds with a constant command: ``accel`` (m/s^2, on the signed
        speed) and ``steer`` (rad), both clipped to the ego's limits; ``accel_range`` is
        (braking, propulsion) driving forward and mirrored when reversing. Returns the scans
        of the step."""
        accel, steer = float(accel), float(steer)
        if not (math.isfinite(accel) and math.isfinite(steer)):
            raise ValueError(f"accel and steer must be finite, got {accel}, {steer}")
        spec = self.ego_spec
        lo, hi = spec.accel_range
        v = self.ego.v
        if v < 0.0 or (v == 0.0 and accel < 0.0 and spec.allow_reverse):
            lo, hi = -hi, -lo  # reversing: braking is a positive acceleration, up to |min|
        accel = min(max(accel, lo), hi)
        steer = min(max(steer, -spec.max_steer), spec.max_steer)
        t0 = self.t
        dt, n_sub = self.dt, self.n_sub
        t1 = t0 + dt
        # (Python floats throughout: the same IEEE operations as numpy's, without its
        # per-call cost on arrays of a few elements)
        sub = [t0 + dt * k / n_sub for k in range(1, n_sub + 1)]
        # scan times due in (t0, t1]
        rp = self.radar_params
        scan_t: list[float] = []
        scan_m: list[int] = []
        if self.radar_on:
            nxt, period, jit = self._next_scan, self._period, rp.cycle_jitter
            due = t1 + 1e-12
            for m in range(len(nxt)):
                while nxt[m] <= due:
                    scan_t.append(nxt[m])
                    scan_m.append(m)
                    jitter = self.radar_rng.normal(0.0, jit) if jit else 0.0
                    nxt[m] += period[m] + jitter
        if len(scan_t) > 1:  # time order (stable, as numpy's stable argsort)
            order = sorted(range(len(scan_t)), key=scan_t.__getitem__)
            scan_t = [scan_t[i] for i in order]
            scan_m = [scan_m[i] for i in order]
        # the ego integrates over the physics sub-steps and actuator switches only; a scan's
        # pose branches off the grid point before it, so the radar never changes the ego's
        # own trajectory (a world without the radar runs bit for bit the same)
        act = self.actuator
        act.push(t0, accel, math.copysign(1.0, v) if v != 0.0 else 0.0)
        switch = act.switch_times(t0, t1)
        grid = sub + [float(w) for w in switch]
        odo = [True] * len(sub) + [False] * len(switch)
        if switch:
            go = sorted(range(len(grid)), key=grid.__getitem__)
            grid, odo = [grid[i] for i in go], [odo[i] for i in go]
        e = self.ego
        kappa = math.tan(steer) / spec.wheelbase
        v_lo = -spec.max_speed if spec.allow_reverse else 0.0
        n_scan = len(scan_t)
        queue, act_a, act_d = act.pending()
        odometry, scan_states, end = ego_step_kernel(
            e.x, e.y, e.yaw, e.v, kappa, v_lo, spec.max_speed, t0, np.array(grid),
            np.array(odo), np.array(scan_t), queue, act_a, act_d)
        x, y, yaw, v, applied, act_a, act_d, n_taken = end.tolist()
        act.taken(int(n_taken), act_a, act_d)
        self.ego = EgoState(x, y, yaw, v, float(v * kappa), applied, steer)
        self.t = t1
        # odometry (6, n): t, x, y, yaw, v, yaw_rate
        result = StepResult([], dict(zip(("t", "x", "y", "yaw", "v", "yaw_rate"), odometry,
                                         strict=True)))
        self._check_contacts(odometry[0], odometry[1], odometry[2], odometry[3], odometry[4],
                             result, scan_t)
        if n_scan:
            result.scans = self._scan(scan_t, scan_m, scan_states)
        self.last_scans = result.scans
        return result

    def _check_contacts(self, grid: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
                        v: np.ndarray, result: StepResult, scan_t: list[float]) -> None:
        """Ego boxes at the odometry times ``grid`` (rear-axle ``x, y, yaw``, speed ``v``)
        against the VRUs (first contact) and the statics, in one compiled pass."""
        a = len(self.actors)
        if a:
            # the VRUs at the step's times and its scan times, with the next cycle's plan
            # times (one evaluation; the scans of the step take their rows)
            both = self._vru_states.with_next(np.concatenate([grid, scan_t]), self.t)
            self._scan_rows = (grid.size, both)  # the scans' states follow the step's
            vx, vy, vh = both.x, both.y, both.heading
        else:
            vx = vy = vh = self._no_vrus
        vrus = a > 0 and self.contact is None
        sb = self.statics.box
        statics = bool(sb[0].size) and not self.obstacle_contact
        if not (vrus or statics):
            return
        g = self.ego_spec.geometry
        k, j, hit_static = boxkernels.ego_contacts(
            x, y, yaw, g.centre_offset, g.length / 2, g.width / 2, vx, vy, vh,
            *self._vru_half, sb[0], sb[1], *self._static_cs, sb[3], sb[4], vrus, statics)
        if k >= 0:
            self.contact = Contact(float(grid[k]), float(abs(v[k])), int(j), self.track_ids[j])
            result.contact = self.contact
        if hit_static:
            self.obstacle_contact = True
            result.obstacle_contact = True

    def _scan(self, scan_t: list[float], scan_m: list[int], ego: np.ndarray
              ) -> list[RadarScan]:
        """The scans at times ``scan_t`` (time order) of the mountings ``scan_m``, the ego
        ``(x, y, yaw, v, yaw_rate)`` then in the rows of ``ego``."""
        us = []
        last = self._last_us
        for t in scan_t:  # unique, increasing microsecond keys across sensors
            u = TIME_ORIGIN_US + int(round(t * 1e6))  # half to even, as numpy's round
            last = u if u > last else last + 1
            us.append(last)
        self._last_us = last
        a = len(self.actors)
        n = len(scan_t)
        m = self._static_box.shape[0]
        # targets: the VRUs at the scan times, then the statics (zero velocity and arc)
        box = np.empty((n, a + m, 5))
        box[:, a:] = self._static_box
        vel = np.zeros((n, a + m, 2))
        arc = np.zeros((n, a + m))
        if a:
            k, both = self._scan_rows
            st = states_rows(both, slice(k, k + n))
            box[:, :a, 0], box[:, :a, 1], box[:, :a, 2] = st.x, st.y, st.heading
            box[:, :a, 3], box[:, :a, 4] = self._vru_half
            vel[:, :a, 0], vel[:, :a, 1], arc[:, :a] = st.vx, st.vy, st.s
        req = ScanRequests(mount=np.array(scan_m, dtype=np.int64),
                           t=np.array(scan_t, dtype=float),
                           timestamp=np.array(us, dtype=np.int64), ex=ego[:, 0], ey=ego[:, 1],
                           eyaw=ego[:, 2], ev=ego[:, 3], ew=ego[:, 4], box=box, vel=vel,
                           arc=arc)
        scans = simulate_scans(self.radar_params, self.targets, req, self.radar_rng,
                               self._uuid, self._target_tables, self.threshold_lift)
        self._uuid += sum(len(sc) for sc in scans)
        return scans

    def set_threshold_lift(self, discs: np.ndarray, lift_db: float) -> None:
        """SPEC 14.5: the radar lowers its detection threshold by ``lift_db`` dB inside the
        world discs ``(M, 3)`` ``(x, y, r)`` in the scans of the following steps (until set
        again). ``lift_db = 0`` or no discs: the default radar, bit for bit."""
        self.threshold_lift = ThresholdLift(discs, lift_db)

    # -- merged clouds ---------------------------------------------------------------------
    def merged_scan(self) -> RadarScan:
        """This cycle's cloud: :func:`sim.scan.merge_cycle` of the last step's scans."""
        return merge_cycle(self.last_scans)


@numba.njit(cache=True, nogil=True)
def ego_step_kernel(x, y, yaw, v, kappa, v_lo, v_hi, t0, grid, odo, scan_t, queue, act_a,
                    act_d):
    """The ego over one world step from ``(x, y, yaw, v)`` at ``t0`` at the curvature
    ``kappa`` (speed within ``[v_lo, v_hi]``): along the time ``grid`` (sub-steps, flagged
    ``odo``, and actuator switches), taking the actuator's ``queue`` ``(n, 3)`` of ``(due,
    accel, direction)`` from the applied ``(act_a, act_d)`` on, each scan of ``scan_t``
    branching off the grid point before it. Returns the odometry ``(6, n_odo)`` (t, x, y,
    yaw, v, yaw rate), the ego ``(x, y, yaw, v, yaw rate)`` per scan and ``(x, y, yaw, v,
    applied accel, accel, direction, commands taken)`` at the end: the Python loop of
    ``World.step`` before it (tests/sim/test_world.py), operation for operation."""
    n_odo = 0
    for k in range(odo.shape[0]):
        n_odo += odo[k]
    odometry = np.empty((6, n_odo))
    scans = np.empty((scan_t.shape[0], 5))
    nq = queue.shape[0]
    qi = 0
    while qi < nq and queue[qi, 0] <= t0 + 1e-12:  # the actuator at t0
        act_a, act_d = queue[qi, 1], queue[qi, 2]
        qi += 1
    applied = effective_kernel(act_a, act_d, v)
    tp, j, r = t0, 0, 0
    for g in range(grid.shape[0]):
        tg = grid[g]
        while j < scan_t.shape[0] and scan_t[j] <= tg + 1e-12:
            h = scan_t[j] - tp
            while qi < nq and queue[qi, 0] <= tp + 1e-12:
                act_a, act_d = queue[qi, 1], queue[qi, 2]
                qi += 1
            a_s = effective_kernel(act_a, act_d, v)
            if h > 0:
                bx, by, byaw, bv = advance_kernel(x, y, yaw, v, a_s, kappa, h, v_lo, v_hi)
            else:
                bx, by, byaw, bv = x, y, yaw, v
            scans[j, 0], scans[j, 1], scans[j, 2], scans[j, 3] = bx, by, byaw, bv
            scans[j, 4] = bv * kappa
            j += 1
        h = tg - tp
        if h > 0:
            while qi < nq and queue[qi, 0] <= tp + 1e-12:
                act_a, act_d = queue[qi, 1], queue[qi, 2]
                qi += 1
            applied = effective_kernel(act_a, act_d, v)
            x, y, yaw, v = advance_kernel(x, y, yaw, v, applied, kappa, h, v_lo, v_hi)
        if odo[g]:
            odometry[0, r], odometry[1, r], odometry[2, r] = tg, x, y
            odometry[3, r], odometry[4, r], odometry[5, r] = yaw, v, v * kappa
            r += 1
        tp = tg
    end = np.array([x, y, yaw, v, applied, act_a, act_d, float(qi)])
    return odometry, scans, end
