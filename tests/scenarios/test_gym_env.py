"""Catalogue scenarios through gymnasium: ids, scenario by name, spec, units, layering."""

from __future__ import annotations

import itertools
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim
from scenarios.catalogue import CATALOGUE, build_scenario
from scenarios.gym_env import CatalogueEnv


def test_import_sim_registers_an_id_per_scenario_without_importing_scenarios():
    code = ("import sys, gymnasium, sim\n"
            "assert 'scenarios' not in sys.modules, 'sim imported the top layer'\n"
            "spec = gymnasium.spec('saferad/CPNA-v0')\n"
            "print(spec.entry_point, spec.max_episode_steps, spec.kwargs)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["scenarios.gym_env:make_env", "400", "{'scenario':", "'cpna'}"]


def test_ids_and_catalogue_agree_both_ways():
    assert sorted(sim.SCENARIO_IDS.values()) == sorted(CATALOGUE), \
        "a catalogue scenario without a gym id (or an id without a scenario): edit " \
        "sim.SCENARIO_IDS"
    for env_id, name in sim.SCENARIO_IDS.items():
        spec = gym.spec(env_id)
        assert spec.kwargs == {"scenario": name}
        assert spec.max_episode_steps == sim.MAX_EPISODE_STEPS
    assert gym.spec(sim.ENV_ID).max_episode_steps == sim.MAX_EPISODE_STEPS


def test_the_step_cap_never_cuts_a_catalogue_scenario_short():
    dt = sim.EnvConfig().dt
    longest = 0.0
    for name, sdef in CATALOGUE.items():
        keys = list(sdef.params)
        for combo in itertools.product(*((sdef.params[k].lo, sdef.params[k].hi)
                                         for k in keys)):
            try:
                setup = build_scenario(name, dict(zip(keys, combo, strict=True)))
            except ValueError:  # a cross-parameter check rejects the combination
                continue
            longest = max(longest, setup.duration)
    assert 20.0 < longest < sim.MAX_EPISODE_STEPS * dt


@pytest.mark.parametrize("how", ["by name", "by id"])
def test_check_env_passes_for_a_catalogue_scenario(how):
    if how == "by name":
        env = gym.make("saferad/ParkingVRU-v0", scenario="cpra_s", params={"ego_speed": 3.0})
    else:
        env = gym.make("saferad/CPRA-Cs-v0", params={"ego_speed": 3.0})
    assert isinstance(env.unwrapped, CatalogueEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    _, info = env.reset(seed=4)
    assert info["scenario"] == "cpra_s" and info["params"]["ego_speed"] == 3.0
    assert env.unwrapped.world.ego.v == pytest.approx(-3.0 / 3.6)  # reversing at 3 km/h
    env.close()


def _rollout(env, seed, steps=12):
    obs, _ = env.reset(seed=seed)
    out = [obs["points"].tobytes() + obs["ego"].tobytes()]
    for _ in range(steps):
        obs, r, te, tr, _ = env.step(np.array([0.2, 0.0], dtype=np.float32))
        out.append(obs["points"].tobytes() + obs["ego"].tobytes() + np.float64(r).tobytes())
        if te or tr:
            break
    return out


def test_name_and_id_give_the_same_episode_bit_for_bit():
    a = _rollout(gym.make("saferad/ParkingVRU-v0", scenario="cpna", params={"overlap": 0.75}), 3)
    b = _rollout(gym.make("saferad/CPNA-v0", params={"overlap": 0.75}), 3)
    c = _rollout(gym.make("saferad/CPNA-v0", params={"overlap": 0.75}), 4)
    assert a == b
    assert a != c  # another seed: other parked cars and radar noise


def test_reward_counts_progress_along_the_route_when_reversing():
    env = CatalogueEnv("cpra_s", {"ego_speed": 4.0, "distance": 4.5})
    env.reset(seed=0)
    _, r, te, tr, info = env.step(np.array([0.0, 0.0], dtype=np.float32))  # coast
    # 4 km/h backwards for one 0.1 s step: 0.111 m along the route (the aisle x is unchanged)
    assert not (te or tr)
    assert r == pytest.approx(4.0 / 3.6 * 0.1, rel=1e-6)


def test_coasting_into_a_crossing_gives_contact_with_units_in_info():
    env = gym.make("saferad/CPNA-v0", params={"ego_speed": 20.0})
    _, info = env.reset(seed=1)
    assert {"t_s", "min_distance_m", "impact_speed_mps", "contact"} <= set(info)
    assert "impact_speed" not in info and "min_distance" not in info
    for _ in range(200):
        _, _, te, tr, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
        if te or tr:
            break
    # the catalogue times the crossing so that an unbraked ego meets the pedestrian
    assert te and info["contact"]
    assert info["impact_speed_mps"] == pytest.approx(20.0 / 3.6, rel=1e-6)
    assert info["min_distance_m"] == 0.0


def test_truncated_at_the_scenario_duration():
    env = CatalogueEnv("cpta", None, {"radar": False})
    env.reset(seed=0)
    duration = env.setup.duration
    steps, tr = 0, False
    while not tr:
        _, _, te, tr, _ = env.step(np.array([0.0, -1.0], dtype=np.float32))  # circles
        assert not te
        steps += 1
    assert steps == int(np.ceil(duration / 0.1 - 1e-9))


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown scenario"):
        gym.make("saferad/ParkingVRU-v0", scenario="cpxx")
    with pytest.raises(ValueError, match="outside"):
        gym.make("saferad/CPNA-v0", params={"ego_speed": 90.0})
    with pytest.raises(ValueError, match="no parameter"):
        gym.make("saferad/CPNA-v0", params={"speed": 10.0})
    with pytest.raises(ValueError, match="need a scenario"):
        gym.make("saferad/ParkingVRU-v0", params={"ego_speed": 10.0})
    with pytest.raises(TypeError, match="catalogue name"):
        CatalogueEnv(3)
    with pytest.raises(ValueError, match="not both"):
        CatalogueEnv("cpna", config={"scenario": lambda rng: None})
