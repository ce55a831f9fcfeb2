"""radar19: where a car's detections fall in RCS per range bin, with and without dominant centres.

The calibration's own car worlds (``sim.calibration.object_samples``, class index 3, so
the object seed S uses generator S + 3 as the full run does), the car class with
``TargetClass.centres`` set to each share given; per range bin the detections per scan and
their RCS (measured, dBsm) split at -15 / -5 / +5 dBsm, and the dB mean (the row's figure).

    PYTHONPATH=$PWD python docs/experiments/radar19_near.py --shares 0 0.9 0.99 [--seed 0]
"""

from __future__ import annotations  # noqa: I001  (scenarios before numpy, below)

import argparse
import dataclasses

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy loads: the tests' results)

import numpy as np

import sim.calibration as cal
from sim.actors import CAR

EDGES = (-15.0, -5.0, 5.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--shares", type=float, nargs="+", default=[0.0, 0.99])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--worlds", type=int, default=360)
    args = ap.parse_args()
    ci = list(cal.COUNT_TARGET).index("car")
    print(f"car, object seed {args.seed}, {args.worlds} worlds; per scan: detections < -15 / "
          f"-15..-5 / -5..+5 / > +5 dBsm, all, dB mean")
    for share in args.shares:
        cal.CLASSES["car"] = (dataclasses.replace(CAR, centres=share),) + cal.CLASSES["car"][1:]
        samples = cal.object_samples("car", args.worlds, 6, seed=args.seed + ci)
        for b in cal.BINS:
            sel = [s for s in samples if cal._in_bin(s[0], b)]
            rcs = np.concatenate([s[2] for s in sel])
            k = np.digitize(rcs, EDGES)
            per = [float((k == i).sum()) / len(sel) for i in range(4)]
            print(f"share {share:4.2f} {b:4.0f} m: " + " / ".join(f"{p:4.1f}" for p in per)
                  + f"  {rcs.size / len(sel):4.1f}  {rcs.mean():+5.1f}")


if __name__ == "__main__":
    main()
