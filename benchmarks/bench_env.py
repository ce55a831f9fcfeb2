"""Env steps per second: ParkingVRU-v0 (10 VRUs, 20 parked cars, 4 radars on, no rendering)
against highway-env's own parking-v0, both measured in this run (issue #3: target >= 1.0x).

Each figure is the median of ``REPEATS`` interleaved rounds of ``STEPS`` random-action
steps, resets included (interleaved so that load from other processes hits all alike).
ParkingVRU-v0 steps 0.1 s (about 5.5 radar scans per step); parking-v0 steps 0.2 s (5 Hz
policy), so a second line compares simulated seconds per wall second, and a third runs
ParkingVRU-v0 at dt = 0.2 s (about 11 scans per step) for a like-for-like step.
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


def main() -> None:
    warnings.simplefilter("ignore")
    import highway_env  # noqa: F401  registers parking-v0

    import sim  # noqa: F401  registers saferad/ParkingVRU-v0

    envs = {
        "base": gym.make("parking-v0", render_mode=None),
        "ours": gym.make("saferad/ParkingVRU-v0"),
        "ours_02": gym.make("saferad/ParkingVRU-v0", config={"dt": 0.2}),
    }
    for env in envs.values():
        rate(env, 50, 0)  # warm-up: imports, caches
    # interleaved rounds, so that load from other processes hits all three alike
    runs: dict[str, list[float]] = {k: [] for k in envs}
    for r in range(1, REPEATS + 1):
        for k, env in envs.items():
            runs[k].append(rate(env, STEPS, r))
    base, ours, ours_02 = (statistics.median(runs[k]) for k in ("base", "ours", "ours_02"))
    ratio = statistics.median(o / b for o, b in zip(runs["ours"], runs["base"], strict=True))
    ratio_02 = statistics.median(o / b for o, b in zip(runs["ours_02"], runs["base"],
                                                        strict=True))
    env = gym.make("saferad/ParkingVRU-v0").unwrapped
    env.reset(seed=0)
    w = env.world
    scans = sum(len(env.world.step(0.5, 0.0).scans) for _ in range(100))
    print(f"load: {len(w.actors)} VRUs, {w.n_parked} parked cars, "
          f"{len(w.radar_params.mountings)} radars, {scans / 100:.1f} scans per 0.1 s step")
    print(f"highway-env parking-v0 (dt 0.2 s):    {base:8.1f} steps/s   runs "
          f"{[round(v) for v in runs['base']]}")
    print(f"saferad/ParkingVRU-v0 (dt 0.1 s):     {ours:8.1f} steps/s   ratio {ratio:.2f}x")
    print(f"  simulated seconds per second:       {ours * 0.1:8.1f} vs {base * 0.2:.1f}"
          f"   ratio {ratio / 2:.2f}x")
    print(f"saferad/ParkingVRU-v0 (dt 0.2 s):     {ours_02:8.1f} steps/s   ratio "
          f"{ratio_02:.2f}x")
    print(f"(medians of {REPEATS} interleaved rounds of {STEPS} random steps incl. resets; "
          f"ratios are per-round medians; numpy {np.__version__})")


if __name__ == "__main__":
    main()
