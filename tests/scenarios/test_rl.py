"""The cluster-observation wrapper around ParkingVRUEnv."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim  # noqa: F401  (registers saferad/ParkingVRU-v0)
from scenarios.rl import CLUSTER_FIELDS, ClusterObservation


def make(stack="saferad@-10"):
    env = gym.make("saferad/ParkingVRU-v0", config={"episode_seconds": 3.0})
    return ClusterObservation(env, stack=stack, max_clusters=16)


def test_observations_are_in_the_space_and_seeded():
    env = make("none")  # no filter: the parked cars always form clusters
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    seen = 0
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array([0.3, 0.0], dtype=np.float32))
        assert env.observation_space.contains(obs)
        seen += int(obs["mask"].sum())
        assert np.all(obs["clusters"][obs["mask"] == 0] == 0)
        if term or trunc:
            break
    assert seen > 0  # a lively lot gives clusters
    again = make("none")
    o2, _ = again.reset(seed=3)
    for _ in range(5):
        o2, *_ = again.step(np.array([0.3, 0.0], dtype=np.float32))
    env.reset(seed=3)
    for _ in range(5):
        o1, *_ = env.step(np.array([0.3, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(o1["clusters"], o2["clusters"])


def test_oracle_stack_observes_the_true_vrus():
    env = make("oracle")
    obs, _ = env.reset(seed=0)
    n_vru = len(env.unwrapped.world.actors)
    assert obs["mask"].sum() == min(n_vru, 16)
    assert len(CLUSTER_FIELDS) == obs["clusters"].shape[1]


def test_passes_the_env_checker():
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(make().unwrapped, skip_render_check=True)
        check_env(make(), skip_render_check=True)
    # gymnasium always notes that a wrapped env is not the raw one: that one is expected
    ours = [x for x in w if "recommend using the raw environment" not in str(x.message)]
    assert not ours, [str(x.message) for x in ours]


def test_bad_arguments():
    with pytest.raises(ValueError, match="max_clusters"):
        ClusterObservation(gym.make("saferad/ParkingVRU-v0"), max_clusters=0)
    with pytest.raises(ValueError, match="unknown stack"):
        ClusterObservation(gym.make("saferad/ParkingVRU-v0"), stack="lidar")
