"""Surrogate safety metrics of an episode: time to collision and post-encroachment time.

Boxes are ``(cx, cy, heading, half_length, half_width)`` in the world frame (m, rad); the
ego's is :meth:`saferad.vehicle.VehicleGeometry.box`.

* TTC at a moment: both bodies extrapolated at constant velocity (the ego straight along
  its heading at its speed, each VRU at its velocity); the first time their boxes touch,
  sampled every ``step`` s up to ``horizon`` s; ``inf`` when they never do.
* PET of a VRU: the smallest time between the ego and the VRU occupying a common spot,
  over the recorded trajectories (cycle resolution); 0 on contact; NaN when their swept
  areas never meet.
"""

from __future__ import annotations

import numpy as np

from sim.geometry import boxes_overlap


def time_to_collision(ego: tuple, ego_v: float, vru: tuple, vru_vx: np.ndarray,
                      vru_vy: np.ndarray, horizon: float = 5.0, step: float = 0.05) -> float:
    """Smallest TTC (s) of the ego against any VRU; boxes as in the module docstring."""
    if np.size(vru[0]) == 0:
        return float("inf")
    tau = np.arange(0.0, horizon + 1e-9, step)[:, None]  # (T, 1)
    ecx, ecy, eh, ea, eb = ego
    e = (ecx + ego_v * np.cos(eh) * tau, ecy + ego_v * np.sin(eh) * tau, eh, ea, eb)
    cx, cy, h, a, b = vru
    v = (cx + vru_vx * tau, cy + vru_vy * tau, h, a, b)
    hit = boxes_overlap(e, v)  # (T, A)
    if not hit.any():
        return float("inf")
    return float(tau[np.argmax(hit.any(axis=1)), 0])


def post_encroachment_time(times: np.ndarray, ego_boxes: tuple, vru_boxes: tuple
                           ) -> np.ndarray:
    """PET (s) per VRU from trajectories: ``times`` (T,), ego boxes of shape (T,), VRU boxes
    of shape (T, A). NaN where the two never occupy a common spot."""
    t = np.asarray(times, dtype=float)
    if t.size == 0 or np.ndim(vru_boxes[0]) < 2:
        return np.zeros(0)
    e = tuple(np.asarray(c, dtype=float)[:, None, None] if np.ndim(c) else c
              for c in ego_boxes)  # (T, 1, 1)
    v = tuple(np.asarray(c, dtype=float)[None] for c in vru_boxes)  # (1, T, A) or (1, A)
    hit = boxes_overlap(e, v)  # (T_ego, T_vru, A)
    dt = np.abs(t[:, None] - t[None, :])[..., None]
    pet = np.where(hit, dt, np.inf).min(axis=(0, 1))
    return np.where(np.isfinite(pet), pet, np.nan)
