"""Network building blocks shared by the base policies and the learners: MLPs, a critic ensemble's values,
and the one check that stops a run at a NaN/inf loss."""

from __future__ import annotations

import torch
from torch import nn

ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh}


def mlp(in_dim: int, hidden: tuple[int, ...], layer_norm: bool, out_dim: int | None = None,
        activation: str = "relu", dropout: float = 0.0) -> nn.Sequential:
    """Linear-(LayerNorm)-activation(-Dropout) blocks, then a linear output layer if ``out_dim`` is given."""
    layers, d = [], in_dim
    for h in hidden:
        layers += [nn.Linear(d, h)] + ([nn.LayerNorm(h)] if layer_norm else []) + [ACTIVATIONS[activation]()]
        layers += [nn.Dropout(dropout)] if dropout else []
        d = h
    if out_dim is not None:
        layers.append(nn.Linear(d, out_dim))
    return nn.Sequential(*layers)


def q_values(critics: nn.ModuleList, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """``(num_critics, B)`` values of Q_i(s, action)."""
    x = torch.cat([obs, action], dim=-1)
    return torch.stack([q(x).squeeze(-1) for q in critics])


def check_finite(agent: str, name: str, loss: torch.Tensor, update: int) -> None:
    """One clear error for a NaN/inf loss instead of silently diverging weights."""
    if not torch.isfinite(loss):
        raise FloatingPointError(
            f"{agent}: {name} loss is {loss.item()} at update {update}; "
            "look for NaN/inf in rewards or observations, or lower the learning rates"
        )
