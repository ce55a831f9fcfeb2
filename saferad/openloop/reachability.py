"""Reachability ground truth for open-loop replay (SPEC 11): bend the plan toward a VRU.

Real data holds almost no critical scenes, so for every frame the plan is replaced by a
circular arc, tangent to the ego heading at the vehicle-frame origin, through the nearest
reachable VRU point ``p_reach``; ``B`` is that point and the points of its track near it.
With nothing reachable the plan is the current motion propagated (``Path.constant_motion``).

Everything is vectorised over a whole sequence's :class:`saferad.radarscenes.Frames`; the
only per-frame work left is building the :class:`saferad.Path` objects.

Decisions where SPEC 11 is silent:

- [decided] The profile starts from ``max(vx, 0)``: a reversing ego is treated as standing
  (the arc is always driven forward); the 30 km/h exclusion uses ``|vx|``.
- [decided] ``B`` takes the points of ``p_reach``'s track whose distance to it is strictly
  less than ``track_radius`` (the paper: "less than 2.0 m"); when ``p_reach`` has no track
  id (empty ``track_id``), ``B`` is ``p_reach`` alone.
- [decided] In the plan, ``a = a_long`` at states strictly before the end of the
  acceleration phase, else 0; the plan continues past ``p_reach`` at ``v_cap`` on the circle.
- [decided] Reachability is computed for every frame, also those above ``v0_limit``: those
  frames still run through the pipeline with their plan, but add nothing to the counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from saferad.path import Path
from saferad.radarscenes import VRU_LABELS, Frames
from saferad.units import KMH_PER_MPS
from saferad.vehicle import DEFAULT_VEHICLE


@dataclass(frozen=True)
class ReachabilityParams:
    """Parameters of the reachability ground truth (SPEC 11).

    Parameters
    ----------
    a_long : float, default 10.0
        Longitudinal acceleration of the critical profile, m/s^2.
    a_lat : float, default 8.0
        Lateral acceleration limit, m/s^2: ``v_cap <= sqrt(a_lat |r|)``.
    v_cap : float, default 8.5
        Domain speed cap of the profile, m/s.
    r_min : float, default 6.0
        Smallest feasible arc radius, m.
    horizon : float, default 3.0
        A candidate is reachable when covered within ``horizon`` s.
    n_states, dt : int, float, default 15, 0.2
        The plan's states and their spacing, s.
    track_radius : float, default 2.0
        Points of ``p_reach``'s track closer than this join ``B``, m.
    wheelbase : float, default 2.9 (:data:`saferad.vehicle.DEFAULT_VEHICLE`)
        ``L`` of the steering angle ``atan(L / r)``, m.
    v0_limit : float, default 30 km/h
        Frames with ``|vx|`` above are left out of the counts, m/s.
    candidate_labels : tuple of int, default (7, 8, 5)
        RadarScenes label ids that can be ``p_reach``.
    d_front : float, default 3.8 (:data:`saferad.vehicle.DEFAULT_VEHICLE`)
        Candidates need ``x > d_front`` (VF, m): in front of the bumper.
    straight_eps : float, default 1e-6
        ``|y|`` below this is a straight line, m.
    """

    a_long: float = 10.0
    a_lat: float = 8.0
    v_cap: float = 8.5
    r_min: float = 6.0
    horizon: float = 3.0
    n_states: int = 15
    dt: float = 0.2
    track_radius: float = 2.0
    wheelbase: float = DEFAULT_VEHICLE.wheelbase
    v0_limit: float = 30.0 / KMH_PER_MPS
    candidate_labels: tuple[int, ...] = field(default=tuple(int(v) for v in VRU_LABELS))
    d_front: float = DEFAULT_VEHICLE.d_front
    straight_eps: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("a_long", "a_lat", "v_cap", "r_min", "horizon", "dt", "track_radius",
                     "wheelbase", "v0_limit", "straight_eps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value <= 0:
                raise ValueError(f"ReachabilityParams.{name} must be a positive finite number, "
                                 f"got {value!r}")
            object.__setattr__(self, name, float(value))
        d = self.d_front
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d):
            raise ValueError(f"ReachabilityParams.d_front must be a finite number, got {d!r}")
        object.__setattr__(self, "d_front", float(d))
        n = self.n_states
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"ReachabilityParams.n_states must be an integer >= 1, got {n!r}")
        labels = self.candidate_labels
        if isinstance(labels, (str, bytes)) or not hasattr(labels, "__iter__"):
            raise ValueError(f"ReachabilityParams.candidate_labels must be a sequence of ints, "
                             f"got {labels!r}")
        labels = tuple(labels)
        if not labels or not all(isinstance(v, int) and not isinstance(v, bool) for v in labels):
            raise ValueError(f"ReachabilityParams.candidate_labels must be a non-empty sequence "
                             f"of ints, got {labels!r}")
        object.__setattr__(self, "candidate_labels", tuple(int(v) for v in labels))

    @property
    def times(self) -> np.ndarray:
        """``t_k = dt * k``, k = 1..n_states, s."""
        return self.dt * np.arange(1, self.n_states + 1)


# ------------------------------------------------------------------------------ geometry
def arc_through(x: np.ndarray, y: np.ndarray, params: ReachabilityParams
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc from the VF origin, tangent to x, through each point ``(x, y)`` (VF, m).

    Returns ``(r, s, ok)``: signed radius (m, ``inf`` for a straight line, positive = left),
    arc length to the point (m) and whether the arc is feasible (``|r| >= r_min`` and arc
    angle in ``(0, pi/2]``).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    straight = np.abs(y) < params.straight_eps
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(straight, np.inf, (x * x + y * y) / (2.0 * np.where(straight, 1.0, y)))
        ar = np.abs(r)
        theta = np.arctan2(x, np.sign(r) * (r - y))
        s = np.where(straight, x, ar * theta)
        ok = np.where(straight, x > 0.0,
                      (ar >= params.r_min) & (theta > 0.0) & (theta <= 0.5 * math.pi))
    return r, s, ok


def speed_cap(r: np.ndarray, params: ReachabilityParams) -> np.ndarray:
    """``v_cap = min(v_cap, sqrt(a_lat |r|))`` per arc, m/s (``v_cap`` when straight)."""
    with np.errstate(invalid="ignore"):
        return np.minimum(params.v_cap, np.sqrt(params.a_lat * np.abs(r)))


def time_to_cover(s: np.ndarray, v0: np.ndarray, vcap: np.ndarray, a_long: float
                  ) -> np.ndarray:
    """Time (s) for the profile (accelerate at ``a_long`` from ``v0`` to ``vcap``, hold) to
    cover ``s`` (m); needs ``0 <= v0 <= vcap``."""
    s, v0, vcap = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (s, v0, vcap)))
    t_acc = (vcap - v0) / a_long
    s_acc = (vcap * vcap - v0 * v0) / (2.0 * a_long)
    t_in = (np.sqrt(v0 * v0 + 2.0 * a_long * np.maximum(s, 0.0)) - v0) / a_long
    return np.where(s <= s_acc, t_in, t_acc + (s - s_acc) / vcap)


def profile_at(t: np.ndarray, v0: np.ndarray, vcap: np.ndarray, a_long: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance covered (m), speed (m/s) and acceleration (m/s^2) of the profile at ``t`` (s).

    Arrays broadcast: e.g. ``t`` shape (1, N) with ``v0, vcap`` shape (m, 1).
    """
    t, v0, vcap = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (t, v0, vcap)))
    t_acc = (vcap - v0) / a_long
    acc = t < t_acc
    s_acc = (vcap * vcap - v0 * v0) / (2.0 * a_long)
    dist = np.where(acc, v0 * t + 0.5 * a_long * t * t, s_acc + vcap * (t - t_acc))
    speed = np.where(acc, v0 + a_long * t, vcap)
    accel = np.where(acc, a_long, 0.0)
    return dist, speed, accel


