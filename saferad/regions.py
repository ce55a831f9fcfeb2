"""Posteriori criticality regions (SPEC 7): world-fixed discs that grow for t_life cycles.

A region is born at cycle ``t`` at the world position of a critical point. In cycle
``t' = t + k`` (``k = 1 .. t_life``) it covers the disc of radius ``radii[k-1]`` (inclusive);
after its last active cycle it is dropped. Centres live in the world frame, so ego motion is
compensated by transforming each cycle's points into the world before the test.
"""

from __future__ import annotations

import numba
import numpy as np


class RegionMemory:
    """The regions alive across pipeline cycles; cycles are counted in steps, not seconds."""

    __slots__ = ("radii", "_cx", "_cy", "_birth")

    def __init__(self, radii: tuple[float, ...]) -> None:
        self.radii = np.asarray(radii, dtype=np.float64)
        self.clear()

    def clear(self) -> None:
        self._cx = np.empty(0)
        self._cy = np.empty(0)
        self._birth = np.empty(0, dtype=np.int64)

    def __len__(self) -> int:
        return self._birth.shape[0]

    @property
    def lifetime(self) -> int:
        return self.radii.shape[0]

    def active(self, cycle: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centres (world, m) and radii (m) of the regions active in ``cycle``."""
        age = cycle - self._birth
        live = (age >= 1) & (age <= self.lifetime)
        return self._cx[live], self._cy[live], self.radii[age[live] - 1]

    def membership(self, wx: np.ndarray, wy: np.ndarray, cycle: int) -> np.ndarray:
        """Boolean mask: which world points lie inside a region active in ``cycle``."""
        cx, cy, r = self.active(cycle)
        if cx.shape[0] == 0 or wx.shape[0] == 0:
            return np.zeros(wx.shape[0], dtype=bool)
        order = np.argsort(cx, kind="stable")
        return _inside_any(wx, wy, cx[order], cy[order], r[order], float(r.max()))

    def add(self, wx: np.ndarray, wy: np.ndarray, cycle: int) -> None:
        """Regions born in ``cycle`` at world positions ``(wx, wy)``."""
        if wx.shape[0]:
            self._cx = np.concatenate((self._cx, wx))
            self._cy = np.concatenate((self._cy, wy))
            self._birth = np.concatenate((self._birth, np.full(wx.shape[0], cycle)))

    def expire(self, cycle: int) -> None:
        """Drop regions whose age has reached t_life at the end of ``cycle``."""
        keep = cycle - self._birth < self.lifetime
        if not keep.all():
            self._cx, self._cy, self._birth = self._cx[keep], self._cy[keep], self._birth[keep]


@numba.njit(cache=True, nogil=True)
def _inside_any(px, py, cx, cy, r, r_max):
    """Points within ``r`` of a centre; centres sorted by x, searched in [x - r_max, x + r_max]."""
    n = px.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        lo = np.searchsorted(cx, px[i] - r_max)
        hi = np.searchsorted(cx, px[i] + r_max, side="right")
        for j in range(lo, hi):
            ex = px[i] - cx[j]
            ey = py[i] - cy[j]
            if ex * ex + ey * ey <= r[j] * r[j]:
                out[i] = True
                break
    return out
