"""Scattering centres of every target a sensor sees, and line-of-sight occlusion (compiled).

Scatterers are rows of a buffer ``B`` with the columns below (world frame, m, m/s, m²):
outline targets (cars, walls, kerbs, poles, pillars) return from scatterers spaced along
their *visible* edges; diffuse targets (vegetation) from scatterers inside their footprint;
pedestrians, groups and cyclists from body segments with their own height, RCS share and
velocity (:mod:`sim.radar.gait`). Occlusion is tested per scatterer against every other
box of the scan, with heights: a box hides a scatterer when the ray passes below its top.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from sim.radar.gait import cyclist_segments, group_segments, pedestrian_segments

#: Columns of the scatterer buffer.
C_X, C_Y, C_Z, C_SIG, C_VX, C_VY, C_TGT, C_SW, C_DVX, C_DVY = range(10)
N_COLS = 10
#: Scattering models of :class:`sim.TargetClass` (``model``).
MODELS = {"outline": 0, "pedestrian": 1, "cyclist": 2, "diffuse": 3, "group": 4}
# edges of a box in its own frame: normal (nx, ny); front, rear, left, right
_NX = np.array([1.0, -1.0, 0.0, 0.0])
_NY = np.array([0.0, 0.0, 1.0, -1.0])


@nb.njit(cache=True)
def _put(B, n, x, y, z, sig, vx, vy, tgt, sw, dvx=0.0, dvy=0.0):
    """Append one scatterer; ``dvx, dvy`` its velocity change within the CPI (m/s)."""
    if n < B.shape[0]:
        B[n, C_X], B[n, C_Y], B[n, C_Z], B[n, C_SIG] = x, y, z, sig
        B[n, C_VX], B[n, C_VY], B[n, C_TGT], B[n, C_SW] = vx, vy, tgt, sw
        B[n, C_DVX], B[n, C_DVY] = dvx, dvy
        return n + 1
    return n


@nb.njit(cache=True)
def outline_scatterers(B, n, sx, sy, box, vel, spacing, zr, sig, aspect_db, spread, tgt, sw,
                       rng):
    """Scatterers along the edges of ``box = (cx, cy, h, a, b)`` that face the sensor at
    ``(sx, sy)``: one per ``spacing`` m, jittered, with the edge's share of ``sig`` (m²)
    ``L cos(incidence) / (2a + 2b)``, an aspect loss ``aspect_db sin²`` and a log-normal
    spread; heights uniform in ``zr``. Returns the new row count."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    ux, uy = c * (sx - cx) + s * (sy - cy), -s * (sx - cx) + c * (sy - cy)
    norm = math.exp(-0.5 * (spread * math.log(10.0) / 10.0) ** 2)
    for e in range(4):
        nx, ny = _NX[e], _NY[e]
        half = b if nx != 0.0 else a
        mx, my = nx * a, ny * b
        dx, dy = ux - mx, uy - my
        d = math.hypot(dx, dy)
        cos_e = (nx * dx + ny * dy) / max(d, 1e-9)
        if cos_e <= 0.0:
            continue
        k = max(1, int(round(2.0 * half / spacing)))
        share = sig * 2.0 * half * cos_e / (2.0 * a + 2.0 * b) / k
        share *= 10.0 ** (-aspect_db * (1.0 - cos_e * cos_e) / 10.0)
        for j in range(k):
            along = -half + (j + rng.random()) * 2.0 * half / k
            lx = mx + (0.0 if nx != 0.0 else along)
            ly = my + (along if nx != 0.0 else 0.0)
            f = 10.0 ** (spread * rng.standard_normal() / 10.0) * norm
            z = zr[0] + (zr[1] - zr[0]) * rng.random()
            n = _put(B, n, cx + c * lx - s * ly, cy + s * lx + c * ly, z, share * f,
                     vel[0], vel[1], tgt, sw)
    return n


