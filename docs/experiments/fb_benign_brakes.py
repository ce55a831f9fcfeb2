"""fb: what the tracking AEB's false brakes on benign drives braked for.

Re-runs ``benign`` episodes (planner ``track``) and, for every brake event, reads the
planner's own trigger (``agents.aeb.BrakeEvent``: track id, TTC, stage) and the tracker's
state at that cycle (age, misses, Doppler-moving share, velocity), then matches the track's
position over its whole life against the world's ground truth: the nearest true VRU (which
one, its distance), the nearest parked vehicle (car or van) and whether the VRU was ever in
conflict with the ego's plan. A track whose matched VRU changes during its life jumped
between persons (a tracker re-association), one that sat on a parked vehicle's flank is a
flank track.

Usage (one process)::

    PYTHONPATH=$PWD python docs/experiments/fb_benign_brakes.py --sweep 0 100
        # every false brake of the six closed-loop stacks on benign seeds 0-99
    PYTHONPATH=$PWD python docs/experiments/fb_benign_brakes.py rcs@-10:91 saferad@-10:91
        # trace of given (stack, seed) pairs; --variation protocol for varied trials
    PYTHONPATH=$PWD python docs/experiments/fb_benign_brakes.py --sweep 0 300 --stacks none \
        --van spacing=0.3       # counterfactual lots: --van / --car FIELD=VALUE (repeatable)
                                # replace fields of sim.actors.VAN / PARKED_CAR in sim.lot;
                                # --van-as-car: the vans' boxes with the parked car's class

Figures (main at 272a6ca, 2026-12-24, one process; planner ``track``). Benign seeds 0-99,
nominal trials (as README's "12 against 5"): 12 false brakes, as README says -- ``rcs@-10``
and ``saferad@-10`` once each (seed 91, the same track), ``saferad-velocity@-10`` 3 (10, 11,
91), ``none`` 7 (15, 47 x2, 50, 63 x2, 74), ``oracle`` and ``blind`` 0. Protocol trials
(``--variation protocol``): 3 -- ``saferad-velocity@-10`` seed 39, ``none`` 24 and 37.
Every one is ``source = track`` (none from the grid), TTC 1.15-1.65 s (partial stage) for
the first brake of an episode. What they braked for (``python ... rcs@-10:91 ...``):

stack, seed, t (s): braked for (the track's VRUs over its life); track age; TTC (s); verdict

* rcs@-10 and saferad@-10 (the same track), 91, 5.81: the oncoming cyclist, on a track born on
  the kerb walker that took the crosser's cluster (c74) and then the cyclist's (c76); track
  velocity (0.97, -1.64) against the cyclist's (-3.33, 0); age 9; 1.30; tracker artefact.
* saferad-velocity@-10, 10 / 11 / 91, 5.88 / 5.66 / 5.81: walker -> crosser (after 2 / 4 / 0
  coasted cycles) -> cyclist, v_y -2.1 / -1.7 / -1.8; age 11 / 12 / 9; 1.15 / 1.45 / 1.30;
  tracker artefact.
* none, 15 47 50 63 74, 5.15-5.37: the walker's track, coasting 3-4 cycles, takes the
  crosser's cluster (15 and 47 then the cyclist's), v_y -1.9 to -2.4 against the crosser's
  +1.4; age 10-12; 1.60-1.65; tracker artefact.
* none, 47 and 63 (second brakes), 7.06 / 7.13: an old walker track (4 / 5 misses) takes the
  cyclist's points, v_y -3.1 / -1.9; age 27 / 26; 0.35 / 0.85 (63: 1.4 m from the cyclist,
  attributed "clutter"); tracker artefact.

Vans: no point within 1 m of any of these tracks belongs to a parked vehicle (only the
VRUs' and, now and then, one ghost/ground/noise point); the nearest parked vehicle is
3.0-6.3 m from each trigger (a van for seed 91 and none's 47). Seeds with a van in the far
row near the meeting point (x 8-22 m) brake no more often than the others (6 of 63 vs 22 of
237, seeds 0-299, the four radar stacks). ``none``'s false brakes over seeds 0-299 (from
``--sweep 0 300 --stacks none`` with the options given): VAN 17; ``--van height=1.5``
14 (12 on VAN's seeds) and ``--van z_range=0.2,1.0`` 8 (5 on VAN's seeds: the radar stream
is unchanged when the scatterer count is); realisations that change the scatterer count
reshuffle the radar stream and give other seeds: ``--van-as-car`` 4, ``--van spacing=0.3``
1, ``spacing=0.14`` 5, ``length=4.8`` 12, ``--car spacing=0.15`` 4 (vans unchanged). The
four radar stacks over seeds 0-299: VAN 36 (rcs 4, saferad 4, saferad-velocity 11, none
17), ``--van-as-car`` 17. The count follows the realisation, not the van's geometry or
density (17 against 1-12 is more spread than chance alone would give; not explained).
"""

