"""The catalogue of critical parking scenarios, derived from the Euro NCAP VRU tests.

Each entry is a parameterised definition: parameters with defaults and ranges, and a
builder that turns a parameter set into an :class:`EpisodeSetup` (a ``sim.Scenario``, the
ego's route and target speed, the episode duration). Crossing scenarios are timed as the
protocols arrange them: without braking, the ego's front (rear, when reversing) edge and the
VRU reach the impact point at the same time ``t_impact``. The impact point lies across the
ego's edge at ``overlap`` (share of the width from the nearside, right-hand edge).

World frame (the simulator's): x along the driving aisle, y to its left, origin at the
aisle centre, m. The ego drives the right half of a 60 m aisle (lane centre y = -1.75) in +x.
Speeds in parameters are km/h, as in the protocols; everything else is SI.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents import Route
from saferad.units import KMH_PER_MPS
from scenarios.seeds import SCENARIO_STREAM
from sim import (
    CHILD,
    CYCLIST,
    GROUP,
    PARKED_CAR,
    PEDESTRIAN,
    RADARSCENES_MOUNTINGS,
    REAR_MOUNTINGS,
    VRU,
    EgoSpec,
    LotLayout,
    RadarParams,
    Scenario,
    SpeedProfile,
    StaticObject,
    TargetClass,
)

KMH = 1 / KMH_PER_MPS
LAYOUT = LotLayout(aisle_length=60.0, rows_per_side=1, walls=False)
LANE_Y = -LAYOUT.aisle_width / 4  # the ego's lane centre, m
EGO = EgoSpec()
X_IMPACT = 0.0  # world x of the front bumper at impact, forward scenarios, m
LEAD_TIME = 1.0  # s the VRU is already moving when the ego starts (minimum)


@dataclass(frozen=True)
class Param:
    """One scenario parameter: default, inclusive range, unit and meaning."""

    default: float
    lo: float
    hi: float
    unit: str
    help: str


@dataclass(frozen=True)
class EpisodeSetup:
    """A built scenario: the world, the ego's route and target speed (m/s), the duration (s)
    and the nominal impact time (s; None when no VRU is meant to conflict)."""

    name: str
    params: dict[str, float]
    world: Scenario
    route: Route
    target_speed: float
    duration: float
    t_impact: float | None


@dataclass(frozen=True)
class ScenarioDef:
    name: str
    summary: str
    params: dict[str, Param]
    build: Callable[[dict[str, float], np.random.Generator], EpisodeSetup] = field(repr=False)

    def defaults(self) -> dict[str, float]:
        return {k: p.default for k, p in self.params.items()}


CATALOGUE: dict[str, ScenarioDef] = {}


def get_scenario(name: str) -> ScenarioDef:
    """The catalogue entry ``name``, or a ValueError listing the valid names."""
    if name not in CATALOGUE:
        raise ValueError(f"unknown scenario {name!r}; valid: {', '.join(CATALOGUE)}")
    return CATALOGUE[name]


def resolve_params(name: str, params: dict[str, Any] | None = None) -> dict[str, float]:
    """Defaults overlaid with ``params``, checked against names and ranges."""
    sdef = get_scenario(name)
    params = dict(params or {})
    unknown = sorted(set(params) - set(sdef.params))
    if unknown:
        raise ValueError(f"scenario {name!r} has no parameter(s) {unknown}; valid: "
                         f"{', '.join(sdef.params)}")
    out = sdef.defaults()
    for key, value in params.items():
        p = sdef.params[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ValueError(f"scenario {name!r} parameter {key} must be a finite number, "
                             f"got {value!r}")
        if not p.lo <= value <= p.hi:
            raise ValueError(f"scenario {name!r} parameter {key}={value} is outside "
                             f"[{p.lo}, {p.hi}] {p.unit}")
        out[key] = float(value)
    return out


def build_scenario(name: str, params: dict[str, Any] | None = None, seed: int = 0
                   ) -> EpisodeSetup:
    """Build scenario ``name`` with ``params`` (defaults for the rest); ``seed`` draws the
    parked cars that the scenario leaves to chance."""
    resolved = resolve_params(name, params)
    rng = np.random.default_rng([seed, SCENARIO_STREAM])
    return CATALOGUE[name].build(resolved, rng)


def _register(name: str, summary: str, **params: Param):
    def deco(fn):
        CATALOGUE[name] = ScenarioDef(name, summary, params, fn)
        return fn
    return deco


# -- building blocks ----------------------------------------------------------------------
P_EGO = Param(20.0, 10.0, 30.0, "km/h", "ego speed")
P_OCC = Param(0.5, 0.0, 1.0, "", "share of the other bays occupied by parked cars")
P_OVERLAP = Param(0.5, 0.1, 0.9, "", "impact position across the ego's edge, from the right")


def distance_covered(t: float, speed: float, accel: float) -> float:
    """Distance (m) covered in ``t`` s from standstill, accelerating at ``accel`` up to
    ``speed`` (the inverse of :func:`time_to_cover`)."""
    if t <= speed / accel:
        return 0.5 * accel * t * t
    return speed * t - speed * speed / (2 * accel)


def time_to_cover(s: float, speed: float, accel: float) -> float:
    """Time (s) to cover ``s`` m from standstill, accelerating at ``accel`` up to ``speed``."""
    ramp = speed * speed / (2 * accel)
    if s <= ramp:
        return math.sqrt(2 * s / accel)
    return speed / accel + (s - ramp) / speed


def _duration(route: Route, v: float) -> float:
    """Nominal time to drive ``route`` at ``v`` and stop at its end, plus 6 s of slack for
    waiting on VRUs, s."""
    return route.length / v + v / (2 * 1.5) + 6.0


def _bay(x: float) -> int:
    """Index along the row of the bay containing world x."""
    return int(np.clip((x + LAYOUT.aisle_length / 2) // LAYOUT.spot_width, 0,
                       LAYOUT.spots_per_row - 1))


def _parked(rng: np.random.Generator, occupancy: float, keep_free: set[int],
            must_park: set[int] = frozenset()) -> tuple[int, ...]:
    n = LAYOUT.spots_per_row * LAYOUT.rows_per_side * 2
    pool = np.array(sorted(set(range(n)) - keep_free - set(must_park)))
    chosen = pool[rng.random(pool.size) < occupancy] if pool.size else pool
    return tuple(sorted(set(chosen.tolist()) | set(must_park)))


DEST_DEPTH = 3.0  # m into a free bay across the aisle where a crossing VRU comes to rest


def _bays(side: int, x0: float, x1: float) -> set[int]:
    """First-row bays on ``side`` (-1 right, +1 left) overlapping world x in [x0, x1]."""
    w, half = LAYOUT.spot_width, LAYOUT.aisle_length / 2
    lo = max(0, int(math.floor((x0 + half) / w)))
    hi = min(LAYOUT.spots_per_row - 1, int(math.floor((x1 + half) / w)))
    return {LAYOUT.spot_index(side, 0, i) for i in range(lo, hi + 1)}


def _crossing_vru(kind: TargetClass, side: int, x_line: float, y_impact: float,
                  start_offset: float, speed: float, accel_dist: float, t_impact: float
                  ) -> tuple[VRU, float]:
    """A VRU crossing the aisle along x = ``x_line`` from ``side`` (-1 right, +1 left),
    starting ``start_offset`` m beyond the ego's near edge, reaching ``y_impact`` at
    ``t_impact`` and coming to rest ``DEST_DEPTH`` m into the bay across the aisle (keep it
    free); returns the VRU and its start time (may be negative: already walking at t = 0)."""
    edge = LANE_Y + side * EGO.width / 2
    y0 = edge + side * start_offset
    y1 = -side * (LAYOUT.aisle_width / 2 + DEST_DEPTH)
    accel = speed * speed / (2 * accel_dist)
    t_start = t_impact - time_to_cover(abs(y_impact - y0), speed, accel)
    return VRU.walking(kind, [(x_line, y0), (x_line, y1)], speed, accel=accel,
                       t_start=t_start), t_start


def _forward_setup(name, params, vru_list, t_impact, v_ego, rng, keep_free=(), must_park=(),
                   statics=()) -> EpisodeSetup:
    """The ego drives the lane in +x so that its front reaches X_IMPACT at ``t_impact``."""
    x0 = X_IMPACT - EGO.d_front - v_ego * t_impact
    x_end = X_IMPACT + v_ego * v_ego / (2 * 1.5) + 12.0  # past the impact before it slows
    world = Scenario(layout=LAYOUT, ego=EGO, ego_start=(x0, LANE_Y, 0.0, v_ego), goal_x=x_end,
                     parked_spots=_parked(rng, params["occupancy"], set(keep_free),
                                          set(must_park)),
                     vrus=tuple(vru_list), statics=tuple(statics))
    route = Route([[x0, LANE_Y], [x_end, LANE_Y]])
    return EpisodeSetup(name, params, world, route, v_ego, _duration(route, v_ego), t_impact)


def _obstruction(side: int, x_line: float, gap: float) -> tuple[list[StaticObject], set[int]]:
    """Two cars parked nose-in on ``side`` with ``gap`` m between them, centred on the VRU's
    line (Euro NCAP CPNCO: 1 m), and the bays they cover (kept free of other cars)."""
    y = side * (LAYOUT.aisle_width / 2 + LAYOUT.spot_depth / 2)
    off = gap / 2 + PARKED_CAR.width / 2
    cars = [StaticObject(PARKED_CAR, x_line + dx, y, side * math.pi / 2) for dx in (-off, off)]
    span = off + PARKED_CAR.width / 2 + 0.2
    return cars, _bays(side, x_line - span, x_line + span)


def _crossing(name, params, rng, kind, side, speed_kmh, start_offset, accel_dist,
              gap: float | None = None):
    """A VRU crossing from ``side``; ``gap`` (m) obstructs it between two parked cars."""
    v_ego = params["ego_speed"] * KMH
    speed = speed_kmh * KMH
    y_imp = LANE_Y - EGO.width / 2 + params["overlap"] * EGO.width
    x_line = X_IMPACT + kind.width / 2  # the VRU's side touches the bumper at impact
    edge = LANE_Y + side * EGO.width / 2
    walk = abs(y_imp - (edge + side * start_offset))
    accel = speed * speed / (2 * accel_dist)
    t_impact = max(time_to_cover(walk, speed, accel) + LEAD_TIME, 2.0)
    vru, _ = _crossing_vru(kind, side, x_line, y_imp, start_offset, speed, accel_dist,
                           t_impact)
    clear = kind.width / 2 + 0.3
    free = _bays(-side, x_line - clear, x_line + clear)  # where it comes to rest
    statics: list[StaticObject] = []
    if gap is None:
        free |= _bays(side, x_line - clear, x_line + clear)
    else:
        statics, covered = _obstruction(side, x_line, gap)
        free |= covered
    return _forward_setup(name, params, [vru], t_impact, v_ego, rng, keep_free=free,
                          statics=statics)


# -- the catalogue ------------------------------------------------------------------------
@_register("cpna", "adult crossing from the near side (CPNA-25 / CPNA-75 by overlap)",
           ego_speed=P_EGO, vru_speed=Param(5.0, 3.0, 8.0, "km/h", "pedestrian speed"),
           overlap=Param(0.25, 0.1, 0.9, "", P_OVERLAP.help),
           start_offset=Param(4.0, 2.0, 6.0, "m", "start distance beyond the ego's near edge"),
           occupancy=P_OCC)
def _cpna(p, rng):
    return _crossing("cpna", p, rng, PEDESTRIAN, -1, p["vru_speed"], p["start_offset"], 1.0)


@_register("cpfa", "adult crossing from the far side (CPFA-50)",
           ego_speed=P_EGO, vru_speed=Param(8.0, 3.0, 10.0, "km/h", "pedestrian speed"),
           overlap=P_OVERLAP,
           start_offset=Param(6.0, 3.0, 8.0, "m", "start distance beyond the ego's far edge"),
           occupancy=P_OCC)
def _cpfa(p, rng):
    return _crossing("cpfa", p, rng, PEDESTRIAN, 1, p["vru_speed"], p["start_offset"], 1.5)


@_register("cpnco", "child stepping out between parked cars, near side (CPNCO-50)",
           ego_speed=P_EGO, vru_speed=Param(5.0, 3.0, 8.0, "km/h", "child speed"),
           overlap=P_OVERLAP,
           start_offset=Param(4.0, 3.0, 6.0, "m", "start distance beyond the ego's near edge"),
           gap=Param(1.0, 0.8, 3.0, "m", "gap between the two obstructing parked cars"),
           occupancy=P_OCC)
def _cpnco(p, rng):
    return _crossing("cpnco", p, rng, CHILD, -1, p["vru_speed"], p["start_offset"], 1.0,
                     gap=p["gap"])


@_register("group_crossing", "pedestrian group crossing from the near side",
           ego_speed=P_EGO, vru_speed=Param(4.0, 2.0, 6.0, "km/h", "group speed"),
           overlap=P_OVERLAP,
           start_offset=Param(4.0, 2.0, 6.0, "m", "start distance beyond the ego's near edge"),
           occupancy=P_OCC)
def _group(p, rng):
    return _crossing("group_crossing", p, rng, GROUP, -1, p["vru_speed"], p["start_offset"],
                     1.0)


@_register("cbna", "cyclist crossing from the near side (CBNA-50)",
           ego_speed=P_EGO, vru_speed=Param(15.0, 10.0, 20.0, "km/h", "cyclist speed"),
           overlap=P_OVERLAP,
           start_offset=Param(12.0, 6.0, 17.0, "m", "start distance beyond the near edge"),
           occupancy=P_OCC)
def _cbna(p, rng):
    return _crossing("cbna", p, rng, CYCLIST, -1, p["vru_speed"], p["start_offset"], 3.0)


@_register("cbnao", "cyclist crossing from behind parked cars, near side (CBNAO-50)",
           ego_speed=P_EGO, vru_speed=Param(10.0, 8.0, 15.0, "km/h", "cyclist speed"),
           overlap=P_OVERLAP,
           start_offset=Param(8.0, 5.0, 12.0, "m", "start distance beyond the near edge"),
           gap=Param(2.0, 1.5, 4.0, "m", "gap between the two obstructing parked cars"),
           occupancy=P_OCC)
def _cbnao(p, rng):
    return _crossing("cbnao", p, rng, CYCLIST, -1, p["vru_speed"], p["start_offset"], 2.0,
                     gap=p["gap"])


def _along(name, p, rng, kind, speed_kmh, time_to_impact):
    """A VRU ahead in the ego's lane moving the same way; the ego closes in on it."""
    v_ego, v = p["ego_speed"] * KMH, speed_kmh * KMH
    if v_ego <= v:
        raise ValueError(f"scenario {name!r}: ego_speed must exceed the VRU's speed "
                         f"({p['ego_speed']} <= {speed_kmh} km/h)")
    y = LANE_Y - EGO.width / 2 + p["overlap"] * EGO.width
    accel = 1.0
    t = time_to_impact
    s_vru = distance_covered(t, v, accel)  # accelerating from standstill at t = 0
    rear0 = X_IMPACT - s_vru  # the VRU's rear edge at t = 0 so it is at X_IMPACT at t
    x0c = rear0 + kind.length / 2
    vru = VRU.walking(kind, [(x0c, y), (x0c + 80.0, y)], v, accel=accel)
    return _forward_setup(name, p, [vru], t, v_ego, rng)


