import math

import numpy as np
import pytest
import torch

import uarrl.agent

from uarrl.agent import ResidualSAC, SACConfig

OBS, ACT, B = 3, 2, 16


def make_agent(critic_input="combined", **kw):
    torch.manual_seed(0)
    return ResidualSAC(OBS, ACT, SACConfig(hidden_sizes=(32, 32), critic_input=critic_input, device="cpu", **kw))


def make_batch(terminated=0.0):
    g = torch.Generator().manual_seed(1)
    a_b = torch.rand(B, ACT, generator=g) * 2 - 1
    a_r = torch.rand(B, ACT, generator=g) - 0.5
    return {
        "obs": torch.randn(B, OBS, generator=g),
        "a_b": a_b,
        "a_c": (a_b + a_r).clamp(-1, 1),
        "reward": torch.rand(B, generator=g),
        "next_obs": torch.randn(B, OBS, generator=g),
        "next_a_b": torch.rand(B, ACT, generator=g) * 2 - 1,
        "terminated": torch.full((B,), terminated),
    }


class FixedActor(torch.nn.Module):
    """Stands in for pi_r so the actions each loss sees are known exactly."""

    def __init__(self):
        super().__init__()
        self.a_r = torch.full((B, ACT), 0.7)  # large enough that a_b + a_r gets clipped
        self.log_prob = torch.full((B,), -1.3)

    def forward(self, obs, deterministic=False):
        return self.a_r, self.log_prob


def spy_on_critics(agent, monkeypatch):
    seen = []
    original = uarrl.agent.q_values

    def q_values(critics, obs, action):
        seen.append(("target" if critics is agent.target_critics else "online", action.detach().clone()))
        return original(critics, obs, action)

    monkeypatch.setattr(uarrl.agent, "q_values", q_values)
    return seen


@pytest.mark.parametrize("critic_input", ["combined", "residual"])
def test_eqs_9_to_11_see_the_right_action(critic_input, monkeypatch):
    agent = make_agent(critic_input)
    agent.actor = FixedActor()
    batch = make_batch()
    seen = spy_on_critics(agent, monkeypatch)
    agent.critic_loss(batch)
    agent.actor_loss(batch)
    (t_kind, t_act), (q_kind, q_act), (pi_kind, pi_act) = seen
    assert (t_kind, q_kind, pi_kind) == ("target", "online", "online")
    a_r = agent.actor.a_r
    if critic_input == "combined":
        torch.testing.assert_close(t_act, (a_r + batch["next_a_b"]).clamp(-1, 1))  # Eq. 9
        torch.testing.assert_close(q_act, batch["a_c"])  # Eq. 10
        torch.testing.assert_close(pi_act, (a_r + batch["a_b"]).clamp(-1, 1))  # Eq. 11
        assert (t_act.abs() == 1).any()  # the clip was exercised
    else:
        torch.testing.assert_close(t_act, a_r)
        torch.testing.assert_close(q_act, batch["a_c"] - batch["a_b"])
        torch.testing.assert_close(pi_act, a_r)


@pytest.mark.parametrize("terminated", [0.0, 1.0])
@pytest.mark.parametrize("backup_entropy", [True, False])
def test_eq9_target_and_eq10_loss_by_hand(terminated, backup_entropy):
    agent = make_agent(backup_entropy=backup_entropy, gamma=0.9)
    agent.actor = FixedActor()
    batch = make_batch(terminated)
    with torch.no_grad():
        a_next = (agent.actor.a_r + batch["next_a_b"]).clamp(-1, 1)
        x_next = torch.cat([batch["next_obs"], a_next], -1)
        q_next = torch.minimum(agent.target_critics[0](x_next), agent.target_critics[1](x_next)).squeeze(-1)
        if backup_entropy:
            q_next = q_next - agent.alpha * agent.actor.log_prob
        y = batch["reward"] + 0.9 * (1 - terminated) * q_next
        x = torch.cat([batch["obs"], batch["a_c"]], -1)
        expected = sum(((q(x).squeeze(-1) - y) ** 2).mean() for q in agent.critics)
        loss = agent.critic_loss(batch)
    torch.testing.assert_close(loss, expected)


