"""The ego's longitudinal actuator: a dead time between a command and the applied acceleration.

A brake (or drive) command issued at time t acts from ``t + delay`` on: brake-pressure
build-up and powertrain latency of a production car, 0.2 s by default (the AEB research
note, section 1b; the brief's range is 0.1-0.4 s [K]). The same for every planner, because
it is the world's. Steering acts at once.

A delayed *brake* command never drives the ego backwards: a command that opposes the
direction of motion it was issued for holds a stopped ego at rest (the brakes hold).
"""

from __future__ import annotations

import math
from collections import deque

import numba
import numpy as np


def effective(accel: float, direction: float, v: float) -> float:
    """The acceleration acting at speed ``v`` of a command ``(accel, direction)``: a brake
    command holds a stopped ego."""
    if direction != 0.0 and accel * direction < 0.0 and v * direction <= 0.0:
        return 0.0
    return accel


#: :func:`effective` compiled from the same source.
effective_kernel = numba.njit(cache=True, nogil=True)(effective)


class DelayedActuator:
    """Commands ``(t, accel, direction)`` queued and applied ``delay`` s later.

    ``direction`` is the sign of the ego's speed when the command was issued (0 at rest):
    ``accel * direction < 0`` makes it a brake command.
    """

    def __init__(self, delay: float) -> None:
        if not (isinstance(delay, (int, float)) and math.isfinite(delay) and delay >= 0):
            raise ValueError(f"actuation delay must be a finite number >= 0 s, got {delay!r}")
        self.delay = float(delay)
        self._queue: deque[tuple[float, float, float]] = deque()
        self._active = (0.0, 0.0)  # (accel, direction) applied now: none before a command

    def push(self, t: float, accel: float, direction: float) -> None:
        """A command issued at ``t`` (s)."""
        self._queue.append((t + self.delay, accel, direction))

    def switch_times(self, t0: float, t1: float) -> list[float]:
        """Times in ``(t0, t1)`` at which the applied command changes."""
        return [q[0] for q in self._queue if t0 + 1e-12 < q[0] < t1 - 1e-12]

    def at(self, t: float) -> tuple[float, float]:
        """``(accel, direction)`` applied from ``t`` on (commands due by ``t`` taken)."""
        while self._queue and self._queue[0][0] <= t + 1e-12:
            _, a, d = self._queue.popleft()
            self._active = (a, d)
        return self._active

    effective = staticmethod(effective)

    def pending(self) -> tuple[np.ndarray, float, float]:
        """The queue as a ``(n, 3)`` array of ``(due, accel, direction)`` and the command
        applied now, for a compiled step (:meth:`taken` gives back what it took)."""
        q = np.array(self._queue, dtype=float).reshape(-1, 3)
        return q, self._active[0], self._active[1]

    def taken(self, n: int, accel: float, direction: float) -> None:
        """``n`` commands of :meth:`pending` taken by a compiled step, the last of them
        ``(accel, direction)`` (what :meth:`at` would have left)."""
        if n:
            for _ in range(n):
                self._queue.popleft()
            self._active = (accel, direction)
