"""Calibration / validation figures for the tracking AEB's defaults (issue 11).

For each default of :mod:`agents.aeb`, :mod:`agents.tracker` and :mod:`agents.grid` this
prints the value, its source (``shared/research/aeb-tracking.md``, section given) and a
figure measured on the model itself:

- **actuation latency**: the dead time of a full-brake step command, read off the world's
  ego (speed trace after the command);
- **stopping distance** per speed from the world's ego under the planner's own command (the
  deceleration ramped at the staging's jerk, cycle by cycle) against the hand formula
  ``v t_d + v t_r - a t_r^2 / 6 + (v - a t_r / 2)^2 / (2 a)`` the staging assumes;
- **staging TTCs** at 10 / 20 / 30 km/h against the research note's table;
- **tracker**: velocity error 0.5 s after a crossing pedestrian's first detection and in
  steady state, and the mean NEES of the 4-D state (consistent: 4), Monte Carlo over noisy
  oracle-like clusters with missed detections;
- **grid**: the probability that a cell is occupied under per-cycle random clutter of hit
  probability ``p`` (it must stay ~0 below the break-even ``miss / (hit + miss)``), the
  cycles to occupancy and occupied fraction of a persistent target of detection probability
  ``Pd``; and, in closed loop, the per-cycle probability that a standing pedestrian returns a
  static point above the grid's RCS floor, by gap (what ``blind_range`` rests on);
- **Doppler-moving share** (``AebParams.min_moving``): in closed loop, the share of the
  points of each VRU class and of everything else (parked cars, walls, ground, clutter) in
  front of the ego whose ``|vr_comp|`` reaches SPEC 6's ``v_static``, by scenario.

Run: ``python -m scenarios.aeb_calibration [--quick]``. It lives in ``scenarios`` because it
drives the world (``sim``) with the planner's parts (``agents``).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from agents.aeb import AebParams, stopping_distance, thresholds
from agents.grid import GridParams, OccupancyGrid
from agents.tracker import Tracker, TrackerParams
from saferad import ClusterSummaries

CYCLE = 0.0735  # s, the closed loop's cycle (scenarios.episode.CYCLE_TIME)
KMH = (4.0, 10.0, 20.0, 30.0)


@dataclass(frozen=True)
class Figure:
    """One line of the calibration: ``name``, the default ``value``, its ``source`` and the
    ``measured`` figure (text), with the numbers in ``data`` for tests."""

    name: str
    value: str
    source: str
    measured: str
    data: dict


# -- actuation and stopping -------------------------------------------------------------------
def _world(v0: float, delay: float):
    from sim import EgoSpec, LotLayout, Scenario, World

    sc = Scenario(layout=LotLayout(walls=False, furniture=False),
                  ego=EgoSpec(actuation_delay=delay), ego_start=(0.0, 0.0, 0.0, v0),
                  vrus=(), parked_spots=(), parked_jitter=(0.0, 0.0), statics=())
    return World(sc, seed=0, dt=CYCLE, radar=False)


def measured_latency(v0: float = 20 / 3.6, a: float = 6.0) -> float:
    """Dead time (s) of a step brake command ``-a`` in the world's ego at ``v0``: from the
    speed of the first cycle after onset, ``t_d = t - (v0 - v) / a`` (constant deceleration
    from the onset on)."""
    w = _world(v0, AebParams().latency)
    while True:
        w.step(-a, 0.0)
        if w.ego.v < v0 - 1e-9:
            return w.t - (v0 - w.ego.v) / a


def measured_stop(v0: float, p: AebParams) -> float:
    """Distance (m) the world's ego travels from a full-brake trigger at ``v0`` to rest,
    commanded as the tracking planner does: the deceleration ramps by ``jerk * dt`` per
    cycle up to ``a_full``; the world adds its actuation dead time."""
    w = _world(v0, p.latency)
    decel, x0 = 0.0, w.ego.x
    for _ in range(2000):
        decel = min(p.a_full, decel + p.jerk * CYCLE)
        w.step(-decel, 0.0)
        if w.ego.v <= 0.0:
            break
    return w.ego.x - x0


# -- tracker ----------------------------------------------------------------------------------
def tracker_crossing(runs: int, p: TrackerParams | None = None, *, speed: float = 1.39,
                     sigma: float = 0.2, pd: float = 0.9, seconds: float = 3.0,
                     seed: int = 0) -> dict:
    """Monte Carlo of a pedestrian crossing at ``speed`` (m/s) 10 m ahead of a standing
    ego: clusters of half size 0.25 x 0.3 m centred on the truth plus ``sigma`` noise, each
    cycle seen with probability ``pd``. Returns the median and 95th percentile of the speed
    error |v_est - v| at 0.5 s after the first detection, the steady-state RMSE (after
    1.5 s) and the mean NEES of the state over the steady part."""
    p = p or TrackerParams()
    rng = np.random.default_rng(seed)
    n = int(round(seconds / CYCLE))
    k05 = int(round(0.5 / CYCLE))
    err05, steady, nees = [], [], []
    for _ in range(runs):
        tr = Tracker(p)
        for k in range(n):
            tx, ty = 10.0, -3.0 + speed * k * CYCLE
            if k == 0 or rng.random() < pd:
                zx, zy = tx + rng.normal(0, sigma), ty + rng.normal(0, sigma)
                c = ClusterSummaries(np.array([zx]), np.array([zy]), np.array([zx - 0.25]),
                                     np.array([zx + 0.25]), np.array([zy - 0.3]),
                                     np.array([zy + 0.3]), np.array([3]), np.zeros(1),
                                     np.zeros(1))
            else:
                c = ClusterSummaries(*(np.empty(0) for _ in range(9)))
            t = tr.step(CYCLE, c, (0.0, 0.0, 0.0))
            if not len(t):
                continue
            i = int(np.argmin(np.hypot(t.x - tx, t.y - ty)))
            e = np.array([t.x[i] - tx, t.y[i] - ty, t.vx[i], t.vy[i] - speed])
            if k == k05:
                err05.append(math.hypot(e[2], e[3]))
            if k * CYCLE >= 1.5:
                steady.append(e[2] ** 2 + e[3] ** 2)
                nees.append(float(e @ np.linalg.solve(tr.covariance()[i], e)))
    return {"err05_median": float(np.median(err05)),
            "err05_p95": float(np.percentile(err05, 95)),
            "steady_rmse": float(math.sqrt(np.mean(steady))), "nees": float(np.mean(nees))}


# -- grid -------------------------------------------------------------------------------------
def grid_clutter(p_hit: float, cycles: int, cells: int = 2000, seed: int = 0,
                 params: GridParams | None = None) -> float:
    """Fraction of cell-cycles occupied when each of ``cells`` cells is hit independently
    with probability ``p_hit`` per cycle (random clutter, re-drawn every cycle)."""
    g = OccupancyGrid(params or GridParams(size=12.0))
    rng = np.random.default_rng(seed)
    side = int(math.ceil(math.sqrt(cells)))
    ii, jj = np.divmod(np.arange(cells), side)
    cx, cy = (ii + 0.5) * g.params.cell - 5.0, (jj + 0.5) * g.params.cell - 5.0
    occ, n = 0, 0
    for k in range(cycles):
        m = rng.random(cells) < p_hit
        g.update(cx[m], cy[m], (0.0, 0.0))
        if k >= 20:
            occ += g.occupied_cells(-5.0, 5.0, -5.0, 5.0)[0].size
            n += cells
    return occ / n


def grid_target(pd: float, cycles: int, runs: int, seed: int = 0,
                params: GridParams | None = None) -> tuple[float, float]:
    """A persistent target's cell hit with probability ``pd`` per cycle: the median cycles
    to its first occupancy (inf if never) and the fraction of cycles it is occupied after
    that."""
    rng = np.random.default_rng(seed)
    first, frac = [], []
    for _ in range(runs):
        g = OccupancyGrid(params or GridParams(size=12.0))
        f, occ = math.inf, 0
        for k in range(cycles):
            h = rng.random() < pd
            g.update(np.array([1.1]) if h else np.empty(0), np.array([1.1]) if h else
                     np.empty(0), (0.0, 0.0))
            o = g.occupied_cells(1.0, 1.2, 1.0, 1.2)[0].size == 1
            if o and f == math.inf:
                f = k + 1
            occ += o and f < math.inf
        first.append(f)
        frac.append(occ / max(cycles - f + 1, 1) if f < math.inf else 0.0)
    return float(np.median(first)), float(np.mean(frac))


def pedestrian_returns_by_gap(seeds: int, stack: str = "rcs@-10",
                              bins: tuple[float, ...] = (0.0, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0,
                                                         10.0)) -> dict:
    """Closed loop, ``stationary_ped`` at 10 km/h without the grid (the ego drives through):
    per gap bin (m), the fraction of cycles with at least one static point of RCS at least
    the grid's ``min_rcs`` within 0.6 m of the pedestrian."""
    from scenarios.episode import run_episode

    floor = GridParams().min_rcs
    edges = np.asarray(bins)
    hit, tot = np.zeros(len(edges) - 1), np.zeros(len(edges) - 1)
    for seed in range(seeds):
        r = run_episode("stationary_ped", stack, "track[static=off]", seed=seed,
                        params={"ego_speed": 10}, trace=True)
        for rec in r.trace:
            b = int(np.searchsorted(edges, rec.gap_m, side="right")) - 1
            if not 0 <= b < len(tot):
                continue
            ex, ey, yaw = rec.ego_pose
            c, s = math.cos(yaw), math.sin(yaw)
            fx, fy = rec.vru_footprints[0].mean(0)
            px, py = c * (fx - ex) + s * (fy - ey), -s * (fx - ex) + c * (fy - ey)
            m = rec.result.static_points & (rec.cloud.rcs >= floor)
            on = m & (np.hypot(rec.cloud.x - px, rec.cloud.y - py) < 0.6)
            tot[b] += 1
            hit[b] += bool(on.any())
    return {"edges": edges.tolist(), "p": (hit / np.maximum(tot, 1)).tolist(),
            "cycles": tot.astype(int).tolist()}