@_register("cpla", "adult walking ahead in the ego's lane, same direction (CPLA-50)",
           ego_speed=P_EGO, vru_speed=Param(5.0, 3.0, 7.0, "km/h", "pedestrian speed"),
           overlap=P_OVERLAP,
           time_to_impact=Param(6.0, 4.0, 10.0, "s", "nominal time of impact"),
           occupancy=P_OCC)
def _cpla(p, rng):
    return _along("cpla", p, rng, PEDESTRIAN, p["vru_speed"], p["time_to_impact"])


@_register("cbla", "cyclist riding ahead in the ego's lane, same direction (CBLA-50)",
           ego_speed=Param(25.0, 15.0, 30.0, "km/h", "ego speed (faster than the cyclist)"),
           vru_speed=Param(12.0, 8.0, 20.0, "km/h", "cyclist speed"),
           overlap=P_OVERLAP,
           time_to_impact=Param(5.0, 4.0, 10.0, "s", "nominal time of impact"),
           occupancy=P_OCC)
def _cbla(p, rng):
    return _along("cbla", p, rng, CYCLIST, p["vru_speed"], p["time_to_impact"])


def _standing(kind: TargetClass, x: float, y: float, heading: float = math.pi / 2) -> VRU:
    return VRU(kind, ((x, y), (x + 0.5 * math.cos(heading), y + 0.5 * math.sin(heading))),
               SpeedProfile((0.0,), (0.0,)))


