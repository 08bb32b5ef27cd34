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
# # Franka Kitchen: diffusion base policies, normalized reward
#
# On Franka Kitchen the paper reports the normalized reward, the share of the four sub-tasks
# an episode completes (D4RL's score; all four at once is rare). Curves are the mean over seeds
# with a 95% band, from the run records of notebook 05 (`results/<profile>/runs/`, or the folders
# `records` names: the paper-profile records in git redraw its figures without the runs); the dashed
# line is the base policy alone (notebook 03, its own evaluation episodes), the dotted one the
# paper's base policy (0.69 on Kitchen Complete).
#
# * **Kitchen Complete** (Fig. 4): in the paper ours reaches ~1.0 by 6-7e5 of its 9e5 steps with
#   either metric, distance to data a little ahead of ensemble variance (the demonstrations are
#   clean); RPL falls to ~0.07.
# * **Kitchen Partial and Mixed** (the paper's Kitchen ablation): the base policies learn from
#   undirected play, so where they are certain they need not be right; distance to data does not
#   beat the base policy there, ensemble variance does.
#
# Each figure is stamped with the profile and budget: the quick profile shows only the first
# steps of learning.

# %% tags=["parameters"]
complete_panels = {"Kitchen Complete": {"ours (distance)": "kitchen-complete-diffusion_ours-distance"}}
ablation_panels = {"Kitchen Partial": {"ours (distance)": "kitchen-partial-diffusion_ours-distance"}}
target_score = 0.95  # report how many seeds reach this normalized reward
profile = "quick"
root = ".."

# %%
import json

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns

from uarrl.experiments.base_policies import PAPER_BASE_SCORE
from uarrl.experiments.layout import Layout
from uarrl.experiments.results import load_cells, summarize
from uarrl.io import atomic_path
from uarrl.plotting import base_lines, panel_figure, save_figure

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
labels = {cell: label for panels in (complete_panels, ablation_panels) for curves in panels.values()
          for label, cell in curves.items()}
frame = load_cells(layout.runs, list(labels))


def base_levels(fig, panels):
    """Mark each panel's base policy alone (and the paper's, where it reports one)."""
    for ax, curves in zip(fig.axes, panels.values()):
        base = frame.loc[frame["cell"] == next(iter(curves.values())), "base_policy"].iloc[0]
        row = json.loads((layout.results / "base_policies" / f"{base}.json").read_text())["row"]
        base_lines(ax, row["score"], PAPER_BASE_SCORE.get((row["task"], row["policy"])))


# %%
fig = panel_figure(frame, complete_panels, profile, y="score", ylabel="normalized reward", panel_width=6)
base_levels(fig, complete_panels)
save_figure(fig, layout.figures / "kitchen_complete")
plt.show()

# %%
fig = panel_figure(frame, ablation_panels, profile, y="score", ylabel="normalized reward")
base_levels(fig, ablation_panels)
save_figure(fig, layout.figures / "kitchen_ablation")
plt.show()

# %% [markdown]
# Normalized reward at the start and the end of the budget, mean (min, max) over seeds, and how
# many seeds reached `target_score`:

# %%
table = summarize(frame, target_score, y="score").assign(label=lambda t: t["cell"].map(labels))
with atomic_path(layout.results / "kitchen_summary.csv") as tmp:
    table.to_csv(tmp, index=False)
table

# %% [markdown]
# ## Summary
# On Kitchen Complete the demonstrations are clean, and both metrics should lift the base policy; on Partial and
# Mixed the base learns from play, so where it is certain it need not be right: there ensemble variance should beat
# distance to data.
#
# ## Exercises
# 1. On Kitchen Partial, compare the share of base actions of the two metrics: which one leaves the base policy acting more?
# 2. The paper-profile Kitchen runs in git (`docs/results/kitchen_complete_short.md`, 2e4 steps): how far from the paper's 6-7e5 steps do they reach, and which curve already moves?
