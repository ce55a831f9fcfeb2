"""AEB decision: time to collision along the nominal plan, Euro NCAP-style staging, hold and
release.

**Conflicts.** The ego's footprint is swept along its *nominal* plan (what it would drive
without braking; states every 0.2 s over the 3 s horizon, interpolated every
``sample_dt``), inflated by ``track_margin`` per side. A track (world frame, constant
velocity) is in conflict at the first sample time at which its predicted oriented box
overlaps the swept footprint: that time is its TTC. An occupied grid cell is a conflict when
it lies in the drive tube of the plan (``W/2 + grid_margin`` of the leading edge's
polyline, the drive-tube geometry of SPEC 3); its TTC is the plan time at which the leading
edge reaches it.

**Staging** (research note section 6, from the MathWorks AEB example and Euro NCAP): full
braking (``a_full``) when TTC <= T_FB(v) = d_stop(v) / v + ``ttc_margin``, with d_stop the
stopping distance after the actuation dead time ``latency`` and a jerk-limited build-up
(section 1b); partial braking (``a_partial``) when TTC <= T_FB + ``partial_lead``; a warning
when TTC <= max(T_FB + ``warning_lead``, ``warning_min``). A threat brakes once it was staged
in ``threat_cycles`` consecutive cycles, at once when TTC <= T_FB - 0.2 s.

**Hold and release.** A stage is kept until the TTC has exceeded ``release_factor`` times
its threshold for ``release_time`` (openPASS' hysteresis); once stopped, the ego holds while
any conflict is predicted within the horizon and releases only after the path has been clear
for ``release_time``.

Not here: where tracks and cells come from (:mod:`agents.tracker`, :mod:`agents.grid`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from agents.tracker import Tracks, velocity_along_kernel
from saferad import Path, SaferadParams, point_criticality
from saferad.validation import positive_float, positive_int
from saferad.vehicle import DEFAULT_VEHICLE, VehicleGeometry

NONE, WARNING, PARTIAL, FULL = 0, 1, 2, 3
STAGES = ("none", "warning", "partial", "full")


@dataclass(frozen=True)
class AebParams:
    """Parameters of the AEB decision (module doc).

    Parameters
    ----------
    a_partial, a_full : float, default 3.0, 6.0
        Deceleration of partial and full braking, m/s^2 (the ego brakes at up to 6).
    latency : float, default 0.2
        Actuation dead time assumed by the staging, s (the world's brake build-up).
    jerk : float, default 20.0
        Deceleration build-up rate, m/s^3, assumed by the staging and commanded.
    ttc_margin : float, default 0.3
        Added to the stopping time for the full-braking threshold, s.
    partial_lead, warning_lead : float, default 0.6, 1.2
        Partial braking and warning start this much before full braking, s.
    warning_min : float, default 1.7
        Earliest warning threshold, s (Euro NCAP FCW is red below 1.7 s).
    sample_dt : float, default 0.05
        Spacing of the footprint samples along the plan, s.
    track_margin : float, default 0.3
        Ego footprint inflation per side against tracks, m.
    grid_margin : float, default 0.2
        Tube inflation beyond the ego's half width against grid cells, m.
    min_age : int, default 3
        Only confirmed tracks at least this many cycles old can brake.
    min_moving : float, default 0.2
        Only tracks whose clusters' points moved by Doppler in at least this share
        (:attr:`agents.tracker.Tracks.moving`) can brake or keep static points near them
        out of the grid; a track below it is a static object, the grid's. A cascade with
        the static criterion clusters moving points only (share 1). Measured
        (``python -m scenarios.aeb_calibration``, README "Doppler-static objects are the
        grid's"): 1.0-1.3 % of the points of parked cars, walls, ground and clutter move by
        Doppler, 22-28 % of a walking pedestrian's (its limbs: a VRU crossing the line of
        sight shows little radial motion), 11 % of a group's, 89-96 % of a cyclist's. On
        the ``none`` stack 0.2 brakes for nothing on 10 benign seeds but leaves many
        crossing walkers to the grid (their tracks, which hold ground returns too, dip
        below it); 0.1 avoids more of them and brakes falsely on benign drives
        (``examples/aeb_none.toml``).
    threat_cycles : int, default 2
        Consecutive staged cycles before braking (skipped when TTC <= T_FB - 0.2 s).
    release_factor, release_time : float, default 1.5, 0.5
        Hysteresis: a stage releases after TTC > factor x threshold for this long, s.
    stop_speed : float, default 0.1
        Below this speed (m/s) a braking ego counts as stopped and holds.
    track_exclusion : float, default 1.0
        Grid cells within this distance of a confirmed moving track are ignored, m (a
        crossing pedestrian's points look static to the cascade).
    moving_speed : float, default 0.5
        A track at least this fast counts as moving, m/s.
    lateral_gate : float, default 2.71
        Lateral-motion plausibility of a tracked (not ground-truth) track: its velocity
        across the ego's heading, ``v_lat``, is predicted only when it differs significantly
        from zero, ``v_lat^2 / var(v_lat)`` >= this (chi^2, 1 dof, 90 %, the filter's
        covariance); otherwise the track is predicted with its along-heading velocity alone.
        A velocity still near its prior, or the wander of a big cluster's centroid, does not
        move an object sideways into the path. 0 predicts every track with its velocity.
    geometry : saferad.vehicle.VehicleGeometry, default RadarScenes' test vehicle
        The ego's footprint swept along the plan.
    """

    a_partial: float = 3.0
    a_full: float = 6.0
    latency: float = 0.2
    jerk: float = 20.0
    ttc_margin: float = 0.3
    partial_lead: float = 0.6
    warning_lead: float = 1.2
    warning_min: float = 1.7
    sample_dt: float = 0.05
    track_margin: float = 0.3
    grid_margin: float = 0.2
    min_age: int = 3
    min_moving: float = 0.2
    threat_cycles: int = 2
    release_factor: float = 1.5
    release_time: float = 0.5
    stop_speed: float = 0.1
    track_exclusion: float = 1.0
    moving_speed: float = 0.5
    lateral_gate: float = 2.71
    geometry: VehicleGeometry = DEFAULT_VEHICLE

    def __post_init__(self) -> None:
        for name in ("a_partial", "a_full", "jerk", "sample_dt", "release_factor"):
            positive_float(name, getattr(self, name))
        for name in ("latency", "ttc_margin", "partial_lead", "warning_lead", "warning_min",
                     "track_margin", "grid_margin", "release_time", "stop_speed",
                     "track_exclusion", "moving_speed", "lateral_gate"):
            positive_float(name, getattr(self, name), allow_zero=True)
        positive_int("min_age", self.min_age)
        if positive_float("min_moving", self.min_moving, allow_zero=True) > 1:
            raise ValueError(f"min_moving must be <= 1, got {self.min_moving}")
        positive_int("threat_cycles", self.threat_cycles)
        if self.a_partial > self.a_full:
            raise ValueError(f"a_partial ({self.a_partial}) must be <= a_full ({self.a_full})")
        if not isinstance(self.geometry, VehicleGeometry):
            raise TypeError(f"geometry must be a VehicleGeometry, got "
                            f"{type(self.geometry).__name__}")
        # the drive-tube geometry of SPEC 3 for this footprint (grid cells in the tube)
        object.__setattr__(self, "_tube", SaferadParams(vehicle=self.geometry))


def stopping_distance(v: float, a: float, latency: float, jerk: float) -> float:
    """Distance (m) to stop from speed ``v`` (m/s): ``latency`` s at ``v``, then the
    deceleration ramps at ``jerk`` (m/s^3) up to ``a`` (m/s^2) and holds (research note
    section 1b)."""
    v = abs(v)
    t_r = a / jerk
    if v <= a * t_r / 2:  # stops during the ramp: v(t) = v - jerk t^2 / 2
        t_s = math.sqrt(2 * v / jerk)
        return v * latency + v * t_s - jerk * t_s ** 3 / 6
    return v * latency + v * t_r - a * t_r * t_r / 6 + (v - a * t_r / 2) ** 2 / (2 * a)


def thresholds(v: float, p: AebParams) -> tuple[float, float, float]:
    """TTC thresholds (s) of warning, partial and full braking at ego speed ``v``."""
    v = abs(v)
    stop_time = stopping_distance(v, p.a_full, p.latency, p.jerk) / v if v > 1e-6 else \
        p.latency
    t_fb = stop_time + p.ttc_margin
    return max(t_fb + p.warning_lead, p.warning_min), t_fb + p.partial_lead, t_fb


def stage_for(ttc: float, th: tuple[float, float, float]) -> int:
    return FULL if ttc <= th[2] else PARTIAL if ttc <= th[1] else WARNING if ttc <= th[0] \
        else NONE


# -- conflicts --------------------------------------------------------------------------------
def footprint_samples(plan: Path, pose: tuple[float, float, float], sample_dt: float
                      ) -> tuple[np.ndarray, ...]:
    """Rear-axle poses (world) along the plan every ``sample_dt`` s from now (t = 0) to its
    horizon, linearly interpolated between states: ``t, x, y, yaw`` of shape (K,)."""
    t, tk = sample_times(len(plan), plan.dt, sample_dt)
    px, py, pyaw = pose
    x, y, yaw = _samples_kernel(t, tk, plan.states, px, py, pyaw, math.cos(pyaw),
                                math.sin(pyaw))
    return t, x, y, yaw


_SAMPLE_TIMES: dict[tuple[int, float, float], tuple[np.ndarray, np.ndarray]] = {}


def sample_times(n: int, dt: float, sample_dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and state times of a plan of ``n`` states ``dt`` apart, computed once
    per plan shape (read-only: they are shared)."""
    key = (n, dt, sample_dt)
    hit = _SAMPLE_TIMES.get(key)
    if hit is None:
        tk = dt * np.arange(n + 1)
        t = np.arange(0.0, tk[-1] + 1e-9, sample_dt)
        t.flags.writeable = tk.flags.writeable = False
        if len(_SAMPLE_TIMES) > 64:
            _SAMPLE_TIMES.clear()
        hit = _SAMPLE_TIMES[key] = (t, tk)
    return hit


@numba.njit(cache=True, nogil=True)
def _interp(v, xp, fp0, fp, col):
    """``np.interp(v, xp, [fp0, *fp[:, col]])`` for one ``v``, with numpy's arithmetic."""
    n = xp.shape[0]
    if v >= xp[n - 1]:
        return fp[n - 2, col]
    if v <= xp[0]:
        return fp0
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= v:
            lo = mid
        else:
            hi = mid
    a = fp0 if lo == 0 else fp[lo - 1, col]
    if v == xp[lo]:
        return a
    return (fp[lo, col] - a) / (xp[lo + 1] - xp[lo]) * (v - xp[lo]) + a


@numba.njit(cache=True, nogil=True)
def _samples_kernel(t, tk, states, px, py, pyaw, c, s):
    k = t.shape[0]
    x, y, yaw = np.empty(k), np.empty(k), np.empty(k)
    for i in range(k):
        xv = _interp(t[i], tk, 0.0, states, 0)
        yv = _interp(t[i], tk, 0.0, states, 1)
        x[i] = px + c * xv - s * yv
        y[i] = py + s * xv + c * yv
        yaw[i] = _interp(t[i], tk, 0.0, states, 5) + pyaw
    return x, y, yaw


@numba.njit(cache=True, nogil=True)
def _ego_boxes(ex, ey, eyaw, off):
    """The ego's box centre and axes per footprint sample: cos, sin, centre x, centre y."""
    k_n = ex.shape[0]
    ces, ses = np.empty(k_n), np.empty(k_n)
    cxs, cys = np.empty(k_n), np.empty(k_n)
    for k in range(k_n):
        ces[k], ses[k] = math.cos(eyaw[k]), math.sin(eyaw[k])
        cxs[k], cys[k] = ex[k] + off * ces[k], ey[k] + off * ses[k]
    return ces, ses, cxs, cys


@numba.njit(cache=True, nogil=True)
def _first_overlap(t, ces, ses, cxs, cys, ehl, ehw, e_r, tx, ty, tvx, tvy, th, thl, thw):
    """The first sample time at which one track's box (centre + velocity * t) overlaps the
    ego's box at that sample (separating axes); inf when never."""
    ct, st = math.cos(th), math.sin(th)
    t_r = math.sqrt(thl * thl + thw * thw)
    for k in range(t.shape[0]):
        ce, se = ces[k], ses[k]
        dx = tx + tvx * t[k] - cxs[k]
        dy = ty + tvy * t[k] - cys[k]
        if dx * dx + dy * dy > (e_r + t_r) ** 2:
            continue
        cd = abs(ce * ct + se * st)  # |cos| of the angle between the boxes
        sd = abs(se * ct - ce * st)
        # axes of the ego box
        if abs(dx * ce + dy * se) > ehl + thl * cd + thw * sd:
            continue
        if abs(-dx * se + dy * ce) > ehw + thl * sd + thw * cd:
            continue
        # axes of the track box
        if abs(dx * ct + dy * st) > thl + ehl * cd + ehw * sd:
            continue
        if abs(-dx * st + dy * ct) > thw + ehl * sd + ehw * cd:
            continue
        return t[k]
    return np.inf


def eligible_tracks(tracks: Tracks, p: AebParams) -> np.ndarray:
    """Which tracks the dynamic path brakes for (bool, (N,)): confirmed, at least
    ``min_age`` cycles old and moving by Doppler (``Tracks.moving >= min_moving``)."""
    return tracks.confirmed & (tracks.age >= p.min_age) & (tracks.moving >= p.min_moving)


@numba.njit(cache=True, nogil=True)
def eligible_ttc_kernel(t, ex, ey, eyaw, off, ehl, ehw, x, y, off_x, off_y, vx, vy, th, thl,
                        thw, eligible, v_lat, var_lat, lateral_gate, c, s):
    """Per track, the first sample time at which its box (centre + velocity * t) overlaps
    the ego's box at that sample (separating axes; the ego's box centre ``off`` ahead of
    the rear-axle poses ``ex, ey, eyaw``, half sizes ``ehl, ehw``); inf when never and for
    tracks not ``eligible`` (:func:`eligible_tracks`). Each track is predicted from its box
    centre ``x + off_x, y + off_y`` with its velocity less an implausible sideways part:
    where ``v_lat^2 < lateral_gate * var_lat`` (``v_lat`` along ``(-s, c)``; arrays of
    length 0: no gate), ``(vx + s v_lat, vy - c v_lat)`` (:class:`AebParams`
    ``lateral_gate``)."""
    n = x.shape[0]
    out = np.full(n, np.inf)
    gated = v_lat.shape[0] == n and n > 0
    e_r = math.sqrt(ehl * ehl + ehw * ehw)
    # the ego's box centre and axes per sample, once for all tracks
    ces, ses, cxs, cys = _ego_boxes(ex, ey, eyaw, off)
    for j in range(n):
        if not eligible[j]:
            continue
        tvx, tvy = vx[j], vy[j]
        if gated and v_lat[j] * v_lat[j] < lateral_gate * var_lat[j]:
            tvx, tvy = tvx + s * v_lat[j], tvy - c * v_lat[j]
        out[j] = _first_overlap(t, ces, ses, cxs, cys, ehl, ehw, e_r, x[j] + off_x[j],
                                y[j] + off_y[j], tvx, tvy, th[j], thl[j], thw[j])
    return out


@numba.njit(cache=True, nogil=True)
def corner_bbox(ex, ey, eyaw, d_front, d_rear, half_w):
    """Bounding box (x0, x1, y0, y1) of the footprint corners at rear-axle poses (world)."""
    x0 = y0 = np.inf
    x1 = y1 = -np.inf
    for k in range(ex.shape[0]):
        c, s = np.cos(eyaw[k]), np.sin(eyaw[k])
        for lx, ly in ((d_front, half_w), (d_front, -half_w), (-d_rear, -half_w),
                       (-d_rear, half_w)):
            px = ex[k] + c * lx - s * ly
            py = ey[k] + s * lx + c * ly
            x0, x1 = min(x0, px), max(x1, px)
            y0, y1 = min(y0, py), max(y1, py)
    return x0, x1, y0, y1


@numba.njit(cache=True, nogil=True)
def sweep_kernel(t, tk, states, px, py, pyaw, c, s, off, ehl, ehw, d_front, d_rear, half_w,
                 x, y, off_x, off_y, vx, vy, th, thl, thw, eligible, cov, lateral_gate):
    """One cycle's conflicts with tracks in one call: the footprint samples along the plan
    (``states`` every ``tk``, at ``t``; :func:`footprint_samples` with the pose ``px, py,
    pyaw``, ``c, s`` its cos and sin), the bounding box of their footprint corners
    (:func:`corner_bbox`, the unmargined footprint) and :func:`eligible_ttc_kernel` of the
    tracks with the sideways velocity and its variance from the covariances ``cov`` (N, 4,
    4; shape (0, 4, 4): no lateral gate) along ``(-s, c)``
    (:func:`agents.tracker.velocity_along_kernel`).
    Returns ``(x0, x1, y0, y1)``, ``ttc`` and the first track of the smallest finite TTC
    and that TTC (-1 and inf if none)."""
    ex, ey, eyaw = _samples_kernel(t, tk, states, px, py, pyaw, c, s)
    box = corner_bbox(ex, ey, eyaw, d_front, d_rear, half_w)
    n = x.shape[0]
    v_lat, var_lat = np.empty(0), np.empty(0)
    if cov.shape[0] == n and n > 0:
        v_lat, var_lat = velocity_along_kernel(vx, vy, cov, -s, c)
    ttc = eligible_ttc_kernel(t, ex, ey, eyaw, off, ehl, ehw, x, y, off_x, off_y, vx, vy, th,
                              thl, thw, eligible, v_lat, var_lat, lateral_gate, c, s)
    first, best = -1, np.inf
    for j in range(n):
        if ttc[j] < best:
            first, best = j, ttc[j]
    return box, ttc, first, best


def track_ttc(samples: tuple[np.ndarray, ...], tracks: Tracks, p: AebParams,
              vx: np.ndarray | None = None, vy: np.ndarray | None = None) -> np.ndarray:
    """TTC (s) of each track along the swept footprint ``samples`` (:func:`footprint_samples`),
    every track eligible, without the lateral gate; inf when no conflict. ``vx, vy``
    (world, m/s; default the tracks') are the velocities predicted. The planner's own call
    is :func:`sweep_kernel`; this is :func:`eligible_ttc_kernel` for one set of samples."""
    if not len(tracks):
        return np.empty(0)
    g = p.geometry
    t, ex, ey, eyaw = samples
    return eligible_ttc_kernel(
        t, ex, ey, eyaw, g.centre_offset, g.length / 2 + p.track_margin,
        g.width / 2 + p.track_margin, tracks.x, tracks.y, tracks.off_x, tracks.off_y,
        tracks.vx if vx is None else vx, tracks.vy if vy is None else vy, tracks.heading,
        tracks.half_length, tracks.half_width, np.ones(len(tracks), np.bool_), np.empty(0),
        np.empty(0), 0.0, 1.0, 0.0)


def cell_ttc(plan: Path, pose: tuple[float, float, float], cx: np.ndarray, cy: np.ndarray,
             p: AebParams) -> np.ndarray:
    """TTC (s) of grid cells at world ``cx, cy``: the plan time at which the leading edge
    reaches a cell in the drive tube; inf outside it."""
    if not cx.size:
        return np.empty(0)
    px, py, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = cx - px, cy - py
    geo = point_criticality(c * dx + s * dy, -s * dx + c * dy, plan, p._tube)
    inside = geo.in_scope & (geo.d_tube <= p.geometry.width / 2 + p.grid_margin)
    if not inside.any():
        return np.full(cx.shape, np.inf)
    # plan time at which the travelled arc reaches d_dist (rear-axle arc = leading-edge arc
    # on the straight; the tube's own geometry decides membership)
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(np.concatenate(([0.0], plan.x))),
                                                    np.diff(np.concatenate(([0.0], plan.y)))))))
    tk = plan.dt * np.arange(len(plan) + 1)
    d = geo.d_dist[inside]
    t_hit = np.where(d <= arc[-1], np.interp(d, arc, tk), np.inf) if arc[-1] > 0 else \
        np.where(d <= 0, 0.0, np.inf)
    out = np.full(cx.shape, np.inf)
    out[inside] = t_hit
    return out


