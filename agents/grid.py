"""An ego-compensated occupancy grid of static radar points: the AEB's static world model.

The perception's cascade drops static points by design (SPEC 6), so nothing of a standing
pedestrian or a parked obstacle reaches the clusters. This grid accumulates exactly those
points -- the in-box points static by Doppler that pass the stack's other criteria, which a
cascade removed *only* because they were static (``saferad.CycleResult.static_points``; a
stack without a static criterion, or whose regions lift it, keeps them in its clusters and
hands them here too) -- in the world frame, so ego motion is compensated by construction.

**Inverse sensor model.** Each cell is a binary Bayes filter in log-odds (OctoMap): a cycle
with at least one static point in the cell adds ``hit`` (p 0.7: +0.85), a cycle without one
adds ``-miss`` (p 0.4: -0.405), the value clamped to ``[floor, clamp]`` (OctoMap -2 / +3.5).
A cell is *unknown* (log-odds 0) until its first return; from then on it is in view, and
every cycle without a return in it is evidence that it is empty (the radar sees the whole
perception box every cycle; a cell that leaves the stored window is forgotten). The misses
are what keeps random clutter from accumulating: a cell hit with probability ``p`` per cycle
drifts by ``p hit - (1 - p) miss``, negative below ``p = miss / (hit + miss) = 0.32``, while a
persistent obstacle's cells are hit in most cycles (a standing pedestrian's best cell in
68 % at ``rcs@-10``, measured). A cell becomes occupied at ``occupied`` log-odds (3.0,
p >= 0.95: four net hit cycles from unknown -- two, the research note's 1.5, let a patch of
ground clutter inside a SAFERad region lift brake the ego on benign drives) and stays
occupied down to ``release`` (hysteresis); ``python -m scenarios.aeb_calibration`` measures
the clutter and target rates. Points weaker than ``min_rcs`` are no evidence. Where the
radar cannot judge a small target -- within ``blind_range`` of the ego's footprint, where a
standing pedestrian's returns fade -- a cell takes no evidence either way and keeps its
value (what cannot be seen is kept, not cleared). The filter is evaluated lazily from each
cell's last update, so a cycle costs O(points + blind-zone cells), not O(cells).

Storage is a dense, world-aligned window of ``size`` m square around the ego, re-centred by
whole cells (never resampled) when the ego has moved a quarter of it away. Defaults: research
note ``shared/research/aeb-tracking.md`` sections 3 and 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from saferad.validation import positive_float

_NEVER = -1  # ``last`` of a cell without a return yet: unknown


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
        Log-odds added by a cycle with a point in the cell (OctoMap, p 0.7).
    miss : float, default 0.405
        Log-odds removed by a cycle without one once the cell is in view (OctoMap, p 0.4).
    floor, clamp : float, default -2.0, 3.5
        Smallest and largest log-odds of a cell (OctoMap's p 0.12 / 0.97).
    occupied : float, default 3.0
        A cell becomes occupied from this log-odds on (p >= 0.95; module doc).
    release : float, default 0.0
        An occupied cell stays occupied until its log-odds fall below this (hysteresis;
        OctoMap's occupancy threshold p 0.5: occupied while the evidence favours it), so a
        persistent target's cell does not drop out with a run of missed cycles (a
        low-RCS pedestrian returns in a third of the cycles).
    blind_range : float, default 3.0
        Cells within this distance of the ego's footprint (a rectangle) take no evidence
        either way -- their points are dropped and they get no misses -- so the grid keeps
        what it knew when they came that close. A standing pedestrian's returns fade there
        (elevation): measured per cycle 0.80 beyond 3 m gap, 0.70 at 2-3 m, 0.58 at
        1.5-2 m, 0.28 at 1-1.5 m -- below the break-even ``miss / (hit + miss)`` = 0.32
        (``python -m scenarios.aeb_calibration``); per cell it is lower still. At 2.0 /
        2.5 / 3.0 m, 6 / 0 / 0 of 24 ``stationary_ped`` drives (rcs@-10 and saferad@-10,
        10 and 20 km/h, seeds 0-5) ended in contact; 3.0 keeps a margin. The cost: an
        obstacle first seen inside this range (one that walked in and stopped) is the
        tracker's alone.
    min_rcs : float, default -15.0
        Points weaker than this (dBsm) are no evidence: the smallest obstacle the static
        path must stop for is a child, whose RCS the lot draws from -15 dBsm up
        (``sim.actors.CHILD``); SAFERad's region lifts pass weaker returns, mostly ground.
    """

    cell: float = 0.2
    size: float = 64.0
    hit: float = 0.85
    miss: float = 0.405
    floor: float = -2.0
    clamp: float = 3.5
    occupied: float = 3.0
    release: float = 0.0
    blind_range: float = 3.0
    min_rcs: float = -15.0

    def __post_init__(self) -> None:
        for name in ("cell", "size", "hit", "clamp", "occupied"):
            positive_float(name, getattr(self, name))
        positive_float("release", self.release, allow_zero=True)
        positive_float("miss", self.miss, allow_zero=True)
        positive_float("blind_range", self.blind_range, allow_zero=True)
        if not isinstance(self.floor, (int, float)) or isinstance(self.floor, bool):
            raise TypeError(f"floor must be a real number, got {self.floor!r}")
        if not -math.inf < self.floor <= 0.0:
            raise ValueError(f"floor must be finite and <= 0, got {self.floor}")
        if self.size < 10 * self.cell:
            raise ValueError(f"size must be at least 10 cells, got {self.size} m")
        if not isinstance(self.min_rcs, (int, float)) or isinstance(self.min_rcs, bool):
            raise TypeError(f"min_rcs must be a real number, got {self.min_rcs!r}")
        if not math.isfinite(self.min_rcs):
            raise ValueError(f"min_rcs must be finite, got {self.min_rcs}")
        if self.occupied > self.clamp:
            raise ValueError(f"occupied ({self.occupied}) must be <= clamp ({self.clamp})")
        if self.release > self.occupied:
            raise ValueError(f"release ({self.release}) must be <= occupied "
                             f"({self.occupied})")


