"""Reachability ground truth (SPEC 11), against values derived by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rs_fixtures import PEDESTRIAN, Pt, frames_of

from saferad import Path
from saferad.openloop.reachability import (
    ReachabilityParams,
    arc_through,
    constant_motion_states,
    critical_plan_states,
    profile_at,
    reachability,
    speed_cap,
    time_to_cover,
)

P = ReachabilityParams()
CAR = 0


def test_params_defaults_and_validation():
    assert (P.a_long, P.a_lat, P.v_cap, P.r_min, P.horizon) == (10.0, 8.0, 8.5, 6.0, 3.0)
    assert (P.track_radius, P.wheelbase, P.candidate_labels, P.d_front) == (2.0, 2.9, (7, 8, 5),
                                                                            3.8)
    assert P.v0_limit == pytest.approx(30 / 3.6)
    np.testing.assert_allclose(P.times, 0.2 * np.arange(1, 16))
    with pytest.raises(ValueError, match="a_long"):
        ReachabilityParams(a_long=0.0)
    with pytest.raises(ValueError, match="n_states"):
        ReachabilityParams(n_states=0)
    with pytest.raises(ValueError, match="candidate_labels"):
        ReachabilityParams(candidate_labels=())


def test_arc_through_hand_values():
    x = np.array([6.0, 6.0, 8.0, 5.0, 6.0, 10.0, 10.0])
    y = np.array([2.0, -2.0, 8.0, 8.0, 7.0, 0.0, 5e-7])
    r, s, ok = arc_through(x, y, P)
    # (6, 2): r = 40/4 = 10, theta = atan2(6, 10 - 2) = atan2(6, 8) = 0.6435 rad, s = 6.435
    # (6,-2): mirror, r = -10; (8, 8): r = 128/16 = 8, theta = atan2(8, 0) = pi/2 (allowed)
    # (5, 8): r = 89/16 = 5.5625 < 6 rejected; (6, 7): r = 85/14, theta = atan2(6, -0.93) > pi/2
    # (10, 0) and |y| < 1e-6: straight, s = x
    np.testing.assert_allclose(r[:5], [10.0, -10.0, 8.0, 89 / 16, 85 / 14])
    assert np.isinf(r[5]) and np.isinf(r[6])
    np.testing.assert_allclose(s[[0, 1, 2, 5, 6]], [10 * math.atan2(6, 8), 10 * math.atan2(6, 8),
                                                    4 * math.pi, 10.0, 10.0])
    assert ok.tolist() == [True, True, True, False, False, True, True]


@settings(deadline=None)  # shared, loaded CI machines: no per-example deadline
@given(st.floats(3.9, 40.0), st.floats(-30.0, 30.0))
def test_arc_passes_through_the_point(x, y):
    r, s, ok = arc_through(np.array([x]), np.array([y]), P)
    if not ok[0] or np.isinf(r[0]):
        return
    theta = s[0] / abs(r[0])
    assert abs(r[0]) * math.sin(theta) == pytest.approx(x, abs=1e-9)
    assert 2 * r[0] * math.sin(theta / 2) ** 2 == pytest.approx(y, abs=1e-9)  # = r (1 - cos)


def test_speed_cap():
    # sqrt(8 * 10) = 8.94 > 8.5; sqrt(8 * 6.25) = sqrt(50); straight: 8.5
    np.testing.assert_allclose(speed_cap(np.array([10.0, 6.25, np.inf]), P),
                               [8.5, math.sqrt(50), 8.5])


def test_time_to_cover_hand_values():
    s = np.array([10.0, 2.0, 20.0, 30.0])
    v0 = np.array([2.0, 2.0, 0.0, 0.0])
    # v0 = 2: t_acc = 0.65 s, s_acc = (8.5^2 - 4) / 20 = 3.4125 m -> 0.65 + 6.5875 / 8.5 = 1.425
    # s = 2 inside the ramp: 2 = 2t + 5t^2 -> t = (-2 + sqrt(44)) / 10
    # v0 = 0: t_acc = 0.85, s_acc = 3.6125 -> 0.85 + 16.3875 / 8.5 and 0.85 + 26.3875 / 8.5
    np.testing.assert_allclose(time_to_cover(s, v0, 8.5, 10.0),
                               [1.425, (-2 + math.sqrt(44)) / 10, 0.85 + 16.3875 / 8.5,
                                0.85 + 26.3875 / 8.5])


@settings(deadline=None)  # shared, loaded CI machines: no per-example deadline
@given(st.floats(0.0, 8.5), st.floats(0.0, 3.0))
def test_time_to_cover_inverts_the_profile(v0, t):
    dist, _, _ = profile_at(np.array([t]), np.array([v0]), np.array([8.5]), 10.0)
    assert time_to_cover(dist, np.array([v0]), 8.5, 10.0)[0] == pytest.approx(t, abs=1e-9)


def test_critical_plan_straight_from_2_mps():
    st_ = critical_plan_states(np.array([np.inf]), np.array([2.0]), P)[0]
    # t = 0.2: x = 0.4 + 5 * 0.04 = 0.6, v = 4; t = 0.6: x = 1.2 + 1.8 = 3.0, v = 8;
    # t = 0.8 > t_acc = 0.65: x = 3.4125 + 8.5 * 0.15 = 4.6875; t = 3: 3.4125 + 8.5 * 2.35
    np.testing.assert_allclose(st_[[0, 2, 3, 14], 0], [0.6, 3.0, 4.6875, 23.3875])
    np.testing.assert_allclose(st_[[0, 2, 3, 14], 2], [4.0, 8.0, 8.5, 8.5])
    np.testing.assert_allclose(st_[[0, 2, 3, 14], 3], [10.0, 10.0, 0.0, 0.0])
    assert np.all(st_[:, [1, 4, 5]] == 0.0)


def test_critical_plan_on_a_circle_reaches_the_point():
    st_ = critical_plan_states(np.array([10.0, -10.0]), np.array([0.0, 0.0]), P)
    # t = 0.2 from rest: dist 0.2, theta 0.02: x = 10 sin 0.02, y = 10 (1 - cos 0.02)
    np.testing.assert_allclose(st_[0, 0], [10 * math.sin(0.02), 10 * (1 - math.cos(0.02)), 2.0,
                                           10.0, math.atan(0.29), 0.02])
    np.testing.assert_allclose(st_[1, 0], [10 * math.sin(0.02), -10 * (1 - math.cos(0.02)), 2.0,
                                           10.0, -math.atan(0.29), -0.02])
    # the circle through (6, 2): every state lies on x^2 + (y - 10)^2 = 100
    np.testing.assert_allclose(st_[0, :, 0] ** 2 + (st_[0, :, 1] - 10) ** 2, 100.0)


@pytest.mark.parametrize("v0, w", [(3.0, 0.0), (3.0, 0.2), (0.0, 0.1), (-1.5, -0.3),
                                   (5.0, 1e-10)])
def test_constant_motion_states_equal_path_constant_motion(v0, w):
    ours = constant_motion_states(np.array([v0]), np.array([w]), P)[0]
    np.testing.assert_allclose(ours, Path.constant_motion(v0, w).states, atol=1e-12)


def ped(x, y, track=b"t1"):
    return Pt(x, y, label=PEDESTRIAN, track=track)


def test_reachability_selection_B_and_plans():
    clouds = [
        # frame 0, v0 = 0: (10, 0) straight s = 10; (6, 2) s = 6.435 is the nearest -> p_reach
        # (index 1); (3, 0) is behind the bumper (x <= 3.8); (6.5, 2.5) same track at 0.71 m
        # joins B; (6, 4.5) same track at 2.5 m does not; untracked static (6.2, 2.1) and a car
        # are never B
        [ped(10, 0, b"a"), ped(6, 2, b"b"), ped(3, 0, b"b"), ped(6.5, 2.5, b"b"),
         ped(6, 4.5, b"b"), Pt(6.2, 2.1), Pt(5, 1, label=CAR, track=b"car")],
        # frame 1, v0 = 8: (sqrt 21, 2) has r = 6.25, v_cap = sqrt(50) = 7.07 < 8: rejected;
        # (30, 0): 0.05 + (30 - 0.4125) / 8.5 = 3.53 s > 3 s: rejected -> no B
        [ped(math.sqrt(21), 2, b"c"), ped(30, 0, b"c")],
        # frame 2, v0 = 0: (6, 2) and (6, -2) tie on s; the lower index wins; other track
        [ped(6, 2, b"d"), ped(6, -2, b"e")],
        # frame 3: p_reach without a track id is B alone, not the untracked points near it
        [ped(9, 0, b""), Pt(9.5, 0.0)],
        # frame 4, vx = 9 > 30 km/h: not evaluated (and v0 > v_cap: nothing reachable)
        [ped(10, 0, b"f")],
        # frame 5, reversing at 1 m/s: profile from rest -> (10, 0) reachable, evaluated
        [ped(10, 0, b"g")],
    ]
    frames = frames_of(clouds, vx=[0.0, 8.0, 0.0, 0.0, 9.0, -1.0],
                       yaw_rate=[0.0, 0.1, 0.0, 0.0, 0.0, 0.0])
    rc = reachability(frames, P)
    off = frames.offsets
    assert (rc.p_reach - np.where(rc.p_reach >= 0, off[:-1], 0)).tolist() == [1, -1, 0, 0, -1, 0]
    assert np.flatnonzero(rc.B).tolist() == [1, 3, off[2], off[3], off[5]]
    assert rc.evaluated.tolist() == [True, True, True, True, False, True]
    np.testing.assert_allclose(rc.radius[[0, 2]], [10.0, 10.0])
    assert np.isinf(rc.radius[3]) and np.isnan(rc.radius[1])
    np.testing.assert_allclose(rc.t_coll[0], 0.85 + (10 * math.atan2(6, 8) - 3.6125) / 8.5)
    # plans: critical arcs where B, constant motion elsewhere
    np.testing.assert_allclose(rc.path(1).states, Path.constant_motion(8.0, 0.1).states,
                               atol=1e-12)
    np.testing.assert_allclose(rc.states[0], critical_plan_states(np.array([10.0]),
                                                                  np.array([0.0]), P)[0])
    np.testing.assert_allclose(rc.states[5, :, 2], np.minimum(10 * P.times, 8.5))


def test_reachability_of_empty_frames():
    rc = reachability(frames_of([[], []]), P)
    assert rc.p_reach.tolist() == [-1, -1] and rc.B.shape == (0,)
    assert rc.states.shape == (2, 15, 6)


def reference_p_reach(pts, v0):
    """SPEC 11's selection written out point by point (the slow, obvious way)."""
    best, best_s = -1, math.inf
    for i, p in enumerate(pts):
        if p.label not in (7, 8, 5) or p.x <= 3.8:
            continue
        if abs(p.y) < 1e-6:
            r, s = math.inf, p.x
        else:
            r = (p.x ** 2 + p.y ** 2) / (2 * p.y)
            theta = math.atan2(p.x, math.copysign(1.0, r) * (r - p.y))
            if abs(r) < 6.0 or not 0 < theta <= math.pi / 2:
                continue
            s = abs(r) * theta
        vcap = min(8.5, math.sqrt(8.0 * abs(r))) if math.isfinite(r) else 8.5
        if v0 > vcap:
            continue
        s_acc = (vcap ** 2 - v0 ** 2) / 20.0
        t = ((math.sqrt(v0 ** 2 + 20.0 * s) - v0) / 10.0 if s <= s_acc
             else (vcap - v0) / 10.0 + (s - s_acc) / vcap)
        if t <= 3.0 and s < best_s:
            best, best_s = i, s
    return best


