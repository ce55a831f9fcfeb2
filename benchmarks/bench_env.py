"""Env steps per second: ParkingVRU-v0 (10 VRUs, 20 parked cars, 4 radars on, no rendering)
against highway-env's own parking-v0, both measured in this run (issue #3: target >= 1.0x).

Each figure is the median of ``REPEATS`` runs of ``STEPS`` random-action steps, resets
included. ParkingVRU-v0 steps 0.1 s (about 5.4 radar scans per step); parking-v0 steps
0.2 s (5 Hz policy), so a second line compares simulated seconds per wall second too, and a
third runs ParkingVRU-v0 at dt = 0.2 s (about 11 scans per step) for a like-for-like step.
Run: ``.venv/bin/python benchmarks/bench_env.py [STEPS]``.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings

import gymnasium as gym
import numpy as np

STEPS = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
REPEATS = 3


def rate(env: gym.Env, steps: int, seed: int) -> float:
    env.reset(seed=seed)
    env.action_space.seed(seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def measure(make) -> float:
    env = make()
    rate(env, 50, 0)  # warm-up: imports, caches
    return statistics.median(rate(env, STEPS, s) for s in range(1, REPEATS + 1))


def main() -> None:
    warnings.simplefilter("ignore")
    import highway_env  # noqa: F401  registers parking-v0

    import sim  # noqa: F401  registers saferad/ParkingVRU-v0

    base = measure(lambda: gym.make("parking-v0", render_mode=None))
    ours = measure(lambda: gym.make("saferad/ParkingVRU-v0"))
    ours_02 = measure(lambda: gym.make("saferad/ParkingVRU-v0", config={"dt": 0.2}))
    env = gym.make("saferad/ParkingVRU-v0").unwrapped
    env.reset(seed=0)
    w = env.world
    scans = sum(len(env.world.step(0.5, 0.0).scans) for _ in range(100))
    print(f"load: {len(w.actors)} VRUs, {w.n_parked} parked cars, "
          f"{len(w.radar_params.mountings)} radars, {scans / 100:.1f} scans per 0.1 s step")
    print(f"highway-env parking-v0 (dt 0.2 s):    {base:8.1f} steps/s")
    print(f"saferad/ParkingVRU-v0 (dt 0.1 s):     {ours:8.1f} steps/s   ratio {ours / base:.2f}x")
    print(f"  simulated seconds per second:       {ours * 0.1:8.1f} vs {base * 0.2:.1f}"
          f"   ratio {ours * 0.1 / (base * 0.2):.2f}x")
    print(f"saferad/ParkingVRU-v0 (dt 0.2 s):     {ours_02:8.1f} steps/s   ratio "
          f"{ours_02 / base:.2f}x")
    print(f"(median of {REPEATS} x {STEPS} random steps incl. resets; numpy "
          f"{np.__version__})")


if __name__ == "__main__":
    main()
