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
# # Combined-action vs residual-action critic (Sec. V-C)
#
# Original residual RL learns $Q(s, a_r)$ (Eq. 7): the critic must infer the base action from
# the state. That works for a deterministic base policy, where $a_b = \pi_b(s)$, but a
# stochastic one (the GMM) samples different $a_b$ in the same state, so the same $a_r$ leads
# to different outcomes. The paper's critic learns $Q(s, a_c)$ on the executed
# $a_c = a_b + a_r$ (Eq. 8), which sees the sampled base action and does not care how $a_c$
# splits into $a_b$ and $a_r$.
#
# As in the paper, both critics are compared *without* uncertainty gating (method `rpl`), on
# Lift with the stochastic GMM base and the deterministic MLP base. The paper saw 0.94 vs 0.17
# with the GMM and about 0.68 vs 0.78 with the MLP after 5e5 steps.

# %% tags=["parameters"]
panels = {  # panel title -> {curve label: run cell of notebook 05}
    "GMM base (stochastic)": {"combined Q(s, a_b + a_r)": "lift-gmm_rpl",
                              "residual Q(s, a_r)": "lift-gmm_rpl_residual-critic"},
}
target_success = 0.95
name = "critic_ablation"  # file stem of the figure and the table (another for a longer budget's cells)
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
labels = {cell: label for curves in panels.values() for label, cell in curves.items()}
frame = load_cells(layout.runs, list(labels))

# %%
fig = panel_figure(frame, panels, profile, legend_title="critic", panel_width=5.2)
save_figure(fig, layout.figures / name)
plt.show()

# %% [markdown]
# Success at the start and the end of the budget, mean (min, max) over seeds:

# %%
table = summarize(frame, target_success).assign(critic=lambda t: t["cell"].map(labels))
with atomic_path(layout.results / f"{name}.csv") as tmp:
    table.to_csv(tmp, index=False)
table

# %% [markdown]
# ## Summary
# With a stochastic base policy the residual-action critic Q(s, a_r) cannot see which a_b was sampled; the
# combined-action critic Q(s, a_c) can. With a deterministic base the two see the same thing, so the gap should
# close there.
#
# ## Exercises
# 1. Which panel shows the larger gap between the two critics, and at what budget does it appear?
# 2. Why would Q(s, a_r) work for the MLP base but not for the GMM? Write down what the critic must infer in each case.
