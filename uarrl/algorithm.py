"""Algorithm 1 (uncertainty-aware residual RL) as one loop: :func:`run` calls :func:`learn`.

Each environment step samples a_r ~ pi_r(s) and a_b ~ pi_b(s), computes tau (Eq. 6) and the
base policy's uncertainty U(s) (Eq. 3 or 4), executes a_b where U(s) < tau and a_b + a_r
otherwise (Eq. 5), stores the transition and updates the residual SAC agent (Eqs. 9-11).
Every ``eval_every`` steps it evaluates over ``eval_episodes`` episodes with the residual at
its mean and the same gating, and appends one tidy record (with ``wall_s``, the run's wall
time so far: the one field that differs between two runs of the same seed).

:func:`learn` is that loop with its two method-specific parts passed in, so the off-policy
baselines (:mod:`uarrl.baselines`) run in it unchanged:

* the *agent* proposes the learner's action, ``agent.act(s, a_b) -> (a, from_base)``
  (ResidualSAC: ``clip(a_b + a_r)``, Eq. 1; IBRL: the higher-valued of its own and a_b), and
  learns from replayed batches, ``agent.update(batch, update_actor)``; its ``cfg`` carries
  ``learning_starts, batch_size, utd_ratio, actor_every, critic_burn_in, timeout_terminal, success_terminal,
  n_step, gamma, demo_ratio, buffer_size``;
* the *switch* decides per step whether the learner's action or a_b is executed,
  ``switch(s, step) -> bool`` (ours: Eq. 5's ``U(s) >= tau``, :class:`uarrl.gating.UncertaintyGate`;
  Policy Decorator: a coin with probability min(step / H, 1)); ``switch.reset(seed)`` starts an
  episode, ``switch.describe(step)`` is what a record logs about it (tau).

Success terminates an episode (no bootstrap); the horizon truncates it (bootstrap from s'), unless
``timeout_terminal`` and ``success_terminal=False`` store them as the authors' code did (for comparison only).
A run checkpoints at episode ends (networks, optimisers, buffer, RNG states, step) and a
resumed run reproduces the uninterrupted run's numbers exactly: every episode's reset is
seeded from (seed, episode index), and the checkpoint is written before the next reset.
"""

from __future__ import annotations

import contextlib
import copy
import fcntl
import math
import os
import random
import socket
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.buffer import ReplayBuffer, demonstration_buffer, sample_mixed
from uarrl.gating import UncertaintyGate
from uarrl.io import atomic_torch_save, load_checkpoint
from uarrl.policies.base import weights_digest
from uarrl.utils import check_number, keep_freed_memory, progress_bar, seed_everything, torch_threads


@dataclass
class RunConfig:
    """How long to run, how to evaluate, where to checkpoint."""

    total_steps: int = 100_000
    eval_every: int = 10_000
    eval_episodes: int = 20
    seed: int = 0
    checkpoint_path: str | None = None
    checkpoint_every: int = 10_000  # checkpoint at the first episode end after each multiple
    progress: bool = True
    progress_mininterval: float = 5.0  # seconds between bar refreshes (one papermill output each)
    provenance: dict = field(default_factory=dict)  # what else a checkpoint must match (code, base policy)
    progress_desc: str = "residual RL"
    progress_position: int = 0  # line of the bar when runs share a terminal
    eval_learner_only: bool = False  # also evaluate with the learner acting at every step (no switch)
    # torch CPU threads while the run goes (None: torch's setting). One: a 256-wide network's
    # update gains little from a second thread (benchmarks/bench_loop.py), and the float sums'
    # order, so every number, depends on the thread count: one run alone gives the numbers it
    # gives beside others
    threads: int | None = 1

    def __post_init__(self):
        for name in ("total_steps", "eval_every", "eval_episodes", "checkpoint_every"):
            check_number(self, name, "[1, inf)", integer=True)
        check_number(self, "seed", "[0, inf)", integer=True)
        check_number(self, "progress_mininterval", "[0, inf)")
        if self.threads is not None:
            check_number(self, "threads", "[1, inf)", integer=True)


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


def episode_seed(seed: int, stream: int, index: int) -> int:
    """A reset seed for episode ``index`` of ``stream`` (0 training, 1 evaluation)."""
    return int(np.random.SeedSequence([seed, stream, index]).generate_state(1)[0])


