"""Runs on a Ray cluster: one Ray task per run, retried from its checkpoint when a task dies.

:func:`uarrl.experiments.runs.run_experiments` runs a cell's seeds in local worker processes by
default; with ``executor="ray"`` it hands them to :func:`map_on_ray`, which connects to a cluster
(``ray.init(address=...)``) or starts a local Ray instance, submits one task per run with the
CPUs and GPUs :class:`RayConfig` asks for, and hands each result back as its task finishes (the
runner writes its records under the caller's ``results/<profile>/``, so DVC and the figure
notebooks see the files a local run writes). Ray schedules, retries and forwards the tasks'
output; nothing here is a scheduler.

A task that dies (a node lost, a pre-empted job, a killed process) is retried by Ray up to
``max_retries`` times and resumes from its run's last checkpoint, which must therefore lie where
every node sees it: ``storage``, a folder on the cluster's shared filesystem (NFS, Lustre, an
object store mounted with s3fs or gcsfuse). The run's inputs (base policy, demonstrations,
calibration) are read from the project folder, which must be on shared storage too (docs/cluster.md).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from uarrl.utils import check_number, from_params


@dataclass
class RayConfig:
    """Where and with what each run executes on Ray (params/05's ``ray`` section)."""

    address: str | None = None  # None: a Ray instance on this machine; "auto": the running cluster; "ray://head:10001"
    num_cpus: float = 1  # per run: a run uses one torch thread (RunConfig.threads)
    num_gpus: float = 0  # per run; a fraction shares one GPU between runs
    storage: str | None = None  # checkpoint folder every node sees (None: the project's runs/)
    max_retries: int = 3  # retries of a task that dies, each resuming from the run's checkpoint

    def __post_init__(self):
        check_number(self, "num_cpus", "(0, inf)")
        check_number(self, "num_gpus", "[0, inf)")
        check_number(self, "max_retries", "[0, inf)", integer=True)
        for name in ("address", "storage"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value):
                raise ValueError(f"RayConfig.{name} must be a non-empty string or null, got {value!r}")

    @classmethod
    def from_params(cls, params: dict | None) -> "RayConfig":
        return from_params(cls, params or {}, "params ray")


def _call(fn, job):
    """One job inside a Ray task; progress bars print whole lines (Ray forwards output line by line)."""
    os.environ["UARRL_TEXT_PROGRESS"] = "lines"
    return fn(job)


def map_on_ray(fn, jobs: list, config: RayConfig, on_result=None) -> list:
    """``[fn(job) for job in jobs]``, one Ray task per job; ``on_result(i, result)`` as job i finishes.

    Uses the Ray instance this process is connected to, else ``ray.init(address=config.address)``
    (and shuts down what it started). A job's exception is raised here, after the results of the
    jobs that finished before it were handed to ``on_result``.
    """
    import ray

    started = not ray.is_initialized()
    if started:
        ray.init(address=config.address)
    try:
        task = ray.remote(num_cpus=config.num_cpus, num_gpus=config.num_gpus, max_retries=config.max_retries)(_call)
        pending = {task.remote(fn, job): i for i, job in enumerate(jobs)}
        results = [None] * len(jobs)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            i = pending.pop(done[0])
            results[i] = ray.get(done[0])
            if on_result is not None:
                on_result(i, results[i])
        return results
    finally:
        if started:
            ray.shutdown()