def constant_critics(critics, values):
    """Make critic i output ``values[i]`` whatever its input."""
    with torch.no_grad():
        for q, v in zip(critics, values):
            q[-1].weight.zero_()
            q[-1].bias.fill_(v)


def test_critic_subset_takes_the_min_over_a_random_subset_and_the_actor_the_mean():
    agent = make_agent(num_critics=4, critic_subset=2, backup_entropy=False, gamma=1.0)
    constant_critics(agent.target_critics, [0.0, 1.0, 2.0, 3.0])
    constant_critics(agent.critics, [10.0] * 4)
    batch = {**make_batch(), "reward": torch.zeros(B)}
    targets = set()
    for _ in range(200):
        with torch.no_grad():  # every critic outputs 10, so loss = 4 (10 - y)^2
            targets.add(round(10 - (agent.critic_loss(batch).item() / 4) ** 0.5, 4))
    # min of 2 distinct critics out of {0, 1, 2, 3}: 0, 1 or 2 (each has probability >= 1/6), never 3
    assert targets == {0.0, 1.0, 2.0}
    constant_critics(agent.critics, [0.0, 1.0, 2.0, 5.0])
    agent.actor = FixedActor()
    loss, *_ = agent.actor_loss(batch)  # Eq. 11 with the ensemble mean 2, not the min 0
    torch.testing.assert_close(loss, (agent.alpha * -1.3 - 2.0).detach())
    with pytest.raises(ValueError, match="critic_subset"):
        SACConfig(num_critics=2, critic_subset=3)


def test_a_mean_target_averages_the_target_critics_and_the_value_reads_them_alike():
    batch = {**make_batch(), "reward": torch.zeros(B), "terminated": torch.zeros(B)}
    targets = {}
    for target_q in ("min", "mean"):
        agent = make_agent(backup_entropy=False, gamma=1.0, target_q=target_q)
        constant_critics(agent.target_critics, [1.0, 3.0])
        constant_critics(agent.critics, [10.0, 10.0])
        with torch.no_grad():  # both critics output 10, so loss = 2 (10 - y)^2
            targets[target_q] = round(10 - (agent.critic_loss(batch).item() / 2) ** 0.5, 4)
        constant_critics(agent.critics, [1.0, 3.0])
        assert agent.value(batch["obs"], batch["a_c"]).tolist() == [targets[target_q]] * B
    assert targets == {"min": 1.0, "mean": 2.0}
    with pytest.raises(ValueError, match="target_q"):
        SACConfig(target_q="max")


def test_zero_initialised_critics_start_at_zero_and_still_learn():
    agent = make_agent(zero_init_critic=True)
    batch = {**make_batch(), "reward": torch.ones(B), "terminated": torch.ones(B)}
    assert agent.value(batch["obs"], batch["a_c"]).abs().max() == 0
    for _ in range(200):  # lr 1e-4: about 0.29 after 200 steps
        agent.update(batch, update_actor=False)
    assert agent.value(batch["obs"], batch["a_c"]).min() > 0.2  # towards the reward of 1


def test_residual_mean_starts_at_zero():
    agent = make_agent()
    a_r = agent.residual(np.random.default_rng(0).normal(size=(5, OBS)), deterministic=True)
    assert np.all(a_r == 0.0)
    assert agent.residual(np.zeros((5, OBS))).std() > 0.01  # but exploration is stochastic


def test_act_is_the_clipped_combined_action_scaled_by_the_residual_bound():
    obs = np.random.default_rng(1).normal(size=(6, OBS))
    a_b = np.random.default_rng(2).uniform(-1, 1, size=(6, ACT)).astype(np.float32)
    for scale in (1.0, 0.1):
        agent = make_agent(residual_scale=scale)
        torch.manual_seed(3)
        a_c, from_base = agent.act(obs, a_b)
        torch.manual_seed(3)
        a_r = agent.residual(obs)
        np.testing.assert_allclose(a_c, np.clip(a_b + scale * a_r, -1, 1), rtol=0, atol=1e-7)
        assert not from_base.any()
        if scale < 1:  # Policy Decorator's bound: |a_c - a_b| <= alpha wherever a_c is not clipped
            assert np.abs(a_c - a_b).max() <= scale + 1e-6
        # the combined critic scores the same action the agent executes
        a_r_t, a_b_t = torch.as_tensor(a_r), torch.as_tensor(a_b)
        np.testing.assert_allclose(agent.critic_action(a_r_t, a_b_t).numpy(), a_c, atol=1e-7)


