"""Does the closed loop's verdict hang on the radar's calibration residuals? (issue 10, radar22)

A diagnostic, no change of the code's defaults. For each radar variant it runs the default
campaign's grid (``scenarios/data/demo_campaign.toml`` as ``scenarios.campaign`` parses it:
every scenario and grid point, its ``variation``), the stacks ``rcs@-10`` and
``saferad@-10`` with the planner ``track``, seeds 0-9 (360 episodes a variant), through the
project's own ``scenarios.catalogue.build_scenario`` and ``scenarios.run_episode`` on the
built ``EpisodeSetup`` with the variant applied to it:

- ``default``: nothing changed (the campaign's own episodes: checked bit for bit against
  ``run_episode(name, ..., params=, variation=)``, the campaign's path, by ``--check``);
- ``peak_lobe_db=6``: ``RadarParams(peak_lobe_db=6)`` overlaid on whatever radar the
  scenario sets (the reversing scenarios' rear radars keep their mountings); main-lobe
  masking, whole scene in band but every vehicle count 37-220 % too high (calibration);
- ``car_centres=0.99``: ``TargetClass.centres = 0.99`` on ``sim.actors.CAR``,
  ``PARKED_CAR`` and ``VAN`` — the lot's parked cars and vans (``sim.lot``'s module
  globals, set in the worker before each episode) and the scenarios' obstruction cars (the
  setup's statics); far car rows in band, near car rows collapse;
- ``vru_rcs-2.5`` / ``vru_rcs+2.5``: every VRU class's whole-target RCS (``rcs_mean`` and
  its ``rcs_clip``, which ``sim.radar.gait``'s body-segment shares divide; pedestrian,
  child, group, cyclist) shifted by the RCS band's half-width, in copies put into the
  setup's VRUs (the catalogue's ``kind is CYCLIST`` checks run on the originals).

A class is replaced only where it equals the original of its name, so nothing else moves.
Episodes run in a ``saferad.parallel.LocalPool`` (spawn, one BLAS thread a worker); each
task applies its variant itself, so results depend on nothing but the task (``--check``
runs a few episodes of every variant twice and compares their whole summaries).

Prints, per variant: the pooled contact rate per stack (pooled over the 18 grid points,
labelled so; Wilson 95 % CI, ``scenarios.stats.wilson_ci``) with the pooled paired
discordant counts; per grid point the contacts per stack, the discordant pairs (n01:
seeds only ``saferad@-10`` avoided, n10: only ``rcs@-10``) and the exact McNemar p
(``scenarios.stats.mcnemar_exact``); then the compact table variant x grid point
"contacts rcs / saferad", the grid points whose paired verdict changes against
``default`` (the sign of n01 - n10 changes, or p crosses 0.05), and the mean radar points
(R) and ground-truth critical points (B) per cycle the stacks saw (``set_counts``).

    PYTHONPATH=$PWD NUMBA_CACHE_DIR=$PWD/.numba_cache \\
        python docs/experiments/radar22_loop_sensitivity.py [--variants NAME ...] \\
        [--seeds N] [--first-seed S] [--jobs 2] [--out rows.json] [--check K]
    python docs/experiments/radar22_loop_sensitivity.py --load rows.json [more.json] \\
        [--variants NAME ...]   # the tables of stored rows (files merged)

Measured 2026-12-24 on main 272a6ca (docs/experiments/README.md, radar22): 2520 episodes
(seeds 0-9, seven variants) in 377 s wall on 2 workers, the same for seeds 10-19
(``--first-seed 10``, 457 s, the other jobs on the machine running), ``--check 6`` 42
episodes twice identical and the default's six also identical through the campaign's path.
``default`` on seeds 0-9 is the README's "What the closed loop shows so far" exactly
(``rcs@-10 / track`` 75.0 % (135 of 180), ``saferad@-10 / track`` 72.8 % (131), every grid
point's contacts as its table). Pooled over seeds 0-19 (360 episodes a stack; contact rate
rcs / saferad, pooled discordant pairs n01 / n10, exact McNemar p):

    default            73.6 / 70.8 %  10 / 0  p 0.002
    peak_lobe_db=6     68.1 / 62.5 %  20 / 0  p 2e-6
    car_centres=0.99   73.6 / 69.2 %  16 / 0  p 3e-5
    vru_rcs-2.5        76.1 / 73.1 %  11 / 0  p 0.001
    vru_rcs-1.25       75.3 / 71.7 %  13 / 0  p 2e-4
    vru_rcs+1.25       71.4 / 66.1 %  19 / 0  p 4e-6
    vru_rcs+2.5        68.9 / 62.2 %  24 / 0  p 1e-7

No seed of any variant or grid point has the cascade avoiding where SAFERad hits (n10 = 0
throughout): the sign of the comparison never flips; its size does (2.8 to 6.7 points).
Per grid point (20 seeds) only CPLA (default 20 / 14, p 0.031) and CBLA (3 / 0, p 0.25)
move across p = 0.05: CPLA's SAFERad contacts 18 / 16 / 14 / 7 / 4 at VRU RCS -2.5 /
-1.25 / 0 / +1.25 / +2.5 dB (the cascade 20 in each), CBLA's cascade 7 / 6 / 3 / 1 / 1
(SAFERad 0 in each).
"""

