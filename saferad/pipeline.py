"""One SAFERad perception cycle, in the order of SPEC 9, with the state between cycles.

The cycle runs as one compiled function (:func:`cycle_kernel`) composed of the kernels of
the concept modules (criticality, regions, filters, clustering), so the per-cycle cost is
the arithmetic, not interpreter overhead. The extensions of SPEC 14.1-14.4 run inside it:
a store of earlier cycles' points (world frame) feeds accumulation (14.1) and the a-priori
ring buffer (14.3), weights make DBSCAN criticality-adaptive (14.2), and prior discs from
the map join the active regions (14.4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from saferad.clustering import (
    MAX_SPAN_CELLS,
    ClusterSummaries,
    critical_weights,
    dbscan_kernel,
    moving_parts_kernel,
    summaries_kernel,
)
from saferad.criticality import Criticality, _check_params, criticality_kernel, velocity_kernel
from saferad.filters import base_config, filter_config, filter_kernel
from saferad.frames import as_pose
from saferad.params import SaferadParams
from saferad.path import Path
from saferad.pointcloud import PointCloud
from saferad.regions import RegionMemory, active_regions, inside_any, next_regions
from saferad.validation import float_array, one_of, positive_float, require_finite

TREATMENTS = ("posteriori", "none")
METRICS = ("drive_tube", "velocity")
_NO_PATH = np.zeros((0, 6))
_NO_DISCS = np.zeros((0, 3))
_EMPTY_F = np.empty(0)
#: The store of earlier cycles' points (14.1, 14.3), struct of arrays: world position (m),
#: vr_comp (m/s), crit, cycle, kept in its own cycle (F), passed its base mask (14.3).
STORE_FIELDS = ("wx", "wy", "vr_comp", "crit", "cycle", "kept", "base")


def _empty_store() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The store packed as :func:`_cycle_packed` keeps it: the float fields of
    :data:`STORE_FIELDS` as rows (4, s), the cycle (s,), the two flags as rows (2, s)."""
    return (np.empty((4, 0)), np.empty(0, dtype=np.int64), np.empty((2, 0), dtype=np.bool_))


@dataclass(frozen=True)
class CycleResult:
    """What one pipeline cycle produced; per-point arrays have the raw cloud's length n.

    Attributes
    ----------
    cycle : int
        Index of the cycle since the last ``reset()`` (0-based).
    crit : ndarray of float, (n,)
        Point criticality in [0, 1] under the pipeline's metric.
    critical : ndarray of bool, (n,)
        Set A: ``crit >= crit_thresh``.
    in_region : ndarray of bool, (n,)
        Inside a criticality region active in this cycle or a prior disc (14.4).
    kept : ndarray of bool, (n,)
        Set F: passed the filter (region points exempt from the lifted criteria).
    labels : ndarray of int, (n,)
        DBSCAN label among the kept points, ``-1`` for noise and for filtered points.
    clusters : ClusterSummaries
        One row per label, VF positions; with 14.1 / 14.3 over the earlier cycles' member
        points too.
    n_active_regions : int
        Regions active in this cycle (born in the previous ``t_life`` cycles).
    region_x, region_y, region_radius : ndarray of float
        The active regions' centres in this cycle's VF and their radii, m.
    criticality : Criticality or None
        The drive-tube components (None for the velocity metric).
    static_points : ndarray of bool, (n,)
        Static by Doppler, the static world model's input (an occupancy grid): the point
        passes every criterion of the cascade but the static one (with the region lifts)
        and has ``|vr_comp| < v_static``. For a cascade whose static criterion is
        ``v_static`` and is never lifted these are exactly the points it removed by the
        static criterion alone; points a region lift of the static criterion keeps
        (``region_lifts`` with ``"static"``) are static points too, and so are, for a
        cascade without a static criterion (``static_vr_min = 0``, the ``none`` stack),
        the points its own criteria pass and SPEC 6's criterion would call static: kept
        for DBSCAN and handed to the static world model, as a Doppler-static object's
        track does not brake (``agents.aeb.eligible_tracks``).
    extra_x, extra_y, extra_labels : ndarray
        Points of earlier cycles in this cycle's DBSCAN (14.1 accumulated, then 14.3
        a-priori; each once), re-projected into this cycle's VF (m), and their labels.
    n_accumulated : int
        How many of them are accumulated kept points (14.1); the rest came from 14.3.
    """

    cycle: int
    crit: np.ndarray
    critical: np.ndarray
    in_region: np.ndarray
    kept: np.ndarray
    labels: np.ndarray
    clusters: ClusterSummaries
    n_active_regions: int
    region_x: np.ndarray
    region_y: np.ndarray
    region_radius: np.ndarray
    criticality: Criticality | None
    static_points: np.ndarray
    extra_x: np.ndarray = field(default_factory=lambda: _EMPTY_F)
    extra_y: np.ndarray = field(default_factory=lambda: _EMPTY_F)
    extra_labels: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    n_accumulated: int = 0

    @property
    def clustered(self) -> np.ndarray:
        """Set C: points with a cluster label."""
        return self.labels >= 0

    @property
    def n_a_priori(self) -> int:
        """Points of the a-priori buffer (14.3) in this cycle's DBSCAN, beyond 14.1's."""
        return int(self.extra_labels.shape[0]) - self.n_accumulated


