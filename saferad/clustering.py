"""DBSCAN on 2-D points (SPEC 8, 14.2), with scikit-learn's labels, and per-cluster summaries.

:func:`dbscan` is a cell-table DBSCAN compiled by numba: points are binned into square
cells of side ``eps``; one pass over each cell and its neighbour cells lists every pair
within ``eps`` (squared distance ``<= eps^2``, inclusive) once, and that edge list serves
the three uses: core counts, union-find over core-core edges, and border assignment. It
reproduces ``sklearn.cluster.DBSCAN(eps, min_samples).fit(xy, sample_weight=w).labels_``
exactly: the point itself counts, clusters are numbered in the order of their lowest-index
core point, and a border point takes the smallest label among the clusters of its core
neighbours (what scikit-learn's index-order expansion gives). The neighbour loop keeps its
pairs without a branch (a pair is written always and kept when within ``eps``), and the
union-find links every tree to its lowest index (Rem's splicing), so the labels follow in
one pass over the points.

Weights (SPEC 14.2) are integers: with ``min_pts_critical = m``, a critical point weighs
``min_pts`` and any other point ``m``, and a point is core when its neighbours' weights sum
to at least ``min_pts * m`` — the SPEC's ``w = min_pts / m`` against ``min_pts``, scaled by
``m`` so the test is exact. [decided] scikit-learn sums float weights; for ``min_pts <= 7``
that float sum takes the same decision in every summation order (checked exhaustively for
all neighbour mixes); from 8 on, float rounding can make scikit-learn miss an exact tie.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from saferad import validation as check

#: Largest extent of a cloud in cells of eps: beyond it grid keys could overflow int64.
MAX_SPAN_CELLS = 1e8
#: The cell table is dense (one slot per cell of the bounding box) up to this many slots or
#: 16 per point; sparser clouds fall back to sorted cell keys.
_DENSE_CELLS = 1 << 16


def dbscan(x: np.ndarray, y: np.ndarray, eps: float = 1.0, min_pts: int = 4, *,
           critical: np.ndarray | None = None, min_pts_critical: int | None = None
           ) -> np.ndarray:
    """Cluster labels of points ``(x, y)`` (m); ``-1`` marks noise. Shape (n,), int64.

    ``eps`` (m) is the inclusive neighbourhood radius; ``min_pts`` counts the point itself.
    With ``min_pts_critical = m`` (``2 <= m <= min_pts``) and the boolean mask ``critical``,
    critical points weigh ``min_pts / m`` (SPEC 14.2: scikit-learn's ``sample_weight``).
    """
    x = check.float_array("x", x)
    y = check.float_array("y", y)
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    bad_x, bad_y, span = finite_span(x, y)
    if bad_x or bad_y:
        name, bad = ("x", bad_x) if bad_x else ("y", bad_y)
        raise ValueError(f"{name} has {bad} non-finite value(s) (NaN or inf) of {x.size}")
    eps = check.positive_float("eps", eps)
    min_pts = check.positive_int("min_pts", min_pts)
    if (critical is None) != (min_pts_critical is None):
        raise ValueError("critical and min_pts_critical go together (both or neither)")
    if span / eps > MAX_SPAN_CELLS:
        raise ValueError(f"points span more than {MAX_SPAN_CELLS:.0e} eps; use a larger eps "
                         "or split the cloud")
    if critical is None:
        return dbscan_kernel(x, y, eps, np.ones(x.shape[0], dtype=np.int64), min_pts)
    m = check.min_pts_critical(min_pts_critical, min_pts)
    critical = np.asarray(critical)
    if critical.dtype != np.bool_ or critical.shape != x.shape:
        raise ValueError(f"critical must be a boolean mask of shape {x.shape}")
    weights, need = critical_weights(critical, min_pts, m)
    return dbscan_kernel(x, y, eps, weights, need)


@numba.njit(cache=True, nogil=True)
def finite_span(x, y):
    """One pass over the points: the number of non-finite values of ``x`` and of ``y``, and
    the larger side of the bounding box (0 for no points; NaN-free only when both are 0)."""
    bad_x = bad_y = 0
    x_lo = y_lo = math.inf
    x_hi = y_hi = -math.inf
    for i in range(x.shape[0]):
        xi, yi = x[i], y[i]
        if not math.isfinite(xi):
            bad_x += 1
        if not math.isfinite(yi):
            bad_y += 1
        x_lo, x_hi = min(x_lo, xi), max(x_hi, xi)
        y_lo, y_hi = min(y_lo, yi), max(y_hi, yi)
    if x.shape[0] == 0:
        return bad_x, bad_y, 0.0
    return bad_x, bad_y, max(x_hi - x_lo, y_hi - y_lo)


@numba.njit(cache=True, nogil=True)
def critical_weights(critical, min_pts, m):
    """Integer weights and core threshold of SPEC 14.2 (``m = 0``: unweighted)."""
    n = critical.shape[0]
    if m == 0:
        return np.ones(n, dtype=np.int64), np.int64(min_pts)
    w = np.full(n, np.int64(m))
    for i in range(n):
        if critical[i]:
            w[i] = min_pts
    return w, np.int64(min_pts * m)


@numba.njit(cache=True, nogil=True)
def counting_sort(keys, n_keys):
    """Stable counting sort of integer ``keys`` in ``0 .. n_keys - 1``: ``order``, the
    indices by key with ascending index within a key (``np.argsort(keys, kind="stable")``),
    and ``start`` (n_keys + 1,), where key ``k``'s indices are ``order[start[k]:start[k + 1]]``.
    The one counting sort of the project (DBSCAN's cell table, the radar's range bins)."""
    n = keys.shape[0]
    start = np.zeros(n_keys + 1, dtype=np.int64)
    for i in range(n):
        start[keys[i] + 1] += 1
    for c in range(n_keys):
        start[c + 1] += start[c]
    order = np.empty(n, dtype=np.int64)
    fill = start.copy()
    for i in range(n):  # ascending index within a key
        order[fill[keys[i]]] = i
        fill[keys[i]] += 1
    return order, start


@numba.njit(cache=True, nogil=True)
def _cell_ranges(x, y, eps):
    """Bin points into cells of side ``eps`` and sort them by cell key (column-major, so
    the cells of rows ``gy-1 .. gy+1`` of one column are consecutive keys). Per sorted
    position ``a``: ``own_hi[a]``, the end of the cells ``key, key+1`` (the rest of the own
    column's forward neighbours), and ``next_lo[a] .. next_hi[a]``, the cells ``gy-1 .. gy+1``
    of the next column: with them every neighbouring pair of cells is visited once."""
    n = x.shape[0]
    x0, y0 = x[0], y[0]
    for i in range(1, n):
        x0 = min(x0, x[i])
        y0 = min(y0, y[i])
    gx = np.empty(n, dtype=np.int64)
    gy = np.empty(n, dtype=np.int64)
    gx_max = gy_max = 0
    for i in range(n):  # (offsets >= 0: truncation is the floor)
        gx[i] = np.int64((x[i] - x0) / eps)
        gy[i] = np.int64((y[i] - y0) / eps)
        gx_max = max(gx_max, gx[i])
        gy_max = max(gy_max, gy[i])
    stride = gy_max + 3  # one empty row of padding above and below
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        keys[i] = (gx[i] + 1) * stride + (gy[i] + 1)
    size = (gx_max + 3) * stride
    own_hi = np.empty(n, dtype=np.int64)
    next_lo = np.empty(n, dtype=np.int64)
    next_hi = np.empty(n, dtype=np.int64)
    if size <= max(_DENSE_CELLS, 16 * n):  # dense table: counting sort, O(1) look-ups
        order, start = counting_sort(keys, size)
        for a in range(n):
            key = keys[order[a]]
            own_hi[a] = start[key + 2]
            next_lo[a] = start[key + stride - 1]
            next_hi[a] = start[key + stride + 2]
        return order, own_hi, next_lo, next_hi
    order = np.argsort(keys, kind="mergesort")  # sparse: sorted keys, binary search
    sk = keys[order]
    for a in range(n):
        key = sk[a]
        own_hi[a] = np.searchsorted(sk, key + 2)
        next_lo[a] = np.searchsorted(sk, key + stride - 1)
        next_hi[a] = np.searchsorted(sk, key + stride + 2)
    return order, own_hi, next_lo, next_hi


@numba.njit(cache=True, nogil=True)
def neighbour_pairs(x, y, eps):
    """Every unordered pair of points with squared distance ``<= eps^2``, once: two int64
    arrays ``(i, j)``. The only neighbour loop of the DBSCAN."""
    n = x.shape[0]
    if n == 0:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    order, own_hi, next_lo, next_hi = _cell_ranges(x, y, eps)
    cap = 0  # candidate pairs bound the pairs within eps: one allocation
    for a in range(n):
        cap += own_hi[a] - a - 1 + next_hi[a] - next_lo[a]
    pi = np.empty(cap, dtype=np.int64)
    pj = np.empty(cap, dtype=np.int64)
    xs = x[order]
    ys = y[order]
    eps2 = eps * eps
    m = 0
    for a in range(n):
        for part in range(2):
            lo, hi = (a + 1, own_hi[a]) if part == 0 else (next_lo[a], next_hi[a])
            oa = order[a]
            xa, ya = xs[a], ys[a]
            for b in range(lo, hi):  # written always, kept when within eps (no branch)
                ex = xa - xs[b]
                ey = ya - ys[b]
                pi[m] = oa
                pj[m] = order[b]
                m += ex * ex + ey * ey <= eps2
    return pi[:m], pj[:m]


@numba.njit(cache=True, nogil=True)
def _link(parent, i, j):
    """Join the sets of ``i`` and ``j`` in the union-find ``parent`` so that every tree's
    root is its lowest index (Rem's splicing: ``parent[k] <= k`` throughout, so in index
    order a member's parent is visited before it), the one union-find of the module."""
    while parent[i] != parent[j]:
        if parent[i] < parent[j]:
            i, j = j, i
        if parent[i] == i:
            parent[i] = parent[j]
            return
        nxt = parent[i]
        parent[i] = parent[j]
        i = nxt


@numba.njit(cache=True, nogil=True)
def dbscan_kernel(x, y, eps, weights, need):
    """Compiled DBSCAN (see the module docstring): a point is core when the integer
    ``weights`` of its neighbours (itself included) sum to ``>= need``; labels, int64."""
    n = x.shape[0]
    labels = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return labels
    pi, pj = neighbour_pairs(x, y, eps)
    mass = weights.copy()  # the point itself counts
    for e in range(pi.shape[0]):
        mass[pi[e]] += weights[pj[e]]
        mass[pj[e]] += weights[pi[e]]
    core = mass >= need
    parent = np.arange(n)  # union-find over core-core edges (see _link)
    for e in range(pi.shape[0]):
        if core[pi[e]] and core[pj[e]]:
            _link(parent, pi[e], pj[e])
    # number clusters by their lowest-index core point: in index order a core point's
    # parent (lower, same cluster) is labelled already
    next_label = 0
    for i in range(n):
        if core[i]:
            p = parent[i]
            if p == i:
                labels[i] = next_label
                next_label += 1
            else:
                labels[i] = labels[p]
    for e in range(pi.shape[0]):  # border points: the smallest label of a core neighbour
        i, j = pi[e], pj[e]
        if core[i] != core[j]:
            if core[j]:
                i, j = j, i
            if labels[j] < 0 or labels[i] < labels[j]:
                labels[j] = labels[i]
    return labels


@dataclass(frozen=True)
class ClusterSummaries:
    """One row per cluster (index = label), struct of arrays; positions in the VF, m.

    ``x_min .. y_max`` is the axis-aligned extent of the cluster's points, ``size`` its
    point count, ``max_crit`` the largest point criticality, ``mean_vr_comp`` (m/s) the mean
    compensated radial velocity, ``n_moving`` how many of its points move by Doppler
    (``|vr_comp| >= v_static`` of the pipeline, SPEC 6's static criterion) and ``moving``
    the moving parts of the clusters (:func:`moving_parts_kernel`, (M, 8): cluster, points,
    centroid x, y, x_min, x_max, y_min, y_max). When not given, all points move: a cluster
    of unknown Doppler counts as moving; without ``moving``, each cluster with a moving
    point is its own one moving part.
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
    n_moving: np.ndarray | None = None
    moving: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.n_moving is None:
            object.__setattr__(self, "n_moving", self.size)

    def moving_parts(self) -> ClusterSummaries:
        """What moves: one row per moving part (``moving``), its centroid and extent, with
        its cluster's ``size``, ``n_moving``, ``max_crit`` and ``mean_vr_comp`` (so
        ``n_moving / size`` stays the cluster's moving share); ``self`` when every point of
        every cluster moves (each cluster is its one part)."""
        if self.n_moving is self.size or np.array_equal(self.n_moving, self.size):
            return self
        if self.moving is None:  # each cluster with a moving point is its one part
            k = np.flatnonzero(self.n_moving > 0)
            m = np.stack([k.astype(float), self.n_moving[k].astype(float),
                          self.centroid_x[k], self.centroid_y[k], self.x_min[k],
                          self.x_max[k], self.y_min[k], self.y_max[k]], axis=1)
        else:
            m = self.moving
            k = m[:, 0].astype(np.int64)
        return ClusterSummaries(m[:, 2].copy(), m[:, 3].copy(), m[:, 4].copy(),
                                m[:, 5].copy(), m[:, 6].copy(), m[:, 7].copy(), self.size[k],
                                self.max_crit[k], self.mean_vr_comp[k], self.n_moving[k],
                                m.copy())

    def __len__(self) -> int:
        return self.size.shape[0]

    @classmethod
    def empty(cls) -> ClusterSummaries:
        z = np.empty(0)
        return cls(z, z, z, z, z, z, np.empty(0, dtype=np.int64), z, z)


def summarize_clusters(labels: np.ndarray, x: np.ndarray, y: np.ndarray, crit: np.ndarray,
                       vr_comp: np.ndarray, v_static: float = 0.0) -> ClusterSummaries:
    """Per-cluster summaries of points labelled ``0..k-1`` (``-1`` ignored); a point with
    ``|vr_comp| >= v_static`` (m/s) counts as moving."""
    return ClusterSummaries(*summaries_kernel(labels, x, y, crit, vr_comp, v_static))


@numba.njit(cache=True, nogil=True)
def summaries_kernel(labels, x, y, crit, vr_comp, v_static):
    """Compiled per-cluster summaries; the fields of :class:`ClusterSummaries` in order
    (``n_moving``: points with ``|vr_comp| >= v_static``)."""
    k = labels.max() + 1 if labels.shape[0] else 0
    k = max(k, 0)
    sx = np.zeros(k)
    sy = np.zeros(k)
    svr = np.zeros(k)
    size = np.zeros(k, dtype=np.int64)
    moving = np.zeros(k, dtype=np.int64)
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
        if abs(vr_comp[i]) >= v_static:
            moving[c] += 1
        sx[c] += x[i]
        sy[c] += y[i]
        svr[c] += vr_comp[i]
        x_min[c] = min(x_min[c], x[i])
        x_max[c] = max(x_max[c], x[i])
        y_min[c] = min(y_min[c], y[i])
        y_max[c] = max(y_max[c], y[i])
        max_crit[c] = max(max_crit[c], crit[i])
    return (sx / size, sy / size, x_min, x_max, y_min, y_max, size, max_crit, svr / size,
            moving)


@numba.njit(cache=True, nogil=True)
def moving_parts_kernel(labels, x, y, vr_comp, v_static, eps):
    """The moving parts of clusters: within each cluster, its moving points (``|vr_comp| >=
    v_static``) linked when closer than ``eps`` (inclusive, as DBSCAN's neighbourhood),
    one row per connected part, (M, 8): the cluster's label, the part's point count, its
    centroid x, y and extent x_min, x_max, y_min, y_max; in the order of each part's first
    point. A cluster of a cascade with the static criterion is one part: DBSCAN's cluster
    is connected at ``eps``."""
    idx = np.flatnonzero((labels >= 0) & (np.abs(vr_comp) >= v_static))
    m = idx.shape[0]
    parent = np.arange(m)
    pa, pb = neighbour_pairs(x[idx], y[idx], eps)
    for e in range(pa.shape[0]):
        if labels[idx[pa[e]]] == labels[idx[pb[e]]]:
            _link(parent, pa[e], pb[e])
    row = np.full(m, -1)
    out = np.empty((m, 8))
    n = 0
    for a in range(m):  # a part's lowest index is its root, labelled before its members
        if parent[a] != a:
            row[a] = row[parent[a]]
        else:
            row[a] = n
            out[n, 0] = labels[idx[a]]
            out[n, 1] = 0.0
            out[n, 2] = out[n, 3] = 0.0
            out[n, 4] = out[n, 6] = np.inf
            out[n, 5] = out[n, 7] = -np.inf
            n += 1
        q = row[a]
        i = idx[a]
        out[q, 1] += 1.0
        out[q, 2] += x[i]
        out[q, 3] += y[i]
        out[q, 4] = min(out[q, 4], x[i])
        out[q, 5] = max(out[q, 5], x[i])
        out[q, 6] = min(out[q, 6], y[i])
        out[q, 7] = max(out[q, 7], y[i])
    out = out[:n]
    for q in range(n):
        out[q, 2] /= out[q, 1]
        out[q, 3] /= out[q, 1]
    return out