from __future__ import annotations  # noqa: I001  (scenarios before numpy, below)

import argparse
import dataclasses
import hashlib
import json
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from pathlib import Path as FsPath
from typing import Any

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy loads: the tests' results)

import sim.lot as lot
from saferad.parallel import LocalPool
from scenarios.campaign import load_campaign
from scenarios.catalogue import EpisodeSetup, build_scenario
from scenarios.episode import run_episode
from scenarios.stats import grid_label, mcnemar_exact, wilson_ci
from sim import RadarParams
from sim.actors import CAR, PARKED_CAR, VAN, VRU_CLASSES, TargetClass

CAMPAIGN = FsPath(__file__).resolve().parents[2] / "scenarios" / "data" / "demo_campaign.toml"
STACKS = ("rcs@-10", "saferad@-10")
PLANNER = "track"
#: dB, the calibration's RCS band half-width (README, "Radar calibration")
RCS_HALF_WIDTH = 2.5
#: the originals, by name (sim.lot's globals may be replaced in a worker)
BASE: dict[str, TargetClass] = {c.name: c for c in (CAR, PARKED_CAR, VAN,
                                                    *VRU_CLASSES.values())}


def _rcs_shift(kind: TargetClass, db: float) -> TargetClass:
    lo, hi = kind.rcs_clip
    return dataclasses.replace(kind, rcs_mean=kind.rcs_mean + db, rcs_clip=(lo + db, hi + db))


#: variant -> (RadarParams fields overlaid, classes replaced by name)
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, TargetClass]]] = {
    "default": ({}, {}),
    "peak_lobe_db=6": ({"peak_lobe_db": 6.0}, {}),
    "car_centres=0.99": ({}, {c.name: dataclasses.replace(c, centres=0.99)
                              for c in (CAR, PARKED_CAR, VAN)}),
    "vru_rcs-2.5": ({}, {c.name: _rcs_shift(c, -RCS_HALF_WIDTH) for c in VRU_CLASSES.values()}),
    "vru_rcs+2.5": ({}, {c.name: _rcs_shift(c, +RCS_HALF_WIDTH) for c in VRU_CLASSES.values()}),
    # half the shift each way (cheap, added after the first run: is the VRU effect graded?)
    "vru_rcs-1.25": ({}, {c.name: _rcs_shift(c, -RCS_HALF_WIDTH / 2)
                          for c in VRU_CLASSES.values()}),
    "vru_rcs+1.25": ({}, {c.name: _rcs_shift(c, +RCS_HALF_WIDTH / 2)
                          for c in VRU_CLASSES.values()}),
}


def _swap(kind: TargetClass, classes: dict[str, TargetClass]) -> TargetClass:
    new = classes.get(kind.name)
    return new if new is not None and kind == BASE[kind.name] else kind


def apply_variant(setup: EpisodeSetup, variant: str) -> EpisodeSetup:
    """The setup with the variant's radar overlay and class copies; sets ``sim.lot``'s
    parked-car and van classes for this process (the world draws its parked cars there)."""
    radar, classes = VARIANTS[variant]
    lot.PARKED_CAR = classes.get("parked_car", PARKED_CAR)
    lot.VAN = classes.get("van", VAN)
    world = setup.world
    if radar:
        world = dataclasses.replace(
            world, radar=dataclasses.replace(world.radar or RadarParams(), **radar))
    if classes:
        world = dataclasses.replace(
            world,
            vrus=tuple(dataclasses.replace(v, kind=_swap(v.kind, classes)) for v in world.vrus),
            statics=tuple(dataclasses.replace(o, kind=_swap(o.kind, classes))
                          for o in world.statics))
    return dataclasses.replace(setup, world=world)


def _digest(summary: dict[str, Any]) -> str:
    d = {k: v for k, v in summary.items() if k != "wall_time_s"}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=repr).encode()).hexdigest()


