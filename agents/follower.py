"""Route following by pure pursuit, and the 15-state plan the follower intends to drive.

The ego model is the kinematic bicycle about the rear axle (:mod:`saferad.kinematics`, the
same as the simulator's). The plan is
that model rolled out with the follower's own controller for ``n_states`` steps of ``dt``,
expressed in the ego's current vehicle frame (``saferad.Path``); when the follower is told to
brake, the plan carries that deceleration down to a standstill.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np

from agents.route import Route, _point_at_kernel, _project_kernel
from saferad import Path
from saferad.kinematics import advance_kernel
from saferad.validation import finite_float, positive_float, positive_int
from saferad.vehicle import DEFAULT_VEHICLE


class EgoLike(Protocol):
    """What planners read of the ego: rear-axle pose (world, m, rad) and signed speed (m/s)."""

    x: float
    y: float
    yaw: float
    v: float


@dataclass(frozen=True)
class Command:
    """One control command: longitudinal acceleration (m/s^2, on the signed speed) and
    steering angle (rad, positive turns left)."""

    accel: float
    steer: float


@dataclass(frozen=True)
class FollowerParams:
    """Parameters of :class:`PathFollower`.

    Parameters
    ----------
    wheelbase : float, default 2.9
        m (SPEC 11's wheelbase; the episode sets the scenario ego's).
    max_steer : float, default 0.6
        Steering limit, rad (the simulator's ego).
    lookahead_min, lookahead_time : float, default 2.5, 0.6
        Pure-pursuit lookahead ``max(lookahead_min, lookahead_time * |v|)``, m and s.
    accel : float, default 1.0
        Comfortable acceleration towards the target speed, m/s^2.
    decel : float, default 1.5
        Comfortable deceleration used to stop at the end of the route, m/s^2.
    speed_time_constant : float, default 0.5
        Time constant of the speed controller, s.
    n_states, dt : int, float, default 15, 0.2
        The published plan: states and their spacing (SPEC 3), s.
    """

    wheelbase: float = DEFAULT_VEHICLE.wheelbase
    max_steer: float = 0.6
    lookahead_min: float = 2.5
    lookahead_time: float = 0.6
    accel: float = 1.0
    decel: float = 1.5
    speed_time_constant: float = 0.5
    n_states: int = 15
    dt: float = 0.2

    def __post_init__(self) -> None:
        for name in ("wheelbase", "max_steer", "lookahead_min", "accel", "decel",
                     "speed_time_constant", "dt"):
            positive_float(name, getattr(self, name))
        positive_float("lookahead_time", self.lookahead_time, allow_zero=True)
        positive_int("n_states", self.n_states)
        if self.max_steer >= math.pi / 2:
            raise ValueError(f"max_steer must be < pi/2, got {self.max_steer}")
        object.__setattr__(self, "_packed", np.array(
            [self.wheelbase, self.max_steer, self.lookahead_min, self.lookahead_time,
             self.accel, self.decel, self.speed_time_constant, self.dt]))


class PathFollower:
    """Drives ``route`` at ``target_speed`` (m/s, > 0, whatever the direction) and stops at
    its end."""

    def __init__(self, route: Route, target_speed: float,
                 params: FollowerParams | None = None) -> None:
        if not isinstance(route, Route):
            raise TypeError(f"route must be an agents.Route, got {type(route).__name__}")
        self.route = route
        self.target_speed = positive_float("target_speed", target_speed)
        self.params = params or FollowerParams()
        self._scalars = np.append(self.params._packed, [self.target_speed, route.length,
                                                        float(route.reverse)])

    # -- the two controllers ----------------------------------------------------------------
    def steer(self, x: float, y: float, yaw: float, v: float, *, arc: float | None = None
              ) -> float:
        """Pure-pursuit steering angle (rad) from the rear axle to the lookahead point
        ``max(lookahead_min, lookahead_time * |v|)`` m ahead along the route, within the
        steering lock; ``arc``: ``route.project(x, y)`` when already known."""
        x, y = float(x), float(y)
        arc = self.route.project(x, y) if arc is None else float(arc)
        return _steer_kernel(self.route.table, self._scalars, x, y, float(yaw), float(v), arc)

    def nominal_accel(self, x: float, y: float, v: float, *, arc: float | None = None
                      ) -> float:
        """Acceleration (m/s^2, signed like the speed) towards the target speed, limited so
        the ego can still stop at the route's end with the comfortable deceleration;
        ``arc``: ``route.project(x, y)`` when already known."""
        arc = self.route.project(x, y) if arc is None else float(arc)
        return _accel_kernel(self._scalars, float(v), arc)

    def command(self, ego: EgoLike) -> Command:
        """The follower's own command for the current ego state."""
        return Command(self.nominal_accel(ego.x, ego.y, ego.v),
                       self.steer(ego.x, ego.y, ego.yaw, ego.v))

    def goal_reached(self, ego: EgoLike, tolerance: float = 0.5) -> bool:
        """Within ``tolerance`` m of the route's end, or past it."""
        return self.route.length - self.route.project(ego.x, ego.y) <= tolerance

    # -- the plan ---------------------------------------------------------------------------
    def plan(self, ego: EgoLike, decel: float | None = None, *, decel_now: float | None = None,
             jerk: float | None = None) -> Path:
        """The plan from the current state (VF of the ego now, see :class:`saferad.Path`).

        With ``decel`` (m/s^2, > 0) the plan brakes to a standstill and stays there: at
        ``decel`` throughout, or, given the deceleration applied now (``decel_now``) and a
        ``jerk`` limit (m/s^3), ramping from one to the other as the brakes will. Otherwise
        it follows the nominal speed controller. The plan leads with the rear bumper on a
        reversing route, also once it has braked to a standstill.
        """
        p = self.params
        if decel is not None:
            decel = positive_float("decel", decel)
            if (decel_now is None) != (jerk is None):
                raise ValueError("decel_now and jerk go together")
            if jerk is not None:
                decel_now = positive_float("decel_now", decel_now, allow_zero=True)
                jerk = positive_float("jerk", jerk)
        x, y, yaw, v = (finite_float("ego.x", ego.x), finite_float("ego.y", ego.y),
                        finite_float("ego.yaw", ego.yaw), finite_float("ego.v", ego.v))
        mode = 0 if decel is None else 1 if jerk is None else 2
        # (numpy's cos and sin of the yaw, as world_to_vehicle takes them)
        states = _plan_kernel(self.route.table, self._scalars, p.n_states, x, y, yaw, v, mode,
                              0.0 if decel is None else decel,
                              0.0 if decel_now is None else decel_now,
                              0.0 if jerk is None else jerk, float(np.cos(yaw)),
                              float(np.sin(yaw)))
        return Path.trusted(states, p.dt, self.route.reverse)


# -- the controllers and the plan, compiled ---------------------------------------------------
# The follower's former Python (float arithmetic, math's functions, the builtins max / min)
# in numba, operation for operation, so its commands and plans are the Python's bit for bit
# (the reference of tests/agents/test_follower_kernel.py): the same float operations in the
# same order, max / min as the conditional expressions they are (the first argument unless
# the second is strictly larger / smaller), the libm functions CPython calls too, and
# CPython's math.hypot (which is not libm's) by _hypot_kernel; the plan's vehicle frame and
# unwrap as saferad.frames.world_to_vehicle and unwrap_angles compute them.

@numba.njit(cache=True, nogil=True)
def _two_prod(a, b):
    """``a * b`` as ``(p, e)`` with ``p + e`` exact (Veltkamp split; no fma needed)."""
    p = a * b
    t = 134217729.0 * a
    ah = t - (t - a)
    al = a - ah
    t = 134217729.0 * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@numba.njit(cache=True, nogil=True)
def _two_sum(a, b):
    """``a + b`` as ``(s, e)`` with ``s + e`` exact."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@numba.njit(cache=True, nogil=True)
def _hypot_kernel(x, y):
    """CPython's ``math.hypot(x, y)`` bit for bit (libm's ``hypot``, which numba calls, may
    be one ulp off): ``sqrt(x * x + y * y)`` correctly rounded, the sum of squares kept
    exactly as four floats and its rounded square root moved to the neighbour on the side
    of the true root, unless that lies near a midpoint, where CPython's own decides."""
    x, y = abs(x), abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if x < y:
        x, y = y, x
    if y == 0.0:
        return x
    scale = 1.0  # powers of two, exact, keep the squares clear of overflow and underflow
    if x > 2.0 ** 500:
        scale, x, y = 2.0 ** 600, x * 2.0 ** -600, y * 2.0 ** -600
    elif x < 2.0 ** -500:
        scale, x, y = 2.0 ** -600, x * 2.0 ** 600, y * 2.0 ** 600
    xx, xe = _two_prod(x, x)
    yy, ye = _two_prod(y, y)
    s, se = _two_sum(xx, yy)
    lo = se + xe + ye
    r = math.sqrt(s + lo)
    rr, re = _two_prod(r, r)
    d = (s - rr) + (lo - re)  # S - r^2, to a few ulps of S * 2^-104
    # (r +- u/2)^2 - S beyond tol: r or a neighbour is the correctly rounded root, which is
    # CPython's result; within tol (one call in ~2^27), the answer is CPython's own
    tol = s * 2.0 ** -80
    for side in (1.0, -1.0):  # the midpoint above r, then the one below
        nb_ = np.nextafter(r, math.inf if side > 0 else 0.0)
        u = abs(nb_ - r)
        gap = d - side * (r * u) - 0.25 * u * u  # S - (r +- u/2)^2
        if abs(gap) <= tol:
            return _cpython_hypot(x * scale, y * scale)
        if (gap > 0.0) if side > 0 else (gap < 0.0):
            return nb_ * scale
    return r * scale


