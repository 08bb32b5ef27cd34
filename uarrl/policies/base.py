"""The interface every base policy pi_b shares, and its checkpoint format.

A base policy is a torch module that acts on batches of raw observations ``(B, obs_dim)``
with a stochastic sample ``a_b ~ pi_b(. | s)`` in [-1, 1]^act_dim, keeps its observation
normaliser as buffers (saved with it), and may be recurrent (``reset`` starts an episode).
It trains by minimising ``loss(obs, actions)`` (see :mod:`uarrl.policies.bc`): on pairs
``(B, obs_dim), (B, act_dim)``, or, for a recurrent policy (``seq_len`` set), on windows of
``seq_len`` consecutive steps of one demonstration, ``(B, seq_len, obs_dim), (B, seq_len, act_dim)``.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import torch
from torch import nn

from uarrl.io import atomic_torch_save, load_checkpoint
from uarrl.utils import check_obs


def weights_digest(module: nn.Module) -> str:
    """A short SHA-256 of a module's parameters and buffers (names, dtypes, values): equal for
    equal weights, whatever file they came from."""
    digest = hashlib.sha256()
    for name, tensor in module.state_dict().items():
        tensor = tensor.detach().cpu().reshape(-1).contiguous()
        digest.update(f"{name}:{tensor.dtype}:".encode())
        digest.update(tensor.view(torch.uint8).numpy().tobytes())
    return digest.hexdigest()[:16]


POLICY_CLASSES: dict[str, type] = {}  # class name -> class: every BasePolicy subclass, for loading checkpoints


class BasePolicy(nn.Module):
    seq_len: int | None = None  # recurrent policies: length of the training windows
    bc_lr, bc_batch_size = 1e-3, 256  # behaviour-cloning defaults; subclasses use their paper's
    bc_ema_decay: float | None = None  # train_bc keeps a moving average of the weights when set

    def __init__(self, obs_dim: int, act_dim: int):
        super().__init__()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.register_buffer("obs_mean", torch.zeros(obs_dim))
        self.register_buffer("obs_std", torch.ones(obs_dim))

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        POLICY_CLASSES[cls.__name__] = cls  # a checkpoint names its class; load_policy finds it here

    def init_kwargs(self) -> dict:
        """Constructor arguments, so :func:`load_policy` can rebuild the module."""
        raise NotImplementedError

    @classmethod
    def from_init_kwargs(cls, init_kwargs: dict) -> "BasePolicy":
        """Rebuild an untrained module from :meth:`init_kwargs` (an ensemble rebuilds its members)."""
        return cls(**init_kwargs)

    def set_normalizer(self, obs: np.ndarray) -> None:
        obs = torch.as_tensor(obs, dtype=torch.float32)
        self.obs_mean.copy_(obs.mean(0))
        self.obs_std.copy_(obs.std(0).clamp_min(1e-6))

    def normalize(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.obs_mean) / self.obs_std

    def reset(self) -> None:
        """Start a new episode (recurrent policies clear their state)."""

    def loss(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def sample(self, obs: torch.Tensor) -> torch.Tensor:
        """``a_b ~ pi_b(. | s)`` for a tensor of raw observations on the policy's device."""
        raise NotImplementedError

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = check_obs(obs, self.obs_dim, type(self).__name__)
        device = self.obs_mean.device
        return self.sample(torch.as_tensor(obs, device=device)).clamp(-1, 1).cpu().numpy()

    def save(self, path: str | Path, **metadata) -> None:
        """Write the policy with its metadata (task, dataset hash, training config, ...)."""
        atomic_torch_save(
            {
                "kind": "BasePolicy",
                "class": type(self).__name__,
                "init_kwargs": self.init_kwargs(),
                "state_dict": self.state_dict(),
                "metadata": dict(metadata, obs_dim=self.obs_dim, act_dim=self.act_dim),
            },
            path,
        )


def load_policy(path: str | Path, obs_dim: int | None = None, act_dim: int | None = None,
                task: str | None = None) -> BasePolicy:
    """Load a saved base policy; a checkpoint for another task or other dims fails clearly."""
    state = load_checkpoint(path, expected_kind="BasePolicy")
    meta = state["metadata"]
    for name, want in (("obs_dim", obs_dim), ("act_dim", act_dim), ("task", task)):
        if want is not None and meta.get(name) != want:
            raise ValueError(f"base policy {path} has {name}={meta.get(name)!r}, expected {want!r}")
    policy = build_policy(state["class"], state["init_kwargs"])
    policy.load_state_dict(state["state_dict"])
    policy.metadata = meta
    return policy.eval()


def build_policy(class_name: str, init_kwargs: dict) -> BasePolicy:
    """An untrained policy of a registered class, e.g. from a checkpoint's class and kwargs."""
    if class_name not in POLICY_CLASSES:
        raise ValueError(f"unknown base policy class {class_name!r}; known: {sorted(POLICY_CLASSES)}")
    return POLICY_CLASSES[class_name].from_init_kwargs(init_kwargs)