@dataclass(frozen=True)
class BrakeEvent:
    """What started one brake event: the planner ``cycle`` (0-based), the ``source``
    (``"track"``, ``"grid"`` or ``"cluster"``), the track id (-1 if none) or grid cell
    (world cell index, None if none), the trigger's world position ``x, y`` (m) and
    velocity ``vx, vy`` (m/s), its TTC (s; NaN when the planner does not compute one) and
    the stage started."""

    cycle: int
    source: str
    track_id: int
    cell: tuple[int, int] | None
    x: float
    y: float
    vx: float
    vy: float
    ttc: float
    stage: str


@dataclass
class Decision:
    """The staging state between cycles and what this cycle decided."""

    stage: int = NONE  # active stage
    staged_cycles: int = 0  # consecutive cycles with a braking stage pending
    clear_for: float = 0.0  # s the release condition has held
    braking: bool = False
    ttc: float = math.inf  # smallest TTC this cycle, s


def decide(state: Decision, ttc: float, speed: float, dt: float, p: AebParams) -> bool:
    """Advance the staging with this cycle's smallest TTC; True when a brake event starts."""
    th = thresholds(speed, p)
    new = stage_for(ttc, th)
    state.ttc = ttc
    started = False
    stopped = state.braking and abs(speed) < p.stop_speed
    if new >= PARTIAL:
        state.staged_cycles += 1
    else:
        state.staged_cycles = 0
    if new >= state.stage:
        state.stage, state.clear_for = new, 0.0
    elif stopped:  # holds while any conflict is predicted, releases once clear
        state.clear_for = state.clear_for + dt if not math.isfinite(ttc) else 0.0
        if state.clear_for >= p.release_time - 1e-9:
            state.stage, state.clear_for = new, 0.0
    else:
        limit = p.release_factor * th[state.stage - 1] if state.stage >= WARNING else 0.0
        state.clear_for = state.clear_for + dt if ttc > limit else 0.0
        if state.clear_for >= p.release_time - 1e-9:
            state.stage, state.clear_for = new, 0.0
    if state.stage >= PARTIAL and not state.braking:
        if state.staged_cycles >= p.threat_cycles or ttc <= th[2] - 0.2:
            state.braking = started = True
    elif state.stage < PARTIAL:
        state.braking = False
    return started
