"""Small shared helpers: device choice, seeding and input checks."""

from __future__ import annotations

import ast
import contextlib
import ctypes
import dataclasses
import multiprocessing as mp
import numbers
import os
import random
import signal
import sys
import threading
from pathlib import Path

import numpy as np
import torch


def resolve_device(device: str | torch.device = "auto") -> torch.device:
    """``"auto"`` picks CUDA when available, else CPU; anything else is passed to torch, with one
    clear error for a name torch does not know or a GPU this machine lacks."""
    if str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        resolved = torch.device(device)
    except (RuntimeError, TypeError):
        raise ValueError(f"unknown device {device!r}; use 'auto', 'cpu', 'cuda' or 'cuda:N'") from None
    if resolved.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device {device!r}: CUDA is not available here (torch {torch.__version__}); "
                         "use 'auto' or 'cpu'")
    return resolved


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


def check_obs(obs: np.ndarray, obs_dim: int, who: str, what: str = "observations") -> np.ndarray:
    """Return ``obs`` as float32 ``(B, obs_dim)``; raise one clear error on bad shape or NaN
    (``what``: the name of the batch in the message, e.g. "base actions a_b")."""
    obs = np.asarray(obs, dtype=np.float32)
    if obs.ndim != 2 or obs.shape[1] != obs_dim:
        raise ValueError(f"{who}: expected {what} of shape (B, {obs_dim}), got {obs.shape}")
    if not np.isfinite(obs).all():
        raise ValueError(f"{who}: {what} contain NaN or inf")
    return obs


def require_finite(arrays: dict, where: str) -> None:
    """One clear error naming the array and ``where`` (a file, a demo) if a float array holds NaN or inf."""
    for key, a in arrays.items():
        a = np.asarray(a)
        if np.issubdtype(a.dtype, np.floating) and not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"{where}: {key} contains NaN or inf (first at index {tuple(int(i) for i in bad)})")


def check_obs_actions(obs, a_b, obs_dim: int, act_dim: int, who: str) -> tuple[np.ndarray, np.ndarray]:
    """``obs`` and the base actions ``a_b`` for them, checked as :func:`check_obs` does, row for row."""
    obs = check_obs(obs, obs_dim, who)
    a_b = check_obs(a_b, act_dim, who, what="base actions a_b")
    if len(a_b) != len(obs):
        raise ValueError(f"{who}: {len(a_b)} base actions a_b for {len(obs)} observations")
    return obs, a_b


def check_number(obj, name: str, interval: str, integer: bool = False) -> None:
    """Raise one clear error unless ``obj.name`` is a number (an integer if ``integer``) in
    ``interval``, written as in mathematics: ``"(0, 1]"``, ``"[1, inf)"`` (NaN lies in none). The
    error names the setting; a text value gets a hint (YAML 1.1 reads ``1e-4`` as text)."""
    value = getattr(obj, name)
    low, high = (float(x) for x in interval[1:-1].split(","))
    kind = numbers.Integral if integer else numbers.Real
    ok = (isinstance(value, kind) and not isinstance(value, bool)
          and (low < value if interval[0] == "(" else low <= value)
          and (value < high if interval[-1] == ")" else value <= high))
    if not ok:
        what = "an integer" if integer else "a number"
        hint = " (a text value: YAML reads 1e-4 as text, write 1.0e-4)" if isinstance(value, str) else ""
        raise ValueError(f"{type(obj).__name__}.{name} must be {what} in {interval}, got {value!r}{hint}")


def check_sizes(obj, name: str) -> None:
    """``obj.name`` as a non-empty tuple of layer widths >= 1, or one clear error."""
    sizes = getattr(obj, name)
    if (not isinstance(sizes, (list, tuple)) or not sizes
            or not all(isinstance(h, numbers.Integral) and not isinstance(h, bool) and h >= 1 for h in sizes)):
        raise ValueError(f"{type(obj).__name__}.{name} must be a non-empty list of layer widths >= 1, got {sizes!r}")
    setattr(obj, name, tuple(int(h) for h in sizes))


