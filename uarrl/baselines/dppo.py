"""DPPO: diffusion policy policy optimization (Ren et al., "Diffusion Policy Policy Optimization", 2024).

The diffusion base policy's reverse chain is itself an MDP: at each environment step the
policy takes K denoising steps ``a_{k-1} ~ N(mu_k(a_k, s), sigma_k^2)``, k = K-1 ... 0, and only
the last, a_0, reaches the environment. DPPO fine-tunes the last ``ft_denoising_steps`` = K'
of them with PPO, treating every denoising step as an action of that inner MDP:

* exploration: the fine-tuned steps sample with ``std = max(sigma_k, min_sampling_std)``, so
  even the deterministic last step explores; log-probabilities use ``max(sigma_k, min_logprob_std)``;
* the log-probability of a chain is the sum of its K' Gaussian steps' log-densities
  (:meth:`DPPO.log_prob`);
* advantages: GAE over environment steps (gamma, lambda) from a critic V(s); the advantage of
  denoising step j of an environment step is ``A_t * gamma_denoising^(K' - 1 - j)``, so the
  steps nearest the action get the most credit;
* the clipped PPO objective per denoising step, ``min(rho A, clip(rho, 1 - eps, 1 + eps) A)``
  with DPPO's small eps = 0.01, several epochs per rollout, gradient-norm clipping, and the
  first updates training the critic only.

The earlier K - K' steps stay the frozen base policy's. Hyperparameters default to DPPO's
robomimic state settings. Differences from DPPO's code, so a reader can judge the comparison:
one environment instead of dozens in parallel (a rollout is ``n_steps`` env steps, completed to
the end of the episode), minibatches of whole environment steps (all their denoising steps
together), action chunks of 1 (as the paper's base policies), no behaviour-cloning term.
Evaluation samples as the base policy does (no exploration floor).
"""

from __future__ import annotations

import copy
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.distributions import Normal

from uarrl.algorithm import RunConfig
from uarrl.checkpoints import TrainStats, checkpoint_lock, save_run, start_or_resume
from uarrl.episodes import episode_seed, evaluate
from uarrl.networks import check_finite, mlp
from uarrl.policies.diffusion import DiffusionPolicy
from uarrl.policies.ensemble import Ensemble
from uarrl.utils import check_number, check_obs, check_sizes, progress_bar, resolve_device, seed_everything


@dataclass
class DPPOConfig:
    ft_denoising_steps: int = 10  # K': the last denoising steps are fine-tuned
    min_sampling_std: float = 0.1
    min_logprob_std: float = 0.1
    gamma: float = 0.999
    gae_lambda: float = 0.95
    gamma_denoising: float = 0.99
    clip_coef: float = 0.01  # PPO's epsilon
    actor_lr: float = 1e-4
    critic_lr: float = 1e-3
    critic_hidden_sizes: tuple[int, ...] = (256, 256, 256)
    n_steps: int = 1000  # env steps per rollout (completed to the episode's end)
    update_epochs: int = 10
    minibatch_size: int = 500  # env steps (each with its K' denoising steps)
    max_grad_norm: float = 1.0
    critic_warmup_updates: int = 2  # first PPO updates train only the critic
    normalize_advantages: bool = True
    device: str = "auto"

    def __post_init__(self):
        check_sizes(self, "critic_hidden_sizes")
        for name in ("ft_denoising_steps", "n_steps", "update_epochs", "minibatch_size"):
            check_number(self, name, "[1, inf)", integer=True)
        check_number(self, "critic_warmup_updates", "[0, inf)", integer=True)
        for name in ("clip_coef", "actor_lr", "critic_lr", "max_grad_norm", "min_sampling_std", "min_logprob_std"):
            check_number(self, name, "(0, inf)")
        for name in ("gamma", "gae_lambda", "gamma_denoising"):
            check_number(self, name, "(0, 1]")
        resolve_device(self.device)


