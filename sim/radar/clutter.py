"""Diffuse ground returns, multipath ghosts and noise false alarms (compiled)."""

from __future__ import annotations

import math

import numba as nb

from saferad.frames import wrap_angle_kernel
from sim.radar.lift import in_discs
from sim.radar.params import (
    I_CLUTTER_VR,
    I_FOV,
    I_GHOST_LOSS,
    I_GHOST_P,
    I_GROUND_MAX,
    I_GROUND_MEAN,
    I_GROUND_MIN,
    I_GROUND_RATE,
    I_GROUND_STD,
    I_MAX_RANGE,
    I_MIN_RANGE,
    I_NFA,
    I_THRESH,
)
from sim.radar.receiver import (
    D_AZ,
    D_GHOST,
    D_POW,
    D_R,
    D_SCAN,
    D_TGT,
    D_VR,
    D_VX,
    D_VY,
    D_X,
    D_Y,
)
from sim.radar.scatterers import _put


@nb.njit(cache=True)
def ground_scatterers(B, n, sx, sy, syaw, P, rng):
    """Poisson ``ground_rate`` diffuse ground patches (height 0, static, Swerling I) in the
    sensor's field of view between ``ground_min_range`` and ``ground_max_range``."""
    k = rng.poisson(P[I_GROUND_RATE])
    for _ in range(k):
        r = P[I_GROUND_MIN] + (P[I_GROUND_MAX] - P[I_GROUND_MIN]) * rng.random()
        az = syaw + P[I_FOV] * (2.0 * rng.random() - 1.0)
        sig = 10.0 ** ((P[I_GROUND_MEAN] + P[I_GROUND_STD] * rng.standard_normal()) / 10.0)
        n = _put(B, n, sx + r * math.cos(az), sy + r * math.sin(az), 0.0, sig, 0.0, 0.0,
                 -1.0, 1.0)
    return n


@nb.njit(cache=True)
def ghosts(D, nd0, nd, sx, sy, syaw, svx, svy, boxes, walls, P, rng):
    """Mirror each detection ``D[nd0:nd]`` of a target in the sensor-side face (the long
    side) of each reflector of ``walls`` (indices into ``boxes``: walls and parked
    vehicles' flanks) when the target is on the sensor's side, with probability
    ``ghost_prob``, ``ghost_loss_db`` weaker, the mirrored velocity's Doppler; appends
    ghosts (target -1) and returns the new row count."""
    loss = 10.0 ** (-P[I_GHOST_LOSS] / 10.0)
    end = nd
    for i in range(nd0, end):
        if D[i, D_TGT] < 0:
            continue
        qx, qy, qvx, qvy = D[i, D_X], D[i, D_Y], D[i, D_VX], D[i, D_VY]
        for w in walls:
            if rng.random() >= P[I_GHOST_P]:
                continue
            cx, cy, ch, ca, cb = boxes[w, 0], boxes[w, 1], boxes[w, 2], boxes[w, 3], boxes[w, 4]
            nx, ny = -math.sin(ch), math.cos(ch)
            ux, uy = math.cos(ch), math.sin(ch)
            ds = (sx - cx) * nx + (sy - cy) * ny
            dq = (qx - cx) * nx + (qy - cy) * ny
            if ds * dq <= 0 or abs(ds) <= cb or abs(dq) <= cb:
                continue
            face = cb if ds > 0 else -cb  # the mirror is the face on the sensor's side
            ds, dq = ds - face, dq - face
            gx, gy = qx - 2.0 * dq * nx, qy - 2.0 * dq * ny  # mirrored in the face
            t = ds / (ds + dq)
            mx, my = sx + t * (gx - sx), sy + t * (gy - sy)
            if abs((mx - cx) * ux + (my - cy) * uy) > ca:
                continue  # the specular point must lie on the wall
            g_pow = D[i, D_POW] * loss
            dx, dy = gx - sx, gy - sy
            r = math.hypot(dx, dy)
            az = wrap_angle_kernel(math.atan2(dy, dx) - syaw)
            if g_pow <= P[I_THRESH] or r > P[I_MAX_RANGE] or abs(az) > P[I_FOV]:
                continue
            vn = qvx * nx + qvy * ny
            gvx, gvy = qvx - 2.0 * vn * nx, qvy - 2.0 * vn * ny
            if nd < D.shape[0]:
                D[nd, :] = D[i, :]
                D[nd, D_R], D[nd, D_AZ], D[nd, D_POW], D[nd, D_TGT] = r, az, g_pow, -1.0
                D[nd, D_VR] = ((gvx - svx) * dx + (gvy - svy) * dy) / max(r, 1e-9)
                D[nd, D_X], D[nd, D_Y], D[nd, D_VX], D[nd, D_VY] = gx, gy, gvx, gvy
                D[nd, D_GHOST] = 1.0
                nd += 1
    return nd


