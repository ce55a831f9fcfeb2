"""The kinematic bicycle step, against closed-form motion."""

from __future__ import annotations

import math

import pytest

from saferad.kinematics import advance


def test_exact_on_a_circle():
    # 5 m of arc on a 10 m circle from the origin heading +x
    x, y, yaw, v = advance(0.0, 0.0, 0.0, 5.0, 0.0, 0.1, 1.0)
    assert (x, y, yaw, v) == pytest.approx((10 * math.sin(0.5), 10 * (1 - math.cos(0.5)),
                                            0.5, 5.0))


def test_braking_through_zero_stops_there_in_both_directions():
    x, _, _, v = advance(0.0, 0.0, 0.0, 1.0, -4.0, 0.0, 1.0)
    assert v == 0.0 and x == pytest.approx(1.0 / 8.0)  # v^2 / (2 a)
    x, _, _, v = advance(0.0, 0.0, 0.0, -1.0, 4.0, 0.0, 1.0)
    assert v == 0.0 and x == pytest.approx(-1.0 / 8.0)


def test_speed_limit_ramp_then_hold():
    # from 1 m/s at 2 m/s^2 with a 2 m/s cap over 1 s: 0.5 s ramp (0.75 m), 0.5 s at 2 m/s
    x, _, _, v = advance(0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 1.0, v_hi=2.0)
    assert v == 2.0 and x == pytest.approx(0.75 + 1.0)


def test_speed_above_the_limit_without_acceleration_is_held():
    # 9 m/s against a 8.33 m/s limit, a = 0: nothing moves the speed (it used to divide by a)
    x, y, yaw, v = advance(0.0, 0.0, 0.0, 9.0, 0.0, 0.0, 0.5, 0.0, 30 / 3.6)
    assert (x, y, yaw, v) == (4.5, 0.0, 0.0, 9.0)
