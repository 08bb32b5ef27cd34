# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     notebook_metadata_filter: -jupytext.text_representation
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
# Can-MH 0.40, Square-PH 0.55; diffusion Can-MH 0.65, Square-MH 0.19; MLP Lift about 0.7;
# diffusion on Franka Kitchen Complete a normalized reward (completed sub-tasks / 4) of 0.69.
# What sets a policy's strength (dataset, filter key, number of demonstrations, steps) is a
# spec in `params/03_base_policies.yaml`; the values there were chosen with
# `studies/base_policy_sweep.py` on evaluation seed 0, and the success here is measured on
# other episodes (`eval_seed`). This notebook trains one policy (`name`); the pipeline runs it
# once per policy, and notebook 04 gathers them into `results/base_policies.csv`.

# %% tags=["parameters"]
name = "lift-gmm"  # the policy to train: a key of `policies`
policies = {  # name -> spec (uarrl.experiments.base_policies.BasePolicySpec); the params file has them all
    "lift-gmm": {"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 1000},
}
eval_episodes = 50  # episodes of the final evaluation (95% Wilson interval)
eval_seed = 1
curve_points = 0  # rollout evaluations during training (evenly spaced), of curve_episodes each
curve_episodes = 10
workers = 2  # evaluation worker processes
horizon = None  # None: the task's own episode length; the smoke profile shortens the evaluation
device = "auto"
profile = "quick"  # budget profile (params/profile.yaml): its folders hold every file
root = ".."  # the project root, seen from notebooks/

# %%
import time

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uarrl.envs.kitchen import normalized_score
from uarrl.episodes import rollouts, save_rollouts
from uarrl.evaluation import mean_interval, success_interval
from uarrl.experiments.base_policies import (PAPER_BASE_SCORE, PAPER_BASE_SUCCESS, BasePolicySpec, dataset_label,
                                             train_base_policy)
from uarrl.experiments.layout import Layout
from uarrl.io import write_json
from uarrl.plotting import save_figure

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
checkpoints, figures, results = layout.base_policies, layout.figures, layout.results / "base_policies"
if name not in policies:
    raise ValueError(f"no base policy named {name!r} in the params; choose from {sorted(policies)}")
spec = BasePolicySpec.from_params(name, policies[name])
paper = PAPER_BASE_SUCCESS.get((spec.task, spec.kind))
paper_score = PAPER_BASE_SCORE.get((spec.task, spec.kind))
print(f"{name}: {spec.kind} on {spec.task} {dataset_label(spec)}, {spec.steps} steps, ensemble of {spec.ensemble}; "
      f"the paper's base success: {paper}" + (f", normalized reward {paper_score}" if spec.is_kitchen else ""))

# %% [markdown]
# ## 1. Train
# Behaviour cloning minimises each policy's own loss: the mixture's negative log-likelihood on
# windows of 10 steps (GMM-RNN), the denoising error $\|\epsilon - \epsilon_\theta(a_k, k, s)\|^2$
# (diffusion), the squared error (MLP). With `curve_points > 0` the policy is also played for
# `curve_episodes` episodes at evenly spaced steps: how its strength grows with training is
# how the number of steps was chosen.

# %%
curve, eval_time = [], []


def during(step, policy):
    t0 = time.perf_counter()
    records = rollouts(spec.task, policy, episodes=curve_episodes, seed=eval_seed + 1, workers=workers, progress=False,
                       horizon=horizon)
    curve.append({"step": step, "success": float(np.mean([r["success"] for r in records]))})
    eval_time.append(time.perf_counter() - t0)


start = time.perf_counter()
every = max(spec.steps // curve_points, 1) if curve_points else spec.steps + 1
policy, losses = train_base_policy(spec, layout.data, device=device, callback=during, callback_every=every)
train_s = time.perf_counter() - start - sum(eval_time)
policy.save(checkpoints / f"{name}.pt", **policy.metadata)
print(f"trained in {train_s:.0f} s on {policy.metadata['demos']} demonstrations ({policy.metadata['samples']} samples)")

# %% [markdown]
# ## 2. Evaluate
# The policy is played alone for `eval_episodes` seeded episodes in worker processes; an
# ensemble acts with member 0, as the paper's authors executed member 0. GMM and diffusion
# policies sample their actions: the residual learner sees exactly this stochastic behaviour.
# The visited states are kept for the calibration of the uncertainty threshold (notebook 04).
# On Franka Kitchen success means all four sub-tasks; the paper reports the normalized reward,
# the mean share of sub-tasks completed, here with a bootstrap 95% interval.

# %%
start = time.perf_counter()
records = rollouts(spec.task, policy, episodes=eval_episodes, seed=eval_seed, workers=workers, record_obs=True,
                   desc=f"{name} evaluation", horizon=horizon)
save_rollouts(checkpoints / f"{name}_rollouts.npz", records)
wins = sum(r["success"] for r in records)
low, high = success_interval(wins, eval_episodes)
summary = {
    "row": {"task": spec.task, "policy": spec.kind, "dataset": dataset_label(spec), "episodes": eval_episodes,
            "success": wins / eval_episodes, "ci_low": round(low, 4), "ci_high": round(high, 4)},
    "name": name, "paper_success": paper, "train_s": round(train_s, 1),
    "eval_s": round(time.perf_counter() - start, 1), "steps": spec.steps, "ensemble": spec.ensemble,
    "demos": policy.metadata["demos"], "samples": policy.metadata["samples"],
    "final_loss": float(np.mean(losses[-100:])), "mean_episode_steps": float(np.mean([r["steps"] for r in records])),
    "curve": curve,
}
print(f"{name}: success {wins}/{eval_episodes} = {wins / eval_episodes:.2f}, 95% interval [{low:.2f}, {high:.2f}]")
if spec.is_kitchen:
    scores = normalized_score(spec.task, [r["return"] for r in records])
    score_low, score_high = mean_interval(scores)
    summary["row"].update(score=float(scores.mean()), score_low=round(score_low, 4), score_high=round(score_high, 4))
    summary["paper_score"] = paper_score
    print(f"{name}: normalized reward {scores.mean():.2f}, 95% interval [{score_low:.2f}, {score_high:.2f}]")

# %% [markdown]
# ## 3. Pictures: the loss curve, and success (kitchen: also the normalized reward) against the
# paper's starting point

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 4), gridspec_kw={"width_ratios": [2, 1]})
smooth = pd.Series(losses).rolling(max(len(losses) // 50, 1), min_periods=1).mean()
axes[0].plot(np.arange(1, len(losses) + 1), smooth)
axes[0].set(title=f"{name}: behaviour-cloning loss (running mean)", xlabel="gradient step", ylabel="loss")
if curve:
    twin = axes[0].twinx()
    twin.plot([c["step"] for c in curve], [c["success"] for c in curve], "o-", color="tab:green")
    twin.set(ylabel=f"success ({curve_episodes} episodes)", ylim=(0, 1.05))
    twin.grid(False)
bars = [("success", wins / eval_episodes, low, high, paper)]
if spec.is_kitchen:
    bars.append(("normalized reward", summary["row"]["score"], score_low, score_high, paper_score))
for x, (label, value, lo, hi, reference) in enumerate(bars):
    axes[1].bar([x], [value], color="tab:blue", width=0.5)
    axes[1].errorbar([x], [value], yerr=[[value - lo], [hi - value]], ecolor="black", capsize=6)
    if reference is not None:
        axes[1].fill_between([x - 0.4, x + 0.4], reference - 0.15, reference + 0.15, color="grey", alpha=0.2, lw=0)
        axes[1].plot([x - 0.4, x + 0.4], [reference] * 2, color="black", lw=2, label="paper")
        axes[1].legend()
axes[1].set(xlim=(-1, len(bars)), ylim=(0, 1.05), title=f"{eval_episodes} episodes, 95% interval")
axes[1].set_xticks(range(len(bars)), [label for label, *_ in bars])
fig.tight_layout()
save_figure(fig, figures / f"base_policy_{name}", dpi=110, formats=("png",))

# %%
write_json(results / f"{name}.json", summary)

# %% [markdown]
# ## Summary
# Each base policy is trained until its success sits near the paper's starting point, so the residual has the
# room to improve the paper had; its success is measured on other episodes than the ones its spec was chosen on,
# with a 95% interval.
#
# ## Exercises
# 1. Train `lift-gmm` for half its steps (halve `steps` in its spec in `policies`): how far does success fall, and does the interval still overlap the paper's 0.80?
# 2. Compare the GMM and the MLP on Lift: which one's rollouts spread more, and why does the critic ablation (notebook 06) need both?
