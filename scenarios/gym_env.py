"""Catalogue scenarios as gymnasium environments.

``import sim`` registers ``saferad/ParkingVRU-v0`` and one id per catalogue scenario
(``saferad/CPNA-v0``, ``saferad/CPRA-Cs-v0`` …, see :data:`sim.SCENARIO_IDS`), all with
the entry point :func:`make_env` named as the *string* ``"scenarios.gym_env:make_env"``.
gymnasium imports this module only when an env is made, so the import graph stays one-way:
``scenarios`` (top) imports ``sim``; ``sim`` never imports ``scenarios``, it only names it.

::

    import gymnasium, sim
    env = gymnasium.make("saferad/ParkingVRU-v0", scenario="cpna", params={"ego_speed": 10})
    env = gymnasium.make("saferad/CPNA-v0", params={"overlap": 0.75})   # the same, by id
    env = gymnasium.make("saferad/ParkingVRU-v0")                       # the lively lot

A catalogue env is a :class:`sim.ParkingVRUEnv` whose every ``reset`` builds the scenario
with its parameters (``params`` overrides the catalogue defaults, checked against their
ranges at ``make``; the parked cars the scenario leaves to chance are drawn from the reset
seed). The observation, action and ``info`` are the base env's (units in the info keys:
``impact_speed_mps``, ``min_distance_m``, ``t_s``); what changes with the route:

* reward progress is measured along the scenario's route (m of arc length), so reversing
  out of a bay or turning into the aisle earns progress like driving the aisle;
* the goal is the route's end (within 0.5 m, as the closed-loop episode's);
* the episode is truncated at the scenario's duration (``min(duration,
  config.episode_seconds)``); the spec's ``max_episode_steps`` (:data:`sim.MAX_EPISODE_STEPS`,
  400 steps of 0.1 s) is a cap that no catalogue scenario reaches at the default ``dt``.

``info`` also holds ``scenario`` and ``params`` (the resolved parameter set).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios.catalogue import EpisodeSetup, build_scenario, get_scenario, resolve_params
from sim import EnvConfig, ParkingVRUEnv, Scenario

GOAL_TOLERANCE = 0.5  # m before the route's end that count as reaching it


def make_env(scenario: str | None = None, params: dict[str, float] | None = None,
             config: dict[str, Any] | EnvConfig | None = None,
             render_mode: str | None = None) -> ParkingVRUEnv:
    """The entry point of every ``saferad/…`` id: the lively lot without ``scenario``, else
    the catalogue scenario of that name with ``params``."""
    if scenario is None:
        if params:
            raise ValueError("params need a scenario: gymnasium.make(..., scenario='cpna', "
                             "params={...})")
        return ParkingVRUEnv(config, render_mode)
    return CatalogueEnv(scenario, params, config, render_mode)


class CatalogueEnv(ParkingVRUEnv):
    """``ParkingVRUEnv`` on the catalogue scenario ``scenario`` with ``params``."""

    def __init__(self, scenario: str, params: dict[str, float] | None = None,
                 config: dict[str, Any] | EnvConfig | None = None,
                 render_mode: str | None = None) -> None:
        if not isinstance(scenario, str):
            raise TypeError(f"scenario must be a catalogue name (str), got "
                            f"{type(scenario).__name__}")
        if params is not None and not isinstance(params, dict):
            raise TypeError(f"params must be a dict, got {type(params).__name__}")
        self.scenario_name = get_scenario(scenario).name
        self.scenario_params = resolve_params(scenario, params)
        build_scenario(scenario, self.scenario_params)  # cross-parameter checks, now
        if (isinstance(config, dict) and config.get("scenario") is not None) or (
                isinstance(config, EnvConfig) and config.scenario is not None):
            raise ValueError("give the scenario by name or config['scenario'], not both")
        super().__init__(config, render_mode)
        self.setup: EpisodeSetup | None = None

    def _make_scenario(self, rng: np.random.Generator) -> Scenario:
        self.setup = build_scenario(self.scenario_name, self.scenario_params,
                                    seed=int(rng.integers(2**31)))
        return self.setup.world

    def _progress(self, x0: float, y0: float) -> float:
        route, ego = self.setup.route, self.world.ego
        return route.project(ego.x, ego.y) - route.project(x0, y0)

    def _goal_reached(self) -> bool:
        route, ego = self.setup.route, self.world.ego
        return route.length - route.project(ego.x, ego.y) <= GOAL_TOLERANCE

    def _episode_seconds(self) -> float:
        return min(self.setup.duration, self.config.episode_seconds)

    def _info(self) -> dict[str, Any]:
        return {**super()._info(), "scenario": self.scenario_name,
                "params": dict(self.scenario_params)}