@_register("stationary_ped", "pedestrian standing in the ego's lane",
           ego_speed=P_EGO, overlap=P_OVERLAP,
           time_to_impact=Param(5.0, 3.0, 10.0, "s", "nominal time of impact"),
           occupancy=P_OCC)
def _stationary(p, rng):
    y = LANE_Y - EGO.width / 2 + p["overlap"] * EGO.width
    vru = _standing(PEDESTRIAN, X_IMPACT + PEDESTRIAN.width / 2, y)
    return _forward_setup("stationary_ped", p, [vru], p["time_to_impact"],
                          p["ego_speed"] * KMH, rng)


# reversing out of a right-side bay, nose in: the car faces -y, rear axle 1.4 m from the
# bay centre towards the aisle, rear bumper at the bay's aisle edge
REV_BAY = _bay(-5.0)
REV_X = -LAYOUT.aisle_length / 2 + LAYOUT.spot_width * (REV_BAY + 0.5)
REV_Y0 = -(LAYOUT.aisle_width / 2 + LAYOUT.spot_depth / 2) + 1.4
REV_BUMPER0 = REV_Y0 + EGO.d_rear
REAR_RADAR = RadarParams(mountings=RADARSCENES_MOUNTINGS + REAR_MOUNTINGS)
P_REV = Param(4.0, 2.0, 8.0, "km/h", "reversing speed")


