"""A deterministic MLP behaviour-cloning policy: a_b = tanh(f(s)), fitted by mean squared error.

Defaults follow robomimic's plain BC (hidden (1024, 1024), learning rate 1e-4, batch 100).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from uarrl.networks import mlp
from uarrl.policies.base import BasePolicy


class MLPPolicy(BasePolicy):
    bc_lr, bc_batch_size = 1e-4, 100

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: tuple[int, ...] = (1024, 1024)):
        super().__init__(obs_dim, act_dim)
        self.hidden_sizes = tuple(hidden_sizes)
        self.net = mlp(obs_dim, self.hidden_sizes, layer_norm=False, out_dim=act_dim)

    def init_kwargs(self) -> dict:
        return dict(obs_dim=self.obs_dim, act_dim=self.act_dim, hidden_sizes=self.hidden_sizes)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(self.normalize(obs)))

    def loss(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return F.mse_loss(self(obs), actions)

    def sample(self, obs: torch.Tensor) -> torch.Tensor:
        return self(obs)  # deterministic: the "sample" is the prediction itself
