"""Trial variation: what a seed draws for the ego's speed and the VRU's kinematics.

``variation`` picks the mode:

* ``"none"`` — the nominal trial, identical for every seed (only parked cars and radar noise
  differ between seeds);
* ``"protocol"`` — each trial lands anywhere inside the test-conduct tolerances of the Euro
  NCAP AEB/LSS VRU test protocol (v4.5.1, section 8 "Test conduct"; the same bands since
  v2.0): ego (VUT) speed *test speed + 1.0 km/h* (capped at the ego's top speed, 30 km/h),
  target speed *test speed +- 0.2 km/h* (pedestrian target EPT) or *+- 0.5 km/h*
  (bicyclist target EBT), lateral deviation of the target from its path *0 +- 0.05 m*,
  and synchronisation — the target's position along its path when the ego reaches the
  impact position — *+- 0.1 m*. The protocol fixes only the limits, so each is drawn
  uniformly inside its band. [K] These values are as the protocol has them to our
  knowledge; the search corpus held no copy of that section to check them against (the
  OpenSCENARIO encoding carries no tolerances: ncap-scenarios notes 9.10).
* ``"naturalistic"`` — wider, real-world-like behaviour on top of the protocol's ego-speed
  band: VRU speed x N(1, 0.15) clipped to [0.6, 1.4] for pedestrians (walking-speed spread
  of about 0.2 m/s around 1.2-1.5 m/s, Knoblauch, Pietrucha & Nitzburg 1996, TRR 1538 [S]),
  x N(1, 0.2) clipped [0.5, 1.5] for cyclists [K]; start delay N(0, 0.3 s) clipped to
  +-1 s [K]; path angle N(0, 8 deg) clipped to +-20 deg (oblique crossings) [K]; lateral path
  offset N(0, 0.15 m) clipped to +-0.4 m [K]; hesitation: with probability 0.2 the VRU stops
  0.5 m before the ego's path for U(0.5, 1.5) s, then goes on (the start moves earlier so the
  nominal meeting stays synchronised) [K]; gait phase U(0, 1) of a step, i.e. a start offset
  of up to one step, 0.55 s at a cadence of about 110 steps/min [S] (the radar model has no
  limbs, so the phase acts on timing only).

Common random numbers: the draw depends only on the seed and the scenario, never on the
stack or planner, so every stack meets the same trial on the same seed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from saferad.units import KMH_PER_MPS
from scenarios.seeds import TRIAL_STREAM
from sim import EgoSpec, TargetClass

VARIATIONS = ("none", "protocol", "naturalistic")

VUT_SPEED_TOL = (0.0, 1.0)  # km/h added to the test speed (test speed + 1.0 km/h)
V_MAX = EgoSpec().max_speed  # m/s: the ego's top speed caps the drawn speed (30 km/h)
EPT_SPEED_TOL = 0.2  # +- km/h, pedestrian targets
EBT_SPEED_TOL = 0.5  # +- km/h, bicyclist target
LATERAL_TOL = 0.05  # +- m, target path
SYNC_TOL = 0.1  # +- m, target position along its path at the nominal impact
STEP_PERIOD = 0.55  # s, one step at ~110 steps/min
HESITATE_P, HESITATE_S, HESITATE_BEFORE = 0.2, (0.5, 1.5), 0.5


def check_variation(mode: str) -> str:
    """``mode`` if it is a known variation mode, else a one-line ValueError."""
    if mode not in VARIATIONS:
        raise ValueError(f"unknown variation {mode!r}; valid: {', '.join(VARIATIONS)}")
    return mode


@dataclass(frozen=True)
class Trial:
    """One trial's draw; the zero values are the nominal trial.

    The VRU's speed is ``(nominal + vru_speed_kmh) *
    vru_speed_factor``; ``lateral_m`` shifts its path perpendicular to its direction of travel
    (m; for a crossing VRU: along the ego's path, + in the ego's direction of travel);
    ``sync_m`` puts it ahead (+) of its nominal position along its path at the nominal
    impact (m); ``start_delay_s`` delays it (s); ``path_angle_rad`` turns its path about the
    nominal impact point (rad, counter-clockwise); ``hesitation_s`` a stop before the ego's
    path (s, 0 = none); ``gait_phase`` its stride phase at the start, [0, 1).
    """

    vru_speed_kmh: float = 0.0
    vru_speed_factor: float = 1.0
    lateral_m: float = 0.0
    sync_m: float = 0.0
    start_delay_s: float = 0.0
    path_angle_rad: float = 0.0
    hesitation_s: float = 0.0
    gait_phase: float = 0.0

    def time_shift(self, speed: float) -> float:
        """How much later (s) than nominal the VRU reaches its target, at ``speed`` m/s."""
        return self.start_delay_s + self.gait_phase * STEP_PERIOD - self.sync_m / speed

    def as_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


class Vary:
    """The trial generator of one built scenario: ``mode`` and a generator seeded from the
    episode seed only (common random numbers across stacks and planners)."""

    def __init__(self, mode: str = "none", seed: int = 0) -> None:
        self.mode = check_variation(mode)
        self._rng = np.random.default_rng([int(seed), TRIAL_STREAM])
        self.drawn: list[Trial] = []
        self.ego_delta_kmh = 0.0

    def ego_speed(self, kmh: float) -> float:
        """The ego's speed this trial, m/s: test speed + the VUT tolerance draw, capped at
        the ego's top speed (a 30 km/h test therefore runs at exactly 30 km/h)."""
        if self.mode == "none":
            return kmh / KMH_PER_MPS
        drawn = float(self._rng.uniform(*VUT_SPEED_TOL))
        v = min((kmh + drawn) / KMH_PER_MPS, max(V_MAX, kmh / KMH_PER_MPS))
        self.ego_delta_kmh = v * KMH_PER_MPS - kmh
        return v

    def draw(self, kind: TargetClass, *, crossing: bool = True) -> Trial:
        """Draw one VRU's trial (``crossing`` False: no path angle or hesitation)."""
        rng = self._rng
        bike = kind.name == "cyclist"
        if self.mode == "none":
            trial = Trial()
        elif self.mode == "protocol":
            tol = EBT_SPEED_TOL if bike else EPT_SPEED_TOL
            trial = Trial(vru_speed_kmh=float(rng.uniform(-tol, tol)),
                          lateral_m=float(rng.uniform(-LATERAL_TOL, LATERAL_TOL)),
                          sync_m=float(rng.uniform(-SYNC_TOL, SYNC_TOL)))
        else:
            sd, lo, hi = (0.2, 0.5, 1.5) if bike else (0.15, 0.6, 1.4)
            factor = float(np.clip(rng.normal(1.0, sd), lo, hi))
            delay = float(np.clip(rng.normal(0.0, 0.3), -1.0, 1.0))
            angle = float(np.clip(rng.normal(0.0, math.radians(8)), -math.radians(20),
                                  math.radians(20)))
            lateral = float(np.clip(rng.normal(0.0, 0.15), -0.4, 0.4))
            stop = rng.random() < HESITATE_P
            wait = float(rng.uniform(*HESITATE_S))
            phase = float(rng.random())
            trial = Trial(vru_speed_factor=factor, lateral_m=lateral, start_delay_s=delay,
                          path_angle_rad=angle if crossing else 0.0,
                          hesitation_s=wait if (stop and crossing) else 0.0,
                          gait_phase=0.0 if bike else phase)
        self.drawn.append(trial)
        return trial

    def vru_speed(self, trial: Trial, kmh: float) -> float:
        """The VRU's speed this trial, m/s."""
        return (kmh + trial.vru_speed_kmh) * trial.vru_speed_factor / KMH_PER_MPS

    def record(self) -> dict[str, float]:
        """What was drawn, flat (for the episode's result)."""
        out: dict[str, float] = {"ego_speed_kmh": self.ego_delta_kmh} if self.mode != "none" \
            else {}
        for i, t in enumerate(self.drawn):
            for k, v in t.as_dict().items():
                out[f"vru{i}_{k}"] = v
        return out
