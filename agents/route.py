"""A route for the ego's rear axle: a world-frame polyline, driven forward or in reverse."""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import Any

import numba
import numpy as np

from saferad.validation import float_array, require_finite


class Route:
    """Polyline ``points`` (M, 2), world frame, m; ``reverse`` when the ego drives it backwards.

    Consecutive duplicate points are dropped; at least two distinct points are needed.
    Beyond its ends the route extends along its first and last segments, so a lookahead
    point is always defined.
    """

    __slots__ = ("points", "reverse", "cum", "length", "_d", "_seg_len", "_scalar", "table")

    def __init__(self, points: Any, reverse: bool = False) -> None:
        pts = float_array("Route points", points, ndim=2)
        if pts.shape[1] != 2:
            raise ValueError(f"Route points must have shape (M, 2), got {pts.shape}")
        require_finite("Route points", pts)
        if pts.shape[0]:
            step = np.hypot(*np.diff(pts, axis=0).T)
            pts = pts[np.concatenate(([True], step > 1e-9))]
        if pts.shape[0] < 2:
            raise ValueError("Route needs at least two distinct points")
        self.points = pts
        self.reverse = bool(reverse)
        self._d = np.diff(pts, axis=0)
        self._seg_len = np.hypot(self._d[:, 0], self._d[:, 1])
        self.cum = np.concatenate(([0.0], np.cumsum(self._seg_len)))
        self.length = float(self.cum[-1])
        # the same numbers as Python floats (heading_at)
        self._scalar = (pts[:-1, 0].tolist(), pts[:-1, 1].tolist(), self._d[:, 0].tolist(),
                        self._d[:, 1].tolist(), self._seg_len.tolist(),
                        (self._seg_len ** 2).tolist(), self.cum.tolist())
        #: the same numbers for the compiled queries (a plan queries the route ~40 times a
        #: cycle), (7, M): segment starts x, y, segment vectors x, y, lengths, squared
        #: lengths, and the cumulative arc length (M entries, the last one the length)
        n = self._d.shape[0]
        self.table = np.zeros((7, n + 1))
        self.table[0, :n], self.table[1, :n] = pts[:-1, 0], pts[:-1, 1]
        self.table[2, :n], self.table[3, :n] = self._d[:, 0], self._d[:, 1]
        self.table[4, :n], self.table[5, :n] = self._seg_len, self._seg_len ** 2
        self.table[6] = self.cum

    def __repr__(self) -> str:
        return (f"Route(points={len(self.points)}, length={self.length:.1f} m, "
                f"reverse={self.reverse})")

    @classmethod
    def straight(cls, start: tuple[float, float], heading: float, length: float,
                 reverse: bool = False) -> Route:
        """A straight route from ``start`` along world ``heading`` (rad) for ``length`` m."""
        x, y = start
        return cls([[x, y], [x + length * math.cos(heading), y + length * math.sin(heading)]],
                   reverse=reverse)

    @property
    def direction(self) -> float:
        """+1 driving forward, -1 in reverse: the sign of the ego's speed on this route."""
        return -1.0 if self.reverse else 1.0

    def project(self, x: float, y: float) -> float:
        """Arc length (m) of the route point closest to ``(x, y)``."""
        return _project_kernel(self.table, float(x), float(y))

    def point_at(self, s: float) -> tuple[float, float]:
        """The route point at arc length ``s`` (m), extended beyond either end."""
        return _point_at_kernel(self.table, float(s))

    def heading_at(self, s: float) -> float:
        """Direction of the route (rad, world) at arc length ``s``."""
        _, _, dx, dy, _, _, cum = self._scalar
        j = min(max(bisect_right(cum, s) - 1, 0), len(dx) - 1)
        return math.atan2(dy[j], dx[j])


# compiled, on a route's ``table``: a plan queries the route ~40 times a cycle
# (tests/agents/test_route_scalar.py: bit for bit the numpy definition)

@numba.njit(cache=True, nogil=True)
def _project_kernel(tab, x, y):
    """:meth:`Route.project`: the closest point of the segments (the first of equal
    distances, as numpy's argmin), measured along the extended end segments before the
    start and past the end."""
    n = tab.shape[1] - 1
    best, j, tj = math.inf, 0, 0.0
    t0 = 0.0
    for k in range(n):
        ex, ey = x - tab[0, k], y - tab[1, k]
        t = (ex * tab[2, k] + ey * tab[3, k]) / tab[5, k]
        if k == 0:
            t0 = t
        tc = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
        qx, qy = ex - tc * tab[2, k], ey - tc * tab[3, k]
        d2 = qx * qx + qy * qy
        if d2 < best:
            best, j, tj = d2, k, t
    if j == 0 and t0 < 0:
        return t0 * tab[4, 0]
    if j == n - 1 and tj > 1:
        return tab[6, j] + tj * tab[4, j]
    tc = 0.0 if 0.0 > tj else tj  # min(max(tj, 0.0), 1.0), as the builtins pick
    tc = 1.0 if 1.0 < tc else tc
    return tab[6, j] + tc * tab[4, j]


@numba.njit(cache=True, nogil=True)
def _point_at_kernel(tab, s):
    """:meth:`Route.point_at`: the segment ``bisect_right(cum, s) - 1`` (clipped to the
    segments; the bisection itself, so NaN goes where bisect puts it), then along it."""
    n = tab.shape[1] - 1
    lo, hi = 0, n + 1
    while lo < hi:
        mid = (lo + hi) // 2
        if s < tab[6, mid]:
            hi = mid
        else:
            lo = mid + 1
    j = lo - 1
    j = 0 if j < 0 else n - 1 if j > n - 1 else j
    u = (s - tab[6, j]) / tab[4, j]
    return tab[0, j] + u * tab[2, j], tab[1, j] + u * tab[3, j]
