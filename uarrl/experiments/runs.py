"""Residual-RL runs of the paper's experiments: (task, base policy, method, metric, seed, budget).

A run loads a base policy trained by notebook 03 (``runs/<profile>/base_policies/<base>.pt``),
builds its uncertainty metric on exactly that policy's training data, starts tau at the U
calibrated by notebook 04 (``results/<profile>/calibration/<base>.json``) unless the spec sets one, and
runs Algorithm 1 (:func:`uarrl.algorithm.run`) with a checkpoint, so an interrupted run resumes.
Its evaluation records become one tidy CSV with :data:`COLUMNS` first, in the folder of its
*cell* (base, method, condition), one file per seed: ``results/<profile>/runs/<cell>/<run_id>.csv``;
a Franka Kitchen run's records also hold ``score``, D4RL's normalized reward (the mean return
over the four sub-tasks), which its figures plot.

Methods come from the registry :data:`uarrl.methods.METHODS`: ``ours`` (the gate of Eq. 5 with
``metric`` distance or ensemble) and the baselines of :mod:`uarrl.baselines` (``rpl``, residual RL
with the combined-action critic and no gate: every step executes a_b + a_r; ``policy-decorator``,
``ibrl``, ``ibrl-rpl``, ``dppo``). All but DPPO run in the same loop (:func:`uarrl.algorithm.learn`)
with the same replay and evaluation.
A ``condition`` names an ablation setting (``residual-critic``, ``tau-constant``, ...);
``default`` is the paper's method as is.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
import dataclasses
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import pandas as pd
import torch

import uarrl
from uarrl import methods
from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig, learn
from uarrl.baselines.dppo import DPPOConfig
from uarrl.baselines.ibrl import IBRLConfig
from uarrl.checkpoints import CheckpointMismatch
from uarrl.envs import make
from uarrl.envs.kitchen import TASKS as KITCHEN_TASKS
from uarrl.envs.kitchen import normalized_score
from uarrl.experiments.base_policies import BasePolicySpec, base_training_data, file_sha256
from uarrl.experiments.calibration import make_metric
from uarrl.experiments.cluster import RayConfig, map_on_ray
from uarrl.experiments.layout import Layout
from uarrl.io import atomic_path
from uarrl.policies import load_policy
from uarrl.gating import UncertaintyGate
from uarrl.schedules import Constant, ExponentialDecay
from uarrl.utils import check_number, from_params, map_jobs, package_imports


def code_version() -> str:
    """A hash of every module of the package a run imports: a checkpoint from other code is stale."""
    package = Path(uarrl.__file__).parent
    digest = hashlib.sha256()
    for path in package_imports(__name__):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


COLUMNS = ["task", "base", "method", "metric", "seed", "step", "success_rate", "base_action_fraction", "tau"]


def split_method(label: str) -> tuple[str, str]:
    """``"ours-distance"`` -> ``("ours", "distance")`` (a gated method names its metric); a method without a gate has
    none: ``"ibrl"`` -> ``("ibrl", "none")``."""
    for name, method in methods.METHODS.items():
        if method.gated and label.startswith(f"{name}-"):
            return name, label.removeprefix(f"{name}-")
    return label, "none"


@dataclass
class RunSpec:
    """Everything that defines one run; ``sac`` overrides fields of :class:`SACConfig`."""

    base: str  # a base policy of notebook 03, e.g. "lift-gmm"
    method: str = "ours"
    metric: str = "distance"  # a gated method (ours): distance | ensemble (the others have none)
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
    horizon: int | None = None  # None: the task's own; shorter only for the smoke profile's tiny runs
    # overrides of the method's settings dataclass, in the field its registry entry names (Method.settings);
    # the residual's bound is sac's (or ibrl's) residual_scale, Policy Decorator's alpha
    sac: dict = field(default_factory=dict)  # ours, rpl, policy-decorator: SACConfig
    ibrl: dict = field(default_factory=dict)  # ibrl, ibrl-rpl: IBRLConfig
    dppo: dict = field(default_factory=dict)  # dppo: DPPOConfig
    H: float = 400_000  # policy-decorator: progressive exploration reaches 1 at step H

    def __post_init__(self):
        if self.method not in methods.METHODS:
            raise ValueError(f"run spec: unknown method {self.method!r}; choose from {tuple(methods.METHODS)}")
        if methods.get(self.method).gated:
            if self.metric not in ("distance", "ensemble"):
                raise ValueError(f"run spec: metric must be 'distance' or 'ensemble' for {self.method}, "
                                 f"got {self.metric!r}")
        else:
            self.metric = "none"
        if self.schedule not in ("exponential", "constant"):
            raise ValueError(f"run spec: schedule must be 'exponential' or 'constant', got {self.schedule!r}")
        if not 0.0 <= self.minimum <= 1.0:
            raise ValueError(f"run spec: minimum is a fraction of U in [0, 1], got {self.minimum}")
        if not self.condition.replace("-", "").replace(".", "").isalnum():
            raise ValueError(f"run spec: condition must be a short name like 'tau-constant' or 'alpha-0.05', "
                             f"got {self.condition!r}")
        for name in ("total_steps", "eval_every", "eval_episodes", "checkpoint_every"):
            check_number(self, name, "[1, inf)", integer=True)
        check_number(self, "seed", "[0, inf)", integer=True)
        for name in ("decay_rate", "H"):
            check_number(self, name, "(0, inf)")
        if self.U is not None:
            check_number(self, "U", "[0, inf)")
        if self.horizon is not None:
            check_number(self, "horizon", "[1, inf)", integer=True)
        for name, config in (("sac", SACConfig), ("ibrl", IBRLConfig), ("dppo", DPPOConfig)):
            unknown = sorted(set(getattr(self, name)) - {f.name for f in fields(config)})
            if unknown:
                raise ValueError(f"run spec: unknown {name} settings {unknown}")

    @classmethod
    def from_params(cls, params: dict) -> "RunSpec":
        return from_params(cls, params, "run spec")

    @property
    def cell(self) -> str:
        """The seeds of one (base, method, condition) share a cell: one curve with a band."""
        method = f"{self.method}-{self.metric}" if methods.get(self.method).gated else self.method
        return f"{self.base}_{method}" + ("" if self.condition == "default" else f"_{self.condition}")

    @property
    def run_id(self) -> str:
        return f"{self.cell}_s{self.seed}"


CELL_SETTINGS = ("seeds", "total_steps", "eval_every", "eval_episodes", "decay_rate", "checkpoint_every", "sac",
                 "conditions")


def own_section(method: str) -> str:
    """The params section holding a method's own settings per base policy: ``policy-decorator`` -> ``policy_decorator``."""
    return method.replace("-", "_")


