"""AEB decision: stopping model, TTC thresholds, conflicts along the plan, staging and hold."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents import PathFollower, Route
from agents.aeb import (
    FULL,
    NONE,
    PARTIAL,
    WARNING,
    AebParams,
    Decision,
    cell_ttc,
    decide,
    eligible_tracks,
    footprint_samples,
    stopping_distance,
    thresholds,
    track_ttc,
)
from agents.tracker import Tracks
from sim.geometry import boxes_overlap

KMH = 1 / 3.6


@pytest.mark.parametrize(("kmh", "d"), [(4, 0.47), (10, 1.59), (20, 4.49), (30, 8.68)])
def test_stopping_distance_matches_the_research_table(kmh, d):
    # research note 1b, t_d 0.2 s, J 20 m/s^3, a 6 m/s^2 (two decimals)
    assert stopping_distance(kmh * KMH, 6.0, 0.2, 20.0) == pytest.approx(d, abs=0.006)


def test_stopping_distance_by_integration():
    # independent: integrate the dead time + jerk ramp + constant deceleration numerically
    for v0 in (0.3, 1.0, 4.0, 8.0):
        h, v, s, t, a = 1e-5, v0, 0.0, 0.0, 0.0
        while v > 0:
            if t >= 0.2:
                a = min(6.0, a + 20.0 * h)
            s += v * h
            v -= a * h
            t += h
        assert stopping_distance(v0, 6.0, 0.2, 20.0) == pytest.approx(s, abs=2e-4)


@pytest.mark.parametrize(("kmh", "t_fb"), [(10, 0.87), (20, 1.11), (30, 1.34)])
def test_full_braking_thresholds_match_the_research_defaults(kmh, t_fb):
    warn, partial, full = thresholds(kmh * KMH, AebParams())
    assert full == pytest.approx(t_fb, abs=0.006)
    assert partial == pytest.approx(full + 0.6)
    assert warn == pytest.approx(max(full + 1.2, 1.7))


def straight_plan(v=5.0):
    follower = PathFollower(Route.straight((0.0, 0.0), 0.0, 200.0), v)

    class Ego:
        x, y, yaw = 0.0, 0.0, 0.0

    Ego.v = v
    return follower.plan(Ego())


def one_track(x, y, vx, vy, hl=0.25, hw=0.3, heading=None, off=(0.0, 0.0)):
    h = math.atan2(vy, vx) if heading is None else heading
    a = np.array
    return Tracks(a([0]), a([x]), a([y]), a([vx]), a([vy]), a([h]), a([hl]), a([hw]),
                  a([True]), a([10]), a([0]), a([off[0]]), a([off[1]]))


def test_a_parked_car_track_beside_the_lane_is_no_conflict_with_its_box_offset():
    # ego half width 0.95 + 0.3 margin: the inflated footprint spans y -1.25..1.25. A parked
    # car's cluster box y -3.2..-1.4 (half width 0.9) with its centroid at -1.6: centred on
    # the centroid the box would reach y -0.7, inside; centred on the box (-2.3), it ends
    # at -1.4, outside
    p = AebParams()
    samples = footprint_samples(straight_plan(5.0), (0.0, 0.0, 0.0), p.sample_dt)
    naive = one_track(10.0, -1.6, 0.0, 0.0, hl=2.0, hw=0.9, heading=0.0)
    boxed = one_track(10.0, -1.6, 0.0, 0.0, hl=2.0, hw=0.9, heading=0.0, off=(0.0, -0.7))
    assert np.isfinite(track_ttc(samples, naive, p)[0])
    assert track_ttc(samples, boxed, p)[0] == math.inf


def test_track_ttc_of_a_crossing_pedestrian_by_hand():
    # ego at 5 m/s along +x (rear axle at 0, front at 3.8, half width 0.95 + 0.3 margin);
    # a pedestrian 0.6 m long along its heading (+y), starting 4 m right of the ego axis at
    # x = 14 m, walking at 1.5 m/s: it enters the inflated footprint (y = -1.25 - 0.25) at
    # t = (4 - 1.5) / 1.5 = 1.667 s, when the front (3.8 + 0.3 + 8.33) has passed x = 14 - 0.3
    plan = straight_plan(5.0)
    p = AebParams()
    samples = footprint_samples(plan, (0.0, 0.0, 0.0), p.sample_dt)
    ttc = track_ttc(samples, one_track(14.0, -4.0, 0.0, 1.5, hl=0.3, hw=0.25), p)
    # front at 4.1 + 5 t reaches 13.7 at t = 1.92: both conditions hold from then on
    assert ttc[0] == pytest.approx(1.92, abs=p.sample_dt)
    # a pedestrian walking away along the kerb never conflicts
    assert track_ttc(samples, one_track(14.0, -4.0, 0.0, -1.5), p)[0] == math.inf


@settings(max_examples=60, deadline=None)
@given(st.floats(2, 25), st.floats(-6, 6), st.floats(-3, 3), st.floats(-3, 3),
       st.floats(-math.pi, math.pi))
def test_track_ttc_agrees_with_the_simulators_box_overlap(x, y, vx, vy, heading):
    plan = straight_plan(4.0)
    p = AebParams()
    samples = footprint_samples(plan, (1.0, 2.0, 0.3), p.sample_dt)
    tr = one_track(x, y, vx, vy, hl=0.9, hw=0.3, heading=heading)
    ttc = track_ttc(samples, tr, p)[0]
    t, ex, ey, eyaw = samples
    g = p.geometry
    off = (g.d_front - g.d_rear) / 2
    ego = (ex + off * np.cos(eyaw), ey + off * np.sin(eyaw), eyaw,
           (g.d_front + g.d_rear) / 2 + p.track_margin, g.width / 2 + p.track_margin)
    trk = (x + vx * t, y + vy * t, np.full(t.shape, heading), 0.9, 0.3)
    hit = boxes_overlap(ego, trk)
    expected = t[np.argmax(hit)] if hit.any() else math.inf
    assert ttc == expected


def test_cell_ttc_in_the_tube_and_out_of_it():
    plan = straight_plan(5.0)
    p = AebParams()
    # a cell 10 m ahead of the front bumper on the axis: reached after 2 s at 5 m/s
    t = cell_ttc(plan, (0.0, 0.0, 0.0), np.array([13.8, 13.8, 13.8]),
                 np.array([0.0, 1.1, 1.3]), p)
    assert t[0] == pytest.approx(2.0, abs=0.01)
    assert t[1] == pytest.approx(2.0, abs=0.01)  # inside W/2 + 0.2 = 1.15
    assert t[2] == math.inf


def run(ttcs, speeds, p=None, dt=0.0735):
    p, s = p or AebParams(), Decision()
    out = []
    for ttc, v in zip(ttcs, speeds, strict=True):
        decide(s, ttc, v, dt, p)
        out.append((s.stage, s.braking))
    return out


def test_staging_confirms_over_two_cycles_and_escalates():
    v = 20 * KMH  # thresholds: warning 2.31, partial 1.71, full 1.11
    out = run([2.0, 1.5, 1.4, 1.0], [v] * 4)
    assert out == [(WARNING, False), (PARTIAL, False), (PARTIAL, True), (FULL, True)]
    # an imminent threat brakes at once (TTC <= T_FB - 0.2)
    assert run([0.8], [v]) == [(FULL, True)]


def test_hold_while_moving_releases_after_the_hysteresis():
    v = 20 * KMH
    p = AebParams()
    full = thresholds(v, p)[2]
    ttcs = [1.0, 1.0] + [1.5 * full - 0.05] * 10 + [math.inf] * 8
    out = run(ttcs, [v] * len(ttcs), p)
    assert out[0] == (FULL, False)  # confirmed in the second cycle
    assert all(b for _, b in out[1:12])  # below 1.5 x threshold: held
    released = [i for i, (_, b) in enumerate(out) if not b and i > 0]
    # 0.5 s of TTC > 1.5 x threshold = 7 cycles of 73.5 ms
    assert released[0] == 12 + 6


def test_stopped_ego_holds_while_any_conflict_is_predicted():
    v = 20 * KMH
    ttcs = [0.8] + [2.5] * 30 + [math.inf] * 8
    speeds = [v] + [0.0] * 38
    out = run(ttcs, speeds)
    assert all(b for _, b in out[:31])
    assert out[31 + 6] == (NONE, False) and out[31 + 5][1]


def test_only_confirmed_old_enough_doppler_moving_tracks_are_eligible():
    a = np.array
    tracks = Tracks(a([0, 1, 2, 3, 4]), *(np.zeros(5) for _ in range(7)),
                    a([True, True, False, True, True]), a([3, 3, 9, 2, 9]), np.zeros(5, int),
                    moving=a([0.2, 0.19, 1.0, 1.0, 1.0]))
    np.testing.assert_array_equal(eligible_tracks(tracks, AebParams(min_moving=0.2)),
                                  [True, False, False, False, True])
    np.testing.assert_array_equal(eligible_tracks(tracks, AebParams(min_moving=0.0)),
                                  [True, True, False, False, True])


def test_parameters_are_validated():
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="min_moving"):
            AebParams(min_moving=bad)
    with pytest.raises(TypeError, match="min_moving"):
        AebParams(min_moving=None)
    with pytest.raises(ValueError):
        AebParams(a_partial=7.0)
    with pytest.raises(TypeError):
        AebParams(min_age=2.5)
    with pytest.raises(TypeError):
        AebParams(geometry=None)


def test_footprint_samples_equal_numpy_interpolation_of_the_plan():
    from types import SimpleNamespace

    rng = np.random.default_rng(2)
    for k in range(40):
        pts = np.cumsum(rng.normal(0, 5, (4, 2)), axis=0)
        f = PathFollower(Route(pts, reverse=bool(k % 3 == 0)), rng.uniform(1, 8))
        e = SimpleNamespace(x=float(pts[0, 0]), y=float(pts[0, 1]),
                            yaw=float(rng.uniform(-3, 3)), v=float(rng.uniform(-3, 8)))
        plan = f.plan(e) if k % 2 else f.plan(e, decel=3.0)
        pose = (e.x, e.y, e.yaw)
        t, x, y, yaw = footprint_samples(plan, pose, 0.05)
        tk = plan.dt * np.arange(len(plan) + 1)
        xv = np.interp(t, tk, np.concatenate(([0.0], plan.x)))
        yv = np.interp(t, tk, np.concatenate(([0.0], plan.y)))
        c, s = math.cos(e.yaw), math.sin(e.yaw)
        assert np.array_equal(x, e.x + c * xv - s * yv)
        assert np.array_equal(y, e.y + s * xv + c * yv)
        assert np.array_equal(yaw, np.interp(t, tk, np.concatenate(([0.0], plan.yaw))) + e.yaw)
