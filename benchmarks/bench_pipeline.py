"""Per-cycle time of the posteriori SAFERad pipeline vs a straightforward baseline.

Baseline, measured in the same run on the same frames: vectorised numpy criticality
(``point_criticality(..., backend="numpy")``), numpy region membership (points x regions),
the same filter masks, and ``sklearn.cluster.DBSCAN``. Candidates are interleaved frame by
frame; BLAS/OpenMP are pinned to one thread. First-call JIT cost is measured separately in
fresh interpreters (cold: empty numba cache; warm: the on-disk cache filled by the cold run).

Also, in the same run: DBSCAN alone at 300 points against ``sklearn.cluster.DBSCAN``
(target <= 25 us, labels equal), and a step with the SPEC 14 extensions
``accumulate=3, a_priori=3`` at 370 points against the default step (target <= 2x).

Run: ``.venv/bin/python benchmarks/bench_pipeline.py [--frames 300] [--repeats 5]``
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from sklearn.cluster import DBSCAN
from threadpoolctl import threadpool_limits

from saferad import Path, Pipeline, SaferadParams, dbscan
from saferad.clustering import dbscan_kernel
from saferad.criticality import point_criticality
from saferad.filters import filter_mask
from saferad.frames import vehicle_to_world
from saferad.synthetic import random_frame

SIZES = (92, 370, 1000)


class BaselinePipeline:
    """The same cycle (SPEC 9) written plainly with numpy and scikit-learn."""

    def __init__(self, params: SaferadParams) -> None:
        self.p = params
        self.cx = self.cy = np.empty(0)
        self.birth = np.empty(0, dtype=int)
        self.t = 0
        self.dbscan = DBSCAN(eps=params.eps, min_samples=params.min_pts)

    def step(self, cloud, pose, path):
        p, t = self.p, self.t
        crit = point_criticality(cloud.x, cloud.y, path, p, backend="numpy").total
        critical = crit >= p.crit_thresh
        wx, wy = vehicle_to_world(cloud.x, cloud.y, pose)
        age = t - self.birth
        live = (age >= 1) & (age <= p.region_lifetime)
        r = np.asarray(p.region_radii)[age[live] - 1]
        d2 = (wx[:, None] - self.cx[live]) ** 2 + (wy[:, None] - self.cy[live]) ** 2
        in_region = (d2 <= r * r).any(axis=1)
        kept = filter_mask(cloud, p, in_region)
        labels = np.full(len(cloud), -1)
        if kept.any():
            labels[kept] = self.dbscan.fit(np.column_stack((cloud.x[kept], cloud.y[kept]))).labels_
        k = labels.max() + 1
        sel = labels >= 0
        size = np.bincount(labels[sel], minlength=k)
        _ = (np.bincount(labels[sel], cloud.x[sel], k) / np.maximum(size, 1),
             np.bincount(labels[sel], cloud.y[sel], k) / np.maximum(size, 1))
        self.cx = np.concatenate((self.cx[age < p.region_lifetime], wx[critical]))
        self.cy = np.concatenate((self.cy[age < p.region_lifetime], wy[critical]))
        self.birth = np.concatenate((self.birth[age < p.region_lifetime],
                                     np.full(int(critical.sum()), t)))
        self.t += 1
        return labels


def make_sequence(n: int, frames: int, seed: int):
    rng = np.random.default_rng(seed)
    v, w, dt = 4.0, 0.05, 0.075
    path = Path.constant_motion(v, w)
    out = []
    for i in range(frames):
        yaw = w * dt * i
        pose = (v * dt * i * np.cos(yaw), v * dt * i * np.sin(yaw), yaw)
        out.append((random_frame(n, rng, v_ego=v), pose, path))
    return out


def measure(n: int, frames: int, repeats: int) -> dict:
    seq = make_sequence(n, frames, seed=n)
    ours_t, base_t, agree, regions = [], [], 0, []
    for _ in range(repeats):
        ours, base = Pipeline(), BaselinePipeline(SaferadParams())
        for cloud, pose, path in seq:
            t0 = time.perf_counter_ns()
            r = ours.step(cloud, pose, path)
            t1 = time.perf_counter_ns()
            labels = base.step(cloud, pose, path)
            t2 = time.perf_counter_ns()
            ours_t.append(t1 - t0)
            base_t.append(t2 - t1)
            agree += int(np.array_equal(r.labels, labels))
            regions.append(r.n_active_regions)
    ours_t, base_t = np.array(ours_t) / 1e3, np.array(base_t) / 1e3
    return dict(n=n, ours_med=np.median(ours_t), ours_p99=np.percentile(ours_t, 99),
                base_med=np.median(base_t), base_p99=np.percentile(base_t, 99),
                ratio=np.median(base_t) / np.median(ours_t),
                agree=agree / len(ours_t), regions=np.median(regions))


def measure_dbscan(n: int, clouds: int, repeats: int) -> dict:
    """DBSCAN alone on radar-like clouds (the kept points of random frames, topped up with
    clutter to exactly ``n``): ours vs scikit-learn, interleaved."""
    rng = np.random.default_rng(n)
    data = []
    for _ in range(clouds):
        c = random_frame(2 * n, rng)
        data.append((c.x[:n].copy(), c.y[:n].copy()))
    model = DBSCAN(eps=1.0, min_samples=4)
    ones = np.ones(n, dtype=np.int64)
    ours_t, kern_t, base_t, agree = [], [], [], 0
    for _ in range(repeats):
        for k, (x, y) in enumerate(data):
            # the call right after scikit-learn's finds cold caches: alternate which goes first
            t0 = time.perf_counter_ns()
            if k % 2:
                dbscan_kernel(x, y, 1.0, ones, 4)
            else:
                labels = dbscan(x, y, 1.0, 4)
            t1 = time.perf_counter_ns()
            if k % 2:
                labels = dbscan(x, y, 1.0, 4)
            else:
                dbscan_kernel(x, y, 1.0, ones, 4)
            t2 = time.perf_counter_ns()
            ref = model.fit(np.column_stack((x, y))).labels_
            t3 = time.perf_counter_ns()
            ours_t.append(t2 - t1 if k % 2 else t1 - t0)
            kern_t.append(t1 - t0 if k % 2 else t2 - t1)
            base_t.append(t3 - t2)
            agree += int(np.array_equal(labels, ref))
    return dict(ours=np.median(ours_t) / 1e3, kernel=np.median(kern_t) / 1e3,
                base=np.median(base_t) / 1e3, agree=agree / len(ours_t))


def measure_extensions(n: int, frames: int, repeats: int) -> dict:
    """A default step vs a step with ``accumulate=3, a_priori=3``, interleaved per frame."""
    seq = make_sequence(n, frames, seed=n + 1)
    ext = SaferadParams(accumulate=3, a_priori=3)
    base_t, ext_t, extra = [], [], []
    for _ in range(repeats):
        plain, both = Pipeline(), Pipeline(ext)
        for cloud, pose, path in seq:
            t0 = time.perf_counter_ns()
            plain.step(cloud, pose, path)
            t1 = time.perf_counter_ns()
            r = both.step(cloud, pose, path)
            t2 = time.perf_counter_ns()
            base_t.append(t1 - t0)
            ext_t.append(t2 - t1)
            extra.append(r.extra_labels.size)
    return dict(base=np.median(base_t) / 1e3, ext=np.median(ext_t) / 1e3,
                ratio=np.median(ext_t) / np.median(base_t), extra=np.median(extra))


JIT_PROBE = """
import time; t0 = time.perf_counter()
import numpy as np
from saferad import Path, Pipeline, PointCloud
t1 = time.perf_counter()
c = PointCloud([8.0, 8.2, 8.1, 8.3], [0.0, 0.1, 0.2, 0.0], [-1.0] * 4, [1.0] * 4, [0.0] * 4)
Pipeline().step(c, (0.0, 0.0, 0.0), Path.constant_motion(4.0, 0.0))
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""


