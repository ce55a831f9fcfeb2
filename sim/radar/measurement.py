"""Measurement noise, reported RCS and the sensor -> car -> world frames (compiled; the
frames are :mod:`saferad.frames`' transforms inlined)."""

from __future__ import annotations

import math

import numba as nb

from sim.radar.params import (
    I_AZ_NOISE,
    I_AZ_RES_MAX,
    I_DU,
    I_INTERF,
    I_MIN_RANGE,
    I_PN_RANGE,
    I_RANGE_NOISE,
    I_RANGE_REF,
    I_RANGE_RES,
    I_RCS_NOISE,
    I_RCS_REF,
    I_SNR_REF,
    I_VR_NOISE,
)
from sim.radar.receiver import D_AZ, D_GHOST, D_POW, D_R, D_VR, noise_floor

#: Rows of the measured fields (one column per detection), in :class:`sim.scan.RadarScan`'s
#: field order: range, azimuth, rcs, vr, vr_compensated, x_cc, y_cc, x_seq, y_seq
#: (RadarScenes units).
M_COLS = 9


@nb.njit(cache=True)
def measure(D, M, i0, i1, mount, ego, P, rng):
    """Noisy measurements of the detections ``D[i0:i1]`` of one scan into the columns
    ``i0:i1`` of ``M`` (:data:`M_COLS` rows).

    ``mount`` (x, y, yaw) of the sensor on the car, ``ego`` (x, y, yaw, v, yaw rate) of the
    rear axle at the scan time. Range and azimuth noise ``max(floor, res / sqrt(2 SNR))``;
    the RCS is the one the radar infers from the received power (interference raises the
    floor SNR is measured against, so it is added back, as is the short-range leakage's
    floor)."""
    mx, my, myaw = mount[0], mount[1], mount[2]
    ex, ey, eyaw, ev, ew = ego[0], ego[1], ego[2], ego[3], ego[4]
    c, s = math.cos(eyaw), math.sin(eyaw)
    for i in range(i0, i1):
        pw = D[i, D_POW]
        root = math.sqrt(2.0 * pw)
        az = D[i, D_AZ]
        az_res = min(P[I_AZ_RES_MAX], math.asin(min(P[I_DU], 1.0)) / max(math.cos(az), 1e-3))
        noise = D[i, D_GHOST] == 2.0  # a noise false alarm: its cell, no extra noise
        z0, z1, z2, z3 = (rng.standard_normal(), rng.standard_normal(),
                          rng.standard_normal(), rng.standard_normal())
        if noise:
            r, a, vr = D[i, D_R], az, D[i, D_VR]
        else:
            r = max(D[i, D_R] + z0 * max(P[I_RANGE_NOISE], P[I_RANGE_RES] / root), 0.0)
            a = az + z1 * max(P[I_AZ_NOISE], az_res / root)
            vr = D[i, D_VR] + z2 * P[I_VR_NOISE]
        rcs = (P[I_RCS_REF] + 10.0 * math.log10(pw) - P[I_SNR_REF] + P[I_INTERF]
               + 40.0 * math.log10(max(r, P[I_MIN_RANGE]) / P[I_RANGE_REF]))
        if P[I_PN_RANGE] > 0.0:
            rcs += 10.0 * math.log10(noise_floor(max(r, P[I_MIN_RANGE]), P))
        if not noise:
            rcs += z3 * P[I_RCS_NOISE]
        th = a + myaw
        x_cc, y_cc = mx + r * math.cos(th), my + r * math.sin(th)
        M[0, i], M[1, i], M[2, i], M[3, i] = r, a, rcs, vr
        M[4, i] = vr + (ev - ew * my) * math.cos(th) + ew * mx * math.sin(th)
        M[5, i], M[6, i] = x_cc, y_cc
        M[7, i], M[8, i] = ex + c * x_cc - s * y_cc, ey + s * x_cc + c * y_cc
