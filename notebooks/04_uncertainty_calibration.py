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
# # Uncertainty calibration: does U(s) predict where the base policy fails?
#
# The method trusts the base action where its uncertainty is below the threshold,
# $a_c = a_b$ if $U(s) < \tau$ else $a_b + a_r$ (Eq. 5), with $\tau = U \cdot e^{-t/\lambda}$
# (Eq. 6). That is only sensible if $U(s)$ is high where the base policy goes wrong. This
# notebook measures both metrics on the base policies of notebook 03:
#
# * **distance to data** (Eq. 3): $U_d(s) = \min_{d \in D} \lVert d - s \rVert$ on normalised
#   states, $D$ the states the policy was trained on;
# * **ensemble variance** (Eq. 4): the variance of the members' sampled actions, averaged
#   over action dimensions (the diffusion ensembles).
#
# It runs once per family of base policies (the main job's Lift GMM, the rest of robosuite's, Franka
# Kitchen's), so each family's runs need only its own base policies. For every state of the evaluation episodes of each base policy
# (50 in the paper profile) it asks how well U tells
# states of failed episodes from states of successful ones (AUROC), and it chooses the initial
# threshold U per task as a quantile of U on the successful episodes' states, set beside the
# paper's Table 3. The paper's distance values are in the units of the authors' code (squared
# distance / number of dataset rows on raw observations), shown as `distance-authors`.

# %% tags=["parameters"]
family = "lift"  # which family of base policies (a DVC stage each): lift, robosuite or kitchen
policies = {"lift": ["lift-gmm"], "robosuite": ["can-gmm", "square-gmm", "lift-mlp", "can-diffusion", "square-diffusion"],
            "kitchen": ["kitchen-complete-diffusion", "kitchen-partial-diffusion", "kitchen-mixed-diffusion"]}
quantile = 0.9  # U is this quantile of U(s) over states of successful base-policy episodes
seed = 0
device = "auto"
profile = "quick"  # budget profile (params/profile.yaml): its folders hold every file
root = ".."  # the project root, seen from notebooks/

# %%
import json

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uarrl.episodes import load_rollouts
from uarrl.experiments.base_policies import BasePolicySpec, base_training_data, held_out_demos
from uarrl.experiments.calibration import (PAPER_U, along_episodes, make_metric, separation,
                                           threshold_from_rollouts)
from uarrl.experiments.layout import Layout
from uarrl.experiments.results import write_rows
from uarrl.io import write_json
from uarrl.plotting import save_figure
from uarrl.policies import Ensemble, load_policy

sns.set_theme(style="whitegrid")
if family not in policies:
    raise ValueError(f"unknown family {family!r}; the params list {sorted(policies)}")
policies = policies[family]
layout = Layout(profile, root)
checkpoints, figures, results = layout.base_policies, layout.figures, layout.results

# %% [markdown]
# ## 1. Where the base policies start
# Notebook 03 trained and evaluated each base policy; here are all of them against the paper's
# starting points (black; grey band +-0.15), with 95% intervals: success (Wilson), and for
# Franka Kitchen the normalized reward (bootstrap), which is what the paper reports there.

# %%
summaries = {n: json.loads((results / "base_policies" / f"{n}.json").read_text()) for n in policies}
base_table = pd.DataFrame([s["row"] for s in summaries.values()], index=list(summaries))
write_rows(results / f"base_policies_{family}.csv", base_table, key=["task", "policy"])
kitchen = base_table["task"].str.startswith("kitchen")
shown = pd.DataFrame({
    "value": np.where(kitchen, base_table.get("score"), base_table["success"]).astype(float),
    "low": np.where(kitchen, base_table.get("score_low"), base_table["ci_low"]).astype(float),
    "high": np.where(kitchen, base_table.get("score_high"), base_table["ci_high"]).astype(float),
    "paper": [s.get("paper_score") if k else s["paper_success"] for s, k in zip(summaries.values(), kitchen)],
}, index=base_table.index)
fig, ax = plt.subplots(figsize=(1.6 * len(shown) + 2, 4))
x = np.arange(len(shown))
ax.bar(x, shown["value"], color=sns.color_palette(n_colors=len(x)))
ax.errorbar(x, shown["value"], fmt="none", ecolor="black", capsize=4,
            yerr=[shown["value"] - shown["low"], shown["high"] - shown["value"]])
for i, paper in enumerate(shown["paper"]):
    if paper is not None and np.isfinite(paper):
        ax.fill_between([i - 0.4, i + 0.4], paper - 0.15, paper + 0.15, color="grey", alpha=0.25, lw=0)
        ax.plot([i - 0.4, i + 0.4], [paper] * 2, color="black", lw=2)
ax.set_xticks(x, [f"{n}\n{d}" for n, d in zip(base_table.index, base_table["dataset"])], fontsize=8)
ax.set(ylim=(0, 1.05), ylabel="success rate (kitchen: normalized reward)", title="base policies over "
       f"{int(base_table['episodes'].iloc[0])} episodes (black: the paper's)")
fig.tight_layout()
save_figure(fig, figures / f"base_policies_{family}", dpi=110, formats=("png",))
base_table.assign(paper=shown["paper"], train_s=[s["train_s"] for s in summaries.values()])

# %% [markdown]
# ## 2. U along the evaluation episodes, and on held-out demonstrations
# Each base policy comes with the states its evaluation episodes visited. The distance metric
# is built from exactly the demonstrations the policy was trained on; the demonstrations of the
# same file that it did not see (the `valid` split) show what U looks like on good behaviour
# the metric has not memorised (the kitchen policies train on every episode of their file, so
# they have none). On Franka Kitchen an episode succeeds when all four sub-tasks are done; where
# no evaluation episode did, U is the quantile over all visited states.