class Pipeline:
    """The SAFERad pipeline: criticality, regions, filter cascade, DBSCAN (SPEC 9, 14).

    Parameters
    ----------
    params : SaferadParams, optional
        Every algorithm parameter; SPEC defaults when omitted. Its extension fields
        (``accumulate``, ``min_pts_critical``, ``a_priori``) switch on SPEC 14.1-14.3.
    treatment : {"posteriori", "none"}
        ``"posteriori"`` keeps criticality regions across cycles (the paper's treatment);
        ``"none"`` is the conventional cascade. [decided] The extensions and prior discs
        act with either treatment (a-priori uses the critical points ``A_t``, not regions).
    metric : {"drive_tube", "velocity"}
        Criticality from the planned path (SPEC 4) or from ``|vr_comp|`` (SPEC 5).
    v_static : float, optional
        Below this ``|vr_comp|`` (m/s) a point is static by Doppler: what
        :attr:`CycleResult.static_points` holds and :attr:`ClusterSummaries.n_moving` does
        not count. Default: ``params.static_vr_min``, the cascade's own static criterion; a
        cascade that does not apply one (``static_vr_min = 0``) passes SPEC 6's value.
    """

    def __init__(self, params: SaferadParams | None = None, treatment: str = "posteriori",
                 metric: str = "drive_tube", v_static: float | None = None) -> None:
        self.params = _check_params(params)
        self.treatment = one_of("treatment", treatment, TREATMENTS)
        self.metric = one_of("metric", metric, METRICS)
        self.v_static = self.params.static_vr_min if v_static is None else \
            positive_float("v_static", v_static, allow_zero=True)
        self._regions = RegionMemory(self.params.region_radii)
        self._store = _empty_store()
        self._cycle = 0
        p = self.params
        self._crit_cfg = np.array([p.d_front, p.d_rear, p.tube_half_width, p.insecurity_zone,
                                   p.v_max, p.t_react, p.a_brake, p.crit_thresh,
                                   p.vel_crit_offset, p.vel_crit_span])
        self._filter_cfg = filter_config(p)
        self._base_cfg = base_config(p)
        self._ext = np.array([p.accumulate, p.min_pts_critical or 0, p.a_priori],
                             dtype=np.int64)

    def __repr__(self) -> str:
        return (f"Pipeline(treatment={self.treatment!r}, metric={self.metric!r}, "
                f"rcs_thresh={self.params.rcs_thresh})")

    @property
    def cycle(self) -> int:
        """Index the next ``step()`` will have."""
        return self._cycle

    def reset(self) -> None:
        """Forget all regions and stored points and restart the cycle count (a new
        sequence)."""
        self._regions.clear()
        self._store = _empty_store()
        self._cycle = 0

    def active_regions(self) -> np.ndarray:
        """The posteriori regions active in the next ``step()``: ``(M, 3)`` world-frame
        discs ``(x, y, r)``, m (what the sensor lifts its threshold in, SPEC 14.5)."""
        if self.treatment != "posteriori":
            return _NO_DISCS
        cx, cy, birth = self._regions.state
        ax, ay, ar = active_regions(cx, cy, birth, self._regions.radii, self._cycle)
        return np.column_stack((ax, ay, ar))

    def step(self, cloud: PointCloud, ego_pose: tuple[float, float, float],
             path: Path | None, prior_regions: np.ndarray | None = None) -> CycleResult:
        """Run one cycle on the raw cloud (VF) with the ego pose (world) and the plan (VF).

        ``path`` may be None only with the velocity metric. ``prior_regions``: an ``(M, 3)``
        array of world-frame discs ``(x, y, r)`` (m) from the map (SPEC 14.4); a point in
        one (inclusive) is in a region for this cycle.
        """
        if not isinstance(cloud, PointCloud):
            raise TypeError(f"cloud must be a saferad.PointCloud, got {type(cloud).__name__}")
        px, py, yaw = as_pose(ego_pose)
        drive_tube = self.metric == "drive_tube"
        if path is None:
            if drive_tube:
                raise ValueError("the drive_tube metric needs a planned path, got None")
            states, reversing = _NO_PATH, False
        elif not isinstance(path, Path):
            raise TypeError(f"path must be a saferad.Path, got {type(path).__name__}")
        else:
            states, reversing = path.states, path.reversing
        prior = _NO_DISCS if prior_regions is None else check_discs(prior_regions)
        t = self._cycle
        posteriori = self.treatment == "posteriori"
        cx, cy, birth = self._regions.state
        p = self.params
        out = _cycle_packed(cloud.x, cloud.y, cloud.vr, cloud.vr_comp, cloud.rcs, states,
                            reversing, drive_tube, posteriori, px, py, yaw, cx, cy, birth,
                            self._regions.radii, prior, t, self._crit_cfg, self._filter_cfg,
                            self._base_cfg, p.eps, p.min_pts, self._ext, *self._store,
                            self.v_static)
        (pf, pb, labels, cf, ci, parts, reg, state_f, state_birth, sf, si, sb, ex_f,
         ex_labels, n_acc) = out
        self._store = (sf, si, sb)
        if posteriori:
            self._regions.set_state(state_f[0], state_f[1], state_birth)
        self._cycle = t + 1
        summaries = ClusterSummaries(cf[0], cf[1], cf[2], cf[3], cf[4], cf[5], ci[0], cf[6],
                                     cf[7], ci[1], parts)
        crit = Criticality(pf[0], pf[1], pf[2], pf[3], pf[4], pf[5], pf[6], pb[0]) \
            if drive_tube else None
        return CycleResult(t, pf[0], pb[1], pb[2], pb[3], labels, summaries,
                           int(reg.shape[1]), reg[0], reg[1], reg[2], crit, pb[4],
                           ex_f[0], ex_f[1], ex_labels, int(n_acc))


