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

#: Columns of the scatterer buffer (``C_DZ``: half the vertical extent over which the
#: scatterer's RCS is spread, m; 0 a point).
C_X, C_Y, C_Z, C_SIG, C_VX, C_VY, C_TGT, C_SW, C_DVX, C_DVY, C_DZ = range(11)
N_COLS = 11
#: Scattering models of :class:`sim.TargetClass` (``model``).
MODELS = {"outline": 0, "pedestrian": 1, "cyclist": 2, "diffuse": 3, "group": 4}
# edges of a box in its own frame: normal (nx, ny); front, rear, left, right
_NX = np.array([1.0, -1.0, 0.0, 0.0])
_NY = np.array([0.0, 0.0, 1.0, -1.0])


@nb.njit(cache=True)
def _spread_norm(spread):
    """The mean-power normaliser of a log-normal spread of ``spread`` dB: the factor that
    makes ``10^(spread N / 10)`` average to 1 over N ~ N(0, 1)."""
    return math.exp(-0.5 * (spread * math.log(10.0) / 10.0) ** 2)


@nb.njit(cache=True)
def _spread_draw(spread, norm, rng):
    """One scatterer's log-normal RCS factor (mean 1; ``norm`` from :func:`_spread_norm`)."""
    return 10.0 ** (spread * rng.standard_normal() / 10.0) * norm


@nb.njit(cache=True)
def _put(B, n, x, y, z, sig, vx, vy, tgt, sw, dvx=0.0, dvy=0.0, dz=0.0):
    """Append one scatterer; ``dvx, dvy`` its velocity change within the CPI (m/s), ``dz``
    its vertical half extent (m)."""
    if n < B.shape[0]:
        B[n, C_X], B[n, C_Y], B[n, C_Z], B[n, C_SIG] = x, y, z, sig
        B[n, C_VX], B[n, C_VY], B[n, C_TGT], B[n, C_SW] = vx, vy, tgt, sw
        B[n, C_DVX], B[n, C_DVY], B[n, C_DZ] = dvx, dvy, dz
        return n + 1
    return n


