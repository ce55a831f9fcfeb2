"""The planned path: N states of the ego in its own vehicle frame (SPEC 3)."""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from saferad.validation import (
    finite_float,
    float_array,
    positive_float,
    positive_int,
    require_finite,
)
from saferad.vehicle import DEFAULT_VEHICLE

#: Column order of ``Path.states``.
STATE_COLUMNS: tuple[str, ...] = ("x", "y", "v", "a", "steer", "yaw")


class Path:
    """A plan of ``N`` states ``[x, y, v, a, steer, yaw]`` (m, m, m/s, m/s^2, rad, rad).

    Positions are of the rear-axle centre in the ego's current vehicle frame; state ``k``
    (1-based) is ``k * dt`` seconds ahead. The ego's current pose is the VF origin, so it is
    not a state of the plan.
    """

    __slots__ = ("states", "dt", "_reversing")

    def __init__(self, states: Any, dt: float = 0.2, reversing: bool | None = None) -> None:
        arr = float_array("Path states", states, ndim=2)
        if arr.shape[0] < 1 or arr.shape[1] != len(STATE_COLUMNS):
            raise ValueError(f"Path states must have shape (N, 6) with N >= 1 and columns "
                             f"{list(STATE_COLUMNS)}, got {arr.shape}")
        require_finite("Path states", arr)
        arr = arr.copy()
        arr.setflags(write=False)
        self.states = arr
        self.dt = positive_float("dt", dt)
        if reversing is not None and not isinstance(reversing, (bool, np.bool_)):
            raise TypeError(f"reversing must be a bool or None, got {reversing!r}")
        self._reversing = bool(arr[:, 2].sum() < 0.0) if reversing is None else bool(reversing)

    @classmethod
    def trusted(cls, states: np.ndarray, dt: float, reversing: bool) -> Path:
        """A path of ``states`` that its maker produced and owns: a fresh finite float
        array ``(N, 6)``, N >= 1, ``dt > 0`` and ``reversing`` a bool, as the constructor
        would check them (for compiled planners; everything else goes through ``Path``)."""
        self = cls.__new__(cls)
        states.setflags(write=False)
        self.states, self.dt, self._reversing = states, dt, reversing
        return self

    def __len__(self) -> int:
        return self.states.shape[0]

    def __repr__(self) -> str:
        return (f"Path(n={len(self)}, dt={self.dt}, v0={self.v[0]:.3g} m/s, "
                f"reversing={self._reversing})")

    x = property(lambda self: self.states[:, 0], doc="Rear-axle x per state, VF, m.")
    y = property(lambda self: self.states[:, 1], doc="Rear-axle y per state, VF, m.")
    v = property(lambda self: self.states[:, 2], doc="Signed speed per state, m/s.")
    a = property(lambda self: self.states[:, 3], doc="Acceleration per state, m/s^2.")
    steer = property(lambda self: self.states[:, 4], doc="Steering angle per state, rad.")
    yaw = property(lambda self: self.states[:, 5], doc="Yaw per state in the VF, rad.")

    @property
    def reversing(self) -> bool:
        """Whether the plan leads with the rear bumper.

        Given at construction by whoever plans (a reversing plan that brakes to a standstill
        keeps its direction); by default inferred from the net travel, ``sum(v) < 0``
        [decided].
        """
        return self._reversing

    def leading_polyline(self, d_front: float, d_rear: float) -> np.ndarray:
        """Vertices of the leading polyline, shape (N + 1, 2), VF, m (SPEC 3).

        Vertex 0 is the ego's current leading point, vertex k the leading point of state k:
        the front-bumper centre when driving forward, the rear-bumper centre when reversing.
        """
        return leading_points(self.states, float(d_front), float(d_rear), self._reversing)

    @classmethod
    def constant_motion(cls, v0: float, yaw_rate: float, n: int = 15, dt: float = 0.2,
                        wheelbase: float = DEFAULT_VEHICLE.wheelbase) -> Path:
        """The current motion propagated: constant speed ``v0`` (m/s) and yaw rate (rad/s).

        Integrated exactly on a circle (``yaw_k = w t_k``, ``x = v0 sin(w t)/w``,
        ``y = v0 (1 - cos(w t))/w``), the straight line when ``|w| < 1e-9``. Steering is the
        kinematic-bicycle angle ``atan(L w / v0)`` (0 when ``v0 = 0``).
        """
        v0 = finite_float("v0", v0)
        w = finite_float("yaw_rate", yaw_rate)
        n = positive_int("n", n)
        dt = positive_float("dt", dt)
        wheelbase = positive_float("wheelbase", wheelbase)
        t = dt * np.arange(1, n + 1)
        states = np.zeros((n, 6))
        if abs(w) < 1e-9:
            states[:, 0] = v0 * t
        else:
            states[:, 0] = v0 * np.sin(w * t) / w
            states[:, 1] = v0 * (1.0 - np.cos(w * t)) / w
            states[:, 5] = w * t
        states[:, 2] = v0
        states[:, 4] = math.atan(wheelbase * w / v0) if v0 != 0.0 else 0.0
        return cls(states, dt=dt, reversing=v0 < 0.0)


@numba.njit(cache=True, nogil=True)
def leading_points(states: np.ndarray, d_front: float, d_rear: float, reversing: bool
                   ) -> np.ndarray:
    """Leading polyline of a plan's ``states`` (see :meth:`Path.leading_polyline`)."""
    n = states.shape[0]
    offset = -d_rear if reversing else d_front
    out = np.empty((n + 1, 2))
    out[0, 0] = offset
    out[0, 1] = 0.0
    for k in range(n):
        out[k + 1, 0] = states[k, 0] + offset * np.cos(states[k, 5])
        out[k + 1, 1] = states[k, 1] + offset * np.sin(states[k, 5])
    return out
