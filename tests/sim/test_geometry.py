from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import given
from hypothesis import strategies as st

from saferad.frames import wrap_angle
from sim.geometry import box_corners, box_distance, boxes_overlap, segment_hits_box


def _poly(cx, cy, h, a, b):
    return shapely.Polygon(box_corners(cx, cy, h, a, b))


def test_axis_aligned_overlap_by_hand():
    unit = (0.0, 0.0, 0.0, 1.0, 1.0)
    assert boxes_overlap(unit, (1.9, 0.0, 0.0, 1.0, 1.0))
    assert not boxes_overlap(unit, (2.1, 0.0, 0.0, 1.0, 1.0))
    # a square turned 45 degrees reaches sqrt(2) along x
    assert boxes_overlap((0.0, 0.0, math.pi / 4, 1.0, 1.0), (2.3, 0.0, 0.0, 1.0, 1.0))
    assert not boxes_overlap((0.0, 0.0, math.pi / 4, 1.0, 1.0), (2.5, 0.0, 0.0, 1.0, 1.0))


def test_overlap_and_distance_match_shapely_on_random_boxes():
    rng = np.random.default_rng(3)
    n = 1500
    b1 = (rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-4, 4, n),
          rng.uniform(0.1, 2.5, n), rng.uniform(0.1, 1.0, n))
    b2 = (rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-4, 4, n),
          rng.uniform(0.1, 2.5, n), rng.uniform(0.1, 1.0, n))
    mine = boxes_overlap(b1, b2)
    dist = box_distance(b1, b2)
    p1 = shapely.polygons(box_corners(*b1))
    p2 = shapely.polygons(box_corners(*b2))
    ref = shapely.intersects(p1, p2)
    assert 200 < ref.sum() < n - 200  # both outcomes well represented
    np.testing.assert_array_equal(mine, ref)
    np.testing.assert_allclose(dist, shapely.distance(p1, p2), atol=1e-9)


def test_segment_hits_box_matches_shapely():
    rng = np.random.default_rng(4)
    n = 1500
    box = (rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-4, 4, n),
           rng.uniform(0.2, 2.0, n), rng.uniform(0.2, 1.0, n))
    s = rng.uniform(-5, 5, (2, n))
    p = rng.uniform(-5, 5, (2, n))
    mine = segment_hits_box(s[0], s[1], p[0], p[1], box)
    lines = shapely.linestrings(np.stack([s.T, p.T], axis=1))
    ref = shapely.intersects(lines, shapely.polygons(box_corners(*box)))
    assert 200 < ref.sum() < n - 200
    np.testing.assert_array_equal(mine, ref)


def test_axis_parallel_segment():
    box = (0.0, 0.0, 0.0, 1.0, 1.0)
    assert segment_hits_box(-3.0, 0.5, 3.0, 0.5, box)
    assert not segment_hits_box(-3.0, 1.5, 3.0, 1.5, box)
    assert not segment_hits_box(-3.0, 0.5, -2.0, 0.5, box)  # stops short


@given(st.floats(-50, 50), st.floats(-50, 50), st.floats(-7, 7), st.floats(0.05, 3),
       st.floats(0.05, 3), st.floats(-10, 10), st.floats(-10, 10))
def test_overlap_is_symmetric_and_translation_invariant(x, y, h, a, b, tx, ty):
    b1 = (0.0, 0.0, 0.3, 1.0, 0.5)
    b2 = (x, y, h, a, b)
    assert boxes_overlap(b1, b2) == boxes_overlap(b2, b1)
    moved1 = (tx, ty, 0.3, 1.0, 0.5)
    moved2 = (x + tx, y + ty, h, a, b)
    d, dm = box_distance(b1, b2), box_distance(moved1, moved2)
    assert abs(d - dm) < 1e-6


@given(st.floats(-100, 100))
def test_wrap_angle_range(a):
    w = float(wrap_angle(a))
    assert -math.pi <= w < math.pi
    assert abs(math.sin(w) - math.sin(a)) < 1e-9 and abs(math.cos(w) - math.cos(a)) < 1e-9