def _reverse_setup(name, p, vrus, t_impact, v, rng) -> EpisodeSetup:
    travel = 6.0
    start = (REV_X, REV_Y0)
    route = Route([start, (REV_X, REV_Y0 + travel)], reverse=True)
    bay = LAYOUT.spot_index(-1, 0, REV_BAY)
    world = Scenario(layout=LAYOUT, ego=EgoSpec(allow_reverse=True),
                     ego_start=(REV_X, REV_Y0, -math.pi / 2, -v), goal_x=REV_X,
                     parked_spots=_parked(rng, p["occupancy"], {bay}),
                     vrus=tuple(vrus), radar=REAR_RADAR)
    return EpisodeSetup(name, p, world, route, v, _duration(route, v), t_impact)


@_register("cpra_s", "reversing out of a bay towards a standing pedestrian (CPRA/Cs)",
           ego_speed=P_REV, overlap=P_OVERLAP,
           distance=Param(3.0, 1.5, 4.5, "m", "rear bumper to the pedestrian at the start"),
           occupancy=P_OCC)
def _cpra_s(p, rng):
    v = p["ego_speed"] * KMH
    # facing -y, the ego's right edge is at -x: overlap measured from there
    x = REV_X - EGO.width / 2 + p["overlap"] * EGO.width
    y = REV_BUMPER0 + p["distance"] + PEDESTRIAN.width / 2
    return _reverse_setup("cpra_s", p, [_standing(PEDESTRIAN, x, y, 0.0)], p["distance"] / v,
                          v, rng)


