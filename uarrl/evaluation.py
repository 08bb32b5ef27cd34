"""Statistics of evaluations: confidence intervals of a success rate and of a mean score, and AUROC."""

from __future__ import annotations

from statistics import NormalDist

import numpy as np


def success_interval(successes: int, episodes: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a success rate: sensible at 0 and 1 successes, unlike mean +- 2 se."""
    if episodes < 1 or not 0 <= successes <= episodes:
        raise ValueError(f"success_interval needs 0 <= successes <= episodes >= 1, got {successes}/{episodes}")
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = successes / episodes
    centre = (p + z * z / (2 * episodes)) / (1 + z * z / episodes)
    half = z / (1 + z * z / episodes) * np.sqrt(p * (1 - p) / episodes + z * z / (4 * episodes**2))
    # The interval contains p; clamping to it removes rounding (centre - half is 2.8e-17 at 0/10).
    return float(max(0.0, min(p, centre - half))), float(min(1.0, max(p, centre + half)))


def mean_interval(values, confidence: float = 0.95, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """Bootstrap percentile interval of the mean of ``values`` (e.g. per-episode kitchen scores,
    which take a few values in [0, 1]); seeded, so the same values give the same interval."""
    values = np.asarray(values, dtype=np.float64).ravel()
    if len(values) == 0 or not np.isfinite(values).all():
        raise ValueError(f"mean_interval needs finite values, got {len(values)} values")
    means = values[np.random.default_rng(seed).integers(len(values), size=(resamples, len(values)))].mean(axis=1)
    tail = (1 - confidence) / 2
    return float(np.quantile(means, tail)), float(np.quantile(means, 1 - tail))


def auroc(positive: np.ndarray, negative: np.ndarray) -> float:
    """P(score of a positive > score of a negative), ties counting half (the Mann-Whitney U / (n m)).

    Here positives are states of failed episodes and the score is the uncertainty U(s): 1 means
    U ranks every failure state above every success state, 0.5 means U says nothing.
    """
    positive, negative = np.ravel(positive), np.ravel(negative)
    if len(positive) == 0 or len(negative) == 0:
        return float("nan")
    scores = np.concatenate([positive, negative])
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    sorted_scores = scores[order]
    # average rank over ties
    _, first, counts = np.unique(sorted_scores, return_index=True, return_counts=True)
    mean_rank = first + (counts + 1) / 2
    ranks[order] = np.repeat(mean_rank, counts)
    u = ranks[: len(positive)].sum() - len(positive) * (len(positive) + 1) / 2
    return float(u / (len(positive) * len(negative)))