@numba.njit(cache=True)
def _cpython_hypot(x, y):
    """CPython's ``math.hypot`` itself (the interpreter's, in object mode): for the legs
    whose square root lies next to a rounding midpoint, where CPython's algorithm (not
    correctly rounded on exact ties) decides."""
    with numba.objmode(h="float64"):
        h = math.hypot(x, y)
    return h


@numba.njit(cache=True, nogil=True)
def _steer_kernel(tab, sc, x, y, yaw, v, arc):
    """PathFollower.steer on the route's ``table`` and the follower's ``_scalars``, the
    ego's arc length ``arc`` known."""
    wheelbase, max_steer, la_min, la_time = sc[0], sc[1], sc[2], sc[3]
    reverse = sc[10] != 0.0
    ld = la_time * abs(v)
    ld = ld if ld > la_min else la_min  # max(lookahead_min, ...), as the builtin picks
    gx, gy = _point_at_kernel(tab, arc + ld)
    heading = yaw + (math.pi if reverse else 0.0)  # direction of motion
    dx, dy = gx - x, gy - y
    alpha = math.atan2(dy, dx) - heading
    dist = _hypot_kernel(dx, dy)
    dist = 1e-6 if 1e-6 > dist else dist  # max(dist, 1e-6)
    delta = math.atan2(2.0 * wheelbase * math.sin(alpha), dist)
    if reverse:  # curvature of the motion is minus the body's when reversing
        delta = -delta
    delta = -max_steer if -max_steer > delta else delta
    return max_steer if max_steer < delta else delta  # min(max(delta, lo), hi)


