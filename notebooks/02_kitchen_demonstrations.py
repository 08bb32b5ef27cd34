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
# # Demonstrations for Franka Kitchen: complete, partial, mixed
#
# The paper's Kitchen base policies are DPPO's diffusion policies trained on D4RL's three
# kitchen datasets. Those cannot be downloaded here, so this notebook writes datasets of the
# same kinds with the scripted demonstrator (`uarrl.demonstrators.KitchenDemonstrator`,
# `uarrl.datasets.generate_kitchen`):
#
# * **complete**: the four targets (microwave, kettle, light switch, slide cabinet) in order,
#   only solved episodes kept, like D4RL's positive demonstrations;
# * **partial**: undirected play in kitchen-partial; a share of the episodes does the four
#   targets in order, so some of the data solves the task;
# * **mixed**: undirected play in kitchen-mixed (its targets: microwave, kettle, bottom burner,
#   light switch) that never holds all four.
#
# Each is written in D4RL's HDF5 layout to `data/<profile>/kitchen_<kind>.hdf5` and read back
# with the loader that reads real D4RL and Minari files (`uarrl.datasets.load_kitchen`), so a
# user who has D4RL's files can put them there instead.

# %% tags=["parameters"]
episodes = {"complete": 19, "partial": 621, "mixed": 621}  # episodes per dataset
full_share = 0.25  # partial: share of episodes performing the four targets in order
seed = 0
workers = 2  # worker processes collecting episodes
profile = "quick"  # budget profile (params/profile.yaml): its folders hold every file
root = ".."  # the project root, seen from notebooks/

# %%

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uarrl.datasets import load_kitchen
from uarrl.datasets.generate_kitchen import KINDS, generate_kitchen
from uarrl.experiments.layout import Layout
from uarrl.io import write_json
from uarrl.plotting import save_figure

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
data, figures, results = layout.data, layout.figures, layout.results
if sorted(episodes) != sorted(KINDS):
    raise ValueError(f"episodes must give a number for each of {KINDS}, got {episodes}")

# %% [markdown]
# ## 1. Generate
# `success_rate` is the share of episodes solving their dataset's task (all four targets),
# `mean_score` the mean share of the four targets done at some step.

# %%
summaries = {kind: generate_kitchen(kind, episodes[kind], data / f"kitchen_{kind}.hdf5", seed=seed,
                                    workers=workers, full_share=full_share)
             for kind in KINDS}
pd.DataFrame(summaries).T[["episodes", "steps", "success_rate", "mean_score", "mean_length", "wall_time_s"]]

# %% [markdown]
# ## 2. Read back, and what each dataset shows
# The loader recomputes the environment's rewards (1 per target sub-task when first completed)
# from the observations; a dataset's return per episode is the number of its targets done.

# %%
loaded = {kind: load_kitchen(data / f"kitchen_{kind}.hdf5", f"kitchen-{kind}") for kind in KINDS}
returns = pd.concat([pd.DataFrame({"dataset": kind,
                                   "return": np.bincount(d["episode"], weights=d["rewards"]).astype(int)})
                     for kind, d in loaded.items()])
fig, axes = plt.subplots(1, 2, figsize=(12, 3.8))
rates = pd.DataFrame({kind: s["sub_task_rate"] for kind, s in summaries.items()})
rates.plot.bar(ax=axes[0], rot=15)
axes[0].set(title="share of episodes doing each scripted sub-task", ylabel="share of episodes", ylim=(0, 1.05))
sns.countplot(data=returns, x="return", hue="dataset", hue_order=list(KINDS), order=range(5), ax=axes[1])
axes[1].set(title="targets completed per episode (0-4)", xlabel="episode return")
fig.suptitle(", ".join(f"{kind}: {s['episodes']} episodes, {s['steps']} steps" for kind, s in summaries.items()))
fig.tight_layout()
save_figure(fig, figures / "demonstrations_kitchen", dpi=110, formats=("png",))

# %%
write_json(results / "demonstrations_kitchen.json", summaries)

# %% [markdown]
# ## Summary
# The three Kitchen datasets differ in what the data covers: complete holds only the four targets in
# order, partial is undirected play in which some episodes solve the task, mixed never holds all four. That is
# what later separates distance to data from ensemble variance (notebook 08).
#
# ## Exercises
# 1. Set `full_share` to 0.5: how many episodes of partial now complete all four sub-tasks?
# 2. In the sub-task figure, which target does the mixed dataset complete least often, and what would a base policy trained on it do at that target?
