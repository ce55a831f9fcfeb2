"""``saferad/ParkingVRU-v0``: the parking lot as a plain ``gymnasium.Env``.

Observation (``gymnasium.spaces.Dict``):

- ``"points"``: float32 ``(max_points, 6)``, the latest scan of every radar merged and
  re-projected into the ego's current vehicle frame (RadarScenes grouping option 3), rows
  ``[x (m), y (m), vr (m/s), vr_compensated (m/s), rcs (dBsm), age (s since the scan)]``,
  nearest first; rows past the cloud are zero;
- ``"mask"``: int8 ``(max_points,)``, 1 for a valid row;
- ``"ego"``: float32 ``(6,)``, ``[speed (m/s), yaw rate (rad/s), steering (rad),
  acceleration (m/s^2), y in the aisle (m), yaw (rad, world, wrapped)]``.

Action: ``Box(-1, 1, (2,))`` = ``[acceleration, steering]``; ``u >= 0`` maps to
``u * a_max``, ``u < 0`` to ``u * |a_min|`` (so 0 is coasting, unlike highway-env's affine
map), steering ``u * max_steer``. Reward per step: metres of progress along the aisle, minus
``harsh_brake_weight * max(0, -a - harsh_brake)``, minus ``contact_penalty + impact speed``
on VRU contact (``obstacle_penalty`` on touching a car or wall), plus ``goal_bonus``.
``terminated`` on contact or goal, ``truncated`` after ``episode_seconds``. ``info`` holds
ground truth, units in the key names: ``t_s`` (s), ``in_conflict`` (track ids in conflict
with the constant-motion plan), ``min_distance_m`` (m, ego footprint to the nearest VRU),
``contact``, ``impact_speed_mps`` (m/s, 0 without contact), ``contact_track_id``,
``obstacle_contact``, ``n_points``.

Registered ids (``import sim``): ``saferad/ParkingVRU-v0`` — the lively lot, or a catalogue
scenario by name (``gymnasium.make("saferad/ParkingVRU-v0", scenario="cpna",
params={"ego_speed": 10})``) — and one id per catalogue scenario (``saferad/CPNA-v0`` …,
:data:`sim.SCENARIO_IDS`). Their entry point is :func:`scenarios.gym_env.make_env`, named as a
string: gymnasium imports the top layer only when an env is made, so ``sim`` never imports
``scenarios`` (the layers stay one-way). ``ParkingVRUEnv(...)`` itself needs nothing above
``sim``.

Seeding: ``reset(seed=s)`` seeds one generator that draws the scenario (by default
:func:`sim.scenario.lively_lot`) and drives the world, so an episode with its radar noise is
reproducible bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from saferad import Path
from saferad.frames import wrap_angle
from sim.scenario import Scenario, lively_lot
from sim.world import TIME_ORIGIN_US, World


@dataclass(frozen=True)
class EnvConfig:
    """Environment options (defaults [decided] unless noted).

    ``max_points`` 256 rows (RadarScenes scans hold ≈100-200 points each, notes section 9;
    the nearest are kept); ``dt`` 0.1 s per step; ``episode_seconds`` 30 s; the default lot:
    ``n_parked`` 20 cars and 10 VRUs (``n_pedestrians`` 5, ``n_groups`` 1, ``n_children`` 1,
    ``n_cyclists`` 3, the benchmark's load from issue #3); ``scenario``: a callable
    ``rng -> Scenario`` replacing the default lot; reward weights as in the module doc.
    """

    max_points: int = 256
    dt: float = 0.1
    episode_seconds: float = 30.0
    n_parked: int = 20
    n_pedestrians: int = 5
    n_groups: int = 1
    n_children: int = 1
    n_cyclists: int = 3
    scenario: Callable[[np.random.Generator], Scenario] | None = None
    radar: bool = True
    harsh_brake: float = 3.0
    harsh_brake_weight: float = 0.1
    contact_penalty: float = 10.0
    obstacle_penalty: float = 10.0
    goal_bonus: float = 5.0

    def __post_init__(self) -> None:
        if self.max_points < 1:
            raise ValueError(f"max_points must be >= 1, got {self.max_points}")
        if not self.dt > 0 or not self.episode_seconds > 0:
            raise ValueError("dt and episode_seconds must be > 0")
        for name in ("n_parked", "n_pedestrians", "n_groups", "n_children", "n_cyclists"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.scenario is not None and not callable(self.scenario):
            raise ValueError("scenario must be a callable rng -> Scenario")


class ParkingVRUEnv(gym.Env):
    """The ego drives a parking aisle among pedestrians and cyclists, sensing by radar."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, config: dict[str, Any] | EnvConfig | None = None,
                 render_mode: str | None = None) -> None:
        if config is None:
            config = EnvConfig()
        elif isinstance(config, dict):
            unknown = set(config) - set(EnvConfig.__dataclass_fields__)
            if unknown:
                raise ValueError(f"unknown ParkingVRUEnv config key(s) {sorted(unknown)}")
            config = EnvConfig(**config)
        elif not isinstance(config, EnvConfig):
            raise TypeError(f"config must be a dict or EnvConfig, got {type(config).__name__}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": int(round(1 / config.dt))}
        n = config.max_points
        lim = np.array([200.0, 200.0, 100.0, 100.0, 200.0, 10.0], dtype=np.float32)
        self.observation_space = spaces.Dict({
            "points": spaces.Box(-np.tile(lim, (n, 1)), np.tile(lim, (n, 1)), dtype=np.float32),
            "mask": spaces.MultiBinary(n),
            "ego": spaces.Box(np.float32(-100.0), np.float32(100.0), (6,), dtype=np.float32),
        })
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self.world: World | None = None
        self._renderer = None
        self._overlay: dict[str, Any] = {}

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.world = World(self._make_scenario(self.np_random), seed=self.np_random,
                           dt=self.config.dt, radar=self.config.radar)
        self._steps = 0
        self._overlay = {}
        return self._observe(), self._info()

    def _make_scenario(self, rng: np.random.Generator) -> Scenario:
        """The scenario of the next episode, drawn from ``rng`` (a subclass may override)."""
        c = self.config
        if c.scenario is not None:
            scenario = c.scenario(rng)
            if not isinstance(scenario, Scenario):
                raise TypeError("config.scenario must return a sim.Scenario")
            return scenario
        return lively_lot(rng, n_pedestrians=c.n_pedestrians, n_groups=c.n_groups,
                          n_children=c.n_children, n_cyclists=c.n_cyclists,
                          n_parked=c.n_parked, horizon=c.episode_seconds * 0.7)

    def _progress(self, x0: float, y0: float) -> float:
        """Metres of progress of the step that moved the ego from ``(x0, y0)``: along the
        aisle (+x) here; a subclass may measure along a route."""
        return self.world.ego.x - x0

    def _goal_reached(self) -> bool:
        return self.world.ego.x >= self.world.scenario.goal_x

    def _episode_seconds(self) -> float:
        return self.config.episode_seconds

    def step(self, action):
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be 2 finite values [accel, steer], got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        w, c = self.world, self.config
        lo, hi = w.ego_spec.accel_range
        accel = a[0] * hi if a[0] >= 0 else a[0] * -lo
        steer = a[1] * w.ego_spec.max_steer
        x0, y0 = w.ego.x, w.ego.y
        res = w.step(accel, steer)
        self._steps += 1
        reward = (self._progress(x0, y0)
                  - c.harsh_brake_weight * max(0.0, -w.ego.accel - c.harsh_brake))
        goal = self._goal_reached()
        if res.contact is not None:
            reward -= c.contact_penalty + res.contact.impact_speed
        if res.obstacle_contact:
            reward -= c.obstacle_penalty
        if goal:
            reward += c.goal_bonus
        terminated = bool(w.crashed or w.obstacle_contact or goal)
        truncated = bool(not terminated and w.t >= self._episode_seconds() - 1e-9)
        return self._observe(), float(reward), terminated, truncated, self._info()

    def render(self):
        if self.render_mode != "rgb_array" or self.world is None:
            return None
        from sim.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer()
        ov = self._overlay
        return self._renderer.frame(self.world, scan=self.world.merged_scan(),
                                    values=ov.get("values"), path=ov.get("path"),
                                    clusters=ov.get("clusters"))

    def set_overlay(self, *, path: Path | None = None, clusters=None,
                    values: np.ndarray | None = None) -> None:
        """What the next renders draw besides the lot: a plan (``saferad.Path``, ego frame)
        as its drive tube, ``saferad.ClusterSummaries`` (ego frame) as boxes, and per-point
        ``values`` in [0, 1] (e.g. criticality, one per point of the world's merged scan)
        to colour the radar points by instead of RCS. Cleared by ``reset``."""
        self._overlay = {"path": path, "clusters": clusters, "values": values}

    def close(self) -> None:
        self._renderer = None

    # -- helpers ---------------------------------------------------------------------------
    def current_plan(self) -> Path:
        """The ego's current motion propagated for 3 s (SPEC 11's fallback plan)."""
        e = self.world.ego
        return Path.constant_motion(e.v, e.yaw_rate)

    def _observe(self) -> dict[str, np.ndarray]:
        w, n = self.world, self.config.max_points
        pts = np.zeros((n, 6), dtype=np.float32)
        mask = np.zeros(n, dtype=np.int8)
        scan = w.merged_scan()
        if len(scan):
            x, y = scan.in_frame_of(w.ego.pose)
            order = np.argsort(np.hypot(x, y), kind="stable")[:n]
            k = order.size
            age = w.t - (scan.timestamp[order] - TIME_ORIGIN_US) * 1e-6
            rows = np.column_stack([x[order], y[order], scan.vr[order],
                                    scan.vr_compensated[order], scan.rcs[order], age])
            lim = self.observation_space["points"].high[0]
            pts[:k] = np.clip(rows, -lim, lim)
            mask[:k] = 1
        e = w.ego
        yaw = float(wrap_angle(e.yaw))
        ego = np.clip(np.array([e.v, e.yaw_rate, e.steer, e.accel, e.y, yaw], dtype=np.float32),
                      -100.0, 100.0)
        return {"points": pts, "mask": mask, "ego": ego}

    def _info(self) -> dict[str, Any]:
        w = self.world
        conflicts = w.conflicts(self.current_plan())
        contact = w.contact
        return {
            "t_s": w.t,
            "in_conflict": conflicts.conflict_track_ids,
            "min_distance_m": w.min_distance(),
            "contact": contact is not None,
            "impact_speed_mps": contact.impact_speed if contact else 0.0,
            "contact_track_id": contact.track_id if contact else "",
            "obstacle_contact": w.obstacle_contact,
            "n_points": len(w.merged_scan()),
        }