# %%
measured, rows = {}, []
for name in policies:
    policy = load_policy(checkpoints / f"{name}.pt")
    spec = BasePolicySpec(**policy.metadata["spec"])
    train = base_training_data(policy, layout.data)  # checks the file is the one pi_b trained on
    records = load_rollouts(checkpoints / f"{name}_rollouts.npz")
    held_out = held_out_demos(spec, layout.data)
    success = [r["success"] for r in records]
    metrics = ["distance", "distance-authors"] + (["ensemble", "ensemble-std"] if isinstance(policy, Ensemble) else [])
    for metric_name in metrics:
        metric = make_metric(metric_name, policy, train["obs"], device=device)
        u = along_episodes(metric, [r["obs"] for r in records], seed=seed)
        u_demo = along_episodes(metric, held_out, seed=seed)
        threshold = threshold_from_rollouts(u, success, quantile)
        all_u = np.concatenate(u)
        paper = PAPER_U.get((spec.task, spec.kind, metric_name.replace("-authors", "").replace("-std", "")))
        comparable = metric_name in ("distance-authors", "ensemble-std")  # the units of the paper's table
        rows.append({"policy": name, "task": spec.task, "base": spec.kind, "metric": metric_name,
                     "episodes": len(records), "success": float(np.mean(success)), **separation(u, success),
                     "heldout_demos": len(held_out),
                     "median_U_heldout": float(np.median(np.concatenate(u_demo))) if u_demo else np.nan,
                     "median_U_success": float(np.median(np.concatenate([v for v, s in zip(u, success) if s] or [[np.nan]]))),
                     "median_U_failure": float(np.median(np.concatenate([v for v, s in zip(u, success) if not s] or [[np.nan]]))),
                     "quantile": quantile, "U": threshold, "base_fraction_at_U": float(np.mean(all_u < threshold)),
                     "paper_U": paper[0] if paper and comparable else np.nan,
                     "paper_decay": paper[1] if paper else np.nan})
        measured[name, metric_name] = (u, success, threshold, u_demo)
table = pd.DataFrame(rows)
table.round(4)

# %% [markdown]
# `base_fraction_at_U` is the share of all visited states on which the gate keeps the base
# action at the start of learning; it falls as tau decays. An AUROC well above 0.5 means the
# residual's exploration starts where the base policy's failures are.
#
# ## 3. Pictures: U on held-out demonstrations, successful and failed episodes, and along time

# %%
shown = [(n, m) for n in policies for m in ("distance", "ensemble") if (n, m) in measured]
fig, axes = plt.subplots(len(shown), 2, figsize=(13, 2.8 * len(shown)), squeeze=False)
for (name, metric_name), (ax_hist, ax_time) in zip(shown, axes):
    u, success, threshold, u_demo = measured[name, metric_name]
    groups = [("held-out demos", v) for v in u_demo] + [("success" if s else "failure", v) for v, s in zip(u, success)]
    frame = pd.DataFrame({"U": np.concatenate([v for _, v in groups]),
                          "states of": np.concatenate([np.full(len(v), g) for g, v in groups])})
    frame = frame[frame["U"] > 0]
    sns.histplot(data=frame, x="U", hue="states of", stat="density", common_norm=False, log_scale=True,
                 element="step", palette={"held-out demos": "tab:blue", "success": "tab:green", "failure": "tab:red"},
                 ax=ax_hist)
    ax_hist.axvline(threshold, color="black", ls="--", label="U")
    row = table[(table.policy == name) & (table.metric == metric_name)].iloc[0]
    ax_hist.set(title=f"{name}, {metric_name}: AUROC states {row.auroc_states:.2f}, "
                f"episodes {row.auroc_episodes:.2f}")
    for v, s in list(zip(u, success))[:12]:  # the first 12 evaluation episodes
        ax_time.plot(v, color="tab:green" if s else "tab:red", lw=0.8, alpha=0.7)
    ax_time.axhline(threshold, color="black", ls="--")
    ax_time.set(yscale="log", xlabel="env step", ylabel="U(s)", title=f"{name}: U along 12 episodes (--: U)")
fig.tight_layout()
save_figure(fig, figures / f"uncertainty_calibration_{family}", dpi=100, formats=("png",))

# %% [markdown]
# ## 4. U per task, beside the paper's
# The runs of notebook 05 start tau at the calibrated U. The paper's values are only
# comparable in the authors' units (`distance-authors`, `ensemble-std`); they also depend on
# the dataset (its size enters the authors' distance), so ours differ.

# %%
table[["policy", "metric", "U", "paper_U", "median_U_heldout", "median_U_success", "median_U_failure", "paper_decay", "auroc_states", "auroc_episodes", "base_fraction_at_U"]]

# %%
write_rows(results / f"calibration_{family}.csv", table, key=["policy", "metric"])  # other policies' rows stay
for name in policies:  # one file per base policy: its runs depend on it alone
    U = {m: float(t) for (n, m), (_, _, t, _) in measured.items() if n == name}
    write_json(layout.calibration(name), {"quantile": quantile, "U": U})

# %% [markdown]
# ## Summary
# U(s) is useful only where it is high on the states of failed episodes: the AUROC says how well each metric
# tells failures from successes, and U, the threshold's start, is a quantile of U over the successful episodes'
# states.
#
# ## Exercises
# 1. Set `quantile` to 0.5: by how much does U fall, and on what share of a successful episode's states would the gate start open?
# 2. On which task does distance to data separate failures best, and does ensemble variance do better on the diffusion policies?
