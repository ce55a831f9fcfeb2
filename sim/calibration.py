"""Radar calibration against RadarScenes:
``python -m sim.calibration [--reduced] [--seed K | --seeds K ...] [--worlds N] [--radar
FIELD=VALUE ...] [--headings road [--parallel P]] [--ego-speed V] [--lots N] [--markdown]``
(``--markdown``: the rows as the README's tables).

Prints every row of the target table of ``research/radar-calibration.md`` (detections per
object per scan and RCS per detection by class and radial distance; whole-scene detections
per scan with the ego standing and moving; the noise false-alarm share; pedestrian Doppler
spread) with the simulated figure, the target and PASS/FAIL against the band: ±25 % for
counts, ±2.5 dB for RCS means, the stated range otherwise.

Protocol (RadarScenes' definition): one object alone in an empty lot (no walls, kerbs or
parked cars), the ego standing; the object moves at its class's speed (pedestrians and
groups walk 1.0-1.6 m/s, cyclists ride 3-5 m/s, cars drive 3-8 m/s, large vehicles 3-6 m/s)
with a random heading, its centre at a random azimuth in ±45 deg of a front sensor's
boresight. Scans of a step at whose end the object's footprint overlaps the ego's are not
measured (a random heading can drive a bus or a car through the ego; 56 % of the large
vehicle's and 37 % of the car's 1 m scans did, until 2026-12-24, at 6.4 / 4.8 detections
per scan). Per scan of any sensor in which the object has at least one detection: the
number of its detections, the mean range of them (the radial distance that bins the scan:
within ±10 % of 1, 3, 5, 10, 20, 40 m, at least ±0.5 m) and the RCS of each. Whole scene:
the default lively lot (:func:`sim.lively_lot`, 20 parked cars; lot seeds 0-9, 40 steps
each; ``--lots N`` lot seeds 0 to N - 1), ego standing or driving the aisle at about 2 m/s.
False-alarm share: the Poisson mean ``n_cells * pfa`` of noise detections per scan over the
measured detections per scan (moving ego).

Sampling: a full run draws 360 object worlds per class (60 per range bin, 60-1500 scans
per row; with 120, the runs before 2026-12-24, a bin near the sensor gets scans from about
six worlds: the group's 1 m row then has a standard deviation of 0.6 over world draws and
falls below its band in 46 % of them, docs/experiments/radar12_world_noise.py); ``--seed
K`` draws them from the generators ``K + class index`` instead of the class index (the
README's alternative worlds are ``--seed 100``; ``--seeds 0 100 200 300 400`` runs the five
object seeds the README sums and prints a column a seed, the rows passed per seed and the
rows failing on every seed) and ``--worlds N`` draws ``N`` per class,
so a row's PASS or FAIL can be told from its sampling noise. ``--radar
FIELD=VALUE`` (repeatable) runs with that :class:`~sim.radar.RadarParams` field changed,
e.g. an experiment's switch (docs/experiments/README.md).

Headings (measurement option, radar13): ``--headings road [--parallel P]`` draws the car's
and the large vehicle's heading from road traffic (:class:`RoadHeadings`) instead of
uniformly; the other classes, the positions, speeds and world seeds stay the ones of the
default ``--headings random`` (the same draws, the heading mapped from the same uniform).

Ego speed (measurement option): ``--ego-speed V`` drives the moving scene's ego at ``V`` m/s
(at most :data:`MAX_EGO_SPEED`) instead of the lively lot's 2 m/s, the same lots and steps:
RadarScenes' moving scans come from street driving (> 100 km in > 4 h of recording, about
25 km/h or 7 m/s on average, stops included; radar-scenes.com statistics), and a faster ego
spreads the static world over more Doppler bins.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields, replace

import numpy as np

from sim.actors import CAR, CYCLIST, GROUP, LARGE_VEHICLE, PEDESTRIAN, VRU, SpeedProfile
from sim.radar import RadarParams
from sim.scenario import LotLayout, Scenario, lively_lot
from sim.world import World

BINS = (1.0, 3.0, 5.0, 10.0, 20.0, 40.0)
#: Detections per object per scan, RadarScenes (radar-calibration notes section 1).
COUNT_TARGET = {
    "pedestrian": (2.2, 2.7, 2.6, 2.2, 1.9, 1.6),
    "pedestrian group": (5.4, 6.3, 6.3, 5.0, 4.2, 3.0),
    "two-wheeler": (7.0, 4.8, 4.0, 3.3, 2.7, 2.0),
    "car": (12.7, 10.5, 9.7, 6.5, 4.3, 2.8),
    "large vehicle": (16.0, 17.0, 18.0, 15.5, 12.0, 7.9),
}
#: RCS per detection, mean dBsm (section 2).
RCS_TARGET = {
    "pedestrian": (-16.0, -12.0, -10.0, -4.5, -3.5, -1.5),
    "car": (-7.5, -1.0, -0.5, 3.5, 7.0, 12.0),
}
CLASSES = {"pedestrian": (PEDESTRIAN, 1.0, 1.6), "pedestrian group": (GROUP, 1.0, 1.4),
           "two-wheeler": (CYCLIST, 3.0, 5.0), "car": (CAR, 3.0, 8.0),
           "large vehicle": (LARGE_VEHICLE, 3.0, 6.0)}
SCENE_TARGET = {"standing": 95.0, "moving": 205.0}
#: Lively lots (seeds 0 .. SCENE_LOTS - 1, 40 steps each) of a full run's scene rows: one lot's
#: standing scene ranges 64.5-76.6 detections per scan over seeds 0-9 (2026-12-24), so the
#: three lots of the runs before that day put the mean 1.2 above the ten lots' (72.1 / 70.9).
SCENE_LOTS = 10
#: Highest ``--ego-speed`` (m/s): a full run's 40 steps of 0.1 s then drive 32 m of the
#: lively lot's 40 m aisle from its start (x = -18 m), short of its end.
MAX_EGO_SPEED = 8.0
FA_BAND = (0.015, 0.035)
#: Pedestrian limb Doppler half-spread about the torso (m/s), section 4: crossing in front
#: of the sensor ±0.25-0.7; walking radially ±1-3 (the legs' and feet's full swing).
SPREAD_TARGET = {"crossing": (0.25, 0.7), "radial": (1.0, 3.0)}
_SENSOR = (3.86, 0.70, 0.436185662)  # front-left mounting (car frame)


#: Classes whose heading ``--headings road`` draws from road traffic.
ROAD_CLASSES = ("car", "large vehicle")


@dataclass(frozen=True)
class RoadHeadings:
    """Road-traffic headings for vehicles (radar13's measurement option, not the default):
    with probability ``parallel`` along the ego's heading or against it (0 or 180 deg), else
    crossing it (+90 or -90 deg), each ± ``spread_deg`` uniformly, both directions equally
    likely. The calibration's ego stands at yaw 0 (``_bare``), so "along the ego" is world
    heading 0, not the front-left sensor's boresight (25 deg, ``_SENSOR``)."""

    parallel: float = 0.8
    spread_deg: float = 10.0

    def __post_init__(self) -> None:
        for name in ("parallel", "spread_deg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f"RoadHeadings.{name} must be a number, got {v!r}")
        if not 0.0 <= self.parallel <= 1.0:
            raise ValueError(f"RoadHeadings.parallel must be in [0, 1], got {self.parallel!r}")
        if not 0.0 <= self.spread_deg < 45.0:
            raise ValueError(f"RoadHeadings.spread_deg must be in [0, 45), got "
                             f"{self.spread_deg!r}")

    def heading(self, q: float) -> float:
        """The heading (rad) for a uniform ``q`` in [0, 1): [0, parallel) parallel, the rest
        crossing; each part's first half one direction, its second half the other, and
        within a half the offset runs linearly from -spread to +spread."""
        p = self.parallel
        if q < p:
            t, bases = q / p, (0.0, math.pi)
        else:
            t, bases = (q - p) / (1.0 - p), (0.5 * math.pi, -0.5 * math.pi)
        base, s = (bases[0], 2.0 * t) if t < 0.5 else (bases[1], 2.0 * t - 1.0)
        return base + (2.0 * s - 1.0) * math.radians(self.spread_deg)


@dataclass(frozen=True)
class Row:
    """One calibration row: ``kind`` count / rcs / range; ``lo, hi`` the band."""

    name: str
    simulated: float
    target: float | tuple[float, float]
    lo: float
    hi: float
    n: int

    @property
    def passed(self) -> bool:
        return bool(self.lo <= self.simulated <= self.hi)


def _placed(kind, speed, dist, rng, road: RoadHeadings | None = None) -> VRU:
    az = _SENSOR[2] + math.radians(rng.uniform(-45.0, 45.0))
    x = _SENSOR[0] + dist * math.cos(az)
    y = _SENSOR[1] + dist * math.sin(az)
    h = rng.uniform(-math.pi, math.pi)
    if road is not None:
        h = road.heading(min((h + math.pi) / (2.0 * math.pi), math.nextafter(1.0, 0.0)))
    run = speed * 5.0
    wp = ((x - 0.5 * run * math.cos(h), y - 0.5 * run * math.sin(h)),
          (x + 0.5 * run * math.cos(h), y + 0.5 * run * math.sin(h)))
    return VRU(kind, wp, SpeedProfile((0.0,), (speed,)))


def _bare(vrus, seed, radar=None) -> World:
    sc = Scenario(layout=LotLayout(walls=False, furniture=False), ego_start=(0.0, 0.0, 0.0, 0.0),
                  vrus=tuple(vrus), parked_spots=(), radar=radar)
    return World(sc, seed=seed)


def object_scans(name: str, worlds: int, steps: int, seed: int = 0, radar=None,
                 road: RoadHeadings | None = None):
    """Yield ``(world index, scan, mask of the object's detections)`` for every scan of any
    sensor in which the object has at least one detection: ``worlds`` object worlds of the
    class, the k-th placed for range bin ``BINS[k % 6]``, drawn from generator ``seed``,
    ``steps`` steps of two world steps each; ``road`` draws a vehicle's heading
    (:data:`ROAD_CLASSES`) from road traffic instead of uniformly."""
    kind, v0, v1 = CLASSES[name]
    road = road if name in ROAD_CLASSES else None
    rng = np.random.default_rng(seed)
    for k in range(worlds):
        b = BINS[k % len(BINS)]
        dist = b * rng.uniform(0.9, 1.1) + (0.9 * kind.width if b < 4 else 0.5 * kind.width)
        vru = _placed(kind, rng.uniform(v0, v1), dist, rng, road)
        w = _bare([vru], seed=int(rng.integers(1 << 31)), radar=radar)
        for _ in range(steps):
            w.step(0.0, 0.0)
            scans = w.step(0.0, 0.0).scans
            if w.min_distance() <= 0.0:  # the object drives through the ego: not a scene
                continue
            for s in scans:
                m = s.actor == 0
                if m.any():
                    yield k, s, m


def object_samples(name: str, worlds: int, steps: int, seed: int = 0, radar=None,
                   road: RoadHeadings | None = None):
    """(mean range, detections, rcs list) per scan with >= 1 detection of the object
    (:func:`object_scans`)."""
    return [(float(s.range_sc[m].mean()), int(m.sum()), s.rcs[m])
            for _, s, m in object_scans(name, worlds, steps, seed, radar, road)]


def _in_bin(r: float, b: float) -> bool:
    return abs(r - b) <= max(0.1 * b, 0.5)


def count_row(name: str, b: float) -> str:
    """The name of class ``name``'s detections-per-scan row at range bin ``b`` m."""
    return f"{name} detections/scan at {b:g} m"


def rcs_row(name: str, b: float) -> str:
    """The name of class ``name``'s RCS-mean row at range bin ``b`` m."""
    return f"{name} RCS mean at {b:g} m (dBsm)"


def object_rows(worlds: int, steps: int, radar=None, seed: int = 0,
                road: RoadHeadings | None = None) -> list[Row]:
    rows = []
    for ci, name in enumerate(COUNT_TARGET):
        samples = object_samples(name, worlds, steps, seed=seed + ci, radar=radar, road=road)
        for b, target in zip(BINS, COUNT_TARGET[name], strict=True):
            sel = [s for s in samples if _in_bin(s[0], b)]
            n = float(np.mean([s[1] for s in sel])) if sel else float("nan")
            rows.append(Row(count_row(name, b), n, target, 0.75 * target, 1.25 * target,
                            len(sel)))
            if name in RCS_TARGET:
                t = RCS_TARGET[name][BINS.index(b)]
                vals = np.concatenate([s[2] for s in sel]) if sel else np.empty(0)
                m = float(vals.mean()) if vals.size else float("nan")
                rows.append(Row(rcs_row(name, b), m, t, t - 2.5, t + 2.5, int(vals.size)))
    return rows


def _check_ego_speed(ego_speed) -> None:
    if ego_speed is None:
        return
    if isinstance(ego_speed, bool) or not isinstance(ego_speed, (int, float)):
        raise TypeError(f"ego_speed must be a number or None, got {ego_speed!r}")
    if not 0.0 < ego_speed <= MAX_EGO_SPEED:
        raise ValueError(f"ego_speed must be in (0, {MAX_EGO_SPEED:g}] m/s, got {ego_speed!r}")


def scene_world(seed: int, mode: str, radar: RadarParams | None = None,
                ego_speed: float | None = None, n_parked: int = 20) -> World:
    """The whole-scene protocol's world: the default lively lot of ``seed`` (``n_parked``
    parked cars and vans, the protocol's 20), the ego driving its aisle (``mode`` "moving")
    or standing 15 m further in ("standing"); ``radar`` replaces the scenario's radar
    parameters; ``ego_speed`` (m/s, moving only) replaces the lot's aisle speed (None: the
    lot's 2 m/s)."""
    _check_ego_speed(ego_speed)
    sc = lively_lot(np.random.default_rng(seed), n_parked=n_parked)
    if radar is not None:
        sc = replace(sc, radar=radar)
    x, y, yaw, _ = sc.ego_start
    if mode == "standing":
        sc = replace(sc, ego_start=(x + 15.0, y, yaw, 0.0))
    elif ego_speed is not None:
        sc = replace(sc, ego_start=(x, y, yaw, float(ego_speed)))
    return World(sc, seed=seed)


def scene_rows(seeds: int, steps: int, radar=None, ego_speed: float | None = None) -> list[Row]:
    rows, per_scan = [], {}
    for mode in ("standing", "moving"):
        counts = []
        for seed in range(seeds):
            w = scene_world(seed, mode, radar, ego_speed)
            for _ in range(steps):
                counts += [len(s) for s in w.step(0.0, 0.0).scans]
        per_scan[mode] = float(np.mean(counts))
        t = SCENE_TARGET[mode]
        rows.append(Row(f"scene detections/scan, ego {mode}", per_scan[mode], t, 0.75 * t,
                        1.25 * t, len(counts)))
    rp = radar or RadarParams()
    share = rp.n_cells * rp.pfa / per_scan["moving"]
    rows.append(Row("noise false-alarm share of a scan", share, FA_BAND, *FA_BAND, 1))
    return rows


def doppler_rows(worlds: int, radar=None) -> list[Row]:
    """Half-spread (m/s) of a walking pedestrian's detections' radial velocity about the
    torso's, crossing in front of the sensor at 8 m and walking radially at 8 m."""
    rows = []
    rng = np.random.default_rng(7)
    for mode, (lo, hi) in SPREAD_TARGET.items():
        spreads = []
        for _ in range(worlds):
            az = _SENSOR[2] + math.radians(rng.uniform(-20, 20))
            x, y = _SENSOR[0] + 8.0 * math.cos(az), _SENSOR[1] + 8.0 * math.sin(az)
            h = az + (math.pi / 2 if mode == "crossing" else math.pi)
            v = 1.4
            vru = VRU(PEDESTRIAN, ((x - 3 * math.cos(h), y - 3 * math.sin(h)),
                                   (x + 3 * math.cos(h), y + 3 * math.sin(h))),
                      SpeedProfile((0.0,), (v,)))
            w = _bare([vru], int(rng.integers(1 << 31)), radar)
            dev = []
            for _ in range(20):
                for s in w.step(0.0, 0.0).scans:
                    m = s.actor == 0
                    if not m.any():
                        continue
                    st = w.vru_states(s.time_s)
                    ex, ey = s.x_seq[m] - st.x[0], s.y_seq[m] - st.y[0]
                    ux, uy = s.x_seq[m] - (s.ego_pose[0]), s.y_seq[m] - s.ego_pose[1]
                    nrm = np.hypot(ux, uy)
                    torso = (st.vx[0] * ux + st.vy[0] * uy) / nrm
                    dev += (s.vr_compensated[m] - torso).tolist()
                    del ex, ey
            if dev:
                spreads.append(0.5 * (np.percentile(dev, 95) - np.percentile(dev, 5)))
        val = float(np.median(spreads)) if spreads else float("nan")
        rows.append(Row(f"pedestrian Doppler half-spread, {mode} (m/s)", val, (lo, hi), lo, hi,
                        len(spreads)))
    return rows


def calibration_rows(reduced: bool = False, radar: RadarParams | None = None, seed: int = 0,
                     worlds: int | None = None, road: RoadHeadings | None = None,
                     shared: list[Row] | None = None,
                     ego_speed: float | None = None, lots: int | None = None) -> list[Row]:
    """Every calibration row; ``reduced`` runs fewer worlds (for the test); object worlds
    from the generators ``seed + class index``, ``worlds`` per class (None: 60 reduced, 360
    full); ``road`` the vehicles' road-traffic headings (None: uniform, the protocol);
    ``shared``: the scene and Doppler rows of an earlier call with the same radar, reused
    (they do not depend on the object seed); ``ego_speed`` the moving scene's ego speed in
    m/s (None: the lively lot's 2 m/s, the protocol); ``lots`` the scene rows' lively lots,
    seeds 0 .. lots - 1 (None: :data:`SCENE_LOTS`, reduced 1)."""
    if road is not None and not isinstance(road, RoadHeadings):
        raise TypeError(f"road must be a RoadHeadings or None, got {road!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, got {seed!r}")
    if worlds is not None and (isinstance(worlds, bool) or not isinstance(worlds, int)
                               or worlds < 1):
        raise ValueError(f"worlds must be an int >= 1, got {worlds!r}")
    w, st = (60, 4) if reduced else (360, 6)
    w = w if worlds is None else worlds
    if shared is None:
        shared = _shared_rows(reduced, radar, ego_speed, lots)
    return object_rows(w, st, radar, seed, road) + list(shared)


def _shared_rows(reduced: bool, radar: RadarParams | None,
                 ego_speed: float | None = None, lots: int | None = None) -> list[Row]:
    """The rows that do not depend on the object seed: scene and Doppler."""
    _check_ego_speed(ego_speed)
    if lots is not None and (isinstance(lots, bool) or not isinstance(lots, int) or lots < 1):
        raise ValueError(f"lots must be an int >= 1, got {lots!r}")
    n = (1 if reduced else SCENE_LOTS) if lots is None else lots
    return (scene_rows(n, 15 if reduced else 40, radar, ego_speed)
            + doppler_rows(3 if reduced else 8, radar))


def seeds_rows(seeds: list[int], reduced: bool = False, radar: RadarParams | None = None,
               worlds: int | None = None,
               road: RoadHeadings | None = None,
               ego_speed: float | None = None, lots: int | None = None) -> list[list[Row]]:
    """:func:`calibration_rows` for each object seed of ``seeds`` (one list of rows a seed,
    in the rows' order): the object rows drawn per seed, the scene and Doppler rows (which
    do not depend on it) measured once and shared, so each list is what ``--seed`` prints."""
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct and at least one, got {seeds!r}")
    for k in seeds:
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ValueError(f"seeds must be ints >= 0, got {k!r}")
    shared = _shared_rows(reduced, radar, ego_speed, lots)
    return [calibration_rows(reduced, radar, k, worlds, road, shared=shared) for k in seeds]


def radar_params(settings: list[str]) -> RadarParams | None:
    """:class:`RadarParams` with the ``FIELD=VALUE`` settings (bool fields ``True`` /
    ``False``, int and float fields as numbers); None for no settings (the default radar).
    ValueError for an unknown field or a value that does not parse."""
    if not settings:
        return None
    types = {f.name: str(f.type) for f in fields(RadarParams) if not f.name.startswith("_")}
    kw: dict[str, bool | int | float] = {}
    for item in settings:
        name, sep, value = item.partition("=")
        if not sep or name not in types or name == "mountings":
            raise ValueError(f"--radar wants FIELD=VALUE with a RadarParams number or switch, "
                             f"got {item!r}")
        try:
            if types[name] == "bool":
                if value not in ("True", "False"):
                    raise ValueError
                kw[name] = value == "True"
            else:
                kw[name] = int(value) if types[name] == "int" else float(value)
        except ValueError:
            raise ValueError(f"--radar {name} wants a {types[name]}, got {value!r}") from None
    return RadarParams(**kw)


def _fmt(v) -> str:
    if isinstance(v, tuple):
        return f"{v[0]:g}-{v[1]:g}"
    return f"{v:.3g}" if abs(v) < 1 else f"{v:.1f}"


def _md_num(v: float, signed: bool) -> str:
    """One decimal, a typographic minus; ``signed``: a plus sign too (RCS in dBsm)."""
    if not math.isfinite(v):
        return "–"
    t = f"{v:+.1f}" if signed else f"{v:.1f}"
    return t.replace("-", "\u2212")


def markdown(rows: list[Row]) -> str:
    """The rows as the README's two Markdown tables: class and quantity by range bin (cells
    ``simulated / RadarScenes``, ``✗`` after a figure outside its band), then every other
    row (scene, false alarms, Doppler) with its band. ValueError if an object row is
    missing."""
    by_name = {r.name: r for r in rows}
    lines = ["| class, quantity \\ r (m) | " + " | ".join(f"{b:g}" for b in BINS) + " |",
             "|---" * (len(BINS) + 1) + "|"]
    used = set()
    for name in COUNT_TARGET:
        for label, row_of, signed in (("detections per scan", count_row, False),
                                      ("RCS mean per detection (dBsm)", rcs_row, True)):
            if row_of is rcs_row and name not in RCS_TARGET:
                continue
            cells = []
            for b in BINS:
                r = by_name.get(row_of(name, b))
                if r is None:
                    raise ValueError(f"markdown: no row {row_of(name, b)!r}")
                used.add(r.name)
                mark = "" if r.passed else " ✗"
                cells.append(f"{_md_num(r.simulated, signed)}{mark} / "
                             f"{_md_num(float(r.target), signed)}")
            lines.append(f"| {name}, {label} | " + " | ".join(cells) + " |")
    lines += ["", "| row | simulated | RadarScenes | band |", "|---|---|---|---|"]
    for r in rows:
        if r.name in used:
            continue
        mark = "" if r.passed else " ✗"
        lines.append(f"| {r.name} | {_fmt(r.simulated)}{mark} | {_fmt(r.target)} | "
                     f"[{_fmt(r.lo)}, {_fmt(r.hi)}] |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m sim.calibration",
                                 description="Radar calibration against RadarScenes.")
    ap.add_argument("--reduced", action="store_true", help="fewer worlds (the test's run)")
    ap.add_argument("--seed", type=int, default=None,
                    help="object worlds from generators seed + class index (default 0)")
    ap.add_argument("--seeds", type=int, nargs="+", default=None, metavar="K",
                    help="run every seed K and print one column a seed, the rows passed per "
                         "seed and the rows that fail on every seed (e.g. 0 100 200 300 400)")
    ap.add_argument("--worlds", type=int, default=None,
                    help="object worlds per class (default 360, reduced 60)")
    ap.add_argument("--radar", action="append", default=[], metavar="FIELD=VALUE",
                    help="a RadarParams field for this run (repeatable), e.g. "
                         "peak_merge=True")
    ap.add_argument("--headings", choices=("random", "road"), default="random",
                    help="vehicle headings: random (the protocol) or road traffic")
    ap.add_argument("--parallel", type=float, default=None, metavar="P",
                    help="with --headings road: share parallel to the ego (default 0.8)")
    ap.add_argument("--ego-speed", type=float, default=None, metavar="V",
                    help="the moving scene's ego speed in m/s (default: the lively lot's 2; "
                         "RadarScenes drove > 100 km in > 4 h, about 7)")
    ap.add_argument("--lots", type=int, default=None, metavar="N",
                    help=f"the scene rows over lively lots 0 .. N-1 (default {SCENE_LOTS}, "
                         "reduced 1)")
    ap.add_argument("--markdown", action="store_true",
                    help="print the rows as the README's Markdown tables instead")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    if args.markdown and args.seeds is not None:
        ap.error("--markdown prints one run's rows; it excludes --seeds")
    if args.parallel is not None and args.headings != "road":
        ap.error("--parallel needs --headings road")
    if args.seeds is not None and args.seed is not None:
        ap.error("--seed and --seeds exclude each other")
    try:
        road = None
        if args.headings == "road":
            road = RoadHeadings() if args.parallel is None else RoadHeadings(args.parallel)
        if args.seeds is not None:
            table = seeds_rows(args.seeds, reduced=args.reduced, worlds=args.worlds,
                               radar=radar_params(args.radar), road=road,
                               ego_speed=args.ego_speed, lots=args.lots)
        else:
            seed = 0 if args.seed is None else args.seed
            rows = calibration_rows(reduced=args.reduced, seed=seed, worlds=args.worlds,
                                    radar=radar_params(args.radar), road=road,
                                    ego_speed=args.ego_speed, lots=args.lots)
    except (ValueError, TypeError) as e:
        ap.error(str(e))
    if args.seeds is not None:
        return _print_seeds(args.seeds, table)
    n_pass = sum(r.passed for r in rows)
    if args.markdown:
        print(markdown(rows), end="")
        print(f"\n{n_pass} of {len(rows)} rows PASS")
        return 0 if n_pass == len(rows) else 1
    print(f"{'row':52s} {'simulated':>10s} {'target':>10s} {'band':>14s} {'n':>6s}  result")
    for r in rows:
        band = f"[{_fmt(r.lo)}, {_fmt(r.hi)}]"
        print(f"{r.name:52s} {_fmt(r.simulated):>10s} {_fmt(r.target):>10s} {band:>14s} "
              f"{r.n:6d}  {'PASS' if r.passed else 'FAIL'}")
    print(f"{n_pass} of {len(rows)} rows PASS")
    return 0 if n_pass == len(rows) else 1


def _print_seeds(seeds: list[int], table: list[list[Row]]) -> int:
    """One line a row: target, band, the figure per seed (``*`` outside the band) and on how
    many seeds it passes; then the rows passed per seed and the rows that fail on every
    seed. Exit code 0 only if every row passes on every seed."""
    cols = "".join(f"{'seed ' + str(k):>11s}" for k in seeds)
    print(f"{'row':52s} {'target':>10s} {'band':>14s}{cols}  passes")
    for i, r in enumerate(table[0]):
        band = f"[{_fmt(r.lo)}, {_fmt(r.hi)}]"
        cells = "".join(f"{_fmt(t[i].simulated) + ('' if t[i].passed else '*'):>11s}"
                        for t in table)
        print(f"{r.name:52s} {_fmt(r.target):>10s} {band:>14s}{cells}  "
              f"{sum(t[i].passed for t in table)}/{len(seeds)}")
    per = [sum(r.passed for r in t) for t in table]
    print(f"rows passed per seed: {' '.join(map(str, per))} = {sum(per)} of "
          f"{len(seeds) * len(table[0])} (* outside the band)")
    never = [r.name for i, r in enumerate(table[0]) if not any(t[i].passed for t in table)]
    print(f"failing on every seed ({len(never)}): {'; '.join(never) if never else 'none'}")
    return 0 if sum(per) == len(seeds) * len(table[0]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
