import copy

import numpy as np
import pytest
import torch

from uarrl.io import atomic_torch_save
from uarrl.policies import (DiffusionPolicy, Ensemble, GMMRNNPolicy, MLPPolicy, load_policy, sequence_starts,
                            train_bc)
from uarrl.uncertainty import EnsembleVariance

OBS, ACT = 5, 3
KINDS = {  # tiny versions of each kind, so the whole file runs in seconds
    "mlp": lambda: MLPPolicy(OBS, ACT, hidden_sizes=(32, 32)),
    "gmm_rnn": lambda: GMMRNNPolicy(OBS, ACT, hidden_size=16, num_modes=3),
    "diffusion": lambda: DiffusionPolicy(OBS, ACT, hidden_sizes=(32, 32)),
    "ensemble": lambda: Ensemble([KINDS["mlp"](), KINDS["gmm_rnn"](), KINDS["diffusion"]()]),
}


@pytest.fixture(scope="module")
def data():
    """Eight demonstrations of 12-20 steps: a = tanh(W s) plus noise, observations off-centre."""
    rng = np.random.default_rng(0)
    lengths = rng.integers(12, 21, size=8)
    episode = np.repeat(np.arange(8), lengths)
    obs = rng.normal(size=(len(episode), OBS)) * 2.0 + 3.0
    actions = np.tanh((obs - 3.0) @ rng.normal(size=(OBS, ACT)) * 0.5) + 0.05 * rng.normal(size=(len(episode), ACT))
    return obs.astype(np.float32), np.clip(actions, -1, 1).astype(np.float32), episode


def build(kind, seed=0):
    torch.manual_seed(seed)
    return KINDS[kind]()


def fit(policy, data, steps=150, seed=0, **kwargs):
    obs, actions, episode = data
    return train_bc(policy, obs, actions, episode, steps=steps, batch_size=32, lr=3e-3, seed=seed,
                    progress=False, **kwargs)


@pytest.mark.parametrize("kind", KINDS)
def test_train_bc_reduces_the_loss_reproducibly(kind, data):
    policy = build(kind)
    rng_state = torch.get_rng_state()
    curve = fit(policy, data)
    assert torch.equal(torch.get_rng_state(), rng_state)  # training leaves the caller's RNG alone
    assert np.mean(curve[-20:]) < np.mean(curve[:20]) - 0.1
    again = build(kind)
    torch.rand(7)  # the caller's RNG state must not matter, only the initialisation and the seed
    assert fit(again, data) == curve
    assert fit(build(kind), data, seed=1) != curve


def test_train_bc_calls_back_every_k_steps_in_eval_mode(data):
    policy, calls = build("mlp"), []
    fit(policy, data, steps=30, callback=lambda step: calls.append((step, policy.training)), callback_every=10)
    assert calls == [(10, False), (20, False), (30, False)]


@pytest.mark.parametrize("kind", KINDS)
def test_checkpoint_round_trip_gives_identical_actions(kind, data, tmp_path):
    policy = build(kind)
    policy.set_normalizer(data[0])  # a non-trivial normaliser must travel with the weights
    policy.save(tmp_path / "pi_b.pt", task="lift", dataset_hash="abc123", config={"steps": 0})
    loaded = load_policy(tmp_path / "pi_b.pt", obs_dim=OBS, act_dim=ACT, task="lift")
    assert type(loaded) is type(policy) and loaded.metadata["dataset_hash"] == "abc123"
    obs = data[0][:4]
    for p in (policy, loaded):
        p.reset()
    for step in range(12):  # past the recurrent policy's 10-step restart
        torch.manual_seed(step)
        a = policy.act(obs)
        torch.manual_seed(step)
        np.testing.assert_array_equal(loaded.act(obs), a)


def test_mismatched_checkpoints_fail_clearly(tmp_path):
    path = tmp_path / "pi_b.pt"
    Ensemble([MLPPolicy(19, 7, (8,)), GMMRNNPolicy(19, 7, hidden_size=8)]).save(path, task="lift")
    with pytest.raises(ValueError, match="task='lift', expected 'can'"):
        load_policy(path, task="can")
    with pytest.raises(ValueError, match="obs_dim=19, expected 23"):
        load_policy(path, obs_dim=23)
    with pytest.raises(ValueError, match="act_dim=7, expected 2"):
        load_policy(path, act_dim=2)
    state = torch.load(path, weights_only=False)
    state["init_kwargs"]["members"][1]["class"] = "TransformerPolicy"
    atomic_torch_save(state, tmp_path / "unknown.pt")
    with pytest.raises(ValueError, match="unknown base policy class 'TransformerPolicy'"):
        load_policy(tmp_path / "unknown.pt")
    with pytest.raises(ValueError, match="disagree on"):
        Ensemble([MLPPolicy(19, 7, (8,)), MLPPolicy(23, 7, (8,))])


