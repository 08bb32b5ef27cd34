"""Generate robomimic-shaped demonstration datasets with the scripted demonstrators.

* ``ph``: proficient demonstrations from one consistent operator (robomimic's "proficient human").
* ``mh``: demonstrations from the six synthetic operators of three skill levels (two each of
  better, okay, worse), an equal share each, like robomimic's "multi-human" sets.

Episodes are collected in fixed-size jobs with their own seeds and stitched in job order, so a
dataset is the same whatever the number of worker processes; workers only make it faster.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uarrl.datasets.robomimic import write_robomimic
from uarrl.demonstrations import collect_demonstrations
from uarrl.demonstrators import MH_OPERATORS, PROFICIENT, Operator, make_demonstrator
from uarrl.utils import map_jobs

KINDS = ("ph", "mh")
JOB_SIZE = 10  # demonstrations per job: the unit of parallel work and of seeding


@dataclass(frozen=True)
class Job:
    task: str
    operator: Operator
    num_demos: int
    seed: int


def _collect(job: Job) -> dict:
    from uarrl.envs import make

    env = make(job.task)
    try:
        return collect_demonstrations(env, make_demonstrator(job.task, job.operator), job.num_demos,
                                      seed=job.seed, successful_only=True)
    finally:
        env.close()


def plan(task: str, kind: str, num_demos: int, seed: int = 0) -> list[Job]:
    """The jobs of one dataset: per operator, chunks of JOB_SIZE demos with disjoint seeds."""
    if kind not in KINDS:
        raise ValueError(f"unknown dataset kind {kind!r}; choose one of {KINDS}")
    operators = [PROFICIENT] if kind == "ph" else list(MH_OPERATORS)
    if num_demos < len(operators):
        raise ValueError(f"{kind} needs at least {len(operators)} demonstrations, got {num_demos}")
    shares = [num_demos // len(operators) + (i < num_demos % len(operators)) for i in range(len(operators))]
    jobs = []
    for op_index, (operator, share) in enumerate(zip(operators, shares)):
        for start in range(0, share, JOB_SIZE):
            # seeds far apart: each job makes up to 10 x JOB_SIZE attempts from its own seed
            job_seed = seed * 1_000_000 + op_index * 100_000 + start * 10
            jobs.append(Job(task, operator, min(JOB_SIZE, share - start), job_seed))
    return jobs


def generate(task: str, kind: str, num_demos: int, path: str | Path, seed: int = 0,
             workers: int = 2, valid_fraction: float = 0.1, progress: bool = True) -> dict:
    """Collect ``num_demos`` demonstrations and write them to ``path`` in robomimic's layout.

    Filter keys: ``train``/``valid`` (a seeded split), and for ``mh`` one per skill level
    (``better``, ``okay``, ``worse``) and one per operator. Returns a summary (counts, attempt
    success rates per operator, mean lengths, wall time).
    """
    jobs = plan(task, kind, num_demos, seed)
    start = time.perf_counter()
    results = map_jobs(_collect, jobs, workers, desc=f"{task}-{kind} demonstrations", disable=not progress,
                       mininterval=5.0)
    demos, operators, attempts = _stitch(results), [], {}
    for job, result in zip(jobs, results):
        operators += [job.operator] * job.num_demos
        kept, tried = attempts.get(job.operator.name, (0, 0))
        attempts[job.operator.name] = (kept + job.num_demos, tried + int(result["attempts"]))
    num = len(operators)
    rng = np.random.default_rng(seed)
    valid = set(rng.choice(num, size=max(1, round(valid_fraction * num)), replace=False).tolist())
    masks = {"train": [i for i in range(num) if i not in valid], "valid": sorted(valid)}
    if kind == "mh":
        for op in MH_OPERATORS:
            masks.setdefault(op.skill, []).extend(i for i, o in enumerate(operators) if o == op)
            masks[op.name] = [i for i, o in enumerate(operators) if o == op]
    write_robomimic(path, task, demos, masks=masks,
                    demo_attrs={"operator": [o.name for o in operators], "skill": [o.skill for o in operators]})
    lengths = np.bincount(demos["episode"])
    return {
        "task": task, "kind": kind, "demos": num, "samples": int(len(demos["obs"])),
        "mean_length": float(lengths.mean()), "wall_time_s": round(time.perf_counter() - start, 1),
        "workers": workers,
        "attempt_success_rate": {name: kept / tried for name, (kept, tried) in attempts.items()},
    }


def _stitch(results: list[dict]) -> dict:
    """Concatenate job results, renumbering episodes consecutively."""
    out, offset = {k: [] for k in results[0] if k not in ("success_rate", "attempts")}, 0
    for r in results:
        for k in out:
            out[k].append(r[k] + offset if k == "episode" else r[k])
        offset += int(r["episode"].max()) + 1
    return {k: np.concatenate(v) for k, v in out.items()}
