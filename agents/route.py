"""A route for the ego's rear axle: a world-frame polyline, driven forward or in reverse."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from saferad.validation import float_array, require_finite


class Route:
    """Polyline ``points`` (M, 2), world frame, m; ``reverse`` when the ego drives it backwards.

    Consecutive duplicate points are dropped; at least two distinct points are needed.
    Beyond its ends the route extends along its first and last segments, so a lookahead
    point is always defined.
    """

    __slots__ = ("points", "reverse", "cum", "length", "_d", "_seg_len")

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
        a = self.points[:-1]
        t = ((x - a[:, 0]) * self._d[:, 0] + (y - a[:, 1]) * self._d[:, 1]) / self._seg_len**2
        tc = np.clip(t, 0.0, 1.0)
        d2 = (x - a[:, 0] - tc * self._d[:, 0]) ** 2 + (y - a[:, 1] - tc * self._d[:, 1]) ** 2
        j = int(np.argmin(d2))
        # before the start / past the end: measure along the extended end segments
        if j == 0 and t[0] < 0:
            return float(t[0] * self._seg_len[0])
        if j == len(a) - 1 and t[j] > 1:
            return float(self.cum[j] + t[j] * self._seg_len[j])
        return float(self.cum[j] + tc[j] * self._seg_len[j])

    def point_at(self, s: float) -> tuple[float, float]:
        """The route point at arc length ``s`` (m), extended beyond either end."""
        j = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self._d) - 1))
        u = (s - self.cum[j]) / self._seg_len[j]
        p = self.points[j] + u * self._d[j]
        return float(p[0]), float(p[1])

    def heading_at(self, s: float) -> float:
        """Direction of the route (rad, world) at arc length ``s``."""
        j = int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self._d) - 1))
        return math.atan2(self._d[j, 1], self._d[j, 0])
