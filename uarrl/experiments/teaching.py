"""The main job's 2-D figures: claims of the paper on PointGap (:mod:`uarrl.envs.point_gap`), where a run
takes about a minute on one core.

A :class:`TeachingSpec` is one run: 50 noisy demonstrations from the middle of the wall (plus ``play``
episodes of undirected play, :func:`uarrl.envs.make_play`), a Gaussian base policy cloned from them (an
ensemble of ``members`` where Eq. 4 needs one; member 0 acts), U calibrated on held-out demonstrations,
and Algorithm 1 (:func:`uarrl.algorithm.run`) in an environment that may ``drift`` (a push the
demonstrations never felt, over the states where the base is certain). Notebook 10 runs a few settings of
each claim over seeds (:func:`run_specs`) and draws them with what explains them (:func:`uncertainty_map`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
import pandas as pd

from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig, run
from uarrl.envs import make, make_demonstrations, make_play
from uarrl.policies import GaussianMLPPolicy, train_bc
from uarrl.schedules import Constant, ExponentialDecay
from uarrl.uncertainty import DistanceToData, EnsembleVariance, calibrate
from uarrl.utils import check_number, map_jobs, seed_everything, torch_threads

METHODS = ("ours", "rpl")
METRICS = ("distance", "ensemble")
SCHEDULES = ("exponential", "constant")


@dataclass(frozen=True)
class TeachingSpec:
    setting: str = "ours"  # the curve's label
    seed: int = 0
    method: str = "ours"  # ours (gated, Eq. 5) | rpl (the residual at every step)
    metric: str = "distance"  # distance (Eq. 3) | ensemble (Eq. 4; needs members >= 2)
    members: int = 1  # base policies cloned (different seeds); member 0 acts
    play: int = 0  # play episodes added to the demonstrations (the base clones both; U_d measures both)
    drift: float = 0.0  # the learner's environment pushes the point down by this much per step
    schedule: str = "exponential"  # exponential (Eq. 6) | constant (tau = U)
    minimum: float = 0.0  # exponential decay's floor, as a fraction of U
    decay_rate: float = 5000.0  # Eq. 6
    critic_input: str = "combined"  # combined Q(s, a_b + a_r) (Eq. 8) | residual Q(s, a_r) (Eq. 7)
    demo_noise: float = 0.3
    demo_start_y: float = 0.4  # the demonstrations start at |y| <= this (0.9: the whole left edge, windy bands too)
    num_demos: int = 50
    bc_steps: int = 3000
    quantile: float = 0.95  # U: this quantile of U(s) over held-out demonstration states
    total_steps: int = 8000
    eval_every: int = 1000
    eval_episodes: int = 50
    hidden: int = 64  # the residual's actor and critic width

    def __post_init__(self):
        for name, allowed in (("method", METHODS), ("metric", METRICS), ("schedule", SCHEDULES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"TeachingSpec.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.metric == "ensemble" and self.method == "ours" and self.members < 2:
            raise ValueError(f"TeachingSpec {self.setting!r}: ensemble variance needs members >= 2, got {self.members}")
        for name in ("members", "num_demos", "bc_steps", "total_steps", "eval_every", "eval_episodes", "hidden"):
            check_number(self, name, "[1, inf)", integer=True)
        for name in ("play", "seed"):
            check_number(self, name, "[0, inf)", integer=True)
        check_number(self, "minimum", "[0, 1]")
        check_number(self, "demo_start_y", "(0, 0.9]")
        check_number(self, "decay_rate", "(0, inf)")
        check_number(self, "drift", "[0, 0.1]")


def specs(settings: dict[str, dict], seeds: list[int], **common) -> list[TeachingSpec]:
    """One spec per setting (its label -> overrides of :class:`TeachingSpec`) and seed; ``common`` applies to all."""
    if not settings or not seeds:
        raise ValueError(f"a claim needs settings and seeds, got {sorted(settings or {})} and {seeds}")
    return [TeachingSpec(**{**common, **(overrides or {}), "setting": label, "seed": seed})
            for label, overrides in settings.items() for seed in seeds]


def data(spec: TeachingSpec) -> tuple[dict, dict]:
    """The base policy's training data (demonstrations, then play) and held-out demonstrations for U."""
    kwargs = {"noise": spec.demo_noise, "start_y_range": spec.demo_start_y}
    demos = make_demonstrations(spec.num_demos, seed=spec.seed, **kwargs)
    held_out = make_demonstrations(max(spec.num_demos // 5, 5), seed=spec.seed + 10_000, **kwargs)
    if spec.play:
        play = make_play(spec.play, seed=spec.seed + 20_000)
        demos = {k: np.concatenate([demos[k], play[k]]) for k in ("obs", "actions")}
    return demos, held_out


def setup(spec: TeachingSpec):
    """The base policy (member 0 of the cloned ones), the uncertainty metric and U of a spec."""
    seed_everything(spec.seed)
    demos, held_out = data(spec)
    members = [GaussianMLPPolicy(obs_dim=2, act_dim=2) for _ in range(spec.members)]
    with torch_threads(1):
        for i, member in enumerate(members):
            train_bc(member, demos["obs"], demos["actions"], steps=spec.bc_steps, seed=spec.seed * 100 + i)
    if spec.method == "rpl":
        return members[0], None, 0.0
    metric = DistanceToData(demos["obs"]) if spec.metric == "distance" else EnsembleVariance(members)
    return members[0], metric, calibrate(metric, held_out["obs"], quantile=spec.quantile)


def schedule(spec: TeachingSpec, U: float):
    if spec.schedule == "constant":
        return Constant(U)
    return ExponentialDecay(U, spec.decay_rate, minimum=spec.minimum * U)


def run_spec(spec: TeachingSpec) -> pd.DataFrame:
    """One run's evaluations (success rate, share of base actions, tau, ...) beside its full settings."""
    base, metric, U = setup(spec)
    sac = SACConfig(hidden_sizes=(spec.hidden, spec.hidden), actor_lr=1e-3, critic_lr=1e-3, gamma=0.97,
                    batch_size=128, learning_starts=500, critic_input=spec.critic_input, device="cpu")
    cfg = RunConfig(total_steps=spec.total_steps, eval_every=spec.eval_every, eval_episodes=spec.eval_episodes,
                    seed=spec.seed, progress=False)
    env_kwargs = {"drift": spec.drift}
    records, _ = run(make("point-gap", **env_kwargs), make("point-gap", **env_kwargs), base, metric,
                     schedule(spec, U) if metric is not None else Constant(0.0), sac, cfg)
    # cell and run_id as the pipeline's records name them, so uarrl.experiments.results reads these too
    return pd.DataFrame(records).assign(U=U, **asdict(spec), cell=spec.setting, run_id=f"{spec.setting}_s{spec.seed}")


def run_specs(specs_: list[TeachingSpec], workers: int = 2) -> pd.DataFrame:
    """Every run of ``specs_``, ``workers`` side by side, as one tidy frame."""
    return pd.concat(map_jobs(run_spec, specs_, workers, desc="PointGap runs", unit="run"), ignore_index=True)


def uncertainty_map(spec: TeachingSpec, resolution: int = 81) -> tuple[np.ndarray, np.ndarray, float]:
    """U(s) of a spec's metric over the square (its grid axis, the values, U): where the gate opens at tau."""
    _, metric, U = setup(replace(spec, method="ours"))
    xs = np.linspace(-1, 1, resolution)
    grid = np.stack(np.meshgrid(xs, xs), -1).reshape(-1, 2).astype(np.float32)
    return xs, np.asarray(metric(grid)).reshape(resolution, resolution), U
