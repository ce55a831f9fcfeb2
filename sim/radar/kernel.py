"""The compiled scan loop: every stage of :mod:`sim.radar` for ``S`` scans in one call."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from saferad.frames import wrap_angle_kernel
from sim.radar.clutter import false_alarms, ghosts, ground_scatterers, lifted_false_alarms
from sim.radar.measurement import M_COLS, measure
from sim.radar.params import (
    I_ARRAY_BEAM,
    I_BODY_CELLS,
    I_CPI,
    I_FOV,
    I_GROUND_RATE,
    I_MAX_RANGE,
    I_MICRO,
    I_RANGE_RES,
    I_SEG_EXTENT,
    I_SPREAD,
    I_VEH_CELLS,
    I_VEH_EXTENT,
)
from sim.radar.receiver import D_COLS, D_GHOST, D_TGT, W_COLS, cell_returns, detect
from sim.radar.scatterers import (
    MAX_PIECES,
    N_COLS,
    body_scatterers,
    diffuse_scatterers,
    occluders,
    outline_scatterers,
    vehicle_centres,
)


@nb.njit(cache=True)
def sensor_pose(mt, ego):
    """World pose and velocity of a sensor mounted at ``mt = (x, y, yaw)`` (car frame) on an
    ego at ``ego = (x, y, yaw, v, yaw_rate)``: ``sx, sy, syaw, svx, svy`` (rigid body: the
    ego's speed along its heading plus the yaw rate's lever arm)."""
    ex, ey, eyaw, ev, ew = ego[0], ego[1], ego[2], ego[3], ego[4]
    c, sn = math.cos(eyaw), math.sin(eyaw)
    rxw, ryw = c * mt[0] - sn * mt[1], sn * mt[0] + c * mt[1]
    return ex + rxw, ey + ryw, eyaw + mt[2], ev * c - ew * ryw, ev * sn + ew * rxw


@nb.njit(cache=True)
def _seen(boxes, sx, sy, syaw, P):
    """Indices of the boxes a sensor at ``(sx, sy, syaw)`` may see (range and field of
    view, widened by each box's half diagonal)."""
    out = np.empty(boxes.shape[0], dtype=np.int64)
    k = 0
    for m in range(boxes.shape[0]):
        dx, dy = boxes[m, 0] - sx, boxes[m, 1] - sy
        rc = math.hypot(dx, dy)
        half = math.hypot(boxes[m, 3], boxes[m, 4])
        az = wrap_angle_kernel(math.atan2(dy, dx) - syaw)
        margin = math.asin(min(1.0, half / max(rc, 1e-9)))
        if rc - half < P[I_MAX_RANGE] and (abs(az) < P[I_FOV] + margin or rc <= half):
            out[k] = m
            k += 1
    return out[:k]


@nb.njit(cache=True)
def _scatter(B, boxes, vel, arc, cand, sx, sy, tc, P, rng):
    """Scatterers of every candidate target into ``B``; ``tc`` per-target constants
    (model, spacing, z_lo, z_hi, sigma m², aspect dB, swerling, height, phase, vehicle,
    centres share, wheelbase, hub height; :meth:`sim.radar.Targets.constants`)."""
    n = 0
    spread = P[I_SPREAD]
    fine = P[I_RANGE_RES] if P[I_VEH_CELLS] != 0.0 else 0.0
    body_beam = P[I_ARRAY_BEAM] if P[I_BODY_CELLS] != 0.0 else 0.0
    for m in cand:
        model = int(tc[m, 0])
        bx = (boxes[m, 0], boxes[m, 1], boxes[m, 2], boxes[m, 3], boxes[m, 4])
        zr = (tc[m, 2], tc[m, 3])
        if model == 0:
            sig = tc[m, 4]
            if tc.shape[1] > 12 and tc[m, 10] > 0.0:  # a vehicle's dominant centres
                n = vehicle_centres(B, n, sx, sy, bx, (vel[m, 0], vel[m, 1]),
                                    sig * tc[m, 10], spread, float(m), tc[m, 6], rng,
                                    tc[m, 11], tc[m, 12])
                sig = sig * (1.0 - tc[m, 10])
            n = outline_scatterers(B, n, sx, sy, bx, (vel[m, 0], vel[m, 1]), tc[m, 1], zr,
                                   sig, tc[m, 5], spread, float(m), tc[m, 6], rng,
                                   fine if tc[m, 9] != 0.0 else 0.0, P[I_ARRAY_BEAM],
                                   P[I_VEH_EXTENT] if tc[m, 9] != 0.0 else 0.0)
        elif model == 3:
            n = diffuse_scatterers(B, n, bx, tc[m, 1], zr, tc[m, 4], spread, float(m), rng)
        else:
            speed = math.hypot(vel[m, 0], vel[m, 1])
            n = body_scatterers(B, n, model, bx, speed, arc[m], tc[m, 8], tc[m, 7], tc[m, 4],
                                spread, P[I_MICRO], float(m), tc[m, 6], P[I_CPI], rng,
                                P[I_SEG_EXTENT], sx, sy, P[I_RANGE_RES], body_beam)
    return n


@nb.njit(cache=True)
def scatterer_bound(tc, boxes, ground_rate, fine=0.0, pieces=1):
    """Buffer rows for the scatterers of one scan: an upper bound over all targets, with
    their largest half sizes over the scans ``boxes`` (S, M, 5), plus the ground's Poisson
    ``ground_rate`` draw (to 8 standard deviations) and a margin. ``fine`` > 0: vehicles
    (``tc[:, 9]``) sampled down to ``fine`` m (``RadarParams.vehicle_cells``); three rows
    more for a vehicle with dominant centres (``tc[:, 10]`` > 0)."""
    total = 0.0
    for m in range(tc.shape[0]):
        a = b = -np.inf
        for s in range(boxes.shape[0]):
            a, b = max(a, boxes[s, m, 3]), max(b, boxes[s, m, 4])
        model, sp = int(tc[m, 0]), tc[m, 1]
        if model == 0 and fine > 0.0 and tc[m, 9] != 0.0:
            sp = min(sp, fine)
        if model == 0:  # outline: every edge
            total += 2.0 * (np.rint(2.0 * a / sp) + np.rint(2.0 * b / sp)) + 4.0
            if tc.shape[1] > 12 and tc[m, 10] > 0.0:  # dominant centres
                total += 3.0
        elif model == 3:  # diffuse
            total += np.rint(4.0 * a * b / (sp * sp)) + 1.0
        elif model == 4:  # group: three bodies
            total += 24.0 * pieces
        else:
            total += 8.0 * pieces
    return int(total) + int(ground_rate + 8.0 * math.sqrt(ground_rate) + 20) + 16


@nb.njit(cache=True)
def scan_bound(P, tc, boxes):
    """:func:`scatterer_bound` for the radar of the packed parameters ``P``: vehicles sampled
    per range cell with ``vehicle_cells``, body segments in up to ``MAX_PIECES`` pieces with
    ``body_cells``."""
    fine = P[I_RANGE_RES] if P[I_VEH_CELLS] != 0.0 else 0.0
    pieces = MAX_PIECES if P[I_BODY_CELLS] != 0.0 else 1
    return scatterer_bound(tc, boxes, P[I_GROUND_RATE], fine, pieces)


@nb.njit(cache=True)
def scan_kernel(P, mount, scan_mount, ego, boxes, vel, arc, tc, mirror, extra_d, box, discs,
                factor):
    """Detections of ``S`` scans, grouped by scan in request order: the measured fields
    ``M`` (:data:`~sim.radar.measurement.M_COLS` rows), per detection the target it
    belongs to (``tc.shape[0]`` for ghosts, ground and noise) and the count per scan.
    ``extra_d`` detection rows per scan on top of twice the scatterers' (the lowered
    threshold's false alarms). ``box`` the :class:`~sim.radar.rngbox.RngBox` of the
    generator to draw from."""
    rng = box.rng
    n_scans = scan_mount.shape[0]
    n_tgt = tc.shape[0]
    cap_b = scan_bound(P, tc, boxes) if n_scans else 0
    cap_d = n_scans * (2 * cap_b + 64 + extra_d)
    B = np.empty((cap_b, N_COLS))
    W = np.empty((cap_b, W_COLS))
    D = np.empty((cap_d, D_COLS))
    M = np.empty((M_COLS, cap_d))
    counts = np.zeros(n_scans, dtype=np.int64)
    nd = 0
    for s in range(n_scans):
        mt = mount[scan_mount[s]]
        sx, sy, syaw, svx, svy = sensor_pose(mt, ego[s])
        cand = _seen(boxes[s], sx, sy, syaw, P)
        n = _scatter(B, boxes[s], vel[s], arc[s], cand, sx, sy, tc, P, rng)
        n = ground_scatterers(B, n, sx, sy, syaw, P, rng)
        nc = cell_returns(B, n, sx, sy, syaw, svx, svy, P, W, boxes[s],
                          occluders(boxes[s], tc[:, 7], cand, sx, sy))
        nd0 = nd
        nd = detect(W, nc, float(s), P, D, nd, rng, discs, factor)
        walls = cand[mirror[cand]]
        if walls.shape[0]:
            nd = ghosts(D, nd0, nd, sx, sy, syaw, svx, svy, boxes[s], walls, P, rng)
        nd = false_alarms(D, nd, float(s), P, rng)
        nd = lifted_false_alarms(D, nd, float(s), sx, sy, syaw, discs, factor, P, rng)
        measure(D, M, nd0, nd, mt, ego[s], P, rng)
        counts[s] = nd - nd0
    owner = np.empty(nd, dtype=np.int64)
    for i in range(nd):
        t = int(D[i, D_TGT])
        owner[i] = t if t >= 0 and D[i, D_GHOST] == 0.0 else n_tgt
    return M[:, :nd], owner, counts
