"""Residual policy learning (Silver et al., 2018; Johannink et al., 2019) without a gate.

The residual acts at every step: the executed action is ``clip(a_b + a_r, -1, 1)``. Two
critics, chosen by ``SACConfig.critic_input``:

* ``"combined"``: Q(s, a_b + a_r), the paper's "Residual RL" baseline (its critic change,
  no uncertainty estimate);
* ``"residual"``: Q(s, a_r), the original formulation, which cannot see a stochastic base
  policy's action (the critic ablation of Sec. V-C).

Both are :class:`uarrl.agent.ResidualSAC`; the switch below keeps the residual always on.
"""

from __future__ import annotations

from uarrl.gating import UncertaintyGate
from uarrl.schedules import Constant


def switch() -> UncertaintyGate:
    """No gate: with tau = 0 no state counts as confident, so a_b + a_r is always executed."""
    return UncertaintyGate(None, Constant(0.0))
