"""Surrogate metrics by hand, and the stack / planner name grammar."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saferad.vehicle import VehicleGeometry
from scenarios.metrics import post_encroachment_time, time_to_collision
from scenarios.stacks import footprint_clusters, make_planner, parse_stack


def test_ttc_of_an_ego_approaching_a_standing_pedestrian():
    # front bumper at x = 3.8; pedestrian box 0.5 (x) x 0.6 centred at x = 10: gap 5.95 m
    e = VehicleGeometry(1.9, 3.8, 1.0).box(0.0, 0.0, 0.0)
    v = (np.array([10.0]), np.array([0.0]), np.array([0.0]), np.array([0.25]),
         np.array([0.3]))
    ttc = time_to_collision(e, 5.0, v, np.zeros(1), np.zeros(1))
    assert ttc == pytest.approx(1.2)  # 5.95 / 5 = 1.19, sampled at 0.05 s
    assert time_to_collision(e, 5.0, (v[0], v[1] + 5.0, *v[2:]), np.zeros(1),
                             np.zeros(1)) == math.inf  # off to the side


def test_pet_of_a_pedestrian_crossing_after_the_ego_passed():
    # ego drives x = 0..20 at 5 m/s (t = 0..4 s); a pedestrian crosses y=3..-3 at x = 10
    # arriving on the ego's line (|y| <= 0.95 + 0.3) at t = 3 s; the ego's body covered
    # x = 10 from t = (10 - 3.8) / 5 = 1.24 until (10 + 1.0 + 0.25) / 5 = 2.25 s
    t = np.round(np.arange(0, 4.001, 0.01), 2)
    e = VehicleGeometry(1.9, 3.8, 1.0).box(5.0 * t, 0.0, 0.0)
    py = np.clip(3.0 - 1.0 * t, -3, 3)[:, None]
    v = (np.full((t.size, 1), 10.0), py, np.full((t.size, 1), -math.pi / 2),
         np.array([0.25]), np.array([0.3]))
    pet = post_encroachment_time(t, e, v)
    # the pedestrian's box (half 0.3 across x... heading -y: along y half 0.25, across 0.3)
    # first touches the ego's swept band (|y| <= 0.95) when y - 0.25 <= 0.95: t = 1.8 s;
    # the ego's rear left x = 10 + 0.3 at (10.3 + 1.0) / 5 = 2.26 s: overlap in time -> the
    # pedestrian stepped in while the ego was there, so PET = 0 at cycle resolution
    assert pet[0] == pytest.approx(0.0, abs=0.011)
    later = (v[0], np.clip(6.0 - 1.0 * t, -3, 3)[:, None], *v[2:])  # 3 s later
    pet_late = post_encroachment_time(t, e, later)[0]
    # now it reaches |y| <= 1.2 at t = 4.8 (beyond the record) -> never meets: NaN
    assert math.isnan(pet_late)
    mid = (v[0], np.clip(4.4 - 1.0 * t, -3, 3)[:, None], *v[2:])
    # reaches y = 1.2 at t = 3.2; ego rear passed x = 10.3 at 2.26 -> PET 0.94 s
    assert post_encroachment_time(t, e, mid)[0] == pytest.approx(0.94, abs=0.011)


def test_stack_names():
    assert parse_stack("saferad@-15").name == "saferad@-15"
    assert parse_stack("rcs").rcs_thresh == -10.0
    assert parse_stack("oracle").rcs_thresh is None
    with pytest.raises(ValueError, match="takes no RCS threshold"):
        parse_stack("oracle@-10")
    with pytest.raises(ValueError, match="must be a number"):
        parse_stack("rcs@low")
    with pytest.raises(ValueError, match="unknown stack 'fancy'; valid: none, rcs"):
        parse_stack("fancy")


def test_planner_names():
    from agents import PathFollower, Route

    f = PathFollower(Route.straight((0, 0), 0, 10), 3.0)
    assert make_planner("brake@2/3", f).params.confirm_n == 3
    with pytest.raises(ValueError, match="planner 'brake@3'"):
        make_planner("brake@3", f)
    with pytest.raises(ValueError, match="unknown planner 'fancy'"):
        make_planner("fancy", f)


def test_footprint_clusters_in_the_vehicle_frame():
    fp = np.array([[[10.0, 1.0], [11.0, 1.0], [11.0, 2.0], [10.0, 2.0]]])
    c = footprint_clusters(fp, (10.0, 1.0, math.pi / 2))  # ego at (10, 1) facing +y
    assert (c.x_min[0], c.x_max[0]) == pytest.approx((0.0, 1.0))
    assert (c.y_min[0], c.y_max[0]) == pytest.approx((-1.0, 0.0))


def test_stack_names_keep_the_threshold_exactly():
    assert parse_stack("saferad@-10.1234567").name == "saferad@-10.1234567"
    assert parse_stack("rcs@-10.0000001").name != parse_stack("rcs@-10").name
    assert parse_stack("rcs@-10.0").name == "rcs@-10"


def test_stack_parameter_overrides():
    s = parse_stack("saferad@-15[region_lifts=static+rcs, min_pts=3]")
    assert s.name == "saferad@-15[min_pts=3,region_lifts=rcs+static]"  # canonical order
    p = s.params()
    assert (p.rcs_thresh, p.min_pts, p.region_lifts) == (-15.0, 3, frozenset({"rcs", "static"}))
    assert parse_stack(s.name) == s  # the canonical name parses back to the same stack
    assert parse_stack("rcs@-10[eps=0.8]").params().eps == 0.8
    for bad, match in [("saferad@-10[min_pts=0]", "min_pts must be >= 1"),
                       ("oracle[min_pts=3]", "takes no parameter overrides"),
                       ("saferad@-10[colour=1]", "FIELD one of crit_thresh"),
                       ("saferad@-10[region_lifts=rcs+x]", "unknown criteria"),
                       ("saferad@-10[min_pts=3", "write NAME")]:
        with pytest.raises(ValueError, match=match):
            parse_stack(bad)


def test_an_override_reaches_the_pipeline():
    from scenarios.stacks import Perception

    perc = Perception(parse_stack("saferad@-10[min_pts=2]"))
    assert perc.pipeline.params.min_pts == 2 and perc.pipeline.treatment == "posteriori"


def test_planner_names_have_one_canonical_spelling():
    from scenarios.stacks import PLANNERS, canonical_planner

    assert {canonical_planner(t) for t in (" brake", "brake", "brake@1/1", "brake @1/1")} \
        == {"brake"}
    assert canonical_planner(" brake@2/3 ") == "brake@2/3"
    for bad, match in (("brake@0/0", "planner 'brake@0/0': confirm_k must be >= 1"),
                       ("brake@2/1", "planner 'brake@2/1'"), ("brake[x=1]", "no \\[options\\]"),
                       ("swerve", "unknown planner 'swerve'; valid: brake")):
        with pytest.raises(ValueError, match=match):
            canonical_planner(bad)
    with pytest.raises(TypeError, match="a planner is a string"):
        canonical_planner(3)
    assert set(PLANNERS) == {"brake", "track"}


def test_registries_build_planners_and_stacks_that_follow_the_protocols():
    from agents import BlindPlanner, PathFollower, Planner, Route
    from saferad import ClusterSummaries, Path, PointCloud
    from scenarios.stacks import STACKS, Perception

    f = PathFollower(Route.straight((0, 0), 0.0, 10), 3.0)
    assert isinstance(make_planner("brake", f), Planner)
    assert isinstance(make_planner("track", f), Planner)
    assert isinstance(BlindPlanner(f), Planner)
    plan = Path.constant_motion(3.0, 0.0)
    fp = np.array([[[5.0, -0.3], [5.5, -0.3], [5.5, 0.3], [5.0, 0.3]]])
    for name, d in STACKS.items():
        perc = Perception(parse_stack(name))
        assert perc.needs_truth == (name == "oracle") == d.needs_truth
        _, clusters = perc.step(PointCloud.empty(), (0.0, 0.0, 0.0), plan,
                                fp if perc.needs_truth else None)
        assert isinstance(clusters, ClusterSummaries)
        assert len(clusters) == (1 if name == "oracle" else 0)  # an empty cloud: no clusters
    with pytest.raises(ValueError, match="needs the true VRU footprints"):
        Perception(parse_stack("oracle")).step(PointCloud.empty(), (0.0, 0.0, 0.0), plan)
