"""Dominant vehicle centres (``TargetClass.centres``, radar19's experiment): layout by hand and
against a plain numpy reference, RCS shares, the switch off, determinism, validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.actors import CAR, LARGE_VEHICLE, PEDESTRIAN, TargetClass
from sim.radar import RadarParams
from sim.radar.kernel import _scatter, scatterer_bound
from sim.radar.scatterers import (
    C_SIG,
    C_SW,
    C_VX,
    C_VY,
    C_X,
    C_Y,
    C_Z,
    MODELS,
    N_COLS,
    centre_layout,
    vehicle_centres,
)

A, B_ = 2.25, 0.9  # a 4.5 x 1.8 m car's half sizes
WB, HUB = 2.7, 0.35  # wheelbase, hub height (m)


def _reference(ux, uy, a, b, wb=WB, hub=HUB):
    """Plain numpy statement of the layout rule: a flank facing the sensor (|uy| > b): wheel
    houses at +-wb / 2 at the hub height and the flank point nearest the sensor at 0.5 m, a
    third each; else the front / rear face's point (+-a, uy) at 0.5 m, all of it; inside the
    box nothing."""
    out = np.zeros((3, 4))
    if abs(uy) > b:
        sy = np.sign(uy)
        out[:] = [[-wb / 2, sy * b, hub, 1 / 3], [wb / 2, sy * b, hub, 1 / 3],
                  [np.clip(ux, -a, a), sy * b, 0.5, 1 / 3]]
    elif abs(ux) > a:
        out[0] = [np.sign(ux) * a, uy, 0.5, 1.0]
    return out


def test_centre_layout_by_hand():
    # broadside from 5 m: wheel houses 1.35 m either side of the middle of the left flank,
    # the specular point at the flank's middle
    np.testing.assert_allclose(centre_layout(0.0, 5.9, A, B_, WB, HUB),
                               [[-1.35, 0.9, 0.35, 1 / 3], [1.35, 0.9, 0.35, 1 / 3],
                                [0.0, 0.9, 0.5, 1 / 3]])
    # front-right quarter: the right flank's wheel houses and the front-right corner
    np.testing.assert_allclose(centre_layout(4.0, -3.0, A, B_, WB, HUB),
                               [[-1.35, -0.9, 0.35, 1 / 3], [1.35, -0.9, 0.35, 1 / 3],
                                [2.25, -0.9, 0.5, 1 / 3]])
    # ahead within the front face's slab: its specular point, the whole share
    np.testing.assert_allclose(centre_layout(-7.0, 0.4, A, B_, WB, HUB),
                               [[-2.25, 0.4, 0.5, 1.0], [0, 0, 0, 0], [0, 0, 0, 0]])
    assert not centre_layout(0.5, 0.2, A, B_, WB, HUB).any()  # sensor inside
    # the bus: Citaro wheelbase 5.845 m, hubs 0.478 m up, broadside
    np.testing.assert_allclose(centre_layout(0.0, 8.0, 6.0, 1.275, 5.845, 0.478)[:2],
                               [[-2.9225, 1.275, 0.478, 1 / 3], [2.9225, 1.275, 0.478, 1 / 3]])


def test_centre_layout_matches_the_numpy_reference():
    rng = np.random.default_rng(7)
    for ux, uy, a, b in zip(rng.uniform(-12, 12, 400), rng.uniform(-12, 12, 400),
                            rng.uniform(1.5, 6.5, 400), rng.uniform(0.8, 1.4, 400), strict=True):
        wb, hub = rng.uniform(0.5, 1.6) * a, rng.uniform(0.3, 0.5)
        lay = centre_layout(ux, uy, a, b, wb, hub)
        np.testing.assert_allclose(lay, _reference(ux, uy, a, b, wb, hub), atol=1e-12)
        assert lay[:, 3].sum() == pytest.approx(1.0 if abs(ux) > a or abs(uy) > b else 0.0)


def test_vehicle_centres_in_the_world_frame():
    # box at (10, 5) heading 90 deg, sensor at (13, 5): in the box frame (0, -3), its right
    # flank faces the sensor; box-frame (x, y) -> world (10 - y, 5 + x)
    box = (10.0, 5.0, math.pi / 2, A, B_)
    B = np.zeros((8, N_COLS))
    n = vehicle_centres(B, 0, 13.0, 5.0, box, (0.0, 4.0), 90.0, 0.0, 2.0, 3.0,
                        np.random.default_rng(0), WB, HUB)
    assert n == 3
    np.testing.assert_allclose(B[:3, C_X], 10.9, atol=1e-12)
    np.testing.assert_allclose(B[:3, C_Y], [3.65, 6.35, 5.0], atol=1e-12)
    np.testing.assert_allclose(B[:3, C_Z], [0.35, 0.35, 0.5])
    np.testing.assert_allclose(B[:3, C_SIG], 30.0)  # a third of 90 m² each, no spread
    np.testing.assert_allclose(B[:3, C_VX], 0.0, atol=1e-12)
    np.testing.assert_allclose(B[:3, C_VY], 4.0)
    np.testing.assert_allclose(B[:3, C_SW], 3.0)


def _car_tc(share, cols=13):
    """One car outline (vehicle flag set) of 126 m², 0.3 m spacing, no aspect loss."""
    tc = np.zeros((1, cols))
    tc[0, 0], tc[0, 1], tc[0, 2], tc[0, 3] = MODELS["outline"], 0.3, 0.2, 1.0
    tc[0, 4], tc[0, 6], tc[0, 7], tc[0, 9] = 126.0, 3.0, 1.5, 1.0
    if cols > 12:
        tc[0, 10], tc[0, 11], tc[0, 12] = share, WB, HUB
    return tc


def _scatter_car(tc, seed=1, spread=0.0):
    P = RadarParams(scatter_spread_db=spread, vehicle_cells=False)._packed
    boxes = np.array([[0.0, 0.0, 0.0, A, B_]])
    B = np.zeros((64, N_COLS))
    n = _scatter(B, boxes, np.zeros((1, 2)), np.zeros(1), np.array([0]), 0.0, 5.9, tc, P,
                 np.random.default_rng(seed))
    return B[:n]


def test_share_moves_rcs_from_the_outline_to_the_centres():
    # broadside: the left flank alone faces the sensor, sig L / (2a + 2b) = 126 * 4.5 / 6.3
    # = 90 m² over rint(4.5 / 0.3) = 15 scatterers; with share 0.9 the three centres carry
    # 0.9 * 126 = 113.4 (37.8 each) and the flank 0.1 * 90 = 9
    off = _scatter_car(_car_tc(0.0))
    assert off.shape[0] == 15 and off[:, C_SIG].sum() == pytest.approx(90.0)
    on = _scatter_car(_car_tc(0.9))
    assert on.shape[0] == 18
    np.testing.assert_allclose(on[:3, C_SIG], 37.8)
    assert on[3:, C_SIG].sum() == pytest.approx(9.0)


def test_off_is_the_table_without_the_column():
    # share 0 and a 10-column table (no centres columns) draw the same scatterers
    for spread in (0.0, 5.0):
        np.testing.assert_array_equal(_scatter_car(_car_tc(0.0), 3, spread),
                                      _scatter_car(_car_tc(0.0, cols=10), 3, spread))


def test_bound_counts_three_rows_for_centres():
    boxes = np.zeros((1, 1, 5))
    boxes[0, 0, 3:] = A, B_
    base = scatterer_bound(_car_tc(0.0), boxes, 0.0)
    assert scatterer_bound(_car_tc(0.5), boxes, 0.0) == base + 3


def test_centres_validation():
    for bad in (1.0, -0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="centres"):
            dataclasses.replace(CAR, centres=bad)
    for bad in ("0.5", True):
        with pytest.raises(TypeError, match="centres"):
            dataclasses.replace(CAR, centres=bad)
    with pytest.raises(ValueError, match="box vehicle"):
        dataclasses.replace(PEDESTRIAN, centres=0.5)
    assert dataclasses.replace(LARGE_VEHICLE, centres=0.99).centres == 0.99
    # only the large vehicle has centres (radar19: 0.9, with the Citaro's wheels)
    with_centres = {k.name: (k.centres, k.wheelbase, k.hub_height)
                    for k in vars(__import__("sim.actors").actors).values()
                    if isinstance(k, TargetClass) and k.centres}
    assert with_centres == {"large_vehicle": (0.9, 5.845, 0.478)}
    for kw in ({"wheelbase": 0.0}, {"wheelbase": 4.6}, {"hub_height": 0.0},
               {"hub_height": 2.0}):
        with pytest.raises(ValueError, match="wheelbase < length"):
            dataclasses.replace(CAR, centres=0.5, **kw)
    with pytest.raises(ValueError, match=">= 0"):
        dataclasses.replace(CAR, wheelbase=-1.0)
    with pytest.raises(TypeError, match="hub_height"):
        dataclasses.replace(CAR, hub_height="0.3")


def _car_world_detections(kind, seed):
    from sim.calibration import _bare, _placed

    rng = np.random.default_rng(seed)
    w = _bare([_placed(kind, 5.0, 12.0, rng)], seed=seed)
    out = []
    for _ in range(6):
        for s in w.step(0.0, 0.0).scans:
            out.append(np.column_stack([s.range_sc, s.azimuth_sc, s.rcs, s.vr]))
    return np.concatenate(out)


def test_same_seed_same_detections_with_centres():
    kind = dataclasses.replace(CAR, centres=0.97)
    a, b = _car_world_detections(kind, 11), _car_world_detections(kind, 11)
    np.testing.assert_array_equal(a, b)
    off = _car_world_detections(CAR, 11)
    assert a.shape != off.shape or not np.array_equal(a, off)
