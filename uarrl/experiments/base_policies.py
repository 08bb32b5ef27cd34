"""Base policies for the paper's tasks: which data, which model, how long, from one spec.

The paper starts residual learning from imitation policies of moderate success (GMM Lift-MH
0.80, Can-MH 0.40, Square-PH 0.55; diffusion Can-MH 0.65, Square-MH 0.19; MLP Lift about
0.7), so a spec fixes everything that sets a policy's strength: the dataset (``ph``/``mh``),
an optional robomimic filter key and a seeded subset of ``num_demos`` demonstrations, the
number of behaviour-cloning steps and the network. ``params/03_base_policies.yaml`` holds the
specs used for the results.

Franka Kitchen policies (tasks ``kitchen-complete``, ``kitchen-partial``, ``kitchen-mixed``)
train on D4RL's dataset of their own task (``dataset`` ``complete``, ``partial`` or ``mixed``:
``data/kitchen_<dataset>.hdf5``, read with :func:`uarrl.datasets.load_kitchen`, either layout).
The paper starts its Kitchen Complete curve at a diffusion policy of normalized reward 0.69.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from uarrl.datasets import load_kitchen, load_robomimic
from uarrl.envs import kitchen
from uarrl.envs.manipulation import TASKS as ROBOSUITE_TASKS
from uarrl.envs.manipulation import obs_dim as robosuite_obs_dim
from uarrl.policies import DiffusionPolicy, Ensemble, GMMRNNPolicy, MLPPolicy, train_bc
from uarrl.policies.base import BasePolicy
from uarrl.utils import from_params, resolve_device

KINDS = {"gmm": GMMRNNPolicy, "diffusion": DiffusionPolicy, "mlp": MLPPolicy}
ROBOSUITE_ACT_DIM = 7
DATASETS = {**{task: ("ph", "mh") for task in ROBOSUITE_TASKS},  # task -> the datasets it trains on
            **{task: (name,) for task, name in kitchen.TASKS.items()}}
# The paper's base-policy success at the start of its curves (docs/paper_notes.md); MLP Lift
# is read off the critic ablation (about 0.7).
PAPER_BASE_SUCCESS = {("lift", "gmm"): 0.80, ("can", "gmm"): 0.40, ("square", "gmm"): 0.55,
                      ("can", "diffusion"): 0.65, ("square", "diffusion"): 0.19, ("lift", "mlp"): 0.70}
# Kitchen is reported as D4RL's normalized reward (completed sub-tasks / 4), not success
PAPER_BASE_SCORE = {("kitchen-complete", "diffusion"): 0.69}


def dims(task: str) -> tuple[int, int]:
    """Observation and action dimensions of a task's base policies."""
    if task in kitchen.TASKS:
        return kitchen.OBS_DIM, kitchen.ACT_DIM
    return robosuite_obs_dim(task), ROBOSUITE_ACT_DIM


