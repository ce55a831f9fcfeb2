"""One SAFERad perception cycle, in the order of SPEC 9, with the region state between cycles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from saferad._validation import one_of
from saferad.clustering import ClusterSummaries, _dbscan_unchecked, summarize_clusters
from saferad.criticality import (
    Criticality,
    _check_params,
    _criticality_unchecked,
    velocity_criticality,
)
from saferad.filters import filter_mask
from saferad.frames import as_pose, vehicle_to_world, world_to_vehicle
from saferad.params import SaferadParams
from saferad.path import Path
from saferad.pointcloud import PointCloud
from saferad.regions import RegionMemory

TREATMENTS = ("posteriori", "none")
METRICS = ("drive_tube", "velocity")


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
        pose = as_pose(ego_pose)
        if path is None:
            if self.metric == "drive_tube":
                raise ValueError("the drive_tube metric needs a planned path, got None")
        elif not isinstance(path, Path):
            raise TypeError(f"path must be a saferad.Path, got {type(path).__name__}")
        p = self.params
        t = self._cycle

        # 1. criticality of every raw point
        if self.metric == "drive_tube":
            criticality = _criticality_unchecked(cloud.x, cloud.y, path, p)
            crit = criticality.total
        else:
            criticality = None
            crit = velocity_criticality(cloud.vr_comp, p)
        critical = crit >= p.crit_thresh

        # 2. region membership, regions born before t
        posteriori = self.treatment == "posteriori"
        if posteriori:
            wx, wy = vehicle_to_world(cloud.x, cloud.y, pose)
            in_region = self._regions.membership(wx, wy, t)
            cx, cy, radius = self._regions.active(t)
            region_x, region_y = world_to_vehicle(cx, cy, pose)
        else:
            in_region = np.zeros(len(cloud), dtype=bool)
            region_x = region_y = radius = np.empty(0)

        # 3. filter, 4. DBSCAN on F
        kept = filter_mask(cloud, p, in_region if posteriori else None)
        labels = np.full(len(cloud), -1, dtype=np.int64)
        idx = np.flatnonzero(kept)
        if idx.shape[0]:
            labels[idx] = _dbscan_unchecked(cloud.x[idx], cloud.y[idx], p.eps, p.min_pts)
        clusters = summarize_clusters(labels, cloud.x, cloud.y, crit, cloud.vr_comp)

        # 5. regions from this cycle's critical points, 6. drop the expired
        if posteriori:
            self._regions.add(wx[critical], wy[critical], t)
            self._regions.expire(t)
        self._cycle = t + 1
        return CycleResult(t, crit, critical, in_region, kept, labels, clusters,
                           int(radius.shape[0]), region_x, region_y, radius, criticality)
