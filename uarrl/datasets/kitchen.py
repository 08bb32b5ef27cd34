"""Franka Kitchen datasets: episodes as recorded, and the flat transitions they train on.

A dataset on disk is either D4RL's flat HDF5 file (:mod:`uarrl.datasets.d4rl`) or a Minari
dataset (:mod:`uarrl.datasets.minari`); :func:`uarrl.datasets.load_kitchen` reads either into the arrays
:func:`uarrl.datasets.load_robomimic` returns for robosuite: ``obs``, ``next_obs`` (D4RL's
60-dim observations), ``actions``, ``rewards``, ``dones``, ``episode``.

Rewards and dones are those of :class:`uarrl.envs.kitchen.KitchenEnv`, recomputed from the
observations: a transition pays 1 for each target sub-task first complete in its next
observation, and is done once all targets are. The files' own rewards follow another rule
(D4RL and Minari's kitchen data pay, at every step, the number of sub-tasks complete) and
D4RL marks the end of every demonstration terminal, solved or not, so neither is taken over.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uarrl.envs.kitchen import (ACT_DIM, ELEMENT_GOALS, ELEMENT_INDICES, OBS_DIM, TASK_ELEMENTS, TASKS, completed,
                                goal_vector)

STATE_DIM = 59  # MuJoCo qpos (30) and qvel (29)


@dataclass(frozen=True)
class Episode:
    """One recorded episode: ``T`` actions between ``T + 1`` observations."""

    obs: np.ndarray  # (T + 1, 60) D4RL observations, the last one after the final action
    actions: np.ndarray  # (T, 9)
    states: np.ndarray  # (T + 1, 59) simulator qpos and qvel with each observation
    terminated: bool  # ended by success
    truncated: bool  # cut short: the horizon, or the demonstrator's plan ran out
    seed: int | None = None  # the environment reset's seed

    def __post_init__(self):
        T = len(self.actions)
        want = {"obs": (T + 1, OBS_DIM), "actions": (T, ACT_DIM), "states": (T + 1, STATE_DIM)}
        for name, shape in want.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"Episode: {name} has shape {np.shape(getattr(self, name))}, expected {shape}")
        if T == 0:
            raise ValueError("Episode: no actions")


def goal_elements(goal: np.ndarray) -> tuple[str, ...]:
    """The sub-tasks whose goal a 30-dim goal vector holds (D4RL writes zeros elsewhere)."""
    return tuple(e for e, idx in ELEMENT_INDICES.items()
                 if np.any(goal[list(idx)]) and np.allclose(goal[list(idx)], ELEMENT_GOALS[e], atol=1e-4))


def check_goal(path, task: str, goals: np.ndarray) -> None:
    """One clear error unless every row of ``goals`` (``(N, 30)``) is ``task``'s goal vector
    (kitchen-complete and kitchen-partial share one)."""
    want = goal_vector(TASK_ELEMENTS[TASKS[task]])
    bad = ~np.isclose(goals, want, atol=1e-4).all(axis=1)
    if bad.any():
        have = goal_elements(goals[np.argmax(bad)])
        owners = [t for t, kind in TASKS.items() if set(TASK_ELEMENTS[kind]) == set(have)]
        of = f" ({' / '.join(owners)})" if owners else ""
        raise ValueError(f"{path}: row {np.argmax(bad)}'s goal is {', '.join(have) or 'not a kitchen goal'}{of}, "
                         f"not {task}'s ({', '.join(TASK_ELEMENTS[TASKS[task]])})")


def transitions(obs: np.ndarray, next_obs: np.ndarray, actions: np.ndarray, episode: np.ndarray,
                task: str) -> dict[str, np.ndarray]:
    """Flat transitions with the environment's rewards and dones (see the module doc)."""
    elements = TASK_ELEMENTS[TASKS[task]]
    now = completed(next_obs, elements)
    rewards, dones = np.zeros(len(obs), np.float32), np.zeros(len(obs), np.float32)
    starts = np.flatnonzero(np.r_[True, episode[1:] != episode[:-1]])
    for lo, hi in zip(starts, np.r_[starts[1:], len(obs)]):
        ever = np.logical_or.accumulate(now[lo:hi], axis=0)
        before = np.vstack([np.zeros((1, len(elements)), bool), ever[:-1]])
        rewards[lo:hi] = (ever & ~before).sum(axis=1)
        dones[lo:hi] = ever.all(axis=1)
    return {"obs": obs.astype(np.float32), "next_obs": next_obs.astype(np.float32),
            "actions": actions.astype(np.float32), "rewards": rewards, "dones": dones,
            "episode": np.asarray(episode, np.int64)}


__all__ = ["Episode", "transitions", "check_goal", "goal_elements"]
