"""Rigid 2-D transforms between the vehicle frame (VF) and the world frame (SPEC 1), and
angle wrapping: the only frame code of the project (numba kernels may inline it).

Poses broadcast: ``pose`` may hold arrays (one pose per point), e.g. per-frame poses."""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from saferad.validation import finite_float


def as_pose(pose: Any) -> tuple[float, float, float]:
    """Validate an ego pose ``(x, y, yaw)`` in the world frame (m, m, rad)."""
    try:
        x, y, yaw = pose
    except (TypeError, ValueError):
        raise ValueError(f"ego_pose must be (x, y, yaw), got {pose!r}") from None
    return (finite_float("ego_pose x", x), finite_float("ego_pose y", y),
            finite_float("ego_pose yaw", yaw))


def vehicle_to_world(x: np.ndarray, y: np.ndarray, pose: tuple[float, float, float]
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Points in the VF of an ego at ``pose`` to world coordinates, m."""
    px, py, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    return px + c * x - s * y, py + s * x + c * y


def world_to_vehicle(x: np.ndarray, y: np.ndarray, pose: tuple[float, float, float]
                     ) -> tuple[np.ndarray, np.ndarray]:
    """World points to the VF of an ego at ``pose``, m."""
    px, py, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = x - px, y - py
    return c * dx + s * dy, -s * dx + c * dy


def wrap_angle(a: Any) -> np.ndarray:
    """Angles wrapped to [-pi, pi), rad."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True, nogil=True)
def wrap_angle_kernel(a):
    """:func:`wrap_angle` of one float in compiled code, bit for bit: ``(a + pi) % (2 pi) -
    pi``, the float modulo (exact, and the identity on ``[0, 2 pi)``: skipped there)."""
    t = a + math.pi
    if not (0.0 <= t < _TWO_PI):
        t = t % _TWO_PI
    return t - math.pi


def unwrap_angles(a: list[float]) -> list[float]:
    """``np.unwrap(a)`` (period 2 pi) of a short list of floats, bit for bit: jumps of at
    least pi between neighbours are taken back by the multiple of 2 pi that brings them into
    [-pi, pi] (+pi for a jump of +pi exactly), corrections summed from the start, in float
    arithmetic on the list, without numpy's per-call cost (a plan's 15 yaws)."""
    out = list(a[:1])
    total = 0.0
    for k in range(1, len(a)):
        dd = a[k] - a[k - 1]
        wrapped = (dd + math.pi) % (2.0 * math.pi) - math.pi
        if wrapped == -math.pi and dd > 0:
            wrapped = math.pi
        step = 0.0 if abs(dd) < math.pi else wrapped - dd
        total = step if k == 1 else total + step
        out.append(a[k] + total)
    return out