def test_actor_step_leaves_critics_and_burn_in_leaves_actor():
    agent = make_agent()
    batch = make_batch()
    critic_before = [p.clone() for p in agent.critics.parameters()]
    actor_before = [p.clone() for p in agent.actor.parameters()]
    agent.update(batch, update_actor=False)  # burn-in: critic only
    assert all(torch.equal(a, b) for a, b in zip(actor_before, agent.actor.parameters()))
    assert not all(torch.equal(a, b) for a, b in zip(critic_before, agent.critics.parameters()))

    agent.critic_opt.zero_grad(set_to_none=True)
    agent.critics.requires_grad_(False)
    loss, *_ = agent.actor_loss(batch)
    loss.backward()
    assert all(p.grad is None for p in agent.critics.parameters())
    agent.critics.requires_grad_(True)
    info = agent.update(batch, update_actor=True)
    assert {"critic_loss", "actor_loss", "alpha", "entropy", "abs_a_r"} <= info.keys()
    assert 0 < info["abs_a_r"] < 1  # |tanh(u)| of the sampled residual
    assert not all(torch.equal(a, b) for a, b in zip(actor_before, agent.actor.parameters()))


def test_target_networks_follow_by_polyak():
    agent = make_agent(polyak=0.5)
    before = [p.clone() for p in agent.target_critics.parameters()]
    agent.update(make_batch(), update_actor=False)
    for b, t, p in zip(before, agent.target_critics.parameters(), agent.critics.parameters()):
        torch.testing.assert_close(t, 0.5 * b + 0.5 * p)


def test_state_dict_round_trip():
    agent = make_agent()
    agent.update(make_batch())
    other = make_agent()
    other.load_state_dict(agent.state_dict())
    obs = np.random.default_rng(0).normal(size=(4, OBS))
    torch.manual_seed(5)
    a = agent.residual(obs)
    torch.manual_seed(5)
    np.testing.assert_array_equal(a, other.residual(obs))
    with pytest.raises(ValueError, match="obs_dim, act_dim"):
        ResidualSAC(OBS + 1, ACT, SACConfig(hidden_sizes=(32, 32))).load_state_dict(agent.state_dict())


def test_bad_input_raises_clear_errors():
    with pytest.raises(ValueError, match="unknown critic_input 'partial'"):
        SACConfig(critic_input="partial")
    with pytest.raises(ValueError, match="utd_ratio"):
        SACConfig(utd_ratio=0)
    agent = make_agent()
    with pytest.raises(ValueError, match=r"shape \(B, 3\)"):
        agent.residual(np.zeros((2, 4)))
    with pytest.raises(ValueError, match="NaN"):
        agent.residual(np.full((1, OBS), np.nan))
    with pytest.raises(ValueError, match="residual_scale"):
        SACConfig(residual_scale=0.0)
    batch = make_batch()
    batch["reward"][0] = float("nan")
    with pytest.raises(FloatingPointError, match="critic loss is nan"):
        agent.update(batch)


def test_init_log_std_sets_the_exploration_noise_everywhere_and_equal_bounds_fix_it():
    torch.manual_seed(0)
    obs = torch.randn(4096, OBS)
    default = make_agent()
    small = make_agent(init_log_std=math.log(0.1))
    # pre-squash u = mean + std * eps with mean 0 at the start: its spread is std
    for agent, low, high in ((default, 0.3, 3.0), (small, 0.09, 0.11)):
        a_r, _ = agent.actor(obs)
        spread = torch.atanh(a_r.clamp(-0.999999, 0.999999)).std().item()
        assert low < spread < high, (agent.cfg.init_log_std, spread)
    fixed = make_agent(init_log_std=-2.0, log_std_bounds=(-2.0, -2.0))
    for _ in range(20):  # the head's weights move, the std it gives does not
        fixed.update(make_batch(), update_actor=True)
    assert fixed.actor.log_std.weight.abs().sum() > 0
    u = torch.atanh(fixed.actor(obs)[0].clamp(-0.999999, 0.999999))
    mean = torch.atanh(fixed.actor(obs, deterministic=True)[0])
    assert abs((u - mean).std().item() - math.exp(-2.0)) < 0.005


