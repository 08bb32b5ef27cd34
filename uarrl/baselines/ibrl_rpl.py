"""IBRL-RPL: IBRL's proposal selection with a residual actor (the paper's Sec. V-B baseline).

No public code defines this method, so here is the definition used in this project. It is
:mod:`uarrl.baselines.ibrl` with one change, the learner's proposal:

* proposals at s: the base action a_b ~ pi_b(s) and the residual proposal
  ``a_b + a_r = clip(a_b + pi_r(s), -1, 1)``, where pi_r is a deterministic tanh actor whose
  output layer starts at zero (so both proposals start equal), plus exploration noise when acting;
* one is executed with probability softmax(beta * Q(s, .)), beta = 10 (argmax in evaluation);
* the critic scores the executed (combined) action, Q(s, a_c), as the paper's critic does, and
  the bootstrap target chooses between a'_b and ``clip(a'_b + pi_r'(s') + eps)`` in the same way;
* the actor maximises ``mean_i Q_i(s, clip(a_b + pi_r(s)))`` (TD3 through the combined action).

Everything else (5 critics, min over a random 2, LayerNorm, actor dropout 0.5, learning rates,
1-step returns) is IBRL's as implemented there.
"""

from __future__ import annotations

from dataclasses import replace

from uarrl.baselines.ibrl import IBRL, IBRLConfig


def make_agent(obs_dim: int, act_dim: int, config: IBRLConfig) -> IBRL:
    """IBRL with the residual actor (``config.residual`` set); every other setting is ``config``'s."""
    return IBRL(obs_dim, act_dim, replace(config, residual=True))
