"""Perception in the loop for learned policies: a gymnasium wrapper that runs a perception
stack inside ``ParkingVRUEnv`` and observes its clusters instead of raw points.

Observation (``spaces.Dict``):

- ``"clusters"``: float32 ``(max_clusters, 9)``, rows ``[centroid x, centroid y, x_min,
  x_max, y_min, y_max (m, vehicle frame), size (points), max criticality, mean vr_comp
  (m/s)]``, nearest centroid first; rows past the clusters are zero;
- ``"mask"``: int8 ``(max_clusters,)``, 1 for a valid row;
- ``"ego"``: the environment's ego vector, unchanged.

The stack sees the environment's merged cloud and the ego's constant-motion plan (the env
has no planner), so a learned policy and the rule-based planner meet the same perception.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from scenarios.stacks import Perception, parse_stack

CLUSTER_FIELDS = ("centroid_x", "centroid_y", "x_min", "x_max", "y_min", "y_max", "size",
                  "max_crit", "mean_vr_comp")


class ClusterObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Wrap a ``ParkingVRUEnv``: run ``stack`` each step, observe up to ``max_clusters``."""

    def __init__(self, env: gym.Env, stack: str = "saferad@-10", max_clusters: int = 32) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, stack=stack, max_clusters=max_clusters)
        gym.Wrapper.__init__(self, env)
        if not isinstance(max_clusters, int) or max_clusters < 1:
            raise ValueError(f"max_clusters must be a positive integer, got {max_clusters!r}")
        self.spec_stack = parse_stack(stack)
        self.max_clusters = max_clusters
        self._perception = Perception(self.spec_stack)
        lim = np.float32(1000.0)
        self.observation_space = spaces.Dict({
            "clusters": spaces.Box(-lim, lim, (max_clusters, len(CLUSTER_FIELDS)),
                                   dtype=np.float32),
            "mask": spaces.MultiBinary(max_clusters),
            "ego": env.observation_space["ego"],
        })

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._perception = Perception(self.spec_stack)
        return self._observe(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(obs), reward, terminated, truncated, info

    def _observe(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        env = self.env.unwrapped
        world = env.world
        pose = world.ego.pose
        cloud = world.merged_scan().to_pointcloud(pose=pose)
        truth = world.ground_truth().footprints if self._perception.needs_truth else None
        _, clusters = self._perception.step(cloud, pose, env.current_plan(), truth)
        rows = np.zeros((self.max_clusters, len(CLUSTER_FIELDS)), dtype=np.float32)
        mask = np.zeros(self.max_clusters, dtype=np.int8)
        if len(clusters):
            table = np.column_stack([getattr(clusters, f) for f in CLUSTER_FIELDS])
            order = np.argsort(np.hypot(clusters.centroid_x, clusters.centroid_y),
                               kind="stable")[: self.max_clusters]
            rows[: order.size] = np.clip(table[order], -1000.0, 1000.0)
            mask[: order.size] = 1
        return {"clusters": rows, "mask": mask, "ego": obs["ego"]}