def cell_specs(base: str, method: str, condition: str, settings: dict,
               only_seeds: list[int] | None = None) -> list[RunSpec]:
    """The run specs (one per seed) of a cell, from notebook 05's parameters.

    ``settings`` holds :data:`CELL_SETTINGS`: ``total_steps`` and ``decay_rate`` map base policy
    names to values (a budget per task; a decay rate may also map metric names to values, as
    the paper's Table 3 does for the diffusion policies) or are one number for every base (the
    small profiles); an optional ``horizon`` shortens the
    episodes (the smoke profile); ``conditions`` maps condition names to overrides of
    RunSpec fields, of ``seeds``, of the method's settings (``sac``, ``ibrl`` or ``dppo``: merged) or
    ``decay_scale`` (multiplies the decay rate). A method's own sections are needed only for it: ``ibrl`` and
    ``dppo`` hold IBRLConfig and DPPOConfig fields; a method with own run-spec settings (its registry entry's
    ``own``) has a section of its name (:func:`own_section`) mapping each of those, and any of its settings
    dataclass's fields, to a value per base policy (or one): ``policy_decorator`` holds ``H`` and
    ``residual_scale`` (alpha). An optional ``sac_by_base`` maps base
    policy names to SACConfig overrides for their runs (the paper's Kitchen networks and
    learning rates): ``sac``, then the base's, then the method's section, then the condition's.
    ``only_seeds`` keeps those of the cell's seeds (a long cell split over machines or sessions).
    """
    method, metric = split_method(method)
    entry = methods.get(method)
    section = own_section(method) if entry.own else None
    needed = set(CELL_SETTINGS) | ({entry.settings, section} - {None})
    missing = sorted(needed - set(settings))
    if missing:
        raise ValueError(f"run settings: missing {missing}")
    conditions = settings["conditions"]
    if condition not in conditions:
        raise ValueError(f"unknown condition {condition!r}; the params define {sorted(conditions)}")
    overrides = dict(conditions[condition] or {})
    seeds = overrides.pop("seeds", settings["seeds"])
    if not isinstance(seeds, (list, tuple)) or not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"run settings: seeds of {base} {method} {condition} must be a non-empty list of "
                         f"distinct integers, got {seeds!r}")
    if only_seeds is not None:
        if not only_seeds or set(only_seeds) - set(seeds):
            raise ValueError(f"only_seeds {only_seeds} must be some of the cell's seeds {seeds}")
        seeds = [seed for seed in seeds if seed in only_seeds]
    scale = overrides.pop("decay_scale", 1.0)

    def for_base(table, name: str):
        if not isinstance(table, dict):  # one value for every base
            return table
        if base not in table:
            raise ValueError(f"run settings: {name} has no value for base {base!r}; it has {sorted(table)}")
        return table[base]

    own = {name: for_base(table, f"{section}.{name}") for name, table in (settings[section] if section else {}).items()}
    learner = {**settings.get(entry.settings, {}),
               **((settings.get("sac_by_base") or {}).get(base, {}) if entry.settings == "sac" else {}),
               **{name: value for name, value in own.items() if name not in entry.own},
               **overrides.pop(entry.settings, {})}
    for name in {"sac", "ibrl", "dppo"} - {entry.settings}:
        overrides.pop(name, None)  # a condition shared by several methods: the others' settings
    fields_ = {"base": base, "method": method, "metric": metric, "condition": condition,
               "total_steps": for_base(settings["total_steps"], "total_steps"), "eval_every": settings["eval_every"],
               "eval_episodes": settings["eval_episodes"], "checkpoint_every": settings["checkpoint_every"],
               entry.settings: learner, "horizon": settings.get("horizon"),
               **{name: value for name, value in own.items() if name in entry.own}}
    if entry.gated:  # a threshold; its decay rate may depend on the metric
        decay = for_base(settings["decay_rate"], "decay_rate")
        if isinstance(decay, dict):
            if metric not in decay:
                raise ValueError(f"run settings: decay_rate of {base!r} has no value for metric {metric!r}: {decay}")
            decay = decay[metric]
        fields_["decay_rate"] = decay * scale
    return [RunSpec.from_params({**fields_, **overrides, "seed": seed}) for seed in seeds]


