"""Large-vehicle count rows of the full calibration on object seeds (issue 10, radar21).

A diagnostic, not a test: the full run's large-vehicle rows alone (``sim.calibration``'s
``object_samples`` with its generator ``seed + class index``, 360 worlds of 6 steps: the
figures of ``python -m sim.calibration --seeds ...``; ``--worlds N`` draws N, e.g. radar11's
120, for which this script replaces its ``radar11_lv.py``), with the default radar plus the
``FIELD=VALUE`` settings given and ``LV.FIELD=VALUE`` replacing a field of
:data:`sim.actors.LARGE_VEHICLE` for this run (e.g. ``LV.centres=0.0``); ``--seeds K ...``
(default 0 100 200 300 400). Prints per seed the six bins' detections per scan (``+`` in
band, ``-`` out, scans in brackets).

    PYTHONPATH=$PWD python docs/experiments/radar21_lv.py [--seeds K ...] [--worlds N]
        [truck_rows=True] [LV.centres=0.0]
"""

from __future__ import annotations  # noqa: I001  (scenarios before numpy, below)

import dataclasses
import sys

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy loads: the tests' results)

import numpy as np

import sim.calibration as cal

NAME = "large vehicle"


def main(argv: list[str]) -> None:
    seeds = [0, 100, 200, 300, 400]
    worlds = 360
    if "--worlds" in argv:
        i = argv.index("--worlds")
        worlds, argv = int(argv[i + 1]), argv[:i] + argv[i + 2:]
    if "--seeds" in argv:
        i = argv.index("--seeds")
        rest = argv[i + 1:]
        k = next((j for j, a in enumerate(rest) if not a.isdigit()), len(rest))
        seeds, argv = [int(a) for a in rest[:k]], argv[:i] + rest[k:]
    lv = {a[3:].split("=")[0]: float(a.split("=", 1)[1]) for a in argv if a.startswith("LV.")}
    rp = cal.radar_params([a for a in argv if not a.startswith("LV.")])
    if lv:
        kind, v0, v1 = cal.CLASSES[NAME]
        cal.CLASSES[NAME] = (dataclasses.replace(kind, **lv), v0, v1)
    targets = cal.COUNT_TARGET[NAME]
    ci = list(cal.COUNT_TARGET).index(NAME)
    passed = 0
    for seed in seeds:
        samples = cal.object_samples(NAME, worlds, 6, seed=seed + ci, radar=rp)
        out = []
        for b, t in zip(cal.BINS, targets, strict=True):
            sel = [x[1] for x in samples if cal._in_bin(x[0], b)]
            n = float(np.mean(sel)) if sel else float("nan")
            ok = 0.75 * t <= n <= 1.25 * t
            passed += ok
            out.append(f"{n:5.1f}{'+' if ok else '-'}({len(sel)})")
        print(seed, " ".join(out), flush=True)
    print(f"large-vehicle rows in band: {passed} of {6 * len(seeds)}")


if __name__ == "__main__":
    main(sys.argv[1:])
