"""robosuite Lift, Can (PickPlaceCan) and Square (NutAssemblySquare) with robomimic's observations.

Panda arm, OSC pose control (robosuite 1.5's composite BASIC controller), 20 Hz, no rendering.
The flat observation follows robomimic's low-dim layout: ``object``, ``robot0_eef_pos``,
``robot0_eef_quat``, ``robot0_gripper_qpos`` = 19 (Lift) or 23 (Can, Square) dims, with the
object vector in the order of robomimic's datasets, ``[pos, quat, to-eef pos, to-eef quat]``
(robosuite 1.5's own ``object-state`` puts the to-eef part first). robosuite fills the to-eef
values with zeros in the observation that ``reset`` returns; the wrapper refreshes the
observables once so the first observation is complete.

Reward: 1 on the step the task succeeds, else 0; success terminates. robosuite never ends an
episode itself (``ignore_done``); the horizon truncates it (``uarrl.envs.make``).
"""

from __future__ import annotations

import json
import logging
from contextlib import contextmanager
from dataclasses import dataclass

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class TaskSpec:
    env_name: str  # robosuite environment class, as in robomimic's env_args
    object_keys: tuple[str, ...]  # robosuite observables forming robomimic's "object" vector
    object_dim: int
    horizon: int


TASKS = {
    "lift": TaskSpec("Lift", ("cube_pos", "cube_quat", "gripper_to_cube_pos"), 10, 300),
    "can": TaskSpec("PickPlaceCan", ("Can_pos", "Can_quat", "Can_to_robot0_eef_pos",
                                     "Can_to_robot0_eef_quat"), 14, 300),
    "square": TaskSpec("NutAssemblySquare", ("SquareNut_pos", "SquareNut_quat",
                                             "SquareNut_to_robot0_eef_pos",
                                             "SquareNut_to_robot0_eef_quat"), 14, 400),
}
ROBOT_KEYS = (("robot0_eef_pos", 3), ("robot0_eef_quat", 4), ("robot0_gripper_qpos", 2))
ACT_DIM = 7


def obs_layout(task: str) -> list[tuple[str, int]]:
    """robomimic's low-dim observation keys and sizes, in the flat observation's order."""
    return [("object", TASKS[task].object_dim), *ROBOT_KEYS]


def obs_dim(task: str) -> int:
    return sum(n for _, n in obs_layout(task))


def split_obs(task: str, flat: np.ndarray) -> dict[str, np.ndarray]:
    """Flat ``(..., obs_dim)`` observations -> robomimic's per-key arrays."""
    out, start = {}, 0
    for key, n in obs_layout(task):
        out[key] = flat[..., start : start + n]
        start += n
    return out


def env_kwargs(task: str, control_freq: int = 20) -> dict:
    """robosuite constructor arguments (also written to datasets as robomimic's env_args)."""
    from robosuite.controllers import load_composite_controller_config

    return dict(
        robots="Panda",
        controller_configs=load_composite_controller_config(controller="BASIC", robot="Panda"),
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        use_object_obs=True,
        reward_shaping=False,
        control_freq=control_freq,
        ignore_done=True,
        hard_reset=False,  # ~3 ms per reset instead of ~200 ms
    )


def env_args(task: str, control_freq: int = 20) -> str:
    """robomimic's ``data.attrs["env_args"]`` JSON for this task."""
    return json.dumps({"env_name": TASKS[task].env_name, "type": 1,
                       "env_kwargs": env_kwargs(task, control_freq)}, default=str)


@contextmanager
def _global_numpy_seed(seed: int):
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


class RobosuiteEnv(gym.Env):
    """A gymnasium view of one robosuite task with robomimic's flat observation."""

    metadata = {"render_modes": []}  # gymnasium's vector envs read this

    def __init__(self, task: str, control_freq: int = 20, model_seed: int = 0):
        import robosuite

        # robosuite warns at every construction that the BASIC config names parts a Panda
        # lacks (legs, torso, ...): harmless, and it would bury real messages.
        logging.getLogger("robosuite_logs").setLevel(logging.ERROR)
        if task not in TASKS:
            raise ValueError(f"unknown robosuite task {task!r}; available: {sorted(TASKS)}")
        self.task, self.spec_ = task, TASKS[task]
        # Building the model draws from NumPy's global generator too (Lift's cube size): seed
        # it, so every process builds the same scene; resets keep that model (no hard reset).
        with _global_numpy_seed(model_seed):
            self.sim_env = robosuite.make(self.spec_.env_name, **env_kwargs(task, control_freq))
        dim = obs_dim(task)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)

    def flatten(self, raw: dict) -> np.ndarray:
        parts = [raw[k] for k in self.spec_.object_keys] + [raw[k] for k, _ in ROBOT_KEYS]
        return np.concatenate(parts).astype(np.float32)

    def sim_state(self) -> np.ndarray:
        """The flattened MuJoCo state, robomimic's ``states`` entry."""
        return np.asarray(self.sim_env.sim.get_state().flatten(), np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        # robosuite samples object placements from NumPy's global generator: seed it from this
        # env's own generator for the reset only, and leave the caller's global state alone.
        with _global_numpy_seed(int(self.np_random.integers(2**31))):
            self.sim_env.reset()
        raw = self.sim_env._get_observations(force_update=True)  # fills the to-eef zeros
        return self.flatten(raw), {"state": self.sim_state()}

    def step(self, action):
        action = np.asarray(action, np.float64)
        if action.shape != (ACT_DIM,) or not np.isfinite(action).all():
            raise ValueError(f"{self.task}: expected a finite action of shape ({ACT_DIM},), got {action}")
        raw, _, _, _ = self.sim_env.step(np.clip(action, -1.0, 1.0))
        success = bool(self.sim_env._check_success())
        info = {"success": success, "state": self.sim_state()}
        return self.flatten(raw), float(success), success, False, info

    def close(self):
        self.sim_env.close()