def test_gmm_is_stochastic_but_low_noise_eval_is_nearly_deterministic_given_the_mode(data):
    policy = build("gmm_rnn")
    obs = np.repeat(data[0][:1], 500, axis=0)
    mixture, _ = policy.distribution(torch.as_tensor(obs[:, None]))
    mode_means = mixture.component_distribution.mean[:, 0].detach().numpy()  # (B, modes, act)

    def distance_to_nearest_mode(actions):
        return np.abs(actions[:, None] - mode_means).max(-1).min(-1)

    policy.reset()
    stochastic = policy.act(obs)
    assert stochastic.std(0).min() > 0.05 and distance_to_nearest_mode(stochastic).max() > 0.1
    policy.low_noise_eval = True
    policy.reset()
    low_noise = policy.act(obs)
    assert distance_to_nearest_mode(low_noise).max() < 1e-3
    assert len(np.unique(low_noise.round(2), axis=0)) > 1  # the mode itself is still drawn


def test_gmm_rnn_restarts_its_state_every_seq_len_steps(data):
    policy = build("gmm_rnn")
    obs = [data[0][t : t + 3] for t in range(10)]  # 3 environments, 10 different steps
    policy.reset()
    torch.manual_seed(0)
    first = policy.act(obs[0])
    for o in obs[1:]:
        policy.act(o)
    torch.manual_seed(0)
    np.testing.assert_array_equal(policy.act(obs[0]), first)  # step 11 starts from a zero state
    torch.manual_seed(0)
    assert not np.array_equal(policy.act(obs[0]), first)  # step 12 carries the state of step 11
    with pytest.raises(ValueError, match="call reset"):
        policy.act(obs[0][:2])
    policy.reset()
    torch.manual_seed(0)
    np.testing.assert_array_equal(policy.act(obs[0]), first)


def test_diffusion_runs_twenty_reverse_steps_into_the_action_box(data):
    policy = build("diffusion")
    policy.set_normalizer(data[0])
    calls = []
    policy.eps_net.register_forward_hook(lambda *_: calls.append(1))
    obs = torch.as_tensor(data[0][:64])
    chain = policy.denoising_chain(obs)
    assert len(calls) == 20 and chain.shape == (64, 21, ACT)
    assert chain[:, 0].abs().max() > 1  # starts from N(0, I) noise, outside the box
    actions = policy.sample(obs)
    assert actions.shape == (64, ACT) and actions.abs().max() <= 1
    assert not torch.equal(actions, policy.sample(obs))  # stochastic
    mean, std = policy.reverse_step(obs, chain[:, 1], k=0)
    assert mean.shape == std.shape == (64, ACT) and torch.all(std == 0)  # the last step adds no noise
    assert torch.all(policy.reverse_step(obs, chain[:, 0], k=19)[1] > 0)


def test_ensemble_of_identical_members_has_zero_variance_and_acts_with_member_0(data):
    member = build("mlp")
    member.set_normalizer(data[0])
    ensemble = Ensemble([copy.deepcopy(member) for _ in range(3)])
    obs = data[0][:16]
    assert EnsembleVariance(ensemble.members)(obs).max() < 1e-12  # float rounding of the mean
    assert EnsembleVariance.from_actions(ensemble.act_all(obs)).max() < 1e-12
    ensemble.members[0].net[0].bias.data += 1.0
    np.testing.assert_array_equal(ensemble.act(obs), ensemble.members[0].act(obs))
    assert EnsembleVariance(ensemble.members)(obs).min() > 1e-6


def test_ensemble_variance_is_larger_off_the_data(data):
    members = [build("mlp", seed) for seed in range(4)]
    fit(Ensemble(members), data, steps=300)
    variance = EnsembleVariance(members)
    on_data = variance(data[0]).mean()
    # Five standard deviations away in random directions (far along one direction every tanh saturates).
    away = 10.0 * np.random.default_rng(1).choice([-1.0, 1.0], size=data[0].shape)
    off_data = variance((data[0] + away).astype(np.float32)).mean()
    assert off_data > 10 * on_data


def test_ensemble_members_train_with_their_own_seeds(data):
    member = build("mlp")
    ensemble = Ensemble([member, copy.deepcopy(member)])
    fit(ensemble, data, steps=20)
    first, second = (m.net[0].weight for m in ensemble.members)
    assert not torch.equal(first, second)  # same start, different minibatches