def run_one(variant: str, scenario: str, params: str, stack: str, seed: int,
            campaign_path: bool = False) -> dict[str, Any]:
    """One episode of the variant (in a worker). ``campaign_path``: the campaign's own call
    instead (only for ``default``: the check that the built-setup path is the campaign's)."""
    p = json.loads(params)
    variation = p.pop("variation", "none")
    if campaign_path:
        apply_variant(build_scenario(scenario, p, seed, variation), "default")  # sim.lot reset
        r = run_episode(scenario, stack, PLANNER, seed, params=p, variation=variation)
    else:
        setup = apply_variant(build_scenario(scenario, p, seed, variation), variant)
        r = run_episode(setup, stack, PLANNER, seed)
    s = r.summary()
    sc = s["set_counts"] or {}
    return {"variant": variant, "scenario": scenario, "params": params, "stack": stack,
            "seed": seed, "contact": bool(s["contact"]),
            "impact_speed_mps": float(s["impact_speed_mps"]),
            "R": sc.get("R", 0), "B": sc.get("B", 0), "cycles": sc.get("cycles", 0),
            "wall_time_s": s["wall_time_s"], "digest": _digest(s)}


def tasks(variants: list[str], seeds: list[int]) -> list[tuple]:
    camp = load_campaign(CAMPAIGN)
    keys = [k for k in camp.episodes() if k.stack in STACKS and k.planner == PLANNER]
    grid = list(dict.fromkeys((k.scenario, k.params) for k in keys))
    return [(v, name, params, stack, seed) for v in variants for name, params in grid
            for stack in STACKS for seed in seeds]


def run_pool(todo: list[tuple], jobs: int, label: str) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    with LocalPool(jobs) as pool:
        pending = {pool.submit(run_one, *t) for t in todo}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                out.append(f.result())
                n = len(out)
                if n % 20 == 0 or n == len(todo):
                    el = time.perf_counter() - t0
                    print(f"[{label}] {n}/{len(todo)} episodes, {el:.0f} s, "
                          f"eta {el / n * (len(todo) - n):.0f} s", file=sys.stderr, flush=True)
    return out


