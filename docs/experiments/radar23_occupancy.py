"""radar23: the whole-scene rows against the lot's occupancy (issue 10, a diagnostic).

``PYTHONPATH=$PWD python docs/experiments/radar23_occupancy.py [--parked N ...] [--lots K]
[--steps S] [--ego-speed V]``

Runs the calibration's whole-scene protocol (``sim.calibration.scene_world`` with its
``n_parked``: the lively lot of lot seeds ``0 .. K-1``, the ego standing 15 m into the
aisle or driving it, ``S`` steps each, detections per scan of every sensor) with ``N``
parked cars and vans instead of the protocol's 20. Measured 2026-12-24 at ``272a6ca`` (ten
lots, 40 steps; the last column with ``--ego-speed 7``; the row for 20 reproduces
``python -m sim.calibration``):

| parked | standing | driving 2 m/s | driving 7 m/s |
|---|---|---|---|
| 20 (protocol) | 70.9 | 106.2 | 139.1 |
| 38 (``Scenario.occupancy`` 0.6 of 64 bays) | 64.7 | 92.9 | 117.6 |
| 50 | 60.2 | 86.5 | 105.6 |

A fuller lot gives *fewer* detections: the parked cars hide the walls and façades behind
them and compete with them for range-Doppler peaks (``radar7_scene_sources.py`` counts the
sources). More parked content does not bring the scene rows into band.
"""

from __future__ import annotations

import argparse

import scenarios  # noqa: F401  (before numpy: the project's numpy dispatch cap)
from sim.calibration import scene_world


def per_scan(parked: int, mode: str, lots: int, steps: int, ego_speed: float | None) -> float:
    counts: list[int] = []
    for seed in range(lots):
        w = scene_world(seed, mode, ego_speed=ego_speed if mode == "moving" else None,
                        n_parked=parked)
        for _ in range(steps):
            counts += [len(s) for s in w.step(0.0, 0.0).scans]
    return sum(counts) / len(counts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parked", type=int, nargs="+", default=[20, 38])
    ap.add_argument("--lots", type=int, default=10)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--ego-speed", type=float, default=None)
    a = ap.parse_args()
    print("parked  standing  driving (detections per scan)")
    for n in a.parked:
        st = per_scan(n, "standing", a.lots, a.steps, None)
        mv = per_scan(n, "moving", a.lots, a.steps, a.ego_speed)
        print(f"{n:6d}  {st:8.1f}  {mv:7.1f}", flush=True)


if __name__ == "__main__":
    main()