def critical_plan_states(r: np.ndarray, v0: np.ndarray, params: ReachabilityParams
                         ) -> np.ndarray:
    """States ``[x, y, v, a, steer, yaw]`` of the critical plan on each arc, shape (m, N, 6).

    ``r`` (m, signed, ``inf`` = straight) and ``v0`` (m/s, ``0 <= v0 <= v_cap``) shape (m,).
    """
    r = np.asarray(r, dtype=np.float64)[:, None]
    v0 = np.asarray(v0, dtype=np.float64)[:, None]
    vcap = speed_cap(r, params)
    dist, speed, accel = profile_at(params.times[None, :], v0, vcap, params.a_long)
    straight = np.isinf(r)
    ar = np.where(straight, 1.0, np.abs(r))
    theta = dist / ar
    out = np.empty((r.shape[0], params.n_states, 6))
    out[..., 0] = np.where(straight, dist, ar * np.sin(theta))
    # r (1 - cos t) as 2 r sin^2(t/2): no cancellation on near-straight arcs
    out[..., 1] = np.where(straight, 0.0, 2.0 * np.sign(r) * ar * np.sin(0.5 * theta) ** 2)
    out[..., 2] = speed
    out[..., 3] = accel
    out[..., 4] = np.where(straight, 0.0, np.arctan(params.wheelbase / np.where(straight, 1, r)))
    out[..., 5] = np.where(straight, 0.0, np.sign(r) * theta)
    return out


