"""One residual-RL run of the paper's experiments: (task, base policy, method, metric, seed, budget).

A run loads a base policy trained by notebook 02 (``runs/base_policies/<base>.pt``), builds its
uncertainty metric on exactly that policy's training data, starts tau at the U calibrated by
notebook 03 (``results/calibration.json``) unless the spec sets one, and runs Algorithm 1
(:func:`uarrl.algorithm.run`) with a checkpoint, so an interrupted run resumes. Its evaluation
records become one tidy CSV, ``results/runs/<run_id>.csv``, with :data:`COLUMNS` first.

Methods: ``ours`` (the gate of Eq. 5 with ``metric`` distance or ensemble) and ``rpl``
(residual RL with the combined-action critic and no gate: every step executes a_b + a_r).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import pandas as pd

from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig, run
from uarrl.envs import make
from uarrl.experiments.base_policies import BasePolicySpec, load_training_data
from uarrl.experiments.calibration import make_metric
from uarrl.io import atomic_path
from uarrl.policies import load_policy
from uarrl.schedules import Constant, ExponentialDecay
from uarrl.utils import from_params

METHODS = ("ours", "rpl")
COLUMNS = ["task", "base", "method", "metric", "seed", "step", "success_rate", "base_action_fraction", "tau"]


@dataclass
class RunSpec:
    """Everything that defines one run; ``sac`` overrides fields of :class:`SACConfig`."""

    base: str  # a base policy of notebook 02, e.g. "lift-gmm"
    method: str = "ours"
    metric: str = "distance"  # ours: distance | ensemble (rpl has none)
    seed: int = 0
    total_steps: int = 100_000
    eval_every: int = 10_000
    eval_episodes: int = 20
    decay_rate: float = 200_000  # Eq. 6's lambda, in env steps
    schedule: str = "exponential"  # exponential | constant (the threshold ablation)
    minimum: float = 0.0  # exponential decay to a minimum threshold (the ablation)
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
        unknown = sorted(set(self.sac) - {f.name for f in fields(SACConfig)})
        if unknown:
            raise ValueError(f"run spec: unknown SAC settings {unknown}")

    @classmethod
    def from_params(cls, params: dict) -> "RunSpec":
        return from_params(cls, params, "run spec")

    @property
    def run_id(self) -> str:
        method = self.method if self.method == "rpl" else f"{self.method}-{self.metric}"
        return f"{self.base}_{method}_s{self.seed}"


def calibrated_threshold(calibration_path: str | Path, base: str, metric: str) -> float:
    """U of (base, metric) from notebook 03's ``calibration.json``, with a clear error if absent."""
    path = Path(calibration_path)
    if not path.is_file():
        raise FileNotFoundError(f"no calibration file {path}; run `dvc repro calibration` or set U in the spec")
    table = json.loads(path.read_text())["U"]
    if metric not in table.get(base, {}):
        raise ValueError(f"{path} has no U for base {base!r} and metric {metric!r}; calibrated: {table}")
    return float(table[base][metric])


def run_experiment(spec: RunSpec, base_dir: str | Path = "runs/base_policies", checkpoint_dir: str | Path = "runs/rl",
                   results_dir: str | Path = "results/runs", data_dir: str | Path = "data",
                   calibration_path: str | Path = "results/calibration.json", device: str = "auto",
                   progress: bool = True) -> pd.DataFrame:
    """Run (or resume) ``spec``; write and return its evaluation records."""
    base = load_policy(Path(base_dir) / f"{spec.base}.pt")
    base_spec = BasePolicySpec(**base.metadata["spec"])
    task = base_spec.task
    metric = schedule = None
    if spec.method == "ours":
        metric = make_metric(spec.metric, base, load_training_data(base_spec, data_dir)["obs"], device=device)
        U = spec.U if spec.U is not None else calibrated_threshold(calibration_path, spec.base, spec.metric)
        schedule = ExponentialDecay(U, spec.decay_rate, spec.minimum) if spec.schedule == "exponential" else Constant(U)
    else:
        schedule = Constant(0.0)  # no gate: tau plays no part
    sac = SACConfig(**{**spec.sac, "device": device})
    cfg = RunConfig(total_steps=spec.total_steps, eval_every=spec.eval_every, eval_episodes=spec.eval_episodes,
                    seed=spec.seed, checkpoint_every=spec.checkpoint_every, progress=progress,
                    checkpoint_path=str(Path(checkpoint_dir) / f"{spec.run_id}.pt"))
    records, _ = run(make(task), make(task), base, metric, schedule, sac, cfg)
    frame = pd.DataFrame(records).assign(task=task, base=base_spec.kind, method=spec.method, metric=spec.metric,
                                         seed=spec.seed, run_id=spec.run_id)
    frame = frame[COLUMNS + [c for c in frame.columns if c not in COLUMNS]]
    with atomic_path(Path(results_dir) / f"{spec.run_id}.csv") as tmp:
        frame.to_csv(tmp, index=False)
    with atomic_path(Path(results_dir) / f"{spec.run_id}.json") as tmp:
        Path(tmp).write_text(json.dumps(asdict(spec), indent=2) + "\n")
    return frame
