"""The car's detections per scan under two traffic pictures (issue 10, radar20; a diagnostic).

``PYTHONPATH=$PWD python docs/experiments/radar20_traffic.py {road,following} [--worlds N]``

The calibration's car worlds (``sim.calibration._placed`` / ``_bare``, object seed 3 as the
calibration's car row, 360 worlds, the ±10 % range bins, steps with the car overlapping the
ego not measured) with road-traffic headings (``RoadHeadings(1.0)``: parallel or
anti-parallel to the ego ± 10°), and either

- ``road``: the ego standing (the protocol's ego), or
- ``following``: only the cars heading the ego's way, the ego driving straight at the car's
  own speed along its axis (no relative motion: traffic followed or alongside at the same
  speed; the car's returns share the Doppler of the static world seen from the ego).

Prints per range bin (1, 3, 5, 10, 20, 40 m) the mean detections per scan with at least one
and the number of such scans: how strongly the far car's count depends on the relative
motion, which RadarScenes' figures do not give.
"""

from __future__ import annotations  # noqa: I001  (scenarios before numpy, below)

import argparse
import math
from dataclasses import replace

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy loads: the tests' results)

import numpy as np

from sim.calibration import BINS, CLASSES, RoadHeadings, _bare, _in_bin, _placed
from sim.world import World


def counts(mode: str, worlds: int) -> dict[float, list[int]]:
    kind, v0, v1 = CLASSES["car"]
    rng = np.random.default_rng(3)
    road = RoadHeadings(1.0)
    res: dict[float, list[int]] = {b: [] for b in BINS}
    for k in range(worlds):
        b = BINS[k % len(BINS)]
        dist = b * rng.uniform(0.9, 1.1) + (0.9 * kind.width if b < 4 else 0.5 * kind.width)
        v = rng.uniform(v0, v1)
        vru = _placed(kind, v, dist, rng, road)
        w = _bare([vru], seed=int(rng.integers(1 << 31)))
        if mode == "following":
            (x0, y0), (x1, y1) = vru.waypoints
            if x1 < x0:  # oncoming: not followed
                continue
            vx = v * (x1 - x0) / math.hypot(x1 - x0, y1 - y0)
            w = World(replace(w.scenario, ego_start=(0.0, 0.0, 0.0, vx)),
                      seed=int(rng.integers(1 << 31)))
        for _ in range(6):
            w.step(0.0, 0.0)
            scans = w.step(0.0, 0.0).scans
            if w.min_distance() <= 0.0:
                continue
            for s in scans:
                m = s.actor == 0
                if m.any():
                    r = float(s.range_sc[m].mean())
                    for bb in BINS:
                        if _in_bin(r, bb):
                            res[bb].append(int(m.sum()))
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("road", "following"))
    ap.add_argument("--worlds", type=int, default=360)
    args = ap.parse_args()
    res = counts(args.mode, args.worlds)
    print(f"car, {args.mode}: bin (m), detections per scan, scans")
    for b in BINS:
        v = res[b]
        print(f"  {b:>4g}  {np.mean(v) if v else float('nan'):6.2f}  {len(v):5d}")


if __name__ == "__main__":
    main()
