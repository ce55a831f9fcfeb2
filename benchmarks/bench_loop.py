"""Closed-loop cycle cost: CPU time per 73.5 ms perception cycle over the catalogue, against
highway-env's ``parking-v0`` steps per second measured in the same run (issue 15: cycle
<= 1.0 ms median, ratio >= 4.5).

For every catalogue scenario at its defaults, ``REPEATS`` episodes (seeds 0..REPEATS-1) run
with the stack given (default ``saferad@-10``) and the planner given (default the campaign
default); a scenario's cycle cost is its episodes' CPU time (``time.process_time``, so load
from other processes does not count) divided by their cycles. The figure is the median over
scenarios; the script prints the spread too. ``parking-v0`` is timed the same way (CPU time
per ``env.step`` with random actions, resets excluded), interleaved with our rounds.

Run: ``.venv/bin/python benchmarks/bench_loop.py [--stack saferad@-10] [--planner NAME]``
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np

from scenarios import run_episode
from scenarios.catalogue import CATALOGUE

REPEATS = 2


def loop_cost(name: str, stack: str, planner: str | None, seeds: range) -> tuple[float, int]:
    """CPU seconds per cycle of ``name`` over ``seeds``, and the cycles run."""
    cpu, cycles = 0.0, 0
    for seed in seeds:
        kwargs = {} if planner is None else {"planner": planner}
        t0 = time.process_time()
        r = run_episode(name, stack=stack, seed=seed, **kwargs)
        cpu += time.process_time() - t0
        cycles += r.cycles
    return cpu / cycles, cycles


def parking_cost(env: gym.Env, steps: int, seed: int) -> float:
    """CPU seconds per ``parking-v0`` step (random actions; resets not counted)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    spent = 0.0
    for _ in range(steps):
        action = env.action_space.sample()
        t0 = time.process_time()
        _, _, term, trunc, _ = env.step(action)
        spent += time.process_time() - t0
        if term or trunc:
            env.reset()
    return spent / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stack", default="saferad@-10")
    ap.add_argument("--planner", default=None, help="default: the campaign default")
    ap.add_argument("--steps", type=int, default=300, help="parking-v0 steps per round")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import highway_env  # noqa: F401  registers parking-v0

    base_env = gym.make("parking-v0", render_mode=None)
    parking_cost(base_env, 20, 0)
    run_episode("benign", stack=args.stack, seed=0)  # warm-up: imports, JIT caches
    names = sorted(CATALOGUE)
    per_scenario: dict[str, float] = {}
    base_runs: list[float] = []
    total_cycles = 0
    for i, name in enumerate(names):
        cost, n = loop_cost(name, args.stack, args.planner, range(REPEATS))
        per_scenario[name] = cost
        total_cycles += n
        if i % 3 == 0:  # interleave the baseline with our rounds
            base_runs.append(parking_cost(base_env, args.steps, i))
    ours = statistics.median(per_scenario.values())
    base = statistics.median(base_runs)
    for name in names:
        print(f"  {name:16s} {per_scenario[name] * 1e6:8.0f} us/cycle")
    print(f"closed loop ({args.stack}, {len(names)} scenarios x {REPEATS} seeds, "
          f"{total_cycles} cycles): median {ours * 1e6:.0f} us CPU per cycle "
          f"(min {min(per_scenario.values()) * 1e6:.0f}, max "
          f"{max(per_scenario.values()) * 1e6:.0f}) = {1 / ours:.0f} cycles/s")
    print(f"highway-env parking-v0: {base * 1e6:.0f} us CPU per step = {1 / base:.0f} steps/s "
          f"(median of {len(base_runs)} rounds of {args.steps})")
    print(f"ratio cycles/s : parking-v0 steps/s = {base / ours:.2f}x  "
          f"(target >= 4.5; cycle target <= 1000 us; numpy {np.__version__})")


if __name__ == "__main__":
    main()