@nb.njit(cache=True)
def outline_scatterers(B, n, sx, sy, box, vel, spacing, zr, sig, aspect_db, spread, tgt, sw,
                       rng, fine=0.0, beam=0.0, extent=0.0):
    """Scatterers along the edges of ``box = (cx, cy, h, a, b)`` that face the sensor at
    ``(sx, sy)``: one per ``spacing`` m, jittered, with the edge's share of ``sig`` (m²)
    ``L cos(incidence) / (2a + 2b)``, an aspect loss ``aspect_db sin²`` and a log-normal
    spread; heights uniform in ``zr``. ``fine`` > 0 (``RadarParams.vehicle_cells``): an
    edge whose nearest point is ``r`` from the sensor is sampled every
    ``min(spacing, max(fine, r beam))`` m (one scatterer per resolution cell of range
    ``fine`` and angle ``beam`` rad where those cells are shorter than ``spacing``; the
    edge's share of ``sig`` is the same). ``extent`` > 0 (``RadarParams.vehicle_extent``):
    each scatterer at the centre of ``zr`` with its RCS spread over ``extent`` times its
    height (column ``C_DZ``) instead of at a height drawn in it. Returns the new row count."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    ux, uy = c * (sx - cx) + s * (sy - cy), -s * (sx - cx) + c * (sy - cy)
    norm = _spread_norm(spread)
    for e in range(4):
        nx, ny = _NX[e], _NY[e]
        half = b if nx != 0.0 else a
        mx, my = nx * a, ny * b
        dx, dy = ux - mx, uy - my
        d = math.hypot(dx, dy)
        cos_e = (nx * dx + ny * dy) / max(d, 1e-9)
        if cos_e <= 0.0:
            continue
        sp = spacing
        if fine > 0.0:  # the edge's point nearest the sensor sets the cell length
            if nx != 0.0:
                r_near = math.hypot(dx, uy - min(max(uy, -b), b))
            else:
                r_near = math.hypot(ux - min(max(ux, -a), a), dy)
            sp = min(spacing, max(fine, r_near * beam))
        k = max(1, int(round(2.0 * half / sp)))
        share = sig * 2.0 * half * cos_e / (2.0 * a + 2.0 * b) / k
        share *= 10.0 ** (-aspect_db * (1.0 - cos_e * cos_e) / 10.0)
        for j in range(k):
            along = -half + (j + rng.random()) * 2.0 * half / k
            lx = mx + (0.0 if nx != 0.0 else along)
            ly = my + (along if nx != 0.0 else 0.0)
            f = _spread_draw(spread, norm, rng)
            px, py = cx + c * lx - s * ly, cy + s * lx + c * ly
            z = zr[0] + (zr[1] - zr[0]) * rng.random()  # drawn either way: one stream
            dz = 0.0
            if extent > 0.0:
                z, dz = 0.5 * (zr[0] + zr[1]), 0.5 * extent * (zr[1] - zr[0])
            n = _put(B, n, px, py, z, share * f, vel[0], vel[1], tgt, sw, 0.0, 0.0, dz)
    return n


#: Dominant centres of a box vehicle (``TargetClass.centres``, radar19): the wheel houses
#: at the class's axles (``TargetClass.wheelbase`` about the box's centre) and wheel-hub
#: height (``TargetClass.hub_height``), the bumper / lamp corner and a face's specular point
#: at ``BUMPER_Z`` [K] (m).
BUMPER_Z = 0.5


@nb.njit(cache=True)
def centre_layout(ux, uy, a, b, wheelbase, hub):
    """The dominant centres of a box of half sizes ``a`` (along its heading) and ``b`` seen
    from ``(ux, uy)`` in the box's frame: three rows ``(x, y, z, weight)`` (box frame, the
    weights of the share summing to 1; rows of weight 0 are unused, all three with the
    sensor inside the box). A flank faces the sensor (``|uy| > b``): its two wheel houses
    at ``x = ± wheelbase / 2``, height ``hub``, and the point
    of that flank nearest the sensor (its specular point when ``|ux| <= a``, else the
    corner), a third each; otherwise the front or rear face's specular point ``(± a, uy)``,
    all of it."""
    out = np.zeros((3, 4))
    if abs(uy) > b:
        side = 1.0 if uy > 0.0 else -1.0
        wx = 0.5 * wheelbase
        out[0, 0], out[0, 1], out[0, 2], out[0, 3] = -wx, side * b, hub, 1.0 / 3.0
        out[1, 0], out[1, 1], out[1, 2], out[1, 3] = wx, side * b, hub, 1.0 / 3.0
        out[2, 0], out[2, 1] = min(max(ux, -a), a), side * b
        out[2, 2], out[2, 3] = BUMPER_Z, 1.0 / 3.0
        return out
    if abs(ux) > a:
        out[0, 0], out[0, 1] = (a if ux > 0.0 else -a), uy
        out[0, 2], out[0, 3] = BUMPER_Z, 1.0
    return out


@nb.njit(cache=True)
def vehicle_centres(B, n, sx, sy, box, vel, sig, spread, tgt, sw, rng, wheelbase, hub):
    """The :func:`centre_layout` centres (axles ``wheelbase`` apart, hubs at ``hub`` m) of
    ``box = (cx, cy, h, a, b)`` seen from the
    sensor at ``(sx, sy)``: points moving with the body, each its weight of ``sig`` (m²)
    times a log-normal spread (as an outline scatterer's), Swerling ``sw``. Returns the new
    row count."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    ux, uy = c * (sx - cx) + s * (sy - cy), -s * (sx - cx) + c * (sy - cy)
    norm = _spread_norm(spread)
    lay = centre_layout(ux, uy, a, b, wheelbase, hub)
    for i in range(lay.shape[0]):
        if lay[i, 3] == 0.0:
            continue
        lx, ly = lay[i, 0], lay[i, 1]
        f = _spread_draw(spread, norm, rng)
        n = _put(B, n, cx + c * lx - s * ly, cy + s * lx + c * ly, lay[i, 2],
                 sig * lay[i, 3] * f, vel[0], vel[1], tgt, sw)
    return n


@nb.njit(cache=True)
def diffuse_scatterers(B, n, box, spacing, zr, sig, spread, tgt, rng):
    """Scatterers uniform inside ``box`` (vegetation): ``area / spacing²`` of them sharing
    ``sig`` (m²), Swerling I each."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    k = max(1, int(round(4.0 * a * b / (spacing * spacing))))
    norm = _spread_norm(spread)
    for _ in range(k):
        lx, ly = a * (2.0 * rng.random() - 1.0), b * (2.0 * rng.random() - 1.0)
        f = _spread_draw(spread, norm, rng)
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


#: Most scatterers one body segment is split into with ``RadarParams.body_cells``.
MAX_PIECES = 8


@nb.njit(cache=True)
def segment_pieces(px, py, half, sx, sy, range_res, beam):
    """Resolution cells spanned by a segment at ``(px, py)`` with a horizontal extent of
    ``± half`` m, seen from the sensor at ``(sx, sy)``: the extent over the cell length
    ``max(range_res, r beam)`` at its range ``r`` (``outline_scatterers``' ``fine`` rule),
    rounded, in 1 .. :data:`MAX_PIECES`; 1 for a point or ``beam`` 0."""
    if half <= 0.0 or beam <= 0.0:
        return 1
    r = math.hypot(px - sx, py - sy)
    k = int(round(2.0 * half / max(range_res, r * beam)))
    return min(MAX_PIECES, max(1, k))


@nb.njit(cache=True)
def body_scatterers(B, n, model, box, speed, s_arc, phase, height, sig, spread, micro, tgt,
                    sw, cpi, rng, extent=0.0, sx=0.0, sy=0.0, range_res=0.15, beam=0.0):
    """Segments of a pedestrian (1), cyclist (2) or group (4) at arc length ``s_arc`` (m)
    along its path, heading ``box[2]``, walking at ``speed`` (m/s). ``micro`` 0 moves every
    segment with the body (no micro-Doppler). Each segment carries its velocity change
    within the coherent processing interval ``cpi`` (s): its Doppler smear, and ``extent``
    times its vertical half extent (:mod:`sim.radar.gait`; 0: points). ``beam`` > 0
    (``RadarParams.body_cells``, the array beam in rad): a segment with a horizontal
    extent returns from each of the :func:`segment_pieces` resolution cells it spans as
    seen from the sensor at ``(sx, sy)``, that many scatterers evenly over the extent
    sharing its RCS (each with its own spread and fluctuation: different parts of the
    body); 0: every segment one scatterer at its centre."""
    seg = _segments(model, speed, s_arc, phase, height, box[3], box[4])
    later = _segments(model, speed, s_arc + speed * cpi, phase, height, box[3], box[4])
    cx, cy, h = box[0], box[1], box[2]
    c, s = math.cos(h), math.sin(h)
    norm = _spread_norm(spread)
    for i in range(seg.shape[0]):
        along, lat, z, share, v_along = seg[i, 0], seg[i, 1], seg[i, 2], seg[i, 3], seg[i, 4]
        dv = 0.0
        if micro == 0.0:
            v_along = speed
        else:
            dv = later[i, 4] - v_along
        px, py = cx + c * along - s * lat, cy + s * along + c * lat
        half = seg[i, 6]
        ax, ay = math.cos(h + seg[i, 7]), math.sin(h + seg[i, 7])
        k = segment_pieces(px, py, half, sx, sy, range_res, beam)
        for j in range(k):
            off = 0.0 if k == 1 else half * (-1.0 + (2.0 * j + 1.0) / k)
            f = _spread_draw(spread, norm, rng)
            n = _put(B, n, px + off * ax, py + off * ay, z, sig * share * f / k,
                     v_along * c, v_along * s, tgt, sw, dv * c, dv * s, extent * seg[i, 5])
    return n


@nb.njit(cache=True)
def ray_blocked(sx, sy, hs, qx, qy, qz, box, top):
    """True if the ray from the sensor ``(sx, sy)`` at height ``hs`` to the scatterer
    ``(qx, qy, qz)`` enters ``box`` (slab test) below the box's height ``top`` (m)."""
    cx, cy, h, a, b = box
    c, s = math.cos(h), math.sin(h)
    px, py = c * (sx - cx) + s * (sy - cy), -s * (sx - cx) + c * (sy - cy)
    return _slab(px, py, c, s, cx, cy, a, b, hs, qx, qy, qz, top)


@nb.njit(cache=True)
def _slab(px, py, c, s, cx, cy, a, b, hs, qx, qy, qz, top):
    """:func:`ray_blocked` with the box's heading ``(c, s)`` and the sensor in the box
    frame ``(px, py)`` given (per box, not per ray)."""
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


#: Columns of an occluder table row (:func:`occluders`): box index, top (m), bounding
#: radius (m), nearest distance of the bounding circle from the sensor (m), azimuth of the
#: box centre and half-width of the circle's angular extent (rad; -1 when the sensor is
#: inside the circle); the box's heading (cos, sin) and the sensor in the box frame (m).
O_IDX, O_TOP, O_RAD, O_NEAR, O_AZ, O_HALF, O_C, O_S, O_PX, O_PY = range(10)
#: Margin (m, rad) of the culling tests: far beyond rounding, so a culled box could never
#: have blocked the ray (the culled test gives the plain test's result).
_CULL = 1e-6


@nb.njit(cache=True)
def occluders(boxes, tops, cand, sx, sy):
    """The candidate boxes ``cand`` (indices into ``boxes``, shape (M, 5)) as seen from the
    sensor at ``(sx, sy)``, nearest first (columns ``O_*``), for :func:`hidden`."""
    k = cand.shape[0]
    occ = np.empty((k, 10))
    for q in range(k):
        j = cand[q]
        cx, cy = boxes[j, 0], boxes[j, 1]
        rad = math.hypot(boxes[j, 3], boxes[j, 4])
        dx, dy = cx - sx, cy - sy
        d = math.hypot(dx, dy)
        occ[q, O_IDX], occ[q, O_TOP], occ[q, O_RAD] = j, tops[j], rad
        occ[q, O_NEAR] = d - rad
        occ[q, O_AZ] = math.atan2(dy, dx)
        occ[q, O_HALF] = math.asin(rad / d) if d > rad + _CULL else -1.0
        c, s = math.cos(boxes[j, 2]), math.sin(boxes[j, 2])  # as ray_blocked's
        occ[q, O_C], occ[q, O_S] = c, s
        occ[q, O_PX] = c * (sx - cx) + s * (sy - cy)
        occ[q, O_PY] = -s * (sx - cx) + c * (sy - cy)
    return occ[np.argsort(occ[:, O_NEAR], kind="mergesort")]


@nb.njit(cache=True)
def hidden(sx, sy, hs, qx, qy, qz, own, rq, az, boxes, occ):
    """True if a box of the occluder table ``occ`` (:func:`occluders`) other than ``own``
    hides the scatterer ``(qx, qy, qz)`` at distance ``rq`` and world azimuth ``az`` from
    the sensor (:func:`ray_blocked`). Boxes whose bounding circle lies beyond the scatterer
    or outside the ray's direction are skipped: they cannot block it."""
    for q in range(occ.shape[0]):
        if occ[q, O_NEAR] > rq + _CULL:
            return False  # this box and every later one lie beyond the scatterer
        j = int(occ[q, O_IDX])
        if j == own:
            continue
        half = occ[q, O_HALF]
        if half >= 0.0:
            da = az - occ[q, O_AZ]
            if da > math.pi:
                da -= 2.0 * math.pi
            elif da < -math.pi:
                da += 2.0 * math.pi
            if abs(da) > half + _CULL:
                continue
        if _slab(occ[q, O_PX], occ[q, O_PY], occ[q, O_C], occ[q, O_S], boxes[j, 0],
                 boxes[j, 1], boxes[j, 3], boxes[j, 4], hs, qx, qy, qz, occ[q, O_TOP]):
            return True
    return False