def jit_cost() -> tuple[tuple[float, float], tuple[float, float]]:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        runs = []
        for _ in range(2):  # cold (empty cache), then warm (cache on disk)
            out = subprocess.run([sys.executable, "-c", JIT_PROBE], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            runs.append((float(out[0]), float(out[1])))
    return runs[0], runs[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    (imp_c, first_c), (imp_w, first_w) = jit_cost()
    print(f"first call, cold numba cache: import {imp_c:.2f} s + first step {first_c:.2f} s (JIT)")
    print(f"first call, warm disk cache:  import {imp_w:.2f} s + first step {first_w:.2f} s")
    # warm up this process's kernels before timing
    Pipeline().step(*make_sequence(10, 1, 0)[0])
    print(f"\nsteady state, {args.frames} frames x {args.repeats} repeats per size, "
          "times in microseconds per step()")
    print(f"{'points':>6} | {'ours med':>9} {'p99':>7} | {'baseline med':>12} {'p99':>7} | "
          f"{'speed-up':>8} | labels equal | regions (median)")
    with threadpool_limits(1):
        for n in SIZES:
            m = measure(n, args.frames, args.repeats)
            print(f"{m['n']:>6} | {m['ours_med']:>9.1f} {m['ours_p99']:>7.1f} | "
                  f"{m['base_med']:>12.1f} {m['base_p99']:>7.1f} | {m['ratio']:>7.1f}x | "
                  f"{100 * m['agree']:>11.1f}% | {m['regions']:.0f}")
        d = measure_dbscan(300, 200, args.repeats)
        print(f"\nDBSCAN alone, 300 points: kernel {d['kernel']:.1f} us (target <= 25 us; "
              f"{d['ours']:.1f} us with dbscan()'s input checks), sklearn {d['base']:.1f} us "
              f"({d['base'] / d['kernel']:.0f}x), labels equal {100 * d['agree']:.1f}%")
        e = measure_extensions(370, args.frames, args.repeats)
        print(f"step at 370 points: default {e['base']:.1f} us, accumulate=3 + a_priori=3 "
              f"{e['ext']:.1f} us = {e['ratio']:.2f}x (target <= 2x; "
              f"{e['extra']:.0f} earlier points per DBSCAN, median)")
    print("\ntargets: >= 10x at 92 points, >= 8x at 370 points")


if __name__ == "__main__":
    main()
