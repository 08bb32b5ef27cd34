"""ResidualSAC: soft actor-critic whose actor outputs the residual a_r (Sec. IV-B).

The actor pi_r(a_r | s) is a tanh Gaussian. The critic input is chosen by ``critic_input``:

* ``"combined"`` (the paper): the critic scores the executed action ``a_c = clip(a_b + a_r)``,
  Q(s, a_c) of Eq. 8, in the target (Eq. 9), the critic loss (Eq. 10) and the actor loss
  (Eq. 11). The base action is thereby observable to the critic, which makes it work for
  stochastic base policies and invariant to how a_c splits into a_b and a_r.
* ``"residual"`` (original residual RL): the critic scores the residual alone, Q(s, a_r) of
  Eq. 7; the stored residual is the one actually executed, ``a_c - a_b`` (zero where gated).

``residual_scale`` bounds the residual: the executed action is ``clip(a_b + scale * a_r)``
with a_r in [-1, 1] (1 for the paper's method; Policy Decorator's residual bound alpha).

Equation numbers follow the paper (1: pi = pi_b + pi_r ... 9: target, 10: J_Q, 11: J_pi).
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from uarrl.networks import ACTIVATIONS, check_finite, mlp, q_values
from uarrl.utils import check_loop_settings, check_number, check_obs, check_obs_actions, resolve_device

CRITIC_INPUTS = ("combined", "residual")


@dataclass
class SACConfig:
    """Every hyperparameter of the residual learner.

    Defaults are the paper's Appendix C for Robosuite (networks (256, 256), actor and critic
    learning rates 1e-4) and, where the paper is silent, the authors' released code
    (LayerNorm, gamma 0.99, Polyak 0.005, initial temperature 0.01, target entropy
    -|A|/2, zero-initialised residual mean). Their code also used 8 critic and 2 actor updates
    per env step, an ensemble of 10 critics with the target's minimum over a random 2, and a
    10k-step critic-only burn-in; here those are opt-in (``utd_ratio=8, actor_every=4,
    num_critics=10, critic_subset=2, critic_burn_in=10_000``) because they multiply the cost
    per step.
    """

    hidden_sizes: tuple[int, ...] = (256, 256)
    actor_lr: float = 1e-4
    critic_lr: float = 1e-4
    temperature_lr: float = 1e-4
    gamma: float = 0.99
    n_step: int = 1  # n-step returns in Eq. 9's target (an addition; IBRL and RLPD use 3)
    polyak: float = 0.005  # target-network step (SAC's "tau"; tau here is the threshold)
    batch_size: int = 256
    init_temperature: float = 0.01
    target_entropy: float | None = None  # None: -act_dim / 2
    layer_norm: bool = True
    num_critics: int = 2
    critic_subset: int | None = None  # target: min over a random subset of this many (None: all)
    # Eq. 9's reduction over the target critics: "min" (SAC's clipped double Q, the paper and the authors)
    # or "mean" (an addition: the minimum biases a bootstrapped value down by about its spread per step,
    # compounded over 1 / (1 - gamma) steps; on fixed data it sank below every return, docs/studies.md)
    target_q: str = "min"
    # an addition: start each critic's output layer at zero, so Q starts at 0 (a sparse reward's
    # value before any success) instead of the default initialisation's offset of a few tenths
    zero_init_critic: bool = False
    critic_input: str = "combined"
    # Policy Decorator's bound alpha on the residual (ours: 1, the paper's). On Lift here only 0.1, with the rest at
    # these defaults, has learned; unbounded, no learner setting tried has (docs/studies.md, the verdict table)
    residual_scale: float = 1.0
    backup_entropy: bool = True  # keep the -alpha log pi term of Eq. 9 (the authors drop it)
    # clip Eq. 9's target to the returns' range, e.g. (0, 1) for a sparse success reward that ends
    # the episode (an addition, not the paper's: a critic cannot then promise more than a success)
    target_clip: tuple[float, float] | None = None
    log_std_bounds: tuple[float, float] = (-5.0, 2.0)  # equal bounds fix the exploration std
    # The authors' networks (docs/authors_code.md), each off by default: tanh activations, dropout
    # in the actor's trunk (in its updates and the target's a'_r, not when acting), learning rates
    # warmed up linearly over this many updates, and the actor scoring a_r by the mean of all
    # critics ("mean") instead of their minimum ("min"; None: min, the mean with critic_subset)
    activation: str = "relu"
    actor_dropout: float = 0.0
    lr_warmup: int = 0
    actor_q: str | None = None
    # None: the log-std head's default initialisation (a pre-squash std near 1, a_r near uniform
    # in [-1, 1]); a number starts log std there in every state (zero weights), e.g. log 0.1
    init_log_std: float | None = None
    utd_ratio: int = 1  # critic updates per environment step
    actor_every: int = 1  # one actor + temperature update per this many critic updates
    learning_starts: int = 1000  # environment steps before the first update
    critic_burn_in: int = 0  # first steps: execute a_b only and update only the critic
    # How transitions that end an episode are stored. Correct (the defaults): success terminal,
    # a time-out bootstrapped. The authors' code did the opposite (time-outs terminal, successes
    # bootstrapped: docs/authors_code.md); both flags flipped reproduce it, for comparison only.
    timeout_terminal: bool = False
    success_terminal: bool = True
    demo_ratio: float = 0.0  # share of each batch from the demonstrations (an addition: RLPD samples 0.5)
    # an addition, not the paper's: the actor's loss adds this times E ||a_r||^2, pulling the residual to 0
    # where the critic cannot rank actions (a constant a_r of 0.03 per dimension halves Lift-GMM's success)
    residual_l2: float = 0.0
    # an addition: the actor and critics see states standardised by the base policy's normaliser (its
    # demonstrations' per-dimension mean and std), as the base and Eq. 3 do. Raw, the features that decide
    # Lift vary by millimetres (the cube's height: std 0.003; the gripper's opening: 0.007) beside
    # quaternion parts of 0.3-0.7, and a network at its default initialisation is nearly blind to them
    normalize_obs: bool = False
    # an addition, not the paper's: update the gated policy that acts (Eq. 5 at tau now), from the batch's
    # ``acts``/``next_acts`` (1 where U >= tau at s / s'; uarrl.gating.UncertaintyGate.replayed). gated_target:
    # Eq. 9's a'_c is a'_b where the gate is closed at s' (no a'_r, no entropy bonus). The paper adds a'_r
    # everywhere, and where the gate has stayed closed the critic has seen a_b only, so Q(s', a'_b + a'_r)
    # there is its extrapolation, which bootstrapping carries to every state. gated_actor: Eq. 11 (and the
    # temperature's loss) averaged over the states where the residual acts, not those it never acts in
    gated_target: bool = False
    gated_actor: bool = False
    buffer_size: int = 1_000_000
    device: str = "auto"

    def __post_init__(self):
        if self.critic_input not in CRITIC_INPUTS:
            raise ValueError(
                f"unknown critic_input {self.critic_input!r}; choose one of {CRITIC_INPUTS}"
            )
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {self.activation!r}; choose one of {tuple(ACTIVATIONS)}")
        if self.actor_q not in (None, "min", "mean"):
            raise ValueError(f"SACConfig.actor_q must be None, 'min' or 'mean', got {self.actor_q!r}")
        if self.target_q not in ("min", "mean"):
            raise ValueError(f"SACConfig.target_q must be 'min' or 'mean', got {self.target_q!r}")
        check_loop_settings(self)
        for name in ("actor_lr", "critic_lr", "temperature_lr", "init_temperature"):
            check_number(self, name, "(0, inf)")
        check_number(self, "lr_warmup", "[0, inf)", integer=True)
        check_number(self, "residual_l2", "[0, inf)")
        for name in ("target_entropy", "init_log_std"):
            if getattr(self, name) is not None:
                check_number(self, name, "(-inf, inf)")
        if self.target_clip is not None:
            self.target_clip = tuple(self.target_clip)
            if len(self.target_clip) != 2 or not self.target_clip[0] < self.target_clip[1]:
                raise ValueError(f"SACConfig.target_clip must be (low, high) with low < high, got {self.target_clip}")
        self.log_std_bounds = tuple(self.log_std_bounds)
        low, high = self.log_std_bounds
        if not low <= high:
            raise ValueError(f"SACConfig.log_std_bounds must be (low, high) with low <= high, got {self.log_std_bounds}")
        if self.init_log_std is not None and not low <= self.init_log_std <= high:
            raise ValueError(f"SACConfig.init_log_std {self.init_log_std} lies outside log_std_bounds {self.log_std_bounds}")


def reduce_critics(q: torch.Tensor, how: str) -> torch.Tensor:
    """``(num_critics, B)`` values to one per row: their minimum or their mean."""
    return q.min(dim=0).values if how == "min" else q.mean(dim=0)


class ResidualActor(nn.Module):
    """Tanh-Gaussian pi_r(a_r | s). The mean head starts at zero, so a_r starts at 0 in mean."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: SACConfig):
        super().__init__()
        self.trunk = mlp(obs_dim, cfg.hidden_sizes, cfg.layer_norm, activation=cfg.activation, dropout=cfg.actor_dropout)
        self.mean = nn.Linear(cfg.hidden_sizes[-1], act_dim)
        self.log_std = nn.Linear(cfg.hidden_sizes[-1], act_dim)
        nn.init.zeros_(self.mean.weight)
        nn.init.zeros_(self.mean.bias)
        if cfg.init_log_std is not None:
            nn.init.zeros_(self.log_std.weight)
            nn.init.constant_(self.log_std.bias, cfg.init_log_std)
        self.log_std_min, self.log_std_max = cfg.log_std_bounds

    def forward(self, obs: torch.Tensor, deterministic: bool = False):
        """Return ``(a_r, log pi_r(a_r | s))``; with ``deterministic`` a_r = tanh(mean)."""
        h = self.trunk(obs)
        mean = self.mean(h)
        if deterministic:
            return torch.tanh(mean), None
        log_std = self.log_std(h).clamp(self.log_std_min, self.log_std_max)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        a_r = torch.tanh(u)
        # Gaussian log-density of u, minus log|d tanh(u)/du| = 2 (log 2 - u - softplus(-2u)).
        log_prob = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        log_prob = log_prob - (2 * (math.log(2) - u - F.softplus(-2 * u))).sum(-1)
        return a_r, log_prob