@_register("cpra_m", "reversing out of a bay, pedestrian crossing behind (CPRA/Cm)",
           ego_speed=P_REV, vru_speed=Param(5.0, 3.0, 7.0, "km/h", "pedestrian speed"),
           overlap=P_OVERLAP,
           distance=Param(2.5, 1.5, 4.5, "m", "rear bumper to the crossing line at the start"),
           occupancy=P_OCC)
def _cpra_m(p, rng):
    v, vp = p["ego_speed"] * KMH, p["vru_speed"] * KMH
    t_impact = p["distance"] / v  # the pedestrian may already be walking at t = 0
    y_line = REV_BUMPER0 + p["distance"] + PEDESTRIAN.width / 2
    # walks in +x along the crossing line, starting 4 m beyond the ego's -x side
    x_imp = REV_X - EGO.width / 2 + p["overlap"] * EGO.width
    x0 = REV_X - EGO.width / 2 - 4.0
    accel = vp * vp / (2 * 1.5)
    t_start = t_impact - time_to_cover(x_imp - x0, vp, accel)
    vru = VRU.walking(PEDESTRIAN, [(x0, y_line), (x0 + 14.0, y_line)], vp, accel=accel,
                      t_start=t_start)
    return _reverse_setup("cpra_m", p, [vru], t_impact, v, rng)


