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

import numpy as np

from agents.route import Route
from saferad import Path
from saferad.frames import unwrap_angles, world_to_vehicle
from saferad.kinematics import advance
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

    # -- the two controllers ----------------------------------------------------------------
    def steer(self, x: float, y: float, yaw: float, v: float, *, arc: float | None = None
              ) -> float:
        """Pure-pursuit steering angle (rad) from the rear axle to the lookahead point;
        ``arc``: ``route.project(x, y)`` when already known."""
        # (conditional expressions for the builtins max and min, with their results: a
        # plan calls both controllers 15 times)
        p, route = self.params, self.route
        ld = p.lookahead_time * abs(v)
        ld = ld if ld > p.lookahead_min else p.lookahead_min  # max(lookahead_min, ...)
        s = (route.project(x, y) if arc is None else arc) + ld
        gx, gy = route.point_at(s)
        reverse = route.reverse
        heading = yaw + (math.pi if reverse else 0.0)  # direction of motion
        dx, dy = gx - x, gy - y
        alpha = math.atan2(dy, dx) - heading
        dist = math.hypot(dx, dy)
        dist = 1e-6 if 1e-6 > dist else dist  # max(dist, 1e-6)
        delta = math.atan2(2.0 * p.wheelbase * math.sin(alpha), dist)
        if reverse:  # curvature of the motion is minus the body's when reversing
            delta = -delta
        lo, hi = -p.max_steer, p.max_steer
        delta = lo if lo > delta else delta
        return hi if hi < delta else delta  # min(max(delta, lo), hi)

    def nominal_accel(self, x: float, y: float, v: float, *, arc: float | None = None
                      ) -> float:
        """Acceleration (m/s^2, signed like the speed) towards the target speed, limited so
        the ego can still stop at the route's end with the comfortable deceleration;
        ``arc``: ``route.project(x, y)`` when already known."""
        p, route = self.params, self.route
        direction = -1.0 if route.reverse else 1.0  # route.direction
        remaining = route.length - (route.project(x, y) if arc is None else arc)
        remaining = remaining if remaining > 0.0 else 0.0  # max(0.0, remaining)
        u = v * direction  # speed along the direction of travel
        u_des = math.sqrt(2.0 * p.decel * remaining)
        u_des = u_des if u_des < self.target_speed else self.target_speed  # min(target, ..)
        a_u = (u_des - u) / p.speed_time_constant
        lo, hi = -2.0 * p.decel, p.accel
        a_u = lo if lo > a_u else a_u
        a_u = hi if hi < a_u else a_u  # min(max(a_u, lo), hi)
        return a_u * direction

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
        x0, y0, yaw0 = x, y, yaw
        project, steer, nominal_accel = self.route.project, self.steer, self.nominal_accel
        dt, wheelbase = p.dt, p.wheelbase
        rows = []  # (Python floats: numpy's per-call cost dominates on 15 states)
        for k in range(p.n_states):
            arc = project(x, y)
            delta = steer(x, y, yaw, v, arc=arc)
            if decel is None:
                a = nominal_accel(x, y, v, arc=arc)
            else:
                rate = decel
                if jerk is not None:  # mean deceleration over this step of the ramp
                    t_mid = (k + 0.5) * dt
                    rate = min(decel, decel_now + jerk * t_mid) if decel_now < decel else \
                        max(decel, decel_now - jerk * t_mid)
                a = -math.copysign(rate, v) if v != 0.0 else 0.0
            v_before = v
            x, y, yaw, v = advance(x, y, yaw, v, a, math.tan(delta) / wheelbase, dt)
            rows.append((x, y, v, (v - v_before) / dt, delta, yaw - yaw0))
        states = np.array(rows)
        # into the vehicle frame of the ego now
        states[:, 0], states[:, 1] = world_to_vehicle(states[:, 0], states[:, 1], (x0, y0, yaw0))
        states[:, 5] = unwrap_angles(states[:, 5].tolist())
        return Path(states, dt=dt, reversing=self.route.reverse)