class ResidualSAC:
    def __init__(self, obs_dim: int, act_dim: int, config: SACConfig | None = None):
        self.cfg = cfg = config or SACConfig()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.device = resolve_device(cfg.device)
        self.actor = ResidualActor(obs_dim, act_dim, cfg).to(self.device)
        self.critics = nn.ModuleList(
            mlp(obs_dim + act_dim, cfg.hidden_sizes, cfg.layer_norm, out_dim=1, activation=cfg.activation)
            for _ in range(cfg.num_critics)
        ).to(self.device)
        if cfg.zero_init_critic:
            for q in self.critics:
                nn.init.zeros_(q[-1].weight)
                nn.init.zeros_(q[-1].bias)
        self.target_critics = copy.deepcopy(self.critics).requires_grad_(False)
        self.log_alpha = torch.tensor(math.log(cfg.init_temperature), device=self.device, requires_grad=True)
        self.target_entropy = -act_dim / 2 if cfg.target_entropy is None else cfg.target_entropy
        fused = {"fused": True}  # fused Adam: one kernel per step, faster on CPU and GPU
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.actor_lr, **fused)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=cfg.critic_lr, **fused)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.temperature_lr, **fused)
        self.num_updates = 0
        # the states' normaliser: the identity unless set_obs_normalizer installs the base's (normalize_obs)
        self.obs_mean = torch.zeros(obs_dim, device=self.device)
        self.obs_std = torch.ones(obs_dim, device=self.device)

    def set_obs_normalizer(self, mean, std) -> None:
        """Standardise every state the actor and critics see as ``(s - mean) / std`` (``normalize_obs``)."""
        mean, std = (torch.as_tensor(x, dtype=torch.float32).reshape(-1) for x in (mean, std))
        if mean.shape != (self.obs_dim,) or std.shape != (self.obs_dim,):
            raise ValueError(f"ResidualSAC: the normaliser needs mean and std of {self.obs_dim} values, "
                             f"got {tuple(mean.shape)} and {tuple(std.shape)}")
        if not (torch.isfinite(mean).all() and torch.isfinite(std).all() and (std > 0).all()):
            raise ValueError("ResidualSAC: the normaliser's mean must be finite and its std finite and positive")
        self.obs_mean, self.obs_std = mean.to(self.device), std.to(self.device)

    def normalize(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.obs_mean) / self.obs_std

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp()

    @torch.no_grad()
    def residual(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """Sample residual actions a_r ~ pi_r(. | s) for a batch ``(B, obs_dim)``."""
        obs = check_obs(obs, self.obs_dim, "ResidualSAC.residual")
        self.actor.eval()  # no dropout when acting
        a_r, _ = self.actor(self.normalize(torch.as_tensor(obs, device=self.device)), deterministic)
        self.actor.train()
        return a_r.cpu().numpy()

    def act(self, obs: np.ndarray, a_b: np.ndarray, deterministic: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The combined actions ``a_c = clip(a_b + scale * a_r, -1, 1)`` (Eq. 1) and, per row,
        whether a_c is the base action itself (never, for a residual agent)."""
        obs, a_b = check_obs_actions(obs, a_b, self.obs_dim, self.act_dim, "ResidualSAC.act")
        a_r = self.residual(obs, deterministic)
        a_c = np.clip(a_b + self.cfg.residual_scale * a_r, -1.0, 1.0)
        return a_c, np.zeros(len(a_c), bool)

    def critic_action(self, a_r: torch.Tensor, a_b: torch.Tensor) -> torch.Tensor:
        """The action the critic scores for a residual a_r proposed on top of a_b."""
        if self.cfg.critic_input == "combined":
            # Eq. 8: Q(s, a_c), a_c = clip(a_b + a_r) (times Policy Decorator's bound)
            return (self.cfg.residual_scale * a_r + a_b).clamp(-1.0, 1.0)
        return self.cfg.residual_scale * a_r  # Eq. 7: Q(s, a_r)

    def target_subset(self) -> nn.ModuleList | list[nn.Module]:
        """The target critics the bootstrap takes its minimum over: all of them (SAC's clipped
        double Q), or a fresh random ``critic_subset`` of them per update (REDQ, the authors' code)."""
        k = self.cfg.critic_subset
        if k is None:
            return self.target_critics
        return [self.target_critics[i] for i in torch.randperm(self.cfg.num_critics)[:k].tolist()]

    @torch.no_grad()
    def value(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """The critics' estimate of Q(s, action), reduced over the critics as Eq. 9's target is."""
        return reduce_critics(q_values(self.critics, self.normalize(obs), action), self.cfg.target_q)

    def critic_loss(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        obs, next_obs = self.normalize(batch["obs"]), self.normalize(batch["next_obs"])
        with torch.no_grad():
            a_r_next, log_prob_next = self.actor(next_obs)  # a'_r ~ pi_r(. | s')
            if self.cfg.gated_target:  # Eq. 5 at s': a'_c = a'_b where U(s') < tau
                a_r_next, log_prob_next = a_r_next * batch["next_acts"][:, None], log_prob_next * batch["next_acts"]
            q_next = reduce_critics(q_values(self.target_subset(), next_obs,
                                             self.critic_action(a_r_next, batch["next_a_b"])), self.cfg.target_q)
            if self.cfg.backup_entropy:
                q_next = q_next - self.alpha * log_prob_next
            # Eq. 9: y = r + gamma (1 - d) [min_i Q'_i(s', a'_r + a'_b) - alpha log pi_r(a'_r | s')] (or mean_i)
            # (n-step: r summed over n rows, s' the n-th row's next state, gamma^n)
            discount = self.cfg.gamma if "n" not in batch else self.cfg.gamma ** batch["n"]
            y = batch["reward"] + discount * (1.0 - batch["terminated"]) * q_next
            if self.cfg.target_clip is not None:
                y = y.clamp(*self.cfg.target_clip)
        if self.cfg.critic_input == "combined":
            taken = batch["a_c"]  # Eq. 10: Q_i(s, a_c) with the stored combined action
        else:
            taken = batch["a_c"] - batch["a_b"]  # the residual actually executed
        q = q_values(self.critics, obs, taken)
        return ((q - y) ** 2).mean(dim=1).sum()  # sum over critics i of J_Q(phi_i)

    def actor_loss(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Eq. 11's loss, and the sampled ``log pi_r(a_r | s)`` and ``a_r`` (detached, for the logs)."""
        obs = self.normalize(batch["obs"])
        a_r, log_prob = self.actor(obs)  # a_r ~ pi_r(. | s)
        q = q_values(self.critics, obs, self.critic_action(a_r, batch["a_b"]))
        # SAC: the min of its critics; an ensemble with a target subset (REDQ): the mean of all
        q = reduce_critics(q, self.cfg.actor_q or ("min" if self.cfg.critic_subset is None else "mean"))
        # Eq. 11 (as a loss to minimise): alpha log pi_r(a_r | s) - Q(s, a_r + a_b)
        loss = self.over_acting(self.alpha.detach() * log_prob - q, batch)
        if self.cfg.residual_l2:
            loss = loss + self.cfg.residual_l2 * (a_r ** 2).sum(-1).mean()
        return loss, log_prob.detach(), a_r.detach()

    def over_acting(self, values: torch.Tensor, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """The batch mean of per-state ``values``; with ``gated_actor``, over the states where the residual acts."""
        if not self.cfg.gated_actor:
            return values.mean()
        acts = batch["acts"]
        return (acts * values).sum() / acts.sum().clamp(min=1.0)

    def update(self, batch: dict[str, torch.Tensor], update_actor: bool = True) -> dict[str, float]:
        """One critic step (Eq. 10), optionally one actor (Eq. 11) and temperature step, then Polyak."""
        if self.cfg.lr_warmup:  # linear warm-up, a function of the update count (resumes with it)
            fraction = min(1.0, (self.num_updates + 1) / self.cfg.lr_warmup)
            for opt, lr in ((self.actor_opt, self.cfg.actor_lr), (self.critic_opt, self.cfg.critic_lr),
                            (self.alpha_opt, self.cfg.temperature_lr)):
                opt.param_groups[0]["lr"] = lr * fraction
        critic_loss = self.critic_loss(batch)
        check_finite("ResidualSAC", "critic", critic_loss, self.num_updates)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        info = {"critic_loss": critic_loss.item()}

        if update_actor:
            self.critics.requires_grad_(False)  # the actor step must not move the critics
            actor_loss, log_prob, a_r = self.actor_loss(batch)
            check_finite("ResidualSAC", "actor", actor_loss, self.num_updates)
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_opt.step()
            self.critics.requires_grad_(True)
            alpha_loss = -self.over_acting(self.log_alpha * (log_prob + self.target_entropy), batch)
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
            info.update(actor_loss=actor_loss.item(), alpha=self.alpha.item(), entropy=-log_prob.mean().item(),
                        abs_a_r=a_r.abs().mean().item())  # how far the sampled residual moves a_b

        with torch.no_grad():  # target networks: phi' <- (1 - polyak) phi' + polyak phi
            for p_targ, p in zip(self.target_critics.parameters(), self.critics.parameters()):
                p_targ.lerp_(p, self.cfg.polyak)
        self.num_updates += 1
        return info

    def state_dict(self) -> dict:
        return {
            "config": asdict(self.cfg),
            "dims": (self.obs_dim, self.act_dim),
            "actor": self.actor.state_dict(),
            "critics": self.critics.state_dict(),
            "target_critics": self.target_critics.state_dict(),
            "log_alpha": self.log_alpha.detach().cpu(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "alpha_opt": self.alpha_opt.state_dict(),
            "num_updates": self.num_updates,
            "obs_mean": self.obs_mean.cpu(),
            "obs_std": self.obs_std.cpu(),
        }

    def load_state_dict(self, state: dict) -> None:
        if tuple(state["dims"]) != (self.obs_dim, self.act_dim):
            raise ValueError(
                f"ResidualSAC: checkpoint has (obs_dim, act_dim) = {tuple(state['dims'])}, "
                f"this agent {(self.obs_dim, self.act_dim)}"
            )
        self.actor.load_state_dict(state["actor"])
        self.critics.load_state_dict(state["critics"])
        self.target_critics.load_state_dict(state["target_critics"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.alpha_opt.load_state_dict(state["alpha_opt"])
        self.num_updates = state["num_updates"]
        if "obs_mean" in state:  # checkpoints from before normalize_obs have the identity
            self.set_obs_normalizer(state["obs_mean"], state["obs_std"])
