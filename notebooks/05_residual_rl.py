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
# # Residual RL runs: one cell of the experiment grid
#
# A **cell** is (base policy, method, condition); its runs differ only by seed. The methods:
#
# * `ours-distance` / `ours-ensemble`: Algorithm 1. The residual SAC actor proposes $a_r$; the
#   executed action is $a_b$ where the base policy is certain, $U(s) < \tau$, and
#   $a_c = a_b + a_r$ elsewhere (Eq. 5), with $\tau = U e^{-\text{step}/\text{decay rate}}$
#   (Eq. 6) starting at the $U$ notebook 04 calibrated. The critic learns $Q(s, a_c)$ (Eq. 8).
# * `rpl`: residual RL with the same combined-action critic and no gate: $a_b + a_r$ always.
# * `policy-decorator`: $a_b + \alpha a_r$ (residual bounded by $\alpha$), the residual applied
#   with probability $\min(\text{step}/H, 1)$ (progressive exploration). Its curve is evaluated
#   under that same switch, as ours is under its gate; `learner_success_rate` in its records
#   (on Kitchen also `learner_score`) is Policy Decorator's own protocol, the residual always on.
# * `ibrl`: a TD3 actor learned from scratch beside $\pi_b$; both propose, and one is chosen
#   by softmax($\beta Q$), $\beta = 10$. `ibrl-rpl`: the same with a residual actor, proposals
#   $a_b$ and $a_b + a_r$ (defined in `uarrl.baselines.ibrl_rpl`).
# * `dppo` (diffusion base policies only): PPO over the last denoising steps of the chain; the
#   policy itself changes, so its share of base actions is 0.
#
# A `condition` other than `default` is an ablation: `residual-critic` (the critic sees $a_r$
# only, Eq. 7), `tau-minimum`, `tau-constant`, `decay-fast`, `decay-slow`, `long` (the Lift
# run to 0.95 success), `long-bounded` (the same with the residual bounded, $a_b + 0.1 a_r$)
# or `short` (3 seeds x 2e4 steps: the Kitchen Complete run this machine allows).
# The budgets come from the profile (`params/profile.yaml`) through `params/05_residual_rl.yaml`. In the
# pipeline each seed writes `results/<profile>/runs/<cell>/<run_id>.csv` and checkpoints to `runs/<profile>/rl/`,
# so an interrupted stage resumes where it stopped; run here by hand (`study = "scratch"`), the same files go to
# `results/<profile>/studies/scratch/records/` and `runs/<profile>/studies/scratch/`, apart from the pipeline's.

# %% tags=["parameters"]
base = "lift-gmm"  # a base policy of notebook 03
method = "ours-distance"  # ours-distance | ours-ensemble | rpl | policy-decorator | ibrl | ibrl-rpl
condition = "default"  # a key of run["conditions"]
run = {  # the cell's settings (params/05_residual_rl.yaml's `run`, merged with its profile's)
    "seeds": [0, 1],
    "total_steps": {"lift-gmm": 4000},  # env steps per run, by base policy (or one number for every base)
    "eval_every": 2000,
    "eval_episodes": 10,
    "decay_rate": {"lift-gmm": 1600},  # Eq. 6, by base policy
    "checkpoint_every": 10000,
    "horizon": None,  # None: the task's own; the smoke profile shortens episodes
    "sac": {},  # overrides of uarrl.agent.SACConfig
    "sac_by_base": {},  # base policy -> its own SACConfig overrides (the paper's Kitchen networks)
    "policy_decorator": {"residual_scale": {"lift-gmm": 0.1}, "H": {"lift-gmm": 400000}},  # alpha and H by base policy
    "ibrl": {},  # overrides of uarrl.baselines.ibrl.IBRLConfig
    "dppo": {},  # overrides of uarrl.baselines.dppo.DPPOConfig
    "conditions": {"default": {}},  # condition -> overrides of the run spec
}
only_seeds = None  # e.g. [2]: run only these of the cell's seeds now (a long cell split over sessions)
target_success = 0.95  # report the first evaluation at or above this
workers = 2  # runs side by side in worker processes
executor = "local"  # local | ray: one task per run on a Ray cluster (docs/cluster.md), the same records
ray = {}  # RayConfig: address (None: a Ray instance here), num_cpus, num_gpus per run, storage, max_retries
device = "auto"
profile = "quick"
root = ".."
study = "scratch"  # an interactive run keeps its records, checkpoints and figure apart; the pipeline's params: None

# %%
import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns

from uarrl.experiments.layout import Layout
from uarrl.experiments.results import load_cells, steps_to_target
from uarrl.experiments.runs import cell_specs, run_experiments
from uarrl.io import atomic_path
from uarrl.plotting import learning_curves, save_figure, stamp

sns.set_theme(style="whitegrid")
layout = Layout(profile, root, study=study)  # base policies and U: the profile's, from the pipeline
specs = cell_specs(base, method, condition, run, only_seeds)
cell = specs[0].cell
settings = ["sac", "ibrl", "dppo"]  # method settings, shown as text
pd.DataFrame([vars(s) for s in specs]).drop(columns=settings).assign(**{k: str(getattr(specs[0], k)) for k in settings})

# %% [markdown]
# ## Run
# The seeds run `workers` at a time, each in its own process with one torch thread; each shows
# its own progress bar (on Ray, `executor = "ray"`: one task per seed, one progress line per run and refresh). A finished run found in its checkpoint is only re-evaluated, not re-run.

# %%
frame = run_experiments(specs, layout, workers=workers, device=device, executor=executor, ray=ray)

# %% [markdown]
# ## Learning curve
# Success rate of the evaluation episodes (residual at its mean, same gate; Franka Kitchen:
# the normalized reward, completed sub-tasks / 4) and the share of executed actions that were
# the base policy's alone, mean over seeds with a 95% band.

# %%
frame = load_cells(layout.runs, [cell]).assign(label=cell)
y, ylabel = ("score", "normalized reward") if "score" in frame else ("success_rate", "success rate")
fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
learning_curves(axes[0], frame, y=y, ylabel=ylabel, title=cell)
learning_curves(axes[1], frame, y="base_action_fraction", ylabel="base actions (evaluation)")
axes[1].get_legend().remove()
stamp(fig, profile, frame)
fig.tight_layout(rect=(0, 0.04, 1, 1))
save_figure(fig, layout.run_figures / cell)
plt.show()

# %% [markdown]
# ## Steps to the target success
# The first evaluation at or above `target_success` (Franka Kitchen: of the normalized reward;
# NaN: not reached within the budget), with the wall time it took on this machine.

# %%
table = steps_to_target(frame, target_success, y)
with atomic_path(layout.runs / cell / "summary.csv") as tmp:
    table.to_csv(tmp, index=False)
table

# %% [markdown]
# ## Summary
# One cell is one method on one base policy, over several seeds: the curve, its band, the share of base actions
# and the steps to the target success come from the same run records the figure notebooks read.
#
# ## Exercises
# 1. Run the cell with `-p condition tau-constant`: how does the share of base actions differ from the default's?
# 2. Run `rpl` beside `ours-distance` on the same base and budget: where does the gate make the difference, early or late?
# 3. Add `sac: {residual_scale: 0.1}` to a condition (Policy Decorator's bound on ours): does the early dip shrink?
