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
from dataclasses import dataclass, field

import numpy as np

from saferad.kinematics import advance
from sim import boxkernels
from sim.actors import PARKED_CAR, PILLAR, WALL, ActorSet, ActorStates, TargetClass
from sim.actuation import DelayedActuator
from sim.cfar_lift import ThresholdLift
from sim.geometry import box_corners, box_distance
from sim.radar import RadarParams, ScanRequests, Targets, simulate_scans
from sim.scan import RadarScan, merge_cycle
from sim.scenario import Scenario
from sim.truth import (
    ActorStatesCache,
    Conflicts,
    GroundTruth,
    conflicts_for_path,
    ground_truth,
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


@dataclass
class _Statics:
    box: tuple[np.ndarray, ...]  # cx, cy, h, a, b of shape (M,)
    kinds: list[TargetClass] = field(default_factory=list)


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
        self.track_ids = tuple(
            vru.track_id or str(uuidlib.UUID(bytes=self.rng.bytes(16), version=4))
            for vru in scenario.vrus)
        self._build_statics()
        self._build_targets()
        # free-running radars: own period and phase each
        n_s = len(rp.mountings)
        self._period = rp.cycle_time * (1 + self.rng.uniform(-rp.cycle_spread, rp.cycle_spread,
                                                             n_s))
        self._next_scan = self.rng.uniform(0.0, 1.0, n_s) * self._period
        self._last_us = -1
        self._uuid = 0
        self.last_scans: list[RadarScan] = []  # the scans completed in the last step
        self.contact: Contact | None = None
        self.threshold_lift: ThresholdLift | None = None  # SPEC 14.5, set by the stack
        self.obstacle_contact = False

    # -- construction ----------------------------------------------------------------------
    def _build_statics(self) -> None:
        sc, lay = self.scenario, self.scenario.layout
        spots = lay.spot_centres()
        n_spots = spots.shape[0]
        if sc.parked_spots is not None:
            chosen = np.array(sorted(set(sc.parked_spots)), dtype=int)
        else:
            pool = np.setdiff1d(np.arange(n_spots), np.array(sc.free_spots, dtype=int))
            n = sc.n_parked if sc.n_parked is not None else int(round(sc.occupancy * n_spots))
            n = min(n, pool.size)
            chosen = np.sort(self.rng.choice(pool, size=n, replace=False)) if n else \
                np.empty(0, dtype=int)
        self.parked_spots = chosen
        jl, jh = sc.parked_jitter
        m = chosen.size
        flip = self.rng.random(m) < 0.5  # nose in or out
        h = spots[chosen, 2] + np.where(flip, math.pi, 0.0) + self.rng.uniform(-jh, jh, m)
        # lateral jitter within the bay (along x), small depth jitter
        cx = spots[chosen, 0] + self.rng.uniform(-jl, jl, m)
        cy = spots[chosen, 1] + self.rng.uniform(-jl, jl, m)
        boxes = [(cx, cy, h, np.full(m, PARKED_CAR.length / 2), np.full(m, PARKED_CAR.width / 2))]
        kinds = [PARKED_CAR] * m
        if lay.walls:
            hl = lay.spots_per_row * lay.spot_width / 2 + 1.0
            hd = lay.half_depth + 1.0
            seg = WALL.length
            wx, wy, wh, wa = [], [], [], []
            for y in (-hd, hd):  # long walls, in segments
                n = int(math.ceil(2 * hl / seg))
                ln = 2 * hl / n
                wx += list(-hl + ln * (np.arange(n) + 0.5))
                wy += [y] * n
                wh += [0.0] * n
                wa += [ln / 2] * n
            for x in (-hl, hl):
                n = int(math.ceil(2 * hd / seg))
                ln = 2 * hd / n
                wy += list(-hd + ln * (np.arange(n) + 0.5))
                wx += [x] * n
                wh += [math.pi / 2] * n
                wa += [ln / 2] * n
            k = len(wx)
            boxes.append((np.array(wx), np.array(wy), np.array(wh), np.array(wa),
                          np.full(k, WALL.width / 2)))
            kinds += [WALL] * k
        if lay.pillars and lay.rows_per_side >= 2:
            n = lay.spots_per_row
            xs = -n * lay.spot_width / 2 + lay.spot_width * np.arange(0, n + 1, lay.pillar_every)
            ys = lay.aisle_width / 2 + lay.spot_depth
            px = np.concatenate([xs, xs])
            py = np.concatenate([np.full(xs.size, -ys), np.full(xs.size, ys)])
            k = px.size
            boxes.append((px, py, np.zeros(k), np.full(k, PILLAR.length / 2),
                          np.full(k, PILLAR.width / 2)))
            kinds += [PILLAR] * k
        if sc.statics:
            objs = sc.statics
            boxes.append(tuple(np.array(v, dtype=float) for v in (
                [o.x for o in objs], [o.y for o in objs], [o.heading for o in objs],
                [(o.length or o.kind.length) / 2 for o in objs],
                [(o.width or o.kind.width) / 2 for o in objs])))
            kinds += [o.kind for o in objs]
        box = tuple(np.concatenate([b[i] for b in boxes]) for i in range(5))
        self.statics = _Statics(box, kinds)
        self.n_parked = m
        self._static_corners = box_corners(*box)

    def _build_targets(self) -> None:
        kinds = [v.kind for v in self.scenario.vrus] + self.statics.kinds
        rng = self.rng
        if kinds:
            mean = np.array([k.rcs_mean for k in kinds])
            std = np.array([k.rcs_std for k in kinds])
            lo = np.array([k.rcs_clip[0] for k in kinds])
            hi = np.array([k.rcs_clip[1] for k in kinds])
            rcs = np.clip(rng.normal(mean, std), lo, hi)
        else:
            rcs = np.empty(0)
        a = len(self.scenario.vrus)
        ids = np.array([t.encode() for t in self.track_ids] + [b""] * (len(kinds) - a),
                       dtype="S36")
        self.targets = Targets(
            rcs_db=rcs,
            swerling=np.array([k.swerling for k in kinds], dtype=int),
            n_points=np.array([k.n_points for k in kinds], dtype=float),
            range_points=np.array([k is PARKED_CAR for k in kinds], dtype=bool),
            aspect_db=np.array([k.aspect_db for k in kinds], dtype=float),
            micro_doppler=np.array([k.micro_doppler for k in kinds], dtype=float),
            height=np.array([k.height for k in kinds], dtype=float),
            label=np.array([k.label for k in kinds], dtype=int),
            actor=np.concatenate([np.arange(a), np.full(len(kinds) - a, -1)]).astype(int),
            track_id=ids,
            mirror=np.array([k is WALL for k in kinds], dtype=bool),
        )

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
        t1 = t0 + self.dt
        sub = t0 + self.dt * np.arange(1, self.n_sub + 1) / self.n_sub
        # scan times due in (t0, t1]
        rp = self.radar_params
        scan_t, scan_m = [], []
        if self.radar_on:
            for m in range(len(rp.mountings)):
                while self._next_scan[m] <= t1 + 1e-12:
                    scan_t.append(self._next_scan[m])
                    scan_m.append(m)
                    jitter = self.rng.normal(0.0, rp.cycle_jitter) if rp.cycle_jitter else 0.0
                    self._next_scan[m] += self._period[m] + jitter
        scan_t = np.asarray(scan_t, dtype=float)
        scan_m = np.asarray(scan_m, dtype=int)
        order = np.argsort(scan_t, kind="stable")
        scan_t, scan_m = scan_t[order], scan_m[order]
        # one time grid: sub-steps, scan times and actuator switches, integrated in order
        act = self.actuator
        act.push(t0, accel, math.copysign(1.0, v) if v != 0.0 else 0.0)
        switch = np.asarray(act.switch_times(t0, t1), dtype=float)
        grid = np.concatenate([sub, scan_t, switch])
        kind = np.concatenate([np.zeros(sub.size, np.int8), np.ones(scan_t.size, np.int8),
                               np.full(switch.size, 2, np.int8)])
        go = np.argsort(grid, kind="stable")
        grid, kind = grid[go], kind[go]
        states = np.empty((grid.size, 5))  # x, y, yaw, v, yaw_rate
        e = self.ego
        x, y, yaw, v = e.x, e.y, e.yaw, e.v
        kappa = math.tan(steer) / spec.wheelbase
        v_lo = -spec.max_speed if spec.allow_reverse else 0.0
        tp = t0
        applied = act.effective(*act.at(t0), v)
        for i, tg in enumerate(grid):
            h = tg - tp
            if h > 0:
                applied = act.effective(*act.at(tp), v)
                x, y, yaw, v = advance(x, y, yaw, v, applied, kappa, h, v_lo, spec.max_speed)
            states[i] = (x, y, yaw, v, v * kappa)
            tp = tg
        self.ego = EgoState(float(x), float(y), float(yaw), float(v), float(v * kappa),
                            float(applied), steer)
        self.t = t1
        odo = kind == 0
        result = StepResult([], {"t": grid[odo], "x": states[odo, 0], "y": states[odo, 1],
                                 "yaw": states[odo, 2], "v": states[odo, 3],
                                 "yaw_rate": states[odo, 4]})
        keep = kind != 2
        grid, kind, states = grid[keep], kind[keep], states[keep]
        self._check_contacts(grid, states, result)
        if scan_t.size:
            result.scans = self._scan(scan_t, scan_m, states[kind == 1])
        self.last_scans = result.scans
        return result

    def _check_contacts(self, grid: np.ndarray, states: np.ndarray, result: StepResult) -> None:
        ex, ey, eh, ea, eb = self.ego_spec.geometry.box(states[:, 0], states[:, 1], states[:, 2])
        if len(self.actors):
            # the VRUs at the step's times, with the next cycle's plan times (one evaluation;
            # the scans of the step take their rows)
            vru = self._vru_states.with_next(grid, self.t)
        if self.contact is None and len(self.actors):
            k, a = boxkernels.first_overlap(ex, ey, eh, ea, eb, vru.x, vru.y, vru.heading,
                                            self.actors.length / 2, self.actors.width / 2)
            if k >= 0:
                self.contact = Contact(float(grid[k]), float(abs(states[k, 3])), int(a),
                                       self.track_ids[a])
                result.contact = self.contact
        sb = self.statics.box
        if not self.obstacle_contact and sb[0].size:
            if boxkernels.any_overlap_static(ex, ey, eh, ea, eb, sb[0], sb[1], np.cos(sb[2]),
                                             np.sin(sb[2]), sb[3], sb[4]):
                self.obstacle_contact = True
                result.obstacle_contact = True

    def _scan(self, scan_t: np.ndarray, scan_m: np.ndarray, ego: np.ndarray) -> list[RadarScan]:
        us = TIME_ORIGIN_US + np.round(scan_t * 1e6).astype(np.int64)
        for i in range(us.size):  # unique, increasing microsecond keys across sensors
            if us[i] <= self._last_us:
                us[i] = self._last_us + 1
            self._last_us = us[i]
        a = len(self.actors)
        sb = self.statics.box
        n = scan_t.size
        if a:
            st = self._vru_states.at_times(scan_t)
            la = np.broadcast_to(self.actors.length / 2, (n, a))
            wa = np.broadcast_to(self.actors.width / 2, (n, a))
            dyn = (st.x, st.y, st.heading, la, wa)
            vel = (st.vx, st.vy)
        else:
            dyn = tuple(np.zeros((n, 0)) for _ in range(5))
            vel = (np.zeros((n, 0)), np.zeros((n, 0)))
        m = sb[0].size
        box = tuple(np.concatenate([d, np.broadcast_to(s, (n, m))], axis=1)
                    for d, s in zip(dyn, sb, strict=True))
        zeros = np.zeros((n, m))
        vel = (np.concatenate([vel[0], zeros], axis=1), np.concatenate([vel[1], zeros], axis=1))
        req = ScanRequests(mount=scan_m, t=scan_t, timestamp=us, ex=ego[:, 0], ey=ego[:, 1],
                           eyaw=ego[:, 2], ev=ego[:, 3], ew=ego[:, 4], box=box, vel=vel)
        det, counts = simulate_scans(self.radar_params, self.targets, req, self.rng, self._uuid,
                                     self.threshold_lift)
        self._uuid += len(det)
        bounds = np.concatenate(([0], np.cumsum(counts)))
        out = []
        for i in range(n):
            sl = slice(bounds[i], bounds[i + 1])
            out.append(RadarScan(
                tuple(ego[i, :3]), ego[i, 3], ego[i, 4],
                sensor=int(self.radar_params.sensor_ids[scan_m[i]]), timestamp_us=int(us[i]),
                time_s=float(scan_t[i]), **{f: arr[sl] for f, arr in det.fields().items()}))
        return out

    def set_threshold_lift(self, discs: np.ndarray, lift_db: float) -> None:
        """SPEC 14.5: the radar lowers its detection threshold by ``lift_db`` dB inside the
        world discs ``(M, 3)`` ``(x, y, r)`` in the scans of the following steps (until set
        again). ``lift_db = 0`` or no discs: the default radar, bit for bit."""
        self.threshold_lift = ThresholdLift(discs, lift_db)

    # -- merged clouds ---------------------------------------------------------------------
    def merged_scan(self) -> RadarScan:
        """This cycle's cloud: :func:`sim.scan.merge_cycle` of the last step's scans."""
        return merge_cycle(self.last_scans)
