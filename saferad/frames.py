"""Rigid 2-D transforms between the vehicle frame (VF) and the world frame (SPEC 1), and
angle wrapping: the only frame code of the project (numba kernels may inline it).

Poses broadcast: ``pose`` may hold arrays (one pose per point), e.g. per-frame poses."""

from __future__ import annotations

from typing import Any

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

