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

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centres (world, m) and birth cycles of all remembered regions."""
        return self._cx, self._cy, self._birth

    def set_state(self, cx: np.ndarray, cy: np.ndarray, birth: np.ndarray) -> None:
        """Replace all regions (as computed by a compiled pipeline cycle)."""
        self._cx, self._cy, self._birth = cx, cy, birth


@numba.njit(cache=True, nogil=True)
def inside_any(px, py, cx, cy, r):
    """Points within ``r`` (inclusive) of any centre ``(cx, cy)``; all world frame, m."""
    n = px.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    if cx.shape[0] == 0 or n == 0:
        return out
    order = np.argsort(cx, kind="mergesort")  # sorted by x: search [x - r_max, x + r_max]
    cx = cx[order]
    cy = cy[order]
    r = r[order]
    r_max = r.max()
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


@numba.njit(cache=True, nogil=True)
def active_regions(cx, cy, birth, radii, cycle):
    """Centres and radii of the regions of age 1..t_life in ``cycle``."""
    age = cycle - birth
    live = (age >= 1) & (age <= radii.shape[0])
    return cx[live], cy[live], radii[age[live] - 1]


@numba.njit(cache=True, nogil=True)
def next_regions(cx, cy, birth, new_x, new_y, cycle, lifetime):
    """Regions after ``cycle``: the survivors (age < t_life) and those born now."""
    keep = cycle - birth < lifetime
    m = new_x.shape[0]
    return (np.concatenate((cx[keep], new_x)), np.concatenate((cy[keep], new_y)),
            np.concatenate((birth[keep], np.full(m, cycle, dtype=birth.dtype))))