class DPPO:
    """A diffusion policy whose last K' denoising steps are fine-tuned with PPO, and its critic.

    It acts as a base policy does (``reset``, ``act``), so it is evaluated like one. Given an
    ensemble of diffusion policies it fine-tunes member 0, the member whose actions the
    ensemble executes.
    """

    def __init__(self, base: DiffusionPolicy | Ensemble, config: DPPOConfig | None = None):
        if isinstance(base, Ensemble):
            base = base.members[0]
        if not isinstance(base, DiffusionPolicy):
            raise ValueError(f"DPPO fine-tunes a diffusion base policy, got {type(base).__name__}")
        self.cfg = cfg = config or DPPOConfig()
        if cfg.ft_denoising_steps > base.denoising_steps:
            raise ValueError(f"DPPO: ft_denoising_steps {cfg.ft_denoising_steps} > the base policy's "
                             f"{base.denoising_steps} denoising steps")
        self.device = resolve_device(cfg.device)
        self.base = copy.deepcopy(base).to(self.device).requires_grad_(False)  # the frozen early steps
        self.actor = copy.deepcopy(base).to(self.device).train()
        self.obs_dim, self.act_dim, self.K = base.obs_dim, base.act_dim, base.denoising_steps
        self.critic = mlp(base.obs_dim, cfg.critic_hidden_sizes, layer_norm=False, out_dim=1).to(self.device)
        self.actor_opt = torch.optim.Adam(self.actor.eps_net.parameters(), lr=cfg.actor_lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.critic_lr)
        self.num_updates = 0

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(self.base.normalize(obs)).squeeze(-1)

    @torch.no_grad()
    def sample_chain(self, obs: torch.Tensor, explore: bool = True) -> torch.Tensor:
        """The fine-tuned part of a reverse chain, ``a_{K'}, ..., a_0``, as (B, K' + 1, act_dim)."""
        noisy = torch.randn(len(obs), self.act_dim, device=self.device)
        chain = []
        for k in reversed(range(self.K)):
            fine_tuned = k < self.cfg.ft_denoising_steps
            if fine_tuned and not chain:
                chain.append(noisy)  # a_{K'}, where the fine-tuned steps start
            mean, std = (self.actor if fine_tuned else self.base).reverse_step(obs, noisy, k)
            if explore and fine_tuned:
                std = std.clamp(min=self.cfg.min_sampling_std)
            noisy = mean + std * torch.randn_like(mean)
            if fine_tuned:
                chain.append(noisy)
        return torch.stack(chain, dim=1)

    def log_prob(self, obs: torch.Tensor, chain: torch.Tensor) -> torch.Tensor:
        """(B, K') log-densities of each fine-tuned denoising step of ``chain``; their sum is the chain's."""
        out = []
        for j, k in enumerate(reversed(range(self.cfg.ft_denoising_steps))):
            mean, std = self.actor.reverse_step(obs, chain[:, j], k)
            out.append(Normal(mean, std.clamp(min=self.cfg.min_logprob_std)).log_prob(chain[:, j + 1]).sum(-1))
        return torch.stack(out, dim=1)

    def reset(self) -> None:
        """A base-policy interface: the chain has no state between steps."""

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Evaluation: sample as the base policy does, with the fine-tuned steps."""
        obs = torch.as_tensor(check_obs(obs, self.obs_dim, "DPPO.act"), device=self.device)
        return self.sample_chain(obs, explore=False)[:, -1].clamp(-1, 1).cpu().numpy()

    def advantages(self, rollout: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """GAE(gamma, lambda) over the rollout's env steps: (advantages, returns), each (T,)."""
        cfg, r = self.cfg, rollout
        with torch.no_grad():
            values, next_values = self.value(r["obs"]), self.value(r["next_obs"])
        delta = r["reward"] + cfg.gamma * (1 - r["terminated"]) * next_values - values
        adv, running = torch.zeros_like(delta), torch.zeros(())
        for t in reversed(range(len(delta))):  # an episode's end (success or time-out) stops the sum
            running = delta[t] + cfg.gamma * cfg.gae_lambda * (1 - r["done"][t]) * running
            adv[t] = running
        return adv, adv + values

    def update(self, rollout: dict[str, torch.Tensor]) -> dict[str, float]:
        """PPO epochs over one rollout; the critic alone during the first ``critic_warmup_updates``."""
        cfg = self.cfg
        adv, returns = self.advantages(rollout)
        if cfg.normalize_advantages and len(adv) > 1:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        credit = cfg.gamma_denoising ** torch.arange(cfg.ft_denoising_steps - 1, -1, -1.0, device=self.device)
        with torch.no_grad():
            old_log_prob = self.log_prob(rollout["obs"], rollout["chain"])
        train_actor = self.num_updates >= cfg.critic_warmup_updates
        losses = {"critic_loss": [], "actor_loss": []}
        for _ in range(cfg.update_epochs):
            for rows in torch.randperm(len(adv)).split(cfg.minibatch_size):
                obs = rollout["obs"][rows]
                critic_loss = 0.5 * ((self.value(obs) - returns[rows]) ** 2).mean()
                check_finite("DPPO", "critic", critic_loss, self.num_updates)
                self.critic_opt.zero_grad(set_to_none=True)
                critic_loss.backward()
                nn.utils.clip_grad_norm_(self.critic.parameters(), cfg.max_grad_norm)
                self.critic_opt.step()
                losses["critic_loss"].append(critic_loss.item())
                if not train_actor:
                    continue
                ratio = (self.log_prob(obs, rollout["chain"][rows]) - old_log_prob[rows]).exp()  # (B, K')
                a = adv[rows, None] * credit  # A_t gamma_denoising^(K'-1-j)
                actor_loss = -torch.minimum(ratio * a, ratio.clamp(1 - cfg.clip_coef, 1 + cfg.clip_coef) * a).mean()
                check_finite("DPPO", "actor", actor_loss, self.num_updates)
                self.actor_opt.zero_grad(set_to_none=True)
                actor_loss.backward()
                nn.utils.clip_grad_norm_(self.actor.eps_net.parameters(), cfg.max_grad_norm)
                self.actor_opt.step()
                losses["actor_loss"].append(actor_loss.item())
        self.num_updates += 1
        return {k: float(np.mean(v)) for k, v in losses.items() if v}

    def state_dict(self) -> dict:
        return {"config": asdict(self.cfg), "num_updates": self.num_updates,
                **{name: getattr(self, name).state_dict() for name in self._modules()}}

    def load_state_dict(self, state: dict) -> None:
        for name in self._modules():
            getattr(self, name).load_state_dict(state[name])
        self.num_updates = state["num_updates"]

    @staticmethod
    def _modules() -> tuple[str, ...]:
        return ("actor", "critic", "actor_opt", "critic_opt")