@_register("cpta", "ego turning right into the aisle, adult crossing at the exit (CPTA-like)",
           ego_speed=Param(15.0, 10.0, 20.0, "km/h", "ego speed"),
           vru_speed=Param(5.0, 3.0, 7.0, "km/h", "pedestrian speed"),
           overlap=P_OVERLAP,
           radius=Param(8.0, 6.0, 12.0, "m", "turn radius of the rear axle"),
           occupancy=P_OCC)
def _cpta(p, rng):
    v, vp, r = p["ego_speed"] * KMH, p["vru_speed"] * KMH, p["radius"]
    x_enter = -LAYOUT.aisle_length / 2 - 1.0  # the turn ends just before the aisle
    cx, cy = x_enter, LANE_Y - r  # centre of the right turn
    x_line = -LAYOUT.aisle_length / 2 + 4.5  # the pedestrian's line, in the aisle
    lead = 10.0
    arc = [(cx + r * math.cos(a), cy + r * math.sin(a))
           for a in np.linspace(math.pi, math.pi / 2, 24)]
    pts = [(cx - r, cy - lead)] + arc + [(x_line + 30.0, LANE_Y)]
    route = Route(pts)
    # rear axle on the straight where the front bumper touches the pedestrian's side
    s_imp = lead + r * math.pi / 2 + (x_line - PEDESTRIAN.width / 2 - EGO.d_front - x_enter)
    t_impact = s_imp / v
    y_imp = LANE_Y - EGO.width / 2 + p["overlap"] * EGO.width
    vru, t_start = _crossing_vru(PEDESTRIAN, -1, x_line, y_imp, 4.0, vp, 1.0, t_impact)
    free = _bays(-1, x_line - 0.6, x_line + 0.6) | _bays(1, x_line - 0.6, x_line + 0.6)
    world = Scenario(layout=LAYOUT, ego=EGO, ego_start=(cx - r, cy - lead, math.pi / 2, v),
                     goal_x=x_line + 30.0, parked_spots=_parked(rng, p["occupancy"], free),
                     vrus=(vru,))
    return EpisodeSetup("cpta", p, world, route, v, _duration(route, v), t_impact)


@_register("benign", "VRUs that never conflict: a kerb walker, an early crosser, an "
           "oncoming cyclist in the other lane (counts false brakes)",
           ego_speed=P_EGO, occupancy=P_OCC)
def _benign(p, rng):
    v = p["ego_speed"] * KMH
    x0 = -LAYOUT.aisle_length / 2 + 2.0
    kerb = LAYOUT.aisle_width / 2 - 0.4
    walker = VRU.walking(PEDESTRIAN, [(20.0, kerb), (-25.0, kerb)], 1.4)
    # a crosser that starts at once and is clear of the ego's lane (plus margins) 3 s
    # before the ego's front arrives at its line
    y0, y1 = -LAYOUT.aisle_width / 2 - 1.0, LAYOUT.aisle_width / 2 + 1.0
    y_clear = LANE_Y + EGO.width / 2 + 0.3 + PEDESTRIAN.width
    t_clear = time_to_cover(y_clear - y0, 1.4, 1.0)
    x_cross = x0 + EGO.d_front + v * (t_clear + 3.0)
    crosser = VRU.walking(PEDESTRIAN, [(x_cross, y0), (x_cross, y1)], 1.4)
    cyclist = VRU.walking(CYCLIST, [(28.0, -LANE_Y), (-35.0, -LANE_Y)], 12 * KMH)
    x_end = x_cross + 15.0
    free = {LAYOUT.spot_index(-1, 0, _bay(x_cross)), LAYOUT.spot_index(1, 0, _bay(x_cross))}
    world = Scenario(layout=LAYOUT, ego=EGO, ego_start=(x0, LANE_Y, 0.0, v), goal_x=x_end,
                     parked_spots=_parked(rng, p["occupancy"], free),
                     vrus=(walker, crosser, cyclist))
    route = Route([[x0, LANE_Y], [x_end, LANE_Y]])
    return EpisodeSetup("benign", p, world, route, v, _duration(route, v), None)
