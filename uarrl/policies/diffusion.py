"""A DDPM diffusion policy over single actions, as DPPO's pretrained policies.

Sampling starts from ``a_K ~ N(0, I)`` and runs ``K = 20`` reverse steps
``a_{k-1} ~ N(mu_k, sigma_k^2 I)``, k = K-1 ... 0 (0-based, as DPPO counts). Each step asks
the noise-prediction MLP ``eps(a_k, k, s)`` for the noise in ``a_k``, turns it into a
prediction of the clean action, clips that to [-1, 1] (DPPO's ``denoised_clip_value``), and
takes the Gaussian posterior ``q(a_{k-1} | a_k, a_0)`` around it. The last step has
sigma = 0, so the returned action is a clipped clean-action prediction, inside [-1, 1].
Training is the usual epsilon-prediction loss at a uniformly drawn step.

Actions need no normaliser (they already lie in [-1, 1]); observations use the base
policy's. The schedule is the cosine one of Nichol & Dhariwal (2021), as in DPPO.
:meth:`reverse_step` exposes each step's Gaussian, for log-probabilities of a chain.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from uarrl.networks import mlp
from uarrl.policies.base import BasePolicy


def cosine_beta_schedule(steps: int, s: float = 0.008) -> torch.Tensor:
    """beta_k with cumulative signal ``abar_k ~ cos^2((k / K + s) / (1 + s) * pi / 2)``."""
    t = torch.linspace(0, 1, steps + 1, dtype=torch.float64)
    abar = torch.cos((t + s) / (1 + s) * math.pi / 2) ** 2
    return (1 - abar[1:] / abar[:-1]).clamp(max=0.999)  # the clip keeps the last step finite


def step_embedding(k: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal features of the integer denoising step, as transformer positions."""
    freqs = torch.exp(-math.log(10_000) * torch.arange(dim // 2, device=k.device) / (dim // 2 - 1))
    angles = k.float()[:, None] * freqs
    return torch.cat([angles.sin(), angles.cos()], dim=-1)


class DiffusionPolicy(BasePolicy):
    bc_lr, bc_batch_size = 1e-4, 256  # DPPO's pretraining
    bc_ema_decay = 0.999  # diffusion policies are evaluated with averaged weights (DPPO, Chi et al.)

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: tuple[int, ...] = (512, 512, 512),
                 denoising_steps: int = 20, step_dim: int = 16):
        super().__init__(obs_dim, act_dim)
        if step_dim < 4 or step_dim % 2:
            raise ValueError(f"DiffusionPolicy: step_dim must be even and >= 4, got {step_dim}")
        self.hidden_sizes, self.denoising_steps, self.step_dim = tuple(hidden_sizes), denoising_steps, step_dim
        self.eps_net = mlp(act_dim + step_dim + obs_dim, self.hidden_sizes, layer_norm=False, out_dim=act_dim)
        betas = cosine_beta_schedule(denoising_steps)
        abar = torch.cumprod(1 - betas, dim=0)
        abar_prev = torch.cat([torch.ones(1, dtype=abar.dtype), abar[:-1]])
        # The posterior q(a_{k-1} | a_k, a_0) = N(c0_k a_0 + ck_k a_k, sigma_k^2); sigma_0 = 0.
        schedule = {
            "abar": abar,
            "coef_clean": betas * abar_prev.sqrt() / (1 - abar),
            "coef_noisy": (1 - abar_prev) * (1 - betas).sqrt() / (1 - abar),
            "posterior_std": (betas * (1 - abar_prev) / (1 - abar)).sqrt(),
        }
        for name, value in schedule.items():  # derived from denoising_steps, so not saved
            self.register_buffer(name, value.float(), persistent=False)

    def init_kwargs(self) -> dict:
        return dict(obs_dim=self.obs_dim, act_dim=self.act_dim, hidden_sizes=self.hidden_sizes,
                    denoising_steps=self.denoising_steps, step_dim=self.step_dim)

    def predict_noise(self, obs: torch.Tensor, noisy: torch.Tensor, k: torch.Tensor) -> torch.Tensor:
        """eps(a_k, k, s) for raw observations and a step index per row."""
        return self.eps_net(torch.cat([noisy, step_embedding(k, self.step_dim), self.normalize(obs)], dim=-1))

    def loss(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        k = torch.randint(self.denoising_steps, (len(actions),), device=actions.device)
        noise = torch.randn_like(actions)
        abar = self.abar[k, None]
        noisy = abar.sqrt() * actions + (1 - abar).sqrt() * noise
        return F.mse_loss(self.predict_noise(obs, noisy, k), noise)

    def reverse_step(self, obs: torch.Tensor, noisy: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and standard deviation of the Gaussian ``p(a_{k-1} | a_k, s)``, each (B, act_dim)."""
        eps = self.predict_noise(obs, noisy, torch.full((len(noisy),), k, device=noisy.device))
        clean = ((noisy - (1 - self.abar[k]).sqrt() * eps) / self.abar[k].sqrt()).clamp(-1, 1)
        mean = self.coef_clean[k] * clean + self.coef_noisy[k] * noisy
        return mean, self.posterior_std[k].expand_as(mean)

    def denoising_chain(self, obs: torch.Tensor) -> torch.Tensor:
        """The whole reverse chain ``a_K, ..., a_0`` as (B, K + 1, act_dim); a_0 is the action."""
        noisy = torch.randn(len(obs), self.act_dim, device=obs.device)
        chain = [noisy]
        for k in reversed(range(self.denoising_steps)):
            mean, std = self.reverse_step(obs, noisy, k)
            noisy = mean + std * torch.randn_like(mean)
            chain.append(noisy)
        return torch.stack(chain, dim=1)

    def sample(self, obs: torch.Tensor) -> torch.Tensor:
        return self.denoising_chain(obs)[:, -1]