def check(variants: list[str], k: int, jobs: int) -> bool:
    """k episodes of every variant spread over its grid (seeds 0 and 1), twice (in reverse
    order the second time), and the default's also through the campaign's path: whole
    summaries must agree."""
    todo = []
    for v in variants:
        every = tasks([v], [0, 1])
        todo += every[::max(1, len(every) // k)][:k]
    a = run_pool(todo, jobs, "check 1")
    b = run_pool(todo[::-1], jobs, "check 2")
    c = run_pool([(*t, True) for t in todo if t[0] == "default"], jobs, "check campaign")
    key = lambda r: (r["variant"], r["scenario"], r["params"], r["stack"], r["seed"])  # noqa: E731
    da, db = {key(r): r["digest"] for r in a}, {key(r): r["digest"] for r in b}
    dc = {key(r): r["digest"] for r in c}
    same = da == db and all(da[x] == d for x, d in dc.items())
    print(f"determinism: {len(todo)} episodes twice: {'identical' if da == db else 'DIFFER'}; "
          f"default vs the campaign's run_episode path ({len(dc)}): "
          f"{'identical' if all(da[x] == d for x, d in dc.items()) else 'DIFFER'}")
    return same


# -- tables ---------------------------------------------------------------------------------
def _label(scenario: str, params: str) -> str:
    p = {k: v for k, v in json.loads(params).items() if k != "variation"}
    return grid_label(scenario, p)


def analyse(rows: list[dict[str, Any]], variants: list[str]) -> None:
    res: dict = {}
    for r in rows:
        res.setdefault(r["variant"], {}).setdefault((r["scenario"], r["params"]), {}) \
            .setdefault(r["stack"], {})[r["seed"]] = r
    variants = [v for v in variants if v in res]
    grid = sorted({g for v in variants for g in res[v]}, key=lambda g: _label(*g))
    a, b = STACKS  # rcs, saferad

    def paired(v: str, g) -> tuple[int, int, int, int, float]:
        ra, rb = res[v][g][a], res[v][g][b]
        seeds = sorted(set(ra) & set(rb))
        ka = sum(ra[s]["contact"] for s in seeds)
        kb = sum(rb[s]["contact"] for s in seeds)
        n01 = sum(ra[s]["contact"] and not rb[s]["contact"] for s in seeds)  # only saferad avoided
        n10 = sum(rb[s]["contact"] and not ra[s]["contact"] for s in seeds)  # only rcs avoided
        return ka, kb, n01, n10, mcnemar_exact(n01, n10)

    print("\n## Pooled over the grid points (labelled pooled), planner track")
    print("| variant | episodes / stack | rcs@-10 contact rate [95 % CI] | saferad@-10 "
          "[95 % CI] | pooled n01 / n10 (only saferad / only rcs avoided) | pooled McNemar p |")
    print("|---|---|---|---|---|---|")
    for v in variants:
        tot = {s: [0, 0] for s in STACKS}
        n01 = n10 = 0
        for g in grid:
            ka, kb, x, y, _ = paired(v, g)
            n = len(set(res[v][g][a]) & set(res[v][g][b]))
            tot[a][0] += ka
            tot[b][0] += kb
            tot[a][1] += n
            tot[b][1] += n
            n01 += x
            n10 += y
        cells = []
        for s in STACKS:
            k, n = tot[s]
            lo, hi = wilson_ci(k, n)
            cells.append(f"{100 * k / n:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] ({k})")
        print(f"| {v} | {tot[a][1]} | {cells[0]} | {cells[1]} | {n01} / {n10} | "
              f"{mcnemar_exact(n01, n10):.3g} |")

    for v in variants:
        print(f"\n## {v}: per grid point (contacts of {len(res[v][grid[0]][a])} seeds)")
        print("| grid point | rcs@-10 | saferad@-10 | n01 | n10 | McNemar p |")
        print("|---|---|---|---|---|---|")
        for g in grid:
            ka, kb, x, y, p = paired(v, g)
            print(f"| {_label(*g)} | {ka} | {kb} | {x} | {y} | {p:.3g} |")

    print("\n## Contacts rcs@-10 / saferad@-10 (track), variant x grid point; "
          "* = verdict changed against default")
    print("| grid point | " + " | ".join(variants) + " |")
    print("|---|" + "---|" * len(variants))
    changes = []
    for g in grid:
        base = paired("default", g) if "default" in res else None
        cells = []
        for v in variants:
            ka, kb, x, y, p = paired(v, g)
            mark = ""
            if base is not None and v != "default":
                sign0, sign1 = (base[2] > base[3]) - (base[2] < base[3]), (x > y) - (x < y)
                sig0, sig1 = base[4] < 0.05, p < 0.05
                if sign0 != sign1 or sig0 != sig1:
                    mark = "*"
                    changes.append(f"{_label(*g)}, {v}: n01-n10 {base[2]}-{base[3]} -> {x}-{y}"
                                   f", p {base[4]:.3g} -> {p:.3g}"
                                   + (" (FLIP)" if sign0 * sign1 < 0 else "")
                                   + (" (crosses p < 0.05)" if sig0 != sig1 else ""))
            cells.append(f"{ka} / {kb}{mark}")
        print(f"| {_label(*g)} | " + " | ".join(cells) + " |")
    print("\nPaired verdict changes against default (sign of n01 - n10, or p < 0.05):")
    for c in changes or ["none"]:
        print(f"- {c}")

    print("\n## Radar points per cycle the stacks saw (mean over both stacks and the seeds): "
          "R all points / B critical VRU points")
    show = [g for g in grid if g[0] in ("cpna", "cpla", "group_crossing", "cbnao", "cpnco",
                                        "stationary_ped", "benign")]
    print("| grid point | " + " | ".join(variants) + " |")
    print("|---|" + "---|" * len(variants))
    for g in show + [None]:
        cells = []
        for v in variants:
            rs = [r for gg in ([g] if g else grid) for s in STACKS
                  for r in res[v][gg][s].values()]
            R = sum(r["R"] for r in rs)
            B = sum(r["B"] for r in rs)
            cyc = sum(r["cycles"] for r in rs)
            cells.append(f"{R / cyc:.1f} / {B / cyc:.2f}" if cyc else "-")
        print(f"| {_label(*g) if g else 'all grid points'} | " + " | ".join(cells) + " |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="radar22_loop_sensitivity.py",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--seeds", type=int, default=10, help="N seeds (default 10)")
    ap.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=FsPath, help="write the episode rows (JSON) here")
    ap.add_argument("--load", type=FsPath, nargs="+",
                    help="print the tables of rows written by --out (files merged)")
    ap.add_argument("--check", type=int, default=0, metavar="K",
                    help="only the determinism check on K episodes a variant")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.jobs < 1 or args.first_seed < 0:
        ap.error("--seeds and --jobs must be >= 1, --first-seed >= 0")
    if args.check:
        return 0 if check(args.variants, args.check, args.jobs) else 1
    if args.load:
        rows = [r for path in args.load for r in json.loads(path.read_text())]
    else:
        todo = tasks(args.variants, list(range(args.first_seed, args.first_seed + args.seeds)))
        t0 = time.perf_counter()
        rows = run_pool(todo, args.jobs, "run")
        print(f"{len(rows)} episodes in {time.perf_counter() - t0:.0f} s wall with "
              f"{args.jobs} workers", file=sys.stderr)
        if args.out:
            args.out.write_text(json.dumps(rows))
    analyse(rows, args.variants)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
