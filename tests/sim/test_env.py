from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from sim_fixtures import standing

import sim
from saferad import Path
from sim import PEDESTRIAN, EnvConfig, LotLayout, ParkingVRUEnv, Scenario

SMALL = {"n_parked": 8, "n_pedestrians": 2, "n_groups": 0, "n_children": 1, "n_cyclists": 1}


def test_registered_on_import_and_check_env_passes_without_warnings():
    assert sim.ENV_ID == "saferad/ParkingVRU-v0"
    for mode in (None, "rgb_array"):
        env = gym.make("saferad/ParkingVRU-v0", render_mode=mode, config=SMALL)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped, skip_render_check=False)
            # and through gym.make's own checker wrappers
            env.reset(seed=0)
            for _ in range(3):
                env.step(env.action_space.sample())
            if mode:
                env.render()
        env.close()


def _episode(seed, steps=25):
    env = ParkingVRUEnv(SMALL)
    obs, info = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(99)  # the same actions for every run
    for _ in range(steps):
        obs, r, te, tr, info = env.step(rng.uniform(-0.3, 1.0, 2).astype(np.float32))
        out.append({**obs, "r": np.array(r)})
        if te or tr:
            break
    return out


def test_seeding_reproduces_the_episode_bit_for_bit():
    a, b, c = _episode(7), _episode(7), _episode(8)
    assert len(a) == len(b)
    for oa, ob in zip(a, b, strict=True):
        for k in oa:
            assert oa[k].tobytes() == ob[k].tobytes(), k
    assert any(oa["points"].tobytes() != oc["points"].tobytes()
               for oa, oc in zip(a, c, strict=False))
    assert sum(int(o["mask"].sum()) for o in a) > 100  # the radar really is in the loop


def test_observation_layout_matches_the_world():
    env = ParkingVRUEnv(SMALL)
    env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(np.array([0.5, 0.0], dtype=np.float32))
    w = env.world
    merged = w.merged_scan()
    n = int(obs["mask"].sum())
    assert n == min(len(merged), env.config.max_points)
    x, y = merged.in_frame_of(w.ego.pose)
    pts = obs["points"][:n]
    near = np.argsort(np.hypot(x, y), kind="stable")[:n]  # the nearest max_points kept
    np.testing.assert_allclose(np.sort(pts[:, 0]), np.sort(x[near].astype(np.float32)),
                               rtol=1e-6, atol=1e-5)
    assert np.all(np.diff(np.hypot(pts[:, 0], pts[:, 1])) >= -1e-4)  # nearest first
    assert np.all(obs["points"][n:] == 0)
    assert np.all((pts[:, 5] >= 0) & (pts[:, 5] < 0.2))  # scans at most one cycle old (+dt)
    assert obs["ego"][0] == pytest.approx(w.ego.v)


def test_action_mapping_and_progress_reward():
    env = ParkingVRUEnv(SMALL)
    env.reset(seed=0)
    # the longitudinal command acts after the ego's 0.2 s actuation dead time, steering at once
    _, r, *_ = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert env.world.ego.accel == 0.0 and env.world.ego.steer == 0.0
    assert r == pytest.approx(2.0 * 0.1)  # metres gained at v0 2 m/s, not accelerating yet
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    env.step(np.array([-1.0, -1.0], dtype=np.float32))
    assert env.world.ego.accel == 2.0 and env.world.ego.steer == -0.6
    env.step(np.array([0.0, 0.0], dtype=np.float32))
    env.step(np.array([0.0, 0.0], dtype=np.float32))
    assert env.world.ego.accel == -6.0
    env.step(np.array([0.0, 0.0], dtype=np.float32))
    assert env.world.ego.accel == 0.0


def _ped_ahead(rng):
    return Scenario(layout=LotLayout(walls=False), n_parked=0, ego_start=(0.0, 0.0, 0.0, 3.0),
                    vrus=(standing(PEDESTRIAN, 9.0, 0.0, facing=(1.0, 0.0)),))


def test_contact_terminates_with_penalty_and_ground_truth():
    env = ParkingVRUEnv({"scenario": _ped_ahead})
    _, info = env.reset(seed=0)
    assert info["in_conflict"]  # driving on at 3 m/s reaches it within 3 s
    assert info["min_distance_m"] == pytest.approx(9.0 - 0.25 - 3.8)
    for _ in range(40):
        _, r, te, tr, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
        if te:
            break
    assert te and not tr and info["contact"]
    assert info["impact_speed_mps"] == pytest.approx(3.0)
    assert info["contact_track_id"] == env.world.track_ids[0]
    assert r < -10.0


def test_truncated_on_time():
    env = ParkingVRUEnv({**SMALL, "episode_seconds": 0.5})
    env.reset(seed=1)
    flags = [env.step(np.array([-1.0, 0.0], dtype=np.float32))[3] for _ in range(5)]
    assert flags == [False, False, False, False, True]


def test_rendered_frames_are_not_blank():
    env = ParkingVRUEnv(SMALL, render_mode="rgb_array")
    env.reset(seed=2)
    for _ in range(3):
        env.step(np.array([0.5, 0.0], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (450, 800, 3) and frame.dtype == np.uint8
    colours = np.unique(frame.reshape(-1, 3), axis=0)
    assert len(colours) > 10  # road, markings, cars, VRUs, points
    assert frame.mean() > 40  # not the black frame of SDL's dummy driver
    # the ego is drawn in its green
    assert np.any(np.all(frame == (50, 200, 0), axis=-1))
    env.unwrapped.set_overlay(path=Path.constant_motion(4.0, 0.3))
    with_tube = env.render()
    assert np.count_nonzero(np.any(with_tube != frame, axis=-1)) > 200


def test_bad_config_and_actions():
    with pytest.raises(ValueError, match="unknown ParkingVRUEnv config key"):
        ParkingVRUEnv({"n_parkd": 3})
    with pytest.raises(ValueError, match="max_points"):
        EnvConfig(max_points=0)
    env = ParkingVRUEnv(SMALL)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be 2 finite"):
        env.step(np.array([np.nan, 0.0]))


def test_episode_is_identical_across_processes():
    # bit-exact seeding must not hinge on anything process-local (hash seeds, ids)
    import hashlib
    import os
    import subprocess
    import sys

    code = (
        "import hashlib, numpy as np, sim\n"
        "env = sim.ParkingVRUEnv({'n_parked': 6, 'n_pedestrians': 2, 'n_groups': 0,"
        " 'n_cyclists': 1})\n"
        "obs, _ = env.reset(seed=21)\n"
        "h = hashlib.sha256(obs['points'].tobytes())\n"
        "for k in range(15):\n"
        "    obs, r, *_ = env.step(np.array([0.6, 0.1 * np.sin(k)], dtype=np.float32))\n"
        "    h.update(obs['points'].tobytes()); h.update(obs['ego'].tobytes())\n"
        "print(h.hexdigest(), env.world.track_ids[0])\n"
    )
    outs = []
    for hash_seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        outs.append(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                   text=True, timeout=120, check=True).stdout)
    assert outs[0] == outs[1]
    assert len(outs[0].split()[0]) == len(hashlib.sha256().hexdigest())
