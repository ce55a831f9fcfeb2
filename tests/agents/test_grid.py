"""OccupancyGrid: evidence accumulation, support-weighted forgetting, window scrolling."""

from __future__ import annotations

import numpy as np
import pytest

from agents.grid import GridParams, OccupancyGrid


def hit(grid, x, y, ego=(0.0, 0.0)):
    grid.update(np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float)), ego)


def test_hits_accumulate_to_occupied_and_one_hit_is_not():
    p = GridParams()
    g = OccupancyGrid(p)
    hit(g, 5.05, 1.05)
    assert g.log_odds(5.05, 1.05) == pytest.approx(p.hit)
    # several points in one cell in one cycle count once
    hit(g, [5.01, 5.02, 5.19], [1.01, 1.1, 1.19])
    # 0.85, no leak in between (hit every cycle), then 1.70, then 2.55 >= 2.2
    assert g.log_odds(5.1, 1.1) == pytest.approx(2 * p.hit)
    assert g.occupied_cells(4, 6, 0, 2)[0].size == 0
    hit(g, 5.1, 1.1)
    x, y, ij = g.occupied_cells(4, 6, 0, 2)
    assert list(ij[0]) == [25, 5] and x[0] == pytest.approx(5.1) and y[0] == pytest.approx(1.1)


def test_forgetting_slows_with_support():
    p = GridParams(leak=0.2, hit=0.85)
    g = OccupancyGrid(p)
    hit(g, 2.0, 2.0)  # one hit cycle: leaks 0.2 a cycle
    for _ in range(3):
        hit(g, [], [])
    assert g.log_odds(2.0, 2.0) == pytest.approx(0.85 - 3 * 0.2)
    for _ in range(2):
        hit(g, [], [])
    assert g.log_odds(2.0, 2.0) == 0.0  # never below unknown
    g2 = OccupancyGrid(p)
    for _ in range(4):
        hit(g2, 2.0, 2.0)  # four hit cycles: 3.4, leaking 0.2 / 16 a cycle
    for _ in range(8):
        hit(g2, [], [])
    assert g2.log_odds(2.0, 2.0) == pytest.approx(4 * 0.85 - 8 * 0.2 / 16, rel=1e-6)
    hit(g2, 2.0, 2.0)
    assert g2.log_odds(2.0, 2.0) == pytest.approx(p.clamp)  # clamped


def test_window_scrolls_by_whole_cells_and_keeps_world_cells():
    p = GridParams(size=20.0)
    g = OccupancyGrid(p)
    for _ in range(3):
        hit(g, 3.05, -2.05, ego=(0.0, 0.0))
    before = g.log_odds(3.05, -2.05)
    hit(g, [], [], ego=(6.0, 0.0))  # more than a quarter of the window: re-centred
    assert g._i0 != -50
    assert g.log_odds(3.05, -2.05) == pytest.approx(before - p.leak / 9)
    hit(g, [], [], ego=(30.0, 0.0))  # far away: the cell has left the window
    assert g.log_odds(3.05, -2.05) == 0.0


def test_parameters_are_validated():
    with pytest.raises(ValueError):
        GridParams(cell=0.0)
    with pytest.raises(ValueError):
        GridParams(occupied=4.0, clamp=3.5)
    with pytest.raises(TypeError):
        GridParams(hit="1")
    with pytest.raises(TypeError):
        OccupancyGrid(params=1.0)
