"""Environments by task name: ``uarrl.envs.make(task, **kwargs)``.

Every environment follows the gymnasium API with actions in [-1, 1], a sparse reward,
``info["success"]`` set on the step that succeeds, ``terminated`` on success (and on a
failure that ends the episode), and ``truncated`` only at the horizon.
"""

from __future__ import annotations

import gymnasium as gym

from uarrl.envs.point_gap import PointGapDemonstrator, PointGapEnv, make_demonstrations

HORIZONS = {"point-gap": 50}


def make(task: str, horizon: int | None = None, **kwargs) -> gym.Env:
    if task == "point-gap":
        env = PointGapEnv(**kwargs)
    else:
        raise ValueError(f"unknown task {task!r}; available: {sorted(HORIZONS)}")
    return gym.wrappers.TimeLimit(env, max_episode_steps=horizon or HORIZONS[task])


__all__ = ["make", "make_demonstrations", "PointGapEnv", "PointGapDemonstrator", "HORIZONS"]
