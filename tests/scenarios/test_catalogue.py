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
    ("cpfa", {"ego_speed": 30, "overlap": 0.9}), ("cpnco", {"ego_speed": 10}),
    ("cpnco", {"ego_speed": 30, "overlap": 0.75}),
    ("cbna", {"ego_speed": 30, "vru_speed": 20}), ("cbnao", {"ego_speed": 10}),
    ("cbfa", {"ego_speed": 10, "overlap": 0.25}),
    ("cpla", {"ego_speed": 10, "vru_speed": 3}), ("cbla", {"ego_speed": 30, "vru_speed": 18}),
    ("cpra_s", {"ego_speed": 8, "overlap": 0.25, "variant": "child"}),
    ("cpra_m", {"ego_speed": 8, "variant": "child"}),
    ("cpta", {"ego_speed": 20, "direction": "same"}), ("cpta", {"ego_speed": 10}),
    ("aisle_turn", {"ego_speed": 20, "radius": 12}), ("group_crossing", {"ego_speed": 30}),
]


@pytest.mark.parametrize("name, params", CORNERS)
@pytest.mark.parametrize("variation", ["none", "naturalistic"])
def test_vrus_never_walk_through_parked_cars(name, params, variation):
    for seed in (1, 2, 3) if variation != "none" else (1,):
        setup = build_scenario(name, params, seed=seed, variation=variation)
        world = World(setup.world, seed=1, radar=False)
        t = np.arange(-2.0, setup.duration, 0.05)
        st = world.actors.states(t)
        sb = world.statics.box
        for a in range(len(world.actors)):
            vru = (st.x[:, a, None], st.y[:, a, None], st.heading[:, a, None],
                   world.actors.length[a] / 2, world.actors.width[a] / 2)
            hit = boxes_overlap(vru, sb)
            assert not hit.any(), f"{name} seed {seed}: VRU {a} hits a static at " \
                                  f"t = {t[hit.any(1)][0]}"


def expected_overlap(name: str, params: dict) -> float:
    """Where across the ego's leading edge the VRU's impact point is, from the ego's right
    (forward) or from its right looking rearward (reversing)."""
    p = resolve_params(name, params)
    if name in ("cpra_m", "cpta"):
        return 0.5
    return p["overlap"]


SIMULATED = [("cpna", {}), ("cpna", {"ego_speed": 30, "overlap": 0.75}), ("cpfa", {}),
             ("cpnco", {"ego_speed": 10}), ("cbna", {}), ("cbnao", {"ego_speed": 30}),
             ("cbfa", {}), ("cpla", {"ego_speed": 10}), ("cbla", {}),
             ("cpra_s", {"overlap": 0.25}), ("cpra_m", {"variant": "child", "ego_speed": 8}),
             ("cpta", {"ego_speed": 10}), ("cpta", {"ego_speed": 20}),
             ("group_crossing", {}), ("stationary_ped", {}), ("aisle_turn", {})]


@pytest.mark.parametrize("name, params", SIMULATED)
def test_without_braking_ego_and_vru_meet_at_the_impact_point_on_time(name, params):
    setup = build_scenario(name, params, seed=0)
    r = run_episode(setup, "blind", seed=0, trace=True)
    assert r.contact
    assert r.contact_time_s == pytest.approx(setup.t_impact, abs=0.12)
    c = min(r.trace, key=lambda c: abs(c.t - r.contact_time_s))
    x, y, yaw = c.ego_pose
    centre = c.vru_footprints[0].mean(axis=0)
    lateral = -math.sin(yaw) * (centre[0] - x) + math.cos(yaw) * (centre[1] - y)
    if name.startswith("cpra"):
        lateral = -lateral  # looking rearward, the ego's right is world left
    overlap = (lateral + 1.9 / 2) / 1.9
    assert overlap == pytest.approx(expected_overlap(name, params), abs=0.12)


def test_benign_never_conflicts():
    r = run_episode("benign", "blind", seed=0)
    assert not r.contact and r.set_counts is None
    assert not math.isnan(r.time_to_goal_s)


def test_range_and_choice_errors_are_raised_when_resolving():
    with pytest.raises(ValueError, match="outside"):
        resolve_params("cpla", {"vru_speed": 11})
    with pytest.raises(ValueError, match="variant='teen' is not one of adult, child"):
        resolve_params("cpra_s", {"variant": "teen"})
    with pytest.raises(ValueError, match="unknown variation 'wild'"):
        build_scenario("cpna", variation="wild")


def test_every_scenario_says_where_it_comes_from():
    sources = {n: d.source for n, d in CATALOGUE.items()}
    assert {n for n, s in sources.items() if s == "testbed"} == {
        "group_crossing", "stationary_ped", "aisle_turn", "benign"}
    assert sources["cpnco"] == "Euro NCAP CPNCO" and sources["cpra_s"] == "Euro NCAP CPRA/Cs"


def test_scenarios_list_marks_each_scenario(capsys):
    from scenarios.cli import main

    assert main(["scenarios", "list"]) == 0
    out = capsys.readouterr().out
    assert "cpnco [Euro NCAP CPNCO]:" in out and "benign [testbed]:" in out
    assert "variant        default adult, one of adult, child" in out
    assert "protocol values 10, 15, 20, 25, 30" in out