#: Scenarios of the moving-share figure: (name, params) -- the benign walkers and cyclist,
#: the crossings, a group and a cyclist ridden behind.
SHARE_SCENARIOS = (("benign", None), ("cpna", {"ego_speed": 20}), ("cpnco", {"ego_speed": 20}),
                   ("group_crossing", None), ("cbla", None))


def doppler_moving_share(seeds: int, scenarios=SHARE_SCENARIOS) -> dict:
    """Closed loop (``rcs@-10``, ``track[static=off]``: the ego drives on into the VRU; the
    raw cloud is the same for every stack): per (scenario, class), the share of points in
    front of the ego (vehicle frame x 0-20 m, |y| < 4 m) with ``|vr_comp| >= v_static``
    (SPEC 6, 0.5 m/s), and the cycles with points. A point is a VRU's when it lies within
    0.3 m of the VRU's true footprint (its box grown by 0.3 m); ``static`` is every point
    further than 1.5 m from all VRU footprints."""
    from saferad import SaferadParams
    from scenarios.catalogue import build_scenario
    from scenarios.episode import run_episode
    from sim.geometry import box_distance

    v_static = SaferadParams().static_vr_min
    out: dict = {}
    for name, params in scenarios:
        for seed in range(seeds):
            setup = build_scenario(name, params, seed)
            kinds = [v.kind.name for v in setup.world.vrus]
            r = run_episode(setup, "rcs@-10", "track[static=off]", seed=seed, trace=True)
            for rec in r.trace:
                cl = rec.cloud
                front = (cl.x >= 0) & (cl.x <= 20) & (np.abs(cl.y) < 4)
                ex, ey, yaw = rec.ego_pose
                c, s = math.cos(yaw), math.sin(yaw)
                wx, wy = ex + c * cl.x - s * cl.y, ey + s * cl.x + c * cl.y
                fp = rec.vru_footprints
                near_any = np.zeros(len(cl), bool)
                for a in range(fp.shape[0]):
                    cx, cy = fp[a].mean(0)
                    hx = np.hypot(*(fp[a, 1] - fp[a, 0])) / 2
                    hy = np.hypot(*(fp[a, 2] - fp[a, 1])) / 2
                    h = math.atan2(*(fp[a, 1] - fp[a, 0])[::-1])
                    d = box_distance((wx, wy, np.zeros(len(cl)), np.zeros(len(cl)),
                                      np.zeros(len(cl))), (cx, cy, h, hx, hy))
                    near_any |= d <= 1.5
                    own = front & (d <= 0.3)
                    if own.any():
                        acc = out.setdefault((name, kinds[a]), [0, 0, 0])
                        acc[0] += int((np.abs(cl.vr_comp[own]) >= v_static).sum())
                        acc[1] += int(own.sum())
                        acc[2] += 1
                static = front & ~near_any
                acc = out.setdefault((name, "static"), [0, 0, 0])
                acc[0] += int((np.abs(cl.vr_comp[static]) >= v_static).sum())
                acc[1] += int(static.sum())
                acc[2] += 1
    return {k: {"share": m / max(n, 1), "points": n, "cycles": cy}
            for k, (m, n, cy) in out.items()}


