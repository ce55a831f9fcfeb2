"""An ego-compensated occupancy grid of static radar points: the AEB's static world model.

The perception's cascade drops static points by design (SPEC 6), so nothing of a standing
pedestrian or a parked obstacle reaches the clusters. This grid accumulates exactly those
points -- the in-box points the cascade removed *only* because they were static
(``saferad.CycleResult.static_removed``) -- in the world frame, so ego motion is compensated
by construction. Evidence per cell is in log-odds: a cycle with at least one point in the
cell adds ``hit`` (OctoMap's hit probability 0.7 gives +0.85) and counts one more hit cycle;
every cycle without one takes ``leak / hits**2`` away, never below 0 (unknown: radar free space
is unreliable, so no cell is ever believed free), and the value is clamped at ``clamp``
(OctoMap +3.5). A cell is occupied at ``occupied`` log-odds (2.2: three hit cycles; two, the
research note's 1.5, let ground patches inside SAFERad's regions brake the ego on benign
drives).
Forgetting slows with support: a clutter point or the trail of a walker (one to three hit
cycles) fades within about a second, an obstacle seen over many cycles stays remembered for
tens of seconds while the ego closes in on it or waits in front of it -- where a small
target's returns fall below the stack's RCS threshold and stop arriving. The leak is
evaluated lazily from each cell's last hit, so a cycle costs O(points), not O(cells).

Storage is a dense, world-aligned window of ``size`` m square around the ego, re-centred by
whole cells (never resampled) when the ego has moved a quarter of it away. Defaults: research
note ``shared/research/aeb-tracking.md`` section 3 and 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from saferad.validation import positive_float


@dataclass(frozen=True)
class GridParams:
    """Parameters of :class:`OccupancyGrid`.

    Parameters
    ----------
    cell : float, default 0.2
        Cell side, m (below a child's 0.30 m width).
    size : float, default 64.0
        Side of the stored window, m (covers the perception box of +-20 x +-10 m at any
        heading).
    hit : float, default 0.85
        Log-odds added by a cycle with a point in the cell.
    leak : float, default 0.2
        Log-odds removed by a cycle without one, divided by the square of the cell's hit
        cycles (the research note's weak miss for a cell hit once).
    clamp : float, default 3.5
        Largest log-odds of a cell.
    occupied : float, default 2.2
        A cell is occupied from this log-odds on (p >= 0.9, three hit cycles in a row).
    """

    cell: float = 0.2
    size: float = 64.0
    hit: float = 0.85
    leak: float = 0.2
    clamp: float = 3.5
    occupied: float = 2.2

    def __post_init__(self) -> None:
        for name in ("cell", "size", "hit", "clamp", "occupied"):
            positive_float(name, getattr(self, name))
        positive_float("leak", self.leak, allow_zero=True)
        if self.size < 10 * self.cell:
            raise ValueError(f"size must be at least 10 cells, got {self.size} m")
        if self.occupied > self.clamp:
            raise ValueError(f"occupied ({self.occupied}) must be <= clamp ({self.clamp})")


class OccupancyGrid:
    """Static-point evidence in the world frame (module doc)."""

    def __init__(self, params: GridParams | None = None) -> None:
        self.params = params or GridParams()
        if not isinstance(self.params, GridParams):
            raise TypeError("params must be GridParams")
        self.n = int(math.ceil(self.params.size / self.params.cell))
        self.reset()

    def reset(self) -> None:
        self._l = np.zeros((self.n, self.n), np.float32)  # log-odds at the last hit
        self._last = np.zeros((self.n, self.n), np.int32)  # cycle of the last hit
        self._hits = np.ones((self.n, self.n), np.float32)  # hit cycles (1 before the first)
        self._i0 = self._j0 = None  # world cell index of the window's first row / column
        self.cycle = 0

    def _recentre(self, x: float, y: float) -> None:
        c, n = self.params.cell, self.n
        ci, cj = int(math.floor(x / c)), int(math.floor(y / c))
        if self._i0 is None:
            self._i0, self._j0 = ci - n // 2, cj - n // 2
            return
        di, dj = ci - n // 2 - self._i0, cj - n // 2 - self._j0
        if max(abs(di), abs(dj)) < n // 4:
            return
        self._i0 += di
        self._j0 += dj
        if max(abs(di), abs(dj)) >= n:  # nothing of the old window is kept
            self._l[:], self._last[:], self._hits[:] = 0.0, 0, 1.0
            return
        l_new, last_new = np.zeros_like(self._l), np.zeros_like(self._last)
        hits_new = np.ones_like(self._hits)
        src = (slice(max(di, 0), n + min(di, 0)), slice(max(dj, 0), n + min(dj, 0)))
        dst = (slice(max(-di, 0), n + min(-di, 0)), slice(max(-dj, 0), n + min(-dj, 0)))
        l_new[dst], last_new[dst], hits_new[dst] = self._l[src], self._last[src], \
            self._hits[src]
        self._l, self._last, self._hits = l_new, last_new, hits_new

    def update(self, x: np.ndarray, y: np.ndarray, ego_xy: tuple[float, float]) -> None:
        """One cycle: static points at world ``x, y`` (m, shape (k,)); ``ego_xy`` keeps the
        window around the ego."""
        p = self.params
        self._recentre(*ego_xy)
        if x.size:
            _update_kernel(self._l, self._last, self._hits, x, y, p.cell, self._i0, self._j0,
                           self.cycle, p.leak, p.hit, p.clamp)
        self.cycle += 1

    def eval(self, flat: np.ndarray) -> np.ndarray:
        """Log-odds now of the window cells with flat indices ``flat``."""
        p = self.params
        age = self.cycle - self._last.reshape(-1)[flat]
        leak = p.leak / self._hits.reshape(-1)[flat] ** 2
        return np.maximum(self._l.reshape(-1)[flat] - leak * age, 0.0)

    def occupied_cells(self, x0: float, x1: float, y0: float, y1: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Occupied cells whose centres lie in the world box ``[x0, x1] x [y0, y1]``:
        centre ``x, y`` (world, m) and world cell index ``(i, j)`` as an (k, 2) array."""
        p = self.params
        if self._i0 is None:
            z = np.empty(0)
            return z, z, np.empty((0, 2), np.int64)
        a0 = max(int(math.floor(x0 / p.cell)) - self._i0, 0)
        a1 = min(int(math.ceil(x1 / p.cell)) - self._i0, self.n - 1)
        b0 = max(int(math.floor(y0 / p.cell)) - self._j0, 0)
        b1 = min(int(math.ceil(y1 / p.cell)) - self._j0, self.n - 1)
        if a1 < a0 or b1 < b0:
            z = np.empty(0)
            return z, z, np.empty((0, 2), np.int64)
        ij = _occupied_kernel(self._l, self._last, self._hits, a0, a1, b0, b1, self.cycle,
                              p.leak, p.occupied)
        ij[:, 0] += self._i0
        ij[:, 1] += self._j0
        return (ij[:, 0] + 0.5) * p.cell, (ij[:, 1] + 0.5) * p.cell, ij

    def log_odds(self, x: float, y: float) -> float:
        """Log-odds now of the cell holding world point ``(x, y)`` (0 outside the window)."""
        p = self.params
        if self._i0 is None:
            return 0.0
        i = int(math.floor(x / p.cell)) - self._i0
        j = int(math.floor(y / p.cell)) - self._j0
        if not (0 <= i < self.n and 0 <= j < self.n):
            return 0.0
        return float(self.eval(np.array([i * self.n + j]))[0])


# -- kernels: the arithmetic of numpy's float32 storage / float64 evaluation, cell by cell --
@numba.njit(cache=True, nogil=True)
def _now(l_old, last, hits, cycle, leak):
    """Log-odds at ``cycle`` of a cell last hit at ``last`` (float64)."""
    lk = np.float32(leak) / (hits * hits)  # float32, as numpy's weak-scalar division
    v = np.float64(l_old) - np.float64(lk) * np.float64(cycle - last)
    return v if v > 0.0 else 0.0


@numba.njit(cache=True, nogil=True)
def _update_kernel(lo, last, hits, x, y, cell, i0, j0, cycle, leak, hit, clamp):
    """Hit every window cell holding a point once, in place; ``cycle`` is the cycle before
    this one (the leak runs up to it), the hit is stamped ``cycle + 1``."""
    n = lo.shape[0]
    for k in range(x.shape[0]):
        i = int(np.floor(x[k] / cell)) - i0
        j = int(np.floor(y[k] / cell)) - j0
        if i < 0 or i >= n or j < 0 or j >= n or last[i, j] == cycle + 1:
            continue
        v = _now(lo[i, j], last[i, j], hits[i, j], cycle, leak) + hit
        hits[i, j] = hits[i, j] + np.float32(1.0) if last[i, j] > 0 else np.float32(1.0)
        lo[i, j] = np.float32(v if v < clamp else clamp)
        last[i, j] = cycle + 1


@numba.njit(cache=True, nogil=True)
def _occupied_kernel(lo, last, hits, a0, a1, b0, b1, cycle, leak, occupied):
    """Window indices (k, 2) of the occupied cells in rows a0..a1, columns b0..b1."""
    out = np.empty(((a1 - a0 + 1) * (b1 - b0 + 1), 2), np.int64)
    k = 0
    for i in range(a0, a1 + 1):
        for j in range(b0, b1 + 1):
            if lo[i, j] <= 0.0:
                continue
            lk = np.float32(leak) / (hits[i, j] * hits[i, j])
            if np.float64(lo[i, j]) - np.float64(lk) * np.float64(cycle - last[i, j]) \
                    >= occupied:
                out[k, 0], out[k, 1] = i, j
                k += 1
    return out[:k]
