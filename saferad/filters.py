"""The conventional filter cascade (SPEC 6): box, static, doppler and RCS criteria.

All bounds are inclusive as SPEC 6 writes them. A point inside an active criticality region
is exempt from the criteria its parameters lift (SPEC 7; the RCS criterion by default).
"""

from __future__ import annotations

import numba
import numpy as np

from saferad.params import FILTER_CRITERIA, SaferadParams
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
    if in_region is None:
        in_region = np.zeros(len(cloud), dtype=bool)
    elif in_region.shape != (len(cloud),) or in_region.dtype != bool:
        raise ValueError(f"in_region must be a boolean mask of shape ({len(cloud)},)")
    return filter_kernel(cloud.x, cloud.y, cloud.vr, cloud.vr_comp, cloud.rcs, in_region,
                         filter_config(params))


def filter_config(params: SaferadParams) -> np.ndarray:
    """The cascade's bounds and lifted criteria packed for :func:`filter_kernel`."""
    (x0, x1), (y0, y1) = params.box_x, params.box_y
    lifts = [float(c in params.region_lifts) for c in FILTER_CRITERIA]
    return np.array([x0, x1, y0, y1, params.static_vr_min, params.doppler_vr_max,
                     params.rcs_thresh, *lifts])


def base_config(params: SaferadParams) -> np.ndarray:
    """The base mask of SPEC 14.3 for :func:`filter_kernel`: box, static and doppler
    criteria, no RCS criterion and nothing lifted."""
    cfg = filter_config(params)
    cfg[6] = -np.inf
    cfg[7:] = 0.0
    return cfg


@numba.njit(cache=True, nogil=True)
def filter_kernel(x, y, vr, vr_comp, rcs, in_region, cfg):
    """Compiled cascade: the same inclusive tests as :func:`criteria_masks`."""
    n = x.shape[0]
    kept = np.empty(n, dtype=np.bool_)
    x0, x1, y0, y1, static_min, doppler_max, rcs_min = cfg[0], cfg[1], cfg[2], cfg[3], \
        cfg[4], cfg[5], cfg[6]
    lift_box, lift_static, lift_doppler, lift_rcs = cfg[7] > 0, cfg[8] > 0, cfg[9] > 0, \
        cfg[10] > 0
    for i in range(n):
        r = in_region[i]
        ok = (x0 <= x[i] <= x1 and y0 <= y[i] <= y1) or (r and lift_box)
        ok = ok and (abs(vr_comp[i]) >= static_min or (r and lift_static))
        ok = ok and (abs(vr[i]) <= doppler_max or (r and lift_doppler))
        ok = ok and (rcs[i] >= rcs_min or (r and lift_rcs))
        kept[i] = ok
    return kept