def check_discs(discs: object, name: str = "prior_regions") -> np.ndarray:
    """World-frame discs ``(x, y, r)`` as a finite ``(M, 3)`` float array with ``r >= 0``."""
    arr = float_array(name, discs, ndim=2)
    if arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (M, 3) of (x, y, r), got {arr.shape}")
    require_finite(name, arr)
    if (arr[:, 2] < 0).any():
        raise ValueError(f"{name} radii must be >= 0, got {arr[:, 2].min()}")
    return np.ascontiguousarray(arr)


@numba.njit(cache=True, nogil=True)
def static_kernel(x, y, vr, vr_comp, rcs, in_region, cfg, v_static):
    """:attr:`CycleResult.static_points`: the cascade ``cfg`` (:func:`filter_kernel`) with
    the static criterion always passed, of the points static by Doppler (not ``|vr_comp|
    >= v_static``), whether or not a region lift of the static criterion kept them."""
    passes = filter_kernel(x, y, vr, np.full(x.shape[0], np.inf), rcs, in_region, cfg)
    for i in range(x.shape[0]):
        if passes[i]:
            passes[i] = not abs(vr_comp[i]) >= v_static
    return passes


@numba.njit(cache=True, nogil=True)
def cycle_kernel(x, y, vr, vr_comp, rcs, states, reversing, drive_tube, posteriori, px, py, yaw,
                 reg_cx, reg_cy, reg_birth, radii, prior, cycle, crit_cfg, filter_cfg,
                 base_cfg, eps, min_pts, ext, store, v_static):
    """SPEC 9 steps 1-6 (and 14.1-14.4) on one raw cloud; the next region and store states
    are returned, not kept. ``ext = (K, m or 0, N)``; ``store`` = the earlier cycles' points
    (:data:`STORE_FIELDS`); ``v_static`` the Doppler threshold of the clusters' moving
    points (:attr:`ClusterSummaries.n_moving`)."""
    n = x.shape[0]
    accumulate, m_crit, a_priori = ext[0], ext[1], ext[2]
    # 1. criticality of every raw point
    if drive_tube:
        crit_parts = criticality_kernel(x, y, states, reversing, crit_cfg[0], crit_cfg[1],
                                        crit_cfg[2], crit_cfg[3], crit_cfg[4], crit_cfg[5],
                                        crit_cfg[6])
    else:
        v = velocity_kernel(vr_comp, crit_cfg[8], crit_cfg[9])
        z = np.zeros(n)
        crit_parts = (v, z, z, z, z, z, z, np.ones(n, dtype=np.bool_))
    crit = crit_parts[0]
    critical = crit >= crit_cfg[7]
    # 2. region membership (regions born before this cycle, prior discs), world frame
    c, s = np.cos(yaw), np.sin(yaw)
    wx = px + c * x - s * y
    wy = py + s * x + c * y
    if posteriori:
        acx, acy, ar = active_regions(reg_cx, reg_cy, reg_birth, radii, cycle)
        in_region = inside_any(wx, wy, acx, acy, ar)
    else:
        acx, acy, ar = reg_cx[:0], reg_cy[:0], radii[:0]
        in_region = np.zeros(n, dtype=np.bool_)
    if prior.shape[0]:
        in_region |= inside_any(wx, wy, prior[:, 0].copy(), prior[:, 1].copy(),
                                prior[:, 2].copy())
    dx, dy = acx - px, acy - py
    region_x, region_y = c * dx + s * dy, -s * dx + c * dy
    # 3. filter; 4. DBSCAN on F (with the points of 14.1 and 14.3) and cluster summaries
    kept = filter_kernel(x, y, vr, vr_comp, rcs, in_region, filter_cfg)
    idx = np.flatnonzero(kept)
    swx, swy, svrc, scrit, scyc, skept, sbase = store
    extra = np.zeros(swx.shape[0], dtype=np.bool_)
    if accumulate > 1:
        extra |= skept & (scyc >= cycle - accumulate + 1)
    n_acc = int(extra.sum())
    if a_priori > 0 and swx.shape[0]:
        near = inside_any(swx, swy, wx[critical], wy[critical],
                          np.full(int(critical.sum()), eps))
        extra |= sbase & (scyc >= cycle - a_priori) & near
    ex_idx = np.flatnonzero(extra)
    ddx, ddy = swx[ex_idx] - px, swy[ex_idx] - py
    jx = np.concatenate((x[idx], c * ddx + s * ddy))
    jy = np.concatenate((y[idx], -s * ddx + c * ddy))
    jcrit = np.concatenate((crit[idx], scrit[ex_idx]))
    jvrc = np.concatenate((vr_comp[idx], svrc[ex_idx]))
    labels = np.full(n, -1, dtype=np.int64)
    joint = np.empty(0, dtype=np.int64)
    if jx.shape[0]:
        if max(jx.max() - jx.min(), jy.max() - jy.min()) / eps > MAX_SPAN_CELLS:
            raise ValueError("kept points span more than 1e8 eps; use a larger eps")
        weights, need = critical_weights(jcrit >= crit_cfg[7], min_pts, m_crit)
        joint = dbscan_kernel(jx, jy, eps, weights, need)
        labels[idx] = joint[:idx.shape[0]]
    summaries = summaries_kernel(joint, jx, jy, jcrit, jvrc, v_static)
    parts = moving_parts_kernel(joint, jx, jy, jvrc, v_static, eps)
    # 5. regions born from this cycle's critical points, 6. the expired dropped
    if posteriori:
        new_state = next_regions(reg_cx, reg_cy, reg_birth, wx[critical], wy[critical], cycle,
                                 radii.shape[0])
    else:
        new_state = (reg_cx, reg_cy, reg_birth)
    # the store for the next cycle: its last max(K-1, N) cycles
    horizon = max(accumulate - 1, a_priori)
    if horizon > 0:
        base = filter_kernel(x, y, vr, vr_comp, rcs, in_region, base_cfg) if a_priori > 0 \
            else np.zeros(n, dtype=np.bool_)
        add = np.flatnonzero(kept | base)
        live = scyc >= cycle + 1 - horizon
        new_store = (np.concatenate((swx[live], wx[add])), np.concatenate((swy[live], wy[add])),
                     np.concatenate((svrc[live], vr_comp[add])),
                     np.concatenate((scrit[live], crit[add])),
                     np.concatenate((scyc[live], np.full(add.shape[0], cycle, dtype=np.int64))),
                     np.concatenate((skept[live], kept[add])),
                     np.concatenate((sbase[live], base[add])))
    else:
        new_store = store
    extra_labels = joint[idx.shape[0]:]
    return (crit_parts, critical, in_region, kept, labels, (*summaries, parts), region_x,
            region_y, ar,
            new_state, new_store, jx[idx.shape[0]:], jy[idx.shape[0]:], extra_labels,
            n_acc)