# -- the table --------------------------------------------------------------------------------
def calibrate(quick: bool = False) -> list[Figure]:
    """Every figure; ``quick``: fewer Monte Carlo runs and closed-loop seeds."""
    a, tp, gp = AebParams(), TrackerParams(), GridParams()
    out: list[Figure] = []
    lat = measured_latency()
    out.append(Figure("actuation latency", f"{a.latency} s",
                      "research 1b [K]; brief 0.1-0.4 s; sim.actuation (world's ego)",
                      f"step brake at 20 km/h: dead time {lat:.3f} s in the world's ego",
                      {"latency": lat}))
    rows, data = [], {}
    for kmh in KMH:
        v = kmh / 3.6
        d_hand = stopping_distance(v, a.a_full, a.latency, a.jerk)
        d_world = measured_stop(v, a)
        data[kmh] = (d_hand, d_world)
        rows.append(f"{kmh:.0f} km/h {d_world:.2f} m (formula {d_hand:.2f})")
    out.append(Figure("stopping distance", f"a_full {a.a_full} m/s2, jerk {a.jerk} m/s3, "
                      f"t_d {a.latency} s", "research 1b table (0.47/1.59/4.49/8.68 m)",
                      "world: " + "; ".join(rows), {"stop": data}))
    th = {kmh: thresholds(kmh / 3.6, a) for kmh in (10.0, 20.0, 30.0)}
    out.append(Figure("staging TTC (warning/partial/full)",
                      f"T_FB = d_stop/v + {a.ttc_margin} s, partial +{a.partial_lead} s, "
                      f"warning max(T_FB + {a.warning_lead}, {a.warning_min}) s",
                      "research 6 (T_FB 0.87/1.11/1.34 s), EN26 FCW >= 1.7 s",
                      "; ".join(f"{k:.0f} km/h {w:.2f}/{p_:.2f}/{f:.2f} s"
                                for k, (w, p_, f) in th.items()), {"thresholds": th}))
    trk = tracker_crossing(20 if quick else 200, tp)
    out.append(Figure("tracker noise", f"q {tp.q} m2/s3, sigma {tp.sigma_meas} m, sigma_v0 "
                      f"{tp.sigma_v0} m/s, gate {tp.gate}, {tp.confirm_m}/{tp.confirm_n}, "
                      f"coast {tp.coast_time} s",
                      "research 2 and 6 (MC q 1-3: v-RMSE start 0.49-0.72, steady 0.29-0.44 "
                      "m/s)",
                      f"crossing 1.39 m/s, sigma 0.2 m, Pd 0.9: |v err| at 0.5 s median "
                      f"{trk['err05_median']:.2f} / p95 {trk['err05_p95']:.2f} m/s, steady "
                      f"RMSE {trk['steady_rmse']:.2f} m/s, NEES {trk['nees']:.2f} (4 = "
                      "consistent)", trk))
    cyc = 200 if quick else 600
    clutter = {ph: grid_clutter(ph, cyc) for ph in (0.02, 0.05, 0.1, 0.2, 0.3)}
    target = {pd: grid_target(pd, 150, 10 if quick else 50) for pd in (0.4, 0.5, 0.7, 0.9)}
    out.append(Figure("grid evidence", f"hit +{gp.hit}, miss -{gp.miss}, clamp "
                      f"[{gp.floor}, {gp.clamp}], occupied {gp.occupied}, release "
                      f"{gp.release}, min_rcs {gp.min_rcs} dBsm",
                      "research 3 (OctoMap hit 0.7 / miss 0.4 / clamp), sim.actors CHILD "
                      "RCS from -15 dBsm",
                      "P(occupied) under random clutter p: " + ", ".join(
                          f"{ph}: {v:.1e}" for ph, v in clutter.items())
                      + f" (break-even p {gp.miss / (gp.hit + gp.miss):.2f}); target Pd: "
                      + ", ".join(f"{pd}: {c:.0f} cycles, {f:.0%} occupied"
                                  for pd, (c, f) in target.items()),
                      {"clutter": clutter, "target": target}))
    ped = pedestrian_returns_by_gap(2 if quick else 6)
    e = ped["edges"]
    out.append(Figure("grid blind zone", f"blind_range {gp.blind_range} m",
                      "measured here (no source); OctoMap-style keep-unknown",
                      "standing pedestrian, rcs@-10, P(static return >= min_rcs) by gap: "
                      + ", ".join(f"{e[i]:g}-{e[i + 1]:g} m {p_:.2f}"
                                  for i, p_ in enumerate(ped["p"])), ped))
    share = doppler_moving_share(1 if quick else 4,
                                 SHARE_SCENARIOS[:2] if quick else SHARE_SCENARIOS)
    out.append(Figure("Doppler-moving share", f"min_moving {a.min_moving}, moving_memory "
                      f"{tp.moving_memory} updates",
                      "measured here; SPEC 6 v_static; sim.radar.gait (limbs move along "
                      "the heading only)",
                      "share of points with |vr_comp| >= v_static, in front of the ego: "
                      + ", ".join(f"{k[0]} {k[1]} {v['share']:.3f} ({v['points']} pts)"
                                  for k, v in sorted(share.items())),
                      {"share": share}))
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer runs and seeds")
    args = ap.parse_args(argv)
    for f in calibrate(args.quick):
        print(f"{f.name}\n  value:    {f.value}\n  source:   {f.source}\n"
              f"  measured: {f.measured}")


if __name__ == "__main__":
    main()
