"""Franka Kitchen (gymnasium-robotics ``FrankaKitchen-v1``) with D4RL's flat observation.

``kitchen-complete``, ``kitchen-partial`` and ``kitchen-mixed`` are the environments of D4RL's
three kitchen datasets. As in D4RL, complete and partial share one goal (microwave, kettle,
light switch, slide cabinet); mixed has its own (microwave, kettle, bottom burner, light
switch): D4RL registers ``kitchen-mixed-v0`` on ``KitchenMicrowaveKettleBottomBurnerLightV0``.

Observation (60, float32), D4RL's ``concatenate([qp, obj_qp, goal])``:

* 0-6: arm joint angles (``panda0_joint1`` ... ``joint7``); 7-8: finger joint positions;
* 9-29: object joint positions: 9-16 burner knobs and burners (11-12 the bottom left one),
  17-18 light switch and light, 19 slide cabinet, 20-21 hinge cabinet doors, 22 microwave
  door, 23-29 kettle position and quaternion;
* 30-59: the goal, a 30-vector laid out like ``qpos`` (0-29): D4RL's ``_get_task_goal``
  writes each target sub-task's goal at its qpos indices (:data:`ELEMENT_INDICES`), zeros
  elsewhere.

For kitchen-complete the goal is 0 except ``[47, 48] = -0.69, -0.05`` (light switch),
``49 = 0.37`` (slide cabinet), ``52 = -0.75`` (microwave) and ``53-59 = -0.23, 0.75, 1.62,
0.99, 0, 0, -0.06`` (kettle); kitchen-mixed's has ``[41, 42] = -0.88, -0.01`` (bottom burner)
instead of the slide cabinet's entry. The joint positions come from ``FrankaKitchen-v1``'s
``observation`` (its entries 0-8 and 18-38) and so carry its small observation noise; D4RL's
own noise is larger (``robot_noise_ratio`` 0.1 on robot and objects, against 0.01 and 0.0005).

Action (9): joint velocities in [-1, 1] (x 2 rad/s; the last two drive the fingers).
Reward: the number of target sub-tasks completed at that step (each counts once per episode, a
sub-task is complete within 0.3 of its goal, D4RL's ``BONUS_THRESH``). ``info`` holds
``tasks_completed`` (the completed sub-tasks, in order of completion), ``score`` (their share
of the four), ``success`` (all four) and ``state`` (MuJoCo qpos and qvel); success
terminates, the horizon (280) truncates.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

ROBOT_DIM, OBJECT_DIM = 9, 21  # D4RL's N_DOF_ROBOT, N_DOF_OBJECT
QPOS_DIM = ROBOT_DIM + OBJECT_DIM
OBS_DIM = QPOS_DIM + QPOS_DIM  # qpos then the goal laid out like qpos
ACT_DIM = 9
HORIZON = 280
# D4RL's OBS_ELEMENT_INDICES / OBS_ELEMENT_GOALS: qpos indices and goal of each sub-task
ELEMENT_INDICES = {
    "bottom burner": (11, 12),
    "top burner": (15, 16),
    "light switch": (17, 18),
    "slide cabinet": (19,),
    "hinge cabinet": (20, 21),
    "microwave": (22,),
    "kettle": (23, 24, 25, 26, 27, 28, 29),
}
ELEMENT_GOALS = {
    "bottom burner": (-0.88, -0.01),
    "top burner": (-0.92, -0.01),
    "light switch": (-0.69, -0.05),
    "slide cabinet": (0.37,),
    "hinge cabinet": (0.0, 1.45),
    "microwave": (-0.75,),
    "kettle": (-0.23, 0.75, 1.62, 0.99, 0.0, 0.0, -0.06),
}
BONUS_THRESH = 0.3
# The target sub-tasks of each dataset's environment, in the order of D4RL's TASK_ELEMENTS
TASK_ELEMENTS = {
    "complete": ("microwave", "kettle", "light switch", "slide cabinet"),
    "partial": ("microwave", "kettle", "light switch", "slide cabinet"),
    "mixed": ("microwave", "kettle", "bottom burner", "light switch"),
}
TASKS = {f"kitchen-{name}": name for name in TASK_ELEMENTS}


def goal_vector(elements) -> np.ndarray:
    """D4RL's 30-dim goal: each element's goal at its qpos indices, zeros elsewhere."""
    goal = np.zeros(QPOS_DIM)
    for element in elements:
        goal[list(ELEMENT_INDICES[element])] = ELEMENT_GOALS[element]
    return goal


def completed(obs: np.ndarray, elements) -> np.ndarray:
    """Which of ``elements`` are complete in flat observations ``(..., 60)``: ``(..., len)`` bools."""
    obs = np.asarray(obs)
    done = [np.linalg.norm(obs[..., list(ELEMENT_INDICES[e])] - ELEMENT_GOALS[e], axis=-1) < BONUS_THRESH
            for e in elements]
    return np.stack(done, axis=-1)


def normalized_score(task: str, returns) -> np.ndarray:
    """D4RL's normalized reward of episode returns: the share of ``task``'s targets completed
    (each pays 1 once, so a return is the number completed)."""
    if task not in TASKS:
        raise ValueError(f"unknown kitchen task {task!r}; available: {sorted(TASKS)}")
    return np.asarray(returns, dtype=np.float64) / len(TASK_ELEMENTS[TASKS[task]])


def flat_obs(observation: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """``FrankaKitchen-v1``'s 59-dim ``observation`` (robot qpos 9, qvel 9, object qpos 21,
    qvel 20) and a goal vector -> D4RL's 60-dim observation."""
    observation = np.asarray(observation)
    robot_qpos = observation[..., :ROBOT_DIM]
    object_qpos = observation[..., 2 * ROBOT_DIM:2 * ROBOT_DIM + OBJECT_DIM]
    goal = np.broadcast_to(goal, (*observation.shape[:-1], QPOS_DIM))
    return np.concatenate([robot_qpos, object_qpos, goal], axis=-1).astype(np.float32)


