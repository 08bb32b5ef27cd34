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
# # Demonstrations for Lift, Can and Square
#
# The paper's base policies are trained on robomimic's demonstrations: *proficient-human* (PH,
# 200 consistent demonstrations) and *multi-human* (MH, 300 demonstrations from 6 operators of
# three skill levels, noisy and multi-modal). Those files cannot be downloaded here, so this
# notebook makes datasets of the same shape with scripted demonstrators
# (`uarrl.demonstrators`): one proficient operator for PH, six synthetic operators (better,
# okay, worse) that differ in speed, noise, hesitation, approach paths and regrasps for MH.
#
# Both are written in robomimic's HDF5 layout (`data/demo_i/obs/<key>`, `actions`, `rewards`,
# `dones`, `states`, `mask/<filter key>`), and read back with the same loader that reads real
# robomimic files (`uarrl.datasets.load_robomimic`): a user who has robomimic's files can
# point the later notebooks at them instead.

# %% tags=["parameters"]
task = "lift"  # lift, can or square
num_ph = 200  # proficient demonstrations
num_mh = 300  # multi-operator demonstrations (an equal share for each of the 6 operators)
seed = 0
workers = 2  # worker processes collecting episodes
profile = "quick"  # budget profile (params/profile.yaml): its folders hold every file
root = ".."  # the project root, seen from notebooks/

# %%

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uarrl.datasets import load_robomimic
from uarrl.datasets.generate import generate
from uarrl.experiments.layout import Layout
from uarrl.io import write_json
from uarrl.plotting import save_figure

sns.set_theme(style="whitegrid")
layout = Layout(profile, root)
data, figures, results = layout.data, layout.figures, layout.results

# %% [markdown]
# ## 1. Generate
# Episodes are collected in worker processes; failed attempts are dropped, as they are from
# human datasets, and the attempt success rate of each operator is recorded.

# %%
summaries = {}
for kind, num in (("ph", num_ph), ("mh", num_mh)):
    summaries[kind] = generate(task, kind, num, data / f"{task}_{kind}.hdf5", seed=seed, workers=workers)
pd.DataFrame(summaries).T[["demos", "samples", "mean_length", "wall_time_s"]]

# %%
pd.DataFrame({kind: s["attempt_success_rate"] for kind, s in summaries.items()}).rename_axis("operator")

# %% [markdown]
# ## 2. Read back and inspect
# The datasets are loaded with the robomimic loader into flat arrays in the paper's observation
# layout (19 dims for Lift, 23 for Can and Square).

# %%
ph = load_robomimic(data / f"{task}_ph.hdf5", task)
mh = load_robomimic(data / f"{task}_mh.hdf5", task)
skills = {k: load_robomimic(data / f"{task}_mh.hdf5", task, filter_key=k) for k in ("better", "okay", "worse")}
print(f"{task}: obs {ph['obs'].shape[1]} dims; PH {len(np.unique(ph['episode']))} demos, "
      f"MH {len(np.unique(mh['episode']))} demos")


def episode_lengths(d):
    return np.bincount(d["episode"] - d["episode"].min())


lengths = pd.concat([pd.DataFrame({"length": episode_lengths(ph), "operators": "PH"})]
                    + [pd.DataFrame({"length": episode_lengths(d), "operators": f"MH {k}"}) for k, d in skills.items()])
lengths.groupby("operators")["length"].describe()[["count", "mean", "std", "min", "max"]]

# %% [markdown]
# ## 3. Pictures: trajectories, lengths, actions
# End-effector paths seen from above (x-y) and from the side (x-z): PH paths are tight and
# alike; MH paths spread, pause, and sometimes regrasp.

# %%
fig = plt.figure(figsize=(15, 8))
grid = fig.add_gridspec(2, 3)
palette = {"PH": "tab:blue", "MH better": "tab:green", "MH okay": "tab:orange", "MH worse": "tab:red"}
eef = slice(ph["obs"].shape[1] - 9, ph["obs"].shape[1] - 6)  # robot0_eef_pos
for col, (dims, label) in enumerate((((0, 1), "x-y (top)"), ((0, 2), "x-z (side)"))):
    ax = fig.add_subplot(grid[0, col])
    for name, d in [("PH", ph)] + [(f"MH {k}", v) for k, v in skills.items()]:
        for ep in np.unique(d["episode"])[:15]:
            xyz = d["obs"][d["episode"] == ep][:, eef]
            ax.plot(xyz[:, dims[0]], xyz[:, dims[1]], color=palette[name], lw=0.6, alpha=0.6)
    ax.set(title=f"end-effector paths, {label}", xlabel="xyz"[dims[0]], ylabel="xyz"[dims[1]])
ax = fig.add_subplot(grid[0, 2])
sns.boxplot(data=lengths, x="operators", y="length", hue="operators", palette=palette, ax=ax, legend=False)
ax.set(title="episode length (steps at 20 Hz)")
actions = pd.concat([pd.DataFrame(d["actions"], columns=["dx", "dy", "dz", "rx", "ry", "rz", "grip"]).assign(operators=name)
                     for name, d in [("PH", ph)] + [(f"MH {k}", v) for k, v in skills.items()]])
long = actions.melt(id_vars="operators", var_name="action", value_name="value")
ax = fig.add_subplot(grid[1, :])
sns.violinplot(data=long, x="action", y="value", hue="operators", palette=palette, cut=0, density_norm="width",
               inner=None, linewidth=0.5, ax=ax)
ax.set(title="action distributions (OSC pose deltas and gripper, normalised to [-1, 1])")
fig.suptitle(f"{task}: {len(np.unique(ph['episode']))} PH and {len(np.unique(mh['episode']))} MH demonstrations")
fig.tight_layout()
save_figure(fig, figures / f"demonstrations_{task}", dpi=110, formats=("png",))

# %%
write_json(results / f"demonstrations_{task}.json", summaries)

# %% [markdown]
# ## Summary
# The PH dataset is one consistent operator; the MH dataset mixes six operators of three skill levels, so
# its trajectories, lengths and actions spread wider and come in several modes. Both are robomimic's HDF5 layout
# and read back with the loader that reads robomimic's own files.
#
# ## Exercises
# 1. Generate Can with `num_mh` 60: how do the episode lengths per operator compare with the 300-demonstration dataset?
# 2. Load a real robomimic `low_dim.hdf5` with `uarrl.datasets.load_robomimic` (if you have one) and draw the same trajectory figure: where do the scripted operators differ from people?