@numba.njit(cache=True, nogil=True)
def _accel_kernel(sc, v, arc):
    """PathFollower.nominal_accel on the follower's ``_scalars``, the ego's arc length
    ``arc`` known."""
    accel, comfort, tau = sc[4], sc[5], sc[6]
    target, length, reverse = sc[8], sc[9], sc[10] != 0.0
    direction = -1.0 if reverse else 1.0
    remaining = length - arc
    remaining = remaining if remaining > 0.0 else 0.0  # max(0.0, remaining)
    u = v * direction  # speed along the direction of travel
    u_des = math.sqrt(2.0 * comfort * remaining)
    u_des = u_des if u_des < target else target  # min(target, ...)
    a_u = (u_des - u) / tau
    lo = -2.0 * comfort
    a_u = lo if lo > a_u else a_u
    a_u = accel if accel < a_u else a_u  # min(max(a_u, lo), hi)
    return a_u * direction


@numba.njit(cache=True, nogil=True)
def _plan_kernel(tab, sc, n_states, x, y, yaw, v, mode, decel, decel_now, jerk, c, s):
    """The states ``(n_states, 6)`` of PathFollower.plan: ``sc`` the follower's
    ``_scalars`` (its params' ``_packed``, target speed, route length, reverse), ``mode`` 0
    nominal, 1 braking at ``decel``, 2 ramping from ``decel_now`` at ``jerk``; ``c, s`` the
    cosine and sine of ``yaw`` for the vehicle frame (world_to_vehicle's operations, then
    unwrap_angles' on the yaw column)."""
    wheelbase, dt = sc[0], sc[7]
    x0, y0, yaw0 = x, y, yaw
    out = np.empty((n_states, 6))
    for k in range(n_states):
        arc = _project_kernel(tab, x, y)
        delta = _steer_kernel(tab, sc, x, y, yaw, v, arc)
        if mode == 0:
            a = _accel_kernel(sc, v, arc)
        else:
            rate = decel
            if mode == 2:  # mean deceleration over this step of the ramp
                t_mid = (k + 0.5) * dt
                if decel_now < decel:
                    ramp = decel_now + jerk * t_mid
                    rate = ramp if ramp < decel else decel  # min(decel, ramp)
                else:
                    ramp = decel_now - jerk * t_mid
                    rate = ramp if ramp > decel else decel  # max(decel, ramp)
            a = -math.copysign(rate, v) if v != 0.0 else 0.0
        v_before = v
        x, y, yaw, v = advance_kernel(x, y, yaw, v, a, math.tan(delta) / wheelbase, dt,
                                      -math.inf, math.inf)
        out[k, 0], out[k, 1], out[k, 2] = x, y, v
        out[k, 3], out[k, 4], out[k, 5] = (v - v_before) / dt, delta, yaw - yaw0
    total = 0.0
    prev = out[0, 5]
    for k in range(n_states):
        ddx, ddy = out[k, 0] - x0, out[k, 1] - y0
        out[k, 0], out[k, 1] = c * ddx + s * ddy, -s * ddx + c * ddy
        if k:  # unwrap_angles, with the yaws before the correction
            a = out[k, 5]
            dd = a - prev
            wrapped = (dd + math.pi) % (2.0 * math.pi) - math.pi
            if wrapped == -math.pi and dd > 0:
                wrapped = math.pi
            step = 0.0 if abs(dd) < math.pi else wrapped - dd
            total = step if k == 1 else total + step
            out[k, 5] = a + total
            prev = a
    return out
