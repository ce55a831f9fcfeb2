"""Lateral-motion plausibility: a sideways velocity the filter cannot yet tell from zero does
not move a track into the path; a walker whose crossing is established does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents import PathFollower, Route
from agents.aeb import AebParams
from agents.track_planner import TrackPlanner, TrackPlannerParams
from agents.tracker import Tracker, TrackerParams, velocity_along_kernel
from saferad import ClusterSummaries

T = 0.0735


class Ego:
    x, y, yaw, v = 0.0, 0.0, 0.0, 5.0


def box(cx, cy, h=0.25):
    cx, cy = np.array([cx], float), np.array([cy], float)
    return ClusterSummaries(cx, cy, cx - h, cx + h, cy - h, cy + h, np.full(1, 4),
                            np.zeros(1), np.zeros(1))


def smallest_ttcs(ys, gate, x=12.0):
    """Feed one cluster at (x, ys[k]) per cycle to a planner whose ego stands at the origin
    heading +x at 5 m/s (static grid off); the smallest TTC of each cycle."""
    params = TrackPlannerParams(aeb=AebParams(lateral_gate=gate), static=False)
    follower = PathFollower(Route.straight((0.0, 0.0), 0.0, 200.0), Ego.v)
    planner = TrackPlanner(follower, params)
    out = []
    for y in ys:
        plan = planner.plan(Ego())
        planner.act(Ego(), box(x, y), plan, T)
        out.append(planner.state.decision.ttc)
    return np.array(out)


def test_an_uncertain_sideways_jump_is_not_predicted_into_the_path():
    # an object standing 2.2 m to the side whose centroid steps 0.2 m towards the path on
    # cycles 2 and 3 and then stays at 1.8 m, outside the 0.95 + 0.3 m half footprint plus
    # its own 0.25 m: the filter reads a sideways velocity whose s.d. is still near its
    # 1.5 m/s prior; predicting it makes a conflict, not predicting it leaves none
    ys = [2.2, 2.2, 2.0, 1.8, 1.8, 1.8, 1.8]
    assert np.isfinite(smallest_ttcs(ys, 0.0)).any()  # predicting v_lat: a false conflict
    assert not np.isfinite(smallest_ttcs(ys, AebParams().lateral_gate)).any()


def test_an_established_crossing_is_predicted():
    # a walker at 1.4 m/s from 4 m to the side: once its lateral velocity is significant the
    # conflict appears (hand: it reaches the inflated footprint, |y| <= 1.5, after ~1.8 s,
    # while the ego front covers the 12 m in ~1.9 s)
    ys = 4.0 - 1.4 * T * np.arange(14)
    ttc = smallest_ttcs(ys, AebParams().lateral_gate)
    assert np.isfinite(ttc[-1]) and 1.0 < ttc[-1] < 2.5
    assert np.isfinite(smallest_ttcs(ys, 0.0)[-1])


def test_velocity_along_equals_the_projection_by_hand():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(5, 4))
    a = rng.normal(size=(5, 4, 4))
    P = a @ np.transpose(a, (0, 2, 1)) + np.eye(4)
    th = 0.7
    n = np.array([-math.sin(th), math.cos(th)])
    v, var = velocity_along_kernel(x[:, 2].copy(), x[:, 3].copy(), P, n[0], n[1])
    for i in range(5):
        assert v[i] == pytest.approx(x[i, 2:] @ n)
        assert var[i] == pytest.approx(n @ P[i, 2:, 2:] @ n)
    empty = Tracker().covariance()
    assert velocity_along_kernel(np.empty(0), np.empty(0), empty, 1.0, 0.0)[0].shape == (0,)



def _ttcs_along_los(doppler, tracker_doppler=True):
    """An object from (12, 3) sliding at 3 m/s straight towards the front radars' centre
    (3.8, 0), so along its line of sight; ``doppler`` scales the radial velocity its
    clusters report (1: a mover, whose Doppler is -3 m/s; 0: static returns whose centroid
    slides, as a merged cluster's does). The lateral gate is off (it alone would not yet
    predict this young track's sideways velocity): the Doppler's effect alone."""
    u = np.array([12.0 - 3.8, 3.0])
    u /= np.hypot(*u)
    v = -3.0 * u
    follower = PathFollower(Route.straight((0.0, 0.0), 0.0, 200.0), Ego.v)
    params = TrackPlannerParams(tracker=TrackerParams(doppler=tracker_doppler),
                                aeb=AebParams(lateral_gate=0.0), static=False)
    planner = TrackPlanner(follower, params)
    out = []
    for k in range(14):
        x, y = 12.0 + v[0] * k * T, 3.0 + v[1] * k * T
        c = box(x, y)
        dx, dy = x - 3.8, y
        vr = doppler * (v[0] * dx + v[1] * dy) / math.hypot(dx, dy)
        c = ClusterSummaries(c.centroid_x, c.centroid_y, c.x_min, c.x_max, c.y_min, c.y_max,
                             c.size, c.max_crit, np.array([vr]))
        plan = planner.plan(Ego())
        planner.act(Ego(), c, plan, T)
        out.append(planner.state.decision.ttc)
    return np.array(out)


def test_a_track_whose_doppler_denies_its_motion_is_not_predicted_into_the_path():
    # after 14 cycles (1.03 s) the mover is at y = 3 - 1.03 * 3 * 3 / 8.73 = 1.94 m, moving
    # at -1.03 m/s sideways: it meets the 1.5 m inflated half footprint (0.95 + 0.3 + 0.25)
    # within the horizon while the ego (5 m/s) is there, a conflict. The same centroids with
    # a standing Doppler: the radial-velocity row holds the velocity along the line of sight
    # -- the whole of this motion -- near zero, and the track is predicted (nearly) in
    # place at y ~ 1.94 m, outside the footprint: no conflict. Without the Doppler row the
    # positions alone make the same conflict as the mover's.
    assert np.isfinite(_ttcs_along_los(1.0)[-1])
    assert not np.isfinite(_ttcs_along_los(0.0)).any()
    assert np.isfinite(_ttcs_along_los(0.0, tracker_doppler=False)[-1])
