"""Prior discs of the lot (SPEC 14.4): gaps between parked cars, bay exits, crossings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim import World
from sim.actors import CAR, PARKED_CAR, VAN, WALL
from sim.priors import PriorParams, lot_priors, world_priors
from sim.scenario import LotLayout, Scenario, StaticObject

LAYOUT = LotLayout(aisle_length=10.0, rows_per_side=1, walls=False)  # 4 bays per side


def car(x, y, heading=math.pi / 2):
    return (x, y, heading, 2.25, 0.9)  # a 4.5 x 1.8 m car


def boxes(*cars):
    return tuple(np.array(v, dtype=float) for v in zip(*cars, strict=True))


def test_gap_between_two_cars_exit_of_free_bays_and_crossings_by_hand():
    # right side: cars in bays 0 and 1 (x = -3.75, -1.25; sides 0.7 m apart), bays 2, 3 free
    d = lot_priors(LAYOUT, boxes(car(-3.75, -6.0), car(-1.25, -6.0)))
    right = d[d[:, 1] == -3.5]
    gap = right[right[:, 2] < 1.25]
    assert gap == pytest.approx(np.array([[-2.5, -3.5, 0.35 + 0.5]]))
    exits = right[right[:, 2] == 1.25]
    assert sorted(exits[:, 0]) == pytest.approx([1.25, 3.75])
    left = d[d[:, 1] == 3.5]  # all four left bays are free
    assert sorted(left[:, 0]) == pytest.approx([-3.75, -1.25, 1.25, 3.75])
    # crossings: 3 discs of 1.5 m across the 7 m aisle at each end (x = -5, 5)
    ends = d[np.abs(d[:, 0]) == 5.0]
    assert len(ends) == 6 and set(ends[:, 2]) == {1.5}
    assert sorted(set(ends[:, 1])) == pytest.approx([-7 / 3, 0.0, 7 / 3])
    assert len(d) == 1 + 2 + 4 + 6


def test_wide_gaps_are_bays_not_gaps_and_radii_are_capped():
    d = lot_priors(LAYOUT, boxes(car(-3.75, -6.0), car(3.75, -6.0)),
                   PriorParams(gap_margin=3.0, max_radius=1.0))
    right = d[d[:, 1] == -3.5]
    assert sorted(right[:, 0]) == pytest.approx([-1.25, 1.25])  # the two free bays only
    assert d[:, 2].max() == 1.0


def test_cars_of_the_second_row_do_not_make_gaps():
    lay = LotLayout(aisle_length=10.0, rows_per_side=2, walls=False)
    d = lot_priors(lay, boxes(car(-3.75, -11.0), car(-1.25, -11.0)))
    assert not np.any(d[:, 2] < 1.25)


def test_world_priors_use_the_parked_cars_of_the_world():
    sc = Scenario(layout=LAYOUT, parked_spots=(0, 1), ego_start=(-4.0, -1.5, 0.0, 0.0))
    w = World(sc, seed=0)
    d = world_priors(w)
    assert np.sum(d[:, 2] < 1.25) == 1  # one gap, between the two parked cars
    assert d.shape[1] == 3 and np.isfinite(d).all()


def test_world_priors_find_parked_vehicles_by_label_not_class_object():
    # a copy of the parked-car class with other radar properties, the moving car's class and
    # the van placed as statics all count as parked vehicles; a wall segment does not
    placed = (StaticObject(dataclasses.replace(PARKED_CAR, centres=0.99), -3.75, -6.0,
                           math.pi / 2),
              StaticObject(CAR, -1.25, -6.0, math.pi / 2))
    sc = Scenario(layout=LAYOUT, parked_spots=(), statics=placed,
                  ego_start=(-4.0, -1.5, 0.0, 0.0))
    d = world_priors(World(sc, seed=0))
    assert np.sum(d[:, 2] < 1.25) == 1  # the gap between the two: 2.5 - 1.8 = 0.7 m
    van = (StaticObject(VAN, -3.75, -6.0, math.pi / 2), StaticObject(WALL, -1.25, -6.0))
    d = world_priors(World(Scenario(layout=LAYOUT, parked_spots=(), statics=van,
                                    ego_start=(-4.0, -1.5, 0.0, 0.0)), seed=0))
    right = d[d[:, 1] == -3.5]
    # the van's bay is taken, the wall's is not: three free bays' exits on the right
    assert sorted(right[:, 0]) == pytest.approx([-1.25, 1.25, 3.75])


def test_bad_params():
    with pytest.raises(ValueError, match="gap_max must be"):
        PriorParams(gap_max=0.0)
    with pytest.raises(TypeError, match="LotLayout"):
        lot_priors("lot", boxes(car(0.0, -6.0)))
