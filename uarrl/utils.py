"""Small shared helpers: device choice, seeding and input checks."""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import multiprocessing as mp
import os
import random
import sys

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


@contextlib.contextmanager
def torch_threads(threads: int | None):
    """Run the block with ``threads`` torch CPU threads (None: leave torch's setting), then restore."""
    before = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def keep_freed_memory() -> bool:
    """Stop glibc's malloc from handing freed memory straight back to the kernel; True if set.

    Every SAC update allocates and frees the same few hundred 256 KB activations and gradients.
    By default glibc serves blocks that size with ``mmap`` and trims the heap top on ``free``,
    so each update maps fresh pages again: about 430 page faults and 1.4 ms of system time per
    update at batch 256 on this project's 2-core machine (``benchmarks/bench_loop.py``). Keeping
    the heap (the same as ``MALLOC_MMAP_THRESHOLD_`` and ``MALLOC_TRIM_THRESHOLD_`` set before the
    process starts) removes them and changes no number. Elsewhere than glibc it does nothing.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:  # musl and other C libraries: their own policy
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # <malloc.h>
    return bool(libc.mallopt(m_mmap_threshold, 32 << 20)) and bool(libc.mallopt(m_trim_threshold, 1 << 30))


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