def start_episode(env, base, switch, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Reset env, base policy and switch (its metric may be stateful); return s_0 and a_b ~ pi_b(s_0)."""
    obs, _ = env.reset(seed=seed)
    base.reset()
    if switch is not None:
        switch.reset(seed)
    return obs, base.act(obs[None])[0]


def executed_action(agent, switch, obs: np.ndarray, a_b: np.ndarray, step: int,
                    deterministic: bool = False) -> tuple[np.ndarray, bool]:
    """``(a_c, learner_acted)`` for one state: the learner's action where the switch lets it act.

    ``agent=None`` plays the base policy alone; ``switch=None`` lets the learner act everywhere.
    ``learner_acted`` is False when a_b was executed (also when the learner chose a_b itself).
    """
    if agent is None:
        return a_b, False
    a, from_base = agent.act(obs[None], a_b[None], deterministic)  # e.g. clip(a_b + a_r), Eq. 1
    if switch is not None and not switch(obs, step):  # Eq. 5: base action where U(s) < tau
        return a_b, False
    return a[0], not from_base[0]


def play_episode(env, base, agent=None, switch=None, step: int = 0, seed: int = 0,
                 record_obs: bool = False) -> dict:
    """One episode reset with ``seed``: success, return, steps, base-action steps (and the states).

    The learner acts deterministically (the residual at its mean) where ``switch`` lets it at
    training step ``step`` (for ours: Eq. 5 with tau(step)); ``agent=None`` plays the base
    policy alone. With ``record_obs`` the visited states s_0 ... s_{T-1} come back as ``obs``.
    """
    obs, a_b = start_episode(env, base, switch, seed)
    done, success, ret, steps, base_steps, visited = False, False, 0.0, 0, 0, []
    while not done:
        if record_obs:
            visited.append(obs)
        a_c, learner_acted = executed_action(agent, switch, obs, a_b, step, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(a_c)
        success |= bool(info.get("success", False))
        ret += reward
        steps += 1
        base_steps += int(not learner_acted)
        done = terminated or truncated
        if not done:
            a_b = base.act(obs[None])[0]
    out = {"success": success, "return": ret, "steps": steps, "base_steps": base_steps}
    if record_obs:
        out["obs"] = np.asarray(visited, dtype=np.float32)
    return out


def evaluate(env, base, agent=None, switch=None, step: int = 0, episodes: int = 20,
             seed: int = 0) -> dict[str, float]:
    """Success rate, mean return and fraction of base actions over seeded episodes (see play_episode)."""
    results = [play_episode(env, base, agent, switch, step, episode_seed(seed, 1, ep)) for ep in range(episodes)]
    return {
        "success_rate": float(np.mean([r["success"] for r in results])),
        "return_mean": float(np.mean([r["return"] for r in results])),
        "base_action_fraction": sum(r["base_steps"] for r in results) / sum(r["steps"] for r in results),
    }


def run(env, eval_env, base, metric, schedule, sac: SACConfig | None = None,
        cfg: RunConfig | None = None, resume: bool = True,
        demos: dict | None = None) -> tuple[list[dict], ResidualSAC]:
    """Algorithm 1 with a residual SAC agent. Returns one record per evaluation and the agent.

    ``metric`` is an uncertainty metric (``metric(obs) -> U``) or ``None`` for residual RL
    without gating; ``schedule(step) -> tau``. With ``cfg.checkpoint_path`` set and
    ``resume=True``, an existing checkpoint there is continued (a larger ``total_steps`` is
    allowed; every other setting must match). ``demos`` are replayed beside the online data when
    ``sac.demo_ratio`` > 0 (see :func:`learn`).
    """
    sac = sac or SACConfig()
    return learn(env, eval_env, base, lambda obs_dim, act_dim: ResidualSAC(obs_dim, act_dim, sac),
                 UncertaintyGate(metric, schedule), cfg, resume, demos)


def learn(env, eval_env, base, make_agent, switch, cfg: RunConfig | None = None,
          resume: bool = True, demos: dict | None = None) -> tuple[list[dict], object]:
    """The loop of Algorithm 1 for any agent and switch (see the module docstring).

    ``make_agent(obs_dim, act_dim)`` builds the agent after the run is seeded, so its initial
    weights are the seed's. With the agent's ``demo_ratio`` > 0 (an addition, not the paper's
    method) that share of every batch comes from ``demos`` (robomimic's flat fields), replayed
    as transitions labelled by the base policy (:func:`uarrl.buffer.demonstration_buffer`).
    """
    cfg = cfg or RunConfig()
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    if (base.obs_dim, base.act_dim) != (obs_dim, act_dim):
        raise ValueError(
            f"base policy dims (obs {base.obs_dim}, act {base.act_dim}) do not match the "
            f"environment's (obs {obs_dim}, act {act_dim})"
        )
    with torch_threads(cfg.threads), checkpoint_lock(cfg.checkpoint_path):  # one run per checkpoint at a time
        seed_everything(cfg.seed)
        keep_freed_memory()  # no page faults per update (Linux)
        agent = make_agent(obs_dim, act_dim)
        hp = agent.cfg
        buffer = ReplayBuffer(obs_dim, act_dim, hp.buffer_size, seed=cfg.seed)
        demo_buffer = None
        if hp.demo_ratio > 0:
            if demos is None:
                raise ValueError(f"{type(agent).__name__}: demo_ratio {hp.demo_ratio} needs demonstrations (demos=...)")
            demo_buffer = demonstration_buffer(demos, copy.deepcopy(base), hp.success_terminal)
            demo_buffer.rng = buffer.rng  # one sampling stream, checkpointed with the online buffer
        eval_base, eval_switch = copy.deepcopy(base), copy.deepcopy(switch)  # own recurrent state
        ckpt, fingerprint, (step, episode, records, stats, wall_before) = start_or_resume(cfg, agent, switch, buffer,
                                                                                       resume, base)
        started = time.perf_counter()

        def wall() -> float:  # seconds spent in this run, summed over resumes
            return wall_before + time.perf_counter() - started
        next_checkpoint = (step // cfg.checkpoint_every + 1) * cfg.checkpoint_every

        def record(at_step: int) -> None:
            result = evaluate(eval_env, eval_base, agent, eval_switch, at_step, cfg.eval_episodes, cfg.seed)
            if cfg.eval_learner_only:
                learner = evaluate(eval_env, eval_base, agent, None, at_step, cfg.eval_episodes, cfg.seed)
                result.update(learner_success_rate=learner["success_rate"], learner_return_mean=learner["return_mean"])
            about = switch.describe(at_step)
            records.append({"step": at_step, **result, **about, "episodes": episode, **stats.summary(),
                            "wall_s": wall()})
            shown = {k: f"{v:.3g}" for k, v in about.items() if not math.isnan(v)}  # Policy Decorator has no tau
            bar.set_postfix(success=result["success_rate"], **shown, refresh=False)

        bar = progress_bar(total=cfg.total_steps, initial=step, desc=cfg.progress_desc, disable=not cfg.progress,
                           mininterval=cfg.progress_mininterval, position=cfg.progress_position)
        s, a_b = start_episode(env, base, switch, episode_seed(cfg.seed, 0, episode))  # a_b ~ pi_b(s_0)
        while step < cfg.total_steps:
            if step % cfg.eval_every == 0:
                record(step)
                stats = TrainStats()
            a, from_base = agent.act(s[None], a_b[None])  # a_r ~ pi_r(s_t); ours: a = clip(a_b + a_r)
            burn_in = step < hp.critic_burn_in  # critic-only burn-in: execute the base action
            # Eq. 5: the switch compares U(s_t) (Eq. 3 or 4) with tau (Eq. 6) for ours.
            learner_acts = not burn_in and switch(s, step)
            a_c = a[0] if learner_acts else a_b
            s_next, r, terminated, truncated, info = env.step(a_c)
            a_b_next = base.act(s_next[None])[0]  # a'_b ~ pi_b(s_t+1), executed next if not done
            # Success terminates (no bootstrap); a time-out only truncates, so its transition is not
            # terminal, unless the authors' episode ends (time-outs terminal, successes not) are asked for.
            terminal = (terminated and hp.success_terminal) or (truncated and hp.timeout_terminal)
            buffer.add(s, a_c, a_b, r, s_next, a_b_next, terminal, last=terminated or truncated)
            step += 1
            stats.steps += 1
            stats.base_steps += int(not learner_acts or bool(from_base[0]))

            if step >= hp.learning_starts and len(buffer) >= hp.batch_size:
                for _ in range(hp.utd_ratio):  # Eqs. 9-11
                    update_actor = not burn_in and agent.num_updates % hp.actor_every == 0
                    batch = sample_mixed(buffer, demo_buffer, hp.batch_size, hp.demo_ratio, agent.device,
                                         hp.n_step, hp.gamma)
                    stats.add_losses(agent.update(batch, update_actor))

            if terminated or truncated:
                episode += 1
                if ckpt is not None and step >= next_checkpoint:
                    save_run(ckpt, fingerprint, step, episode, records, stats, agent, buffer, wall())
                    next_checkpoint = (step // cfg.checkpoint_every + 1) * cfg.checkpoint_every
                s, a_b = start_episode(env, base, switch, episode_seed(cfg.seed, 0, episode))
            else:
                s, a_b = s_next, a_b_next
            bar.update()
        if not records or records[-1]["step"] != step:
            record(step)
        bar.close()
        return records, agent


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
