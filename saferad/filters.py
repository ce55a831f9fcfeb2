"""The conventional filter cascade (SPEC 6): box, static, doppler and RCS criteria.

All bounds are inclusive as SPEC 6 writes them. A point inside an active criticality region
is exempt from the criteria its parameters lift (SPEC 7; the RCS criterion by default).
"""

from __future__ import annotations

import numpy as np

from saferad.params import SaferadParams
from saferad.pointcloud import PointCloud


def criteria_masks(cloud: PointCloud, params: SaferadParams) -> dict[str, np.ndarray]:
    """Per criterion, the boolean mask of points that pass it, shape (n,)."""
    (x0, x1), (y0, y1) = params.box_x, params.box_y
    x, y = cloud.x, cloud.y
    return {
        "box": (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1),
        "static": np.abs(cloud.vr_comp) >= params.static_vr_min,
        "doppler": np.abs(cloud.vr) <= params.doppler_vr_max,
        "rcs": cloud.rcs >= params.rcs_thresh,
    }


def filter_mask(cloud: PointCloud, params: SaferadParams,
                in_region: np.ndarray | None = None) -> np.ndarray:
    """Set F: points passing every criterion, region points exempt from the lifted ones."""
    masks = criteria_masks(cloud, params)
    kept = np.ones(len(cloud), dtype=bool)
    for name, mask in masks.items():
        if in_region is not None and name in params.region_lifts:
            mask = mask | in_region
        kept &= mask
    return kept
