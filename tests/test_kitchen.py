import numpy as np
import pytest

from uarrl.demonstrators import KitchenDemonstrator
from uarrl.envs import HORIZONS, make
from uarrl.envs.kitchen import (ELEMENT_GOALS, ELEMENT_INDICES, OBS_DIM, TASK_ELEMENTS, completed, flat_obs,
                                goal_vector, normalized_score)

COMPLETE = TASK_ELEMENTS["complete"]


@pytest.fixture(scope="module")
def envs():
    built = {task: make(task) for task in ("kitchen-complete", "kitchen-mixed")}
    yield built
    for env in built.values():
        env.close()


def test_element_table_matches_the_simulator():
    from gymnasium_robotics.envs.franka_kitchen.kitchen_env import OBS_ELEMENT_GOALS, OBS_ELEMENT_INDICES

    assert set(ELEMENT_INDICES) == set(OBS_ELEMENT_INDICES)
    for element in ELEMENT_INDICES:
        np.testing.assert_array_equal(ELEMENT_INDICES[element], OBS_ELEMENT_INDICES[element])
        np.testing.assert_allclose(ELEMENT_GOALS[element], OBS_ELEMENT_GOALS[element])


def test_goal_vector_is_d4rls_layout():
    goal = goal_vector(COMPLETE)
    assert goal.shape == (30,)
    np.testing.assert_allclose(goal[[17, 18]], [-0.69, -0.05])  # light switch
    assert goal[19] == 0.37 and goal[22] == -0.75  # slide cabinet, microwave
    np.testing.assert_allclose(goal[23:30], [-0.23, 0.75, 1.62, 0.99, 0.0, 0.0, -0.06])  # kettle
    others = np.setdiff1d(np.arange(30), [17, 18, 19, 22, *range(23, 30)])
    assert not goal[others].any()
    mixed = goal_vector(TASK_ELEMENTS["mixed"])
    np.testing.assert_allclose(mixed[[11, 12]], [-0.88, -0.01])  # bottom burner instead of the slide
    assert mixed[19] == 0.0


def test_flat_obs_takes_robot_and_object_positions():
    raw = np.arange(59.0)  # robot qpos 0-8, qvel 9-17, object qpos 18-38, qvel 39-58
    goal = goal_vector(COMPLETE)
    flat = flat_obs(raw, goal)
    assert flat.shape == (OBS_DIM,) and flat.dtype == np.float32
    np.testing.assert_array_equal(flat[:9], np.arange(9))
    np.testing.assert_array_equal(flat[9:30], np.arange(18, 39))
    np.testing.assert_allclose(flat[30:], goal)
    batch = flat_obs(np.stack([raw, raw + 1]), goal)
    assert batch.shape == (2, OBS_DIM)
    np.testing.assert_array_equal(batch[1, :9], np.arange(1, 10))


@pytest.mark.parametrize("task", ["kitchen-complete", "kitchen-mixed"])
def test_observation_follows_the_simulator(envs, task):
    env = envs[task]
    obs, info = env.reset(seed=3)
    assert env.observation_space.shape == (60,) and env.action_space.shape == (9,)
    assert obs.shape == (60,) and obs.dtype == np.float32
    qpos = env.unwrapped.data.qpos
    np.testing.assert_allclose(obs[:30], qpos, atol=2e-3)  # FrankaKitchen-v1's observation noise
    assert np.abs(obs[:9] - qpos[:9]).max() > 0  # ... which is there
    np.testing.assert_allclose(obs[30:], goal_vector(TASK_ELEMENTS[task.split("-")[1]]), atol=1e-6)
    assert info["score"] == 0.0 and info["tasks_completed"] == () and not info["success"]
    assert info["state"].shape == (59,)
    obs, *_ = env.step(np.zeros(9))
    np.testing.assert_allclose(obs[:30], env.unwrapped.data.qpos, atol=2e-3)


def set_done(env, element):
    """Put ``element`` at its goal in the simulator."""
    env.unwrapped.data.qpos[list(ELEMENT_INDICES[element])] = ELEMENT_GOALS[element]