from __future__ import annotations  # noqa: I001  (scenarios before numpy, below)

import argparse
import math

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy loads: the tests' results)

import numpy as np

import scenarios.episode as episode
from agents.track_planner import TrackPlanner
from sim.geometry import box_distance

STACKS = ("rcs@-10", "saferad@-10", "saferad-velocity@-10", "oracle", "blind", "none")


class _Spy:
    """Captures the episode's planner and world, and per cycle the tracker's tracks."""

    def __init__(self):
        self.agent = None
        self.world = None
        self.cycles: list[dict] = []
        self._mk, self._world = episode.make_planner, episode.World

    def __enter__(self):
        spy = self

        def make_planner(*a, **k):
            agent = spy._mk(*a, **k)
            if isinstance(agent, TrackPlanner):
                act = agent.act

                def wrapped(ego, clusters, plan, dt, **kw):
                    cmd = act(ego, clusters, plan, dt, **kw)
                    tr = agent.state.tracks
                    w = spy.world
                    st = w.vru_states()
                    spy.cycles.append(dict(
                        t=w.t, cycle=agent.state.cycle - 1, ego=(ego.x, ego.y, ego.yaw, ego.v),
                        ids=tr.ids.copy(), x=tr.box_x.copy(), y=tr.box_y.copy(),
                        vx=tr.vx.copy(), vy=tr.vy.copy(), age=tr.age.copy(),
                        misses=tr.misses.copy(), moving=tr.moving.copy(),
                        confirmed=tr.confirmed.copy(), hl=tr.half_length.copy(),
                        hw=tr.half_width.copy(),
                        vru=(st.x.copy(), st.y.copy(), st.heading.copy(), st.vx.copy(),
                             st.vy.copy())))
                    return cmd

                agent.act = wrapped
            spy.agent = agent
            return agent

        def world(*a, **k):
            spy.world = spy._world(*a, **k)
            return spy.world

        episode.make_planner, episode.World = make_planner, world
        return self

    def __exit__(self, *exc):
        episode.make_planner, episode.World = self._mk, self._world


def _nearest_vru(world, c, x, y):
    """(actor index, distance to its footprint) of the VRU nearest world (x, y) at cycle c."""
    vx, vy, vh = c["vru"][0], c["vru"][1], c["vru"][2]
    if not len(vx):
        return -1, math.inf
    d = box_distance((x, y, 0.0, 0.0, 0.0), (vx, vy, vh, world.actors.length / 2,
                                              world.actors.width / 2))
    i = int(np.argmin(d))
    return i, float(d[i])


def _nearest_static(world, x, y):
    """(kind name, distance) of the static object nearest world (x, y)."""
    box = world.statics.box
    d = box_distance((x, y, 0.0, 0.0, 0.0), box)
    i = int(np.argmin(d))
    return world.statics.kinds[i].name, float(d[i])


def _owners(world):
    """Per radar track id (bytes): what the target is ("pedestrian#0", "van", ...)."""
    a = len(world.actors)
    out = {}
    for i, tid in enumerate(world.targets.track_id):
        if tid:
            out[bytes(tid)] = (f"{world.scenario.vrus[i].kind.name}#{i}" if i < a
                               else world.statics.kinds[i - a].name)
    return out


