"""Route.project / point_at / heading_at (scalar Python) equal a plain numpy reference, bit
for bit."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents import Route


def ref_project(r: Route, x: float, y: float) -> float:
    a, d, seg = r.points[:-1], np.diff(r.points, axis=0), np.hypot(*np.diff(r.points, axis=0).T)
    t = ((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / seg ** 2
    tc = np.clip(t, 0.0, 1.0)
    d2 = (x - a[:, 0] - tc * d[:, 0]) ** 2 + (y - a[:, 1] - tc * d[:, 1]) ** 2
    j = int(np.argmin(d2))
    if j == 0 and t[0] < 0:
        return float(t[0] * seg[0])
    if j == len(a) - 1 and t[j] > 1:
        return float(r.cum[j] + t[j] * seg[j])
    return float(r.cum[j] + tc[j] * seg[j])


def ref_point_at(r: Route, s: float) -> tuple[float, float]:
    d, seg = np.diff(r.points, axis=0), np.hypot(*np.diff(r.points, axis=0).T)
    j = int(np.clip(np.searchsorted(r.cum, s, side="right") - 1, 0, len(d) - 1))
    p = r.points[j] + (s - r.cum[j]) / seg[j] * d[j]
    return float(p[0]), float(p[1])


coords = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(coords, coords), min_size=2, max_size=8), coords, coords,
       st.floats(-10, 120))
def test_scalar_route_functions_equal_the_numpy_reference(points, x, y, s):
    try:
        r = Route(points)
    except ValueError:
        return
    assert r.project(x, y) == ref_project(r, x, y)
    assert r.point_at(s) == ref_point_at(r, s)
    d = np.diff(r.points, axis=0)
    j = int(np.clip(np.searchsorted(r.cum, s, side="right") - 1, 0, len(d) - 1))
    assert r.heading_at(s) == math.atan2(d[j, 1], d[j, 0])
