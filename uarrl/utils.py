"""Small shared helpers: device choice, seeding and input checks."""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import random

import numpy as np
import torch


def resolve_device(device: str | torch.device = "auto") -> torch.device:
    """``"auto"`` picks CUDA when available, else CPU; anything else is passed to torch."""
    if str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


def seed_everything(seed: int) -> None:
    """Seed Python, NumPy and torch (CPU and CUDA) global generators."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def check_obs(obs: np.ndarray, obs_dim: int, who: str) -> np.ndarray:
    """Return ``obs`` as float32 ``(B, obs_dim)``; raise one clear error on bad shape or NaN."""
    obs = np.asarray(obs, dtype=np.float32)
    if obs.ndim != 2 or obs.shape[1] != obs_dim:
        raise ValueError(f"{who}: expected observations of shape (B, {obs_dim}), got {obs.shape}")
    if not np.isfinite(obs).all():
        raise ValueError(f"{who}: observation contains NaN or inf")
    return obs


def from_params(cls, params, who: str):
    """``cls(**params)`` for a dataclass, with one clear error naming ``who`` for a non-mapping,
    unknown settings or missing ones (a params-file entry, not a stack trace)."""
    if not isinstance(params, dict):
        raise ValueError(f"{who}: expected a mapping of settings, got {params!r}")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ValueError(f"{who}: unknown settings {unknown}; known: {sorted(known)}")
    try:
        return cls(**params)
    except TypeError as err:
        raise ValueError(f"{who}: {err}") from None


def progress_bar(**kwargs):
    """A tqdm bar: a widget in JupyterLab, text in a terminal or under ``UARRL_TEXT_PROGRESS=1``.

    The papermill runner sets ``UARRL_TEXT_PROGRESS`` so that ``dvc repro`` shows progress in
    the log (a widget would stay invisible there).
    """
    if os.environ.get("UARRL_TEXT_PROGRESS"):
        from tqdm.std import tqdm
    else:
        from tqdm.auto import tqdm
    return tqdm(**kwargs)


def map_jobs(fn, jobs: list, workers: int, **bar) -> list:
    """``[fn(job) for job in jobs]`` under a progress bar (``bar``: tqdm arguments), in ``workers``
    spawned processes, or in this one for ``workers=1`` (a spawned worker imports torch and the
    simulators again, seconds that small jobs cannot win back)."""
    if workers == 1:
        return list(progress_bar(iterable=map(fn, jobs), total=len(jobs), **bar))
    with mp.get_context("spawn").Pool(workers) as pool:
        return list(progress_bar(iterable=pool.imap(fn, jobs), total=len(jobs), **bar))
