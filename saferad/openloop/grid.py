"""The replay grid in one compiled call per sequence, sharing what configurations share.

Of the grid's configurations (metric, treatment, RCS threshold, criticality threshold):

* criticality depends only on the metric: the drive-tube metric is computed once per frame
  and the velocity metric once per sequence;
* a region history depends only on (metric, criticality threshold): each distinct one is
  kept once and its membership tested once per frame;
* the filter and DBSCAN depend on (region history or none, RCS threshold): one *pass* per
  distinct pair, whatever the other fields;
* set A is ``crit >= crit_thresh`` of the configuration's metric, counted per configuration.

Every step uses the pipeline's own kernels in the pipeline's order (SPEC 9), so each
configuration's counts equal those of its own :class:`saferad.Pipeline` pass exactly (the
replay tests hold the two paths to the same results). Configurations with SPEC 14
extensions are not handled here (they run their own pipeline passes).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numba
import numpy as np

from saferad.clustering import MAX_SPAN_CELLS, dbscan_kernel
from saferad.criticality import criticality_kernel, velocity_kernel
from saferad.evaluation import COUNT_KEYS, SetCounts
from saferad.filters import filter_config, filter_kernel
from saferad.params import SaferadParams
from saferad.regions import active_regions, inside_any, next_regions

_METRIC_ID = {"drive_tube": 0, "velocity": 1}


def grid_counts(frames: Any, states: np.ndarray, ev_frame: np.ndarray, B: np.ndarray,
                configs: Sequence[Any], base: SaferadParams
                ) -> tuple[dict[str, SetCounts], dict[str, np.ndarray]]:
    """SPEC 10 counts of every configuration over one sequence's frames, in one call.

    ``frames``: the framed sequence (``x, y, vr, vr_comp, rcs, offsets, pose_x, pose_y,
    pose_yaw``); ``states`` (n_frames, N, 6) the plans; ``ev_frame`` (n_frames,) the
    evaluated frames; ``B`` (n_points,) the ground truth. ``configs`` have ``metric``,
    ``treatment``, ``rcs_thresh``, ``crit_thresh`` and ``key``. Returns the counts by key
    (``cycles`` = evaluated frames) and the criticality of every point per metric used.
    """
    hists: dict[tuple[int, float], int] = {}
    passes: dict[tuple[int, float], int] = {}
    cfg_pass, cfg_metric, cfg_crit = [], [], []
    for c in configs:
        m = _METRIC_ID[c.metric]
        h = -1
        if c.treatment == "posteriori":
            h = hists.setdefault((m, c.crit_thresh), len(hists))
        cfg_pass.append(passes.setdefault((h, c.rcs_thresh), len(passes)))
        cfg_metric.append(m)
        cfg_crit.append(c.crit_thresh)
    hist_metric = np.array([m for m, _ in hists], dtype=np.int64)
    hist_crit = np.array([t for _, t in hists], dtype=np.float64)
    pass_hist = np.array([h for h, _ in passes], dtype=np.int64)
    pass_cfg = np.stack([filter_config(base.replace(rcs_thresh=r)) for _, r in passes])
    need_dt = any(c.metric == "drive_tube" for c in configs)
    reversing = states[:, :, 2].sum(axis=1) < 0.0 if states.shape[0] else \
        np.zeros(0, dtype=bool)
    p = base
    crit_cfg = np.array([p.d_front, p.d_rear, p.tube_half_width, p.insecurity_zone, p.v_max,
                         p.t_react, p.a_brake, p.vel_crit_offset, p.vel_crit_span])
    counts, crit_dt, crit_vel = grid_kernel(
        frames.x, frames.y, frames.vr, frames.vr_comp, frames.rcs, frames.offsets,
        frames.pose_x, frames.pose_y, frames.pose_yaw, np.ascontiguousarray(states),
        reversing, ev_frame, B, need_dt, crit_cfg, np.asarray(p.region_radii, dtype=float),
        p.eps, p.min_pts, hist_metric, hist_crit, pass_hist, pass_cfg,
        np.array(cfg_pass, dtype=np.int64), np.array(cfg_metric, dtype=np.int64),
        np.array(cfg_crit, dtype=np.float64))
    cycles = int(np.count_nonzero(ev_frame))
    out = {}
    for k, c in enumerate(configs):
        sc = SetCounts(**{name: int(v) for name, v in zip(COUNT_KEYS, counts[k], strict=True)})
        sc.cycles = cycles
        out[c.key] = sc
    crits = {"velocity": crit_vel}
    if need_dt:
        crits["drive_tube"] = crit_dt
    return out, crits


@numba.njit(cache=True, nogil=True)
def grid_kernel(x, y, vr, vr_comp, rcs, offsets, pose_x, pose_y, pose_yaw, states, reversing,
                ev_frame, B, need_dt, crit_cfg, radii, eps, min_pts, hist_metric, hist_crit,
                pass_hist, pass_cfg, cfg_pass, cfg_metric, cfg_crit):
    """Every frame, every history, every pass, every configuration: counts (K, 9) in the
    order of ``COUNT_KEYS``, and the drive-tube and velocity criticality of every point."""
    npts = x.shape[0]
    n_frames = offsets.shape[0] - 1
    n_hist = hist_metric.shape[0]
    n_pass = pass_hist.shape[0]
    n_cfg = cfg_pass.shape[0]
    crit_dt = np.zeros(npts)
    crit_vel = velocity_kernel(vr_comp, crit_cfg[7], crit_cfg[8])
    counts = np.zeros((n_cfg, 9), dtype=np.int64)
    hcx = [np.empty(0) for _ in range(n_hist)]
    hcy = [np.empty(0) for _ in range(n_hist)]
    hbirth = [np.empty(0, dtype=np.int64) for _ in range(n_hist)]
    ones = np.ones(npts, dtype=np.int64)
    for i in range(n_frames):
        a, b = offsets[i], offsets[i + 1]
        n = b - a
        fx, fy = x[a:b], y[a:b]
        if need_dt:  # 1. criticality, once per frame
            crit_dt[a:b] = criticality_kernel(fx, fy, states[i], reversing[i], crit_cfg[0],
                                              crit_cfg[1], crit_cfg[2], crit_cfg[3],
                                              crit_cfg[4], crit_cfg[5], crit_cfg[6])[0]
        c, s = np.cos(pose_yaw[i]), np.sin(pose_yaw[i])
        wx = pose_x[i] + c * fx - s * fy
        wy = pose_y[i] + s * fx + c * fy
        # 2. membership per region history, then 5.-6. its next state
        in_reg = np.zeros((n_hist, n), dtype=np.bool_)
        for h in range(n_hist):
            acx, acy, ar = active_regions(hcx[h], hcy[h], hbirth[h], radii, i)
            in_reg[h] = inside_any(wx, wy, acx, acy, ar)
            crit = crit_dt[a:b] if hist_metric[h] == 0 else crit_vel[a:b]
            critical = crit >= hist_crit[h]
            hcx[h], hcy[h], hbirth[h] = next_regions(hcx[h], hcy[h], hbirth[h], wx[critical],
                                                     wy[critical], i, radii.shape[0])
        if not ev_frame[i]:
            continue  # the frame still moves the regions on, but is not counted
        # 3.-4. filter and DBSCAN per pass
        kept = np.zeros((n_pass, n), dtype=np.bool_)
        clustered = np.zeros((n_pass, n), dtype=np.bool_)
        no_region = np.zeros(n, dtype=np.bool_)
        for q in range(n_pass):
            region = in_reg[pass_hist[q]] if pass_hist[q] >= 0 else no_region
            kq = filter_kernel(fx, fy, vr[a:b], vr_comp[a:b], rcs[a:b], region, pass_cfg[q])
            kept[q] = kq
            idx = np.flatnonzero(kq)
            if idx.shape[0]:
                kx, ky = fx[idx], fy[idx]
                if max(kx.max() - kx.min(), ky.max() - ky.min()) / eps > MAX_SPAN_CELLS:
                    raise ValueError("kept points span more than 1e8 eps; use a larger eps")
                lab = dbscan_kernel(kx, ky, eps, ones[:idx.shape[0]], min_pts)
                for j in range(idx.shape[0]):
                    clustered[q, idx[j]] = lab[j] >= 0
        # SPEC 10 counts per configuration
        bf = B[a:b]
        for k in range(n_cfg):
            q = cfg_pass[k]
            crit = crit_dt[a:b] if cfg_metric[k] == 0 else crit_vel[a:b]
            thr = cfg_crit[k]
            row = counts[k]
            for j in range(n):
                A_ = crit[j] >= thr
                F_ = kept[q, j]
                C_ = clustered[q, j]
                B_ = bf[j]
                row[0] += 1
                row[1] += F_
                row[2] += A_
                row[3] += B_
                row[4] += A_ and B_
                row[5] += C_
                row[6] += B_ and C_
                row[7] += B_ and not F_
                row[8] += B_ and F_ and not C_
    return counts, crit_dt, crit_vel
