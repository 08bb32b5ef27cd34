"""Behaviour cloning: fit any base policy to demonstrations by minimising its own loss.

Feed-forward policies train on (s, a) pairs drawn uniformly from all rows. Recurrent ones
(``policy.seq_len`` set) train on windows of ``seq_len`` consecutive rows of one
demonstration; windows that would cross the end of a demonstration are skipped rather than
padded, so every window is real data (each step still lies in some window; only the last
``seq_len - 1`` steps of a demonstration never start one).

An :class:`~uarrl.policies.Ensemble` trains all its members side by side, member i with
its own optimiser and its own minibatches (seed ``seed + i``), so that a callback sees the
whole ensemble after the same number of steps.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import torch

from uarrl.policies.base import BasePolicy
from uarrl.policies.ensemble import Ensemble
from uarrl.utils import progress_bar


def sequence_starts(episode: np.ndarray, seq_len: int) -> np.ndarray:
    """First rows of all windows of ``seq_len`` consecutive rows that lie inside one episode."""
    bounds = np.concatenate([[0], np.flatnonzero(np.diff(episode)) + 1, [len(episode)]])
    if len(bounds) - 1 != len(np.unique(episode)):
        raise ValueError("train_bc: the rows of each episode must be consecutive")
    lengths = np.diff(bounds)
    if lengths.min() < seq_len:
        short = episode[bounds[np.argmin(lengths)]]
        raise ValueError(f"train_bc: episode {short} has {lengths.min()} steps, fewer than seq_len={seq_len}")
    return np.concatenate([np.arange(a, b - seq_len + 1) for a, b in zip(bounds[:-1], bounds[1:])])


def minibatches(obs: torch.Tensor, actions: torch.Tensor, starts: torch.Tensor, seq_len: int | None,
                batch_size: int, seed: int):
    """Endless seeded minibatches: rows ``(B, D)``, or windows ``(B, seq_len, D)`` from ``starts``."""
    gen = torch.Generator(obs.device).manual_seed(seed)
    while True:
        idx = starts[torch.randint(len(starts), (batch_size,), generator=gen, device=obs.device)]
        if seq_len is not None:
            idx = idx[:, None] + torch.arange(seq_len, device=obs.device)
        yield obs[idx], actions[idx]


def train_bc(policy: BasePolicy, obs: np.ndarray, actions: np.ndarray, episode: np.ndarray | None = None,
             steps: int = 5000, batch_size: int | None = None, lr: float | None = None, seed: int = 0,
             progress: bool = True, callback: Callable[[int], None] | None = None,
             callback_every: int = 1000) -> list[float]:
    """Minibatch Adam on ``policy.loss``; returns the loss curve (one value per step).

    ``episode`` (the demonstration index of each row) is needed by recurrent policies.
    ``batch_size`` and ``lr`` default to each policy's own (``bc_batch_size``, ``bc_lr``).
    ``callback(step)`` runs every ``callback_every`` steps with the policy in eval mode,
    e.g. to evaluate rollouts. Random draws inside a loss (diffusion noise) come from
    torch's global generator, seeded with ``seed`` while training and restored afterwards,
    so one seed and one initialisation give one loss curve. For an ensemble the curve is
    the members' mean loss at each step.
    """
    obs = np.asarray(obs, np.float32)
    actions = np.asarray(actions, np.float32)
    if obs.ndim != 2 or actions.ndim != 2 or len(obs) == 0 or len(obs) != len(actions):
        raise ValueError(
            f"train_bc needs non-empty (N, D) obs and actions of equal N; got {obs.shape} and {actions.shape}"
        )
    if obs.shape[1] != policy.obs_dim or actions.shape[1] != policy.act_dim:
        raise ValueError(
            f"train_bc: data dims (obs {obs.shape[1]}, act {actions.shape[1]}) do not match the "
            f"policy's ({policy.obs_dim}, {policy.act_dim})"
        )
    if episode is not None and np.shape(episode) != (len(obs),):
        raise ValueError(f"train_bc: episode must have shape ({len(obs)},), got {np.shape(episode)}")
    if callback_every < 1:
        raise ValueError(f"train_bc: callback_every must be >= 1, got {callback_every}")
    members = list(policy.members) if isinstance(policy, Ensemble) else [policy]
    device = policy.obs_mean.device
    obs_t, act_t = torch.as_tensor(obs, device=device), torch.as_tensor(actions, device=device)
    learners = []
    for i, member in enumerate(members):
        if member.seq_len is None:
            starts = torch.arange(len(obs), device=device)
        elif episode is None:
            raise ValueError(f"train_bc: {type(member).__name__} is recurrent; pass episode (the demo of each row)")
        else:
            starts = torch.as_tensor(sequence_starts(np.asarray(episode), member.seq_len), device=device)
        size = batch_size if batch_size is not None else member.bc_batch_size
        opt = torch.optim.Adam(member.parameters(), lr=lr if lr is not None else member.bc_lr)
        learners.append((member, opt, minibatches(obs_t, act_t, starts, member.seq_len, size, seed + i)))
    policy.set_normalizer(obs)
    losses = []
    with torch.random.fork_rng(devices=[device] if device.type == "cuda" else []):
        torch.manual_seed(seed)
        policy.train()
        for step in progress_bar(iterable=range(1, steps + 1), desc="behaviour cloning", disable=not progress,
                                 mininterval=5.0):
            step_losses = []
            for member, opt, batches in learners:
                loss = member.loss(*next(batches))
                if not torch.isfinite(loss):
                    name = type(member).__name__
                    raise FloatingPointError(f"train_bc: {name} loss is {loss.item()} at step {step}")
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                step_losses.append(loss.item())
            losses.append(float(np.mean(step_losses)))
            if callback is not None and step % callback_every == 0:
                policy.eval()
                callback(step)
                policy.train()
        policy.eval()
    return losses
