"""Environments by task name: ``uarrl.envs.make(task, **kwargs)``.

Every environment follows the gymnasium API with actions in [-1, 1], a sparse reward,
``info["success"]`` set on the step that succeeds, ``terminated`` on success (and on a
failure that ends the episode), and ``truncated`` only at the horizon.

| task | environment | obs | act | horizon |
| --- | --- | --- | --- | --- |
| ``point-gap`` | 2-D teaching task (:mod:`uarrl.envs.point_gap`) | 2 | 2 | 50 |
| ``lift`` | robosuite Lift (:mod:`uarrl.envs.manipulation`) | 19 | 7 | 300 |
| ``can`` | robosuite PickPlaceCan | 23 | 7 | 300 |
| ``square`` | robosuite NutAssemblySquare | 23 | 7 | 400 |
| ``kitchen-complete``, ``kitchen-partial``, ``kitchen-mixed`` | Franka Kitchen (:mod:`uarrl.envs.kitchen`) | 60 | 9 | 280 |
"""

from __future__ import annotations

import functools

import gymnasium as gym

from uarrl.envs.kitchen import HORIZON as KITCHEN_HORIZON
from uarrl.envs.kitchen import TASKS as KITCHEN_TASKS
from uarrl.envs.kitchen import KitchenEnv
from uarrl.envs.manipulation import TASKS as ROBOSUITE_TASKS
from uarrl.envs.point_gap import PointGapDemonstrator, PointGapEnv, make_demonstrations, make_play

HORIZONS = {"point-gap": 50, **{task: spec.horizon for task, spec in ROBOSUITE_TASKS.items()},
            **{task: KITCHEN_HORIZON for task in KITCHEN_TASKS}}


def make(task: str, horizon: int | None = None, **kwargs) -> gym.Env:
    """Build ``task`` with its horizon (a time-out truncates the episode)."""
    if task == "point-gap":
        env = PointGapEnv(**kwargs)
    elif task in ROBOSUITE_TASKS:
        from uarrl.envs.manipulation import RobosuiteEnv

        env = RobosuiteEnv(task, **kwargs)
    elif task in KITCHEN_TASKS:
        env = KitchenEnv(task, **kwargs)
    else:
        raise ValueError(f"unknown task {task!r}; available: {sorted(HORIZONS)}")
    return gym.wrappers.TimeLimit(env, max_episode_steps=horizon or HORIZONS[task])


def make_vector(task: str, num_envs: int, horizon: int | None = None, **kwargs) -> gym.vector.VectorEnv:
    """``num_envs`` copies of ``task``, each stepping in its own worker process.

    Episodes reset in the same step that ends them (``autoreset_mode=SAME_STEP``), so no
    transition spans two episodes; the last observation of an ended episode is in
    ``info["final_obs"]``.
    """
    return gym.vector.AsyncVectorEnv(
        [functools.partial(make, task, horizon, **kwargs) for _ in range(num_envs)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )


__all__ = ["make", "make_vector", "make_demonstrations", "make_play", "PointGapEnv", "PointGapDemonstrator", "HORIZONS"]
