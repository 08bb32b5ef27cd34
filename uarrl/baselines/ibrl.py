"""IBRL: imitation bootstrapped RL (Hu et al., "Imitation Bootstrapped Reinforcement Learning", RSS 2024).

A TD3-style actor pi_RL is learned from scratch beside the frozen base policy pi_b. At every
state both propose an action, a_IL = a_b ~ pi_b(s) and a_RL = pi_RL(s) (+ exploration noise),
and one is chosen by the critic:

    P(choose a_i | s) = softmax_i(beta * Q(s, a_i)),  beta = 10     (beta = inf: the argmax)

both when acting and in the bootstrap target, where the proposals at s' are a'_b (stored with
the transition) and the target actor's pi_RL'(s') with TD3's clipped smoothing noise:

    y = r + gamma (1 - d) Q'(s', a'*),   a'* chosen from {a'_b, pi_RL'(s') + eps} as above.

Q is an ensemble of ``num_critics = 5`` LayerNorm MLPs; a proposal's value is the minimum over
a random ``critic_subset = 2`` of them (REDQ's estimator, as IBRL's code does), and the actor
loss is ``-mean_i Q_i(s, pi_RL(s))`` with dropout 0.5 in the actor. Evaluation picks the argmax
without noise and without dropout. The base action is a_b of this step, so a stochastic or
recurrent base policy is queried once per step, as by the other methods here.

Differences from IBRL's code, stated so a reader can judge the comparison: 1-step returns (IBRL
uses 3-step), the same replay and evaluation as every method of this project, and no separate
pretraining of the actor on the demonstrations.

``residual=True`` turns this into IBRL-RPL (:mod:`uarrl.baselines.ibrl_rpl`): the actor outputs a
residual and the RL proposal is ``clip(a_b + residual_scale * pi_r(s))``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from uarrl.networks import check_finite, mlp, q_values
from uarrl.utils import check_loop_settings, check_number, check_obs_actions, resolve_device


@dataclass
class IBRLConfig:
    """IBRL's hyperparameters (as its public code sets them: docs/paper_notes.md); the loop's settings use the same names as SACConfig."""

    hidden_sizes: tuple[int, ...] = (1024, 1024)  # actor and each critic
    lr: float = 1e-4  # actor and critics
    gamma: float = 0.99
    n_step: int = 1  # n-step returns (IBRL's own code uses 3; here as SACConfig's)
    polyak: float = 0.01  # target-network step
    batch_size: int = 256
    num_critics: int = 5
    critic_subset: int = 2  # a proposal's value: min over this many random critics
    layer_norm: bool = True
    actor_dropout: float = 0.5
    beta: float = 10.0  # softmax(beta * Q) over the proposals; math.inf: argmax
    explore_std: float = 0.1  # Gaussian exploration noise on the RL proposal
    target_noise_std: float = 0.2  # TD3's target smoothing
    target_noise_clip: float = 0.5
    residual: bool = False  # IBRL-RPL: the actor proposes a residual on top of a_b
    residual_scale: float = 1.0
    utd_ratio: int = 1
    actor_every: int = 1
    learning_starts: int = 1000
    critic_burn_in: int = 0
    timeout_terminal: bool = False  # as SACConfig's
    success_terminal: bool = True  # as SACConfig's
    demo_ratio: float = 0.0  # as SACConfig's
    buffer_size: int = 1_000_000
    device: str = "auto"

    def __post_init__(self):
        check_loop_settings(self)
        check_number(self, "lr", "(0, inf)")
        check_number(self, "beta", "(0, inf]")  # math.inf: the argmax
        for name in ("explore_std", "target_noise_std", "target_noise_clip"):
            check_number(self, name, "[0, inf)")


class Actor(nn.Module):
    """Deterministic tanh actor with dropout after each hidden layer (IBRL's regulariser).

    As a residual actor (IBRL-RPL) its output layer starts at zero, so a_r starts at 0.
    """

    def __init__(self, obs_dim: int, act_dim: int, cfg: IBRLConfig):
        super().__init__()
        layers, d = [], obs_dim
        for h in cfg.hidden_sizes:
            layers += [nn.Linear(d, h)] + ([nn.LayerNorm(h)] if cfg.layer_norm else [])
            layers += [nn.ReLU(), nn.Dropout(cfg.actor_dropout)]
            d = h
        self.trunk = nn.Sequential(*layers)
        self.out = nn.Linear(d, act_dim)
        if cfg.residual:
            nn.init.zeros_(self.out.weight)
            nn.init.zeros_(self.out.bias)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.out(self.trunk(obs)))


class IBRL:
    def __init__(self, obs_dim: int, act_dim: int, config: IBRLConfig | None = None):
        self.cfg = cfg = config or IBRLConfig()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.device = resolve_device(cfg.device)
        self.actor = Actor(obs_dim, act_dim, cfg).to(self.device)
        self.target_actor = copy.deepcopy(self.actor).requires_grad_(False).eval()  # no dropout in targets
        self.critics = nn.ModuleList(
            mlp(obs_dim + act_dim, cfg.hidden_sizes, cfg.layer_norm, out_dim=1) for _ in range(cfg.num_critics)
        ).to(self.device)
        self.target_critics = copy.deepcopy(self.critics).requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr, fused=True)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=cfg.lr, fused=True)
        self.num_updates = 0

    def rl_proposal(self, actor: nn.Module, obs: torch.Tensor, a_b: torch.Tensor) -> torch.Tensor:
        """The learner's proposal: pi_RL(s) (IBRL) or clip(a_b + scale * pi_r(s)) (IBRL-RPL)."""
        a = actor(obs)
        return (a_b + self.cfg.residual_scale * a).clamp(-1.0, 1.0) if self.cfg.residual else a

    def value(self, critics: nn.ModuleList, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """(B,) min over ``critics`` of Q_i(s, action)."""
        return q_values(critics, obs, action).min(dim=0).values

    def select(self, critics: nn.ModuleList, obs: torch.Tensor, proposals: torch.Tensor,
               greedy: bool) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Choose one of ``proposals`` (P, B, A) per row by softmax(beta * Q): (action, index, value).

        Every proposal is valued by the same random ``critic_subset`` of the critics, so the
        comparison is between proposals, not between critics; only those critics are evaluated.
        """
        chosen = torch.randperm(self.cfg.num_critics)[: self.cfg.critic_subset].tolist()
        subset = [critics[i] for i in chosen]
        q = torch.stack([self.value(subset, obs, p) for p in proposals])  # (P, B)
        if greedy or math.isinf(self.cfg.beta):
            index = q.argmax(dim=0)
        else:
            index = torch.distributions.Categorical(logits=self.cfg.beta * q.T).sample()
        rows = torch.arange(q.shape[1], device=q.device)
        return proposals[index, rows], index, q[index, rows]

    @torch.no_grad()
    def act(self, obs: np.ndarray, a_b: np.ndarray, deterministic: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The chosen actions for a batch and, per row, whether the base policy's a_b was chosen."""
        obs, a_b = check_obs_actions(obs, a_b, self.obs_dim, self.act_dim, "IBRL.act")
        obs, a_b = torch.as_tensor(obs, device=self.device), torch.as_tensor(a_b, device=self.device)
        self.actor.eval()  # dropout regularises the actor's training step only
        a_rl = self.rl_proposal(self.actor, obs, a_b)
        if not deterministic:
            a_rl = (a_rl + self.cfg.explore_std * torch.randn_like(a_rl)).clamp(-1.0, 1.0)
        action, index, _ = self.select(self.critics, obs, torch.stack([a_b, a_rl]), greedy=deterministic)
        return action.cpu().numpy(), (index == 0).cpu().numpy()

    def critic_loss(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        with torch.no_grad():
            next_obs, next_a_b = batch["next_obs"], batch["next_a_b"]
            a_rl = self.rl_proposal(self.target_actor, next_obs, next_a_b)
            noise = (self.cfg.target_noise_std * torch.randn_like(a_rl)).clamp(-self.cfg.target_noise_clip,
                                                                              self.cfg.target_noise_clip)
            a_rl = (a_rl + noise).clamp(-1.0, 1.0)
            # the bootstrap chooses between a'_b and the RL proposal just as acting does
            _, _, q_next = self.select(self.target_critics, next_obs, torch.stack([next_a_b, a_rl]), greedy=False)
            discount = self.cfg.gamma if "n" not in batch else self.cfg.gamma ** batch["n"]  # n-step: gamma^n
            y = batch["reward"] + discount * (1.0 - batch["terminated"]) * q_next
        q = q_values(self.critics, batch["obs"], batch["a_c"])  # the executed action
        return ((q - y) ** 2).mean(dim=1).sum()

    def actor_loss(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        self.actor.train()
        a_rl = self.rl_proposal(self.actor, batch["obs"], batch["a_b"])
        return -q_values(self.critics, batch["obs"], a_rl).mean()

    def update(self, batch: dict[str, torch.Tensor], update_actor: bool = True) -> dict[str, float]:
        critic_loss = self.critic_loss(batch)
        check_finite("IBRL", "critic", critic_loss, self.num_updates)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        info = {"critic_loss": critic_loss.item()}
        if update_actor:
            self.critics.requires_grad_(False)
            actor_loss = self.actor_loss(batch)
            check_finite("IBRL", "actor", actor_loss, self.num_updates)
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_opt.step()
            self.critics.requires_grad_(True)
            info["actor_loss"] = actor_loss.item()
            with torch.no_grad():
                for p_targ, p in zip(self.target_actor.parameters(), self.actor.parameters()):
                    p_targ.lerp_(p, self.cfg.polyak)
        with torch.no_grad():
            for p_targ, p in zip(self.target_critics.parameters(), self.critics.parameters()):
                p_targ.lerp_(p, self.cfg.polyak)
        self.num_updates += 1
        return info

    def state_dict(self) -> dict:
        return {"config": asdict(self.cfg), "dims": (self.obs_dim, self.act_dim),
                "num_updates": self.num_updates,
                **{name: getattr(self, name).state_dict() for name in self._modules()}}

    def load_state_dict(self, state: dict) -> None:
        if tuple(state["dims"]) != (self.obs_dim, self.act_dim):
            raise ValueError(f"IBRL: checkpoint has (obs_dim, act_dim) = {tuple(state['dims'])}, "
                             f"this agent {(self.obs_dim, self.act_dim)}")
        for name in self._modules():
            getattr(self, name).load_state_dict(state[name])
        self.num_updates = state["num_updates"]

    @staticmethod
    def _modules() -> tuple[str, ...]:
        return ("actor", "target_actor", "critics", "target_critics", "actor_opt", "critic_opt")
