"""Replay throughput: detections per second per core, end to end, beside a same-run baseline.

Generates a RadarScenes-format data set (default 2.2 M detections: 4 radars in turn,
~92 points per scan, a moving ego, walking pedestrians) in a temporary folder, then times
``saferad.openloop.replay.evaluate_sequence`` (read + frame + reachability + pipeline + counts) for

1. one configuration (drive tube, posteriori, -10 dBsm, crit 0.1), merged frames;
2. the same with per-scan frames;
3. the whole default grid (32 configurations) on merged frames: shared (one compiled call
   per sequence, :mod:`saferad.openloop.grid`) and, as the same-run baseline, one pipeline
   pass per configuration (``share=False``), checked to give identical counts;
4. a baseline, one configuration end to end on the same frames: the same cycle with
   vectorised numpy criticality (``point_criticality(backend="numpy")``), numpy region
   membership and sklearn DBSCAN, checked to give the same A, F, C counts;
5. the default grid through ``run_replay`` with 2 worker processes (wall time);

all on one core (this process, BLAS pinned to one thread; times are this process's CPU time,
``time.process_time``, so other users' load on a shared machine does not count), and
reports the extrapolation
to the full RadarScenes scale (about 100 M detections). Run:
``.venv/bin/python benchmarks/bench_replay.py [--detections 2200000] [--keep DIR]``.
"""

from __future__ import annotations

import argparse
import math
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from saferad import SaferadParams
from saferad.criticality import point_criticality
from saferad.openloop.reachability import reachability
from saferad.openloop.replay import ReplayConfig, config_grid, evaluate_sequence, run_replay
from saferad.radarscenes import (
    ODOMETRY_DTYPE,
    RADAR_DTYPE,
    build_frames,
    list_sequences,
    read_sequence,
    write_sequence,
)

MOUNT = {1: (3.663, -0.873, -1.48418552), 2: (3.86, -0.70, -0.436185662),
         3: (3.86, 0.70, 0.436185662), 4: (3.663, 0.873, 1.48418552)}
ORDER = (1, 2, 4, 3)
FULL_SCALE = 100e6


