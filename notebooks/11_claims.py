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
# # What the main job found: the paper's claims, one table
#
# The main job (`dvc repro`, about an hour on 2 cores) cannot run the paper's budgets (5e5-2.4e6
# environment steps a run), so each claim is set against the evidence this project can give:
#
# * **Lift, the real task, over a run's first few thousand steps** (this profile's runs of notebook 05,
#   5 seeds): here the early phase shows, the one where the paper's gate matters most. The residual
#   explores from its first update; without the gate (RPL) it acts on every state, with it (ours) only
#   where the base is uncertain.
# * **The 2-D teaching task** (notebook 10) for the threshold's claims: minutes a run, so 5 seeds of every
#   strategy and decay rate fit.
# * **The paper-profile records in git** (hours to days of CPU each, rerun by `dvc repro paper/dvc.yaml` in
#   the paper profile) for the long-budget, critic and Franka Kitchen claims.
#
# Each comparison takes one number per run (its final, lowest or mean value over its evaluations), and
# sets the difference of the two groups' means with a 95% bootstrap interval over runs against the sign
# the paper expects (`uarrl.experiments.claims`): *holds*, *opposite*, or *not shown* when the interval
# spans 0. A claim is *reproduced* when all its comparisons hold, *partly* when some do, *not* otherwise.

# %% tags=["parameters"]
panels = {"Lift (MH), GMM base": {"ours (distance)": "lift-gmm_ours-distance", "RPL": "lift-gmm_rpl"}}
base_policy = "lift-gmm"  # its level alone is marked on the figure
claims = {  # name -> {claim, paper, evidence, comparisons}: the pipeline's are params/11_claims.yaml's
    "early-phase": {
        "claim": "Lift, early in training: ours dips less than RPL", "paper": "Fig. 3", "evidence": "main job",
        "comparisons": [{"label": "ours vs RPL", "measure": "lowest",
                         "a": {"records": "results/{profile}/runs/lift-gmm_ours-distance/*_s[0-9]*.csv"},
                         "b": {"records": "results/{profile}/runs/lift-gmm_rpl/*_s[0-9]*.csv"}}]},
}
bootstrap_seed = 0
profile = "quick"
root = ".."

# %%
import json
from pathlib import Path

import matplotlib.pyplot as plt
import seaborn as sns
from IPython.display import Markdown, display

from uarrl.experiments.base_policies import PAPER_BASE_SUCCESS
from uarrl.experiments.claims import claims_markdown, claims_table
from uarrl.experiments.layout import Layout
from uarrl.experiments.results import load_cells
from uarrl.io import atomic_path
from uarrl.plotting import base_lines, learning_curves, save_figure, stamp

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
(title, curves), = panels.items()
label_of = {cell: label for label, cell in curves.items()}
frame = load_cells(layout.runs, list(label_of)).assign(label=lambda f: f["cell"].map(label_of))
base = json.loads((layout.results / "base_policies" / f"{base_policy}.json").read_text())

# %% [markdown]
# ## Lift: ours against the baselines over the first steps
#
# Left, success every evaluation (the dashed line is the base alone); right, the share of evaluation
# steps on which the base's action was executed unchanged: never for RPL; for IBRL where its critic
# prefers the base's proposal to its actor's; almost always for Policy Decorator early on (its residual
# is switched in with a probability that grows over H = 4e5 steps); for ours where U(s) < tau.

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 3.9))
learning_curves(axes[0], frame, title=title, hue_order=list(curves))
row = base["row"]
base_lines(axes[0], row["success"], PAPER_BASE_SUCCESS.get((row["task"], row["policy"])))
learning_curves(axes[1], frame, y="base_action_fraction", ylabel="share of base actions", title="who acts",
                hue_order=list(curves))
axes[1].legend(fontsize=7)
stamp(fig, profile, frame)
fig.tight_layout(rect=(0, 0.04, 1, 1))
save_figure(fig, layout.figures / "lift_main")
plt.show()

# %% [markdown]
# ## The claims
#
# `a` and `b` are the two groups of a comparison (ours first where ours is one of them), each a mean over
# its runs; the interval is the difference's.

# %%
table = claims_table(root, claims, profile, seed=bootstrap_seed)
claims_text = {name: {**claim, "evidence": claim["evidence"].format(profile=profile)} for name, claim in claims.items()}
page = claims_markdown(
    table, claims_text, f"The paper's claims in the {profile} profile",
    f"Written by `dvc repro` (notebooks/11_claims.py, params/11_claims.yaml) from the run records; profile "
    f"`{profile}`. Per comparison: one number per run, the difference of means with a 95% bootstrap interval over "
    f"runs; a claim is reproduced when every comparison holds, partly when some do.")
with atomic_path(layout.results / "claims.md") as tmp:
    Path(tmp).write_text(page)
with atomic_path(layout.results / "claims.csv") as tmp:
    table.to_csv(tmp, index=False, float_format="%.4g")
display(Markdown(page))

# %% [markdown]
# ## Exercises
#
# 1. Rerun the Lift cells with the residual bounded as Policy Decorator bounds it
#    (`dvc exp run -S 'params/05_residual_rl.yaml:run.sac.residual_scale=0.1'`): does RPL still fall?
# 2. Which claim changes its verdict if you use each run's *mean* success instead of its final one?
#    Edit a comparison's `measure` in params/11_claims.yaml and rerun this notebook.
# 3. With 5 seeds per group, how large must a difference in success be before its 95% interval excludes 0?
#    Try `uarrl.experiments.claims.difference` on made-up arrays.
