"""Threshold schedules: tau as a function of the environment step.

``ExponentialDecay`` is Eq. 6, ``tau = U * exp(-step / decay_rate)``; with ``minimum > 0`` it
is the paper's "decay to a minimum" ablation (tau never goes below ``minimum``).
``Constant`` keeps ``tau = U`` (the "constant threshold" ablation). ``Progressive`` is Policy
Decorator's progressive exploration, ``min(step / H, 1)``: the probability of applying the
residual, not a threshold on uncertainty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uarrl.utils import check_number


@dataclass(frozen=True)
class ExponentialDecay:
    U: float
    decay_rate: float
    minimum: float = 0.0

    def __post_init__(self):
        check_number(self, "U", "[0, inf)")  # a NaN or negative U would open the gate everywhere
        check_number(self, "decay_rate", "(0, inf)")
        check_number(self, "minimum", f"[0, {self.U}]")

    def __call__(self, step: int) -> float:
        return max(self.U * math.exp(-step / self.decay_rate), self.minimum)  # Eq. 6


@dataclass(frozen=True)
class Constant:
    U: float

    def __post_init__(self):
        check_number(self, "U", "[0, inf)")

    def __call__(self, step: int) -> float:
        return self.U


@dataclass(frozen=True)
class Progressive:
    H: float

    def __post_init__(self):
        check_number(self, "H", "(0, inf)")

    def __call__(self, step: int) -> float:
        return min(step / self.H, 1.0)


SCHEDULES = {"exponential": ExponentialDecay, "constant": Constant, "progressive": Progressive}


def make_schedule(name: str, **kwargs):
    """Build a schedule from a params file: ``make_schedule("exponential", U=0.3, decay_rate=2e5)``."""
    if name not in SCHEDULES:
        raise ValueError(f"unknown schedule {name!r}; choose one of {sorted(SCHEDULES)}")
    try:
        return SCHEDULES[name](**kwargs)
    except TypeError as err:
        raise ValueError(f"bad parameters for schedule {name!r}: {err}") from err
