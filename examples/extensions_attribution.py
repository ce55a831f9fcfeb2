"""Did an extension brake for the VRU, or for something else? (issue 13's warning).

For each stack and seed, runs the episode with its trace and classifies the first brake:
``for VRU`` when a point of set B (a VRU detection in conflict with the plan) had been
clustered in that cycle or before; ``early`` when the ego braked before any B point was ever
clustered (the cluster it braked for was something else: clutter, a parked car's edge, an
accumulated phantom); ``none`` when it never braked. Also counts the cycles with a B point
clustered and the mean clusters per cycle (the cost side).

Run: ``python examples/extensions_attribution.py [--seeds 10] [--scenarios cpnco cpna]
[--stacks saferad@-10 "saferad@-10[accumulate=3]"] [--planner brake]``
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from scenarios.episode import run_episode

STACKS = ["rcs@-10", "saferad@-10", "saferad@-10[accumulate=3]",
          "saferad@-10[min_pts_critical=2]", "saferad@-10[a_priori=3]",
          "saferad@-10[prior=lot]", "saferad@-10[region_lifts=rcs+static]",
          "saferad@-10[accumulate=3,a_priori=3]", "saferad@-10[accumulate=3,min_pts_critical=2]",
          "saferad@-10[accumulate=3,prior=lot]"]


def classify(scenario: str, stack: str, planner: str, seed: int) -> tuple[str, bool, int, float]:
    r = run_episode(scenario, stack, planner, seed, trace=True)
    seen_vru, first = False, "none"
    b_cycles, clusters = 0, []
    for rec in r.trace:
        hit = bool(np.any(rec.truth & (rec.result.labels >= 0))) if rec.result else False
        b_cycles += hit
        seen_vru |= hit
        clusters.append(len(rec.clusters))
        if rec.braking and first == "none":
            first = "for VRU" if seen_vru else "early"
    return first, r.contact, b_cycles, float(np.mean(clusters))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--scenarios", nargs="+", default=["cpnco", "cpna", "cbnao"])
    ap.add_argument("--stacks", nargs="+", default=STACKS)
    ap.add_argument("--planner", default="brake")
    args = ap.parse_args()
    print(f"| stack | first brake for VRU / early / none | contacts | cycles with B "
          f"clustered (mean) | clusters per cycle | ({', '.join(args.scenarios)}, "
          f"{args.seeds} seeds, planner {args.planner}) |")
    print("|---|---|---|---|---|")
    for stack in args.stacks:
        kinds: Counter[str] = Counter()
        contacts, bc, cl = 0, [], []
        for sc in args.scenarios:
            for seed in range(args.seeds):
                first, contact, b_cycles, clusters = classify(sc, stack, args.planner, seed)
                kinds[first] += 1
                contacts += contact
                bc.append(b_cycles)
                cl.append(clusters)
        print(f"| `{stack}` | {kinds['for VRU']} / {kinds['early']} / {kinds['none']} | "
              f"{contacts} / {sum(kinds.values())} | {np.mean(bc):.1f} | {np.mean(cl):.2f} |")


if __name__ == "__main__":
    main()