def generate_sequence(folder: Path, n_scans: int, seed: int) -> int:
    """One synthetic sequence; returns its number of detections."""
    rng = np.random.default_rng(seed)
    dt = 0.0184  # four radars in turn, ~73.5 ms per radar
    t = np.arange(n_scans) * dt
    v = 4.5 + 4.5 * np.sin(t / 9.0 + seed)             # 0..9 m/s: some frames above 30 km/h
    w = 0.08 * np.sin(t / 6.0 + 2 * seed)
    yaw = np.cumsum(w * dt)
    px = np.cumsum(v * np.cos(yaw) * dt)
    py = np.cumsum(v * np.sin(yaw) * dt)
    sensor = np.array([ORDER[k % 4] for k in range(n_scans)])
    n_static = np.clip(rng.poisson(88, n_scans), 5, 200)
    n_ped = rng.integers(0, 3, (n_scans, 3))             # 0-2 points of each of 3 walkers
    counts = n_static + n_ped.sum(axis=1)
    n = int(counts.sum())
    scan = np.repeat(np.arange(n_scans), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    local = np.arange(n) - first
    is_ped = local >= np.repeat(n_static, counts)
    mx, my, myaw = (np.array([MOUNT[s][i] for s in sensor])[scan] for i in range(3))

    # static world and clutter in the radar's field of view
    rng_m = 1.5 + 58.0 * rng.random(n) ** 1.6
    az = rng.uniform(-1.05, 1.05, n)
    theta = myaw + az
    x = mx + rng_m * np.cos(theta)
    y = my + rng_m * np.sin(theta)
    vr_comp = rng.normal(0.0, 0.05, n)
    movers = rng.random(n) < 0.03
    vr_comp[movers] = rng.normal(0.0, 2.0, movers.sum())
    rcs = rng.normal(-8.0, 7.0, n)
    label = np.full(n, 11, dtype=np.uint8)
    track = np.zeros(n, dtype="S36")

    # pedestrians walking in front of the car, 1-3 points per scan each
    walker = np.zeros(n, dtype=np.int64)
    ped_idx = np.flatnonzero(is_ped)
    ped_local = local[ped_idx] - n_static[scan[ped_idx]]
    csum = np.cumsum(n_ped, axis=1)
    walker[ped_idx] = (ped_local[:, None] >= csum[scan[ped_idx]]).sum(axis=1)
    ts = t[scan[ped_idx]]
    k = walker[ped_idx]
    x[ped_idx] = 9.0 + 5.0 * np.sin(ts / 4.0 + 2.0 * k) + rng.normal(0, 0.25, ped_idx.size)
    y[ped_idx] = 4.0 * np.cos(ts / 3.0 + k) + rng.normal(0, 0.25, ped_idx.size)
    theta[ped_idx] = np.arctan2(y[ped_idx] - my[ped_idx], x[ped_idx] - mx[ped_idx])
    rng_m[ped_idx] = np.hypot(x[ped_idx] - mx[ped_idx], y[ped_idx] - my[ped_idx])
    vr_comp[ped_idx] = rng.choice([-1.2, 1.2], ped_idx.size) + rng.normal(0, 0.1, ped_idx.size)
    rcs[ped_idx] = rng.normal(-12.0, 5.0, ped_idx.size)
    label[ped_idx] = 7
    life = (ts // 20.0).astype(np.int64)  # a new track id every 20 s
    track[ped_idx] = np.char.add(np.char.add(b"w", k.astype("S2")),
                                 np.char.add(b"_", life.astype("S8")))

    vx, wz = v[scan], w[scan]
    vr = vr_comp - ((vx - wz * my) * np.cos(theta) + wz * mx * np.sin(theta))
    c, s = np.cos(yaw)[scan], np.sin(yaw)[scan]
    radar = np.zeros(n, dtype=RADAR_DTYPE)
    ts_us = (t * 1e6).astype(np.int64) + 1_000_000
    radar["timestamp"] = ts_us[scan]
    radar["sensor_id"] = sensor[scan]
    radar["range_sc"] = rng_m
    radar["azimuth_sc"] = theta - myaw
    radar["rcs"], radar["vr"], radar["vr_compensated"] = rcs, vr, vr_comp
    radar["x_cc"], radar["y_cc"] = x, y
    radar["x_seq"] = px[scan] + c * x - s * y
    radar["y_seq"] = py[scan] + s * x + c * y
    radar["uuid"] = np.arange(n).astype("S36")
    radar["track_id"], radar["label_id"] = track, label
    odo = np.zeros(n_scans, dtype=ODOMETRY_DTYPE)
    odo["timestamp"], odo["x_seq"], odo["y_seq"], odo["yaw_seq"] = ts_us, px, py, yaw
    odo["vx"], odo["yaw_rate"] = v, w
    ends = np.cumsum(counts)
    table = list(zip(ts_us.tolist(), sensor.tolist(), (ends - counts).tolist(), ends.tolist(),
                     range(n_scans), strict=True))
    write_sequence(folder, radar, odo, table)
    return n


def generate(root: Path, detections: int, n_sequences: int = 8) -> int:
    per_seq = math.ceil(detections / n_sequences / 91.0)
    return sum(generate_sequence(root / f"sequence_{i + 1}", per_seq, seed=i)
               for i in range(n_sequences))


# ------------------------------------------------------------------------------ baseline
def baseline_counts(frames, rc, params: SaferadParams, frame_limit: int) -> tuple[dict, float]:
    """Same cycle, vectorised numpy criticality + numpy regions + sklearn DBSCAN."""
    from sklearn.cluster import DBSCAN

    off = frames.offsets
    radii = np.asarray(params.region_radii)
    life = radii.shape[0]
    cx = cy = np.empty(0)
    birth = np.empty(0, dtype=np.int64)
    counts = dict(A=0, F=0, C=0)
    db = DBSCAN(eps=params.eps, min_samples=params.min_pts)
    t0 = time.process_time()
    for i in range(min(frame_limit, len(frames))):
        a, b = off[i], off[i + 1]
        x, y = frames.x[a:b], frames.y[a:b]
        crit = point_criticality(x, y, rc.path(i), params, backend="numpy").total
        critical = crit >= params.crit_thresh
        co, si = math.cos(frames.pose_yaw[i]), math.sin(frames.pose_yaw[i])
        wx = frames.pose_x[i] + co * x - si * y
        wy = frames.pose_y[i] + si * x + co * y
        age = i - birth
        live = (age >= 1) & (age <= life)
        if live.any():
            r = radii[age[live] - 1]
            d2 = (wx[:, None] - cx[live]) ** 2 + (wy[:, None] - cy[live]) ** 2
            in_region = (d2 <= r * r).any(axis=1)
        else:
            in_region = np.zeros(b - a, dtype=bool)
        vrc, vr, rcs = frames.vr_comp[a:b], frames.vr[a:b], frames.rcs[a:b]
        kept = ((x >= -20) & (x <= 20) & (y >= -10) & (y <= 10) & (np.abs(vrc) >= 0.5)
                & (np.abs(vr) <= 20.0) & ((rcs >= params.rcs_thresh) | in_region))
        labels = np.full(b - a, -1)
        if kept.any():
            labels[kept] = db.fit(np.column_stack((x[kept], y[kept]))).labels_
        keep = i - birth < life  # age at the next cycle <= life
        cx = np.concatenate((cx[keep], wx[critical]))
        cy = np.concatenate((cy[keep], wy[critical]))
        birth = np.concatenate((birth[keep], np.full(int(critical.sum()), i)))
        counts["A"] += int(critical.sum())
        counts["F"] += int(kept.sum())
        counts["C"] += int((labels >= 0).sum())
    return counts, time.process_time() - t0


def ours_counts(frames, rc, params: SaferadParams, frame_limit: int) -> tuple[dict, float]:
    from saferad import Pipeline, PointCloud

    off = frames.offsets
    pipe = Pipeline(params, "posteriori", "drive_tube")
    counts = dict(A=0, F=0, C=0)
    t0 = time.process_time()
    for i in range(min(frame_limit, len(frames))):
        a, b = off[i], off[i + 1]
        cloud = PointCloud(frames.x[a:b], frames.y[a:b], frames.vr[a:b], frames.vr_comp[a:b],
                           frames.rcs[a:b])
        res = pipe.step(cloud, (frames.pose_x[i], frames.pose_y[i], frames.pose_yaw[i]),
                        rc.path(i))
        counts["A"] += int(res.critical.sum())
        counts["F"] += int(res.kept.sum())
        counts["C"] += int((res.labels >= 0).sum())
    return counts, time.process_time() - t0


# ---------------------------------------------------------------------------------- main
def timed(label: str, folders: list[Path], configs, mode: str, detections: int,
          passes: int | str, repeats: int = 1, share: bool = True, counts: list | None = None
          ) -> float:
    """Median over ``repeats`` of the serial end-to-end CPU time of this process (the
    machine is shared: wall time counts other users' load)."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        frames = 0
        for f in folders:
            res = evaluate_sequence(f, configs, mode, share=share)
            frames += res.frames_total
            if counts is not None:
                counts.append(res.counts)
        times.append(time.process_time() - t0)
    dt = float(np.median(times))
    rate = detections / dt
    print(f"{label:<44} {dt:7.2f} s  {frames:>7} frames  {1e6 * dt / frames:7.1f} us/frame  "
          f"{rate / 1e6:6.3f} M det/s/core  ({passes} pipeline pass(es); 100 M det: "
          f"{FULL_SCALE / rate / 60:5.1f} min)")
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--detections", type=int, default=2_200_000)
    ap.add_argument("--keep", type=Path, default=None, help="write/reuse the data set here")
    ap.add_argument("--baseline-frames", type=int, default=10**9,
                    help="baseline frames per sequence (default all)")
    args = ap.parse_args()
    threadpool_limits(1)
    root = args.keep or Path(tempfile.mkdtemp(prefix="bench_replay_"))
    try:
        if not (root / "sequence_1").is_dir():
            t0 = time.process_time()
            generate(root, args.detections)
            print(f"generated in {time.process_time() - t0:.1f} s -> {root}")
        folders = [root / n for n in list_sequences(root)]
        total = sum(read_sequence(f).n_rows for f in folders)
        print(f"data set: {len(folders)} sequences, {total:,} detections")
        one = (ReplayConfig("drive_tube", "posteriori", -10.0, 0.1),)
        evaluate_sequence(folders[0], config_grid(), "merged")  # JIT caches, imports, page cache

        t0 = time.process_time()
        frames_n = 0
        for f in folders:
            seq = read_sequence(f)
            fr = build_frames(seq, "merged")
            reachability(fr)
            frames_n += len(fr)
        dt = time.process_time() - t0
        print(f"{'read + frame + reachability only (merged)':<44} {dt:7.2f} s  {frames_n:>7} "
              f"frames  {1e6 * dt / frames_n:7.1f} us/frame  {total / dt / 1e6:6.3f} M det/s")
        r1 = timed("one config, merged frames (median of 3)", folders, one, "merged", total, 1, 3)
        timed("one config, per-scan frames (median of 3)", folders, one, "per-scan", total, 1, 3)
        shared, naive = [], []
        rg = timed("default grid (32 configs), merged, shared", folders, config_grid(),
                   "merged", total, "one call per sequence, not 32", counts=shared)
        rn = timed("default grid, one pipeline per config", folders, config_grid(), "merged",
                   total, 32, share=False, counts=naive)
        print(f"grid of 32 configs: {r1 / rg:.2f}x the time of one config (target <= 2.5x); "
              f"one pipeline per config: {r1 / rn:.2f}x; counts identical: {shared == naive}")

        # baseline, same run: end to end for one config over every merged frame, with the
        # same reading, framing and reachability; the counts must agree with ours
        params = SaferadParams(rcs_thresh=-10.0, crit_thresh=0.1)
        t_read = t_ours = t_base = 0.0
        same = True
        nf_all = 0
        for f in folders:
            t0 = time.process_time()
            fr = build_frames(read_sequence(f), "merged")
            rc = reachability(fr)
            t_read += time.process_time() - t0
            nf = min(args.baseline_frames, len(fr))
            nf_all += nf
            ours, t1 = ours_counts(fr, rc, params, nf)
            base, t2 = baseline_counts(fr, rc, params, nf)
            t_ours += t1
            t_base += t2
            same &= ours == base
        rb = total / (t_read + t_base)
        print(f"{'baseline one config, merged (numpy+sklearn)':<44} {t_read + t_base:7.2f} s  "
              f"{nf_all:>7} frames  {1e6 * t_base / nf_all:7.1f} us/frame  {rb / 1e6:6.3f} M "
              f"det/s/core  (100 M det: {FULL_SCALE / rb / 60:5.1f} min)")
        print(f"pipeline loop only: ours {1e6 * t_ours / nf_all:.0f} us/frame, baseline "
              f"{1e6 * t_base / nf_all:.0f} us/frame: {t_base / t_ours:.1f}x; A, F, C counts "
              f"equal: {same}")
        print(f"end to end, one config: ours {r1 / rb:.1f}x the baseline's det/s; grid baseline "
              f"(extrapolated, 32 independent passes): {(t_read + 32 * t_base) / 60:.1f} min for "
              f"this set vs ours {total / rg / 60:.2f} min")

        # the command's way: process pool over sequences, cache, results.json
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_replay(root, out, configs=config_grid(), workers=2, progress=False)
            dt = time.perf_counter() - t0
        print(f"{'default grid, run_replay with 2 workers':<44} {dt:7.2f} s  (wall, incl. spawn)"
              f"  {total / dt / 1e6:6.3f} M det/s on 2 cores")
        print(f"target 2 M det/s/core end to end (one config, merged): "
              f"{'met' if r1 >= 2e6 else 'NOT met'} ({r1 / 1e6:.3f}); 100 M detections "
              f"-> {FULL_SCALE / r1:.0f} s on one core")
    finally:
        if args.keep is None:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