@nb.njit(cache=True)
def false_alarms(D, nd, scan, P, rng):
    """Poisson ``n_cells * pfa`` noise detections, uniform in range, azimuth and Doppler,
    power above the threshold (exponential excess)."""
    k = rng.poisson(P[I_NFA])
    for _ in range(k):
        if nd >= D.shape[0]:
            break
        D[nd, :] = 0.0
        D[nd, D_R] = P[I_MIN_RANGE] + (P[I_MAX_RANGE] - P[I_MIN_RANGE]) * rng.random()
        D[nd, D_AZ] = P[I_FOV] * (2.0 * rng.random() - 1.0)
        D[nd, D_VR] = P[I_CLUTTER_VR] * (2.0 * rng.random() - 1.0)
        D[nd, D_POW] = P[I_THRESH] + rng.exponential(1.0)
        D[nd, D_TGT] = -1.0
        D[nd, D_SCAN] = scan
        D[nd, D_GHOST] = 2.0  # noise
        nd += 1
    return nd


@nb.njit(cache=True)
def lifted_false_alarms(D, nd, scan, sx, sy, syaw, discs, factor, P, rng):
    """SPEC 14.5: the extra noise detections of the threshold lowered to ``factor * T``
    inside the world ``discs``: Poisson ``n_cells (exp(-factor T) - exp(-T))`` draws,
    uniform in range, azimuth and Doppler as :func:`false_alarms`, kept where they fall in
    a disc, power between ``factor T`` and ``T`` (the noise law truncated there; those
    above ``T`` are :func:`false_alarms`' own). Draws nothing without discs or lift."""
    if discs.shape[0] == 0 or factor >= 1.0:
        return nd
    thr = P[I_THRESH]
    low = factor * thr
    n_cells = P[I_NFA] * math.exp(thr)  # n_fa = n_cells * Pfa, Pfa = exp(-T)
    k = rng.poisson(n_cells * (math.exp(-low) - math.exp(-thr)))
    span = 1.0 - math.exp(-(thr - low))
    for _ in range(k):
        r = P[I_MIN_RANGE] + (P[I_MAX_RANGE] - P[I_MIN_RANGE]) * rng.random()
        az = P[I_FOV] * (2.0 * rng.random() - 1.0)
        vr = P[I_CLUTTER_VR] * (2.0 * rng.random() - 1.0)
        u = rng.random()
        th = syaw + az
        if not in_discs(sx + r * math.cos(th), sy + r * math.sin(th), discs):
            continue
        if nd >= D.shape[0]:
            break
        D[nd, :] = 0.0
        D[nd, D_R], D[nd, D_AZ], D[nd, D_VR] = r, az, vr
        D[nd, D_POW] = low - math.log(1.0 - u * span)
        D[nd, D_TGT] = -1.0
        D[nd, D_SCAN] = scan
        D[nd, D_GHOST] = 2.0  # noise
        nd += 1
    return nd
