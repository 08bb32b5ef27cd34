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
# # The paper's main comparison: GMM base policies on Lift, Can and Square (Fig. 3)
#
# Success rate vs environment steps for every method run on the GMM-RNN base policies, mean
# over seeds with a 95% band, from the run records of notebook 05 (`results/<profile>/runs/`).
# In the paper ours with distance to data dips early, then reaches ~1.0 on Lift by 2.5e5 steps
# and on Can by ~8e5 and ~0.75 on Square by 1.75e6, while residual RL without the gate (RPL)
# collapses on Lift before it recovers, and IBRL is the strongest baseline on Lift. Policy
# Decorator's curve is evaluated under its own progressive switch, as ours is under its gate
# (its records also hold `learner_success_rate`, the residual always on). The figure is stamped with the profile and budget it
# was drawn from: the quick profile shows only the first minutes of learning.
#
# Notebook 06 draws the critic ablation and notebook 07 the threshold ablations.

# %% tags=["parameters"]
panels = {"Lift (MH)": {"ours (distance)": "lift-gmm_ours-distance", "RPL": "lift-gmm_rpl"}}  # title -> {label: cell}
diffusion_panels = {"Can (MH)": {"ours (ensemble)": "can-diffusion_ours-ensemble", "DPPO": "can-diffusion_dppo"}}
target_success = 0.95
profile = "quick"
root = ".."

# %%
import matplotlib.pyplot as plt
import seaborn as sns

from uarrl.experiments.layout import Layout
from uarrl.experiments.results import load_cells, summarize
from uarrl.io import atomic_path
from uarrl.plotting import panel_figure, save_figure

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
figures = {"gmm_success": panels, "diffusion_success": diffusion_panels}
labels = {cell: label for group in figures.values() for curves in group.values() for label, cell in curves.items()}
frame = load_cells(layout.runs, list(labels))

# %%
save_figure(panel_figure(frame, panels, profile), layout.figures / "gmm_success")
plt.show()

# %% [markdown]
# ## Diffusion base policies on Can and Square (Fig. 4)
# In the paper ours reaches ~1.0 on Can by ~6e5 steps (both metrics converge; ensemble variance
# does better than distance on these noisier multi-human demonstrations), DPPO improves steadily
# but slowly (~0.89 on Can), Policy Decorator reaches ~0.95 on Can at 1e6 and RPL falls to 0.

# %%
save_figure(panel_figure(frame, diffusion_panels, profile), layout.figures / "diffusion_success")
plt.show()

# %% [markdown]
# Success at the start and the end of the budget, mean (min, max) over seeds, and how many
# seeds reached the target:

# %%
table = summarize(frame, target_success).assign(label=lambda t: t["cell"].map(labels))
with atomic_path(layout.results / "summary.csv") as tmp:
    table.to_csv(tmp, index=False)
table

# %% [markdown]
# ## Summary
# Every method on every GMM and diffusion base, from the same run records and stamped with its budget: the
# quick profile shows only the first minutes of learning, the paper profile the paper's budgets.
#
# ## Exercises
# 1. Which method is ahead at the end of the quick profile on Lift, and is the difference larger than the seeds' band?
# 2. Add a panel for another base (a key of `panels`) and redraw: which cells must exist first?