def run(env, eval_env, base: DiffusionPolicy | Ensemble, dppo: DPPOConfig | None = None, cfg: RunConfig | None = None,
        resume: bool = True) -> tuple[list[dict], DPPO]:
    """Fine-tune ``base`` with DPPO on ``env``: records as :func:`uarrl.algorithm.learn` writes them.

    The records' ``base_action_fraction`` is 0 (the frozen base policy's action is never
    executed: the policy itself changes) and ``tau`` NaN (no threshold). Rollouts end at episode
    ends, where the run checkpoints after its update, so a resumed run repeats the same numbers.
    """
    cfg = cfg or RunConfig()
    seed_everything(cfg.seed)
    agent = DPPO(base, dppo)
    with checkpoint_lock(cfg.checkpoint_path):  # one run per checkpoint at a time
        ckpt, fingerprint, (step, episode, records, stats, wall_before) = start_or_resume(cfg, agent, None, None, resume,
                                                                                           base)
        started = time.perf_counter()
        next_checkpoint = (step // cfg.checkpoint_every + 1) * cfg.checkpoint_every

        def record(at_step: int) -> None:
            result = evaluate(eval_env, agent, episodes=cfg.eval_episodes, seed=cfg.seed)
            records.append({"step": at_step, **result, "base_action_fraction": 0.0, "tau": float("nan"),
                            "episodes": episode, **stats.summary(),
                            "wall_s": wall_before + time.perf_counter() - started})
            bar.set_postfix(success=result["success_rate"], refresh=False)

        bar = progress_bar(total=cfg.total_steps, initial=step, desc=cfg.progress_desc, disable=not cfg.progress,
                           mininterval=cfg.progress_mininterval, position=cfg.progress_position)

        def as_tensor(x) -> torch.Tensor:
            return torch.as_tensor(np.asarray(x, np.float32), device=agent.device)
        while step < cfg.total_steps:
            rollout = {k: [] for k in ("obs", "chain", "reward", "next_obs", "terminated", "done")}
            s, _ = env.reset(seed=episode_seed(cfg.seed, 0, episode))
            done = False
            while not (done and len(rollout["obs"]) >= agent.cfg.n_steps) and step < cfg.total_steps:
                if step % cfg.eval_every == 0:
                    record(step)
                    stats = TrainStats()
                chain = agent.sample_chain(as_tensor(s[None]))[0]  # a_{K'} ... a_0 of this env step
                s_next, r, terminated, truncated, _ = env.step(chain[-1].clamp(-1, 1).cpu().numpy())
                done = terminated or truncated
                for key, value in (("obs", s), ("chain", chain.cpu().numpy()), ("reward", r), ("next_obs", s_next),
                                   ("terminated", float(terminated)), ("done", float(done))):
                    rollout[key].append(value)
                step += 1
                stats.steps += 1
                bar.update()
                if done:
                    episode += 1
                    if step < cfg.total_steps and len(rollout["obs"]) < agent.cfg.n_steps:
                        s, _ = env.reset(seed=episode_seed(cfg.seed, 0, episode))
                else:
                    s = s_next
            if not done:  # the budget ran out mid-episode: the run ends here, without a final update
                break
            stats.add_losses(agent.update({k: as_tensor(np.stack(v)) for k, v in rollout.items()}))
            if ckpt is not None and step >= next_checkpoint:
                save_run(ckpt, fingerprint, step, episode, records, stats, agent, None,
                         wall_before + time.perf_counter() - started)
                next_checkpoint = (step // cfg.checkpoint_every + 1) * cfg.checkpoint_every
        if not records or records[-1]["step"] != step:
            record(step)
        bar.close()
        return records, agent
