"""DBSCAN on 2-D points (SPEC 8), with scikit-learn's labels, and per-cluster summaries.

:func:`dbscan` is a uniform-grid DBSCAN (cell = eps, 3x3 neighbourhood) with union-find,
compiled by numba. It reproduces ``sklearn.cluster.DBSCAN(eps, min_samples).fit(xy).labels_``
exactly: neighbours are points with squared distance <= eps^2 (the point itself counts),
clusters are numbered in the order of their lowest-index core point, and a border point
takes the smallest label among the clusters of its core neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from saferad.validation import float_array, positive_float, positive_int, require_finite


def dbscan(x: np.ndarray, y: np.ndarray, eps: float = 1.0, min_pts: int = 4) -> np.ndarray:
    """Cluster labels of points ``(x, y)`` (m); ``-1`` marks noise. Shape (n,), int64.

    ``eps`` (m) is the inclusive neighbourhood radius; ``min_pts`` counts the point itself.
    """
    x = float_array("x", x)
    y = float_array("y", y)
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    require_finite("x", x)
    require_finite("y", y)
    eps = positive_float("eps", eps)
    min_pts = positive_int("min_pts", min_pts)
    return _dbscan_unchecked(x, y, eps, min_pts)


def _dbscan_unchecked(x: np.ndarray, y: np.ndarray, eps: float, min_pts: int) -> np.ndarray:
    if x.shape[0] and max(np.ptp(x), np.ptp(y)) / eps > MAX_SPAN_CELLS:
        raise ValueError(f"points span more than {MAX_SPAN_CELLS:.0e} eps; use a larger eps "
                         "or split the cloud")
    return dbscan_kernel(x, y, eps, min_pts)


#: Largest extent of a cloud in cells of eps: beyond it grid keys could overflow int64.
MAX_SPAN_CELLS = 1e8


@numba.njit(cache=True, nogil=True)
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:  # path compression
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@numba.njit(cache=True, nogil=True)
def dbscan_kernel(x, y, eps, min_pts):
    """Compiled grid DBSCAN (see the module docstring); labels, int64."""
    n = x.shape[0]
    if n == 0:
        return np.empty(0, dtype=np.int64)
    eps2 = eps * eps
    x0 = x.min()
    y0 = y.min()
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    for i in range(n):
        cx[i] = np.int64(np.floor((x[i] - x0) / eps))
        cy[i] = np.int64(np.floor((y[i] - y0) / eps))
    ny = cy.max() + 3  # room for the -1 and +1 neighbour rows
    keys = (cx + 1) * ny + (cy + 1)
    order = np.argsort(keys, kind="mergesort")
    sorted_keys = keys[order]

    # neighbour counts (self included) -> core flags
    count = np.zeros(n, dtype=np.int64)
    for i in range(n):
        base = keys[i]
        for ddx in range(-1, 2):
            for ddy in range(-1, 2):
                key = base + ddx * ny + ddy
                lo = np.searchsorted(sorted_keys, key)
                hi = np.searchsorted(sorted_keys, key, side="right")
                for m in range(lo, hi):
                    j = order[m]
                    ex = x[i] - x[j]
                    ey = y[i] - y[j]
                    if ex * ex + ey * ey <= eps2:
                        count[i] += 1
    core = count >= min_pts

    # union-find over core-core edges
    parent = np.arange(n)
    for i in range(n):
        if not core[i]:
            continue
        base = keys[i]
        for ddx in range(-1, 2):
            for ddy in range(-1, 2):
                key = base + ddx * ny + ddy
                lo = np.searchsorted(sorted_keys, key)
                hi = np.searchsorted(sorted_keys, key, side="right")
                for m in range(lo, hi):
                    j = order[m]
                    if j <= i or not core[j]:
                        continue
                    ex = x[i] - x[j]
                    ey = y[i] - y[j]
                    if ex * ex + ey * ey <= eps2:
                        ri = _find(parent, i)
                        rj = _find(parent, j)
                        if ri != rj:
                            if ri < rj:
                                parent[rj] = ri
                            else:
                                parent[ri] = rj

    # number clusters by their lowest-index core point
    labels = np.full(n, -1, dtype=np.int64)
    root_label = np.full(n, -1, dtype=np.int64)
    next_label = 0
    for i in range(n):
        if core[i]:
            r = _find(parent, i)
            if root_label[r] < 0:
                root_label[r] = next_label
                next_label += 1
            labels[i] = root_label[r]

    # border points: the smallest label among core neighbours
    for i in range(n):
        if core[i]:
            continue
        best = -1
        base = keys[i]
        for ddx in range(-1, 2):
            for ddy in range(-1, 2):
                key = base + ddx * ny + ddy
                lo = np.searchsorted(sorted_keys, key)
                hi = np.searchsorted(sorted_keys, key, side="right")
                for m in range(lo, hi):
                    j = order[m]
                    if not core[j]:
                        continue
                    ex = x[i] - x[j]
                    ey = y[i] - y[j]
                    if ex * ex + ey * ey <= eps2:
                        lab = labels[j]
                        if best < 0 or lab < best:
                            best = lab
        labels[i] = best
    return labels


@dataclass(frozen=True)
class ClusterSummaries:
    """One row per cluster (index = label), struct of arrays; positions in the VF, m.

    ``x_min .. y_max`` is the axis-aligned extent of the cluster's points, ``size`` its
    point count, ``max_crit`` the largest point criticality, ``mean_vr_comp`` (m/s) the mean
    compensated radial velocity.
    """

    centroid_x: np.ndarray
    centroid_y: np.ndarray
    x_min: np.ndarray
    x_max: np.ndarray
    y_min: np.ndarray
    y_max: np.ndarray
    size: np.ndarray
    max_crit: np.ndarray
    mean_vr_comp: np.ndarray

    def __len__(self) -> int:
        return self.size.shape[0]

    @classmethod
    def empty(cls) -> ClusterSummaries:
        z = np.empty(0)
        return cls(z, z, z, z, z, z, np.empty(0, dtype=np.int64), z, z)


def summarize_clusters(labels: np.ndarray, x: np.ndarray, y: np.ndarray, crit: np.ndarray,
                       vr_comp: np.ndarray) -> ClusterSummaries:
    """Per-cluster summaries of points labelled ``0..k-1`` (``-1`` ignored)."""
    return ClusterSummaries(*summaries_kernel(labels, x, y, crit, vr_comp))


@numba.njit(cache=True, nogil=True)
def summaries_kernel(labels, x, y, crit, vr_comp):
    """Compiled per-cluster summaries; the fields of :class:`ClusterSummaries` in order."""
    k = labels.max() + 1 if labels.shape[0] else 0
    k = max(k, 0)
    sx = np.zeros(k)
    sy = np.zeros(k)
    svr = np.zeros(k)
    size = np.zeros(k, dtype=np.int64)
    x_min = np.full(k, np.inf)
    x_max = np.full(k, -np.inf)
    y_min = np.full(k, np.inf)
    y_max = np.full(k, -np.inf)
    max_crit = np.full(k, -np.inf)
    for i in range(labels.shape[0]):
        c = labels[i]
        if c < 0:
            continue
        size[c] += 1
        sx[c] += x[i]
        sy[c] += y[i]
        svr[c] += vr_comp[i]
        x_min[c] = min(x_min[c], x[i])
        x_max[c] = max(x_max[c], x[i])
        y_min[c] = min(y_min[c], y[i])
        y_max[c] = max(y_max[c], y[i])
        max_crit[c] = max(max_crit[c], crit[i])
    return sx / size, sy / size, x_min, x_max, y_min, y_max, size, max_crit, svr / size