@pytest.mark.parametrize("bad", [{"init_log_std": 3.0}, {"log_std_bounds": (1.0, -1.0)}])
def test_log_std_settings_outside_their_bounds_are_refused(bad):
    with pytest.raises(ValueError, match="log_std"):
        SACConfig(**bad)


@pytest.mark.parametrize("actor_q, expected", [(None, 0.0), ("min", 0.0), ("mean", 2.0)])
def test_the_actor_scores_a_r_by_the_min_or_the_mean_of_the_critics(actor_q, expected):
    agent = make_agent(num_critics=4, actor_q=actor_q)
    constant_critics(agent.critics, [0.0, 1.0, 2.0, 5.0])
    agent.actor = FixedActor()
    loss, *_ = agent.actor_loss(make_batch())
    torch.testing.assert_close(loss, (agent.alpha * -1.3 - expected).detach())


def test_the_authors_networks_tanh_dropout_when_learning_only_and_warmed_up_rates():
    agent = make_agent(activation="tanh", actor_dropout=0.5, lr_warmup=4)
    assert any(isinstance(m, torch.nn.Tanh) for m in agent.critics[0]) and not any(
        isinstance(m, torch.nn.ReLU) for m in agent.actor.modules())
    obs = np.random.default_rng(0).normal(size=(8, OBS)).astype(np.float32)
    with torch.no_grad():
        agent.actor.mean.weight.normal_()  # a mean that depends on the state
    acting = [agent.residual(obs, deterministic=True) for _ in range(2)]
    np.testing.assert_array_equal(*acting)  # no dropout when acting
    learning = [agent.actor(torch.as_tensor(obs), deterministic=True)[0] for _ in range(2)]
    assert not torch.equal(*learning)  # dropout in the actor's updates
    lrs = []
    for _ in range(6):
        agent.update(make_batch(), update_actor=True)
        lrs.append(agent.critic_opt.param_groups[0]["lr"])
    np.testing.assert_allclose(lrs, [2.5e-5, 5e-5, 7.5e-5, 1e-4, 1e-4, 1e-4])


@pytest.mark.parametrize("bad", [{"activation": "gelu"}, {"actor_q": "max"}, {"actor_dropout": 1.0},
                                 {"lr_warmup": -1}])
def test_unknown_network_settings_are_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        SACConfig(**bad)


def test_target_clip_bounds_the_eq9_target():
    agent = make_agent(target_clip=(0.0, 1.0), backup_entropy=False, gamma=1.0)
    constant_critics(agent.target_critics, [5.0, 5.0])  # r + Q' in [5, 6]: clipped to 1
    constant_critics(agent.critics, [0.0, 0.0])
    with torch.no_grad():
        loss = agent.critic_loss(make_batch())
    torch.testing.assert_close(loss, torch.tensor(2.0))  # two critics, each (0 - 1)^2
    with pytest.raises(ValueError, match="target_clip"):
        SACConfig(target_clip=(1.0, 0.0))


