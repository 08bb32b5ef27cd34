import numpy as np
import pytest
import torch

from uarrl.episodes import evaluate
from uarrl.demonstrations import collect_demonstrations
from uarrl.envs import PointGapDemonstrator, PointGapEnv, make
from uarrl.envs.point_gap import GOAL, crosses_wall
from uarrl.policies import GaussianMLPPolicy, load_policy


def test_reset_is_seeded_and_in_the_start_region():
    env = make("point-gap")
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    starts = np.array([env.reset(seed=s)[0] for s in range(200)])
    assert np.all((starts[:, 0] >= -0.9) & (starts[:, 0] <= -0.7))
    assert np.abs(starts[:, 1]).max() > 0.8  # edge starts exist


def test_reaching_the_goal_succeeds_and_terminates():
    env = PointGapEnv()
    env.reset(seed=0)
    env.pos = GOAL + np.array([-0.15, 0.0], np.float32)
    obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
    assert reward == 1.0 and terminated and not truncated and info["success"]


def test_wall_crash_terminates_without_reward_but_the_gap_is_open():
    env = PointGapEnv()
    env.reset(seed=0)
    env.pos = np.array([-0.05, 0.5], np.float32)
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0]))
    assert terminated and reward == 0.0 and info["crash"]
    env.pos = np.array([-0.05, 0.0], np.float32)
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0]))
    assert not terminated and not info["crash"]
    assert crosses_wall(np.array([-0.1, 0.2]), np.array([0.1, 0.1]))  # clips the gap's edge
    assert not crosses_wall(np.array([-0.1, 0.05]), np.array([0.1, -0.05]))


def test_wind_pushes_outward_only_at_the_edges():
    env = PointGapEnv(wind=0.05, wind_zone=0.4)
    env.reset(seed=0)
    env.pos = np.array([-0.8, 0.6], np.float32)
    obs, *_ = env.step(np.zeros(2))
    assert obs[1] == pytest.approx(0.65)
    env.pos = np.array([-0.8, 0.2], np.float32)
    obs, *_ = env.step(np.zeros(2))
    assert obs[1] == pytest.approx(0.2)


def test_horizon_truncates():
    env = make("point-gap", horizon=4)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[2:4] for _ in range(4)]
    assert flags == [(False, False)] * 3 + [(False, True)]


def test_bad_action_and_unknown_task():
    env = make("point-gap")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite action of shape"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="unknown task 'kitchen-hard'"):
        make("kitchen-hard")


def test_scripted_demonstrator_is_reliable_everywhere():
    demos = collect_demonstrations(make("point-gap"), PointGapDemonstrator(), 50, seed=0,
                                   successful_only=False)
    assert demos["success_rate"] >= 0.95


def test_base_policy_fails_where_demonstrations_are_rare(base_policy, demos):
    """Cloned from middle starts, the base succeeds there and mostly fails at the windy edges."""
    middle = evaluate(make("point-gap", start_y_range=0.3), base_policy, episodes=30, seed=0)
    full = evaluate(make("point-gap"), base_policy, episodes=60, seed=0)
    assert middle["success_rate"] >= 0.9
    assert full["success_rate"] <= middle["success_rate"] - 0.2
    assert np.abs(demos["obs"][:, 1]).mean() < 0.25  # the demonstrations stay near the middle


def test_base_policy_is_stochastic_and_round_trips(base_policy, tmp_path):
    obs = np.zeros((64, 2), np.float32)
    torch.manual_seed(0)
    a = base_policy.act(obs)
    assert a.std(axis=0).min() > 0.01 and np.all(np.abs(a) <= 1)
    base_policy.save(tmp_path / "pi_b.pt", task="point-gap")
    loaded = load_policy(tmp_path / "pi_b.pt", obs_dim=2, act_dim=2, task="point-gap")
    torch.manual_seed(0)
    np.testing.assert_array_equal(loaded.act(obs), a)
    with pytest.raises(ValueError, match="task='point-gap', expected 'lift'"):
        load_policy(tmp_path / "pi_b.pt", task="lift")
    with pytest.raises(ValueError, match="obs_dim=2, expected 19"):
        load_policy(tmp_path / "pi_b.pt", obs_dim=19)
    (tmp_path / "bad.pt").write_bytes(b"\x00" * 10)
    with pytest.raises(ValueError, match="corrupt"):
        load_policy(tmp_path / "bad.pt")
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path / "missing.pt")


def test_policy_rejects_bad_observations(base_policy):
    with pytest.raises(ValueError, match="GaussianMLPPolicy"):
        base_policy.act(np.zeros((1, 5)))
    assert isinstance(base_policy, GaussianMLPPolicy)
