"""The planner interface of the closed loop: what the episode asks of every planner.

Each perception cycle the episode calls ``plan(ego)`` once (the plan published to the
perception), then ``act(ego, clusters, plan, dt)`` with the clusters perceived against that
plan; ``braking`` and ``events`` (brake events started so far) feed the episode's metrics;
``reset()`` forgets everything between episodes. :class:`agents.ClusterBrakePlanner` and
:class:`agents.BlindPlanner` follow it; new planners (registered in
:mod:`scenarios.stacks`) must too.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from agents.follower import Command, EgoLike
from saferad import ClusterSummaries, Path


@runtime_checkable
class Planner(Protocol):
    """A closed-loop planner (see the module docstring)."""

    def plan(self, ego: EgoLike) -> Path:
        """The plan to publish this cycle, vehicle frame of ``ego``."""
        ...

    def act(self, ego: EgoLike, clusters: ClusterSummaries, plan: Path, dt: float) -> Command:
        """The command for the next ``dt`` s after perceiving ``clusters`` (vehicle frame)
        against ``plan`` (this cycle's published plan)."""
        ...

    def reset(self) -> None:
        """Forget the state of the last episode."""
        ...

    @property
    def braking(self) -> bool:
        """True while the planner brakes for something it perceived."""
        ...

    @property
    def events(self) -> int:
        """Brake events started since the last reset."""
        ...
