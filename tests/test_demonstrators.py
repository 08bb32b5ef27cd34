import numpy as np
import pytest

from uarrl.demonstrations import collect_demonstrations
from uarrl.demonstrators import MH_OPERATORS, PROFICIENT, Operator, make_demonstrator
from uarrl.envs import make


@pytest.fixture(scope="module")
def envs():
    built = {task: make(task) for task in ("lift", "can", "square")}
    yield built
    for env in built.values():
        env.close()


def lift_episode(env, operator, seed):
    """One seeded Lift attempt: its actions and whether it succeeded."""
    data = collect_demonstrations(env, make_demonstrator("lift", operator), 1, seed=seed,
                                  successful_only=False)
    return data["actions"], bool(data["success_rate"])


def jitter(actions):
    """Typical step-to-step change of the 6 motion actions: how shaky an operator is."""
    return np.median(np.abs(np.diff(actions[:, :6], axis=0)))


@pytest.mark.parametrize("task", ["lift", "can", "square"])
def test_proficient_demonstrator_succeeds(envs, task):
    data = collect_demonstrations(envs[task], make_demonstrator(task), 3, seed=0, successful_only=False)
    assert data["success_rate"] == 1.0
    actions = data["actions"]
    assert actions.dtype == np.float32 and actions.shape[1] == 7
    assert np.abs(actions).max() <= 1.0
    assert set(np.unique(actions[:, 6])) <= {-1.0, 1.0}  # the gripper is a button
    lengths = np.bincount(data["episode"])
    assert lengths.max() < {"lift": 80, "can": 200, "square": 200}[task]


def test_single_action_shape_and_range(envs):
    env = envs["square"]
    demo = make_demonstrator("square", MH_OPERATORS[-1])
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    demo.reset(env.unwrapped, rng)
    for _ in range(30):
        action = demo(obs, rng)
        assert action.shape == (7,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)


def test_episodes_are_reproducible_for_a_seed(envs):
    noisy = MH_OPERATORS[4]
    first, _ = lift_episode(envs["lift"], noisy, seed=5)
    again, _ = lift_episode(envs["lift"], noisy, seed=5)
    other, _ = lift_episode(envs["lift"], noisy, seed=6)
    np.testing.assert_array_equal(first, again)
    assert first.shape != other.shape or not np.array_equal(first, other)


def test_mh_operators_differ_in_speed_and_noise(envs):
    assert [op.skill for op in MH_OPERATORS] == ["better"] * 2 + ["okay"] * 2 + ["worse"] * 2
    assert len({op.name for op in MH_OPERATORS}) == 6
    episodes = {op: [lift_episode(envs["lift"], op, seed) for seed in (0, 1, 2)] for op in MH_OPERATORS}
    assert all(ok for runs in episodes.values() for _, ok in runs)
    length = {op: np.mean([len(a) for a, _ in runs]) for op, runs in episodes.items()}
    shake = {op: np.mean([jitter(a) for a, _ in runs]) for op, runs in episodes.items()}

    def by_skill(values, skill):
        return np.mean([v for op, v in values.items() if op.skill == skill])

    assert by_skill(length, "better") < by_skill(length, "okay") < by_skill(length, "worse")
    assert by_skill(shake, "better") < by_skill(shake, "okay") < by_skill(shake, "worse")
    proficient, _ = lift_episode(envs["lift"], PROFICIENT, 0)
    assert jitter(proficient) < min(shake.values())
    assert len({round(v, 6) for v in shake.values()}) == 6  # no two operators act alike


def test_unknown_task_and_skill_are_rejected():
    with pytest.raises(ValueError, match="no scripted demonstrator"):
        make_demonstrator("point-gap")
    with pytest.raises(ValueError, match="unknown skill"):
        Operator("novice", "novice")
