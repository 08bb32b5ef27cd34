"""Eq. 5: execute the base action where the base policy is confident, else base + residual.

The combined action itself, ``a_c = clip(a_b + a_r, -1, 1)``, is the agent's
(:meth:`uarrl.agent.ResidualSAC.act`); the gate only decides which of a_b and a_c is executed.
"""

from __future__ import annotations

import numpy as np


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

    def describe(self, step: int) -> dict[str, float]:
        return {"tau": float(self.schedule(step))}

    def __repr__(self) -> str:
        return f"UncertaintyGate({type(self.metric).__name__}, {self.schedule!r})"
