"""Campaign throughput: episodes per second with 1 and 2 local workers, and the speed-up.

The same campaign runs into a fresh results store with each worker count (spawned process
pool, one BLAS thread per worker); the wall time includes the pool's start-up, reported
separately. Results must be identical across worker counts, and the script checks it.

Run: ``.venv/bin/python benchmarks/bench_campaign.py [--seeds 6]``
"""

from __future__ import annotations

import argparse
import json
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


def measure(workers: int, seeds: int, folder: Path) -> tuple[float, float, int, dict]:
    c = campaign(seeds)
    with ResultStore(folder / f"w{workers}.sqlite") as store:
        t0 = time.perf_counter()
        with local_executor(workers) as ex:
            wait([ex.submit(int, 0) for _ in range(workers)])  # start every worker
            t1 = time.perf_counter()
            counts = run_campaign(c, store, ex, progress=False)
            t2 = time.perf_counter()
        results = {}
        for r in store.rows():
            res = dict(r.result or {})
            res.pop("wall_time_s", None)
            results[r.key] = json.dumps(res, sort_keys=True)
    return t1 - t0, t2 - t1, counts["ran"], results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows = {}
        for workers in (1, 2):
            start, run, n, results = measure(workers, args.seeds, Path(tmp))
            rows[workers] = (start, run, n, results)
            print(f"{workers} worker(s): {n} episodes in {run:.1f} s "
                  f"-> {n / run:.2f} episodes/s (pool start-up {start:.2f} s)")
    (s1, r1, _, res1), (s2, r2, _, res2) = rows[1], rows[2]
    print(f"speed-up with 2 workers: {r1 / r2:.2f}x (target >= 1.8x); including start-up "
          f"{(s1 + r1) / (s2 + r2):.2f}x")
    print("results identical across worker counts:", res1 == res2)


if __name__ == "__main__":
    main()
