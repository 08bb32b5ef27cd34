# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Base policies: GMM-RNN, diffusion, deterministic MLP, ensembles
#
# Residual RL refines a pretrained policy $\pi_b$. The paper uses two *stochastic* kinds:
# robomimic's **BC-RNN-GMM** (an LSTM whose head is a 5-mode Gaussian mixture over the
# action) and DPPO's **diffusion policy** (DDPM, 20 denoising steps), plus a **deterministic
# MLP** for the critic ablation. Ensemble variance (Eq. 4) needs an **ensemble** of
# independently seeded diffusion policies.
#
# The residual learner needs the room to improve that the paper had, so each policy is
# trained until its success is close to the paper's starting point: GMM Lift-MH 0.80,
# Can-MH 0.40, Square-PH 0.55; diffusion Can-MH 0.65, Square-MH 0.19; MLP Lift about 0.7.
# What sets a policy's strength (dataset, filter key, number of demonstrations, steps) is a
# spec in `params/02_base_policies.yaml`; the values there were chosen with
# `benchmarks/base_policy_sweep.py` on evaluation seed 0, and the table below is measured on
# other episodes (`eval_seed`).

# %% tags=["parameters"]
policies = {  # name -> spec (uarrl.experiments.base_policies.BasePolicySpec); the params file has them all
    "lift-gmm": {"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 1000},
}
only = None  # a list of names to train a subset, e.g. ["lift-gmm"]
eval_episodes = 50  # episodes of the final evaluation (95% Wilson interval)
eval_seed = 1
curve_points = 0  # rollout evaluations during training (evenly spaced), of curve_episodes each
curve_episodes = 10
workers = 2  # evaluation worker processes
device = "auto"
data_dir = "../data"
checkpoints_dir = "../runs/base_policies"
figures_dir = "../figures"
results_dir = "../results"

# %%
import json
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uarrl.evaluation import rollouts, save_rollouts, success_interval
from uarrl.experiments.base_policies import PAPER_BASE_SUCCESS, BasePolicySpec, dataset_label, train_base_policy
from uarrl.io import atomic_path

sns.set_theme(style="whitegrid")
checkpoints, figures, results = Path(checkpoints_dir), Path(figures_dir), Path(results_dir)
for folder in (checkpoints, figures, results):
    folder.mkdir(parents=True, exist_ok=True)
specs = {name: BasePolicySpec.from_params(name, p) for name, p in policies.items()}
if only is not None:
    missing = sorted(set(only) - set(specs))
    if missing:
        raise ValueError(f"only: {missing} are not among the policies {sorted(specs)}")
    specs = {name: specs[name] for name in only}
pd.DataFrame({name: {"task": s.task, "kind": s.kind, "data": dataset_label(s), "steps": s.steps,
                     "ensemble": s.ensemble} for name, s in specs.items()}).T

# %% [markdown]
# ## 1. Train and evaluate
# Behaviour cloning minimises each policy's own loss: the mixture's negative log-likelihood on
# windows of 10 steps (GMM-RNN), the denoising error $\|\epsilon - \epsilon_\theta(a_k, k, s)\|^2$
# (diffusion), the squared error (MLP). Each policy is then played alone for `eval_episodes`
# seeded episodes in worker processes; an ensemble acts with member 0, as the paper's authors
# executed member 0. GMM and diffusion policies sample their actions: the residual learner
# sees exactly this stochastic behaviour. The visited states are kept for the calibration of
# the uncertainty threshold (notebook 03).

# %%
rows, training, losses_by_name, curves = [], {}, {}, []
for name, spec in specs.items():
    every = max(spec.steps // curve_points, 1) if curve_points else spec.steps + 1
    eval_time = []

    def during(step, policy, name=name, spec=spec):
        t0 = time.perf_counter()
        records = rollouts(spec.task, policy, episodes=curve_episodes, seed=eval_seed + 1, workers=workers,
                           progress=False)
        curves.append({"name": name, "step": step, "success": np.mean([r["success"] for r in records])})
        eval_time.append(time.perf_counter() - t0)

    start = time.perf_counter()
    policy, losses = train_base_policy(spec, data_dir, device=device, callback=during, callback_every=every)
    train_s = time.perf_counter() - start - sum(eval_time)
    policy.save(checkpoints / f"{name}.pt", **policy.metadata)
    start = time.perf_counter()
    records = rollouts(spec.task, policy, episodes=eval_episodes, seed=eval_seed, workers=workers,
                       record_obs=True, desc=f"{name} evaluation")
    save_rollouts(checkpoints / f"{name}_rollouts.npz", records)
    wins = sum(r["success"] for r in records)
    low, high = success_interval(wins, eval_episodes)
    rows.append({"task": spec.task, "policy": spec.kind, "dataset": dataset_label(spec), "episodes": eval_episodes,
                 "success": wins / eval_episodes, "ci_low": round(low, 4), "ci_high": round(high, 4)})
    training[name] = {"train_s": round(train_s, 1), "eval_s": round(time.perf_counter() - start, 1),
                      "final_loss": float(np.mean(losses[-100:])), "demos": policy.metadata["demos"],
                      "samples": policy.metadata["samples"], "steps": spec.steps, "ensemble": spec.ensemble,
                      "mean_episode_steps": float(np.mean([r["steps"] for r in records])),
                      "paper_success": PAPER_BASE_SUCCESS.get((spec.task, spec.kind))}
    losses_by_name[name] = losses
    print(f"{name}: success {wins}/{eval_episodes} = {wins / eval_episodes:.2f} [{low:.2f}, {high:.2f}], "
          f"trained in {train_s:.0f} s")
table = pd.DataFrame(rows, index=list(specs))
table.assign(paper=[training[n]["paper_success"] for n in specs], train_s=[training[n]["train_s"] for n in specs])

# %% [markdown]
# ## 2. Pictures: loss curves, success against the paper's starting points
# Bars are the measured success with its 95% interval; black marks are the paper's base
# success for the same task, kind and data. The shaded band is the target of +-0.15.

# %%
fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
for name, losses in losses_by_name.items():
    smooth = pd.Series(losses).rolling(max(len(losses) // 50, 1), min_periods=1).mean()
    axes[0].plot(np.arange(1, len(losses) + 1), smooth, label=name)
axes[0].set(title="behaviour cloning loss (running mean)", xlabel="gradient step", ylabel="loss",
            yscale="symlog")
axes[0].legend()
x = np.arange(len(table))
axes[1].bar(x, table["success"], color=sns.color_palette()[: len(table)])
axes[1].errorbar(x, table["success"], yerr=[table["success"] - table["ci_low"], table["ci_high"] - table["success"]],
                 fmt="none", ecolor="black", capsize=4)
for i, name in enumerate(table.index):
    paper = training[name]["paper_success"]
    if paper is not None:
        axes[1].fill_between([i - 0.4, i + 0.4], paper - 0.15, paper + 0.15, color="grey", alpha=0.2, lw=0)
        axes[1].plot([i - 0.4, i + 0.4], [paper, paper], color="black", lw=2)
axes[1].set_xticks(x, [f"{n}\n{d}" for n, d in zip(table.index, table["dataset"])], fontsize=8)
axes[1].set(ylim=(0, 1.05), ylabel="success rate", title=f"base policy success over {eval_episodes} episodes "
            "(black: paper, grey: +-0.15)")
fig.tight_layout()
fig.savefig(figures / "base_policies.png", dpi=110)

# %% [markdown]
# With `curve_points > 0`, the success during training (fewer episodes, other seeds) shows how
# the strength of a policy grows with behaviour-cloning steps: stopping early is how a policy
# is kept at the paper's starting point.

# %%
if curves:
    curve = pd.DataFrame(curves)
    fig, ax = plt.subplots(figsize=(7, 4))
    sns.lineplot(data=curve, x="step", y="success", hue="name", marker="o", ax=ax)
    ax.set(title=f"success during training ({curve_episodes} episodes each)", xlabel="behaviour-cloning step",
           ylim=(0, 1.05))
    fig.tight_layout()
    fig.savefig(figures / "base_policies_training.png", dpi=110)

# %%
if only is None:  # the committed table covers every policy
    with atomic_path(results / "base_policies.csv") as tmp:
        table.to_csv(tmp, index=False)
    with atomic_path(results / "base_policies.json") as tmp:
        Path(tmp).write_text(json.dumps(training, indent=2) + "\n")