def test_n_step_batches_discount_the_bootstrap_by_gamma_to_the_n():
    agent = make_agent(backup_entropy=False, gamma=0.5)
    constant_critics(agent.target_critics, [1.0, 1.0])
    constant_critics(agent.critics, [0.0, 0.0])
    n = torch.tensor([1.0, 2.0, 3.0, 1.0] * (B // 4))
    batch = {**make_batch(), "reward": torch.zeros(B), "n": n}
    with torch.no_grad():
        loss = agent.critic_loss(batch)
    torch.testing.assert_close(loss, 2 * (0.5 ** n).pow(2).mean())


def test_residual_l2_adds_its_weight_times_the_residuals_squared_norm_to_eq11():
    agent = make_agent(residual_l2=0.5)
    constant_critics(agent.critics, [1.0, 2.0])
    agent.actor = FixedActor()  # a_r = 0.7 in both dimensions
    loss, *_ = agent.actor_loss(make_batch())
    torch.testing.assert_close(loss, (agent.alpha * -1.3 - 1.0 + 0.5 * 2 * 0.7 ** 2).detach())


def test_the_obs_normalizer_standardises_every_state_the_actor_and_critics_see():
    mean, std = torch.tensor([1.0, -2.0, 0.5]), torch.tensor([0.01, 3.0, 0.2])
    plain, normed = make_agent(), make_agent(normalize_obs=True)  # the same initial weights
    normed.set_obs_normalizer(mean, std)
    batch = make_batch()
    raw = {**batch, "obs": batch["obs"] * std + mean, "next_obs": batch["next_obs"] * std + mean}
    torch.testing.assert_close(normed.value(raw["obs"], raw["a_c"]), plain.value(batch["obs"], batch["a_c"]))
    np.testing.assert_allclose(normed.residual(raw["obs"].numpy(), deterministic=True),
                               plain.residual(batch["obs"].numpy(), deterministic=True), rtol=1e-5, atol=1e-6)
    for _ in range(3):  # its updates on raw states are the plain agent's on standardised ones
        torch.manual_seed(5)
        got = normed.update(raw)
        torch.manual_seed(5)
        want = plain.update(batch)
        assert got == pytest.approx(want, rel=1e-4, abs=1e-6)
    assert normed.value(raw["obs"], raw["a_c"]).sub(plain.value(raw["obs"], raw["a_c"])).abs().max() > 1e-3
    restored = ResidualSAC(OBS, ACT, SACConfig(hidden_sizes=(32, 32), normalize_obs=True, device="cpu"))
    restored.load_state_dict(normed.state_dict())  # the normaliser travels with a checkpoint
    torch.testing.assert_close(restored.value(raw["obs"], raw["a_c"]), normed.value(raw["obs"], raw["a_c"]))
    with pytest.raises(ValueError, match="mean and std of 3 values"):
        normed.set_obs_normalizer(torch.zeros(4), torch.ones(4))
    with pytest.raises(ValueError, match="std finite and positive"):
        normed.set_obs_normalizer(torch.zeros(3), torch.tensor([1.0, 0.0, 1.0]))


def test_a_gated_target_bootstraps_from_a_b_where_the_gate_is_closed_at_s_next(monkeypatch):
    agent = make_agent(gated_target=True)
    agent.actor = FixedActor()
    batch = make_batch()
    batch["next_acts"] = (torch.arange(B) % 2).float()  # the gate open at every other s'
    seen = spy_on_critics(agent, monkeypatch)
    agent.critic_loss(batch)
    open_ = batch["next_acts"].bool()
    target_action = seen[0][1]
    torch.testing.assert_close(target_action[open_], (agent.actor.a_r + batch["next_a_b"]).clamp(-1, 1)[open_])
    torch.testing.assert_close(target_action[~open_], batch["next_a_b"][~open_])  # Eq. 5 at s': a'_c = a'_b
    with torch.no_grad():  # and no entropy bonus where the residual does not act
        x_next = torch.cat([batch["next_obs"], target_action], -1)
        q_next = torch.minimum(*(q(x_next).squeeze(-1) for q in agent.target_critics))
        y = batch["reward"] + agent.cfg.gamma * (q_next - agent.alpha * agent.actor.log_prob * batch["next_acts"])
        x = torch.cat([batch["obs"], batch["a_c"]], -1)
        expected = sum(((q(x).squeeze(-1) - y) ** 2).mean() for q in agent.critics)
    monkeypatch.undo()
    torch.testing.assert_close(agent.critic_loss(batch), expected)


@pytest.mark.parametrize("gated_actor", [True, False])
def test_a_gated_actor_learns_only_from_the_states_where_its_residual_acts(gated_actor):
    agent = make_agent(gated_actor=gated_actor)
    batch = make_batch()
    batch["acts"] = (torch.arange(B) < 4).float()  # the residual acts in the first four states only
    moved = {**batch, "obs": batch["obs"].clone()}
    moved["obs"][4:] += 3.0  # change only the states where it does not act

    def losses(b):
        torch.manual_seed(5)  # the same noise for a_r in both batches
        loss, log_prob, _ = agent.actor_loss(b)
        alpha_loss = agent.over_acting(agent.log_alpha * (log_prob + agent.target_entropy), b)
        return loss, alpha_loss

    (loss, alpha_loss), (loss_moved, alpha_moved) = losses(batch), losses(moved)
    if gated_actor:
        torch.testing.assert_close((loss, alpha_loss), (loss_moved, alpha_moved))
    else:
        assert not torch.isclose(loss, loss_moved)
