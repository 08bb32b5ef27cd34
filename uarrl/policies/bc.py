"""Behaviour cloning: fit any base policy to demonstrations by minimising its own loss.

Feed-forward policies train on (s, a) pairs drawn uniformly from all rows. Recurrent ones
(``policy.seq_len`` set) train on windows of ``seq_len`` consecutive rows of one
demonstration; windows that would cross the end of a demonstration are skipped rather than
padded, so every window is real data (each step still lies in some window; only the last
``seq_len - 1`` steps of a demonstration never start one).

A policy whose class sets ``bc_ema_decay`` (the diffusion policy, as diffusion policies are
trained) keeps an exponential moving average of its weights, ``w_ema <- d w_ema + (1 - d) w``
after every step, and ends with those weights: the averaged weights denoise far more stably than
the last iterate. Callbacks see the averaged weights too.

An :class:`~uarrl.policies.Ensemble` trains all its members side by side, member i with
its own optimiser and its own minibatches (seed ``seed + i``), so that a callback sees the
whole ensemble after the same number of steps.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Callable

import numpy as np
import torch
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn

from uarrl.policies.base import BasePolicy
from uarrl.policies.ensemble import Ensemble
from uarrl.utils import progress_bar, require_finite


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


def _copy_parameters(source: torch.nn.Module, target: torch.nn.Module) -> None:
    """Parameters only: the observation normaliser (a buffer) stays the target's own."""
    with torch.no_grad():
        for p_source, p_target in zip(source.parameters(), target.parameters()):
            p_target.copy_(p_source)


@contextmanager
def _averaged_weights(learners):
    """Inside the block the members carry their moving-average weights; after it, their own."""
    saved = [(member, [p.detach().clone() for p in member.parameters()]) for member, _, _, ema, _ in learners if ema]
    for member, _, _, ema, _ in learners:
        if ema is not None:
            _copy_parameters(ema.module, member)
    try:
        yield
    finally:
        for member, params in saved:
            with torch.no_grad():
                for p, value in zip(member.parameters(), params):
                    p.copy_(value)


def train_bc(policy: BasePolicy, obs: np.ndarray, actions: np.ndarray, episode: np.ndarray | None = None,
             steps: int = 5000, batch_size: int | None = None, lr: float | None = None, seed: int = 0,
             progress: bool = True, callback: Callable[[int], None] | None = None,
             callback_every: int = 1000, ema_decay: float | None = None,
             lr_min: float | None = None) -> list[float]:
    """Minibatch Adam on ``policy.loss``; returns the loss curve (one value per step).

    ``episode`` (the demonstration index of each row) is needed by recurrent policies.
    ``batch_size``, ``lr`` and ``ema_decay`` default to each policy's own (``bc_batch_size``,
    ``bc_lr``, ``bc_ema_decay``; ``ema_decay=0`` turns the average off). With ``lr_min`` the learning rate
    follows a cosine from ``lr`` down to ``lr_min`` over the ``steps`` (as DPPO pre-trains).
    ``callback(step)`` runs every ``callback_every`` steps with the policy in eval mode,
    e.g. to evaluate rollouts. Random draws inside a loss (diffusion noise) come from
    torch's global generator, seeded with ``seed`` while training and restored afterwards (and
    around each callback), so one seed and one initialisation give one loss curve. For an
    ensemble the curve is the members' mean loss at each step.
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
    require_finite({"obs": obs, "actions": actions}, "train_bc")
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
        decay = ema_decay if ema_decay is not None else member.bc_ema_decay
        if decay is not None and not 0.0 <= decay <= 1.0:
            raise ValueError(f"train_bc: ema_decay must lie in [0, 1], got {decay}")
        ema = AveragedModel(member, multi_avg_fn=get_ema_multi_avg_fn(decay)) if decay else None
        schedule = None if lr_min is None else torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps, lr_min)
        learners.append((member, opt, minibatches(obs_t, act_t, starts, member.seq_len, size, seed + i), ema,
                         schedule))
    policy.set_normalizer(obs)
    losses = []
    forked = [device] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=forked):
        torch.manual_seed(seed)
        policy.train()
        for step in progress_bar(iterable=range(1, steps + 1), desc="behaviour cloning", disable=not progress,
                                 mininterval=5.0):
            step_losses = []
            for member, opt, batches, ema, schedule in learners:
                loss = member.loss(*next(batches))
                if not torch.isfinite(loss):
                    name = type(member).__name__
                    raise FloatingPointError(f"train_bc: {name} loss is {loss.item()} at step {step}")
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                if schedule is not None:
                    schedule.step()
                if ema is not None:
                    ema.update_parameters(member)
                step_losses.append(loss.item())
            losses.append(float(np.mean(step_losses)))
            if callback is not None and step % callback_every == 0:
                policy.eval()
                # the callback's own draws (or reseeding: in-process rollouts seed each episode) must not
                # change training's, or the policy would depend on how its evaluations run
                with _averaged_weights(learners), torch.random.fork_rng(devices=forked):
                    callback(step)
                policy.train()
        policy.eval()
        for member, _, _, ema, _ in learners:
            if ema is not None:
                _copy_parameters(ema.module, member)
    return losses
