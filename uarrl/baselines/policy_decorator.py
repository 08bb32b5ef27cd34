"""Policy Decorator (Yuan et al., "Policy Decorator: Model-Agnostic Online Refinement for Large
Policy Model", 2024), with the settings the paper's Appendix D sweeps.

* Bounded residual: the executed action is ``a_b + alpha * a_r`` with a_r a tanh-Gaussian SAC
  residual in [-1, 1] (:class:`uarrl.agent.ResidualSAC`; alpha is ``SACConfig.residual_scale``, the
  residual's bound by one name for every method), clipped to the action box; the critic scores that
  summed action (``critic_input="combined"``).
* Progressive exploration: during training the residual is applied with probability
  ``min(step / H, 1)`` and otherwise the base action alone is executed
  (:class:`ProgressiveExploration`, the switch of :func:`uarrl.algorithm.learn`).
* Evaluation: Policy Decorator's code evaluates with the residual always on; the runner records
  that as ``learner_success_rate`` and ``learner_return_mean`` (on Franka Kitchen also
  ``learner_score``, the normalized reward) and, as every method here is evaluated, the success rate
  under the same switch as in training (``success_rate``, the figures' curves).

Appendix D's grid (alpha and H per task) is in ``params/05_residual_rl.yaml`` (``policy_decorator``).
"""

from __future__ import annotations

import math
import numpy as np

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.schedules import Progressive


class ProgressiveExploration:
    """The residual acts with probability min(step / H, 1); the coin of each episode is seeded."""

    def __init__(self, H: float):
        self.schedule = Progressive(H)
        self.rng = np.random.default_rng(0)

    def reset(self, seed: int) -> None:
        # seeded per episode, so a resumed run draws the same coins as an uninterrupted one
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: np.ndarray, step: int) -> bool:
        return bool(self.rng.random() < self.schedule(step))

    def describe(self, step: int) -> dict[str, float]:
        return {"tau": math.nan, "residual_probability": self.schedule(step)}

    def __repr__(self) -> str:
        return f"ProgressiveExploration(H={self.schedule.H})"


def make_agent(obs_dim: int, act_dim: int, sac: SACConfig) -> ResidualSAC:
    """A SAC residual bounded by alpha = ``sac.residual_scale``, with its critic on the summed action."""
    if not 0 < sac.residual_scale <= 1:
        raise ValueError(f"Policy Decorator: the residual bound alpha (residual_scale) must be in (0, 1], "
                         f"got {sac.residual_scale}")
    if sac.critic_input != "combined":
        raise ValueError(f"Policy Decorator's critic scores the summed action: critic_input must be 'combined', "
                         f"got {sac.critic_input!r}")
    return ResidualSAC(obs_dim, act_dim, sac)
