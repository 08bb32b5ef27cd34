"""Minari's kitchen datasets, read and written with h5py (Minari itself needs NumPy >= 2).

A Minari dataset is a directory with ``data/main_data.hdf5`` and ``data/metadata.json``. The
HDF5 file holds one group ``episode_<i>`` per episode (attrs ``id``, ``total_steps``, ``seed``)
with ``actions`` (T, 9), ``rewards``, ``terminations``, ``truncations`` (T,) and
``observations`` with one more row than actions (the last after the final step). Minari's
Franka Kitchen datasets (``D4RL/kitchen/complete-v2`` ...) keep FrankaKitchen-v1's dict
observation: ``observations/observation`` (T + 1, 59: robot qpos 9, qvel 9, object qpos 21,
qvel 20), ``observations/desired_goal/<sub-task>`` and ``observations/achieved_goal/<sub-task>``;
their reward is the number of target sub-tasks complete after each step. An episode whose
``observations`` is a flat (T + 1, 60) array (uarrl's own observation) loads too.

Files written here take that dict layout; the velocities in ``observation`` are the simulator's
exact ones (the environment adds its noise to positions only in the 60-dim observation).
See :mod:`uarrl.datasets.kitchen` for the rewards and dones that come back.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import gymnasium as gym
import h5py
import numpy as np

from uarrl.datasets.kitchen import Episode, check_goal, transitions
from uarrl.envs.kitchen import (ACT_DIM, ELEMENT_GOALS, ELEMENT_INDICES, HORIZON, OBS_DIM, QPOS_DIM, ROBOT_DIM,
                                TASK_ELEMENTS, TASKS, completed, flat_obs)
from uarrl.io import atomic_path, read_hdf5
from uarrl.utils import require_finite

MAIN_FILE = Path("data") / "main_data.hdf5"
METADATA_FILE = Path("data") / "metadata.json"
RAW_DIM = 59  # FrankaKitchen-v1's "observation"
EPISODE = re.compile(r"episode_(\d+)")


def write_minari(directory: str | Path, task: str, episodes: list[Episode], dataset_id: str | None = None) -> None:
    """Write ``episodes`` of ``task`` as a Minari dataset in ``directory`` (its HDF5 file and
    metadata each appear only once complete)."""
    if task not in TASKS:
        raise ValueError(f"unknown kitchen task {task!r}; available: {sorted(TASKS)}")
    if not episodes:
        raise ValueError("write_minari: no episodes")
    elements = TASK_ELEMENTS[TASKS[task]]
    for e in episodes:
        check_goal("write_minari", task, e.obs[:, QPOS_DIM:])
    directory = Path(directory)
    with atomic_path(directory / MAIN_FILE) as tmp, h5py.File(tmp, "w") as f:
        for i, e in enumerate(episodes):
            group = f.create_group(f"episode_{i}")
            group.attrs.update({"id": i, "total_steps": len(e.actions)})
            if e.seed is not None:
                group.attrs["seed"] = e.seed
            qpos, qvel = e.states[:, :QPOS_DIM], e.states[:, QPOS_DIM:]
            # FrankaKitchen-v1's observation: the (noisy) positions as observed, exact velocities
            observation = np.concatenate([e.obs[:, :ROBOT_DIM], qvel[:, :ROBOT_DIM], e.obs[:, ROBOT_DIM:QPOS_DIM],
                                          qvel[:, ROBOT_DIM:]], axis=1)
            group.create_dataset("observations/observation", data=observation.astype(np.float64))
            for element in elements:
                idx = list(ELEMENT_INDICES[element])
                group.create_dataset(f"observations/achieved_goal/{element}", data=qpos[:, idx])
                group.create_dataset(f"observations/desired_goal/{element}",
                                     data=np.tile(ELEMENT_GOALS[element], (len(qpos), 1)))
            group.create_dataset("actions", data=e.actions.astype(np.float64))
            group.create_dataset("rewards", data=completed(qpos[1:], elements).sum(axis=1).astype(np.float64))
            last = np.arange(len(e.actions)) == len(e.actions) - 1
            group.create_dataset("terminations", data=last & e.terminated)
            group.create_dataset("truncations", data=last & e.truncated)
            group.create_dataset("infos/success", data=np.r_[False, completed(qpos[1:], elements).all(axis=1)])
    metadata = {
        "dataset_id": dataset_id or f"{task}-v0",
        "total_episodes": len(episodes),
        "total_steps": int(sum(len(e.actions) for e in episodes)),
        "data_format": "hdf5",
        "observation_space": json.dumps(_space(_observation_space(elements))),
        "action_space": json.dumps(_space(gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float64))),
        "env_spec": _env_spec(elements),
        "minari_version": ">=0.4",
        "algorithm_name": "uarrl scripted kitchen demonstrator",
    }
    with atomic_path(directory / METADATA_FILE) as tmp:
        Path(tmp).write_text(json.dumps(metadata))


def load_minari(path: str | Path, task: str) -> dict[str, np.ndarray]:
    """Load a Minari kitchen dataset (its directory or its ``main_data.hdf5``) into flat
    transitions of ``task``: ``obs``, ``next_obs``, ``actions``, ``rewards``, ``dones``, ``episode``."""
    if task not in TASKS:
        raise ValueError(f"unknown kitchen task {task!r}; available: {sorted(TASKS)}")
    path = Path(path)
    file = path / MAIN_FILE if path.is_dir() else path
    with read_hdf5(file, "Minari dataset") as f:
        names = sorted((k for k in f if EPISODE.fullmatch(k)), key=lambda k: int(k[len("episode_"):]))
        if not names:
            d4rl = "observations" in f
            hint = " (it has top-level 'observations': a D4RL file, see uarrl.datasets.d4rl)" if d4rl else ""
            raise ValueError(f"{file} is not a Minari dataset: no episode_<i> groups{hint}")
        episodes = [_read_episode(file, f[name], name) for name in names]
    obs = np.concatenate([o[:-1] for o, _ in episodes])
    check_goal(file, task, np.concatenate([o[:, QPOS_DIM:] for o, _ in episodes]))
    episode = np.repeat(np.arange(len(episodes)), [len(a) for _, a in episodes])
    return transitions(obs, np.concatenate([o[1:] for o, _ in episodes]), np.concatenate([a for _, a in episodes]),
                       episode, task)


def _read_episode(file: Path, group: h5py.Group, name: str) -> tuple[np.ndarray, np.ndarray]:
    """One episode's (T + 1, 60) observations and (T, 9) actions."""
    actions = group.get("actions")
    if not isinstance(actions, h5py.Dataset) or actions.ndim != 2 or actions.shape[1] != ACT_DIM:
        shape = actions.shape if isinstance(actions, h5py.Dataset) else "missing"
        raise ValueError(f"{file}: {name}/actions is {shape}; the kitchen's actions are (T, {ACT_DIM})")
    T, observations = len(actions), group.get("observations")
    if isinstance(observations, h5py.Dataset):  # a flat observation: uarrl's own
        obs = observations[()]
        if obs.shape != (T + 1, OBS_DIM):
            raise ValueError(f"{file}: {name}/observations has shape {obs.shape}, expected ({T + 1}, {OBS_DIM}) "
                             f"(or FrankaKitchen-v1's dict observation)")
    elif isinstance(observations, h5py.Group):
        raw, goals = observations.get("observation"), observations.get("desired_goal")
        if not isinstance(raw, h5py.Dataset) or not isinstance(goals, h5py.Group):
            raise ValueError(f"{file}: {name}/observations lacks FrankaKitchen-v1's 'observation' and 'desired_goal'")
        if raw.shape != (T + 1, RAW_DIM):
            raise ValueError(f"{file}: {name}/observations/observation has shape {raw.shape}, "
                             f"expected ({T + 1}, {RAW_DIM}) (FrankaKitchen-v1's)")
        unknown = sorted(set(goals) - set(ELEMENT_INDICES))
        if unknown:
            raise ValueError(f"{file}: {name}/observations/desired_goal has unknown sub-tasks {unknown}")
        goal = np.zeros((T + 1, QPOS_DIM))
        for element, ds in goals.items():
            goal[:, list(ELEMENT_INDICES[element])] = ds[()].reshape(T + 1, -1)
        obs = flat_obs(raw[()], goal)
    else:
        raise ValueError(f"{file}: {name} has no observations")
    actions = actions[()]
    require_finite({"observations": obs, "actions": actions}, f"{file}: {name}")
    return obs.astype(np.float32), actions.astype(np.float32)


def _observation_space(elements) -> gym.spaces.Dict:
    goals = gym.spaces.Dict({e: gym.spaces.Box(-np.inf, np.inf, (len(ELEMENT_INDICES[e]),), np.float64)
                             for e in elements})
    return gym.spaces.Dict({"achieved_goal": goals, "desired_goal": goals,
                            "observation": gym.spaces.Box(-np.inf, np.inf, (RAW_DIM,), np.float64)})


def _space(space: gym.Space) -> dict:
    """Minari's JSON description of a Box or Dict space."""
    if isinstance(space, gym.spaces.Dict):
        return {"type": "Dict", "subspaces": {k: _space(s) for k, s in space.spaces.items()}}
    return {"type": "Box", "dtype": str(space.dtype), "shape": list(space.shape),
            "low": space.low.tolist(), "high": space.high.tolist()}


def _env_spec(elements) -> str:
    """FrankaKitchen-v1's spec with this task's targets, for Minari's ``recover_environment``."""
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    spec = dataclasses.replace(gym.spec("FrankaKitchen-v1"), max_episode_steps=HORIZON,
                               kwargs={"tasks_to_complete": list(elements)})
    return spec.to_json()
