"""D4RL's Franka Kitchen HDF5 files: write recorded episodes, load real or written files.

A D4RL file is flat: top-level datasets ``observations`` (N, 60), ``actions`` (N, 9),
``rewards`` (N,) and ``terminals`` (N,), optionally ``timeouts`` (N,); an episode ends where
either is set (and at the file's end). D4RL's kitchen files (``kitchen-complete-v0`` is
``mini_kitchen_microwave_kettle_light_slider-v0.hdf5``) mark the end of every demonstration
terminal and pay, at each step, the number of target sub-tasks complete in its observation.

Files written here keep that reward, mark success ``terminals`` and other episode ends
``timeouts`` (D4RL's MuJoCo convention), and add ``next_observations`` (the field name of
``d4rl.qlearning_dataset``) so the last transition of each episode survives, and
``infos/qpos`` (N, 30), ``infos/qvel`` (N, 29), the simulator state as D4RL's MuJoCo datasets
store it. Loading a file without ``next_observations`` (a real one) takes each next
observation from the row below and so drops the last row of every episode. See
:mod:`uarrl.datasets.kitchen` for the rewards and dones that come back.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from uarrl.datasets.kitchen import STATE_DIM, Episode, check_goal, transitions
from uarrl.envs.kitchen import ACT_DIM, OBS_DIM, QPOS_DIM, TASK_ELEMENTS, TASKS, completed
from uarrl.io import atomic_path, read_hdf5
from uarrl.utils import require_finite

REQUIRED = ("observations", "actions", "rewards", "terminals")


def write_d4rl(path: str | Path, task: str, episodes: list[Episode]) -> None:
    """Write ``episodes`` of ``task`` as one D4RL file (complete once renamed onto ``path``)."""
    if task not in TASKS:
        raise ValueError(f"unknown kitchen task {task!r}; available: {sorted(TASKS)}")
    if not episodes:
        raise ValueError("write_d4rl: no episodes")
    elements = TASK_ELEMENTS[TASKS[task]]
    obs = np.concatenate([e.obs[:-1] for e in episodes]).astype(np.float32)
    check_goal("write_d4rl", task, obs[:, QPOS_DIM:])
    last = np.cumsum([len(e.actions) for e in episodes]) - 1
    terminals, timeouts = np.zeros(len(obs), bool), np.zeros(len(obs), bool)
    terminals[last] = [e.terminated for e in episodes]
    timeouts[last] = [not e.terminated for e in episodes]
    states = np.concatenate([e.states[:-1] for e in episodes])
    fields = {
        "observations": obs,
        "next_observations": np.concatenate([e.obs[1:] for e in episodes]).astype(np.float32),
        "actions": np.concatenate([e.actions for e in episodes]).astype(np.float32),
        "rewards": completed(obs, elements).sum(axis=1).astype(np.float32),  # D4RL's relabelling
        "terminals": terminals,
        "timeouts": timeouts,
        "infos/qpos": states[:, :QPOS_DIM],
        "infos/qvel": states[:, QPOS_DIM:],
    }
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        for key, value in fields.items():
            f.create_dataset(key, data=value, compression="gzip")


def load_d4rl(path: str | Path, task: str) -> dict[str, np.ndarray]:
    """Load a D4RL kitchen file (real or written here) into flat transitions of ``task``.

    Returns ``obs``, ``next_obs``, ``actions``, ``rewards``, ``dones``, ``episode`` and, where
    the file has ``infos/qpos`` and ``infos/qvel``, ``states``.
    """
    if task not in TASKS:
        raise ValueError(f"unknown kitchen task {task!r}; available: {sorted(TASKS)}")
    path = Path(path)
    with read_hdf5(path, "D4RL dataset") as f:
        missing = [k for k in REQUIRED if not isinstance(f.get(k), h5py.Dataset)]
        if missing:
            raise ValueError(f"{path} is not a D4RL dataset: it lacks {missing}{_layout_hint(f)}")
        raw = {k: f[k][()] for k in (*REQUIRED, "timeouts", "next_observations", "infos/qpos", "infos/qvel")
               if isinstance(f.get(k), h5py.Dataset)}
    require_finite(raw, str(path))
    obs, n = raw["observations"], len(raw["observations"])
    if obs.ndim != 2 or obs.shape[1] != OBS_DIM:
        hint = {59: " (FrankaKitchen-v1's raw observation, as in Minari's datasets)",
                30: " (positions without the goal)"}.get(obs.shape[-1], "")
        raise ValueError(f"{path}: observations have shape {obs.shape}{hint}; "
                         f"D4RL's kitchen observations are (N, {OBS_DIM})")
    steps = {"actions": (ACT_DIM,), "rewards": (), "terminals": (), "timeouts": (), "next_observations": (OBS_DIM,),
             "infos/qpos": (QPOS_DIM,), "infos/qvel": (STATE_DIM - QPOS_DIM,)}
    for key, step in steps.items():
        if key in raw:
            if key in ("rewards", "terminals", "timeouts") and raw[key].shape == (n, 1):  # as d4rl accepts
                raw[key] = raw[key][:, 0]
            if raw[key].shape != (n, *step):
                raise ValueError(f"{path}: {key} has shape {raw[key].shape}, expected {(n, *step)}")
    check_goal(path, task, obs[:, QPOS_DIM:])

    ends = raw["terminals"].astype(bool) | raw.get("timeouts", np.zeros(n)).astype(bool)
    ends[-1] = True
    episode = np.r_[0, np.cumsum(ends)[:-1]]
    if "next_observations" in raw:
        keep, next_obs = np.ones(n, bool), raw["next_observations"]
    else:  # the next observation is the next row's; an episode's last row has none
        keep, next_obs = ~ends, np.r_[obs[1:], obs[-1:]]
    if not keep.any():
        raise ValueError(f"{path}: no episode is longer than one step, so no transition has a next observation")
    _, episode = np.unique(episode[keep], return_inverse=True)
    out = transitions(obs[keep], next_obs[keep], raw["actions"][keep], episode, task)
    if "infos/qpos" in raw and "infos/qvel" in raw:
        out["states"] = np.concatenate([raw["infos/qpos"], raw["infos/qvel"]], axis=1)[keep].astype(np.float64)
    return out


def _layout_hint(f: h5py.File) -> str:
    if isinstance(f.get("data"), h5py.Group):
        return " (it has a 'data' group: a robomimic file?)"
    if any(k.startswith("episode_") for k in f):
        return " (it has episode_<i> groups: a Minari file, see uarrl.datasets.minari)"
    return ""
