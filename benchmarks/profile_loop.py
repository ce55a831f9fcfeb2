"""Where a closed-loop cycle's CPU time goes: per part, CPU µs per cycle over the catalogue
(issue 15's table), with plain process-time timers around the parts (no profiler overhead).

A part's figure includes what it calls; ``world.step`` holds ``contacts`` and ``scans``,
which holds ``radar``. Parts that a version of the code does not have are skipped, so the
script runs on older and newer trees alike (compare a branch with main by running it in
each). ``REPEATS`` seeds per scenario, stack and planner as given.

Run: ``python benchmarks/profile_loop.py [--stack saferad@-10] [--planner brake] [--seeds 2]``
"""

from __future__ import annotations

import argparse
import collections
import importlib
import time
import warnings

from scenarios import run_episode
from scenarios.catalogue import CATALOGUE

#: (module, attribute path, label) of the timed parts.
PARTS = (
    ("sim.world", "World.step", "world.step (all)"),
    ("sim.world", "World._check_contacts", "  contacts (+ VRU states)"),
    ("sim.world", "World._scan", "  scans (all)"),
    ("sim.world", "simulate_scans", "    radar simulate_scans"),
    ("sim.radar", "scan_kernel", "      radar scan_kernel"),
    ("sim.radar", "_to_scan", "      radar _to_scan"),
    ("sim.radar", "_to_scans", "      radar _to_scans"),
    ("sim.radar", "Targets.max_scatterers", "      radar max_scatterers"),
    ("sim.actors", "ActorSet.states", "ActorSet.states (every caller)"),
    ("sim.world", "World.ground_truth", "ground truth"),
    ("sim.world", "World.conflicts", "conflicts (plan + judge)"),
    ("scenarios.episode", "merge_cycle", "merge_cycle"),
    ("sim.scan", "RadarScan.to_pointcloud", "to_pointcloud"),
    ("scenarios.stacks", "Perception.step", "perception"),
    ("saferad.pipeline", "Pipeline.step", "  saferad Pipeline.step"),
    ("saferad.evaluation", "SetCounts.update", "set counts"),
    ("agents.brake", "ClusterBrakePlanner.plan", "planner plan() (brake)"),
    ("agents.brake", "ClusterBrakePlanner.act", "planner act() (brake)"),
    ("agents.track_planner", "TrackPlanner.plan", "planner plan() (track)"),
    ("agents.track_planner", "TrackPlanner.act", "planner act() (track)"),
    ("agents.tracker", "Tracker.step", "  Tracker.step"),
    ("agents.grid", "OccupancyGrid.update", "  OccupancyGrid.update"),
    ("agents.follower", "PathFollower.plan", "follower plans (every caller)"),
    ("scenarios.episode", "attribute", "brake attribution"),
    ("scenarios.episode", "vru_justified", "brake judge (vru_justified)"),
    ("scenarios.metrics", "EpisodeMetrics.observe", "metrics observe (TTC)"),
    ("scenarios.metrics", "EpisodeMetrics.braking", "metrics braking (judge)"),
    ("scenarios.metrics", "EpisodeMetrics.moved", "metrics moved"),
    ("scenarios.metrics", "EpisodeMetrics.finish", "metrics finish (PET)"),
)


def instrument(spent: collections.Counter) -> list[str]:
    """Wrap every part found with a CPU timer adding to ``spent``; the labels wrapped."""
    found = []
    for module, path, label in PARTS:
        try:
            owner = importlib.import_module(module)
            *outer, name = path.split(".")
            for attr in outer:
                owner = getattr(owner, attr)
            fn = getattr(owner, name)
        except (ImportError, AttributeError):
            continue

        def timed(*args, _fn=fn, _label=label, **kwargs):
            t0 = time.process_time_ns()
            try:
                return _fn(*args, **kwargs)
            finally:
                spent[_label] += time.process_time_ns() - t0

        setattr(owner, name, timed)
        found.append(label)
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stack", default="saferad@-10")
    ap.add_argument("--planner", default="brake")
    ap.add_argument("--seeds", type=int, default=2)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    spent: collections.Counter = collections.Counter()
    labels = instrument(spent)
    run_episode("benign", stack=args.stack, planner=args.planner, seed=0)  # warm-up
    spent.clear()
    cycles, total = 0, 0
    for name in sorted(CATALOGUE):
        for seed in range(args.seeds):
            t0 = time.process_time_ns()
            r = run_episode(name, stack=args.stack, planner=args.planner, seed=seed)
            total += time.process_time_ns() - t0
            cycles += r.cycles
    print(f"{args.stack}, planner {args.planner}: {len(CATALOGUE)} scenarios x {args.seeds} "
          f"seeds, {cycles} cycles; CPU us per cycle")
    print(f"  {'whole cycle':34s} {total / cycles / 1e3:7.0f}")
    for label in labels:
        if spent[label]:
            print(f"  {label:34s} {spent[label] / cycles / 1e3:7.0f}")


if __name__ == "__main__":
    main()
