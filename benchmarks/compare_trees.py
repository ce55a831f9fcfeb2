"""Closed-loop cycle cost of two source trees, paired per scenario and seed (issue 15): for
every catalogue scenario, one process per tree runs the same seeds, the trees alternating
(A B, then B A, ...), so both see the same load; a scenario's figure is its episodes' CPU
time per cycle, and the ratio A / B per scenario is the paired comparison.

Each tree runs with its own sources (``PYTHONPATH``) and numba cache (``<tree>/.numba_cache``)
and a warm-up episode first (imports and the cache load are not timed). Results of the two
trees are compared too: a speed change must leave every episode identical.

Run: ``python benchmarks/compare_trees.py /work/main /work/wt-speed3 [--planner brake]
[--seeds 2]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

PROBE = """
import json, sys, time, warnings
warnings.simplefilter("ignore")
from scenarios import run_episode
name, stack, planner, seeds = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
run_episode("benign", stack=stack, planner=planner, seed=0)  # warm-up
cpu, cycles, out = 0, 0, []
for seed in range(seeds):
    t0 = time.process_time_ns()
    r = run_episode(name, stack=stack, planner=planner, seed=seed)
    cpu += time.process_time_ns() - t0
    cycles += r.cycles
    s = r.summary()
    s.pop("wall_time_s", None)
    out.append(json.dumps(s, sort_keys=True, default=str))
print(json.dumps({"us": cpu / cycles / 1e3, "results": out}))
"""


def run(tree: str, name: str, stack: str, planner: str, seeds: int) -> dict:
    env = {**os.environ, "PYTHONPATH": tree, "NUMBA_CACHE_DIR": os.path.join(tree, ".numba_cache"),
           "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "-c", PROBE, name, stack, planner, str(seeds)],
                         cwd=tree, env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree_a")
    ap.add_argument("tree_b")
    ap.add_argument("--stack", default="saferad@-10")
    ap.add_argument("--planner", default="brake")
    ap.add_argument("--seeds", type=int, default=2)
    args = ap.parse_args()
    sys.path.insert(0, args.tree_b)
    from scenarios.catalogue import CATALOGUE

    a_us, b_us, ratios, same = [], [], [], True
    print(f"{'scenario':16s} {'A us':>8s} {'B us':>8s} {'A/B':>6s}")
    for i, name in enumerate(sorted(CATALOGUE)):
        trees = (args.tree_a, args.tree_b) if i % 2 == 0 else (args.tree_b, args.tree_a)
        got = {t: run(t, name, args.stack, args.planner, args.seeds) for t in trees}
        a, b = got[args.tree_a], got[args.tree_b]
        same &= a["results"] == b["results"]
        a_us.append(a["us"])
        b_us.append(b["us"])
        ratios.append(a["us"] / b["us"])
        print(f"{name:16s} {a['us']:8.0f} {b['us']:8.0f} {ratios[-1]:6.2f}"
              f"{'' if a['results'] == b['results'] else '  results differ'}")
    print(f"median CPU per cycle: A {statistics.median(a_us):.0f} us, B "
          f"{statistics.median(b_us):.0f} us; paired A/B per scenario: median "
          f"{statistics.median(ratios):.2f} (min {min(ratios):.2f}, max {max(ratios):.2f}); "
          f"{args.stack}, planner {args.planner}, {args.seeds} seeds; results "
          f"{'identical' if same else 'DIFFER'}")


if __name__ == "__main__":
    main()