@dataclass
class BasePolicySpec:
    """One base policy: task, model kind, training data and training length."""

    task: str
    kind: str  # gmm | diffusion | mlp
    dataset: str  # ph | mh: data/<task>_<dataset>.hdf5; kitchen: its task's, data/kitchen_<dataset>.hdf5
    steps: int  # behaviour-cloning steps
    filter_key: str | None = None  # a robomimic mask, e.g. "train", "worse" (kitchen files have none)
    num_demos: int | None = None  # a seeded random subset of that many demonstrations
    ensemble: int = 1  # > 1: that many independently seeded members (Eq. 4); member 0 acts
    batch_size: int | None = None  # None: the kind's own default
    lr: float | None = None
    ema_decay: float | None = None  # None: the kind's own (diffusion 0.999, others none)
    lr_min: float | None = None  # cosine decay of the learning rate down to this (None: constant)
    policy_kwargs: dict = field(default_factory=dict)  # e.g. hidden_sizes
    seed: int = 0

    def __post_init__(self):
        if self.task not in DATASETS:
            raise ValueError(f"base policy spec: unknown task {self.task!r}; choose from {sorted(DATASETS)}")
        if self.kind not in KINDS:
            raise ValueError(f"base policy spec: unknown kind {self.kind!r}; choose from {sorted(KINDS)}")
        if self.dataset not in DATASETS[self.task]:
            raise ValueError(f"base policy spec: {self.task} trains on dataset "
                             f"{' or '.join(map(repr, DATASETS[self.task]))}, got {self.dataset!r}")
        if self.is_kitchen and self.filter_key is not None:
            raise ValueError(f"base policy spec: kitchen datasets have no filter keys, got {self.filter_key!r}")
        for name in ("steps", "ensemble"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ValueError(f"base policy spec: {name} must be an integer >= 1, got {getattr(self, name)!r}")
        if self.num_demos is not None and (not isinstance(self.num_demos, int) or self.num_demos < 1):
            raise ValueError(f"base policy spec: num_demos must be null or an integer >= 1, got {self.num_demos!r}")
        if self.lr is not None and not (isinstance(self.lr, (int, float)) and self.lr > 0):
            raise ValueError(f"base policy spec: lr must be null or a number > 0, got {self.lr!r}")
        if self.lr_min is not None and not (isinstance(self.lr_min, (int, float)) and self.lr_min >= 0):
            raise ValueError(f"base policy spec: lr_min must be null or a number >= 0, got {self.lr_min!r}")

    @classmethod
    def from_params(cls, name: str, params: dict) -> "BasePolicySpec":
        """A spec from a params-file entry; unknown or missing keys give one clear error."""
        return from_params(cls, params, f"base policy {name!r}")

    @property
    def is_kitchen(self) -> bool:
        return self.task in kitchen.TASKS

    def dataset_path(self, data_dir: str | Path = "data") -> Path:
        return Path(data_dir) / f"{'kitchen' if self.is_kitchen else self.task}_{self.dataset}.hdf5"

    def build(self) -> BasePolicy:
        """The untrained policy; member i initialised from seed ``seed + i``."""
        members = []
        for i in range(self.ensemble):
            torch.manual_seed(self.seed + i)
            members.append(KINDS[self.kind](*dims(self.task), **self.policy_kwargs))
        return Ensemble(members) if self.ensemble > 1 else members[0]


def dataset_label(spec: BasePolicySpec) -> str:
    """The data a policy saw, for tables: ``mh``, ``mh/worse``, ``ph, 50 demos``."""
    label = spec.dataset + (f"/{spec.filter_key}" if spec.filter_key else "")
    return label + (f", {spec.num_demos} demos" if spec.num_demos else "")


def file_sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def select_demos(data: dict[str, np.ndarray], num_demos: int | None, seed: int) -> dict[str, np.ndarray]:
    """A seeded random subset of ``num_demos`` demonstrations (all if None), renumbered 0..n-1."""
    episodes = np.unique(data["episode"])
    if num_demos is None:
        return data
    if num_demos > len(episodes):
        raise ValueError(f"asked for {num_demos} demonstrations but the dataset has {len(episodes)}")
    keep = np.sort(np.random.default_rng(seed).choice(episodes, size=num_demos, replace=False))
    rows = np.isin(data["episode"], keep)
    out = {k: (v[rows] if isinstance(v, np.ndarray) and len(v) == len(rows) else v) for k, v in data.items()}
    out["episode"] = np.searchsorted(keep, out["episode"])
    if "demo_names" in data:
        out["demo_names"] = [data["demo_names"][i] for i in keep]
    return out


def load_dataset(spec: BasePolicySpec, data_dir: str | Path = "data", filter_key: str | None = None
                 ) -> dict[str, np.ndarray]:
    """Every demonstration of the spec's file (of ``filter_key``), with ``demo_names``
    (a kitchen file's episodes are named ``episode_<i>``)."""
    if spec.is_kitchen:
        data = load_kitchen(spec.dataset_path(data_dir), spec.task)
        return {**data, "demo_names": [f"episode_{i}" for i in np.unique(data["episode"])]}
    return load_robomimic(spec.dataset_path(data_dir), spec.task, filter_key)


def load_training_data(spec: BasePolicySpec, data_dir: str | Path = "data") -> dict[str, np.ndarray]:
    return select_demos(load_dataset(spec, data_dir, spec.filter_key), spec.num_demos, spec.seed)


def base_training_data(policy: BasePolicy, data_dir: str | Path = "data") -> dict[str, np.ndarray]:
    """The demonstrations a trained base policy learned from (its spec in ``policy.metadata``),
    after checking that the dataset file is the one it was trained on (its SHA-256): a
    different file swapped in would give its uncertainty metric other states than pi_b saw."""
    spec = BasePolicySpec(**policy.metadata["spec"])
    path, want = spec.dataset_path(data_dir), policy.metadata.get("dataset_sha256")
    have = file_sha256(path) if want is not None and path.is_file() else want
    if have != want:
        raise ValueError(f"{path} is not the dataset this {spec.task} {spec.kind} base policy was trained on "
                         f"(SHA-256 {have[:12]}, trained on {want[:12]}): restore that file, or "
                         "retrain the base policy on this one (notebook 03, `dvc repro`)")
    return load_training_data(spec, data_dir)


def held_out_demos(spec: BasePolicySpec, data_dir: str | Path = "data") -> list[np.ndarray]:
    """The states of each demonstration of the spec's file that the policy did not train on."""
    seen = set(load_training_data(spec, data_dir)["demo_names"])
    full = load_dataset(spec, data_dir)
    return [full["obs"][full["episode"] == i] for i, name in enumerate(full["demo_names"]) if name not in seen]


def train_base_policy(spec: BasePolicySpec, data_dir: str | Path = "data", device: str = "auto",
                      progress: bool = True, callback: Callable[[int, BasePolicy], None] | None = None,
                      callback_every: int = 1000) -> tuple[BasePolicy, list[float]]:
    """Behaviour-clone ``spec`` on its data; returns the policy (with ``.metadata``) and the loss curve.

    The metadata (task, the spec, the dataset's SHA-256, demonstrations and samples used) is
    what :meth:`BasePolicy.save` should write with it: ``policy.save(path, **policy.metadata)``.
    ``callback(step, policy)`` runs every ``callback_every`` steps, e.g. to evaluate rollouts.
    """
    path = spec.dataset_path(data_dir)
    data = load_training_data(spec, data_dir)
    policy = spec.build().to(resolve_device(device))
    losses = train_bc(policy, data["obs"], data["actions"], data["episode"], steps=spec.steps,
                      batch_size=spec.batch_size, lr=spec.lr, lr_min=spec.lr_min, ema_decay=spec.ema_decay,
                      seed=spec.seed,
                      progress=progress,
                      callback=None if callback is None else lambda step: callback(step, policy),
                      callback_every=callback_every)
    policy.metadata = {
        "task": spec.task, "spec": asdict(spec), "dataset": str(path), "dataset_sha256": file_sha256(path),
        "demos": int(len(np.unique(data["episode"]))), "samples": int(len(data["obs"])),
    }
    return policy, losses
