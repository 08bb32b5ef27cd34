"""Evaluating a policy over many seeded episodes: worker processes, confidence intervals, AUROC.

:func:`rollouts` plays episode i of a seed with the reset seed ``episode_seed(seed, 1, i)``
and torch seeded with ``episode_seed(seed, 2, i)`` (the base policy's own sampling), so every
episode's outcome is the same whatever the number of worker processes.
"""

from __future__ import annotations

import copy
import multiprocessing as mp
from statistics import NormalDist

import numpy as np
import torch

from uarrl.algorithm import episode_seed, play_episode
from uarrl.io import atomic_path
from uarrl.utils import progress_bar, torch_threads

_worker: dict = {}  # inside a worker process: its env and policy


def _init_worker(task: str, policy, horizon: int | None) -> None:
    from uarrl.envs import make

    torch.set_num_threads(1)  # one core per worker process
    _worker.update(env=make(task, horizon), policy=policy)


def _play(job: tuple[int, int, bool]) -> dict:
    seed, index, record_obs = job
    torch.manual_seed(episode_seed(seed, 2, index))
    result = play_episode(_worker["env"], _worker["policy"], seed=episode_seed(seed, 1, index),
                          record_obs=record_obs)
    return dict(result, episode=index)


def rollouts(task: str, policy, episodes: int = 50, seed: int = 0, workers: int = 2,
             record_obs: bool = False, progress: bool = True, desc: str = "evaluation",
             horizon: int | None = None) -> list[dict]:
    """Play ``episodes`` seeded episodes of ``policy`` alone on ``task``, one record each.

    Each record has ``episode, success, return, steps, base_steps`` (and ``obs``, the visited
    states, with ``record_obs``). The policy is copied to the CPU for the workers; with
    ``workers=1`` the episodes run in this process. ``horizon`` (None: the task's own) cuts
    episodes short, for the smoke profile's plumbing checks.
    """
    if episodes < 1 or workers < 1:
        raise ValueError(f"rollouts needs episodes >= 1 and workers >= 1, got {episodes} and {workers}")
    policy = copy.deepcopy(policy).cpu().eval()
    jobs = [(seed, i, record_obs) for i in range(episodes)]
    bar = dict(total=episodes, desc=desc, disable=not progress, mininterval=5.0)
    if workers == 1:
        with torch_threads(torch.get_num_threads()):  # _init_worker sets one thread
            _init_worker(task, policy, horizon)
            try:  # _play reseeds torch per episode: fork, so the caller's generator goes on as with workers
                with torch.random.fork_rng(devices=[]):
                    return list(progress_bar(iterable=map(_play, jobs), **bar))
            finally:
                _worker.pop("env").close()
    with mp.get_context("spawn").Pool(workers, initializer=_init_worker, initargs=(task, policy, horizon)) as pool:
        return list(progress_bar(iterable=pool.imap(_play, jobs), **bar))


def save_rollouts(path, records: list[dict]) -> None:
    """Write records with ``obs`` (from ``rollouts(record_obs=True)``) to one .npz file."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, obs=np.concatenate([r["obs"] for r in records]),
                            episode=np.concatenate([np.full(len(r["obs"]), r["episode"]) for r in records]),
                            success=np.array([r["success"] for r in records]),
                            steps=np.array([r["steps"] for r in records]))


def load_rollouts(path) -> list[dict]:
    """The records of :func:`save_rollouts`: ``episode, success, steps, obs`` each."""
    with np.load(path) as f:
        obs, episode, success, steps = f["obs"], f["episode"], f["success"], f["steps"]
    return [{"episode": i, "success": bool(s), "steps": int(n), "obs": obs[episode == i]}
            for i, (s, n) in enumerate(zip(success, steps))]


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