def calibrated_threshold(calibration_path, metric: str) -> float:
    """U of ``metric`` from a base policy's calibration (notebook 04), with a clear error if absent."""
    path = Path(calibration_path)
    if not path.is_file():
        raise FileNotFoundError(f"no calibration file {path}; run notebook 04 (`dvc repro calibration_robosuite` or "
                                "`calibration_kitchen`) or set U in the spec")
    redo = "rerun notebook 04 (`dvc repro calibration_robosuite`) or set U in the spec"
    try:
        table = json.loads(path.read_text())["U"]
    except (ValueError, KeyError, TypeError) as err:  # truncated, not JSON, no "U" mapping
        raise ValueError(f"{path} is not a calibration file ({type(err).__name__}: {err}); {redo}") from None
    if not isinstance(table, dict) or metric not in table:
        raise ValueError(f"{path} has no U for metric {metric!r}; calibrated: {table}")
    U = table[metric]
    if isinstance(U, bool) or not isinstance(U, (int, float)) or not 0 <= U < float("inf"):
        raise ValueError(f"{path}: U of {metric!r} must be a number >= 0, got {U!r}; {redo}")
    return float(U)


def method_parts(spec: RunSpec, base, base_spec: BasePolicySpec, layout: Layout, device: str):
    """The agent factory and the switch of ``spec``'s method (see :func:`uarrl.algorithm.learn`)."""
    method = methods.get(spec.method)
    config = learner_config(spec, device)

    def gate() -> UncertaintyGate:  # Eq. 5: U of the base's training states against the decaying tau
        metric = make_metric(spec.metric, base, base_training_data(base, layout.data)["obs"], device=device)
        U = spec.U if spec.U is not None else calibrated_threshold(layout.calibration(spec.base), spec.metric)
        schedule = (ExponentialDecay(U, spec.decay_rate, spec.minimum * U) if spec.schedule == "exponential"
                    else Constant(U))
        return UncertaintyGate(metric, schedule)

    return (lambda obs_dim, act_dim: method.agent(obs_dim, act_dim, config)), method.switch(spec, gate)


