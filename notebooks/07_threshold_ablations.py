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
# # How the threshold tau should decay (Sec. V-F)
#
# The gate executes the base action wherever $U(s) < \tau$, so $\tau$ decides how much of the
# state space the residual may explore. The paper decays it exponentially (Eq. 6),
# $\tau = U e^{-\text{step}/\text{decay rate}}$, and compares
#
# * **strategies**: decay to 0 (the method), decay to a minimum (here 0.25 U), a constant
#   $\tau = U$. It found decay to 0 most stable; with a minimum the share of base actions rises
#   again once $\tau$ reaches it; a constant $\tau$ keeps the residual near the base policy's
#   performance;
# * **decay rates**: fast decay explores aggressively and dips, slow decay converges slowly.
#
# All runs: GMM base on Lift, distance to data, the calibrated U.

# %% tags=["parameters"]
strategies = {"exponential to 0": "lift-gmm_ours-distance"}  # curve label -> run cell
decay_rates = ["lift-gmm_ours-distance"]  # run cells, labelled by their decay rate
target_success = 0.95
profile = "quick"
root = ".."

# %%
import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns

from uarrl.experiments.layout import Layout
from uarrl.experiments.results import cell_settings, load_cells, summarize
from uarrl.io import atomic_path
from uarrl.plotting import learning_curves, save_figure, stamp

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
rates = {cell: f"decay rate {cell_settings(layout.runs, cell)['decay_rate']:,.0f}" for cell in decay_rates}
by_strategy = load_cells(layout.runs, list(strategies.values())).assign(
    label=lambda f: f["cell"].map({c: l for l, c in strategies.items()}))
by_rate = load_cells(layout.runs, decay_rates).assign(label=lambda f: f["cell"].map(rates))

# %% [markdown]
# ## Strategies: success and the share of base actions

# %%
fig, axes = plt.subplots(1, 2, figsize=(10.5, 3.8))
learning_curves(axes[0], by_strategy, title="success")
learning_curves(axes[1], by_strategy, y="base_action_fraction", ylabel="base actions (evaluation)",
                title="share of base actions")
axes[0].legend(title="tau", fontsize=8)
axes[1].get_legend().remove()
stamp(fig, profile, by_strategy)
fig.tight_layout(rect=(0, 0.04, 1, 1))
save_figure(fig, layout.figures / "threshold_strategies")
plt.show()

# %% [markdown]
# ## Decay rates

# %%
fig, ax = plt.subplots(figsize=(5.5, 3.8))
learning_curves(ax, by_rate, title="decay rate of tau")
ax.legend(fontsize=8)
stamp(fig, profile, by_rate)
fig.tight_layout(rect=(0, 0.05, 1, 1))
save_figure(fig, layout.figures / "decay_rates")
plt.show()

# %%
table = pd.concat([summarize(by_strategy, target_success).assign(ablation="strategy"),
                   summarize(by_rate, target_success).assign(ablation="decay rate")], ignore_index=True)
table["label"] = table["cell"].map({**{c: l for l, c in strategies.items()}, **rates})
with atomic_path(layout.results / "threshold_ablations.csv") as tmp:
    table.to_csv(tmp, index=False)
table

# %% [markdown]
# ## Summary
# How tau decays decides how much of the state space the residual may act on: to 0 hands the policy over to
# the residual in the end, a minimum keeps the base policy in its most certain states, a constant keeps the residual
# near the base policy's performance. The decay rate trades early dips against slow convergence.
#
# ## Exercises
# 1. Read the share of base actions of the `tau-minimum` cell: when does it stop falling, and at which tau?
# 2. Halve the decay rate of the default cell (`decay_scale: 0.5` as a new condition): what happens to the share of base actions and to the dip?
