"""Nominal trials against the numbers of ``shared/research/ncap-scenarios.md``.

Every expected value below is typed from the research file (D, G, speeds, target sizes,
6 s and 8 s run-ups, obstruction distances) and combined with our ego's geometry (width
1.9 m, rear axle to front 3.8 m, to rear 1.0 m) by the protocol's formulas; none is read
back from the catalogue's code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.catalogue import build_scenario
from sim import ActorSet

W, D_FRONT, D_REAR = 1.9, 3.8, 1.0
LANE = -1.75
ADULT = (0.60, 0.50, 0.36)  # length, width, impact line behind the box front (section 2)
CHILD = (0.711, 0.298, 0.396)
BIKE_L, BIKE_W, BIKE_CENTRE, BIKE_CRANK = 1.89, 0.50, 0.605, 0.62


def h(overlap):  # distance H, section 0
    return W * overlap - W / 2


def vru_at(setup, t, i=0):
    st = ActorSet(setup.world.vrus).states(np.array([t]))
    return st.x[0, i], st.y[0, i], st.speed[0, i], st.s[0, i]


def time_when(setup, s, i=0):
    return setup.world.vrus[i].profile.time_at(s)


def check_crossing(setup, *, speed_kmh, start_y, target_y, steady, vru_width, run_up):
    x0, y0, yaw0, v0 = setup.world.ego_start
    v = setup.params["ego_speed"] / 3.6
    vru = setup.world.vrus[0]
    x_line = vru.waypoints[0][0]
    assert (y0, yaw0, v0) == pytest.approx((LANE, 0.0, v))
    assert x_line - x0 == pytest.approx(run_up(v))  # rear axle to the VRU line
    assert vru.waypoints[0][1] == pytest.approx(start_y)
    # the meeting: front bumper on the VRU's near edge, the VRU's target on the impact point
    t = setup.t_impact
    assert x0 + v * t + D_FRONT == pytest.approx(x_line - vru_width / 2)
    x, y, sp, s = vru_at(setup, t)
    assert (x, y) == pytest.approx((x_line, target_y), abs=1e-6)
    assert sp == pytest.approx(speed_kmh / 3.6)
    # steady speed over the last `steady` m, still accelerating just before
    t_steady = time_when(setup, s - steady)
    assert vru_at(setup, t_steady + 1e-6)[2] == pytest.approx(speed_kmh / 3.6, rel=1e-4)
    assert vru_at(setup, t_steady - 0.05)[2] < speed_kmh / 3.6 - 1e-3


SPEEDS = [10, 15, 20, 25, 30]


@pytest.mark.parametrize("ego", SPEEDS)
@pytest.mark.parametrize("overlap", [0.25, 0.75])
def test_cpna(ego, overlap):
    s = build_scenario("cpna", {"ego_speed": ego, "overlap": overlap})
    ahead = ADULT[2] - ADULT[0] / 2  # +0.06: the centre passes H by -VRU_collisionPointOffset
    check_crossing(s, speed_kmh=5, start_y=LANE - 4, target_y=LANE + h(overlap) + ahead,
                   steady=4 - 1, vru_width=ADULT[1], run_up=lambda v: 6 * v)
    assert s.world.vrus[0].waypoints[-1][1] == pytest.approx(LANE + 4)  # walks -D to +D


@pytest.mark.parametrize("ego", [10, 30])
def test_cpfa(ego):
    s = build_scenario("cpfa", {"ego_speed": ego})
    check_crossing(s, speed_kmh=8, start_y=LANE + 6, target_y=LANE - 0.06, steady=6 - 1.5,
                   vru_width=ADULT[1], run_up=lambda v: 6 * v)


@pytest.mark.parametrize("ego", [10, 20, 30])
def test_cpnco_child_and_the_cars_parked_in_line(ego):
    s = build_scenario("cpnco", {"ego_speed": ego})
    ahead = CHILD[2] - CHILD[0] / 2  # +0.0405
    check_crossing(s, speed_kmh=5, start_y=LANE - 4, target_y=LANE + ahead, steady=3,
                   vru_width=CHILD[1], run_up=lambda v: 6 * v)
    x_line = s.world.vrus[0].waypoints[0][0]
    small, large = sorted(s.world.statics, key=lambda o: -o.x)
    assert (small.length, small.width, large.length, large.width) == (4.316, 1.79, 4.418, 1.82)
    assert small.heading == large.heading == 0.0  # parallel to the ego's path
    assert small.y == large.y == pytest.approx(LANE - (1 + W / 2 + 1.82 / 2))
    assert small.x + 4.316 / 2 == pytest.approx(x_line - CHILD[1] / 2 - 1.0)  # I = 1 m
    assert (small.x - 4.316 / 2) - (large.x + 4.418 / 2) == pytest.approx(1.0)
    assert large.y + 1.82 / 2 == pytest.approx(LANE - W / 2 - 1.0)  # J = 1 m


@pytest.mark.parametrize("name, side, speed, start, steady, junction, rear, gap", [
    ("cbna", -1, 15, 24.0, 17.0, 11.66, 17.0, 1.0),
    ("cbnao", -1, 10, 11.5, 4.5, 13.0, 3.55, 4.8),
    ("cbfa", 1, 20, 29.0, 22.0, 9.5, 22.0, 1.0),
])
@pytest.mark.parametrize("ego", [10, 30])
def test_bicycle_crossings_and_their_obstruction(name, side, speed, start, steady, junction,
                                                 rear, gap, ego):
    s = build_scenario(name, {"ego_speed": ego})
    walk = -side
    # the crank (0.62 m ahead of the rear axle) meets the ego's lane centre at 50 %
    target = LANE + walk * (BIKE_CENTRE - BIKE_CRANK)
    start_centre = LANE + side * start + walk * BIKE_CENTRE  # rear axle `start` m out
    s_total = abs(target - start_centre)
    assert s_total == pytest.approx(start - BIKE_CRANK)  # 23.38, 10.88, 28.38
    check_crossing(s, speed_kmh=speed, start_y=start_centre, target_y=target,
                   steady=s_total - 6.38, vru_width=BIKE_W,
                   run_up=lambda v: 6 * v + junction + BIKE_W / 2)
    # the rear axle rides steadily over the protocol's last `steady` m before the crank
    # meets the lane centre (the start is `steady + 7` m out, section 5)
    assert start == pytest.approx(steady + 7.0)
    x_line = s.world.vrus[0].waypoints[0][0]
    large, small = sorted(s.world.statics, key=lambda o: abs(o.y - LANE))
    assert large.heading == small.heading == pytest.approx(side * math.pi / 2)
    assert abs(large.y - LANE) - 4.418 / 2 == pytest.approx(rear)
    assert abs(small.y - LANE) - 4.316 / 2 - (abs(large.y - LANE) + 4.418 / 2) \
        == pytest.approx(0.22)
    assert x_line - BIKE_W / 2 - (large.x + 1.82 / 2) == pytest.approx(gap)
    assert x_line - BIKE_W / 2 - (small.x + 1.79 / 2) == pytest.approx(gap)  # sides aligned


@pytest.mark.parametrize("name, ego, vru, a, s_, length, trigger_ref", [
    ("cpla", 10, 5, 1.0, 10.0, ADULT[0], 13.0), ("cpla", 30, 5, 1.0, 10.0, ADULT[0], None),
    ("cbla", 25, 15, 3.5, 28.0, BIKE_L, 26.8), ("cbla", 20, 15, 3.5, 28.0, BIKE_L, None),
])
def test_longitudinal(name, ego, vru, a, s_, length, trigger_ref):
    setup = build_scenario(name, {"ego_speed": ego})
    ve, vf = ego / 3.6, vru / 3.6
    trig = ve / vf * (2 * a + s_) - (a + s_)
    if trigger_ref is not None:
        assert trig == pytest.approx(trigger_ref, abs=0.05)  # the research file's value
    x0, y0, _, v0 = setup.world.ego_start
    v = setup.world.vrus[0]
    ref = v.waypoints[0][0] - (BIKE_CENTRE if name == "cbla" else 0.0)
    assert ref - x0 == pytest.approx(ve * 6 + trig)  # ds = v_e * Ego_initTTC + trigger
    assert v.waypoints[0][1] == pytest.approx(LANE) and v0 == pytest.approx(ve)
    # it sets off when the free gap is the trigger distance, after 2a/v_f it holds v_f
    t0 = v.profile.times[0]
    gap = (v.waypoints[0][0] - length / 2) - (x0 + ve * t0 + D_FRONT)
    assert gap == pytest.approx(trig)
    assert v.profile.times[1] - t0 == pytest.approx(2 * a / vf)
    assert v.profile.speeds[1] == pytest.approx(vf)
    # the ego meets it after it has covered a + S
    t = setup.t_impact
    x, _, _, s = vru_at(setup, t)
    assert s == pytest.approx(a + s_)
    assert x0 + ve * t + D_FRONT == pytest.approx(x - length / 2)


@pytest.mark.parametrize("variant, dims", [("adult", ADULT), ("child", CHILD)])
@pytest.mark.parametrize("overlap, dy", [(0.25, +0.475), (0.5, 0.0), (0.75, -0.475)])
@pytest.mark.parametrize("ego", [4, 8])
def test_cpra_stationary(variant, dims, overlap, dy, ego):
    s = build_scenario("cpra_s", {"ego_speed": ego, "overlap": overlap, "variant": variant})
    x0, y0, yaw, v0 = s.world.ego_start
    vru = s.world.vrus[0]
    assert (yaw, v0) == pytest.approx((0.0, -ego / 3.6))  # reversing, facing +x
    assert x0 - vru.waypoints[0][0] == pytest.approx(10.0)  # `Ego_initDist`, rear axle
    assert vru.waypoints[0][1] - LANE == pytest.approx(dy)  # 25 %: the ego's left
    assert s.world.vrus[0].kind.length == dims[0] and s.world.vrus[0].kind.width == dims[1]
    assert x0 - ego / 3.6 * s.t_impact - D_REAR == pytest.approx(vru.waypoints[0][0]
                                                                 + dims[1] / 2)


@pytest.mark.parametrize("variant, dims, ego", [("adult", ADULT, 4), ("child", CHILD, 8)])
def test_cpra_moving(variant, dims, ego):
    s = build_scenario("cpra_m", {"ego_speed": ego, "variant": variant})
    x0, _, _, v0 = s.world.ego_start
    vru = s.world.vrus[0]
    x_l = x0 - 10.0  # L, 10 m behind the rear axle
    assert vru.waypoints[0][0] + dims[1] / 2 == pytest.approx(x_l)  # near edge on L
    assert vru.waypoints[0][1] == pytest.approx(LANE - 4.0)  # D = 4 m, from the right
    t = s.t_impact
    assert x0 - ego / 3.6 * t - D_REAR == pytest.approx(x_l)  # rear bumper on L
    x, y, sp, dist = vru_at(s, t)
    assert y == pytest.approx(LANE + dims[2] - dims[0] / 2)  # 50 %: 4.06 / 4.0405 along
    assert sp == pytest.approx(5 / 3.6)
    t_steady = time_when(s, dist - 2.5)  # steady over the last 4 - 1.5 m
    assert vru_at(s, t_steady + 1e-6)[2] == pytest.approx(5 / 3.6, rel=1e-4)


@pytest.mark.parametrize("ego, r2", [(10, 9.0), (15, 11.75), (20, 14.75)])
@pytest.mark.parametrize("direction, e", [("opposite", 6.0), ("same", 9.5)])
def test_cpta(ego, r2, direction, e):
    s = build_scenario("cpta", {"ego_speed": ego, "direction": direction})
    x0, y0, yaw, v0 = s.world.ego_start
    assert yaw == pytest.approx(-math.pi / 2) and v0 == pytest.approx(ego / 3.6)
    # the arc: from heading -y to +x in the ego's lane, radius R2, 8 s x v after the start
    assert y0 - (LANE + r2) == pytest.approx(8 * ego / 3.6)
    vru = s.world.vrus[0]
    x_line = vru.waypoints[0][0]
    assert x_line - x0 == pytest.approx(9.5 + 1.75)  # crossing line from the approach lane
    x, y, sp, dist = vru_at(s, s.t_impact)
    walk = 1 if direction == "opposite" else -1
    assert (vru.waypoints[1][1] - vru.waypoints[0][1]) * walk > 0
    assert abs(y - vru.waypoints[0][1]) == pytest.approx(e + 0.06, abs=1e-6)  # E, 50 %
    assert sp == pytest.approx(5 / 3.6)
