"""Scenario descriptions: lot layout, ego, parked-car occupancy and scripted VRUs.

A :class:`Scenario` is plain data (frozen dataclasses); ``sim.World(scenario, seed)`` builds
and runs it. :func:`lively_lot` makes the default busy lot used by the environment and the
RadarScenes export. World frame: x along the driving aisle, y to its left, origin at the
aisle centre, m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from saferad.units import KMH_PER_MPS
from saferad.vehicle import DEFAULT_VEHICLE, VehicleGeometry
from sim.actors import CHILD, CYCLIST, GROUP, PEDESTRIAN, VRU, TargetClass
from sim.radar import RadarParams


@dataclass(frozen=True)
class LotLayout:
    """A straight driving aisle with perpendicular parking rows on both sides.

    ``aisle_length`` 40 m and ``aisle_width`` 7 m (two-way aisle with 90-degree bays: EU
    guidance 6-7.5 m [S]); bays ``spot_width`` 2.5 x ``spot_depth`` 5.0 m (common EU bay
    [S]); ``rows_per_side`` 2 (a second, back-to-back row behind each first row);
    ``walls``: a wall 1 m outside the lot on all four sides; ``furniture``: kerbs, planted
    strips and lamp poles (``sim.lot``); ``pillars``: a pillar on the back-to-back line every
    ``pillar_every`` bays [K].
    """

    aisle_length: float = 40.0
    aisle_width: float = 7.0
    spot_width: float = 2.5
    spot_depth: float = 5.0
    rows_per_side: int = 2
    walls: bool = True
    furniture: bool = True
    pillars: bool = False
    pillar_every: int = 4

    def __post_init__(self) -> None:
        for name in ("aisle_length", "aisle_width", "spot_width", "spot_depth"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.rows_per_side < 1:
            raise ValueError(f"rows_per_side must be >= 1, got {self.rows_per_side}")
        if self.pillar_every < 1:
            raise ValueError(f"pillar_every must be >= 1, got {self.pillar_every}")
        if self.spots_per_row < 1:
            raise ValueError("aisle_length must hold at least one spot_width")

    @property
    def spots_per_row(self) -> int:
        return int(self.aisle_length // self.spot_width)

    @property
    def half_depth(self) -> float:
        """|y| of the lot's outer edge, m."""
        return self.aisle_width / 2 + self.rows_per_side * self.spot_depth

    def spot_centres(self) -> np.ndarray:
        """Spot centres and the bay's inward heading, shape (n_spots, 3): x, y, heading.

        Order: side (right y<0, then left), row (nearest the aisle first), along x.
        """
        n = self.spots_per_row
        x0 = -n * self.spot_width / 2
        xs = x0 + self.spot_width * (np.arange(n) + 0.5)
        out = []
        for side in (-1.0, 1.0):
            for row in range(self.rows_per_side):
                y = side * (self.aisle_width / 2 + self.spot_depth * (row + 0.5))
                out.append(np.column_stack([xs, np.full(n, y), np.full(n, side * math.pi / 2)]))
        return np.concatenate(out)

    def spot_index(self, side: int, row: int, i: int) -> int:
        """Index into :meth:`spot_centres` of bay ``i`` of ``row`` on ``side`` (-1 or 1)."""
        if side not in (-1, 1) or not 0 <= row < self.rows_per_side \
                or not 0 <= i < self.spots_per_row:
            raise ValueError(f"no spot (side={side}, row={row}, i={i})")
        return ((0 if side < 0 else 1) * self.rows_per_side + row) * self.spots_per_row + i


