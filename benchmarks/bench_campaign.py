"""Campaign throughput: episodes per second with 1 and 2 local workers, and the speed-up.

The same campaign runs into a fresh results store with each worker count (spawned process
pool, one BLAS thread per worker); the wall time includes the pool's start-up, reported
separately. Results must be identical across worker counts, and the script checks it. The
workers' CPU time per episode and the load average are printed too: on a machine busy with
other work the wall-clock speed-up says little, while equal CPU per episode shows the pool
adds no per-episode cost.

The campaign has 20 episodes per seed; the default 18 seeds (360 episodes, ≈ 15 s on one
worker) keep the work long against each worker's one-off cost of loading the compiled
kernels from the numba cache with its first episode (≈ 0.4 s, paid in parallel by the two
workers): with 6 seeds (120 episodes of ≈ 45 ms) that cost alone caps the speed-up near 1.85x.

Run: ``.venv/bin/python benchmarks/bench_campaign.py [--seeds 18]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from concurrent.futures import wait
from pathlib import Path

from saferad.parallel import local_executor
from scenarios.campaign import parse_campaign, run_campaign
from scenarios.store import ResultStore


def campaign(seeds: int):
    return parse_campaign({
        "seeds": seeds, "stacks": ["rcs@-10", "saferad@-10", "oracle", "blind"],
        "scenario": [{"name": "cpna", "ego_speed": [10, 20]}, {"name": "cpnco"},
                     {"name": "cpra_m"}, {"name": "benign"}]})


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)  # of the reaped workers
    return ru.ru_utime + ru.ru_stime


def measure(workers: int, seeds: int, folder: Path, tag: str = ""
            ) -> tuple[float, float, int, dict, float]:
    c = campaign(seeds)
    with ResultStore(folder / f"w{workers}{tag}.sqlite") as store:
        cpu0 = _children_cpu()
        t0 = time.perf_counter()
        with local_executor(workers) as ex:
            wait([ex.submit(int, 0) for _ in range(workers)])  # start every worker
            t1 = time.perf_counter()
            counts = run_campaign(c, store, ex, progress=False)
            t2 = time.perf_counter()
        cpu = _children_cpu() - cpu0
        results = {}
        for r in store.rows():
            res = dict(r.result or {})
            res.pop("wall_time_s", None)
            results[r.key] = json.dumps(res, sort_keys=True)
    return t1 - t0, t2 - t1, counts["ran"], results, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=18)
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds, alternating which worker count goes first (default 2)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows: dict[int, list] = {1: [], 2: []}
        for k in range(args.rounds):
            for workers in ((1, 2) if k % 2 == 0 else (2, 1)):
                start, run, n, results, cpu = measure(workers, args.seeds, Path(tmp),
                                                      f"r{k}")
                rows[workers].append((start, run, n, results))
                print(f"round {k + 1}, {workers} worker(s): {n} episodes in {run:.1f} s "
                      f"-> {n / run:.2f} episodes/s (pool start-up {start:.2f} s; worker CPU "
                      f"{cpu / n:.3f} s per episode incl. start-up; load average "
                      f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    # the fastest round of each: the one least disturbed by other load on the machine
    (s1, r1, _, _), (s2, r2, _, _) = (min(rows[w], key=lambda r: r[1]) for w in (1, 2))
    print(f"speed-up with 2 workers (best rounds): {r1 / r2:.2f}x (target >= 1.8x); "
          f"including start-up {(s1 + r1) / (s2 + r2):.2f}x")
    same = all(r[3] == rows[1][0][3] for w in (1, 2) for r in rows[w])
    print("results identical across worker counts and rounds:", same)


if __name__ == "__main__":
    main()
