import itertools

import numpy as np
import pytest
import torch

from uarrl.episodes import episode_seed, evaluate, play_episode
from uarrl.envs import make
from uarrl.episodes import load_rollouts, rollouts, save_rollouts
from uarrl.evaluation import auroc, mean_interval, success_interval


def test_wilson_interval_hand_value_and_edges():
    low, high = success_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    assert success_interval(0, 50)[0] == 0.0 and success_interval(0, 50)[1] > 0.0
    assert success_interval(50, 50)[1] == 1.0 and success_interval(50, 50)[0] < 1.0
    for episodes in range(1, 61):  # the rate always lies inside, also where rounding once put 0/10 outside
        assert success_interval(0, episodes)[0] == 0.0 and success_interval(episodes, episodes)[1] == 1.0
        for wins in range(episodes + 1):
            low, high = success_interval(wins, episodes)
            assert low <= wins / episodes <= high
    wide, narrow = success_interval(20, 50), success_interval(200, 500)
    assert narrow[1] - narrow[0] < wide[1] - wide[0]
    with pytest.raises(ValueError, match="successes"):
        success_interval(6, 5)


def test_mean_interval_brackets_the_mean_and_narrows_with_more_episodes():
    scores = np.array([0.0, 0.25, 0.5, 0.75, 1.0] * 4)
    low, high = mean_interval(scores)
    assert low < scores.mean() < high and 0.0 <= low and high <= 1.0
    assert mean_interval(scores) == (low, high)  # seeded
    wide_low, wide_high = mean_interval(scores[:5])
    assert high - low < wide_high - wide_low
    assert mean_interval([0.5] * 10) == (0.5, 0.5)
    with pytest.raises(ValueError, match="finite values"):
        mean_interval([0.5, np.nan])
    with pytest.raises(ValueError, match="finite values"):
        mean_interval([])


def test_auroc_matches_pairwise_counting_with_ties(rng):
    pos, neg = rng.integers(0, 5, 40).astype(float), rng.integers(1, 6, 30).astype(float)
    pairs = [(p > n) + 0.5 * (p == n) for p, n in itertools.product(pos, neg)]
    assert auroc(pos, neg) == pytest.approx(np.mean(pairs))
    assert auroc([2.0, 3.0], [0.0, 1.0]) == 1.0
    assert auroc([0.0, 1.0], [2.0, 3.0]) == 0.0
    assert auroc([1.0, 1.0], [1.0]) == 0.5
    assert np.isnan(auroc([], [1.0]))


def test_play_episode_records_the_visited_states(base_policy):
    env = make("point-gap")
    result = play_episode(env, base_policy, seed=3, record_obs=True)
    assert result["obs"].shape == (result["steps"], 2)
    assert result["base_steps"] == result["steps"]
    obs0, _ = env.reset(seed=3)
    np.testing.assert_allclose(result["obs"][0], obs0)


def test_rollouts_do_not_depend_on_the_number_of_workers(base_policy):
    one = rollouts("point-gap", base_policy, episodes=6, seed=1, workers=1, record_obs=True, progress=False)
    two = rollouts("point-gap", base_policy, episodes=6, seed=1, workers=2, record_obs=True, progress=False)
    assert [r["episode"] for r in two] == list(range(6))
    for a, b in zip(one, two):
        assert (a["success"], a["steps"]) == (b["success"], b["steps"])
        np.testing.assert_array_equal(a["obs"], b["obs"])
    other = rollouts("point-gap", base_policy, episodes=6, seed=2, workers=1, record_obs=True, progress=False)
    assert any(len(a["obs"]) != len(b["obs"]) or not np.array_equal(a["obs"], b["obs"]) for a, b in zip(one, other))


def test_rollouts_in_this_process_leave_the_callers_torch_generator_alone(base_policy):
    torch.manual_seed(5)
    expected = torch.rand(3)
    torch.manual_seed(5)
    rollouts("point-gap", base_policy, episodes=2, seed=0, workers=1, progress=False)
    assert torch.equal(torch.rand(3), expected)


def test_rollouts_agree_with_serial_evaluate_on_resets(base_policy):
    records = rollouts("point-gap", base_policy, episodes=3, seed=0, workers=1, record_obs=True, progress=False)
    env = make("point-gap")
    for r in records:
        obs0, _ = env.reset(seed=episode_seed(0, 1, r["episode"]))
        np.testing.assert_allclose(r["obs"][0], obs0)
    assert 0.0 <= evaluate(env, base_policy, episodes=3, seed=0)["success_rate"] <= 1.0


def test_rollouts_horizon_cuts_the_episodes_short(base_policy):
    full = rollouts("point-gap", base_policy, episodes=4, seed=0, workers=1, record_obs=True, progress=False)
    short = rollouts("point-gap", base_policy, episodes=4, seed=0, workers=2, record_obs=True, progress=False,
                     horizon=5)
    assert max(r["steps"] for r in full) > 5 and all(r["steps"] <= 5 for r in short)
    for a, b in zip(full, short):  # the same episodes, only shorter
        np.testing.assert_array_equal(a["obs"][:len(b["obs"])], b["obs"])


def test_rollouts_reject_bad_counts(base_policy):
    with pytest.raises(ValueError, match="episodes >= 1"):
        rollouts("point-gap", base_policy, episodes=0, progress=False)


def test_saved_rollouts_load_back(base_policy, tmp_path):
    records = rollouts("point-gap", base_policy, episodes=4, seed=0, workers=1, record_obs=True, progress=False)
    save_rollouts(tmp_path / "r.npz", records)
    loaded = load_rollouts(tmp_path / "r.npz")
    assert [(r["episode"], r["success"], r["steps"]) for r in loaded] == \
        [(r["episode"], r["success"], r["steps"]) for r in records]
    for a, b in zip(loaded, records):
        np.testing.assert_array_equal(a["obs"], b["obs"])
    assert [p.name for p in tmp_path.iterdir()] == ["r.npz"]  # no temporary left behind
