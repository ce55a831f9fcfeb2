"""The follower's compiled controllers and plan equal their plain-Python reference (the
follower's code before it was compiled) bit for bit, and the compiled hypot and motion model
equal CPython's math.hypot and saferad.kinematics.advance."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numba
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_route_scalar import ref_point_at, ref_project

from agents import Route
from agents.follower import PathFollower, _hypot_kernel
from saferad.frames import unwrap_angles, world_to_vehicle
from saferad.kinematics import advance, advance_kernel


def ref_steer(f: PathFollower, x, y, yaw, v, arc):
    p, route = f.params, f.route
    ld = max(p.lookahead_min, p.lookahead_time * abs(v))
    gx, gy = ref_point_at(route, arc + ld)
    heading = yaw + (math.pi if route.reverse else 0.0)
    dx, dy = gx - x, gy - y
    alpha = math.atan2(dy, dx) - heading
    dist = max(math.hypot(dx, dy), 1e-6)
    delta = math.atan2(2.0 * p.wheelbase * math.sin(alpha), dist)
    if route.reverse:
        delta = -delta
    return min(max(delta, -p.max_steer), p.max_steer)


def ref_accel(f: PathFollower, v, arc):
    p, route = f.params, f.route
    direction = route.direction
    remaining = max(0.0, route.length - arc)
    u_des = min(f.target_speed, math.sqrt(2.0 * p.decel * remaining))
    a_u = min(max((u_des - v * direction) / p.speed_time_constant, -2.0 * p.decel), p.accel)
    return a_u * direction


def ref_plan(f: PathFollower, ego, decel=None, decel_now=None, jerk=None) -> np.ndarray:
    """PathFollower.plan's states as the follower computed them in Python."""
    p = f.params
    x, y, yaw, v = float(ego.x), float(ego.y), float(ego.yaw), float(ego.v)
    x0, y0, yaw0 = x, y, yaw
    rows = []
    for k in range(p.n_states):
        arc = ref_project(f.route, x, y)
        delta = ref_steer(f, x, y, yaw, v, arc)
        if decel is None:
            a = ref_accel(f, v, arc)
        else:
            rate = decel
            if jerk is not None:
                t_mid = (k + 0.5) * p.dt
                rate = min(decel, decel_now + jerk * t_mid) if decel_now < decel else \
                    max(decel, decel_now - jerk * t_mid)
            a = -math.copysign(rate, v) if v != 0.0 else 0.0
        v_before = v
        x, y, yaw, v = advance(x, y, yaw, v, a, math.tan(delta) / p.wheelbase, p.dt)
        rows.append((x, y, v, (v - v_before) / p.dt, delta, yaw - yaw0))
    states = np.array(rows)
    states[:, 0], states[:, 1] = world_to_vehicle(states[:, 0], states[:, 1], (x0, y0, yaw0))
    states[:, 5] = unwrap_angles(states[:, 5].tolist())
    return states


@numba.njit  # not cached: numba would not see a change of _hypot_kernel
def _hypots(a, b):
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = _hypot_kernel(a[i], b[i])
    return out


def test_hypot_kernel_is_cpythons_math_hypot() -> None:
    rng = np.random.default_rng(15)
    n = 200_000
    a = rng.uniform(-60.0, 60.0, n)
    cases = [
        (a, rng.uniform(-60.0, 60.0, n)),
        (a, a * 10.0 ** rng.uniform(-12.0, 0.0, n)),  # very unequal legs
        # decimal legs in 3:4 and 5:12 ratios: many exact ties between two floats, which
        # CPython rounds to even
        (np.round(a, 2), np.round(np.round(a, 2) * rng.choice([0.75, 4 / 3, 5 / 12], n), 2)),
        (rng.integers(-5000, 5000, n).astype(float), rng.integers(-5000, 5000, n).astype(float)),
        (10.0 ** rng.uniform(-300.0, 300.0, n), -(10.0 ** rng.uniform(-300.0, 300.0, n))),
    ]
    for x, y in cases:
        want = np.array([math.hypot(p, q) for p, q in zip(x.tolist(), y.tolist(), strict=True)])
        assert np.array_equal(_hypots(x, y), want)
    special = [(0.0, 0.0), (-0.0, 3.0), (3.0, 4.0), (math.inf, math.nan), (math.nan, 1.0),
               (1e308, 1e308), (5e-324, 5e-324), (-2.5, 0.0)]
    for p, q in special:
        got, want = _hypot_kernel(p, q), math.hypot(p, q)
        assert got == want or (math.isnan(got) and math.isnan(want))


finite = st.floats(-30.0, 30.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(finite, finite, st.floats(-4.0, 4.0), st.floats(-3.0, 3.0), st.floats(-4.0, 4.0),
       st.floats(-0.5, 0.5), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_advance_kernel_is_advance(x, y, yaw, v, a, kappa, h, lo, hi) -> None:
    for v_lo, v_hi in ((-math.inf, math.inf), (min(lo, hi) - 1.0, max(lo, hi) + 1.0)):
        assert advance_kernel(x, y, yaw, v, a, kappa, h, v_lo, v_hi) == \
            advance(x, y, yaw, v, a, kappa, h, v_lo, v_hi)


point = st.tuples(finite, finite)


@settings(max_examples=200, deadline=None)
@given(st.lists(point, min_size=2, max_size=7), st.booleans(), st.floats(0.3, 6.0),
       point, st.floats(-4.0, 4.0), st.floats(-3.0, 3.0), st.floats(0.1, 6.0),
       st.floats(0.0, 6.0), st.floats(0.5, 30.0))
def test_compiled_plan_is_the_python_reference(points, reverse, speed, xy, yaw, v, decel,
                                               decel_now, jerk) -> None:
    try:
        route = Route(points, reverse=reverse)
    except ValueError:
        return
    f = PathFollower(route, speed)
    ego = SimpleNamespace(x=route.points[0, 0] + xy[0] / 10, y=route.points[0, 1] + xy[1] / 10,
                          yaw=yaw, v=v)
    arc = ref_project(route, ego.x, ego.y)
    assert f.route.project(ego.x, ego.y) == arc
    assert f.steer(ego.x, ego.y, yaw, v) == ref_steer(f, ego.x, ego.y, yaw, v, arc)
    assert f.nominal_accel(ego.x, ego.y, v) == ref_accel(f, v, arc)
    for kw in ({}, {"decel": decel}, {"decel": decel, "decel_now": decel_now, "jerk": jerk}):
        got = f.plan(ego, **kw)
        assert np.array_equal(got.states, ref_plan(f, ego, **kw))
        assert (got.dt, got.reversing) == (f.params.dt, route.reverse)
        assert not got.states.flags.writeable