def test_rnn_windows_never_cross_episode_boundaries(data):
    obs, actions, episode = data
    obs = obs.copy()
    obs[:, 0], obs[:, 1] = episode, np.arange(len(obs))  # label each row with its demo and row
    policy, windows = build("gmm_rnn"), []
    gmm_loss = policy.loss

    def recording_loss(o, a):
        windows.append(o)
        return gmm_loss(o, a)

    policy.loss = recording_loss
    train_bc(policy, obs, actions, episode, steps=30, progress=False)
    windows = torch.cat(windows)
    assert windows.shape == (30 * 100, 10, OBS)  # robomimic's 100 windows of 10 steps
    assert torch.all(windows[:, :, 0] == windows[:, :1, 0])  # one demo per window
    assert torch.all(windows[:, 1:, 1] - windows[:, :-1, 1] == 1)  # consecutive rows


def test_sequence_starts_and_their_errors():
    episode = np.array([0, 0, 0, 1, 1, 1, 1, 2, 2, 2])
    np.testing.assert_array_equal(sequence_starts(episode, 3), [0, 3, 4, 7])
    with pytest.raises(ValueError, match="episode 0 has 3 steps, fewer than seq_len=4"):
        sequence_starts(episode, 4)
    with pytest.raises(ValueError, match="consecutive"):
        sequence_starts(np.array([0, 0, 1, 1, 0, 0]), 2)
    with pytest.raises(ValueError, match="recurrent; pass episode"):
        train_bc(build("gmm_rnn"), np.zeros((20, OBS)), np.zeros((20, ACT)), progress=False)


def params_of(policy):
    return [p.detach().clone() for p in policy.parameters()]


def test_weight_average_follows_its_decay(data):
    plain = build("diffusion")
    fit(plain, data, steps=6, ema_decay=0)
    last = build("diffusion")
    fit(last, data, steps=6, ema_decay=1e-12)  # average of weight 1 on the newest weights: the last iterate
    first = build("diffusion")
    fit(first, data, steps=1, ema_decay=0)
    frozen = build("diffusion")
    fit(frozen, data, steps=6, ema_decay=1.0)  # decay 1 keeps the first average: the weights after step 1
    averaged = build("diffusion")
    fit(averaged, data, steps=6)  # the class default, 0.999
    for a, b in zip(params_of(plain), params_of(last)):
        torch.testing.assert_close(a, b)
    for a, b in zip(params_of(first), params_of(frozen)):
        torch.testing.assert_close(a, b)
    assert any(not torch.allclose(a, b) for a, b in zip(params_of(plain), params_of(averaged)))
    torch.testing.assert_close(averaged.obs_mean, plain.obs_mean)  # the normaliser is not averaged
    assert DiffusionPolicy.bc_ema_decay == 0.999 and GMMRNNPolicy.bc_ema_decay is None


def test_callbacks_see_the_averaged_weights_and_training_continues_from_its_own(data):
    """What a callback does (evaluating rollouts in this process reseeds torch) leaves training as it was."""
    seen = []
    watched = build("diffusion")
    fit(watched, data, steps=3, ema_decay=1.0, callback=lambda step: seen.append(params_of(watched)),
        callback_every=3)
    first = build("diffusion")
    fit(first, data, steps=1, ema_decay=0)
    for a, b in zip(seen[0], params_of(first)):  # decay 1: the average is the weights after step 1
        torch.testing.assert_close(a, b)

    def reseeding(step):  # as in-process rollouts do: torch.manual_seed per episode, then sampling
        torch.manual_seed(step)
        torch.randn(7)

    with_callback = build("diffusion")
    fit(with_callback, data, steps=6, ema_decay=0.5, callback=reseeding, callback_every=2)
    without = build("diffusion")
    fit(without, data, steps=6, ema_decay=0.5)
    # training resumed from its own weights and its own random draws (the diffusion noise)
    for a, b in zip(params_of(with_callback), params_of(without)):
        torch.testing.assert_close(a, b)
    with pytest.raises(ValueError, match="ema_decay"):
        fit(build("diffusion"), data, steps=1, ema_decay=1.5)


def test_learning_rate_follows_a_cosine_down_to_lr_min(data, monkeypatch):
    seen = []
    step = torch.optim.Adam.step

    def spy(self, *args, **kwargs):
        seen.append(self.param_groups[0]["lr"])
        return step(self, *args, **kwargs)

    monkeypatch.setattr(torch.optim.Adam, "step", spy)
    fit(build("mlp"), data, steps=20, lr_min=3e-4)
    t = np.arange(20)
    np.testing.assert_allclose(seen, 3e-4 + (3e-3 - 3e-4) * (1 + np.cos(np.pi * t / 20)) / 2, rtol=1e-6)
    seen.clear()
    fit(build("mlp"), data, steps=20)  # no lr_min: constant
    assert seen == [3e-3] * 20
