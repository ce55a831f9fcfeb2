"""The AEB calibration figures (reduced): each measured on the model, checked against an
independent expectation -- the research note's hand formulas and tables, the world's
configured dead time, the grid's break-even clutter rate."""

from __future__ import annotations

import pytest

from agents.aeb import AebParams
from scenarios import aeb_calibration as cal


def test_the_worlds_dead_time_is_the_staging_latency():
    assert cal.measured_latency() == pytest.approx(AebParams().latency, abs=1e-6)


@pytest.mark.parametrize(("kmh", "table"), [(4, 0.47), (10, 1.59), (20, 4.49), (30, 8.68)])
def test_stopping_distance_in_the_world_is_within_the_hand_formula(kmh, table):
    # research note 1b (t_d 0.2 s, J 20 m/s^3, a 6 m/s^2); the planner's ramp is discrete
    # (the command is jerk * dt * (k + 1) over cycle k), so its deceleration is never below
    # the continuous ramp's and leads it by less than one cycle: the distance can only be
    # shorter, by less than v * dt (the whole profile shifted one cycle earlier)
    v = kmh / 3.6
    d = cal.measured_stop(v, AebParams())
    assert table - v * cal.CYCLE - 0.01 <= d <= table + 0.01


def test_staging_thresholds_are_the_research_notes():
    from agents.aeb import thresholds

    for kmh, t_fb in ((10, 0.87), (20, 1.11), (30, 1.34)):
        warn, partial, full = thresholds(kmh / 3.6, AebParams())
        assert full == pytest.approx(t_fb, abs=0.006)
        assert partial == pytest.approx(t_fb + 0.6, abs=0.006)
        assert warn == pytest.approx(max(t_fb + 1.2, 1.7), abs=0.006)


def test_tracker_velocity_error_on_a_crossing_is_in_the_research_range():
    # research note 2, Monte Carlo at sigma 0.2 m, Pd 0.9: steady v-RMSE 0.29 (q 1) to 0.44
    # (q 3) m/s; the default q 1.5 lies between
    f = cal.tracker_crossing(20)
    assert 0.2 <= f["steady_rmse"] <= 0.44
    assert f["err05_median"] < 1.0
    assert f["nees"] < 4.0  # the filter is conservative (R and q above the scripted truth)


def test_grid_rejects_clutter_below_break_even_and_keeps_a_persistent_target():
    g = cal.GridParams()
    assert g.miss / (g.hit + g.miss) == pytest.approx(0.3227, abs=1e-3)
    assert cal.grid_clutter(0.05, 200) == 0.0
    assert cal.grid_clutter(0.4, 200) > 0.1  # above break-even it accumulates
    cycles, frac = cal.grid_target(0.9, 100, 10)
    assert 4 <= cycles <= 6 and frac > 0.95  # 4 hits from unknown at the earliest
    never, _ = cal.grid_target(0.1, 100, 5)
    assert never == float("inf")


def test_calibration_table_runs_and_names_every_default():
    figs = cal.calibrate(quick=True)
    names = {f.name for f in figs}
    assert {"actuation latency", "stopping distance", "tracker noise", "grid evidence",
            "grid blind zone", "Doppler-moving share"} <= names
    # min_moving lies between what static objects and a walking pedestrian return moving
    share = next(f for f in figs if f.name == "Doppler-moving share").data["share"]
    min_moving = AebParams().min_moving
    assert share[("benign", "static")]["share"] < 0.05 < min_moving
    assert share[("cpna", "pedestrian")]["share"] > min_moving
    assert share[("benign", "cyclist")]["share"] > min_moving
    ped = next(f for f in figs if f.name == "grid blind zone").data
    # a standing pedestrian is seen above break-even beyond the blind range
    far = [p for lo, p in zip(ped["edges"][:-1], ped["p"], strict=True) if lo >= 3.0]
    g = cal.GridParams()
    assert min(far) > g.miss / (g.hit + g.miss)
