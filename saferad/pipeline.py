"""One SAFERad perception cycle, in the order of SPEC 9, with the region state between cycles.

The cycle runs as one compiled function (:func:`cycle_kernel`) composed of the kernels of
the concept modules (criticality, regions, filters, clustering), so the per-cycle cost is
the arithmetic, not interpreter overhead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from saferad.clustering import (
    MAX_SPAN_CELLS,
    ClusterSummaries,
    dbscan_kernel,
    summaries_kernel,
)
from saferad.criticality import Criticality, _check_params, criticality_kernel, velocity_kernel
from saferad.filters import filter_config, filter_kernel
from saferad.frames import as_pose
from saferad.params import SaferadParams
from saferad.path import Path
from saferad.pointcloud import PointCloud
from saferad.regions import RegionMemory, active_regions, inside_any, next_regions
from saferad.validation import one_of

TREATMENTS = ("posteriori", "none")
METRICS = ("drive_tube", "velocity")
_NO_PATH = np.zeros((0, 6))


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
        Inside a criticality region active in this cycle.
    kept : ndarray of bool, (n,)
        Set F: passed the filter (region points exempt from the lifted criteria).
    labels : ndarray of int, (n,)
        DBSCAN label among the kept points, ``-1`` for noise and for filtered points.
    clusters : ClusterSummaries
        One row per label, VF positions.
    n_active_regions : int
        Regions active in this cycle (born in the previous ``t_life`` cycles).
    region_x, region_y, region_radius : ndarray of float
        The active regions' centres in this cycle's VF and their radii, m.
    criticality : Criticality or None
        The drive-tube components (None for the velocity metric).
    static_removed : ndarray of bool, (n,)
        Removed by the static criterion alone: the point passes every other criterion
        (with the region lifts) but fails the static one -- what a static world model
        (an occupancy grid) receives from this cascade.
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
    static_removed: np.ndarray

    @property
    def clustered(self) -> np.ndarray:
        """Set C: points with a cluster label."""
        return self.labels >= 0


class Pipeline:
    """The SAFERad pipeline: criticality, regions, filter cascade, DBSCAN (SPEC 9).

    Parameters
    ----------
    params : SaferadParams, optional
        Every algorithm parameter; SPEC defaults when omitted.
    treatment : {"posteriori", "none"}
        ``"posteriori"`` keeps criticality regions across cycles (the paper's treatment);
        ``"none"`` is the conventional cascade.
    metric : {"drive_tube", "velocity"}
        Criticality from the planned path (SPEC 4) or from ``|vr_comp|`` (SPEC 5).
    """

    def __init__(self, params: SaferadParams | None = None, treatment: str = "posteriori",
                 metric: str = "drive_tube") -> None:
        self.params = _check_params(params)
        self.treatment = one_of("treatment", treatment, TREATMENTS)
        self.metric = one_of("metric", metric, METRICS)
        self._regions = RegionMemory(self.params.region_radii)
        self._cycle = 0
        p = self.params
        self._crit_cfg = np.array([p.d_front, p.d_rear, p.tube_half_width, p.insecurity_zone,
                                   p.v_max, p.t_react, p.a_brake, p.crit_thresh,
                                   p.vel_crit_offset, p.vel_crit_span])
        self._filter_cfg = filter_config(p)

    def __repr__(self) -> str:
        return (f"Pipeline(treatment={self.treatment!r}, metric={self.metric!r}, "
                f"rcs_thresh={self.params.rcs_thresh})")

    @property
    def cycle(self) -> int:
        """Index the next ``step()`` will have."""
        return self._cycle

    def reset(self) -> None:
        """Forget all regions and restart the cycle count (a new sequence)."""
        self._regions.clear()
        self._cycle = 0

    def step(self, cloud: PointCloud, ego_pose: tuple[float, float, float],
             path: Path | None) -> CycleResult:
        """Run one cycle on the raw cloud (VF) with the ego pose (world) and the plan (VF).

        ``path`` may be None only with the velocity metric.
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
        t = self._cycle
        posteriori = self.treatment == "posteriori"
        cx, cy, birth = self._regions.state
        out = cycle_kernel(cloud.x, cloud.y, cloud.vr, cloud.vr_comp, cloud.rcs, states,
                           reversing, drive_tube, posteriori, px, py, yaw, cx, cy, birth,
                           self._regions.radii, t, self._crit_cfg, self._filter_cfg,
                           self.params.eps, self.params.min_pts)
        (crit_parts, critical, in_region, kept, labels, summaries, region_x, region_y,
         region_r, new_state) = out
        if posteriori:
            self._regions.set_state(*new_state)
        self._cycle = t + 1
        # the same cascade with the static criterion always passed: what it removed alone
        passes_static = np.full(len(cloud), np.inf)
        static_removed = filter_kernel(cloud.x, cloud.y, cloud.vr, passes_static, cloud.rcs,
                                       in_region, self._filter_cfg) & ~kept
        return CycleResult(t, crit_parts[0], critical, in_region, kept, labels,
                           ClusterSummaries(*summaries), int(region_r.shape[0]), region_x,
                           region_y, region_r,
                           Criticality(*crit_parts) if drive_tube else None, static_removed)


@numba.njit(cache=True, nogil=True)
def cycle_kernel(x, y, vr, vr_comp, rcs, states, reversing, drive_tube, posteriori, px, py, yaw,
                 reg_cx, reg_cy, reg_birth, radii, cycle, crit_cfg, filter_cfg, eps, min_pts):
    """SPEC 9 steps 1-6 on one raw cloud; the regions' next state is returned, not stored."""
    n = x.shape[0]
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
    # 2. region membership (regions born before this cycle), in the world frame
    c, s = np.cos(yaw), np.sin(yaw)
    wx = px + c * x - s * y
    wy = py + s * x + c * y
    if posteriori:
        acx, acy, ar = active_regions(reg_cx, reg_cy, reg_birth, radii, cycle)
        in_region = inside_any(wx, wy, acx, acy, ar)
    else:
        acx, acy, ar = reg_cx[:0], reg_cy[:0], radii[:0]
        in_region = np.zeros(n, dtype=np.bool_)
    dx, dy = acx - px, acy - py
    region_x, region_y = c * dx + s * dy, -s * dx + c * dy
    # 3. filter, 4. DBSCAN on F and cluster summaries
    kept = filter_kernel(x, y, vr, vr_comp, rcs, in_region, filter_cfg)
    idx = np.flatnonzero(kept)
    labels = np.full(n, -1, dtype=np.int64)
    if idx.shape[0]:
        kx, ky = x[idx], y[idx]
        if max(kx.max() - kx.min(), ky.max() - ky.min()) / eps > MAX_SPAN_CELLS:
            raise ValueError("kept points span more than 1e8 eps; use a larger eps")
        labels[idx] = dbscan_kernel(kx, ky, eps, min_pts)
    summaries = summaries_kernel(labels, x, y, crit, vr_comp)
    # 5. regions born from this cycle's critical points, 6. the expired dropped
    if posteriori:
        new_state = next_regions(reg_cx, reg_cy, reg_birth, wx[critical], wy[critical], cycle,
                                 radii.shape[0])
    else:
        new_state = (reg_cx, reg_cy, reg_birth)
    return (crit_parts, critical, in_region, kept, labels, summaries, region_x, region_y, ar,
            new_state)