def check_loop_settings(cfg) -> None:
    """The checks every off-policy learner's config shares (SACConfig, IBRLConfig): the loop's
    integers, the discount and target step, the demonstrations' share of a batch, the device."""
    for name in ("utd_ratio", "actor_every", "batch_size", "buffer_size", "n_step", "num_critics"):
        check_number(cfg, name, "[1, inf)", integer=True)
    for name in ("learning_starts", "critic_burn_in"):
        check_number(cfg, name, "[0, inf)", integer=True)
    for name in ("gamma", "polyak"):
        check_number(cfg, name, "(0, 1]")
    check_number(cfg, "demo_ratio", "[0, 1)")
    check_number(cfg, "actor_dropout", "[0, 1)")
    check_number(cfg, "residual_scale", "(0, inf)")
    check_sizes(cfg, "hidden_sizes")
    if cfg.critic_subset is not None:
        check_number(cfg, "critic_subset", f"[1, {cfg.num_critics}]", integer=True)
    resolve_device(cfg.device)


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


class _Lines:
    """A stream for tqdm that ends every refresh with a newline instead of returning the carriage:
    one whole line per refresh (steps, rate, ETA, the bar's postfix), as log forwarding that works
    line by line (Ray's) can show it."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        text = text.replace("\r", "").strip("\n")
        if text.strip():
            self.stream.write(text + "\n")

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(**kwargs):
    """A tqdm bar: a widget in JupyterLab, text in a terminal or under ``UARRL_TEXT_PROGRESS=1``,
    one line per refresh (every 30 s at most) under ``UARRL_TEXT_PROGRESS=lines``.

    The papermill runner sets ``UARRL_TEXT_PROGRESS`` so that ``dvc repro`` shows progress in
    the log (a widget would stay invisible there); a run on a Ray cluster sets ``lines``.
    """
    mode = os.environ.get("UARRL_TEXT_PROGRESS")
    if mode == "lines":
        from tqdm.std import tqdm

        kwargs.update(file=_Lines(kwargs.get("file") or sys.stderr), position=0,
                      mininterval=max(30.0, kwargs.get("mininterval", 0.0)))
    elif mode:
        from tqdm.std import tqdm
    else:
        from tqdm.auto import tqdm
    return tqdm(**kwargs)


def map_jobs(fn, jobs: list, workers: int, initializer=None, initargs: tuple = (), **bar) -> list:
    """``[fn(job) for job in jobs]`` under a progress bar (``bar``: tqdm arguments), in ``workers``
    spawned processes (each first running ``initializer(*initargs)``), or in this one for ``workers=1``
    (a spawned worker imports torch and the simulators again, seconds that small jobs cannot win back).
    The one process pool of the package: evaluation rollouts, runs side by side, data generation."""
    if workers == 1:
        if initializer is not None:
            initializer(*initargs)
        return list(progress_bar(iterable=map(fn, jobs), total=len(jobs), **bar))
    with mp.get_context("spawn").Pool(workers, initializer=initializer, initargs=initargs) as pool, _terminate_as_exit():
        return list(progress_bar(iterable=pool.imap(fn, jobs), total=len(jobs), **bar))


@contextlib.contextmanager
def _terminate_as_exit():
    """SIGTERM (``kill PID``) raises SystemExit here, so that leaving the pool's ``with`` ends its workers:
    by default the parent would die alone and its spawned workers run on, writing checkpoints."""
    if threading.current_thread() is not threading.main_thread():  # signals reach the main thread only
        yield
        return
    def exit_(signum, frame):
        raise SystemExit(128 + signum)
    previous = signal.signal(signal.SIGTERM, exit_)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def uarrl_imports(path: Path) -> list[str]:
    """The ``uarrl`` modules a source file names in its ``import`` statements (anywhere in it, functions too);
    ``from a.b import c`` names ``a.b`` and ``a.b.c`` (c may be a module)."""
    names = []
    for node in ast.walk(ast.parse(Path(path).read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names if alias.name.split(".")[0] == "uarrl"]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "uarrl":
            names += [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
    return names


def package_imports(module: str) -> list[Path]:
    """The files of the ``uarrl`` modules that importing ``module`` loads: its imports, theirs and so on,
    read from the source (parent packages' ``__init__`` included)."""
    import uarrl

    package = Path(uarrl.__file__).parent
    found, todo = set(), [module]
    while todo:
        parts = todo.pop().split(".")
        for depth in range(1, len(parts) + 1):  # importing a.b.c runs a/__init__, a/b/__init__, then c
            folder = package.joinpath(*parts[1:depth])
            path = folder / "__init__.py" if folder.is_dir() else folder.with_suffix(".py")
            if path.is_file() and path not in found:
                found.add(path)
                todo += uarrl_imports(path)
    return sorted(found)