def learner_config(spec: RunSpec, device: str):
    """The method's settings dataclass with the spec's overrides."""
    method = methods.get(spec.method)
    return method.config(**{**getattr(spec, method.settings), "device": device})


def provenance(spec: RunSpec, layout: Layout) -> dict:
    """What a run's results depend on besides its spec: the learning code and the base policy file.

    A checkpoint holds it (a stale one is not resumed) and so does the run's JSON, so that
    :func:`uarrl.experiments.results.run_records` can tell a cell's current records from an
    earlier run's."""
    return {"code": code_version(), "base_policy": file_sha256(layout.base_policies / f"{spec.base}.pt")}


def run_experiment(spec: RunSpec, layout: Layout, device: str = "auto", progress: bool = True,
                   position: int = 0) -> pd.DataFrame:
    """Run (or resume) ``spec`` under ``layout``; write and return its evaluation records."""
    frame, settings = train_run(spec, layout, device, progress, position)
    write_run(spec, layout, frame, settings)
    return frame


def train_run(spec: RunSpec, layout: Layout, device: str = "auto", progress: bool = True,
              position: int = 0) -> tuple[pd.DataFrame, dict]:
    """Run (or resume) ``spec`` under ``layout``: its evaluation records and its settings as resolved.

    A checkpoint of this run is resumed only if it was written with the same settings, the same
    base policy file and the same learning code (:func:`code_version`); otherwise the run starts
    over, as ``dvc repro`` expects after a change. Nothing is written but the checkpoint
    (:func:`write_run` writes the records, where the caller is: a cluster's head, say).
    """
    base_path = layout.base_policies / f"{spec.base}.pt"
    if not base_path.is_file():
        trained = sorted(p.stem for p in layout.base_policies.glob("*.pt"))
        raise FileNotFoundError(f"run {spec.run_id}: no base policy {spec.base!r} ({base_path} is missing); "
                                f"trained here: {trained or 'none'}. Names come from params/03_base_policies.yaml; "
                                "train it with notebook 03 (`dvc repro base_policies`)")
    base = load_policy(base_path)
    base_spec = BasePolicySpec(**base.metadata["spec"])
    task = base_spec.task
    cfg = RunConfig(total_steps=spec.total_steps, eval_every=spec.eval_every, eval_episodes=spec.eval_episodes,
                    seed=spec.seed, checkpoint_every=spec.checkpoint_every, progress=progress,
                    checkpoint_path=str(layout.checkpoints / f"{spec.run_id}.pt"),
                    provenance=provenance(spec, layout),
                    progress_desc=spec.run_id, progress_position=position,
                    eval_learner_only=methods.get(spec.method).learner_evaluation)
    method = methods.get(spec.method)
    if method.loop is not None:  # its own loop (DPPO: on-policy)
        def train(resume: bool):
            return method.loop(make(task, spec.horizon), make(task, spec.horizon), base, learner_config(spec, device),
                               cfg, resume)
    else:
        make_agent, switch = method_parts(spec, base, base_spec, layout, device)
        # replayed beside the online data only when asked for (an addition to the paper's method)
        with_demos = getattr(spec, method.settings).get("demo_ratio", 0.0) > 0
        demos = base_training_data(base, layout.data) if with_demos else None

        def train(resume: bool):
            return learn(make(task, spec.horizon), make(task, spec.horizon), base, make_agent, switch, cfg, resume,
                         demos)
    try:
        records, agent = train(resume=True)
    except CheckpointMismatch as err:  # settings, code or base changed: start over, keeping the old one
        checkpoint = Path(cfg.checkpoint_path)
        kept = checkpoint.with_name(f"{checkpoint.stem}.replaced-{time.strftime('%Y%m%d-%H%M%S')}{checkpoint.suffix}")
        os.replace(checkpoint, kept)
        message = f"{spec.run_id}: {err}; starting over from step 0, the old checkpoint kept as {kept.name}"
        print(message, flush=True)
        if sys.__stderr__ is not None and sys.stdout is not sys.__stdout__:  # in a notebook: the console too
            print(message, file=sys.__stderr__, flush=True)
        records, agent = train(resume=False)
    # the learner's settings as resolved (defaults included), so a record says what it ran with
    learner = {k: v for k, v in asdict(agent.cfg).items() if k != "device"}
    return records_frame(spec, base_spec, records), {**asdict(spec), "learner": learner, "provenance": cfg.provenance}


