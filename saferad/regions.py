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
    """Points within ``r`` (inclusive) of any centre ``(cx, cy)``; all world frame, m.

    Centres are binned in square cells of the largest radius, so a point tests only the
    centres of its 3x3 cells; a very sparse set (cell table too large) is searched in a
    strip sorted by x instead. Both apply the same test, ``dx^2 + dy^2 <= r^2``.
    """
    n = px.shape[0]
    m = cx.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    if m == 0 or n == 0:
        return out
    r_max = r.max()
    cell = max(r_max, 1e-3) * (1.0 + 1e-6)  # a margin over rounding: neighbours stay adjacent
    x0, y0 = cx.min(), cy.min()
    nx = int((cx.max() - x0) / cell) + 1
    ny = int((cy.max() - y0) / cell) + 1
    if nx * ny <= max(1 << 16, 16 * m):  # dense cell table, counting sort of the centres
        start = np.zeros(nx * ny + 1, dtype=np.int64)
        key = np.empty(m, dtype=np.int64)
        for j in range(m):
            key[j] = int((cx[j] - x0) / cell) * ny + int((cy[j] - y0) / cell)
            start[key[j] + 1] += 1
        for k in range(nx * ny):
            start[k + 1] += start[k]
        fill = start.copy()
        members = np.empty(m, dtype=np.int64)
        for j in range(m):
            members[fill[key[j]]] = j
            fill[key[j]] += 1
        for i in range(n):
            fx = (px[i] - x0) / cell
            fy = (py[i] - y0) / cell
            if fx < -1.0 or fy < -1.0 or fx >= nx + 1.0 or fy >= ny + 1.0:
                continue  # farther than one cell from every centre
            gx = int(np.floor(fx))
            gy = int(np.floor(fy))
            hit = False
            for ix in range(max(gx - 1, 0), min(gx + 2, nx)):
                for iy in range(max(gy - 1, 0), min(gy + 2, ny)):
                    k = ix * ny + iy
                    for q in range(start[k], start[k + 1]):
                        j = members[q]
                        ex = px[i] - cx[j]
                        ey = py[i] - cy[j]
                        if ex * ex + ey * ey <= r[j] * r[j]:
                            hit = True
                            break
                    if hit:
                        break
                if hit:
                    break
            out[i] = hit
        return out
    order = np.argsort(cx, kind="mergesort")  # sparse: sorted by x, search [x - r, x + r]
    cx = cx[order]
    cy = cy[order]
    r = r[order]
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