@dataclass(frozen=True)
class EgoSpec:
    """The ego car: its ``geometry`` (:class:`saferad.vehicle.VehicleGeometry`, default
    RadarScenes-sized: SPEC 1 W 1.9, rear axle to front 3.8, to rear 1.0 m, wheelbase 2.9 m,
    SPEC 11; read as ``width``, ``d_front``, ``d_rear``, ``wheelbase``), steering lock
    ``max_steer`` 0.6 rad (≈34 deg, a typical passenger car [K]), ``accel_range`` (-6, 2)
    m/s^2 (strong braking / gentle parking-lot acceleration [K]; mirrored when reversing),
    ``max_speed`` 30 km/h (SPEC 4 v_max), ``allow_reverse`` False, ``actuation_delay`` 0.2 s
    between a longitudinal command and its effect (brake build-up, :mod:`sim.actuation`)."""

    geometry: VehicleGeometry = DEFAULT_VEHICLE
    max_steer: float = 0.6
    accel_range: tuple[float, float] = (-6.0, 2.0)
    max_speed: float = 30 / KMH_PER_MPS
    allow_reverse: bool = False
    actuation_delay: float = 0.2

    def __post_init__(self) -> None:
        if not isinstance(self.geometry, VehicleGeometry):
            raise TypeError(f"geometry must be a VehicleGeometry, got "
                            f"{type(self.geometry).__name__}")
        for name in ("max_steer", "max_speed"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not (isinstance(self.actuation_delay, (int, float))
                and 0 <= self.actuation_delay < math.inf):
            raise ValueError(f"actuation_delay must be a number >= 0 s, got "
                             f"{self.actuation_delay!r}")
        lo, hi = self.accel_range
        if not lo < 0 < hi:
            raise ValueError(f"accel_range must be (min < 0, max > 0), got {self.accel_range}")
        if self.max_steer >= math.pi / 2:
            raise ValueError(f"max_steer must be < pi/2, got {self.max_steer}")

    @property
    def width(self) -> float:
        """m."""
        return self.geometry.width

    @property
    def d_front(self) -> float:
        """Rear axle to the front bumper, m."""
        return self.geometry.d_front

    @property
    def d_rear(self) -> float:
        """Rear axle to the rear bumper, m."""
        return self.geometry.d_rear

    @property
    def wheelbase(self) -> float:
        """m."""
        return self.geometry.wheelbase


@dataclass(frozen=True)
class StaticObject:
    """A static reflector placed anywhere (e.g. a car parked outside the bays, a pillar):
    its class, centre ``x, y`` (world, m), ``heading`` (rad) and optional size overrides
    (``length``, ``width``, m; default the class's)."""

    kind: TargetClass
    x: float
    y: float
    heading: float = 0.0
    length: float | None = None
    width: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.kind, TargetClass):
            raise TypeError(f"kind must be a TargetClass, got {type(self.kind).__name__}")
        if not all(math.isfinite(v) for v in (self.x, self.y, self.heading)):
            raise ValueError("x, y and heading must be finite")
        for name in ("length", "width"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")


@dataclass(frozen=True)
class Scenario:
    """What the world holds at t = 0.

    ``ego_start`` (x, y, yaw, speed) of the rear-axle centre, world frame; ``goal_x`` the
    aisle x the ego should reach; parked cars: ``parked_spots`` (explicit spot indices) or
    else ``occupancy`` (fraction of spots, or ``n_parked`` cars) drawn at random, never in
    ``free_spots``; ``parked_jitter`` (lateral m, heading rad) of cars in their bays [K];
    ``vrus`` the scripted road users; ``statics`` extra :class:`StaticObject`s;
    ``radar`` parameters (``None``: defaults).
    """

    layout: LotLayout = field(default_factory=LotLayout)
    ego: EgoSpec = field(default_factory=EgoSpec)
    ego_start: tuple[float, float, float, float] = (-18.0, -1.5, 0.0, 2.0)
    goal_x: float = 17.0
    occupancy: float = 0.6
    n_parked: int | None = None
    parked_spots: tuple[int, ...] | None = None
    free_spots: tuple[int, ...] = ()
    parked_jitter: tuple[float, float] = (0.15, 0.04)
    vrus: tuple[VRU, ...] = ()
    statics: tuple[StaticObject, ...] = ()
    radar: RadarParams | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.occupancy <= 1.0:
            raise ValueError(f"occupancy must be in [0, 1], got {self.occupancy}")
        n_spots = self.layout.spots_per_row * self.layout.rows_per_side * 2
        if self.n_parked is not None and not 0 <= self.n_parked <= n_spots:
            raise ValueError(f"n_parked must be in [0, {n_spots}], got {self.n_parked}")
        for s in (self.parked_spots or ()) + tuple(self.free_spots):
            if not 0 <= s < n_spots:
                raise ValueError(f"spot index {s} out of range [0, {n_spots})")
        if len(self.ego_start) != 4 or not all(math.isfinite(v) for v in self.ego_start):
            raise ValueError(f"ego_start must be finite (x, y, yaw, speed), got {self.ego_start}")
        for o in self.statics:
            if not isinstance(o, StaticObject):
                raise TypeError(f"statics must hold sim.StaticObject, got {type(o).__name__}")
        for v in self.vrus:
            if not isinstance(v, VRU):
                raise TypeError(f"vrus must hold sim.VRU objects, got {type(v).__name__}")


def lively_lot(rng: np.random.Generator, *, n_pedestrians: int = 5, n_groups: int = 1,
               n_children: int = 1, n_cyclists: int = 2, n_parked: int | None = None,
               layout: LotLayout | None = None, horizon: float = 20.0) -> Scenario:
    """A busy default lot: the ego drives the aisle while pedestrians cross between parked
    cars or walk along the rows, a group strolls, a child steps out between cars and
    cyclists ride the aisle. Start times are spread over ``horizon`` s."""
    layout = layout or LotLayout()
    half_l = layout.spots_per_row * layout.spot_width / 2
    edge = layout.aisle_width / 2 + layout.spot_depth  # back of the first row
    kerb = layout.aisle_width / 2 - 0.4  # walking line along the aisle edge
    spots = layout.spot_centres()
    n_cross = (n_pedestrians + 1) // 2 + n_groups + n_children
    n_bays = layout.spots_per_row
    # crossers step out of free bays of the first rows (kept free of parked cars)
    bay_pool = [(side, i) for side in (-1, 1) for i in range(2, n_bays - 2)]
    if n_cross > len(bay_pool):
        raise ValueError(f"the lot has {len(bay_pool)} bays for crossers, {n_cross} asked")
    picks = rng.choice(len(bay_pool), size=n_cross, replace=False)
    bays = [bay_pool[int(j)] for j in picks]
    vrus: list[VRU] = []
    free: list[int] = []

    def crossing(kind, speed: float, accel: float, stops) -> VRU:
        side, i = bays.pop()
        s = layout.spot_index(side, 0, i)
        free.append(s)
        x = float(spots[s, 0])
        # straight out of the bay, then across the aisle at a slight angle
        wp = [(x, side * (edge - 0.5)), (x, side * layout.aisle_width / 2),
              (x + float(rng.uniform(-1.5, 1.5)),
               -side * (layout.aisle_width / 2 - kind.length / 2 - 0.15))]  # short of the cars
        return VRU.walking(kind, wp, speed, accel=accel, stops=stops,
                           t_start=float(rng.uniform(0.0, horizon * 0.6)))

    for k in range(n_pedestrians):
        speed = float(rng.uniform(1.1, 1.6))  # ≈5 km/h adults
        if k % 2 == 0:  # crossing the aisle, pausing at the kerb
            stops = [(float(rng.uniform(3.0, 4.5)), float(rng.uniform(0.5, 2.0)))]
            vrus.append(crossing(PEDESTRIAN, speed, 1.0, stops))
        else:  # along the aisle edge
            y = (1.0 if rng.random() < 0.5 else -1.0) * kerb
            x0, x1 = -half_l + 1, half_l - 1
            wp = [(x0, y), (x1, y)] if rng.random() < 0.5 else [(x1, y), (x0, y)]
            vrus.append(VRU.walking(PEDESTRIAN, wp, speed,
                                    t_start=float(rng.uniform(0.0, horizon * 0.6))))
    for _ in range(n_groups):
        vrus.append(crossing(GROUP, float(rng.uniform(0.9, 1.3)), 0.8, ()))
    for _ in range(n_children):
        vrus.append(crossing(CHILD, float(rng.uniform(1.2, 2.0)), 2.0, ()))
    for _ in range(n_cyclists):  # oncoming, in the left half of the aisle
        speed = float(rng.uniform(10, 20)) / KMH_PER_MPS
        y = float(rng.uniform(1.2, 2.2))
        vrus.append(VRU.walking(CYCLIST, [(half_l - 1, y), (-half_l + 1, y)], speed, accel=1.5,
                                t_start=float(rng.uniform(0, horizon * 0.7))))
    kw = {"n_parked": n_parked} if n_parked is not None else {}
    return Scenario(layout=layout, vrus=tuple(vrus), free_spots=tuple(free),
                    ego_start=(-half_l + 2.0, -1.5, 0.0, 2.0), goal_x=half_l - 3.0, **kw)
