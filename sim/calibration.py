"""Radar calibration figures (issue #3's closing note): ``python -m sim.calibration``.

Prints, from the simulator itself: Monte Carlo vs closed-form Pd over an SNR grid, adult
pedestrian detections per scan and detected RCS at 5-20 m, the occluded child, the
noise false-alarm rate against Pfa x cells, and the detections per scan of the default
lot. The pass/fail checks live in ``tests/sim/test_radar.py``; this module only reports the
numbers.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from saferad.radarscenes import Label
from sim.actors import CHILD, PARKED_CAR, PEDESTRIAN, VRU, SpeedProfile
from sim.radar import RadarParams, detection_probability, monte_carlo_pd
from sim.scenario import LotLayout, Scenario, StaticObject, lively_lot
from sim.world import World

_STAND = SpeedProfile((1e6,), (0.0,))


def _world(vrus, radar, statics=(), seed=0) -> World:
    sc = Scenario(layout=LotLayout(walls=False), ego_start=(0.0, 0.0, 0.0, 0.0),
                  vrus=tuple(vrus), parked_spots=(), statics=tuple(statics), radar=radar)
    return World(sc, seed=seed)


def _scans(world: World, steps: int, sensors=(1, 2, 3, 4)):
    out = []
    for _ in range(steps):
        out += [s for s in world.step(0.0, 0.0).scans if s.sensor in sensors]
    return out


def main() -> None:
    rng = np.random.default_rng(0)
    print("Pd, Monte Carlo receiver (20,000 cycles) vs closed form, Pfa 1e-4, SNR 0..27 dB:")
    for sw in (0, 1, 3):
        err = [abs(monte_carlo_pd(float(s), 1e-4, sw, 20000, rng)
                   - float(detection_probability(s, 1e-4, sw))) for s in range(0, 28, 3)]
        print(f"  Swerling {sw}: max |MC - closed form| = {max(err):.4f}")
    quiet = RadarParams(ground_rate=0.0, n_range_cells=1, n_doppler_cells=1)
    print("Adult pedestrian ahead, front radars, 8 worlds x 20 steps:")
    for d in (5.0, 10.0, 15.0, 20.0):
        counts, rcs = [], []
        for seed in range(8):
            ped = VRU(PEDESTRIAN, ((3.8 + d, 0.0), (3.8 + d, 1.0)), _STAND)
            for s in _scans(_world([ped], quiet, seed=seed), 20, (2, 3)):
                m = s.actor == 0
                counts.append(int(m.sum()))
                rcs += s.rcs[m].tolist()
        p10, p50, p90 = np.percentile(rcs, [10, 50, 90])
        print(f"  {d:4.0f} m: median {np.median(counts):.0f} detections/scan (mean "
              f"{np.mean(counts):.2f}); RCS p10/p50/p90 {p10:.1f} / {p50:.1f} / {p90:.1f} dBsm")
    print("Parked car broadside ahead (RadarScenes per detection: -7 at 1 m, +5 at 10 m, "
          "+10 at 20-30 m; 12 / 5 / 2 points at 1 / 15 / 40 m):")
    for d in (1.0, 10.0, 25.0, 40.0):
        counts, rcs = [], []
        for seed in range(8):
            car = StaticObject(PARKED_CAR, 3.8 + d + 0.9, 0.0, 1.5707963)
            for s in _scans(_world([], quiet, (car,), seed), 20, (2, 3)):
                m = s.label_id == Label.STATIC
                counts.append(int(m.sum()))
                rcs += s.rcs[m].tolist()
        print(f"  {d:4.0f} m: mean {np.mean(counts):.1f} detections/scan; RCS median "
              f"{np.median(rcs):.1f} dBsm")
    car = StaticObject(PARKED_CAR, 10.0, -3.5, 0.0)
    for y, label in ((-5.0, "behind the car"), (-1.6, "emerged")):
        kid = VRU(CHILD, ((10.0, y), (10.0, y + 1.0)), _STAND)
        n = [int((s.actor == 0).sum()) for seed in range(4)
             for s in _scans(_world([kid], quiet, (car,), seed), 20)]
        print(f"  child {label}: detections in {np.mean(np.array(n) > 0):.0%} of scans "
              f"({sum(n)} in {len(n)} scans)")
    rp = RadarParams(ground_rate=0.0)
    n = [len(s) for s in _scans(_world([], rp, seed=1), 200)]
    print(f"Noise false alarms in an empty lot: {np.mean(n):.3f} per scan over {len(n)} scans; "
          f"Pfa x cells = {rp.pfa * rp.n_cells:.4f}")
    print("Detections per scan in the default lively lot (20 parked cars, ego driving the "
          "aisle; RadarScenes: ~95 standing, ~205 moving in city streets):")
    for k in (1, 3):
        counts = []
        for seed in range(3):
            lot = replace(lively_lot(np.random.default_rng(seed), n_parked=20),
                          radar=RadarParams(visibility_oversample=k))
            w = World(lot, seed=seed)
            for _ in range(60):
                counts += [len(s) for s in w.step(0.5, 0.0).scans]
        print(f"  visibility_oversample {k}: mean {np.mean(counts):.1f}, median "
              f"{np.median(counts):.0f} over {len(counts)} scans")


if __name__ == "__main__":
    main()