def _points_near(world, records, cycles, track_id, last, radius=1.0, n=6):
    """For the track's last ``n`` cycles: the cloud's points within ``radius`` of the track
    (world), counted by what they belong to ("-": ghost, ground or noise), with how many
    move by Doppler (|vr_comp| >= 0.4 m/s)."""
    owners = _owners(world)
    by_t = {round(rec.t, 6): rec for rec in records}
    out = []
    for cc in cycles:
        if cc["cycle"] > last or cc["cycle"] <= last - n:
            continue
        k = np.flatnonzero(cc["ids"] == track_id)
        rec = by_t.get(round(cc["t"], 6))
        if not k.size or rec is None:
            continue
        k = int(k[0])
        ex, ey, eyaw = rec.ego_pose
        cl = rec.cloud
        c, s = math.cos(eyaw), math.sin(eyaw)
        wx = ex + c * cl.x - s * cl.y
        wy = ey + s * cl.x + c * cl.y
        near = np.hypot(wx - cc["x"][k], wy - cc["y"][k]) <= radius
        tids = cl.track_id if cl.track_id is not None else [b""] * len(cl.x)
        counts: dict[str, list[int]] = {}
        for i in np.flatnonzero(near):
            o = owners.get(bytes(tids[i]), "-")
            m = counts.setdefault(o, [0, 0])
            m[0] += 1
            m[1] += int(abs(cl.vr_comp[i]) >= 0.4)
        out.append((cc["cycle"], {o: tuple(v) for o, v in sorted(counts.items())}))
    return out


def _kind(world, i):
    return world.scenario.vrus[i].kind.name if i >= 0 else "-"


def trace(stack: str, seed: int, variation: str = "none", verbose: bool = True) -> list[dict]:
    """Every brake event of one benign episode with what the track was (module doc)."""
    with _Spy() as spy:
        r = episode.run_episode("benign", stack, "track", seed=seed, variation=variation,
                                trace=True)
    agent, world = spy.agent, spy.world
    by_cycle = {c["cycle"]: c for c in spy.cycles}
    ever_conflict = np.zeros(len(world.actors), bool)
    for rec in r.trace:
        ever_conflict |= np.asarray(rec.vru_in_conflict, bool)
    rows = []
    for ev, log in zip(agent.triggers, r.brake_log, strict=True):
        c = by_cycle[ev.cycle]
        row = dict(stack=stack, seed=seed, t=log["t"], source=ev.source, cause=log["cause"],
                   false=log["false"], ttc=ev.ttc, stage=ev.stage, ego_v=c["ego"][3],
                   ego_x=c["ego"][0])
        a, d = _nearest_vru(world, c, ev.x, ev.y)
        row.update(vru=_kind(world, a), vru_d=d, vru_in_conflict_ever=bool(
            ever_conflict[a]) if a >= 0 else False)
        row["static"], row["static_d"] = _nearest_static(world, ev.x, ev.y)
        if ev.source == "track":
            j = int(np.flatnonzero(c["ids"] == ev.track_id)[0])
            row.update(age=int(c["age"][j]), misses=int(c["misses"][j]),
                       moving=float(c["moving"][j]), tvx=float(c["vx"][j]),
                       tvy=float(c["vy"][j]), hl=float(c["hl"][j]), hw=float(c["hw"][j]))
            if a >= 0:
                row.update(true_vx=float(c["vru"][3][a]), true_vy=float(c["vru"][4][a]))
            # the track's life: nearest VRU (kind, distance) and nearest static per cycle
            life = []
            for cc in spy.cycles:
                if cc["cycle"] > ev.cycle:
                    break
                k = np.flatnonzero(cc["ids"] == ev.track_id)
                if not k.size:
                    continue
                k = int(k[0])
                ai, ad = _nearest_vru(world, cc, cc["x"][k], cc["y"][k])
                sn, sd = _nearest_static(world, cc["x"][k], cc["y"][k])
                life.append((cc["cycle"], round(cc["t"], 2), ai, round(ad, 2), sn,
                             round(sd, 2), round(float(cc["vx"][k]), 2),
                             round(float(cc["vy"][k]), 2), int(cc["misses"][k])))
            row["life"] = life
            row["points"] = _points_near(world, r.trace, spy.cycles, ev.track_id, ev.cycle)
            matched = [x[2] for x in life if x[3] <= 1.0]
            row["vrus_on_track"] = sorted({_kind(world, m) + f"#{m}" for m in matched})
            # re-associations to another VRU: (cycle, from, to, misses coasted before)
            jumps, prev, miss = [], None, 0
            for step in life:
                if step[3] <= 1.0 and prev is not None and step[2] != prev:
                    jumps.append(f"c{step[0]} {_kind(world, prev)}#{prev}->"
                                 f"{_kind(world, step[2])}#{step[2]} after {miss} misses")
                if step[3] <= 1.0:
                    prev = step[2]
                miss = step[8]
            row["jumps"] = jumps
        rows.append(row)
        if verbose:
            _print(row)
    return rows


