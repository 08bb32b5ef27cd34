"""An ensemble of N base policies of any kind, the members of ensemble variance (Eq. 4).

It acts with member 0, as the paper's authors executed member 0, and :meth:`act_all`
draws one action from every member. The members live in one module, so one checkpoint
holds them all and :func:`~uarrl.policies.load_policy` rebuilds the whole ensemble.

Its uncertainty is ``EnsembleVariance(ensemble.members)``, which keeps its own copies of
the members, so acting with the ensemble and measuring Eq. 4 each advance their own
recurrent state once per environment step.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn

from uarrl.policies.base import BasePolicy, build_policy


class Ensemble(BasePolicy):
    def __init__(self, members: Sequence[BasePolicy]):
        members = list(members)
        if not members or not all(isinstance(m, BasePolicy) and not isinstance(m, Ensemble) for m in members):
            raise TypeError(f"Ensemble needs one or more base policies (not ensembles), got {members!r}")
        dims = {(m.obs_dim, m.act_dim) for m in members}
        if len(dims) != 1:
            raise ValueError(f"Ensemble members disagree on (obs_dim, act_dim): {sorted(dims)}")
        super().__init__(*dims.pop())
        self.members = nn.ModuleList(members)

    def init_kwargs(self) -> dict:
        return {"members": [{"class": type(m).__name__, "init_kwargs": m.init_kwargs()} for m in self.members]}

    @classmethod
    def from_init_kwargs(cls, init_kwargs: dict) -> "Ensemble":
        return cls([build_policy(m["class"], m["init_kwargs"]) for m in init_kwargs["members"]])

    def set_normalizer(self, obs: np.ndarray) -> None:
        super().set_normalizer(obs)
        for member in self.members:
            member.set_normalizer(obs)

    def reset(self) -> None:
        for member in self.members:
            member.reset()

    def sample(self, obs: torch.Tensor) -> torch.Tensor:
        return self.members[0].sample(obs)

    def act_all(self, obs: np.ndarray) -> np.ndarray:
        """One action from every member, ``(N, B, act_dim)``: the input of Eq. 4."""
        return np.stack([member.act(obs) for member in self.members])