class OccupancyGrid:
    """Static-point evidence in the world frame (module doc)."""

    def __init__(self, params: GridParams | None = None) -> None:
        self.params = params or GridParams()
        if not isinstance(self.params, GridParams):
            raise TypeError("params must be GridParams")
        self.n = int(math.ceil(self.params.size / self.params.cell))
        self.reset()

    def reset(self) -> None:
        self._l = np.zeros((self.n, self.n))  # log-odds just after the last hit
        self._last = np.full((self.n, self.n), _NEVER, np.int64)  # cycle of the last hit
        self._occ = np.zeros((self.n, self.n), np.bool_)  # occupied just after it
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
        l_new, last_new = np.zeros_like(self._l), np.full_like(self._last, _NEVER)
        occ_new = np.zeros_like(self._occ)
        if max(abs(di), abs(dj)) < n:  # part of the old window is kept
            src = (slice(max(di, 0), n + min(di, 0)), slice(max(dj, 0), n + min(dj, 0)))
            dst = (slice(max(-di, 0), n + min(-di, 0)), slice(max(-dj, 0), n + min(-dj, 0)))
            l_new[dst], last_new[dst] = self._l[src], self._last[src]
            occ_new[dst] = self._occ[src]
        self._l, self._last, self._occ = l_new, last_new, occ_new

    def update(self, x: np.ndarray, y: np.ndarray, ego_xy: tuple[float, float],
               rcs: np.ndarray | None = None,
               footprint: tuple[float, float, float, float, float, float, float] | None = None
               ) -> None:
        """One cycle: static points at world ``x, y`` (m, shape (k,)) of RCS ``rcs`` (dBsm;
        None: all strong enough); ``ego_xy`` keeps the window around the ego.
        ``footprint`` ``(x, y, yaw, x_lo, x_hi, y_lo, y_hi)``: the ego's pose (world) and
        footprint rectangle in its frame (m); the rectangle grown by ``blind_range`` is
        the blind zone (class doc). None: no blind zone."""
        p = self.params
        self._recentre(*ego_xy)
        self.cycle += 1
        if rcs is not None and x.size:
            keep = rcs >= p.min_rcs
            x, y = x[keep], y[keep]
        if footprint is not None and p.blind_range > 0:
            ex, ey, yaw, x_lo, x_hi, y_lo, y_hi = footprint
            r = p.blind_range
            # the blind zone, then the points outside it: one compiled call
            _blind_update_kernel(self._l, self._last, self._occ, x, y, p.cell, self._i0,
                                 self._j0, self.cycle, p.hit, p.miss, p.floor, p.clamp,
                                 p.occupied, p.release, ex, ey, math.cos(yaw), math.sin(yaw),
                                 x_lo - r, x_hi + r, y_lo - r, y_hi + r)
            return
        if x.size:
            _update_kernel(self._l, self._last, self._occ, x, y, p.cell, self._i0,
                           self._j0, self.cycle, p.hit, p.miss, p.floor, p.clamp,
                           p.occupied, p.release)

    def eval(self, flat: np.ndarray) -> np.ndarray:
        """Log-odds now of the window cells with flat indices ``flat``."""
        p = self.params
        last = self._last.reshape(-1)[flat]
        now = np.maximum(self._l.reshape(-1)[flat] - p.miss * (self.cycle - last), p.floor)
        return np.where(last == _NEVER, 0.0, now)

    def occupied_cells(self, x0: float, x1: float, y0: float, y1: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Occupied cells whose centres lie in the world box ``[x0, x1] x [y0, y1]``:
        centre ``x, y`` (world, m) and world cell index ``(i, j)`` as an (k, 2) array."""
        p = self.params
        if self._i0 is None:
            z = np.empty(0)
            return z, z, np.empty((0, 2), np.int64)
        return _occupied_box_kernel(self._l, self._last, self._occ, x0, x1, y0, y1, p.cell,
                                    self._i0, self._j0, self.cycle, p.miss, p.floor,
                                    p.release)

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


# -- kernels ---------------------------------------------------------------------------------
@numba.njit(cache=True, nogil=True)
def _update_kernel(lo, last, occ, x, y, cell, i0, j0, cycle, hit, miss, floor, clamp,
                   occupied, release):
    """Hit every window cell holding a point once in ``cycle``, in place: the misses of the
    cycles in between first (none for an unknown cell), then the hit, clamped; the cell is
    occupied if it was and stayed at ``release`` or more, or reaches ``occupied``."""
    n = lo.shape[0]
    for k in range(x.shape[0]):
        i = int(np.floor(x[k] / cell)) - i0
        j = int(np.floor(y[k] / cell)) - j0
        if i < 0 or i >= n or j < 0 or j >= n or last[i, j] == cycle:
            continue
        v, was = 0.0, False
        if last[i, j] != -1:
            v = max(lo[i, j] - miss * (cycle - 1 - last[i, j]), floor)
            was = occ[i, j] and v >= release
        v = min(v + hit, clamp)
        lo[i, j] = v
        occ[i, j] = was or v >= occupied
        last[i, j] = cycle


@numba.njit(cache=True, nogil=True)
def _outside(x, y, ex, ey, c, s, x0, x1, y0, y1):
    """Which points (world) lie outside the rectangle ``[x0, x1] x [y0, y1]`` of the frame
    at ``(ex, ey)`` with heading ``(c, s)``."""
    keep = np.empty(x.shape[0], np.bool_)
    for k in range(x.shape[0]):
        dx, dy = x[k] - ex, y[k] - ey
        u, v = c * dx + s * dy, -s * dx + c * dy
        keep[k] = not (x0 <= u <= x1 and y0 <= v <= y1)
    return keep


@numba.njit(cache=True, nogil=True)
def _freeze_kernel(lo, last, occ, cell, i0, j0, cycle, miss, floor, release, ex, ey, c, s,
                   x0, x1, y0, y1):
    """Cells whose centres lie in the rectangle (as :func:`_outside`) take no miss in
    ``cycle``: their misses up to the cycle before are applied and they are stamped
    ``cycle``, so their value now is what it was then."""
    n = lo.shape[0]
    # bounding box of the rectangle's corners, in window indices
    bx0 = by0 = np.inf
    bx1 = by1 = -np.inf
    for u, v in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
        px, py = ex + c * u - s * v, ey + s * u + c * v
        bx0, bx1 = min(bx0, px), max(bx1, px)
        by0, by1 = min(by0, py), max(by1, py)
    a0 = max(int(np.floor(bx0 / cell)) - i0, 0)
    a1 = min(int(np.floor(bx1 / cell)) - i0, n - 1)
    b0 = max(int(np.floor(by0 / cell)) - j0, 0)
    b1 = min(int(np.floor(by1 / cell)) - j0, n - 1)
    for i in range(a0, a1 + 1):
        for j in range(b0, b1 + 1):
            if last[i, j] == -1 or last[i, j] == cycle:
                continue
            dx, dy = (i + i0 + 0.5) * cell - ex, (j + j0 + 0.5) * cell - ey
            u, v = c * dx + s * dy, -s * dx + c * dy
            if x0 <= u <= x1 and y0 <= v <= y1:
                lo[i, j] = max(lo[i, j] - miss * (cycle - 1 - last[i, j]), floor)
                occ[i, j] = occ[i, j] and lo[i, j] >= release
                last[i, j] = cycle


@numba.njit(cache=True, nogil=True)
def _occupied_box_kernel(lo, last, occ, x0, x1, y0, y1, cell, i0, j0, cycle, miss, floor,
                         release):
    """:meth:`OccupancyGrid.occupied_cells` of the window whose first row and column are
    world cells ``i0, j0``: centres ``x, y`` (world, m) and world indices (k, 2)."""
    n = lo.shape[0]
    a0 = max(int(math.floor(x0 / cell)) - i0, 0)
    a1 = min(int(math.ceil(x1 / cell)) - i0, n - 1)
    b0 = max(int(math.floor(y0 / cell)) - j0, 0)
    b1 = min(int(math.ceil(y1 / cell)) - j0, n - 1)
    if a1 < a0 or b1 < b0:
        return np.empty(0), np.empty(0), np.empty((0, 2), np.int64)
    ij = _occupied_kernel(lo, last, occ, a0, a1, b0, b1, cycle, miss, floor, release)
    k = ij.shape[0]
    cx, cy = np.empty(k), np.empty(k)
    for m in range(k):
        ij[m, 0] += i0
        ij[m, 1] += j0
        cx[m] = (ij[m, 0] + 0.5) * cell
        cy[m] = (ij[m, 1] + 0.5) * cell
    return cx, cy, ij


@numba.njit(cache=True, nogil=True)
def _blind_update_kernel(lo, last, occ, x, y, cell, i0, j0, cycle, hit, miss, floor, clamp,
                         occupied, release, ex, ey, c, s, x0, x1, y0, y1):
    """A cycle with a blind zone: :func:`_freeze_kernel` of the rectangle (as
    :func:`_outside`), then :func:`_update_kernel` with the points outside it."""
    if x.shape[0]:
        out = _outside(x, y, ex, ey, c, s, x0, x1, y0, y1)
        x, y = x[out], y[out]
    _freeze_kernel(lo, last, occ, cell, i0, j0, cycle, miss, floor, release, ex, ey, c, s,
                   x0, x1, y0, y1)
    if x.shape[0]:
        _update_kernel(lo, last, occ, x, y, cell, i0, j0, cycle, hit, miss, floor, clamp,
                       occupied, release)


@numba.njit(cache=True, nogil=True)
def _occupied_kernel(lo, last, occ, a0, a1, b0, b1, cycle, miss, floor, release):
    """Window indices (k, 2) of the occupied cells in rows a0..a1, columns b0..b1: occupied
    after their last update and still at ``release`` or more."""
    out = np.empty(((a1 - a0 + 1) * (b1 - b0 + 1), 2), np.int64)
    k = 0
    for i in range(a0, a1 + 1):
        for j in range(b0, b1 + 1):
            if not occ[i, j]:
                continue
            if max(lo[i, j] - miss * (cycle - last[i, j]), floor) >= release:
                out[k, 0], out[k, 1] = i, j
                k += 1
    return out[:k]
