"""The kinematic bicycle about the rear axle, integrated exactly over one step.

``x' = v cos(yaw)``, ``y' = v sin(yaw)``, ``yaw' = v kappa`` with curvature
``kappa = tan(steer) / wheelbase``; world frame, m, rad, m/s. Used by planners to predict
their plans and by the simulator to move the ego, so both share one motion model.
"""

from __future__ import annotations

import math

import numba


def advance(x: float, y: float, yaw: float, v: float, a: float, kappa: float, h: float,
            v_lo: float = -math.inf, v_hi: float = math.inf
            ) -> tuple[float, float, float, float]:
    """Pose and speed after ``h`` s at constant acceleration ``a`` (m/s^2, on the signed
    speed) and curvature ``kappa`` (1/m), exact on the circle.

    A speed crossing zero stops there (no reversing through zero); the speed is held within
    ``[v_lo, v_hi]`` (reaching a limit part-way: ramp, then hold). A speed already outside
    the limits with ``a = 0`` is held as it is (nothing moves it towards them).
    """
    v1 = v + a * h
    if v > 0 > v1 or v < 0 < v1:  # stops inside the step
        ds = -v * v / (2 * a)
        v1 = 0.0
    else:
        v1c = v_lo if v_lo > v1 else v1
        v1c = v_hi if v_hi < v1c else v1c  # min(max(v1, v_lo), v_hi), without the calls
        if v1c == v1 or a == 0.0:
            v1c = v1
            ds = 0.5 * (v + v1) * h
        else:
            ds = (v1c * v1c - v * v) / (2 * a) + v1c * (h - (v1c - v) / a)
        v1 = v1c
    dpsi = kappa * ds
    if abs(dpsi) < 1e-9:
        x += ds * math.cos(yaw)
        y += ds * math.sin(yaw)
    else:
        x += (math.sin(yaw + dpsi) - math.sin(yaw)) / kappa
        y += (math.cos(yaw) - math.cos(yaw + dpsi)) / kappa
    return x, y, yaw + dpsi, v1


#: :func:`advance` compiled, from the same source (numba follows its float operations and
#: calls the same libm functions, so it agrees bit for bit; tests/saferad/test_kinematics.py)
advance_kernel = numba.njit(cache=True, nogil=True)(advance)
