"""Behaviour cloning: fit any base policy to demonstrations by minimising its own loss."""

from __future__ import annotations

import numpy as np
import torch

from uarrl.policies.base import BasePolicy
from uarrl.utils import progress_bar


def train_bc(policy: BasePolicy, obs: np.ndarray, actions: np.ndarray, steps: int = 5000,
             batch_size: int = 256, lr: float = 1e-3, seed: int = 0, progress: bool = True) -> list[float]:
    """Minibatch Adam on ``policy.loss``; returns the loss curve (one value per step)."""
    obs = np.asarray(obs, np.float32)
    actions = np.asarray(actions, np.float32)
    if len(obs) == 0 or len(obs) != len(actions):
        raise ValueError(f"train_bc needs equal, non-empty obs and actions; got {len(obs)} and {len(actions)}")
    if obs.shape[1] != policy.obs_dim or actions.shape[1] != policy.act_dim:
        raise ValueError(
            f"train_bc: data dims (obs {obs.shape[1]}, act {actions.shape[1]}) do not match the "
            f"policy's ({policy.obs_dim}, {policy.act_dim})"
        )
    policy.set_normalizer(obs)
    gen = torch.Generator().manual_seed(seed)
    obs_t, act_t = torch.as_tensor(obs), torch.as_tensor(actions)
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    policy.train()
    losses = []
    for _ in progress_bar(iterable=range(steps), desc="behaviour cloning", disable=not progress, mininterval=5.0):
        idx = torch.randint(len(obs_t), (batch_size,), generator=gen)
        loss = policy.loss(obs_t[idx], act_t[idx])
        if not torch.isfinite(loss):
            raise FloatingPointError(f"train_bc: loss is {loss.item()} at step {len(losses)}")
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    policy.eval()
    return losses
