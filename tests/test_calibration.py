import numpy as np
import pytest

from uarrl.experiments.calibration import along_episodes, make_metric, separation, threshold_from_rollouts
from uarrl.policies import DiffusionPolicy, Ensemble, GMMRNNPolicy
from uarrl.uncertainty import DistanceToData


def test_distance_along_episodes_is_eq3_at_each_state(rng):
    train = rng.normal(size=(200, 3)).astype(np.float32)
    episodes = [rng.normal(size=(n, 3)).astype(np.float32) for n in (5, 9)]
    u = along_episodes(make_metric("distance", None, train, device="cpu"), episodes)
    reference = DistanceToData(train, device="cpu")
    for values, obs in zip(u, episodes):
        np.testing.assert_allclose(values, reference(obs), rtol=1e-6)
    authors = along_episodes(make_metric("distance-authors", None, train, device="cpu"), episodes[:1])[0]
    brute = ((episodes[0][:, None] - train[None]) ** 2).sum(-1).min(1) / len(train)
    np.testing.assert_allclose(authors, brute, rtol=1e-5)


def test_separation_reads_high_uncertainty_as_failure():
    u = [np.array([5.0, 6.0]), np.array([0.1, 0.2, 0.3]), np.array([4.0])]
    assert separation(u, [False, True, False]) == {"auroc_states": 1.0, "auroc_episodes": 1.0}
    assert separation(u, [True, False, True]) == {"auroc_states": 0.0, "auroc_episodes": 0.0}
    assert np.isnan(separation(u, [True, True, True])["auroc_states"])


def test_threshold_is_a_quantile_of_successful_states():
    u = [np.arange(10.0), np.full(4, 100.0)]
    assert threshold_from_rollouts(u, [True, False], 0.5) == pytest.approx(4.5)
    assert threshold_from_rollouts(u, [False, False], 1.0) == 100.0  # no success: all states
    with pytest.raises(ValueError, match="quantile"):
        threshold_from_rollouts(u, [True, False], 1.5)


def test_ensemble_metrics_need_an_ensemble_and_memoryless_members(rng):
    obs = rng.normal(size=(6, 4)).astype(np.float32)
    with pytest.raises(ValueError, match="needs an ensemble"):
        make_metric("ensemble", DiffusionPolicy(4, 2, hidden_sizes=(8,)), obs)
    with pytest.raises(ValueError, match="unknown uncertainty metric"):
        make_metric("entropy", None, obs)
    diffusion = Ensemble([DiffusionPolicy(4, 2, hidden_sizes=(8,)) for _ in range(3)])
    u = along_episodes(make_metric("ensemble", diffusion, obs), [obs], seed=0)[0]
    assert u.shape == (6,) and (u > 0).all()
    np.testing.assert_array_equal(u, along_episodes(make_metric("ensemble", diffusion, obs), [obs], seed=0)[0])
    recurrent = Ensemble([GMMRNNPolicy(4, 2, hidden_size=8, num_layers=1) for _ in range(2)])
    with pytest.raises(ValueError, match="recurrent"):
        along_episodes(make_metric("ensemble", recurrent, obs), [obs])
