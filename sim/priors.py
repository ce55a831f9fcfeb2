"""Situational prior regions from the lot's map (SPEC 14.4): where VRUs are likely to appear.

Three kinds of world-frame discs ``(x, y, r)`` (m), computed from the layout and the parked
cars actually in the lot (bays and extra static cars), never from the VRUs:

* **gaps between parked cars** along the aisle: between two neighbouring first-row cars
  whose facing sides are less than ``gap_max`` apart, a disc on the aisle edge at the gap's
  middle, radius ``gap / 2 + gap_margin`` (a child stepping out between cars, CPNCO);
* **bay exits**: the aisle-side mouth of every free first-row bay, radius ``exit_radius``
  (default half a bay width; where people walk to and from parked cars);
* **walkway crossings** [decided: the lot has no marked walkways, so its crossings are the
  aisle's two ends, where the walkway to the lot's exits crosses the aisle]: discs of
  radius ``crossing_radius`` evenly across the aisle at each end.

Radii are capped at ``max_radius``. The episode loop hands the discs to stacks that ask
for them (``saferad@-10[prior=lot]``); inside a disc a point is "in a region" (SPEC 7's
lifts) in every cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from saferad.radarscenes import Label
from sim.scenario import LotLayout


@dataclass(frozen=True)
class PriorParams:
    """Sizes of the prior discs, m (see the module docstring). ``gap_max`` 2.0: wider gaps
    between car sides are free bays (their exits get a disc instead); ``gap_margin`` 0.5
    (about a pedestrian's width beyond the gap); ``exit_radius`` None = half a bay width;
    ``crossing_radius`` 1.5; ``max_radius`` 1.5 (SPEC 7's regions reach 1.0 m)."""

    gap_max: float = 2.0
    gap_margin: float = 0.5
    exit_radius: float | None = None
    crossing_radius: float = 1.5
    max_radius: float = 1.5

    def __post_init__(self) -> None:
        for name in ("gap_max", "gap_margin", "crossing_radius", "max_radius"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 \
                    or not math.isfinite(v):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.exit_radius is not None and not self.exit_radius > 0:
            raise ValueError(f"exit_radius must be > 0 or None, got {self.exit_radius!r}")


def lot_priors(layout: LotLayout, cars: tuple[np.ndarray, ...],
               params: PriorParams | None = None) -> np.ndarray:
    """Prior discs ``(M, 3)`` (world x, y, r; m) of a lot with parked ``cars``: boxes
    ``(cx, cy, heading, half_length, half_width)`` as arrays (world frame)."""
    if not isinstance(layout, LotLayout):
        raise TypeError(f"layout must be a sim.LotLayout, got {type(layout).__name__}")
    p = params or PriorParams()
    cx, cy, h, a, b = (np.asarray(v, dtype=float) for v in cars)
    half_x = np.abs(a * np.cos(h)) + np.abs(b * np.sin(h))  # extent along the aisle
    edge = layout.aisle_width / 2
    discs: list[tuple[float, float, float]] = []
    centres = layout.spot_centres()
    n = layout.spots_per_row
    for k, side in enumerate((-1.0, 1.0)):
        first_row = (np.sign(cy) == side) & (np.abs(cy) > edge) & \
            (np.abs(cy) <= edge + layout.spot_depth)
        lo = np.sort(cx[first_row] - half_x[first_row])
        hi = np.sort(cx[first_row] + half_x[first_row])
        for end, start in zip(hi[:-1], lo[1:], strict=True):  # neighbouring cars
            gap = start - end
            if 0.0 < gap < p.gap_max:
                discs.append((0.5 * (end + start), side * edge,
                              min(gap / 2 + p.gap_margin, p.max_radius)))
        bays = centres[k * layout.rows_per_side * n:(k * layout.rows_per_side + 1) * n]
        half_bay = layout.spot_width / 2
        r_exit = min(p.exit_radius or half_bay, p.max_radius)
        for x in bays[:, 0]:
            taken = np.any((lo < x + half_bay) & (hi > x - half_bay)) if lo.size else False
            if not taken:
                discs.append((float(x), side * edge, r_exit))
    r = min(p.crossing_radius, p.max_radius)
    m = max(1, math.ceil(layout.aisle_width / (2 * r)))
    ys = -edge + layout.aisle_width * (np.arange(m) + 0.5) / m
    half_len = n * layout.spot_width / 2
    for x in (-half_len, half_len):
        discs += [(x, float(y), r) for y in ys]
    return np.array(discs, dtype=float).reshape(-1, 3)


def world_priors(world: Any, params: PriorParams | None = None) -> np.ndarray:
    """:func:`lot_priors` of a running ``sim.World``: its layout and its parked vehicles
    (the statics labelled CAR: cars and vans, in bays or placed as statics, whichever
    class object they use — a copy of ``sim.actors.PARKED_CAR`` with other radar
    properties counts as well)."""
    cars = np.array([k.label == Label.CAR for k in world.statics.kinds], dtype=bool)
    box = tuple(np.asarray(v)[cars] for v in world.statics.box)
    return lot_priors(world.scenario.layout, box, params)
