"""Joint search of the radar's physical parameters against the calibration (issue 10).

``PYTHONPATH=$PWD python docs/experiments/radar5_search.py [--budget-s S] [--out FILE]``

Screens ``RadarParams`` overrides drawn inside physically plausible ranges (``SPACE``) on a
cheap objective — the calibration's object rows from ``--screen-worlds`` worlds per class
drawn from the generators ``--screen-seed`` + class index (a third set of worlds, so the
confirmation on the README's two seeds is out of sample), the scene and Doppler rows as in the
full run — and confirms the best on the full run (120 worlds per class) with the object seeds
0 and 100. Score: rows passing, ties broken by the summed normalised distance to the targets
(``|simulated - target| / half band`` per row, the target of a range its midpoint; a row
without samples counts 10). One process, no defaults changed: the script only reads
``sim.calibration`` and builds ``RadarParams`` with ``dataclasses.replace``.

Phases: the default; each parameter alone at both ends of its range (what moves which row);
uniform random draws over the whole space for ``--random-share`` of the budget; then
mutations of the best screened configurations (one or two parameters redrawn, the rest kept)
until the budget is spent; then the ``--top`` best plus the default on the full run, both
seeds. Same arguments, same sequence of draws (``--rng``) and the calibration itself is
deterministic, but the screening is a time box: how many draws it reaches depends on the
machine. The log of 2026-12-23 (``--budget-s 1080 --top 8``): docs/experiments/README.md.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import replace

import numpy as np

import scenarios  # noqa: F401  (caps numpy's CPU dispatch before numpy's loops are used)
from sim import calibration as cal
from sim.radar import RadarParams

#: name -> ("int", allowed values) or ("float", lo, hi, decimals). Why these ranges: the
#: radar-model notes (research/radar-model.md) and RadarParams' docstring.
SPACE = {
    # Peak grouping in range-Doppler: ±1-3 cells ("masking/merging within one cell", [K]).
    "peak_cells": ("int", (1, 2, 3)),
    # Angles resolved per range-Doppler cell: a 12-channel array resolves at most N/2.
    "max_peaks_per_cell": ("int", (2, 3, 4, 5, 6)),
    # DoA dynamic range: sidelobe level of a 12-element array, -13 dB (uniform) to -30 (taper).
    "doa_dynamic_range_db": ("float", 15.0, 30.0, 1),
    # Reference SNR at 0 dBsm, 100 m: set against the table; ±3 dB around the adopted 10.3.
    "snr_ref_db": ("float", 8.0, 14.0, 1),
    # Phase-noise corner of the leakage floor [K]: half to 1.7 times the adopted 120 m.
    "pn_range": ("float", 60.0, 200.0, 0),
    # Elevation 3-dB width: notes ±10° (20° full) to the Bosch corner cone's ±20° (40°).
    "elevation_beam_deg": ("float", 20.0, 40.0, 1),
    # Scatterer RCS share spread: RadarScenes' per-detection ±1σ ≈ ±5 dB (pedestrians).
    "scatter_spread_db": ("float", 3.0, 7.0, 1),
    # Diffuse ground (Kurz et al.): Poisson rate per scan and its low mean RCS [K].
    "ground_rate": ("float", 100.0, 400.0, 0),
    "ground_rcs_mean": ("float", -24.0, -16.0, 1),
    # Doppler resolution: RadarScenes' 0.028 m/s (premium) towards the low-cost 0.13 m/s.
    "vr_res": ("float", 0.028, 0.1, 3),
    # Azimuth resolution at boresight: RadarScenes 0.5° up to its 2° off-axis cap.
    "az_res_deg": ("float", 0.5, 2.0, 2),
}
MISSING = 10.0


def _draw(name: str, rng: np.random.Generator):
    spec = SPACE[name]
    if spec[0] == "int":
        return int(rng.choice(spec[1]))
    _, lo, hi, dec = spec
    v = round(float(rng.uniform(lo, hi)), dec)
    return float(v)


def _ends(name: str) -> tuple:
    spec = SPACE[name]
    if spec[0] == "int":
        return (min(spec[1]), max(spec[1]))
    return (float(spec[1]), float(spec[2]))


def radar(overrides: dict) -> RadarParams:
    return replace(RadarParams(), **overrides)


def distance(row: cal.Row) -> float:
    """|simulated - target| in half bands (a range's target: its midpoint)."""
    if not math.isfinite(row.simulated):
        return MISSING
    centre = 0.5 * (row.lo + row.hi)
    return abs(row.simulated - centre) / (0.5 * (row.hi - row.lo))


def score(rows) -> tuple[int, float]:
    return sum(r.passed for r in rows), float(sum(distance(r) for r in rows))


def evaluate(overrides: dict, seed: int, worlds: int | None) -> list[cal.Row]:
    return cal.calibration_rows(radar=radar(overrides), seed=seed, worlds=worlds)


def _key(s: tuple[int, float]) -> tuple[int, float]:
    return (-s[0], s[1])


def _fmt(o: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in o.items()) if o else "(default)"


def importance(log: list[dict]) -> list[tuple[str, float]]:
    """Standardised least-squares slope of the screened rows passing on each parameter
    (every draw over the whole space; parameters at their default where not drawn)."""
    base = RadarParams()
    names = list(SPACE)
    x = np.array([[e["overrides"].get(n, getattr(base, n)) for n in names] for e in log],
                 dtype=float)
    y = np.array([e["screen"][0] for e in log], dtype=float)
    sd = x.std(axis=0)
    keep = sd > 0
    z = (x[:, keep] - x[:, keep].mean(axis=0)) / sd[keep]
    a = np.column_stack([np.ones(len(y)), z])
    coef = np.linalg.lstsq(a, y, rcond=None)[0][1:]
    out = dict(zip([n for n, k in zip(names, keep, strict=True) if k], coef, strict=True))
    return sorted(out.items(), key=lambda kv: -abs(kv[1]))


def row_drivers(log: list[dict], names_rows: list[str]) -> dict[str, tuple[str, float]]:
    """Per calibration row: the parameter whose value correlates most with the row's signed
    deviation from its target (in half bands) over the random draws, and that correlation."""
    base = RadarParams()
    names = list(SPACE)
    x = np.array([[e["overrides"].get(n, getattr(base, n)) for n in names] for e in log],
                 dtype=float)
    out = {}
    for j, rn in enumerate(names_rows):
        y = np.array([e["signed"][j] for e in log], dtype=float)
        ok = np.isfinite(y)
        best = ("-", 0.0)
        for i, n in enumerate(names):
            xi, yi = x[ok, i], y[ok]
            if xi.std() == 0 or yi.std() == 0:
                continue
            c = float(np.corrcoef(xi, yi)[0, 1])
            if abs(c) > abs(best[1]):
                best = (n, c)
        out[rn] = best
    return out


def _signed(rows) -> list[float]:
    out = []
    for r in rows:
        if not math.isfinite(r.simulated):
            out.append(float("nan"))
            continue
        out.append((r.simulated - 0.5 * (r.lo + r.hi)) / (0.5 * (r.hi - r.lo)))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget-s", type=float, default=1200.0, help="screening time box (s)")
    ap.add_argument("--screen-worlds", type=int, default=48)
    ap.add_argument("--screen-seed", type=int, default=200)
    ap.add_argument("--random-share", type=float, default=0.6)
    ap.add_argument("--top", type=int, default=6)
    ap.add_argument("--rng", type=int, default=5)
    ap.add_argument("--out", default=None, help="write every evaluation as JSON here")
    args = ap.parse_args(argv)
    if args.screen_worlds < 1 or args.top < 1 or not 0.0 <= args.random_share <= 1.0:
        ap.error("screen-worlds and top must be >= 1, random-share in [0, 1]")
    rng = np.random.default_rng(args.rng)
    t0 = time.time()
    log: list[dict] = []

    def screen(o: dict, phase: str) -> tuple[int, float]:
        rows = evaluate(o, args.screen_seed, args.screen_worlds)
        s = score(rows)
        log.append({"phase": phase, "overrides": o, "screen": s, "signed": _signed(rows),
                    "passed": [r.passed for r in rows]})
        print(f"[{time.time() - t0:6.0f} s] {phase:6s} {s[0]:2d} rows {s[1]:7.1f}  {_fmt(o)}",
              flush=True)
        return s

    base_rows = evaluate({}, args.screen_seed, args.screen_worlds)
    row_names = [r.name for r in base_rows]
    screen({}, "base")
    for name in SPACE:                       # one at a time, both ends of the range
        for v in _ends(name):
            if v != getattr(RadarParams(), name):
                screen({name: v}, "oat")
    t_random = t0 + args.random_share * args.budget_s
    while time.time() < t_random:
        screen({n: _draw(n, rng) for n in SPACE}, "random")
    while time.time() < t0 + args.budget_s:
        pool = sorted(log, key=lambda e: _key(e["screen"]))[:5]
        parent = dict(pool[int(rng.integers(len(pool)))]["overrides"])
        for n in rng.choice(list(SPACE), size=int(rng.integers(1, 3)), replace=False):
            parent[str(n)] = _draw(str(n), rng)
        screen(parent, "mutate")

    drawn = [e for e in log if e["phase"] in ("random", "mutate")]
    if len(drawn) > len(SPACE) + 1:
        print("\nrows passing (screen) per standard deviation of each parameter:")
        for n, c in importance(drawn):
            print(f"  {n:22s} {c:+.2f}")
        print("\nper row, the parameter most correlated with its deviation (random draws):")
        for rn, (n, c) in row_drivers([e for e in log if e["phase"] == "random"],
                                      row_names).items():
            print(f"  {rn:52s} {n:22s} {c:+.2f}")

    seen, best = set(), []
    for e in sorted(log, key=lambda e: _key(e["screen"])):
        k = json.dumps(e["overrides"], sort_keys=True)
        if k not in seen and e["overrides"]:
            seen.add(k)
            best.append(e["overrides"])
        if len(best) == args.top:
            break
    print("\nfull run (120 worlds per class), object seeds 0 / 100:")
    confirmed = []
    ref = {s: evaluate({}, s, None) for s in (0, 100)}
    for o in [{}] + best:
        res = {s: (ref[s] if not o else evaluate(o, s, None)) for s in (0, 100)}
        sc = {s: score(res[s]) for s in res}
        flips = {s: [(r.name, r.passed) for r, b in zip(res[s], ref[s], strict=True)
                     if r.passed != b.passed] for s in res}
        confirmed.append({"overrides": o, "full": {str(s): sc[s] for s in sc},
                          "flips": {str(s): flips[s] for s in flips},
                          "rows": {str(s): [(r.name, r.simulated, r.passed) for r in res[s]]
                                   for s in res}})
        print(f"  {sc[0][0]:2d} / {sc[100][0]:2d} rows, distance {sc[0][1]:6.1f} / "
              f"{sc[100][1]:6.1f}  {_fmt(o)}")
        for s in (0, 100):
            for name, p in flips[s]:
                print(f"      seed {s:3d}: {'+ PASS' if p else '- FAIL'}  {name}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"args": vars(args), "screen": log, "full": confirmed,
                       "rows": row_names}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
