"""Stack names for SPEC 14's extensions, and the map's prior discs reaching the pipeline."""

from __future__ import annotations

import numpy as np
import pytest

from saferad import Path, PointCloud
from scenarios.episode import run_episode
from scenarios.stacks import Perception, parse_stack


@pytest.mark.parametrize("text, field, value", [
    ("saferad@-10[accumulate=3]", "accumulate", 3),
    ("saferad@-10[min_pts_critical=2]", "min_pts_critical", 2),
    ("saferad@-10[a_priori=3]", "a_priori", 3),
    ("saferad@-10[cfar_lift_db=3]", "cfar_lift_db", 3.0),
])
def test_extension_fields_parse(text, field, value):
    s = parse_stack(text)
    assert s.name == text and parse_stack(s.name) == s
    got = getattr(s.params(), field)
    assert got == value and type(got) is type(value)
    assert s.prior is None


def test_prior_lot_parses_and_combines():
    s = parse_stack("saferad@-10[prior=lot, accumulate=3,a_priori=3]")
    assert s.prior == "lot" and s.params().accumulate == 3
    assert s.name == "saferad@-10[a_priori=3,accumulate=3,prior=lot]"
    assert parse_stack(s.name) == s


@pytest.mark.parametrize("bad, match", [
    ("saferad@-10[prior=map]", "prior must be one of lot"),
    ("saferad@-10[accumulate=2.5]", "accumulate needs an integer"),
    ("saferad@-10[accumulate=0]", "accumulate must be >= 1"),
    ("saferad@-10[min_pts_critical=5]", r"min_pts_critical must be in \[2, min_pts=4\]"),
    ("saferad@-10[cfar_lift_db=-1]", "cfar_lift_db must be non-negative"),
    ("oracle[prior=lot]", "takes no parameter overrides"),
])
def test_bad_extension_stacks(bad, match):
    with pytest.raises(ValueError, match=match):
        parse_stack(bad)


def test_prior_discs_reach_the_pipeline_only_when_asked():
    discs = np.array([[8.0, 0.0, 0.5]])
    weak = PointCloud([8.1], [0.0], [-2.0], [1.0], [-30.0])
    for text, inside in (("saferad@-10[prior=lot]", True), ("saferad@-10", False)):
        perc = Perception(parse_stack(text), prior_regions=discs)
        result, _ = perc.step(weak, (0.0, 0.0, 0.0), Path.constant_motion(0.0, 0.0),
                              np.zeros((0, 4, 2)))
        assert result.in_region[0] == inside and result.kept[0] == inside


def test_episode_with_lot_priors_keeps_more_points():
    plain = run_episode("cpnco", "saferad@-10", seed=1)
    prior = run_episode("cpnco", "saferad@-10[prior=lot]", seed=1)
    assert prior.stack == "saferad@-10[prior=lot]"
    assert prior.set_counts["F"] > plain.set_counts["F"]


def test_cfar_lift_zero_is_todays_episode_and_a_lift_reaches_the_radar():
    def summary(stack):
        d = run_episode("cpna", stack, seed=2).summary()
        d.pop("wall_time_s")
        d.pop("stack")
        return d

    plain = summary("saferad@-10")
    assert summary("saferad@-10[cfar_lift_db=0]") == plain
    lifted = summary("saferad@-10[cfar_lift_db=1]")
    assert lifted["set_counts"]["F"] > plain["set_counts"]["F"]  # weak points in regions
