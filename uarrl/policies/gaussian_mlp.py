"""A stochastic MLP behaviour-cloning policy: pi_b(a | s) = N(mu(s), diag sigma(s)^2).

Trained by maximum likelihood on demonstrations, it learns both where to go and how noisy
the demonstrators were there, so its samples are stochastic like a GMM or diffusion policy.
"""

from __future__ import annotations

import torch

from uarrl.networks import mlp
from uarrl.policies.base import BasePolicy


class GaussianMLPPolicy(BasePolicy):
    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: tuple[int, ...] = (64, 64),
                 min_std: float = 1e-3):
        super().__init__(obs_dim, act_dim)
        self.hidden_sizes, self.min_std = tuple(hidden_sizes), min_std
        self.net = mlp(obs_dim, self.hidden_sizes, layer_norm=False, out_dim=2 * act_dim)

    def init_kwargs(self) -> dict:
        return dict(obs_dim=self.obs_dim, act_dim=self.act_dim, hidden_sizes=self.hidden_sizes,
                    min_std=self.min_std)

    def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
        mean, pre_std = self.net(self.normalize(obs)).chunk(2, dim=-1)
        return torch.distributions.Normal(mean, torch.nn.functional.softplus(pre_std) + self.min_std)

    def loss(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return -self.distribution(obs).log_prob(actions).sum(-1).mean()

    def sample(self, obs: torch.Tensor) -> torch.Tensor:
        return self.distribution(obs).sample()
