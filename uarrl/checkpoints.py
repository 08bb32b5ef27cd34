"""A run's checkpoint: what it holds, when it may be resumed, and the lock that keeps it to one run.

A run checkpoints at episode ends (networks, optimisers, buffer, RNG states, step, records) and a
resumed run reproduces the uninterrupted run's numbers exactly. A checkpoint is resumed only by a run
of the same settings and base policy (its *fingerprint*); otherwise :class:`CheckpointMismatch`.
"""

from __future__ import annotations

import contextlib
import fcntl
import math
import os
import random
import socket
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from uarrl.io import atomic_torch_save, load_checkpoint
from uarrl.policies.base import weights_digest


class CheckpointMismatch(ValueError):
    """A checkpoint exists but was written by a run with other settings."""


@dataclass
class TrainStats:
    """Training-side numbers accumulated between two evaluation records."""

    steps: int = 0
    base_steps: int = 0
    losses: dict[str, list[float]] = field(default_factory=dict)

    def add_losses(self, info: dict[str, float]) -> None:
        for k, v in info.items():
            self.losses.setdefault(k, []).append(v)

    def summary(self) -> dict[str, float]:
        out = {"train_base_action_fraction": self.base_steps / self.steps if self.steps else math.nan}
        for k in ("critic_loss", "actor_loss", "alpha", "entropy", "abs_a_r"):
            out[k] = float(np.mean(self.losses[k])) if self.losses.get(k) else math.nan
        return out


class CheckpointInUse(RuntimeError):
    """Another process is running from the same checkpoint."""


@contextlib.contextmanager
def checkpoint_lock(checkpoint_path: str | Path | None):
    """Hold an exclusive lock on a run's checkpoint (``<checkpoint>.lock``) while the run goes.

    A second run of the same checkpoint (two ``dvc repro``s, a notebook run beside the pipeline)
    would start over it, or resume it and write over the first's progress; it is refused, naming
    the process that holds it. The kernel drops the lock when its holder dies (kill -9 included).
    """
    if checkpoint_path is None:
        yield
        return
    lock = Path(str(checkpoint_path) + ".lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    with open(lock, "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another process"
            raise CheckpointInUse(f"{checkpoint_path} is in use by {holder}: a second run of it would overwrite "
                                  "the first's progress; wait for that run or stop it") from None
        f.seek(0)
        f.truncate()
        f.write(f"process {os.getpid()} on {socket.gethostname()}")
        f.flush()
        try:
            yield
        finally:
            lock.unlink(missing_ok=True)


def start_or_resume(cfg: RunConfig, agent, switch, buffer, resume: bool, base):
    """``(checkpoint path or None, fingerprint, (step, episode, records, stats, wall_s))``: a fresh
    start, or the state of ``cfg.checkpoint_path`` loaded into ``agent`` and ``buffer``."""
    fingerprint = fingerprint_of(agent, cfg, switch, base)
    ckpt = Path(cfg.checkpoint_path) if cfg.checkpoint_path else None
    if ckpt is not None and resume and ckpt.exists():
        state = load_run(ckpt, fingerprint, agent, buffer)
        if state[0] > cfg.total_steps:
            raise ValueError(f"checkpoint {ckpt} is at step {state[0]}, past total_steps {cfg.total_steps}: ask for "
                             f"at least {state[0]} steps, or start anew with another checkpoint_path")
        return ckpt, fingerprint, state
    return ckpt, fingerprint, (0, 0, [], TrainStats(), 0.0)


def fingerprint_of(agent, cfg: RunConfig, switch, base) -> dict:
    """Settings a resumed run must share with the run that wrote the checkpoint, and its base policy's weights."""
    run_cfg = {k: v for k, v in asdict(cfg).items()
               if k not in ("total_steps", "checkpoint_path", "threads") and not k.startswith("progress")}
    # the device and the thread count are where, not what, a run learns: a CPU checkpoint resumes on a GPU
    agent_cfg = {k: v for k, v in asdict(agent.cfg).items() if k != "device"}
    return {"agent": type(agent).__name__, "config": agent_cfg, "run": run_cfg, "switch": repr(switch),
            "base": weights_digest(base)}


def save_run(path: Path, fingerprint, step, episode, records, stats, agent, buffer, wall_s) -> None:
    atomic_torch_save({
        "wall_s": wall_s,
        "kind": "ResidualRun",
        "fingerprint": fingerprint,
        "step": step,
        "episode": episode,
        "records": records,
        "stats": asdict(stats),
        "agent": agent.state_dict(),
        "buffer": None if buffer is None else buffer.state_dict(),  # on-policy runs keep none
        "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(),
                "python": random.getstate(),
                "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None},
    }, path)


def load_run(path: Path, fingerprint, agent, buffer):
    state = load_checkpoint(path, expected_kind="ResidualRun")
    saved, now = _flatten(state["fingerprint"]), _flatten(fingerprint)
    diff = sorted(k for k in saved.keys() | now.keys() if saved.get(k) != now.get(k))
    if diff:
        raise CheckpointMismatch(f"checkpoint {path} was written with other settings ({', '.join(diff)}); "
                                 "use a new checkpoint_path or resume=False")
    agent.load_state_dict(state["agent"])
    if buffer is not None:
        buffer.load_state_dict(state["buffer"])
    rng = state["rng"]
    torch.set_rng_state(rng["torch"])
    np.random.set_state(rng["numpy"])
    random.setstate(rng["python"])
    if rng["cuda"] is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(rng["cuda"])
    return (state["step"], state["episode"], state["records"], TrainStats(**state["stats"]),
            state["wall_s"])


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        out.update(_flatten(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out
