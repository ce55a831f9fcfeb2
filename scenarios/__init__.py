"""Closed loops and campaigns: the scenario catalogue, episode runner, results store and
report; also the ``saferad`` command line (it sits here, the top layer, because its
commands wire every other package).
"""

from scenarios.episode import EpisodeResult, run_episode

__all__ = ["EpisodeResult", "run_episode"]