@numba.njit(cache=True, nogil=True)
def _cycle_packed(x, y, vr, vr_comp, rcs, states, reversing, drive_tube, posteriori, px, py,
                  yaw, reg_cx, reg_cy, reg_birth, radii, prior, cycle, crit_cfg, filter_cfg,
                  base_cfg, eps, min_pts, ext, store_f, store_cycle, store_flags, v_static):
    """:func:`cycle_kernel` and :func:`static_kernel` with their arrays packed by length and
    type, so that a cycle boxes 14 arrays, not 40 (each costs a Python object): per point,
    the criticality parts as rows (7, n), the flags in_scope, critical, in_region, kept,
    static (5, n) and the labels; per cluster the float fields (8, k), size and n_moving
    (2, k) and the moving parts; the active regions (3, r: x, y, radius in VF); the next
    region state (2, q: centre; birth); the next store packed as it came in
    (:func:`_empty_store`); the extra points (2, e: x, y in VF; labels) and n_acc."""
    store = (store_f[0], store_f[1], store_f[2], store_f[3], store_cycle, store_flags[0],
             store_flags[1])
    (crit_parts, critical, in_region, kept, labels, summaries, region_x, region_y, ar,
     new_state, new_store, ex_x, ex_y, ex_labels, n_acc) = cycle_kernel(
        x, y, vr, vr_comp, rcs, states, reversing, drive_tube, posteriori, px, py, yaw,
        reg_cx, reg_cy, reg_birth, radii, prior, cycle, crit_cfg, filter_cfg, base_cfg, eps,
        min_pts, ext, store, v_static)
    static = static_kernel(x, y, vr, vr_comp, rcs, in_region, filter_cfg, v_static)
    n = x.shape[0]
    pf = np.empty((7, n))
    pb = np.empty((5, n), dtype=np.bool_)
    for i in range(n):
        pf[0, i], pf[1, i], pf[2, i], pf[3, i] = (crit_parts[0][i], crit_parts[1][i],
                                                  crit_parts[2][i], crit_parts[3][i])
        pf[4, i], pf[5, i], pf[6, i] = crit_parts[4][i], crit_parts[5][i], crit_parts[6][i]
        pb[0, i], pb[1, i], pb[2, i] = crit_parts[7][i], critical[i], in_region[i]
        pb[3, i], pb[4, i] = kept[i], static[i]
    (cx_, cy_, x_min, x_max, y_min, y_max, size, max_crit, mean_vr, n_moving,
     parts) = summaries
    k = size.shape[0]
    cf = np.empty((8, k))
    ci = np.empty((2, k), dtype=np.int64)
    for j in range(k):
        cf[0, j], cf[1, j], cf[2, j], cf[3, j] = cx_[j], cy_[j], x_min[j], x_max[j]
        cf[4, j], cf[5, j], cf[6, j], cf[7, j] = y_min[j], y_max[j], max_crit[j], mean_vr[j]
        ci[0, j], ci[1, j] = size[j], n_moving[j]
    reg = np.empty((3, ar.shape[0]))
    for j in range(ar.shape[0]):
        reg[0, j], reg[1, j], reg[2, j] = region_x[j], region_y[j], ar[j]
    q = new_state[2].shape[0]
    state_f = np.empty((2, q))
    for j in range(q):
        state_f[0, j], state_f[1, j] = new_state[0][j], new_state[1][j]
    s = new_store[4].shape[0]
    sf = np.empty((4, s))
    sb = np.empty((2, s), dtype=np.bool_)
    for j in range(s):
        sf[0, j], sf[1, j] = new_store[0][j], new_store[1][j]
        sf[2, j], sf[3, j] = new_store[2][j], new_store[3][j]
        sb[0, j], sb[1, j] = new_store[5][j], new_store[6][j]
    e = ex_x.shape[0]
    ex_f = np.empty((2, e))
    for j in range(e):
        ex_f[0, j], ex_f[1, j] = ex_x[j], ex_y[j]
    return (pf, pb, labels, cf, ci, parts, reg, state_f, new_state[2], sf,
            new_store[4], sb, ex_f, ex_labels, n_acc)
