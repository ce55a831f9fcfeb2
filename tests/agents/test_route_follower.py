"""Route geometry, pure pursuit and the published plan, against hand-derived values."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from agents import FollowerParams, PathFollower, Route
from saferad.kinematics import advance


def ego(x=0.0, y=0.0, yaw=0.0, v=0.0):
    return SimpleNamespace(x=x, y=y, yaw=yaw, v=v)


def test_route_projection_and_points():
    r = Route([[0, 0], [10, 0], [10, 10]])
    assert r.length == 20.0
    assert r.project(5.0, 1.0) == pytest.approx(5.0)
    assert r.project(11.0, 4.0) == pytest.approx(14.0)
    assert r.project(-3.0, 0.5) == pytest.approx(-3.0)  # before the start, extended
    assert r.project(10.0, 13.0) == pytest.approx(23.0)  # past the end, extended
    assert r.point_at(15.0) == pytest.approx((10.0, 5.0))
    assert r.point_at(25.0) == pytest.approx((10.0, 15.0))
    assert r.heading_at(15.0) == pytest.approx(math.pi / 2)
    with pytest.raises(ValueError, match="two distinct points"):
        Route([[1, 1], [1, 1]])
    with pytest.raises(ValueError, match=r"shape \(M, 2\)"):
        Route([[1, 1, 1]])


def test_pure_pursuit_steers_back_onto_the_route():
    f = PathFollower(Route.straight((0, 0), 0.0, 50), 4.0)
    assert f.steer(0.0, 0.0, 0.0, 4.0) == pytest.approx(0.0)
    assert f.steer(0.0, -1.0, 0.0, 4.0) > 0  # right of the route -> steer left
    assert f.steer(0.0, 1.0, 0.0, 4.0) < 0
    # hand value: lookahead 2.5 m at v = 4 (0.6 * 4 = 2.4 < 2.5), goal (2.5, 0) from (0, -0.3)
    alpha = math.atan2(0.3, 2.5)
    expected = math.atan2(2 * 2.9 * math.sin(alpha), math.hypot(2.5, 0.3))
    assert f.steer(0.0, -0.3, 0.0, 4.0) == pytest.approx(expected)
    assert f.steer(0.0, -1.0, 0.0, 4.0) == 0.6  # 0.675 rad clipped to the steering lock


def test_pure_pursuit_in_reverse():
    # reversing along -x from the origin, ego facing +x; ego is left of the route (y = +1):
    # the rear must swing right, i.e. the body turns so that yaw increases -> steer > 0? The
    # motion heading is pi; the goal (-2.5, 0) lies to the motion's left (alpha > 0), so
    # the motion curves left, which when reversing needs the wheels turned right (< 0)
    f = PathFollower(Route.straight((0, 0), math.pi, 30, reverse=True), 1.5)
    delta = f.steer(0.0, 1.0, 0.0, -1.5)
    assert delta < 0
    # check by integration: a short reverse step with this steer reduces |y|
    x, y, yaw, v = advance(0.0, 1.0, 0.0, -1.5, 0.0, math.tan(delta) / 2.9, 0.5)
    x, y, yaw, v = advance(x, y, yaw, v, 0.0, math.tan(delta) / 2.9, 0.5)
    assert abs(y) < 1.0


def test_plan_at_cruise_on_a_straight_route():
    f = PathFollower(Route.straight((5, 2), 0.3, 200), 4.0)
    start = ego(5.0, 2.0, 0.3, 4.0)
    p = f.plan(start)
    assert len(p) == 15 and p.dt == 0.2
    t = 0.2 * np.arange(1, 16)
    np.testing.assert_allclose(p.x, 4.0 * t, atol=1e-9)  # vehicle frame: straight ahead
    np.testing.assert_allclose(p.y, 0.0, atol=1e-9)
    np.testing.assert_allclose(p.v, 4.0)
    np.testing.assert_allclose(p.yaw, 0.0, atol=1e-12)


def test_braking_plan_decelerates_to_a_standstill_and_stays():
    f = PathFollower(Route.straight((0, 0), 0.0, 200), 4.0)
    p = f.plan(ego(v=4.0), decel=3.0)
    t = 0.2 * np.arange(1, 16)
    np.testing.assert_allclose(p.v, np.maximum(0.0, 4.0 - 3.0 * t), atol=1e-12)
    # distance: 4 t - 1.5 t^2 until the stop at t = 4/3 s, then 16/6 = 2.667 m
    expected = np.where(t < 4 / 3, 4 * t - 1.5 * t**2, 16 / 6)
    np.testing.assert_allclose(p.x, expected, atol=1e-9)
    assert p.a[0] == pytest.approx(-3.0) and p.a[-1] == 0.0


def test_nominal_speed_stops_at_the_route_end():
    f = PathFollower(Route.straight((0, 0), 0.0, 10), 4.0, FollowerParams(decel=1.5))
    # 2 m before the end: may go at most sqrt(2 * 1.5 * 2) = 2.45 m/s -> decelerate
    assert f.nominal_accel(8.0, 0.0, 4.0) < 0
    assert f.nominal_accel(0.0, 0.0, 0.0) == pytest.approx(1.0)  # accel limit
    assert f.goal_reached(ego(9.6, 0.0)) and not f.goal_reached(ego(5.0, 0.0))


def test_reverse_plan_has_negative_speeds_and_leads_backwards():
    f = PathFollower(Route.straight((0, 0), math.pi, 30, reverse=True), 1.5)
    p = f.plan(ego(v=-1.5))
    assert p.reversing and np.all(p.v < 0)
    assert np.all(np.diff(p.x) < 0)  # moving backwards in its own frame


def test_params_validation():
    with pytest.raises(ValueError, match="max_steer must be < pi/2"):
        FollowerParams(max_steer=2.0)
    with pytest.raises(ValueError, match="target_speed must be positive"):
        PathFollower(Route.straight((0, 0), 0, 5), 0.0)
