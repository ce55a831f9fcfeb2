from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim import CYCLIST, PEDESTRIAN, VRU, ActorSet, SpeedProfile, TargetClass


def test_walk_profile_by_hand():
    # 10 m at 1 m/s with 1 m/s^2: ramp 1 s (0.5 m), cruise 9 s, brake 1 s (0.5 m)
    prof = SpeedProfile.walk(1.0, 10.0, t_start=2.0, accel=1.0)
    assert prof.times == (2.0, 3.0, 12.0, 13.0)
    assert prof.speeds == (0.0, 1.0, 1.0, 0.0)
    vru = VRU(PEDESTRIAN, ((0.0, 0.0), (10.0, 0.0)), prof)
    st = ActorSet([vru]).states(np.array([0.0, 2.5, 3.0, 7.0, 12.5, 13.0, 50.0]))
    np.testing.assert_allclose(st.x[:, 0], [0.0, 0.125, 0.5, 4.5, 9.5 + 0.375, 10.0, 10.0])
    np.testing.assert_allclose(st.speed[:, 0], [0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(st.vx[:, 0], st.speed[:, 0])
    np.testing.assert_allclose(st.vy[:, 0], 0.0, atol=1e-12)


def test_stop_wait_go_times():
    # stop at 4 m: ramp 1 s (0.5 m), cruise 3 s, brake 1 s (0.5 m) -> arrives t = 5,
    # waits until 7, then ramps again
    vru = VRU.walking(PEDESTRIAN, [(0, 0), (10, 0)], 1.0, stops=[(4.0, 2.0)])
    st = ActorSet([vru]).states(np.array([5.0, 6.0, 7.0, 7.5]))
    np.testing.assert_allclose(st.x[:, 0], [4.0, 4.0, 4.0, 4.125])
    np.testing.assert_allclose(st.speed[:, 0], [0.0, 0.0, 0.0, 0.5])


def test_short_leg_is_a_triangle():
    # 1 m at 2 m/s, accel 1: never reaches 2 m/s; peak sqrt(d a) = 1 m/s after 1 s
    prof = SpeedProfile.walk(2.0, 1.0, accel=1.0)
    assert prof.speeds == (0.0, 1.0, 0.0)
    assert prof.times == (0.0, 1.0, 2.0)


def test_polyline_corner_and_heading():
    vru = VRU(CYCLIST, ((0.0, 0.0), (3.0, 0.0), (3.0, 4.0)), SpeedProfile((0.0,), (1.0,)))
    st = ActorSet([vru]).states(np.array([1.0, 5.0, 100.0]))
    np.testing.assert_allclose(st.x[:, 0], [1.0, 3.0, 3.0])
    np.testing.assert_allclose(st.y[:, 0], [0.0, 2.0, 4.0])
    np.testing.assert_allclose(st.heading[:, 0], [0.0, np.pi / 2, np.pi / 2])
    np.testing.assert_allclose(st.speed[:, 0], [1.0, 1.0, 0.0])  # path used up


def test_many_actors_evaluated_together_match_one_by_one():
    a = VRU.walking(PEDESTRIAN, [(0, 0), (5, 5), (9, 0)], 1.3, t_start=1.0, stops=[(3.0, 1.0)])
    b = VRU.walking(CYCLIST, [(20, 1), (-20, 1)], 4.0, accel=1.5)
    t = np.linspace(0, 20, 41)
    both = ActorSet([a, b]).states(t)
    for i, v in enumerate((a, b)):
        one = ActorSet([v]).states(t)
        np.testing.assert_allclose(both.x[:, i], one.x[:, 0])
        np.testing.assert_allclose(both.y[:, i], one.y[:, 0])
    assert both.x.shape == (41, 2)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.3, 5.0), st.floats(0.2, 3.0), st.floats(1.0, 40.0),
       st.lists(st.tuples(st.floats(0.05, 0.95), st.floats(0.0, 3.0)), max_size=3))
def test_profile_covers_the_path_monotonically(speed, accel, length, stops):
    marks = sorted({round(f * length, 6) for f, _ in stops})
    stops = [(s, w) for s, (_, w) in zip(marks, stops, strict=False) if 0 < s < length]
    vru = VRU.walking(PEDESTRIAN, [(0, 0), (length, 0)], speed, accel=accel, stops=stops)
    end = vru.profile.times[-1]
    st = ActorSet([vru]).states(np.linspace(0, end + 1, 400))
    s = st.s[:, 0]
    assert np.all(np.diff(s) >= -1e-9)
    assert abs(s[-1] - length) < 1e-6
    assert np.all(st.speed[:, 0] <= speed + 1e-9)
    for s_stop, _ in stops:  # every stop position is actually reached
        assert np.min(np.abs(s - s_stop)) < speed * (end + 1) / 399 + 1e-6


def test_bad_inputs_are_clear():
    with pytest.raises(ValueError, match="strictly increasing"):
        SpeedProfile((1.0, 1.0), (0.0, 1.0))
    with pytest.raises(ValueError, match="speeds must be >= 0"):
        SpeedProfile((0.0,), (-1.0,))
    with pytest.raises(ValueError, match="waypoints must have shape"):
        VRU(PEDESTRIAN, ((0.0, 0.0),), SpeedProfile((0.0,), (1.0,)))
    with pytest.raises(ValueError, match="consecutive waypoints must differ"):
        VRU(PEDESTRIAN, ((0.0, 0.0), (0.0, 0.0)), SpeedProfile((0.0,), (1.0,)))
    with pytest.raises(ValueError, match="stop"):
        SpeedProfile.walk(1.0, 5.0, stops=[(6.0, 1.0)])
    with pytest.raises(ValueError, match="swerling must be 0, 1 or 3"):
        TargetClass("x", 7, 1, 1, 1, 0, 1, (-1, 1), 2, 1.0)


def test_speed_profile_time_at_inverts_the_distance():
    p = SpeedProfile.walk(1.5, 12.0, t_start=0.7, accel=0.8, stops=[(5.0, 1.2)])
    vru = VRU(PEDESTRIAN, ((0.0, 0.0), (12.0, 0.0)), p)
    t = np.linspace(0.0, 15.0, 3001)
    s = ActorSet((vru,)).states(t).s[:, 0]
    for target in (0.3, 2.0, 4.999, 5.0 + 1e-6, 7.5, 11.9):
        t_hit = p.time_at(target)
        # the first grid time at or past the target distance is within one grid step
        first = t[np.argmax(s >= target - 1e-9)]
        assert abs(first - t_hit) <= 0.0051
    with pytest.raises(ValueError, match="never covers"):
        p.time_at(12.5)
