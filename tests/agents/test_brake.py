"""ClusterBrakePlanner: obstacle tube, required deceleration, jerk, release, confirmation."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from agents import BlindPlanner, BrakeParams, ClusterBrakePlanner, PathFollower, Route
from agents.brake import obstacle_distance
from saferad import ClusterSummaries

DT = 0.1


def clusters(*boxes):
    """ClusterSummaries from (x_min, x_max, y_min, y_max) boxes (vehicle frame)."""
    if not boxes:
        return ClusterSummaries.empty()
    b = np.array(boxes, dtype=float)
    cx, cy = b[:, :2].mean(1), b[:, 2:].mean(1)
    n = len(b)
    return ClusterSummaries(cx, cy, b[:, 0], b[:, 1], b[:, 2], b[:, 3], np.full(n, 4),
                            np.zeros(n), np.zeros(n))


def ego(v=4.0, x=0.0):
    return SimpleNamespace(x=x, y=0.0, yaw=0.0, v=v)


def planner(**kw):
    f = PathFollower(Route.straight((0, 0), 0.0, 500), 4.0)
    return ClusterBrakePlanner(f, BrakeParams(**kw))


def test_obstacle_distance_tube_and_scope():
    p = planner()
    plan = p.plan(ego())
    # ahead in the tube: leading edge at x = 3.8, box front at 13.8 -> 10 m
    # lateral 1.2 m (inside 0.95 + 0.3 = 1.25), lateral 1.3 m (outside), behind the bumper
    d = obstacle_distance(clusters((13.8, 14.2, -0.2, 0.2), (9.8, 10.2, 1.2, 1.5),
                                   (9.8, 10.2, 1.3, 1.6), (1.0, 2.0, -0.2, 0.2)), plan, p.params)
    assert d[0] == pytest.approx(10.0)
    assert d[1] == pytest.approx(6.0)
    assert d[2] == np.inf and d[3] == np.inf
    # a wide box spanning the tube with its corners outside still counts (edge midpoints)
    assert obstacle_distance(clusters((8.0, 8.5, -1.4, 1.4)), plan, p.params)[0] == \
        pytest.approx(4.2)


def test_brakes_with_the_required_deceleration_ramped_by_jerk():
    p = planner(jerk=10.0)
    e = ego(v=4.0)
    plan = p.plan(e)
    # obstacle 10 m ahead of the bumper, gap 1 m: a_req = 16 / (2 * 9) = 0.889
    cmd = p.act(e, clusters((13.8, 14.2, -0.2, 0.2)), plan, DT)
    assert p.braking and p.state.target == pytest.approx(16 / 18)
    assert cmd.accel == pytest.approx(-16 / 18)  # within one jerk step (10 * 0.1 = 1.0)
    # the published plan now carries the braking
    braking_plan = p.plan(e)
    assert braking_plan.v[-1] < braking_plan.v[0] < 4.0
    np.testing.assert_allclose(np.diff(braking_plan.v[:5]), -0.2 * 16 / 18, atol=1e-9)


def test_jerk_limits_a_hard_brake_and_caps_at_a_max():
    p = planner(jerk=15.0, a_max=6.0)
    e = ego(v=5.0)
    plan = p.plan(e)
    cmds = [p.act(e, clusters((5.0, 5.3, -0.2, 0.2)), plan, DT).accel for _ in range(6)]
    # obstacle 1.2 m ahead, gap 1.0: a_req = 25 / 0.4 -> capped at 6; ramp 1.5 per cycle
    assert cmds == pytest.approx([-1.5, -3.0, -4.5, -6.0, -6.0, -6.0])


def test_exact_stop_never_reverses_and_release_after_clear_time():
    p = planner(release_time=0.3)
    e = ego(v=0.2)
    plan = p.plan(e)
    cmd = p.act(e, clusters((9.8, 10.2, -0.2, 0.2)), plan, DT)
    # a_req = 0.04 / 10.4 is tiny, below a_trigger: no braking
    assert not p.braking and cmd.accel > 0
    cmd = p.act(e, clusters((4.5, 4.9, -0.2, 0.2)), plan, DT)  # 0.7 m: inside the gap
    assert p.braking
    p.state.decel = 3.0  # already braking hard: 0.2 m/s stops within this step
    cmd = p.act(e, clusters((4.5, 4.9, -0.2, 0.2)), plan, DT)
    assert cmd.accel == pytest.approx(-0.2 / DT)
    stopped = ego(v=0.0)
    assert p.act(stopped, clusters(), plan, DT).accel == 0.0  # clear 0.1 s: still held
    assert p.act(stopped, clusters(), plan, DT).accel == 0.0  # 0.2 s
    assert p.braking
    cmd = p.act(stopped, clusters(), plan, DT)  # 0.3 s: released, the follower drives on
    assert not p.braking and cmd.accel > 0
    assert p.state.events == 1


def test_confirmation_k_of_n_delays_the_trigger():
    p = planner(confirm_k=2, confirm_n=3)
    e = ego()
    plan = p.plan(e)
    box = clusters((9.8, 10.2, -0.2, 0.2))
    p.act(e, box, plan, DT)
    assert not p.braking  # 1 of 3
    p.act(e, clusters(), plan, DT)
    assert not p.braking
    p.act(e, box, plan, DT)
    assert p.braking  # 2 of the last 3


def test_blind_never_brakes():
    b = BlindPlanner(PathFollower(Route.straight((0, 0), 0.0, 500), 4.0))
    e = ego()
    cmd = b.act(e, clusters((4.0, 4.2, -0.2, 0.2)), b.plan(e), DT)
    assert cmd.accel >= 0 and not b.braking


def test_brake_params_validation():
    with pytest.raises(ValueError, match="confirm_k must be <= confirm_n"):
        BrakeParams(confirm_k=3, confirm_n=2)
    with pytest.raises(ValueError, match="a_max must be positive"):
        BrakeParams(a_max=0)


def closed_loop(route, v0, obstacle_world, steps, *, remove_at=None, **params):
    """The planner in a loop with the follower's own kinematics and a perfect detector of
    one box obstacle (x_min, x_max, y_min, y_max; world). Returns per-step (x, y, v, braking)."""
    import math

    from saferad.kinematics import advance

    f = PathFollower(route, abs(v0))
    p = ClusterBrakePlanner(f, BrakeParams(**params))
    e = SimpleNamespace(x=route.points[0, 0], y=route.points[0, 1],
                        yaw=route.heading_at(0.0) + (math.pi if route.reverse else 0.0), v=v0)
    out = []
    for k in range(steps):
        plan = p.plan(e)
        if remove_at is not None and k >= remove_at:
            cl = clusters()
        else:
            x0, x1, y0, y1 = obstacle_world
            cx = np.array([x0, x1, x1, x0]) - e.x
            cy = np.array([y0, y0, y1, y1]) - e.y
            c, s = math.cos(e.yaw), math.sin(e.yaw)
            vx, vy = c * cx + s * cy, -s * cx + c * cy
            cl = clusters((vx.min(), vx.max(), vy.min(), vy.max()))
        cmd = p.act(e, cl, plan, DT)
        x, y, yaw, v = advance(e.x, e.y, e.yaw, e.v, cmd.accel, math.tan(cmd.steer) / 2.9, DT)
        e = SimpleNamespace(x=x, y=y, yaw=yaw, v=v)
        out.append((x, y, v, p.braking))
    return np.array(out), p


def test_stops_once_before_a_standing_obstacle_holds_and_drives_on_when_it_leaves():
    # obstacle 20 m ahead of the front bumper (x 23.8..24.3), ego at 5 m/s
    route = Route.straight((0, 0), 0.0, 200)
    traj, p = closed_loop(route, 5.0, (23.8, 24.3, -0.3, 0.3), 200, remove_at=150)
    stop = traj[:150]
    assert p.state.events == 1  # one brake event, no brake/release cycling
    front_gap = 23.8 - (stop[:, 0].max() + 3.8)
    assert 0.5 <= front_gap <= 1.0 + 1e-6  # stopped about stop_gap before it
    assert np.all(np.diff(stop[:, 0]) >= -1e-12)  # never backwards
    stopped = stop[np.argmax(stop[:, 2] == 0.0):]
    assert np.all(stopped[:, 2] == 0.0) and np.ptp(stopped[:, 0]) == 0.0  # no creeping
    assert traj[-1, 2] > 0.5 and not traj[-1, 3]  # released after it left


def test_reversing_stops_before_an_obstacle_behind_and_stays_stopped():
    route = Route.straight((0, 0), np.pi, 30, reverse=True)  # ego faces +x, reverses to -x
    traj, p = closed_loop(route, -2.0, (-9.0, -8.5, -0.3, 0.3), 120, a_max=6.0)
    assert p.state.events == 1
    rear_gap = (traj[:, 0].min() - 1.0) - (-8.5)
    assert 0.5 <= rear_gap <= 1.0 + 1e-6
    assert np.all(np.diff(traj[:, 0]) <= 1e-12)  # never forwards
    assert traj[-1, 2] == 0.0 and traj[-1, 3]  # holding while it stays


def test_braking_plan_follows_the_jerk_ramp():
    f = PathFollower(Route.straight((0, 0), 0.0, 200), 5.0)
    p = f.plan(ego(v=5.0), decel=4.0, decel_now=1.0, jerk=10.0)
    # mean deceleration over step k (0.2 s): min(4, 1 + 10 (k + 0.5) 0.2) = 2, 4, 4, ...
    np.testing.assert_allclose(np.diff(np.concatenate(([5.0], p.v)))[:3] / 0.2,
                               [-2.0, -4.0, -4.0])
    with pytest.raises(ValueError, match="go together"):
        f.plan(ego(v=5.0), decel=4.0, jerk=10.0)


def test_confirmation_needs_the_same_obstacle():
    p = planner(confirm_k=2, confirm_n=3, confirm_radius=1.0)
    e = ego()
    plan = p.plan(e)
    p.act(e, clusters((9.8, 10.2, -0.2, 0.2)), plan, DT)
    p.act(e, clusters((14.8, 15.2, -0.2, 0.2)), plan, DT)  # another one, 5 m further
    assert not p.braking
    p.act(e, clusters((14.9, 15.3, -0.2, 0.2)), plan, DT)  # the second, seen again
    assert p.braking
