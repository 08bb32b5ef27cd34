"""Residual-RL runs of the paper's experiments: (task, base policy, method, metric, seed, budget).

A run loads a base policy trained by notebook 02 (``runs/<profile>/base_policies/<base>.pt``),
builds its uncertainty metric on exactly that policy's training data, starts tau at the U
calibrated by notebook 03 (``results/<profile>/calibration.json``) unless the spec sets one, and
runs Algorithm 1 (:func:`uarrl.algorithm.run`) with a checkpoint, so an interrupted run resumes.
Its evaluation records become one tidy CSV with :data:`COLUMNS` first, in the folder of its
*cell* (base, method, condition), one file per seed: ``results/<profile>/runs/<cell>/<run_id>.csv``.

Methods: ``ours`` (the gate of Eq. 5 with ``metric`` distance or ensemble) and ``rpl``
(residual RL with the combined-action critic and no gate: every step executes a_b + a_r).
A ``condition`` names an ablation setting (``residual-critic``, ``tau-constant``, ...);
``default`` is the paper's method as is.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import pandas as pd
import torch

from uarrl.agent import SACConfig
import uarrl
from uarrl.algorithm import CheckpointMismatch, RunConfig, run
from uarrl.envs import make
from uarrl.experiments.base_policies import BasePolicySpec, file_sha256, load_training_data
from uarrl.experiments.calibration import make_metric
from uarrl.experiments.layout import Layout
from uarrl.io import atomic_path
from uarrl.policies import load_policy
from uarrl.schedules import Constant, ExponentialDecay
from uarrl.utils import from_params

METHODS = ("ours", "rpl")
LEARNING_CODE = ("algorithm", "agent", "buffer", "gating", "schedules", "uncertainty")  # uarrl modules


def code_version() -> str:
    """A hash of the modules that decide what a run learns: a checkpoint from other code is stale."""
    digest = hashlib.sha256()
    for name in LEARNING_CODE:
        digest.update((Path(uarrl.__file__).parent / f"{name}.py").read_bytes())
    return digest.hexdigest()[:16]
COLUMNS = ["task", "base", "method", "metric", "seed", "step", "success_rate", "base_action_fraction", "tau"]


def split_method(label: str) -> tuple[str, str]:
    """``"ours-distance"`` -> ``("ours", "distance")``; ``"rpl"`` -> ``("rpl", "none")``."""
    method, _, metric = label.partition("-")
    return method, metric or "none"


@dataclass
class RunSpec:
    """Everything that defines one run; ``sac`` overrides fields of :class:`SACConfig`."""

    base: str  # a base policy of notebook 02, e.g. "lift-gmm"
    method: str = "ours"
    metric: str = "distance"  # ours: distance | ensemble (rpl has none)
    condition: str = "default"  # the ablation setting this run belongs to
    seed: int = 0
    total_steps: int = 100_000
    eval_every: int = 10_000
    eval_episodes: int = 20
    decay_rate: float = 200_000  # Eq. 6's decay rate, in env steps
    schedule: str = "exponential"  # exponential | constant (the threshold ablation)
    minimum: float = 0.0  # exponential decay to a minimum threshold, as a fraction of U (ablation)
    U: float | None = None  # None: the calibrated U of (base, metric)
    checkpoint_every: int = 10_000
    sac: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"run spec: unknown method {self.method!r}; choose from {METHODS}")
        if self.method == "ours" and self.metric not in ("distance", "ensemble"):
            raise ValueError(f"run spec: metric must be 'distance' or 'ensemble' for ours, got {self.metric!r}")
        if self.method == "rpl":
            self.metric = "none"
        if self.schedule not in ("exponential", "constant"):
            raise ValueError(f"run spec: schedule must be 'exponential' or 'constant', got {self.schedule!r}")
        if not 0.0 <= self.minimum <= 1.0:
            raise ValueError(f"run spec: minimum is a fraction of U in [0, 1], got {self.minimum}")
        if not self.condition.replace("-", "").isalnum():
            raise ValueError(f"run spec: condition must be a short name like 'tau-constant', got {self.condition!r}")
        unknown = sorted(set(self.sac) - {f.name for f in fields(SACConfig)})
        if unknown:
            raise ValueError(f"run spec: unknown SAC settings {unknown}")

    @classmethod
    def from_params(cls, params: dict) -> "RunSpec":
        return from_params(cls, params, "run spec")

    @property
    def cell(self) -> str:
        """The seeds of one (base, method, condition) share a cell: one curve with a band."""
        method = self.method if self.method == "rpl" else f"{self.method}-{self.metric}"
        return f"{self.base}_{method}" + ("" if self.condition == "default" else f"_{self.condition}")

    @property
    def run_id(self) -> str:
        return f"{self.cell}_s{self.seed}"


CELL_SETTINGS = ("seeds", "total_steps", "eval_every", "eval_episodes", "decay_rate", "checkpoint_every", "sac",
                 "conditions")


def cell_specs(base: str, method: str, condition: str, settings: dict) -> list[RunSpec]:
    """The run specs (one per seed) of a cell, from notebook 04's parameters.

    ``settings`` holds :data:`CELL_SETTINGS`: ``total_steps`` and ``decay_rate`` map base policy
    names to values (a budget per task); ``conditions`` maps condition names to overrides of
    RunSpec fields, of ``seeds``, ``sac`` (merged) or ``decay_scale`` (multiplies the decay rate).
    """
    missing = sorted(set(CELL_SETTINGS) - set(settings))
    if missing:
        raise ValueError(f"run settings: missing {missing}")
    conditions = settings["conditions"]
    if condition not in conditions:
        raise ValueError(f"unknown condition {condition!r}; the params define {sorted(conditions)}")
    overrides = dict(conditions[condition] or {})
    seeds = overrides.pop("seeds", settings["seeds"])
    scale = overrides.pop("decay_scale", 1.0)
    sac = {**settings["sac"], **overrides.pop("sac", {})}

    def for_base(name: str):
        table = settings[name]
        if base not in table:
            raise ValueError(f"run settings: {name} has no value for base {base!r}; it has {sorted(table)}")
        return table[base]

    method, metric = split_method(method)
    fields_ = {"base": base, "method": method, "metric": metric, "condition": condition,
               "total_steps": for_base("total_steps"), "eval_every": settings["eval_every"],
               "eval_episodes": settings["eval_episodes"], "decay_rate": for_base("decay_rate") * scale,
               "checkpoint_every": settings["checkpoint_every"], "sac": sac, **overrides}
    return [RunSpec.from_params({**fields_, "seed": seed}) for seed in seeds]


def calibrated_threshold(calibration_path, base: str, metric: str) -> float:
    """U of (base, metric) from notebook 03's ``calibration.json``, with a clear error if absent."""
    path = Path(calibration_path)
    if not path.is_file():
        raise FileNotFoundError(f"no calibration file {path}; run `dvc repro calibration` or set U in the spec")
    table = json.loads(path.read_text())["U"]
    if metric not in table.get(base, {}):
        raise ValueError(f"{path} has no U for base {base!r} and metric {metric!r}; calibrated: {table}")
    return float(table[base][metric])


