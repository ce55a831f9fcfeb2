"""Per-cycle CPU time of the tracking AEB planner (tracker + grid + decision) next to the
reactive ``brake`` planner, in the same run on the same synthetic cycles.

A straight drive at 20 km/h past ``--tracks`` pedestrian-sized clusters walking in random
directions around the ego's path (at least that many confirmed tracks once warmed up), with
``--static`` static points per cycle from a row of parked cars for the grid. Both planners
get the same clusters and the nominal plan published that cycle; the timed part is
``act()`` (for ``track``: tracking, grid update and query, conflicts, staging). ``plan()``
(the follower's 15-state rollout, the same for both) is timed separately. The planners are
interleaved cycle by cycle; BLAS is pinned to one thread; times are the thread's CPU time
(``time.thread_time``), so other processes' load does not count as ours. Target (issue 11):
``track`` at 20 tracks <= 150 us median.

``plan`` is also timed on a route whose ``project`` / ``point_at`` are the previous numpy
versions (:class:`NumpyRoute`, issue 15), bit-identical plans. Since issue 15's third round
the plan is one compiled kernel on the route's ``table`` and calls neither method, so the
two figures time the same plan (the former Python plan is ``benchmarks/compare_trees.py``'s
or an older tree's business now).

Run: ``.venv/bin/python benchmarks/bench_planner.py [--tracks 20] [--cycles 400]``
"""

from __future__ import annotations

import argparse
import math
import time
from types import SimpleNamespace

import numpy as np
from threadpoolctl import threadpool_limits

from agents import ClusterBrakePlanner, PathFollower, Route
from agents.track_planner import TrackPlanner
from saferad import ClusterSummaries

T = 0.0735
#: CPU time of this thread (s): on a shared machine, preemption does not count
CLOCK = time.thread_time


class NumpyRoute(Route):
    """The route with the numpy ``project`` / ``point_at`` it had before (the baseline)."""

    __slots__ = ()

    def project(self, x: float, y: float) -> float:
        a, d, seg = self.points[:-1], self._d, self._seg_len
        t = ((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / seg ** 2
        tc = np.clip(t, 0.0, 1.0)
        d2 = (x - a[:, 0] - tc * d[:, 0]) ** 2 + (y - a[:, 1] - tc * d[:, 1]) ** 2
        j = int(np.argmin(d2))
        if j == 0 and t[0] < 0:
            return float(t[0] * seg[0])
        if j == len(a) - 1 and t[j] > 1:
            return float(self.cum[j] + t[j] * seg[j])
        return float(self.cum[j] + tc[j] * seg[j])

    def point_at(self, s: float) -> tuple[float, float]:
        j = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self._d) - 1))
        p = self.points[j] + (s - self.cum[j]) / self._seg_len[j] * self._d[j]
        return float(p[0]), float(p[1])


def scene(n_tracks: int, n_static: int, cycles: int, seed: int = 0):
    """Per cycle: the ego (world) and the clusters (vehicle frame), static points (VF)."""
    rng = np.random.default_rng(seed)
    v = 20 / 3.6
    px = rng.uniform(5.0, 5.0 + v * T * cycles + 20.0, n_tracks)
    py = rng.uniform(-6.0, 6.0, n_tracks)
    heading = rng.uniform(-math.pi, math.pi, n_tracks)
    speed = rng.uniform(0.8, 1.6, n_tracks)
    cars_x = np.arange(0.0, v * T * cycles + 40.0, 2.5)
    out = []
    for k in range(cycles):
        t = k * T
        ego = SimpleNamespace(x=v * t, y=0.0, yaw=0.0, v=v)
        wx = px + speed * np.cos(heading) * t + rng.normal(0, 0.1, n_tracks)
        wy = py + speed * np.sin(heading) * t + rng.normal(0, 0.1, n_tracks)
        cx, cy = wx - ego.x, wy - ego.y
        h = rng.uniform(0.1, 0.35, n_tracks)
        # each walker's Doppler: its velocity along the line of sight from the front radars'
        # centre (3.8, 0), with 0.2 m/s of micro-Doppler noise
        dx, dy = cx - 3.8, cy
        vr = (speed * np.cos(heading) * dx + speed * np.sin(heading) * dy) / np.hypot(dx, dy)
        clusters = ClusterSummaries(cx, cy, cx - h, cx + h, cy - h, cy + h,
                                    np.full(n_tracks, 4), np.zeros(n_tracks),
                                    vr + rng.normal(0, 0.2, n_tracks))
        sx = rng.choice(cars_x, n_static) + rng.uniform(-1.0, 1.0, n_static) - ego.x
        sy = np.where(rng.random(n_static) < 0.5, -4.5, 4.5) + rng.normal(0, 0.1, n_static)
        keep = np.abs(sx) <= 20.0
        out.append((ego, clusters, (sx[keep], sy[keep])))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tracks", type=int, default=20)
    ap.add_argument("--static", type=int, default=60)
    ap.add_argument("--cycles", type=int, default=400)
    ap.add_argument("--warmup", type=int, default=20)
    args = ap.parse_args()
    cycles = scene(args.tracks, args.static, args.cycles + args.warmup)
    route = Route([[-10.0, 0.0], [500.0, 0.0]])
    track = TrackPlanner(PathFollower(route, 20 / 3.6))
    brake = ClusterBrakePlanner(PathFollower(route, 20 / 3.6))
    numpy_follower = PathFollower(NumpyRoute([[-10.0, 0.0], [500.0, 0.0]]), 20 / 3.6)
    times = {"track act": [], "brake act": [], "plan": [], "plan, numpy route": []}
    n_conf = []
    with threadpool_limits(1):
        for k, (ego, clusters, static) in enumerate(cycles):
            t0 = CLOCK()
            plan = track.follower.plan(ego)
            t1 = CLOCK()
            track.state.published_nominal = True
            track.act(ego, clusters, plan, T, static_points=static)
            t2 = CLOCK()
            brake.act(ego, clusters, plan, T)
            t3 = CLOCK()
            base = numpy_follower.plan(ego)
            t4 = CLOCK()
            if not np.array_equal(base.states, plan.states):
                raise AssertionError("the numpy route gives a different plan")
            # both keep driving: time the nominal (non-braking) cycle every time
            track.state.decision.braking = False
            track.state.decision.stage = 0
            brake.state.braking = False
            if k >= args.warmup:
                times["plan"].append(t1 - t0)
                times["track act"].append(t2 - t1)
                times["brake act"].append(t3 - t2)
                times["plan, numpy route"].append(t4 - t3)
                n_conf.append(int(track.state.tracks.confirmed.sum()))
    print(f"{args.cycles} cycles, {args.tracks} walkers ({np.median(n_conf):.0f} confirmed "
          f"tracks median), {args.static} static points per cycle")
    print(f"{'part':<18}{'median us':>11}{'p90 us':>9}")
    for name, ts in times.items():
        ts = np.asarray(ts) * 1e6
        print(f"{name:<18}{np.median(ts):>11.1f}{np.percentile(ts, 90):>9.1f}")
    ratio = np.median(times["track act"]) / np.median(times["brake act"])
    print(f"track / brake act(): {ratio:.2f}x  (target: track <= 150 us at 20 tracks)")
    speedup = np.median(times["plan, numpy route"]) / np.median(times["plan"])
    print(f"plan, numpy / scalar route: {speedup:.2f}x (identical plans)")


if __name__ == "__main__":
    main()