def test_sub_task_reward_score_and_success(envs):
    env = envs["kitchen-complete"]
    env.reset(seed=0)
    set_done(env, "microwave")
    obs, reward, terminated, truncated, info = env.step(np.zeros(9))
    assert reward == 1.0 and info["tasks_completed"] == ("microwave",)
    assert info["score"] == 0.25 and not info["success"] and not terminated and not truncated
    assert completed(obs, COMPLETE).tolist() == [True, False, False, False]
    obs, reward, terminated, _, info = env.step(np.zeros(9))
    assert reward == 0.0 and info["score"] == 0.25  # a sub-task pays once
    for element in ("kettle", "light switch", "slide cabinet"):
        set_done(env, element)
    obs, reward, terminated, truncated, info = env.step(np.zeros(9))
    assert reward == 3.0 and info["score"] == 1.0 and info["success"] and terminated and not truncated
    assert set(info["tasks_completed"]) == set(COMPLETE)
    env.reset(seed=0)
    set_done(env, "bottom burner")  # not one of kitchen-complete's targets
    _, reward, _, _, info = env.step(np.zeros(9))
    assert reward == 0.0 and info["score"] == 0.0


def test_mixed_rewards_its_own_targets(envs):
    env = envs["kitchen-mixed"]
    env.reset(seed=0)
    set_done(env, "slide cabinet")
    _, reward, _, _, _ = env.step(np.zeros(9))
    assert reward == 0.0
    set_done(env, "bottom burner")
    _, reward, _, _, info = env.step(np.zeros(9))
    assert reward == 1.0 and info["tasks_completed"] == ("bottom burner",)


def test_normalized_score_is_the_share_of_the_four_targets():
    np.testing.assert_allclose(normalized_score("kitchen-mixed", [0, 1, 3, 4]), [0.0, 0.25, 0.75, 1.0])
    with pytest.raises(ValueError, match="unknown kitchen task 'kitchen'"):
        normalized_score("kitchen", [1])


def test_horizon_and_bad_input():
    assert HORIZONS["kitchen-partial"] == 280
    env = make("kitchen-partial", horizon=3)
    env.reset(seed=0)
    truncated = [env.step(np.zeros(9))[3] for _ in range(3)]
    assert truncated == [False, False, True]
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(7))
    env.close()
    with pytest.raises(ValueError, match="unknown task"):
        make("kitchen-hinge")


def run(env, demonstrator, seed, until=None, steps=280):
    """One seeded episode; stops once ``until`` (an element) is complete. Returns actions, info."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    demonstrator.reset(env.unwrapped, rng)
    actions = []
    for _ in range(steps):
        actions.append(demonstrator(obs, rng))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        data = env.unwrapped.data
        if terminated or truncated or (until is not None and completed(data.qpos, [until])[0]):
            break
    return np.array(actions), info


@pytest.mark.parametrize("element", ["microwave", "kettle", "light switch", "slide cabinet", "bottom burner"])
def test_scripted_routine_solves_its_sub_task(envs, element):
    env = envs["kitchen-mixed" if element == "bottom burner" else "kitchen-complete"]
    for seed in (0, 1):
        actions, _ = run(env, KitchenDemonstrator([element]), seed, until=element, steps=150)
        assert completed(env.unwrapped.data.qpos, [element])[0], f"{element} not done for seed {seed}"
        assert actions.shape[1] == 9 and actions.dtype == np.float32 and np.abs(actions).max() <= 1.0


def test_scripted_complete_sequence_and_reproducibility(envs):
    env = envs["kitchen-complete"]
    actions, info = run(env, KitchenDemonstrator(COMPLETE), seed=0)
    assert info["success"] and info["tasks_completed"] == COMPLETE and len(actions) < 280
    again, _ = run(env, KitchenDemonstrator(COMPLETE), seed=0, steps=40)
    np.testing.assert_array_equal(again, actions[:40])
    other, _ = run(env, KitchenDemonstrator(COMPLETE), seed=1, steps=40)
    assert not np.array_equal(other, actions[:40])


def test_demonstrator_rejects_unknown_sub_tasks():
    with pytest.raises(ValueError, match="no routine"):
        KitchenDemonstrator(["microwave", "hinge cabinet"])