@nb.njit(cache=True)
def diffuse_scatterers(B, n, box, spacing, zr, sig, spread, tgt, rng):
    """Scatterers uniform inside ``box`` (vegetation): ``area / spacing²`` of them sharing
    ``sig`` (m²), Swerling I each."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    k = max(1, int(round(4.0 * a * b / (spacing * spacing))))
    norm = math.exp(-0.5 * (spread * math.log(10.0) / 10.0) ** 2)
    for _ in range(k):
        lx, ly = a * (2.0 * rng.random() - 1.0), b * (2.0 * rng.random() - 1.0)
        f = 10.0 ** (spread * rng.standard_normal() / 10.0) * norm
        z = zr[0] + (zr[1] - zr[0]) * rng.random()
        n = _put(B, n, cx + c * lx - s * ly, cy + s * lx + c * ly, z, sig / k * f, 0.0, 0.0,
                 tgt, 1.0)
    return n


@nb.njit(cache=True)
def _segments(model, speed, s_arc, phase, height, a, b):
    if model == 1:
        return pedestrian_segments(speed, s_arc, phase, height)
    if model == 2:
        return cyclist_segments(speed, s_arc, phase, height)
    return group_segments(speed, s_arc, phase, height, a, b)


@nb.njit(cache=True)
def body_scatterers(B, n, model, box, speed, s_arc, phase, height, sig, spread, micro, tgt,
                    sw, cpi, rng):
    """Segments of a pedestrian (1), cyclist (2) or group (4) at arc length ``s_arc`` (m)
    along its path, heading ``box[2]``, walking at ``speed`` (m/s). ``micro`` 0 moves every
    segment with the body (no micro-Doppler). Each segment carries its velocity change
    within the coherent processing interval ``cpi`` (s): its Doppler smear."""
    seg = _segments(model, speed, s_arc, phase, height, box[3], box[4])
    later = _segments(model, speed, s_arc + speed * cpi, phase, height, box[3], box[4])
    cx, cy, h = box[0], box[1], box[2]
    c, s = math.cos(h), math.sin(h)
    norm = math.exp(-0.5 * (spread * math.log(10.0) / 10.0) ** 2)
    for i in range(seg.shape[0]):
        along, lat, z, share, v_along = seg[i, 0], seg[i, 1], seg[i, 2], seg[i, 3], seg[i, 4]
        dv = 0.0
        if micro == 0.0:
            v_along = speed
        else:
            dv = later[i, 4] - v_along
        f = 10.0 ** (spread * rng.standard_normal() / 10.0) * norm
        n = _put(B, n, cx + c * along - s * lat, cy + s * along + c * lat, z, sig * share * f,
                 v_along * c, v_along * s, tgt, sw, dv * c, dv * s)
    return n


@nb.njit(cache=True)
def ray_blocked(sx, sy, hs, qx, qy, qz, box, top):
    """True if the ray from the sensor ``(sx, sy)`` at height ``hs`` to the scatterer
    ``(qx, qy, qz)`` enters ``box`` (slab test) below the box's height ``top`` (m)."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    px, py = c * (sx - cx) + s * (sy - cy), -s * (sx - cx) + c * (sy - cy)
    ex, ey = c * (qx - cx) + s * (qy - cy), -s * (qx - cx) + c * (qy - cy)
    dx, dy = ex - px, ey - py
    t0, t1 = 0.0, 1.0
    for p0, d, lim in ((px, dx, a), (py, dy, b)):
        if abs(d) < 1e-12:
            if abs(p0) > lim:
                return False
        else:
            ta, tb = (-lim - p0) / d, (lim - p0) / d
            if ta > tb:
                ta, tb = tb, ta
            t0, t1 = max(t0, ta), min(t1, tb)
            if t0 > t1:
                return False
    if t1 >= 1.0 - 1e-9 and t0 >= 1.0 - 1e-6:
        return False  # only touches the box at the scatterer itself
    return hs + t0 * (qz - hs) < top


@nb.njit(cache=True)
def occlude(B, n0, n, sx, sy, hs, boxes, tops, cand):
    """Drop (in place, compacting rows ``n0 .. n``) scatterers hidden by a box of ``cand``
    (indices into ``boxes``, shape (M, 5)) other than their own. Returns the new count."""
    k = n0
    for i in range(n0, n):
        qx, qy, qz, own = B[i, C_X], B[i, C_Y], B[i, C_Z], int(B[i, C_TGT])
        rq = math.hypot(qx - sx, qy - sy)
        hidden = False
        for j in cand:
            if j == own:
                continue
            bx = boxes[j]
            rad = math.hypot(bx[3], bx[4])
            # cheap reject: the box's bounding circle misses the ray
            wx, wy = bx[0] - sx, bx[1] - sy
            along = (wx * (qx - sx) + wy * (qy - sy)) / max(rq, 1e-9)
            if along < -rad or along > rq + rad:
                continue
            perp = abs(wx * (qy - sy) - wy * (qx - sx)) / max(rq, 1e-9)
            if perp > rad:
                continue
            if ray_blocked(sx, sy, hs, qx, qy, qz, (bx[0], bx[1], bx[2], bx[3], bx[4]),
                           tops[j]):
                hidden = True
                break
        if not hidden:
            if k != i:
                B[k, :] = B[i, :]
            k += 1
    return k
