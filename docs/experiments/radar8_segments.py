"""Which gait segment makes a pedestrian's detections, and at what RCS (issue 10, radar8).

A diagnostic, not a test: the calibration's protocol for one pedestrian (bare lot, ego
standing, the front-left sensor, 1.0-1.6 m/s, random heading, centre within ±45 deg of
boresight) run through the radar's own compiled stages (``body_scatterers``, ground,
``cell_returns``, ``detect``, ``measure``), with each segment's scatterer tagged by its
index so that a detection names the segment that dominates its resolution cell.

    PYTHONPATH=$PWD python docs/experiments/radar8_segments.py [--worlds 60] [--seed 0]
        [--set "pn_flicker_range=10.0, segment_extent=1.0"]

Prints per range bin the detections per scan, the per-detection RCS mean ± standard
deviation, the share below -10 dBsm and, per segment, its share of the detections @ their
mean RCS. One sensor and 12 scans per world: close to, not the same as, ``sim.calibration``.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from sim.actors import PEDESTRIAN
from sim.radar import RadarParams
from sim.radar.clutter import ground_scatterers
from sim.radar.gait import N_PED
from sim.radar.measurement import M_COLS, measure
from sim.radar.params import I_CPI, I_SEG_EXTENT, I_SPREAD
from sim.radar.receiver import D_COLS, D_TGT, W_COLS, cell_returns, detect
from sim.radar.scatterers import C_TGT, N_COLS, body_scatterers

BINS = (1.0, 3.0, 5.0, 10.0, 20.0, 40.0)
SENSOR = (3.86, 0.70, 0.436185662)


def run(worlds: int, seed: int, params: RadarParams, steps: int = 12, names=None):
    P, kind = params._packed, PEDESTRIAN
    rng = np.random.default_rng(seed)
    nrng = np.random.default_rng(seed + 1)
    B = np.empty((600, N_COLS))
    W = np.empty((600, W_COLS))
    D = np.empty((2000, D_COLS))
    M = np.empty((M_COLS, 2000))
    occ = np.zeros((0, 10))
    boxes = np.zeros((0, 5))
    no_discs = np.zeros((0, 3))
    per = {b: [] for b in BINS}  # (segment, rcs) per detection
    counts = {b: [] for b in BINS}
    for k in range(worlds * len(BINS)):
        b = BINS[k % len(BINS)]
        dist = b * rng.uniform(0.9, 1.1) + (0.9 * kind.width if b < 4 else 0.5 * kind.width)
        az = SENSOR[2] + math.radians(rng.uniform(-45.0, 45.0))
        cx, cy = SENSOR[0] + dist * math.cos(az), SENSOR[1] + dist * math.sin(az)
        h = rng.uniform(-math.pi, math.pi)
        v = rng.uniform(1.0, 1.6)
        sig = 10.0 ** (np.clip(rng.normal(kind.rcs_mean, kind.rcs_std), *kind.rcs_clip) / 10)
        phase = rng.random()
        for t in range(steps):
            s_arc = v * 0.0735 * t
            x = cx + (s_arc - 0.5 * v * 0.0735 * steps) * math.cos(h)
            y = cy + (s_arc - 0.5 * v * 0.0735 * steps) * math.sin(h)
            box = (x, y, h, 0.5 * kind.length, 0.5 * kind.width)
            n = body_scatterers(B, 0, 1, box, v, s_arc, phase, kind.height, sig, P[I_SPREAD],
                                1.0, 0.0, float(kind.swerling), P[I_CPI], nrng,
                                P[I_SEG_EXTENT])
            B[:n, C_TGT] = np.arange(n)
            n = ground_scatterers(B, n, SENSOR[0], SENSOR[1], SENSOR[2], P, nrng)
            nc = cell_returns(B, n, SENSOR[0], SENSOR[1], SENSOR[2], 0.0, 0.0, P, W, boxes,
                              occ)
            nd = detect(W, nc, 0.0, P, D, 0, nrng, no_discs, 1.0)
            measure(D, M, 0, nd, np.array([0.0, 0.0, 0.0]),
                    np.array([SENSOR[0], SENSOR[1], SENSOR[2], 0.0, 0.0]), P, nrng)
            mine = (D[:nd, D_TGT] >= 0) & (D[:nd, D_TGT] < N_PED_X)
            if not mine.any():
                continue
            r = M[0, :nd][mine].mean()
            for bb in BINS:
                if abs(r - bb) <= max(0.1 * bb, 0.5):
                    counts[bb].append(int(mine.sum()))
                    per[bb] += list(zip(D[:nd, D_TGT][mine].astype(int), M[2, :nd][mine],
                                        strict=True))
    names = names or [f"seg{i}" for i in range(N_PED_X)]
    for bb in BINS:
        rows = per[bb]
        if not rows:
            continue
        seg = np.array([s for s, _ in rows])
        rcs = np.array([c for _, c in rows])
        parts = []
        for i in range(N_PED_X):
            m = seg == i
            if m.any():
                parts.append(f"{names[i]} {m.mean():.2f}@{rcs[m].mean():+.1f}")
        print(f"{bb:4g} m: {np.mean(counts[bb]):.2f}/scan, RCS {rcs.mean():+.1f} ± "
              f"{rcs.std():.1f}, below -10: {np.mean(rcs < -10):.2f} ({len(rows)} det): "
              + ", ".join(parts))


N_PED_X = N_PED

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--extent", type=float, default=None, help="RadarParams.segment_extent")
    ap.add_argument("--set", default="", help="RadarParams fields, e.g. 'body_spread_db=0.0'")
    a = ap.parse_args()
    kw = eval(f"dict({a.set})")  # a diagnostic's command line, not an interface
    if a.extent is not None:
        kw["segment_extent"] = a.extent
    rp = RadarParams(**kw)
    run(a.worlds, a.seed, rp, names=["torso", "head", "arm L", "leg L", "arm R", "leg R"])