class KitchenEnv(gym.Env):
    """One of D4RL's kitchen tasks on gymnasium-robotics' simulation, flat observations."""

    metadata = {"render_modes": []}

    def __init__(self, task: str = "kitchen-complete", robot_noise_ratio: float = 0.01,
                 object_noise_ratio: float = 0.0005):
        from gymnasium_robotics.envs.franka_kitchen.kitchen_env import KitchenEnv as RoboticsKitchen

        if task not in TASKS:
            raise ValueError(f"unknown kitchen task {task!r}; available: {sorted(TASKS)}")
        self.task = task
        self.elements = TASK_ELEMENTS[TASKS[task]]
        self.goal = goal_vector(self.elements)
        # Our own bookkeeping decides reward and termination; the inner env only simulates.
        self.sim = RoboticsKitchen(tasks_to_complete=list(self.elements),
                                   terminate_on_tasks_completed=False, remove_task_when_completed=False,
                                   robot_noise_ratio=robot_noise_ratio, object_noise_ratio=object_noise_ratio)
        self.model, self.data = self.sim.model, self.sim.data
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
        self.done_elements: list[str] = []

    def sim_state(self) -> np.ndarray:
        """MuJoCo qpos (30) and qvel (29), D4RL's ``infos/qpos`` and ``infos/qvel``."""
        return np.concatenate([self.data.qpos, self.data.qvel])

    def _info(self) -> dict:
        return {"tasks_completed": tuple(self.done_elements),
                "score": len(self.done_elements) / len(self.elements),
                "success": len(self.done_elements) == len(self.elements),
                "state": self.sim_state()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        # The start state is fixed (as in D4RL); the seed drives the observation noise.
        raw, _ = self.sim.reset(seed=int(self.np_random.integers(2**31)))
        self.done_elements = []
        return flat_obs(raw["observation"], self.goal), self._info()

    def step(self, action):
        action = np.asarray(action, np.float64)
        if action.shape != (ACT_DIM,) or not np.isfinite(action).all():
            raise ValueError(f"{self.task}: expected a finite action of shape ({ACT_DIM},), got {action}")
        raw, _, _, _, _ = self.sim.step(np.clip(action, -1.0, 1.0))
        # completion on the simulator's exact joint positions, as FrankaKitchen-v1 rewards
        now = completed(self.data.qpos, self.elements)
        new = [e for e, done in zip(self.elements, now) if done and e not in self.done_elements]
        self.done_elements += new
        info = self._info()
        return flat_obs(raw["observation"], self.goal), float(len(new)), info["success"], False, info

    def close(self):
        self.sim.close()
