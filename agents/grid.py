"""An ego-compensated occupancy grid of static radar points: the AEB's static world model.

The perception's cascade drops static points by design (SPEC 6), so nothing of a standing
pedestrian or a parked obstacle reaches the clusters. This grid accumulates exactly those
points -- the in-box points the cascade removed *only* because they were static
(``saferad.CycleResult.static_removed``) -- in the world frame, so ego motion is compensated
by construction. Evidence per cell is in log-odds: a cycle with at least one point in the
cell adds ``hit`` (OctoMap's hit probability 0.7 gives +0.85) and counts one more hit cycle;
every cycle without one takes ``leak / hits`` away, never below 0 (unknown: radar free space
is unreliable, so no cell is ever believed free), and the value is clamped at ``clamp``
(OctoMap +3.5). A cell is occupied at ``occupied`` log-odds (2.2: three hit cycles; two, the
research note's 1.5, let ground patches inside SAFERad's regions brake the ego on benign
drives).
Forgetting slows with support: a clutter point or the trail of a walker (one to three hit
cycles) fades within a second, an obstacle seen over many cycles stays remembered while the
ego closes in on it -- where a small target's returns fall below the stack's RCS threshold
and stop arriving. The leak is evaluated lazily from each cell's last hit, so a cycle costs
O(points), not O(cells).

Storage is a dense, world-aligned window of ``size`` m square around the ego, re-centred by
whole cells (never resampled) when the ego has moved a quarter of it away. Defaults: research
note ``shared/research/aeb-tracking.md`` section 3 and 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from saferad._validation import positive_float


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
        Log-odds removed by a cycle without one, divided by the cell's hit cycles (the
        research note's weak miss for a cell hit once).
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
        if not x.size:
            self.cycle += 1
            return
        i = np.floor(x / p.cell).astype(np.int64) - self._i0
        j = np.floor(y / p.cell).astype(np.int64) - self._j0
        ok = (i >= 0) & (i < self.n) & (j >= 0) & (j < self.n)
        flat = np.unique(i[ok] * self.n + j[ok])
        l_flat, last_flat = self._l.reshape(-1), self._last.reshape(-1)
        hits_flat = self._hits.reshape(-1)
        now = self.eval(flat)  # after the cycles without a hit since the last one
        self.cycle += 1
        hits_flat[flat] = np.where(last_flat[flat] > 0, hits_flat[flat] + 1, 1)
        l_flat[flat] = np.minimum(now + p.hit, p.clamp)
        last_flat[flat] = self.cycle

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
        win = (slice(a0, a1 + 1), slice(b0, b1 + 1))
        sub_age = self.cycle - self._last[win]
        occ = (self._l[win] - p.leak / self._hits[win] ** 2 * sub_age) >= p.occupied
        ii, jj = np.nonzero(occ)
        gi, gj = ii + a0 + self._i0, jj + b0 + self._j0
        return (gi + 0.5) * p.cell, (gj + 0.5) * p.cell, np.stack([gi, gj], 1)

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
