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

The radar's kernel applies it (``sim.radar.receiver.detect``,
``sim.radar.clutter.lifted_false_alarms``); this module holds the per-scan setting. With no
discs or ``Delta T = 0`` nothing draws a random number, so the radar's stream is
bit-identical to the radar without it.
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
        d = np.ascontiguousarray(np.asarray(self.discs, dtype=float).reshape(-1, 3))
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
