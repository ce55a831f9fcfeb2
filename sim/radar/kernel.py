"""The compiled scan loop: every stage of :mod:`sim.radar` for ``S`` scans in one call."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from sim.radar.clutter import false_alarms, ghosts, ground_scatterers, lifted_false_alarms
from sim.radar.measurement import M_COLS, measure
from sim.radar.params import I_CPI, I_FOV, I_MAX_RANGE, I_MICRO, I_SENSOR_H, I_SPREAD
from sim.radar.receiver import D_COLS, cell_returns, detect
from sim.radar.scatterers import (
    N_COLS,
    body_scatterers,
    diffuse_scatterers,
    occlude,
    outline_scatterers,
)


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
        az = (math.atan2(dy, dx) - syaw + math.pi) % (2.0 * math.pi) - math.pi
        margin = math.asin(min(1.0, half / max(rc, 1e-9)))
        if rc - half < P[I_MAX_RANGE] and (abs(az) < P[I_FOV] + margin or rc <= half):
            out[k] = m
            k += 1
    return out[:k]


@nb.njit(cache=True)
def _scatter(B, boxes, vel, arc, cand, sx, sy, tc, P, rng):
    """Scatterers of every candidate target into ``B``; ``tc`` per-target constants
    (model, spacing, z_lo, z_hi, sigma m², aspect dB, swerling, height, phase)."""
    n = 0
    spread = P[I_SPREAD]
    for m in cand:
        model = int(tc[m, 0])
        bx = (boxes[m, 0], boxes[m, 1], boxes[m, 2], boxes[m, 3], boxes[m, 4])
        zr = (tc[m, 2], tc[m, 3])
        if model == 0:
            n = outline_scatterers(B, n, sx, sy, bx, (vel[m, 0], vel[m, 1]), tc[m, 1], zr,
                                   tc[m, 4], tc[m, 5], spread, float(m), tc[m, 6], rng)
        elif model == 3:
            n = diffuse_scatterers(B, n, bx, tc[m, 1], zr, tc[m, 4], spread, float(m), rng)
        else:
            speed = math.hypot(vel[m, 0], vel[m, 1])
            n = body_scatterers(B, n, model, bx, speed, arc[m], tc[m, 8], tc[m, 7], tc[m, 4],
                                spread, P[I_MICRO], float(m), tc[m, 6], P[I_CPI], rng)
    return n


@nb.njit(cache=True)
def scan_kernel(P, mount, scan_mount, ego, boxes, vel, arc, tc, mirror, cap_b, cap_d, rng,
                discs, factor):
    """Detections of ``S`` scans: returns ``D`` (rows of :mod:`sim.radar.receiver`'s
    columns) and ``M`` (measured fields), grouped by scan in request order."""
    n_scans = scan_mount.shape[0]
    B = np.empty((cap_b, N_COLS))
    W = np.empty((cap_b, 11))
    D = np.empty((cap_d, D_COLS))
    M = np.empty((cap_d, M_COLS))
    nd = 0
    for s in range(n_scans):
        mt = mount[scan_mount[s]]
        ex, ey, eyaw, ev, ew = ego[s, 0], ego[s, 1], ego[s, 2], ego[s, 3], ego[s, 4]
        c, sn = math.cos(eyaw), math.sin(eyaw)
        rxw, ryw = c * mt[0] - sn * mt[1], sn * mt[0] + c * mt[1]
        sx, sy, syaw = ex + rxw, ey + ryw, eyaw + mt[2]
        svx, svy = ev * c - ew * ryw, ev * sn + ew * rxw
        cand = _seen(boxes[s], sx, sy, syaw, P)
        n = _scatter(B, boxes[s], vel[s], arc[s], cand, sx, sy, tc, P, rng)
        n = ground_scatterers(B, n, sx, sy, syaw, P, rng)
        n = occlude(B, 0, n, sx, sy, P[I_SENSOR_H], boxes[s], tc[:, 7], cand)
        nc = cell_returns(B, n, sx, sy, syaw, svx, svy, P, W)
        nd0 = nd
        nd = detect(W, nc, float(s), P, D, nd, rng, discs, factor)
        walls = cand[mirror[cand]]
        if walls.shape[0]:
            nd = ghosts(D, nd0, nd, sx, sy, syaw, svx, svy, boxes[s], walls, P, rng)
        nd = false_alarms(D, nd, float(s), P, rng)
        nd = lifted_false_alarms(D, nd, float(s), sx, sy, syaw, discs, factor, P, rng)
        measure(D, M, nd0, nd, mt, ego[s], P, rng)
    return D[:nd], M[:nd]
