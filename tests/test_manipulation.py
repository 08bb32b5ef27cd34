"""robosuite tasks through uarrl.envs.make: the paper's observation layout and episode ends."""

import numpy as np
import pytest

from uarrl.envs import make, make_vector
from uarrl.envs.manipulation import TASKS, obs_dim, split_obs

DIMS = {"lift": 19, "can": 23, "square": 23}


@pytest.fixture(scope="module", params=sorted(TASKS))
def task_env(request):
    env = make(request.param)
    yield request.param, env
    env.close()


def test_observation_layout(task_env):
    task, env = task_env
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (DIMS[task],) == (obs_dim(task),)
    assert env.action_space.shape == (7,)
    parts = split_obs(task, obs)
    raw = env.unwrapped.sim_env._get_observations()
    prefix = {"lift": "cube", "can": "Can", "square": "SquareNut"}[task]
    # robomimic's object order: [pos, quat, to-eef pos(, to-eef quat)], not robosuite 1.5's
    np.testing.assert_allclose(parts["object"][:3], raw[f"{prefix}_pos"], rtol=1e-6)
    np.testing.assert_allclose(parts["object"][3:7], raw[f"{prefix}_quat"], rtol=1e-6)
    np.testing.assert_allclose(parts["robot0_eef_pos"], raw["robot0_eef_pos"], rtol=1e-6)
    np.testing.assert_allclose(parts["robot0_gripper_qpos"], raw["robot0_gripper_qpos"], rtol=1e-6)
    assert "state" in info and info["state"].ndim == 1


def test_reset_observation_has_no_zero_placeholders(task_env):
    task, env = task_env
    obs, _ = env.reset(seed=1)
    to_eef = split_obs(task, obs)["object"][7:]
    assert np.abs(to_eef).sum() > 0.05  # filled, not zero placeholders
    # and it is what robosuite reports once its observables are refreshed
    obs_next, *_ = env.step(np.zeros(7))
    np.testing.assert_allclose(split_obs(task, obs_next)["object"][7:10], to_eef[:3], atol=0.02)


def test_resets_are_seeded_and_leave_numpy_global_state_alone(task_env):
    _, env = task_env
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    c, _ = env.reset(seed=6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(np.random.get_state()[1], before)


def test_horizon_truncates_without_terminating():
    env = make("lift", horizon=3)
    env.reset(seed=0)
    ends = [env.step(np.zeros(7))[2:4] for _ in range(3)]
    assert ends == [(False, False), (False, False), (False, True)]
    env.close()


def test_success_gives_reward_one_and_terminates():
    env = make("lift")
    env.reset(seed=0)
    sim_env = env.unwrapped.sim_env
    joint = sim_env.cube.joints[0]
    qpos = sim_env.sim.data.get_joint_qpos(joint).copy()
    qpos[2] += 0.2  # lift the cube above the success height
    sim_env.sim.data.set_joint_qpos(joint, qpos)
    sim_env.sim.forward()
    _, reward, terminated, truncated, info = env.step(np.zeros(7))
    assert reward == 1.0 and terminated and not truncated and info["success"]
    env.close()


def test_bad_action_and_unknown_task():
    env = make("lift")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"finite action of shape \(7,\)"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match=r"finite action"):
        env.step(np.full(7, np.nan))
    env.close()
    with pytest.raises(ValueError, match="unknown task 'stack'"):
        make("stack")


def test_vector_env_steps_in_workers_and_resets_in_the_same_step():
    venv = make_vector("lift", 2, horizon=2)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, 19)
    venv.step(np.zeros((2, 7)))
    obs, reward, terminated, truncated, info = venv.step(np.zeros((2, 7)))
    assert truncated.all() and not terminated.any()
    assert info["final_obs"][0].shape == (19,)  # the ended episode's last observation
    assert not np.allclose(info["final_obs"][0], obs[0])  # obs is already the next episode's
    venv.close()


def test_the_scene_does_not_depend_on_numpy_global_state():
    """Building the model draws from NumPy's global generator (Lift's cube size); it is seeded."""
    observations = []
    for global_seed in (1, 2):
        np.random.seed(global_seed)
        env = make("lift")
        observations.append(env.reset(seed=0)[0])
        env.close()
    np.testing.assert_array_equal(*observations)
