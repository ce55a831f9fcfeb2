"""The scenario catalogue: every definition is physically valid and timed as it says."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.catalogue import CATALOGUE, build_scenario, resolve_params
from scenarios.episode import run_episode
from sim import World
from sim.geometry import boxes_overlap

CORNERS = [(name, {}) for name in CATALOGUE] + [
    ("cpna", {"ego_speed": 30, "overlap": 0.75}), ("cpna", {"ego_speed": 10, "overlap": 0.1}),
    ("cpfa", {"ego_speed": 30, "overlap": 0.9}), ("cpnco", {"ego_speed": 10, "gap": 3.0}),
    ("cbna", {"ego_speed": 30, "vru_speed": 20}), ("cbnao", {"ego_speed": 10}),
    ("cpla", {"ego_speed": 10, "vru_speed": 3, "time_to_impact": 10}),
    ("cbla", {"ego_speed": 30, "vru_speed": 20, "time_to_impact": 4}),
    ("cpra_s", {"ego_speed": 8, "distance": 1.5, "overlap": 0.25}),
    ("cpra_m", {"ego_speed": 8, "distance": 1.5}), ("cpta", {"ego_speed": 20, "radius": 12}),
    ("group_crossing", {"ego_speed": 30}),
]


@pytest.mark.parametrize("name, params", CORNERS)
def test_vrus_never_walk_through_parked_cars(name, params):
    setup = build_scenario(name, params, seed=1)
    world = World(setup.world, seed=1, radar=False)
    if not len(world.actors):
        return
    t = np.arange(0.0, setup.duration, 0.05)[:, None]
    st = world.actors.states(t[:, 0])
    sb = world.statics.box
    for a in range(len(world.actors)):
        vru = (st.x[:, a, None], st.y[:, a, None], st.heading[:, a, None],
               world.actors.length[a] / 2, world.actors.width[a] / 2)
        hit = boxes_overlap(vru, sb)
        assert not hit.any(), f"{name}: VRU {a} overlaps a static at t = {t[hit.any(1)][0]}"


@pytest.mark.parametrize("name, params", [c for c in CORNERS if c[0] != "benign"])
def test_without_braking_ego_and_vru_meet_at_the_impact_point_on_time(name, params):
    setup = build_scenario(name, params, seed=0)
    r = run_episode(setup, "blind", seed=0, trace=True)
    assert r.contact
    assert r.contact_time_s == pytest.approx(setup.t_impact, abs=0.12)
    # where across the ego's leading edge the VRU is, from the right (0) to the left (1)
    c = min(r.trace, key=lambda c: abs(c.t - r.contact_time_s))
    x, y, yaw = c.ego_pose
    centre = c.vru_footprints[0].mean(axis=0)
    lateral = -math.sin(yaw) * (centre[0] - x) + math.cos(yaw) * (centre[1] - y)
    overlap = (lateral + 1.9 / 2) / 1.9
    expected = resolve_params(name, params)["overlap"]
    assert overlap == pytest.approx(expected, abs=0.12)


def test_benign_never_conflicts():
    r = run_episode("benign", "blind", seed=0)
    assert not r.contact and r.set_counts is None
    assert not math.isnan(r.time_to_goal_s)


def test_cross_parameter_errors_are_raised_when_building():
    with pytest.raises(ValueError, match="ego_speed must exceed"):
        build_scenario("cbla", {"ego_speed": 15, "vru_speed": 20})
