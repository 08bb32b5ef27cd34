"""Eq. 5: execute the base action where the base policy is confident, else base + residual.

The combined action itself, ``a_c = clip(a_b + a_r, -1, 1)``, is the agent's
(:meth:`uarrl.agent.ResidualSAC.act`); the gate only decides which of a_b and a_c is executed.
"""

from __future__ import annotations

import numpy as np
import torch

from uarrl.uncertainty import DistanceToData


class UncertaintyGate:
    """Eq. 5 as the switch of :func:`uarrl.algorithm.learn`: the residual acts where U(s) >= tau(step).

    ``metric`` maps observations ``(B, obs_dim)`` to U (Eq. 3 or 4); ``metric=None`` counts
    every state as uncertain, so the residual always acts (residual RL without a gate).
    ``schedule(step) -> tau`` is Eq. 6 or an ablation's threshold.
    """

    def __init__(self, metric, schedule):
        self.metric, self.schedule = metric, schedule

    def reset(self, seed: int) -> None:
        if self.metric is not None:
            self.metric.reset()  # a metric over recurrent policies starts the episode afresh

    def __call__(self, obs: np.ndarray, step: int) -> bool:
        if self.metric is None:
            return True
        u = np.asarray(self.metric(obs[None]))
        if np.isnan(u).any():
            raise ValueError("UncertaintyGate: uncertainty is NaN")
        return not bool(u[0] < self.schedule(step))  # Eq. 5: base only if U(s) < tau

    def uncertainty(self, obs: np.ndarray) -> float:
        """U(s) of one state, stored with each transition for gated updates (SACConfig.gated_target /
        gated_actor); 0 without a metric, where the residual acts everywhere. The metric must be a function of
        the state alone (distance to data): an ensemble's variance draws its members' samples in their
        recurrent context, which a second query per step would advance."""
        if self.metric is None:
            return 0.0
        if not isinstance(self.metric, DistanceToData):
            raise ValueError(f"UncertaintyGate: gated updates need a metric of the state alone (DistanceToData), "
                             f"got {type(self.metric).__name__}")
        return float(np.asarray(self.metric(obs[None]))[0])

    def replayed(self, batch: dict[str, torch.Tensor], step: int) -> dict[str, torch.Tensor]:
        """Eq. 5 on a replayed batch at tau(step): ``acts`` and ``next_acts``, 1.0 where the residual would act
        now at s and at s', from the U stored with each transition."""
        if self.metric is None:
            ones = torch.ones_like(batch["u"])
            return {"acts": ones, "next_acts": ones}
        tau = self.schedule(step)
        return {"acts": (batch["u"] >= tau).float(), "next_acts": (batch["next_u"] >= tau).float()}

    def describe(self, step: int) -> dict[str, float]:
        return {"tau": float(self.schedule(step))}

    def __repr__(self) -> str:
        return f"UncertaintyGate({type(self.metric).__name__}, {self.schedule!r})"