def _print(row):
    keys = ("stack", "seed", "t", "source", "cause", "false", "ttc", "stage", "ego_v", "ego_x",
            "vru", "vru_d", "vru_in_conflict_ever", "static", "static_d", "age", "misses",
            "moving", "tvx", "tvy", "true_vx", "true_vy", "hl", "hw", "vrus_on_track", "jumps")
    print("  ".join(f"{k}={_fmt(row[k])}" for k in keys if k in row))
    for step in row.get("life", ()):
        c, t, a, d, sn, sd, vx, vy, miss = step
        print(f"    cyc {c:3d} t {t:5.2f} vru#{a} d {d:.2f}  static {sn} d {sd:.2f}  "
              f"v ({vx:.2f}, {vy:.2f}) miss {miss}")
    for cyc, counts in row.get("points", ()):
        print(f"    cyc {cyc:3d} points within 1 m (all, moving): {counts}")


def _fmt(v):
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def _patch_lot(van: list[str], car: list[str], van_as_car: bool) -> None:
    """Counterfactual lots: fields of the lot's van and parked-car classes replaced."""
    import dataclasses

    import sim.lot as lot

    def fields(items):
        out = {}
        for item in items:
            k, v = item.split("=", 1)
            out[k] = tuple(float(x) for x in v.split(",")) if "," in v else float(v)
        return out

    if van_as_car:
        lot.VAN = dataclasses.replace(lot.PARKED_CAR, name="van_as_car", length=lot.VAN.length,
                                      width=lot.VAN.width)
    if van:
        lot.VAN = dataclasses.replace(lot.VAN, **fields(van))
    if car:
        lot.PARKED_CAR = dataclasses.replace(lot.PARKED_CAR, **fields(car))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--van", action="append", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--car", action="append", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--van-as-car", action="store_true")
    ap.add_argument("pairs", nargs="*", help="stack:seed")
    ap.add_argument("--sweep", nargs=2, type=int, metavar=("FIRST", "STOP"))
    ap.add_argument("--stacks", default=",".join(STACKS))
    ap.add_argument("--variation", default="none")
    a = ap.parse_args()
    _patch_lot(a.van, a.car, a.van_as_car)
    if a.sweep:
        for stack in a.stacks.split(","):
            n = 0
            for seed in range(*a.sweep):
                r = episode.run_episode("benign", stack, "track", seed=seed,
                                        variation=a.variation)
                for e in r.brake_log:
                    if e["false"]:
                        n += 1
                        print(f"{stack} seed {seed} t {e['t']:.2f} {e['source']} {e['cause']}",
                              flush=True)
            print(f"{stack}: {n} false brakes", flush=True)
    for pair in a.pairs:
        stack, seed = pair.rsplit(":", 1)
        trace(stack, int(seed), a.variation)


if __name__ == "__main__":
    main()