def run_experiment(spec: RunSpec, layout: Layout, device: str = "auto", progress: bool = True,
                   position: int = 0) -> pd.DataFrame:
    """Run (or resume) ``spec`` under ``layout``; write and return its evaluation records.

    A checkpoint of this run is resumed only if it was written with the same settings, the same
    base policy file and the same learning code (:func:`code_version`); otherwise the run starts
    over, as ``dvc repro`` expects after a change.
    """
    base_path = layout.base_policies / f"{spec.base}.pt"
    base = load_policy(base_path)
    base_spec = BasePolicySpec(**base.metadata["spec"])
    task = base_spec.task
    metric = None
    if spec.method == "ours":
        metric = make_metric(spec.metric, base, load_training_data(base_spec, layout.data)["obs"], device=device)
        U = spec.U if spec.U is not None else calibrated_threshold(layout.calibration, spec.base, spec.metric)
        schedule = (ExponentialDecay(U, spec.decay_rate, spec.minimum * U) if spec.schedule == "exponential"
                    else Constant(U))
    else:
        schedule = Constant(0.0)  # no gate: tau plays no part
    sac = SACConfig(**{**spec.sac, "device": device})
    cfg = RunConfig(total_steps=spec.total_steps, eval_every=spec.eval_every, eval_episodes=spec.eval_episodes,
                    seed=spec.seed, checkpoint_every=spec.checkpoint_every, progress=progress,
                    checkpoint_path=str(layout.checkpoints / f"{spec.run_id}.pt"),
                    provenance={"code": code_version(), "base_policy": file_sha256(base_path)},
                    progress_desc=spec.run_id, progress_position=position)
    try:
        records, _ = run(make(task), make(task), base, metric, schedule, sac, cfg)
    except CheckpointMismatch as err:
        print(f"{err}: starting {spec.run_id} over")
        records, _ = run(make(task), make(task), base, metric, schedule, sac, cfg, resume=False)
    frame = pd.DataFrame(records).assign(task=task, base=base_spec.kind, method=spec.method, metric=spec.metric,
                                         seed=spec.seed, condition=spec.condition, base_policy=spec.base,
                                         run_id=spec.run_id)
    frame = frame[COLUMNS + [c for c in frame.columns if c not in COLUMNS]]
    folder = layout.runs / spec.cell
    with atomic_path(folder / f"{spec.run_id}.csv") as tmp:
        frame.to_csv(tmp, index=False)
    with atomic_path(folder / f"{spec.run_id}.json") as tmp:
        Path(tmp).write_text(json.dumps(asdict(spec), indent=2) + "\n")
    return frame


def _worker(args) -> pd.DataFrame:
    spec, layout, device, progress, position, threads = args
    torch.set_num_threads(threads)
    return run_experiment(spec, layout, device, progress, position)


def run_experiments(specs: list[RunSpec], layout: Layout, workers: int = 2, device: str = "auto",
                    progress: bool = True) -> pd.DataFrame:
    """Run several specs (the seeds of a cell), ``workers`` at a time in worker processes.

    Each worker gets ``cpu_count // workers`` torch threads: on 2 cores two 1-thread runs side
    by side finish more runs per hour than one 2-thread run after the other
    (``benchmarks/bench_parallel_runs.py``).
    """
    threads = max(1, (mp.cpu_count() or 1) // max(1, workers))
    jobs = [(spec, layout, device, progress, i % max(1, workers), threads) for i, spec in enumerate(specs)]
    if workers <= 1 or len(specs) <= 1:
        frames = [run_experiment(spec, layout, device, progress) for spec in specs]
    else:
        with mp.get_context("spawn").Pool(min(workers, len(specs))) as pool:
            frames = pool.map(_worker, jobs, chunksize=1)
    return pd.concat(frames, ignore_index=True)
