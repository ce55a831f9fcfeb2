"""Threshold lowering at the sensor inside critical regions (SPEC 14.5), for the radar.

The perception stack hands the radar, for its next scans, a set of world-frame discs
``(x, y, r)`` (its active criticality regions and the map's prior discs) and a lift
``Delta T`` dB. Inside a disc the detection threshold ``T = -ln Pfa`` (noise units, square-law
detector) becomes ``T' = T * 10^(-Delta T / 10)``:

* a return whose (world) position lies in a disc is detected when its power exceeds ``T'``
  (weak VRU returns appear that the default radar misses);
* noise cells there exceed ``T'`` with probability ``exp(-T')`` instead of ``Pfa``: the
  extra false alarms are drawn as the radar draws its own (Poisson over the ``n_cells``
  range-Doppler cells, uniform in range, azimuth and Doppler) at the rate
  ``n_cells * (exp(-T') - exp(-T))``, kept where they fall in a disc, with a power between
  ``T'`` and ``T`` (the exponential noise law truncated there) — the ones above ``T`` the
  radar reports already.

With no discs or ``Delta T = 0`` nothing here draws a random number, so the radar's stream is
bit-identical to the radar without the hook.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ThresholdLift:
    """Discs ``(M, 3)`` (world x, y, r; m) and the lift ``lift_db`` (dB >= 0)."""

    discs: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    lift_db: float = 0.0

    def __post_init__(self) -> None:
        d = np.asarray(self.discs, dtype=float).reshape(-1, 3)
        if not np.isfinite(d).all() or (d[:, 2] < 0).any():
            raise ValueError("lift discs must be finite (x, y, r) with r >= 0")
        lift = float(self.lift_db)
        if not math.isfinite(lift) or lift < 0:
            raise ValueError(f"lift_db must be a finite number >= 0, got {self.lift_db!r}")
        object.__setattr__(self, "discs", d)
        object.__setattr__(self, "lift_db", lift)

    @property
    def active(self) -> bool:
        return self.lift_db > 0 and self.discs.shape[0] > 0

    def factor(self) -> float:
        """``T' / T``."""
        return 10.0 ** (-self.lift_db / 10.0)

    def inside(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Which world points lie in a disc (inclusive)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if not self.active or x.size == 0:
            return np.zeros(x.shape, dtype=bool)
        d = self.discs
        return ((x[..., None] - d[:, 0]) ** 2 + (y[..., None] - d[:, 1]) ** 2
                <= d[:, 2] ** 2).any(axis=-1)

    def thresholds(self, thresh: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Per return at world ``(x, y)``: ``T'`` inside a disc, ``T`` elsewhere."""
        return np.where(self.inside(x, y), thresh * self.factor(), thresh)

    def false_alarms(self, rng: np.random.Generator, n_scans: int, n_cells: int,
                     thresh: float, r_range: tuple[float, float], fov: float, vr_max: float,
                     sx: np.ndarray, sy: np.ndarray, syaw: np.ndarray
                     ) -> tuple[np.ndarray, ...]:
        """Extra noise detections in the discs: scan index, range (m), azimuth (rad, sensor
        frame), radial velocity (m/s) and power (noise units), per the module docstring.
        ``sx, sy, syaw``: each scan's sensor pose (world)."""
        low = thresh * self.factor()
        rate = n_cells * (math.exp(-low) - math.exp(-thresh))
        k = rng.poisson(rate, n_scans)
        s = np.repeat(np.arange(n_scans), k)
        r = rng.uniform(r_range[0], r_range[1], s.shape[0])
        az = rng.uniform(-fov, fov, s.shape[0])
        vr = rng.uniform(-vr_max, vr_max, s.shape[0])
        u = rng.random(s.shape[0])
        power = low - np.log1p(-u * (1.0 - math.exp(-(thresh - low))))
        th = syaw[s] + az
        keep = self.inside(sx[s] + r * np.cos(th), sy[s] + r * np.sin(th))
        return s[keep], r[keep], az[keep], vr[keep], power[keep]
