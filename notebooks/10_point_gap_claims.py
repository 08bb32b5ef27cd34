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
# # The threshold's claims on the 2-D task (a teaching figure)
#
# Notebook 07 compares the paper's threshold strategies and decay rates on Lift, where a run that
# shows them takes hours. Here the same comparison runs on PointGap, in about a minute a run, so the
# main job can show it with 5 seeds. **This is a teaching figure on a 2-D task, not a result on the
# paper's tasks.**
#
# The learner's environment **drifts** (every step pushes the point down by `drift`), which the
# demonstrations never felt, so the residual has something to correct across the middle, where the
# demonstrations lie and distance to data $U_d(s)$ is small: a threshold $\tau$ that stays at $U$
# keeps the gate shut there. The paper's claims (its Section V, threshold ablations):
#
# * decaying $\tau$ to 0 is the most stable; decaying to a minimum converges lower, and its share of
#   base actions rises once the minimum is reached; a constant $\tau$ keeps the residual near the
#   base policy's performance;
# * a fast decay explores aggressively and dips; a slow one converges slowly.
#
# **What this task shows** (quick profile, 5 seeds x 6e3 steps, `results/quick/point_gap_claims_summary.csv`):
# the share of base actions separates as the paper describes (constant $U$: about 0.6 to the end; to 0:
# falling to about 0.3; a fast decay: 0 by 5e3 steps), while success does not: every setting reaches
# about 0.97, because here a drifting point soon leaves the demonstrations and opens even a constant
# gate. PointGap carries the mechanism, not the success claim.
#
# Everything is `uarrl.experiments.teaching`: a `TeachingSpec` per setting and seed, run by Algorithm 1.

# %% tags=["parameters"]
seeds = [0, 1]
common = {"drift": 0.03, "total_steps": 4000, "eval_every": 1000, "eval_episodes": 20}  # every run's TeachingSpec
# label -> TeachingSpec overrides; a label in both groups is one setting, run once
strategies = {"to 0, decay rate 5000": {}, "constant U": {"schedule": "constant"}}
decay_rates = {"decay rate 1500": {"decay_rate": 1500}, "to 0, decay rate 5000": {}}
target_success = 0.95
workers = 2
profile = "quick"
root = ".."

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uarrl.envs import make
from uarrl.envs.point_gap import draw
from uarrl.episodes import play_episode
from uarrl.experiments.layout import Layout
from uarrl.experiments.results import compare_at, summarize
from uarrl.experiments.teaching import TeachingSpec, run_specs, schedule, setup, specs, uncertainty_map
from uarrl.io import atomic_path
from uarrl.plotting import learning_curves, save_figure, stamp

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
by_strategy, by_rate = specs(strategies, seeds, **common), specs(decay_rates, seeds, **common)
runs = list(dict.fromkeys(by_strategy + by_rate))  # a setting in both groups runs once
print(f"{len(runs)} runs: {len(strategies)} strategies and {len(decay_rates)} decay rates x {len(seeds)} seeds")

# %% [markdown]
# ## Certain and wrong: the base policy under drift
# The base policy from seed 0's demonstrations, from the same starts, without and with the drift
# (green: reached the goal; red: hit the wall or timed out).

# %%
first = TeachingSpec(**common)
base, metric, U = setup(first)
fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
for ax, drift in zip(axes, (0.0, first.drift)):
    env = make("point-gap", drift=drift)
    episodes = [play_episode(env, base, seed=1000 + i, record_obs=True) for i in range(30)]
    draw(ax)
    for episode in episodes:
        ax.plot(*np.asarray(episode["obs"]).T, color="tab:green" if episode["success"] else "tab:red", lw=0.8)
    ax.set_title(f"drift {drift}: base success {np.mean([e['success'] for e in episodes]):.2f}")
fig.tight_layout()
save_figure(fig, layout.figures / "point_gap_drift", dpi=110, formats=("png",))
plt.show()

# %% [markdown]
# ## Where each strategy lets the residual act
# Orange: $U_d(s) \geq \tau$, the gate open (Eq. 5), at three steps of a run. A constant $\tau$ never
# opens the middle, where the drift pushes the point into the wall.

# %%
xs, u, U = uncertainty_map(first)
steps = [0, first.total_steps // 2, first.total_steps]
fig, axes = plt.subplots(len(strategies), len(steps), figsize=(3.3 * len(steps), 3.2 * len(strategies)), squeeze=False)
for row, (label, overrides) in zip(axes, strategies.items()):
    tau_of = schedule(TeachingSpec(**{**common, **overrides}), U)
    for ax, step in zip(row, steps):
        ax.contourf(xs, xs, (u >= tau_of(step)).astype(float), levels=[0.5, 1.5], colors=["tab:orange"], alpha=0.5)
        draw(ax)
        ax.set_title(f"{label}, step {step}\ntau = {tau_of(step):.3f}", fontsize=9)
fig.tight_layout()
save_figure(fig, layout.figures / "point_gap_gates", dpi=110, formats=("png",))
plt.show()

# %% [markdown]
# ## Run
# Every setting and seed, `workers` at a time; the records (one row per evaluation, with the run's
# full settings) go to `results/<profile>/point_gap_claims.csv`.

# %%
frame = run_specs(runs, workers)
with atomic_path(layout.results / "point_gap_claims.csv") as tmp:
    frame.to_csv(tmp, index=False)

# %% [markdown]
# ## Threshold strategies and decay rates
# Success rate and the share of executed actions that were the base policy's alone, mean over seeds
# with a 95% band.

# %%
for name, group in (("point_gap_strategies", strategies), ("point_gap_decay_rates", decay_rates)):
    part = frame[frame["setting"].isin(group)].assign(label=lambda f: f["setting"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    learning_curves(axes[0], part, hue_order=list(group), title=f"PointGap, drift {first.drift}: success")
    learning_curves(axes[1], part, y="base_action_fraction", ylabel="base actions (evaluation)",
                    hue_order=list(group), title="share of base actions")
    axes[1].get_legend().remove()
    stamp(fig, profile, part)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    save_figure(fig, layout.figures / name)
    plt.show()

# %% [markdown]
# Per setting: success at the start and the end (mean, min, max over seeds), how many seeds reached
# `target_success` and when; then success and the share of base actions at a few steps.

# %%
table = summarize(frame, target_success)
with atomic_path(layout.results / "point_gap_claims_summary.csv") as tmp:
    table.to_csv(tmp, index=False)
table

# %%
checkpoints = sorted({0, first.total_steps // 2, first.total_steps})
compare_at(frame, checkpoints).round(2).join(
    compare_at(frame, checkpoints, y="base_action_fraction").round(2), rsuffix=" (base share)")

# %% [markdown]
# ## Summary
# The threshold decides where the residual may act: a constant one keeps the gate shut over the
# demonstrations for good and leaves the base acting on most steps; one that decays hands the states
# over to the residual, the faster the decay the sooner (and the deeper the early dip). On this task
# the base's errors soon carry the point off the demonstrations, where every gate is open, so all the
# settings reach about the same success: the strategies differ in who acts, not in how well.
#
# ## Exercises
# 1. Start the demonstrations from the whole left edge (`demo_start_y: 0.9`) and set `drift` to 0.05: the base is
#    now certain and wrong almost everywhere (success near 0.05). Does the constant threshold fall behind?
# 2. When does the floor at 0.5 U stop the share of base actions from falling, and what happens after?
# 3. Halve `eval_episodes` and add seeds: which of the differences above survive the narrower budget per seed?