point = st.builds(Pt, st.floats(-5, 40), st.floats(-25, 25),
                  label=st.sampled_from([7, 8, 5, 0, 11]),
                  track=st.sampled_from([b"", b"a", b"b"]))


@settings(deadline=None)  # shared, loaded CI machines: no per-example deadline
@given(st.lists(st.tuples(st.lists(point, max_size=12),
                          st.floats(0, 9) | st.sampled_from([0.0, 7.5, 8.6])), min_size=1,
                max_size=5))
def test_selection_and_B_match_a_point_by_point_reference(frames_spec):
    clouds = [c for c, _ in frames_spec]
    vx = [v for _, v in frames_spec]
    frames = frames_of(clouds, vx=vx)
    rc = reachability(frames, P)
    for f, (cloud, v0) in enumerate(frames_spec):
        lo, hi = frames.offsets[f], frames.offsets[f + 1]
        ref = reference_p_reach(cloud, v0)
        got = rc.p_reach[f] - lo if rc.p_reach[f] >= 0 else -1
        assert got == ref
        b = np.flatnonzero(rc.B[lo:hi]).tolist()
        if ref < 0:
            assert b == []
            continue
        pr = cloud[ref]
        expect = [i for i, p in enumerate(cloud) if i == ref or (
            pr.track and p.track == pr.track and math.hypot(p.x - pr.x, p.y - pr.y) < 2.0)]
        assert b == expect
