"""Each baseline's defining behaviour, by construction, and a short learning run of each."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch

import uarrl.baselines.ibrl as ibrl_module
from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig, learn
from uarrl.baselines import ibrl_rpl, policy_decorator, rpl
from uarrl.baselines.ibrl import IBRL, IBRLConfig
from uarrl.envs import make
from uarrl.methods import METHODS

OBS, ACT = 3, 2
TINY_IBRL = dict(hidden_sizes=(16, 16), device="cpu")


def test_policy_decorator_residual_stays_within_alpha():
    alpha = 0.05
    agent = policy_decorator.make_agent(OBS, ACT, SACConfig(hidden_sizes=(16,), residual_scale=alpha, device="cpu"))
    with torch.no_grad():  # a residual mean pinned far outside the bound: tanh saturates at 1
        agent.actor.mean.bias.fill_(5.0)
    obs = np.random.default_rng(0).normal(size=(200, OBS))
    a_b = np.random.default_rng(1).uniform(-0.5, 0.5, size=(200, ACT)).astype(np.float32)
    a_c, _ = agent.act(obs, a_b)
    assert np.abs(a_c - a_b).max() <= alpha + 1e-6
    assert np.abs(a_c - a_b).max() > 0.9 * alpha  # and it does use the bound
    with pytest.raises(ValueError, match=r"residual bound alpha \(residual_scale\) must be in \(0, 1\], got 2"):
        policy_decorator.make_agent(OBS, ACT, SACConfig(residual_scale=2.0))
    with pytest.raises(ValueError, match="critic_input must be 'combined'"):  # refused, not silently replaced
        policy_decorator.make_agent(OBS, ACT, SACConfig(critic_input="residual"))


def test_policy_decorator_masks_the_residual_with_probability_one_minus_step_over_H():
    switch = policy_decorator.ProgressiveExploration(H=1000)
    switch.reset(seed=0)
    for step, p in ((0, 0.0), (250, 0.25), (700, 0.7), (1000, 1.0), (5000, 1.0)):
        share = np.mean([switch(np.zeros(OBS), step) for _ in range(20_000)])
        assert share == pytest.approx(p, abs=0.015)
    assert switch.describe(250) == {"tau": pytest.approx(math.nan, nan_ok=True), "residual_probability": 0.25}
    a, b = policy_decorator.ProgressiveExploration(H=10), policy_decorator.ProgressiveExploration(H=10)
    a.reset(7), b.reset(7)
    assert [a(None, 5) for _ in range(50)] == [b(None, 5) for _ in range(50)]  # seeded per episode


class LinearQ:
    """Replaces the critics' value with Q(s, a) = sum(a): a proposal's value is known exactly."""

    def __call__(self, critics, obs, action):
        return action.sum(-1)


@pytest.mark.parametrize("residual", [False, True])
def test_ibrl_picks_the_higher_q_proposal_more_often_as_beta_grows(residual, monkeypatch):
    n = 4000
    obs = torch.zeros(n, OBS)
    high, low = torch.full((n, ACT), 0.25), torch.full((n, ACT), -0.25)  # Q = 0.5 and -0.5
    shares = []
    for beta in (0.1, 1.0, 3.0, 10.0, math.inf):
        agent = IBRL(OBS, ACT, IBRLConfig(beta=beta, residual=residual, **TINY_IBRL))
        monkeypatch.setattr(agent, "value", LinearQ())
        torch.manual_seed(0)
        _, index, q = agent.select(agent.critics, obs, torch.stack([low, high]), greedy=False)
        shares.append((index == 1).float().mean().item())
        expected = 1.0 if math.isinf(beta) else 1 / (1 + math.exp(-beta))  # softmax over Q difference 1
        assert shares[-1] == pytest.approx(expected, abs=0.03)
    assert shares == sorted(shares) and shares[-1] == 1.0
    assert torch.equal(q, torch.full((n,), 0.5))  # the value of the chosen proposal


def test_ibrl_bootstrap_target_chooses_between_next_base_action_and_actor(monkeypatch):
    agent = IBRL(OBS, ACT, IBRLConfig(beta=math.inf, target_noise_std=0.0, gamma=0.5, **TINY_IBRL))
    monkeypatch.setattr(agent, "value", LinearQ())
    b = 6
    batch = {"obs": torch.zeros(b, OBS), "a_c": torch.zeros(b, ACT), "a_b": torch.zeros(b, ACT),
             "reward": torch.ones(b), "next_obs": torch.randn(b, OBS), "terminated": torch.zeros(b),
             "next_a_b": torch.linspace(-1, 1, b)[:, None].repeat(1, ACT)}
    a_rl = agent.target_actor(batch["next_obs"]).detach()
    y = 1.0 + 0.5 * torch.maximum(batch["next_a_b"].sum(-1), a_rl.sum(-1))  # r + gamma max_i Q(s', a'_i)
    # online critics that say Q(s, a_c) = 0: the loss is then sum over the 5 critics of mean(y^2)
    monkeypatch.setattr(ibrl_module, "q_values", lambda critics, obs, action: torch.zeros(len(critics), len(obs)))
    torch.testing.assert_close(agent.critic_loss(batch), 5 * (y ** 2).mean())


def test_ibrl_rpl_proposals_are_a_b_and_a_b_plus_a_r(monkeypatch):
    agent = ibrl_rpl.make_agent(OBS, ACT, IBRLConfig(**TINY_IBRL))
    with torch.no_grad():
        agent.actor.out.bias.fill_(0.3)  # a_r = tanh(0.3) everywhere
    seen = []
    original = agent.select

    def spy(critics, obs, proposals, greedy):
        seen.append(proposals.clone())
        return original(critics, obs, proposals, greedy)

    monkeypatch.setattr(agent, "select", spy)
    obs = np.zeros((4, OBS), np.float32)
    a_b = np.array([[0.1, -0.2], [0.9, 0.9], [-1.0, 0.0], [0.5, -0.5]], np.float32)
    agent.act(obs, a_b, deterministic=True)
    base, residual = seen[0].numpy()
    np.testing.assert_array_equal(base, a_b)
    np.testing.assert_allclose(residual, np.clip(a_b + np.tanh(0.3), -1, 1), atol=1e-6)
    fresh = ibrl_rpl.make_agent(OBS, ACT, IBRLConfig(**TINY_IBRL))  # a_r starts at 0: both proposals agree
    assert np.allclose(fresh.rl_proposal(fresh.actor, torch.as_tensor(obs), torch.as_tensor(a_b)).detach(), a_b)
    assert not IBRL(OBS, ACT, IBRLConfig(**TINY_IBRL)).cfg.residual  # IBRL's actor is from scratch


def test_ibrl_state_round_trip_and_bad_config():
    agent = IBRL(OBS, ACT, IBRLConfig(**TINY_IBRL))
    other = IBRL(OBS, ACT, IBRLConfig(**TINY_IBRL))
    other.load_state_dict(agent.state_dict())
    obs = torch.randn(5, OBS)
    torch.testing.assert_close(agent.target_actor(obs), other.target_actor(obs))
    with pytest.raises(ValueError, match="critic_subset"):
        IBRLConfig(num_critics=2, critic_subset=3)
    with pytest.raises(ValueError, match="beta"):
        IBRLConfig(beta=0.0)


SMOKE = {"hidden_sizes": (32, 32), "batch_size": 32, "learning_starts": 100, "device": "cpu"}
SMOKE_METHODS = {"rpl": {}, "policy-decorator": {"residual_scale": 0.2}, "ibrl": {}, "ibrl-rpl": {}}


def parts(name):
    """A method's learner and switch as the registry builds them (Policy Decorator's H: 200 steps)."""
    method = METHODS[name]
    config = method.config(**SMOKE, **SMOKE_METHODS[name])
    return (lambda o, a: method.agent(o, a, config)), (lambda: method.switch(SimpleNamespace(H=200), None))


@pytest.mark.parametrize("method", sorted(SMOKE_METHODS))
def test_short_learning_run(method, base_policy):
    make_agent, make_switch = parts(method)
    cfg = RunConfig(total_steps=400, eval_every=200, eval_episodes=3, seed=1, progress=False,
                    eval_learner_only=method == "policy-decorator")
    records, agent = learn(make("point-gap"), make("point-gap"), base_policy, make_agent, make_switch(), cfg)
    assert [r["step"] for r in records] == [0, 200, 400]
    assert all(np.isfinite(r["critic_loss"]) and np.isfinite(r["actor_loss"]) for r in records[1:])
    assert all(0.0 <= r["base_action_fraction"] <= 1.0 for r in records)
    again, _ = learn(make("point-gap"), make("point-gap"), base_policy, make_agent, make_switch(), cfg)
    assert [r["success_rate"] for r in again] == [r["success_rate"] for r in records]  # seeded
    if method == "policy-decorator":
        # the residual is applied on about step / H of the training steps up to H = 200
        assert records[1]["train_base_action_fraction"] == pytest.approx(0.5, abs=0.12)
        assert records[2]["train_base_action_fraction"] == 0.0
        assert all("learner_success_rate" in r for r in records)
    if method == "rpl":
        assert all(r["base_action_fraction"] == 0.0 for r in records)
