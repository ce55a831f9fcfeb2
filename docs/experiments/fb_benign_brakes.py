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

Figures (main at 272a6ca, 2026-12-24; see the fb report for the table): nominal trials,
benign seeds 0-99, planner ``track`` -- see the report.
"""

from __future__ import annotations

import scenarios  # noqa: F401  (caps numpy's dispatch before numpy is imported)

import argparse
import math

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
            matched = [x[2] for x in life if x[3] <= 1.0]
            row["vrus_on_track"] = sorted({_kind(world, m) + f"#{m}" for m in matched})
        rows.append(row)
        if verbose:
            _print(row)
    return rows


def _print(row):
    keys = ("stack", "seed", "t", "source", "cause", "false", "ttc", "stage", "ego_v", "ego_x",
            "vru", "vru_d", "vru_in_conflict_ever", "static", "static_d", "age", "misses",
            "moving", "tvx", "tvy", "true_vx", "true_vy", "hl", "hw", "vrus_on_track")
    print("  ".join(f"{k}={_fmt(row[k])}" for k in keys if k in row))
    for step in row.get("life", ()):
        print("    cyc %3d t %5.2f vru#%d d %.2f  static %s d %.2f  v (%.2f, %.2f) miss %d" % step)


def _fmt(v):
    return f"{v:.2f}" if isinstance(v, float) else str(v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", nargs="*", help="stack:seed")
    ap.add_argument("--sweep", nargs=2, type=int, metavar=("FIRST", "STOP"))
    ap.add_argument("--stacks", default=",".join(STACKS))
    ap.add_argument("--variation", default="none")
    a = ap.parse_args()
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
