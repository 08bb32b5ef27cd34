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
# # The paper's main comparison: GMM base policies on Lift, Can and Square (Fig. 3)
#
# Success rate vs environment steps for every method run on the GMM-RNN base policies, mean
# over seeds with a 95% band, from the run records of notebook 04 (`results/<profile>/runs/`).
# In the paper ours with distance to data dips early, then reaches ~1.0 on Lift by 2.5e5 steps
# and on Can by ~8e5 and ~0.75 on Square by 1.75e6, while residual RL without the gate (RPL)
# collapses on Lift before it recovers. The figure is stamped with the profile and budget it
# was drawn from: the quick profile shows only the first minutes of learning.
#
# Notebook 05 draws the critic ablation and notebook 07 the threshold ablations.

# %% tags=["parameters"]
panels = {"Lift (MH)": {"ours (distance)": "lift-gmm_ours-distance", "RPL": "lift-gmm_rpl"}}  # title -> {label: cell}
target_success = 0.95
profile = "quick"
root = ".."

# %%
import matplotlib.pyplot as plt
import seaborn as sns

from uarrl.experiments.layout import Layout
from uarrl.experiments.results import load_labelled, summarize
from uarrl.io import atomic_path
from uarrl.plotting import panel_figure, save_figure

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
curves = {label: cell for panel in panels.values() for label, cell in panel.items()}
frame = load_labelled(layout.runs, curves)

# %%
fig = panel_figure(frame, panels, profile, width=4.6)
save_figure(fig, layout.figures / "gmm_success")
plt.show()

# %% [markdown]
# Success at the start and the end of the budget, mean (min, max) over seeds, and how many
# seeds reached the target:

# %%
table = summarize(frame, target_success).assign(label=lambda t: t["cell"].map({c: l for l, c in curves.items()}))
with atomic_path(layout.results / "summary.csv") as tmp:
    table.to_csv(tmp, index=False)
table
