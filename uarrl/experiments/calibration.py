"""Choosing the initial threshold U (Eq. 6) per task from the base policy's own rollouts.

The gate (Eq. 5) trusts the base action where ``U(s) < tau``; it helps only if the
uncertainty is higher where the base policy fails. So the calibration plays the base policy,
measures U at every visited state, and asks two things:

* **separation**: the AUROC of U for telling states of failed episodes from states of
  successful ones (1: perfect, 0.5: U carries no information about failure), per state and
  per episode (the episode's mean U);
* **U**: a quantile of U over the states of *successful* episodes, so that at the start
  (tau = U) the residual explores on the least familiar ``1 - quantile`` of the states where
  the base policy does well and on anything less familiar than that.

The paper's U table is beside ours in :data:`PAPER_U`; its distance values are in the units
of the authors' code (squared distance over the number of dataset rows), so
``DistanceToData(variant="authors")`` gives the comparable numbers.
"""

from __future__ import annotations

import numpy as np
import torch

from uarrl.evaluation import auroc
from uarrl.policies import Ensemble
from uarrl.uncertainty import DistanceToData, EnsembleVariance

# Table 3 of the paper: (task, base kind, metric) -> (U, decay rate in env steps)
PAPER_U = {
    ("lift", "gmm", "distance"): (1e-6, 200_000),
    ("can", "gmm", "distance"): (2e-5, 75_000),
    ("square", "gmm", "distance"): (5e-5, 150_000),
    ("can", "diffusion", "distance"): (4.5e-5, 400_000),
    ("square", "diffusion", "distance"): (4.5e-5, 1_000_000),
    ("can", "diffusion", "ensemble"): (0.2, 500_000),
    ("square", "diffusion", "ensemble"): (0.4, 750_000),
    ("kitchen-complete", "diffusion", "distance"): (2.5e-3, 200_000),
    ("kitchen-complete", "diffusion", "ensemble"): (0.5, 200_000),
}
METRICS = ("distance", "distance-authors", "ensemble", "ensemble-std")


def make_metric(name: str, policy, train_obs: np.ndarray, device: str = "auto"):
    """The uncertainty metric ``name`` for a base policy trained on ``train_obs``.

    ``distance``: Eq. 3 on normalised states; ``distance-authors``: the authors' variant;
    ``ensemble``: Eq. 4 over the members of an :class:`Ensemble`; ``ensemble-std``: the
    authors' standard-deviation version of it.
    """
    if name in ("distance", "distance-authors"):
        return DistanceToData(train_obs, variant="eq3" if name == "distance" else "authors", device=device)
    if name in ("ensemble", "ensemble-std"):
        if not isinstance(policy, Ensemble):
            raise ValueError(f"metric {name!r} needs an ensemble base policy, got {type(policy).__name__}")
        return EnsembleVariance(policy.members, statistic="variance" if name == "ensemble" else "std")
    raise ValueError(f"unknown uncertainty metric {name!r}; choose from {METRICS}")


def along_episodes(metric, episodes_obs: list[np.ndarray], seed: int = 0) -> list[np.ndarray]:
    """U(s) at every visited state of each episode (the states batched per episode).

    Batching an episode is exact for memoryless metrics; an ensemble of recurrent members
    would need the states in order, one step at a time, so it is refused here.
    """
    if isinstance(metric, EnsembleVariance) and any(p.seq_len is not None for p in metric.policies):
        raise ValueError("along_episodes: ensemble variance of recurrent members must be measured during rollouts")
    with torch.random.fork_rng():
        torch.manual_seed(seed)  # ensemble members sample their actions
        return [np.asarray(metric(obs), dtype=np.float64) for obs in episodes_obs]


def separation(uncertainty: list[np.ndarray], success: list[bool]) -> dict[str, float]:
    """AUROC of U for failure: over all states, and over episodes by their mean U."""
    success = np.asarray(success, dtype=bool)
    failed = [u for u, s in zip(uncertainty, success) if not s]
    succeeded = [u for u, s in zip(uncertainty, success) if s]
    if not failed or not succeeded:
        return {"auroc_states": float("nan"), "auroc_episodes": float("nan")}
    return {
        "auroc_states": auroc(np.concatenate(failed), np.concatenate(succeeded)),
        "auroc_episodes": auroc([u.mean() for u in failed], [u.mean() for u in succeeded]),
    }


def threshold_from_rollouts(uncertainty: list[np.ndarray], success: list[bool], quantile: float) -> float:
    """U: the ``quantile`` of U over states of successful episodes (all states if none succeeded)."""
    if not 0.0 <= quantile <= 1.0:
        raise ValueError(f"quantile must lie in [0, 1], got {quantile}")
    chosen = [u for u, s in zip(uncertainty, success) if s] or list(uncertainty)
    return float(np.quantile(np.concatenate(chosen), quantile))
