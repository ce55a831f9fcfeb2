"""Lot structure (``sim.lot.structure``): what a walled lot holds and where, hand-counted
for the default layout (40 m aisle of 16 bays of 2.5 m, 7 m aisle, two rows of 5 m per side,
walls 1 m outside: |x| = 21 m, |y| = 14.5 m)."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from sim.actors import BOLLARD, REVEAL, TREE
from sim.lot import structure
from sim.scenario import LotLayout, Scenario


def _by_kind(sc: Scenario) -> dict[str, np.ndarray]:
    boxes, kinds = structure(sc)
    cols = np.concatenate([np.column_stack(b) for b in boxes])
    names = np.array([k.name for k in kinds])
    return {n: cols[names == n] for n in set(names)}


def test_default_lot_structure_counts():
    boxes, kinds = structure(Scenario())
    got = Counter(k.name for k in kinds)
    # reveals every 2.5 m: 17 along each long wall (x = -20 .. 20), 12 along each short
    # one (y = -13.75 .. 13.75); poles: 4 lamp poles per side, 4 at the aisle ends and a
    # downpipe at each of the 4 joints of the 5 façade segments per long wall
    assert got == {"wall": 16, "reveal": 2 * 17 + 2 * 12, "kerb": 18, "vegetation": 18,
                   "pole": 8 + 4 + 8, "tree": 10, "bollard": 8}


def test_new_structure_positions():
    k = _by_kind(Scenario())
    tree = k["tree"]
    np.testing.assert_allclose(np.sort(np.unique(tree[:, 0])), [-16, -8, 0, 8, 16])
    np.testing.assert_allclose(np.abs(tree[:, 1]), 14.0)  # the planted strips' centre line
    bol = k["bollard"]
    np.testing.assert_allclose(np.abs(bol[:, 0]), 20.35)
    np.testing.assert_allclose(np.sort(np.unique(bol[:, 1])), [-11, -6, 6, 11])
    rev = k["reveal"]
    long = np.abs(rev[:, 1]) > 14.0
    # just inside the walls' faces (14.35 and 20.85 m)
    np.testing.assert_allclose(np.abs(rev[long, 1]), 14.5 - 0.15 - 0.05 - 0.01)
    np.testing.assert_allclose(np.abs(rev[~long, 0]), 21.0 - 0.15 - 0.05 - 0.01)
    pipes = k["pole"][np.abs(k["pole"][:, 1]) > 14.0]
    np.testing.assert_allclose(np.sort(pipes[pipes[:, 1] > 0, 0]), [-12.6, -4.2, 4.2, 12.6])


@pytest.mark.parametrize("kind", [TREE, BOLLARD, REVEAL])
def test_new_structure_stays_off_the_aisle_and_the_bays(kind):
    lay = LotLayout()
    boxes = _by_kind(Scenario())[kind.name]
    half_len = lay.spots_per_row * lay.spot_width / 2  # bays span |x| <= 20, |y| <= 13.5
    # boxes are axis-aligned (heading 0 or pi/2): their x and y extents
    cos = np.abs(np.cos(boxes[:, 2]))
    ext_x = cos * boxes[:, 3] + (1 - cos) * boxes[:, 4]
    ext_y = (1 - cos) * boxes[:, 3] + cos * boxes[:, 4]
    outside_x = np.abs(boxes[:, 0]) - ext_x >= half_len
    outside_y = np.abs(boxes[:, 1]) - ext_y >= lay.half_depth
    assert np.all(outside_x | outside_y)


def test_open_lot_has_no_structure():
    boxes, kinds = structure(Scenario(layout=LotLayout(walls=False, furniture=False)))
    assert kinds == []
    walls_only = {k.name for k in structure(Scenario(layout=LotLayout(furniture=False)))[1]}
    assert walls_only == {"wall", "reveal"}  # a façade's reveals come with the wall
