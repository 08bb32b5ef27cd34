"""Uncertainty of the base policy: distance to data (Eq. 3) and ensemble variance (Eq. 4).

Both metrics map a batch of observations ``(B, obs_dim)`` to one number per row, ``U(s)``;
the gate (Eq. 5, :mod:`uarrl.gating`) compares it with the threshold tau.
:func:`calibrate` picks the initial threshold ``U`` from data instead of a magic number.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Literal, Sequence

import numpy as np
import torch

from uarrl.io import atomic_torch_save, load_checkpoint
from uarrl.utils import check_obs, resolve_device

Variant = Literal["eq3", "authors"]


class DistanceToData:
    r"""Eq. 3: ``U_d(s) = min_{d in D} sqrt(sum_i (d_i - s_i)^2)``.

    States are normalised with the dataset's own per-dimension mean and standard deviation
    (the normaliser is part of the object and saved with it), so no single large-valued
    feature dominates the distance. The nearest row is found exactly, by one of two searches:

    * ``"brute"`` (the default): every row, batched over queries and chunked over the dataset so
      that a 1M x 60 dataset fits in memory; candidate rows come from the ``|q|^2 + |d|^2 - 2 q.d``
      expansion (one matrix multiply). Its cost depends only on the dataset's size: on one CPU
      thread about 0.5 ms per query at 50k x 23 states and 20-33 ms at 1M x 60; on a GPU a fraction.
    * ``"kdtree"``: scipy's exact k-d tree (``cKDTree``). Its cost depends on how far the query
      lies from the data: for states within about 0.1 std of a dataset state 0.07 ms (50k x 23) and
      0.2 ms (1M x 60), but 5 ms and 240-350 ms for states 1 std out, exactly where the residual
      acts (``benchmarks/bench_distance.py``). Worth it for states near the data, e.g. scoring
      the base policy's own rollouts against a large dataset.

    Either way the reported distance is recomputed directly from the winning row, so it carries
    no cancellation error and both searches return the same numbers.

    ``variant="authors"`` reproduces the authors' released code instead: the *squared*
    distance divided by the number of dataset rows, on raw (unnormalised) observations by
    default. The paper's U table (1e-6 ... 5e-5) is in those units.

    The object is immutable after construction; ``copy.deepcopy`` returns it unchanged, so an
    evaluation copy of a run's metric shares the dataset instead of duplicating it.
    """

    def __init__(
        self,
        states: np.ndarray,
        variant: Variant = "eq3",
        normalize: bool | None = None,
        chunk_size: int = 16384,
        device: str = "auto",
        search: Literal["brute", "kdtree"] = "brute",
        *,
        mean: np.ndarray | None = None,
        std: np.ndarray | None = None,
    ):
        states = np.asarray(states, dtype=np.float32)
        if states.ndim != 2 or states.shape[0] == 0 or states.shape[1] == 0:
            raise ValueError(
                f"DistanceToData needs a non-empty 2-D array of dataset states (N, obs_dim); "
                f"got shape {states.shape}"
            )
        if not np.isfinite(states).all():
            raise ValueError("DistanceToData: the dataset states contain NaN or inf")
        if variant not in ("eq3", "authors"):
            raise ValueError(f"unknown distance variant {variant!r}; choose 'eq3' or 'authors'")
        if search not in ("brute", "kdtree"):
            raise ValueError(f"unknown nearest-neighbour search {search!r}; choose 'brute' or 'kdtree'")
        self.variant = variant
        self.normalize = (variant == "eq3") if normalize is None else bool(normalize)
        self.chunk_size = int(chunk_size)
        self.device = resolve_device(device)
        self.num_states, self.obs_dim = states.shape
        if mean is None or std is None:  # else: a saved normaliser, kept exactly
            if self.normalize:
                mean = states.mean(axis=0)
                std = states.std(axis=0)
                std = np.where(std < 1e-6, 1.0, std)  # constant features: leave them unscaled
            else:
                mean = np.zeros(self.obs_dim, np.float32)
                std = np.ones(self.obs_dim, np.float32)
        self.mean = torch.as_tensor(mean, dtype=torch.float32).to(self.device)
        self.std = torch.as_tensor(std, dtype=torch.float32).to(self.device)
        self.states = torch.as_tensor(states).to(self.device)
        self._data = (self.states - self.mean) / self.std
        self.search = search
        if search == "kdtree":
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self._data.cpu().numpy())
        else:
            self._sq_norms = (self._data**2).sum(dim=1)

    def __deepcopy__(self, memo):
        return self

    def reset(self) -> None:
        """No per-episode state (present so every metric can be reset alike)."""

    @torch.no_grad()
    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = check_obs(obs, self.obs_dim, "DistanceToData")
        q = (torch.as_tensor(obs, device=self.device) - self.mean) / self.std
        if self.search == "kdtree":
            nearest = torch.as_tensor(self._tree.query(q.cpu().numpy(), k=1)[1], device=self.device)
        else:  # query blocks x dataset chunks bound the distance matrix to 1024 x chunk_size floats
            nearest = torch.cat([self._nearest(block) for block in q.split(1024)])
        sq_dist = ((q - self._data[nearest]) ** 2).sum(dim=1)  # exact, from the winning row
        if self.variant == "authors":
            return (sq_dist / self.num_states).cpu().numpy()
        return sq_dist.sqrt().cpu().numpy()

    def _nearest(self, q: torch.Tensor) -> torch.Tensor:
        q_sq = (q**2).sum(dim=1, keepdim=True)
        best = torch.full((q.shape[0],), float("inf"), device=self.device)
        best_idx = torch.zeros(q.shape[0], dtype=torch.long, device=self.device)
        for start in range(0, self.num_states, self.chunk_size):
            stop = start + self.chunk_size
            sq = q_sq + self._sq_norms[start:stop] - 2.0 * q @ self._data[start:stop].T
            value, idx = sq.min(dim=1)
            better = value < best
            best = torch.where(better, value, best)
            best_idx = torch.where(better, idx + start, best_idx)
        return best_idx

    def state_dict(self) -> dict:
        return {
            "kind": "DistanceToData",
            "variant": self.variant,
            "normalize": self.normalize,
            "mean": self.mean.cpu(),
            "std": self.std.cpu(),
            "states": self.states.cpu(),
        }

    def save(self, path: str | Path) -> None:
        atomic_torch_save(self.state_dict(), path)

    @classmethod
    def load(cls, path: str | Path, device: str = "auto", search: str = "brute") -> "DistanceToData":
        state = load_checkpoint(path, expected_kind="DistanceToData")
        return cls(
            state["states"].numpy(),
            state["variant"],
            state["normalize"],
            device=device,
            search=search,
            mean=state["mean"].numpy(),
            std=state["std"].numpy(),
        )


class EnsembleVariance:
    r"""Eq. 4: ``U_e(s) = 1/N sum_b (pi_b(a|s) - 1/N sum_i pi_i(a|s))^2``, averaged over action dims.

    Each member draws one action per observation; the population variance across the N
    members is averaged over action dimensions. ``statistic="std"`` takes the square root of
    the per-dimension variance before averaging, as the authors' released code does.

    The metric holds its own copies of the members. The base policy that acts may be one of
    them (the authors executed member 0); with recurrent members, sharing the object would
    step its hidden state twice per environment step. :meth:`reset` resets the copies.
    """

    def __init__(self, policies: Sequence, statistic: Literal["variance", "std"] = "variance"):
        self.policies = [copy.deepcopy(p) for p in policies]
        if len(self.policies) < 2:
            raise ValueError(f"EnsembleVariance needs at least 2 policies, got {len(self.policies)}")
        if statistic not in ("variance", "std"):
            raise ValueError(f"unknown ensemble statistic {statistic!r}; choose 'variance' or 'std'")
        dims = {(p.obs_dim, p.act_dim) for p in self.policies}
        if len(dims) != 1:
            raise ValueError(f"ensemble members disagree on (obs_dim, act_dim): {sorted(dims)}")
        self.obs_dim, self.act_dim = dims.pop()
        self.statistic = statistic

    def reset(self) -> None:
        for p in self.policies:
            p.reset()

    @staticmethod
    def from_actions(actions: np.ndarray, statistic: str = "variance") -> np.ndarray:
        """Eq. 4 on member actions of shape ``(N, B, act_dim)``; returns ``(B,)``."""
        var = np.var(actions, axis=0)  # population variance (1/N), as in Eq. 4
        return (np.sqrt(var) if statistic == "std" else var).mean(axis=-1)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = check_obs(obs, self.obs_dim, "EnsembleVariance")
        actions = np.stack([p.act(obs) for p in self.policies])
        return self.from_actions(actions, self.statistic)


def calibrate(metric, states: np.ndarray, quantile: float = 0.95) -> float:
    """Pick the initial threshold U as a quantile of the metric's values on ``states``.

    Pass states the metric has not memorised, e.g. held-out demonstrations (for distance to
    data a training state has distance 0) or states from base-policy rollouts. With
    ``quantile=0.95`` the gate initially opens on the 5 % least typical of those states and
    on anything less familiar.
    """
    if not 0.0 <= quantile <= 1.0:
        raise ValueError(f"calibrate: quantile must lie in [0, 1], got {quantile}")
    states = np.asarray(states, dtype=np.float32)
    if states.ndim != 2 or states.shape[0] == 0:
        raise ValueError(f"calibrate needs a non-empty (N, obs_dim) array of states; got {states.shape}")
    values = metric(states)
    return float(np.quantile(values, quantile))
