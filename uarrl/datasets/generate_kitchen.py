"""Generate D4RL-like Franka Kitchen datasets with the scripted demonstrator.

* ``complete``: every episode performs the four targets in D4RL's order (microwave, kettle,
  light switch, slide cabinet); only solved episodes are kept, like D4RL's positive demos.
* ``partial``: undirected play in kitchen-partial: each episode performs two to four of the
  five scripted sub-tasks in a random order; a share (``full_share``) performs the four
  targets in order, so a subset of the data solves the task.
* ``mixed``: undirected play in kitchen-mixed (targets microwave, kettle, bottom burner, light
  switch): random sub-task sequences that never hold all four targets, so no episode solves it.

These follow D4RL's datasets (``d4rl/kitchen/__init__.py``, Minari's dataset cards): partial
holds some full solutions and mixed none (this project's issue 7 had the two the other way
round). D4RL's play data also shows the hinge cabinet and the top burner, which have no
scripted routine here. An episode ends with success, at the horizon, or once its last
sub-task's routine is done (then it counts as truncated). Episodes are collected in fixed-size
jobs with their own seeds, so a dataset is the same whatever the number of worker processes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uarrl.datasets.d4rl import write_d4rl
from uarrl.datasets.kitchen import Episode
from uarrl.datasets.minari import write_minari
from uarrl.demonstrators.kitchen import READY, KitchenDemonstrator, Style
from uarrl.envs.kitchen import TASK_ELEMENTS, completed
from uarrl.utils import map_jobs

KINDS = ("complete", "partial", "mixed")
LAYOUTS = ("d4rl", "minari")
SCRIPTED = tuple(READY)  # the sub-tasks the demonstrator can perform
JOB_SIZE = 10  # episodes per job: the unit of parallel work and of seeding
MAX_ATTEMPTS = 10  # complete: attempts per kept episode before giving up
MAX_PLAN = 4  # sub-tasks in an undirected episode: five do not fit in the 280-step horizon


@dataclass(frozen=True)
class Job:
    kind: str
    first: int  # index of the job's first episode (or attempt, for complete)
    count: int
    seed: int
    style: Style
    full_share: float


def plan_episode(kind: str, rng: np.random.Generator, full_share: float = 0.25) -> tuple[str, ...]:
    """The sub-tasks one episode of ``kind`` performs, in order."""
    if kind not in KINDS:
        raise ValueError(f"unknown kitchen dataset kind {kind!r}; choose one of {KINDS}")
    targets = TASK_ELEMENTS[kind]
    if kind == "complete" or (kind == "partial" and rng.uniform() < full_share):
        return targets
    while True:
        plan = tuple(str(e) for e in rng.permutation(SCRIPTED)[:rng.integers(2, MAX_PLAN + 1)])
        if kind == "partial" or not set(targets) <= set(plan):
            return plan


def collect_episode(env, plan: tuple[str, ...], seed: int, rng: np.random.Generator, style: Style = Style(),
                    demonstrator: KitchenDemonstrator | None = None) -> Episode:
    """One seeded episode of the demonstrator performing ``plan`` in ``env`` (a kitchen env);
    pass ``demonstrator`` (built for ``plan``) to look at it afterwards."""
    demonstrator = demonstrator or KitchenDemonstrator(plan, style)
    obs, info = env.reset(seed=seed)
    demonstrator.reset(env.unwrapped, rng)
    observations, actions, states = [obs], [], [info["state"]]
    terminated = truncated = False
    while not (terminated or truncated or demonstrator.finished):
        actions.append(demonstrator(obs, rng))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        observations.append(obs)
        states.append(info["state"])
    return Episode(np.array(observations), np.array(actions), np.array(states), bool(terminated),
                   not terminated, seed)


def plan_jobs(kind: str, num_episodes: int, seed: int = 0, style: Style = Style(),
              full_share: float = 0.25) -> list[Job]:
    if kind not in KINDS:
        raise ValueError(f"unknown kitchen dataset kind {kind!r}; choose one of {KINDS}")
    if num_episodes < 1:
        raise ValueError(f"need at least one episode, got {num_episodes}")
    if not 0 <= full_share <= 1:
        raise ValueError(f"full_share must be in [0, 1], got {full_share}")
    stride = JOB_SIZE * (MAX_ATTEMPTS if kind == "complete" else 1)  # seeds a job may use
    return [Job(kind, k * stride, min(JOB_SIZE, num_episodes - start), seed, style, full_share)
            for k, start in enumerate(range(0, num_episodes, JOB_SIZE))]


def _collect(job: Job) -> tuple[list[Episode], list[tuple[str, ...]], int]:
    """A job's episodes, their plans and the number of attempts made."""
    from uarrl.envs import make

    env = make(f"kitchen-{job.kind}")
    kept, plans, attempts = [], [], 0
    try:
        while len(kept) < job.count:
            if attempts == job.count * MAX_ATTEMPTS:
                raise RuntimeError(f"kitchen-{job.kind}: only {len(kept)} of {job.count} episodes solved the "
                                   f"task in {attempts} attempts")
            episode_seed = job.seed * 1_000_000 + job.first + attempts
            rng = np.random.default_rng(episode_seed)
            plan = plan_episode(job.kind, rng, job.full_share)
            episode = collect_episode(env, plan, episode_seed, rng, job.style)
            attempts += 1
            if job.kind != "complete" or episode.terminated:
                kept.append(episode)
                plans.append(plan)
    finally:
        env.close()
    return kept, plans, attempts


def generate_kitchen(kind: str, num_episodes: int, path: str | Path, layout: str = "d4rl", seed: int = 0,
                     workers: int = 2, style: Style = Style(), full_share: float = 0.25,
                     progress: bool = True) -> dict:
    """Collect ``num_episodes`` episodes of ``kind`` and write them to ``path`` (a D4RL file or a
    Minari dataset directory). Returns a summary: counts, how often each sub-task and the
    whole task were done, mean score and length, wall time."""
    if layout not in LAYOUTS:
        raise ValueError(f"unknown dataset layout {layout!r}; choose one of {LAYOUTS}")
    jobs = plan_jobs(kind, num_episodes, seed, style, full_share)
    start = time.perf_counter()
    results = map_jobs(_collect, jobs, workers, desc=f"kitchen-{kind} episodes", disable=not progress, mininterval=5.0)
    episodes = [e for kept, _, _ in results for e in kept]
    plans = [p for _, ps, _ in results for p in ps]
    task = f"kitchen-{kind}"
    (write_d4rl if layout == "d4rl" else write_minari)(path, task, episodes)
    # which sub-tasks each episode got done at some step (the script's five, targets or not)
    done = np.array([completed(e.states[:, :30], SCRIPTED).any(axis=0) for e in episodes])
    targets = [SCRIPTED.index(t) for t in TASK_ELEMENTS[kind]]
    return {
        "kind": kind, "layout": layout, "episodes": len(episodes), "steps": int(sum(len(e.actions) for e in episodes)),
        "attempts": int(sum(a for _, _, a in results)),
        "success_rate": float(np.mean([e.terminated for e in episodes])),
        "mean_score": float(done[:, targets].mean()),
        "sub_task_rate": {e: float(done[:, i].mean()) for i, e in enumerate(SCRIPTED)},
        "mean_plan_length": float(np.mean([len(p) for p in plans])),
        "mean_length": float(np.mean([len(e.actions) for e in episodes])),
        "wall_time_s": round(time.perf_counter() - start, 1), "workers": workers,
    }
