"""The ego vehicle's geometry: one definition, used by perception, planners, world and metrics.

Vehicle frame (SPEC 1): origin at the rear-axle centre, x forward, y left, m. The default is
RadarScenes' test vehicle: width 1.9 m, rear axle to front bumper 3.8 m, to rear bumper
1.0 m, wheelbase 2.9 m (SPEC 1 and 11).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from saferad.validation import finite_float


@dataclass(frozen=True)
class VehicleGeometry:
    """Ego dimensions, m.

    Parameters
    ----------
    width : float, default 1.9
        Overall width.
    d_front : float, default 3.8
        Rear axle to the front bumper (> 0).
    d_rear : float, default 1.0
        Rear axle to the rear bumper (>= 0).
    wheelbase : float, default 2.9
        Front to rear axle (> 0), for the kinematic bicycle.
    """

    width: float = 1.9
    d_front: float = 3.8
    d_rear: float = 1.0
    wheelbase: float = 2.9

    def __post_init__(self) -> None:
        for name in ("width", "d_front", "d_rear", "wheelbase"):
            value = finite_float(f"VehicleGeometry.{name}", getattr(self, name))
            if value < 0 or (value == 0 and name != "d_rear"):
                bound = ">= 0" if name == "d_rear" else "> 0"
                raise ValueError(f"VehicleGeometry.{name} must be {bound}, got {value}")
            object.__setattr__(self, name, value)

    @property
    def length(self) -> float:
        """Bumper to bumper, m."""
        return self.d_front + self.d_rear

    @property
    def centre_offset(self) -> float:
        """Distance from the rear axle forward to the footprint's centre, m."""
        return (self.d_front - self.d_rear) / 2

    def box(self, x, y, yaw, margin: float = 0.0) -> tuple:
        """The footprint as an oriented box ``(cx, cy, heading, half_length, half_width)``
        for a rear-axle pose (world frame; arrays broadcast), inflated by ``margin`` m."""
        x, y, yaw = (np.asarray(v, dtype=float) for v in (x, y, yaw))
        off = self.centre_offset
        return (x + off * np.cos(yaw), y + off * np.sin(yaw), yaw,
                self.length / 2 + margin, self.width / 2 + margin)

    def corners(self, pose: tuple[float, float, float]) -> np.ndarray:
        """The footprint's corners (4, 2) in the world frame for a rear-axle ``pose``:
        front-left, front-right, rear-right, rear-left."""
        px, py, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        hw = self.width / 2
        local = np.array([[self.d_front, hw], [self.d_front, -hw],
                          [-self.d_rear, -hw], [-self.d_rear, hw]])
        return np.column_stack([px + c * local[:, 0] - s * local[:, 1],
                                py + s * local[:, 0] + c * local[:, 1]])


DEFAULT_VEHICLE = VehicleGeometry()
