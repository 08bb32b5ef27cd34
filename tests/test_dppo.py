"""DPPO: the chain's log-probability, its advantages, and a short fine-tuning run that resumes exactly."""

import math

import numpy as np
import pandas as pd
import pytest
import torch

from uarrl.algorithm import RunConfig
from uarrl.baselines import dppo
from uarrl.baselines.dppo import DPPO, DPPOConfig
from uarrl.envs import make
from uarrl.policies import DiffusionPolicy, Ensemble, GaussianMLPPolicy, train_bc

OBS, ACT, K = 3, 2, 5


def tiny_diffusion(obs_dim=OBS, act_dim=ACT):
    torch.manual_seed(0)
    return DiffusionPolicy(obs_dim, act_dim, hidden_sizes=(16,), denoising_steps=K)


def test_chain_log_probability_is_the_sum_of_its_gaussian_steps():
    agent = DPPO(tiny_diffusion(), DPPOConfig(ft_denoising_steps=3, min_logprob_std=0.2, device="cpu"))
    obs = torch.randn(4, OBS)
    chain = agent.sample_chain(obs)
    assert chain.shape == (4, 3 + 1, ACT)
    by_hand = torch.zeros(4)
    for j, k in enumerate((2, 1, 0)):  # the fine-tuned steps, in the order the chain takes them
        mean, _ = agent.actor.reverse_step(obs, chain[:, j], k)
        std = max(float(agent.actor.posterior_std[k]), 0.2)
        x = chain[:, j + 1]
        by_hand += (-0.5 * ((x - mean) / std) ** 2 - math.log(std) - 0.5 * math.log(2 * math.pi)).sum(-1)
    torch.testing.assert_close(agent.log_prob(obs, chain).sum(dim=1), by_hand.detach())


def test_before_fine_tuning_it_samples_as_the_base_policy():
    base = tiny_diffusion()
    agent = DPPO(base, DPPOConfig(ft_denoising_steps=2, device="cpu"))
    obs = np.random.default_rng(0).normal(size=(6, OBS)).astype(np.float32)
    torch.manual_seed(3)
    expected = base.act(obs)
    torch.manual_seed(3)
    np.testing.assert_allclose(agent.act(obs), expected, atol=1e-6)
    # exploring, even the last (deterministic) denoising step adds noise of at least min_sampling_std
    chains = agent.sample_chain(torch.as_tensor(obs).repeat(200, 1))
    assert chains[:, -1].std(dim=0).min() > 0.5 * agent.cfg.min_sampling_std


def test_an_ensemble_fine_tunes_the_member_it_executes():
    members = [tiny_diffusion(), DiffusionPolicy(OBS, ACT, hidden_sizes=(16,), denoising_steps=K)]
    ensemble = Ensemble(members)
    agent = DPPO(ensemble, DPPOConfig(ft_denoising_steps=2, device="cpu"))
    obs = np.zeros((3, OBS), np.float32)
    torch.manual_seed(4)
    expected = ensemble.act(obs)  # the ensemble acts with member 0
    torch.manual_seed(4)
    np.testing.assert_allclose(agent.act(obs), expected, atol=1e-6)


def test_gae_over_env_steps_stops_at_episode_ends():
    agent = DPPO(tiny_diffusion(), DPPOConfig(ft_denoising_steps=2, gamma=0.9, gae_lambda=0.5, device="cpu"))
    agent.value = lambda obs: obs[:, 0]  # V(s) = first coordinate: values known exactly
    obs = torch.tensor([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    next_obs = torch.tensor([[2.0, 0, 0], [3.0, 0, 0], [4.0, 0, 0]])
    rollout = {"obs": obs, "next_obs": next_obs, "reward": torch.tensor([0.0, 1.0, 0.0]),
               "terminated": torch.tensor([0.0, 1.0, 0.0]), "done": torch.tensor([0.0, 1.0, 1.0])}
    adv, returns = agent.advantages(rollout)
    d2 = 0.0 + 0.9 * 4.0 - 3.0  # a time-out bootstraps from V(s')
    d1 = 1.0 - 2.0  # a success does not
    d0 = 0.0 + 0.9 * 2.0 - 1.0
    expected = torch.tensor([d0 + 0.45 * d1, d1, d2])
    torch.testing.assert_close(adv, expected)
    torch.testing.assert_close(returns, expected + obs[:, 0])


def test_bad_base_policy_and_settings():
    with pytest.raises(ValueError, match="diffusion base policy, got GaussianMLPPolicy"):
        DPPO(GaussianMLPPolicy(OBS, ACT))
    with pytest.raises(ValueError, match="ft_denoising_steps 9 > the base policy's 5"):
        DPPO(tiny_diffusion(), DPPOConfig(ft_denoising_steps=9))
    with pytest.raises(ValueError, match="clip_coef"):
        DPPOConfig(clip_coef=0.0)


@pytest.fixture(scope="module")
def point_diffusion(demos):
    torch.manual_seed(0)
    policy = DiffusionPolicy(2, 2, hidden_sizes=(64, 64), denoising_steps=K)
    train_bc(policy, demos["obs"], demos["actions"], steps=1500, progress=False)
    return policy


CFG = DPPOConfig(ft_denoising_steps=3, n_steps=100, minibatch_size=64, update_epochs=2, critic_warmup_updates=1,
                 critic_hidden_sizes=(32,), device="cpu")


def fine_tune(policy, tmp_path=None, total=300):
    cfg = RunConfig(total_steps=total, eval_every=150, eval_episodes=3, seed=2, progress=False,
                    checkpoint_every=1, checkpoint_path=str(tmp_path / "dppo.pt") if tmp_path else None)
    return dppo.run(make("point-gap"), make("point-gap"), policy, CFG, cfg)


def test_short_fine_tuning_run_learns_and_resumes_exactly(point_diffusion, tmp_path):
    records, agent = fine_tune(point_diffusion)
    assert [r["step"] for r in records] == [0, 150, 300]
    assert records[0]["success_rate"] > 0  # a base policy that solves some episodes
    assert all(r["base_action_fraction"] == 0.0 and math.isnan(r["tau"]) for r in records)
    assert np.isfinite(records[-1]["critic_loss"]) and np.isfinite(records[-1]["actor_loss"])
    assert agent.num_updates >= 2
    moved = [not torch.equal(a, b) for a, b in zip(agent.actor.eps_net.parameters(),
                                                   point_diffusion.eps_net.parameters())]
    assert any(moved)  # PPO changed the fine-tuned denoiser
    fine_tune(point_diffusion, tmp_path, total=150)  # interrupted at 150 steps
    resumed, _ = fine_tune(point_diffusion, tmp_path, total=300)
    pd.testing.assert_frame_equal(pd.DataFrame(resumed).drop(columns="wall_s"),
                                  pd.DataFrame(records).drop(columns="wall_s"))