def write_run(spec: RunSpec, layout: Layout, frame: pd.DataFrame, settings: dict) -> None:
    """A run's records as ``<cell>/<run_id>.csv`` and its settings as the JSON beside it, each written whole."""
    folder = layout.runs / spec.cell
    with atomic_path(folder / f"{spec.run_id}.csv") as tmp:
        frame.to_csv(tmp, index=False)
    with atomic_path(folder / f"{spec.run_id}.json") as tmp:
        Path(tmp).write_text(json.dumps(settings, indent=2) + "\n")


def records_frame(spec: RunSpec, base_spec: BasePolicySpec, records: list[dict]) -> pd.DataFrame:
    """A run's evaluation records as its CSV holds them: :data:`COLUMNS` first, then the rest."""
    task = base_spec.task
    frame = pd.DataFrame(records).assign(task=task, base=base_spec.kind, method=spec.method, metric=spec.metric,
                                         seed=spec.seed, condition=spec.condition, base_policy=spec.base,
                                         run_id=spec.run_id)
    if task in KITCHEN_TASKS:
        frame["score"] = normalized_score(task, frame["return_mean"])
        if "learner_return_mean" in frame:  # Policy Decorator's own protocol, residual always on
            frame["learner_score"] = normalized_score(task, frame["learner_return_mean"])
    return frame[COLUMNS + [c for c in frame.columns if c not in COLUMNS]]


def _worker(args) -> pd.DataFrame:
    spec, layout, device, progress, position, threads = args
    torch.set_num_threads(threads)
    return run_experiment(spec, layout, device, progress, position)


EXECUTORS = ("local", "ray")


def run_experiments(specs: list[RunSpec], layout: Layout, workers: int = 2, device: str = "auto",
                    progress: bool = True, executor: str = "local", ray: dict | None = None) -> pd.DataFrame:
    """Run several specs (the seeds of a cell), ``workers`` at a time in worker processes.

    Each worker gets ``cpu_count // workers`` torch threads: on 2 cores two 1-thread runs side
    by side finish more runs per hour than one 2-thread run after the other
    (``benchmarks/bench_parallel_runs.py``). ``executor="ray"`` runs them as tasks of a Ray
    cluster instead, with ``ray``'s settings (:class:`uarrl.experiments.cluster.RayConfig`;
    ``workers`` is then the cluster's to decide).
    """
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r}; choose one of {EXECUTORS}")
    if executor == "ray":
        return _run_on_ray(specs, layout, device, RayConfig.from_params(ray))
    threads = max(1, (os.cpu_count() or 1) // max(1, workers))
    jobs = [(spec, layout, device, progress, i % max(1, workers), threads) for i, spec in enumerate(specs)]
    if workers <= 1 or len(specs) <= 1:
        frames = [run_experiment(spec, layout, device, progress) for spec in specs]
    else:  # each run shows its own bar
        frames = map_jobs(_worker, jobs, min(workers, len(specs)), disable=True)
    return pd.concat(frames, ignore_index=True)


def _train_job(job) -> tuple[pd.DataFrame, dict]:
    spec, layout, device = job
    return train_run(spec, layout, device, progress=True)


def _run_on_ray(specs: list[RunSpec], layout: Layout, device: str, config: RayConfig) -> pd.DataFrame:
    """One Ray task per spec, checkpointing into ``config.storage``; each run's records are written here as it ends."""
    storage = config.storage or layout.checkpoint_root
    # the nodes find the project and the checkpoints by absolute paths (their working folders differ)
    remote = dataclasses.replace(layout, root=Path(layout.root).resolve(),
                                 checkpoint_root=Path(storage).resolve() if storage is not None else None)
    results = map_on_ray(_train_job, [(spec, remote, device) for spec in specs], config,
                         on_result=lambda i, result: write_run(specs[i], layout, *result))
    return pd.concat([frame for frame, _ in results], ignore_index=True)