def constant_motion_states(v0: np.ndarray, yaw_rate: np.ndarray, params: ReachabilityParams
                           ) -> np.ndarray:
    """``Path.constant_motion`` for many frames at once, shape (m, N, 6) (same formulas)."""
    v0 = np.asarray(v0, dtype=np.float64)[:, None]
    w = np.asarray(yaw_rate, dtype=np.float64)[:, None]
    t = params.times[None, :]
    straight = np.abs(w) < 1e-9
    ws = np.where(straight, 1.0, w)
    out = np.zeros((v0.shape[0], params.n_states, 6))
    out[..., 0] = np.where(straight, v0 * t, v0 * np.sin(ws * t) / ws)
    out[..., 1] = np.where(straight, 0.0, v0 * (1.0 - np.cos(ws * t)) / ws)
    out[..., 5] = np.where(straight, 0.0, ws * t)
    out[..., 2] = v0
    with np.errstate(divide="ignore", invalid="ignore"):
        steer = np.where(v0 != 0.0, np.arctan(params.wheelbase * w / v0), 0.0)
    out[..., 4] = steer
    return out


# ------------------------------------------------------------------------------ per frame
@dataclass(frozen=True)
class Reachability:
    """The ground truth of a whole sequence's frames.

    Frame arrays, shape (n_frames,): ``p_reach`` (point index into the frames' point arrays,
    -1 when nothing is reachable), ``radius`` (m, signed, ``inf`` straight, NaN without
    ``p_reach``), ``s_reach`` (arc length, m), ``t_coll`` (s), ``evaluated`` (``|vx| <=
    v0_limit``). ``B`` has shape (n_points,). ``states`` (n_frames, N, 6) is every frame's
    plan: the critical arc where ``p_reach >= 0``, else the current motion propagated.
    """

    p_reach: np.ndarray
    radius: np.ndarray
    s_reach: np.ndarray
    t_coll: np.ndarray
    evaluated: np.ndarray
    B: np.ndarray
    states: np.ndarray
    dt: float

    def path(self, i: int) -> Path:
        """The plan of frame ``i`` as a :class:`saferad.Path`."""
        return Path(self.states[i], dt=self.dt)

    @property
    def has_B(self) -> np.ndarray:
        return self.p_reach >= 0


def reachability(frames: Frames, params: ReachabilityParams | None = None) -> Reachability:
    """SPEC 11 for every frame of ``frames``: ``p_reach``, ``B`` and the plan."""
    params = ReachabilityParams() if params is None else params
    if not isinstance(params, ReachabilityParams):
        raise TypeError(f"params must be ReachabilityParams, got {type(params).__name__}")
    n_frames = len(frames)
    v0 = np.maximum(frames.vx, 0.0)

    cand = np.flatnonzero(np.isin(frames.label, params.candidate_labels)
                          & (frames.x > params.d_front))
    fc = frames.frame[cand]
    r, s, ok = arc_through(frames.x[cand], frames.y[cand], params)
    vcap = speed_cap(r, params)
    ok &= v0[fc] <= vcap
    t = np.full(cand.shape[0], np.inf)
    t[ok] = time_to_cover(s[ok], v0[fc][ok], vcap[ok], params.a_long)
    ok &= t <= params.horizon

    # smallest s per frame; lexsort is stable and cand is ascending: ties go to the lower index
    sel = np.flatnonzero(ok)
    order = sel[np.lexsort((s[sel], fc[sel]))]
    first = order[np.concatenate(([True], fc[order][1:] != fc[order][:-1]))] \
        if order.shape[0] else order
    p_reach = np.full(n_frames, -1, dtype=np.int64)
    radius = np.full(n_frames, np.nan)
    s_reach = np.full(n_frames, np.nan)
    t_coll = np.full(n_frames, np.nan)
    hit = fc[first]
    p_reach[hit] = cand[first]
    radius[hit], s_reach[hit], t_coll[hit] = r[first], s[first], t[first]

    # B: p_reach and the points of its track closer than track_radius, same frame
    pr = p_reach[frames.frame] if frames.n_points else np.empty(0, dtype=np.int64)
    has = pr >= 0
    prs = np.where(has, pr, 0)
    idx = np.arange(frames.n_points)
    if frames.n_points:
        near = np.hypot(frames.x - frames.x[prs], frames.y - frames.y[prs]) < params.track_radius
        same = (frames.track == frames.track[prs]) & (frames.track >= 0)
        B = has & ((idx == pr) | (same & near))
    else:
        B = np.zeros(0, dtype=bool)

    states = constant_motion_states(frames.vx, frames.yaw_rate, params)
    if hit.shape[0]:
        states[hit] = critical_plan_states(radius[hit], v0[hit], params)
    return Reachability(p_reach, radius, s_reach, t_coll, np.abs(frames.vx) <= params.v0_limit,
                        B, states, params.dt)
