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
# # Residual RL with uncertainty in five minutes
#
# This notebook walks through the whole method of *Accelerating Residual Reinforcement Learning
# with Uncertainty Estimation* (Dodeja et al., RA-L 2025) on a 2-D task that trains on a laptop:
#
# 1. a **stochastic base policy** $\pi_b$ cloned from noisy demonstrations,
# 2. its **uncertainty** $U(s)$: the distance from $s$ to the demonstration states (Eq. 3),
# 3. the **gate** (Eq. 5): execute $a_b$ where $U(s) < \tau$, else $a_b + a_r$,
#    with $\tau$ decaying exponentially from $U$ (Eq. 6),
# 4. a **residual SAC** learner whose critic scores the combined action $a_b + a_r$ (Eqs. 8-11),
#    trained by Algorithm 1 (`uarrl.algorithm.run`).
#
# **The task (PointGap).** A point must pass a gap in a wall (dark) and reach the goal (green).
# Touching the wall ends the episode; the reward is 1 at the goal and 0 otherwise (sparse).
# In the blue bands a crosswind pushes the point outward, away from the gap.

# %% tags=["parameters"]
num_demos = 50  # noisy demonstrations, all started near the middle (|y| at most 0.4)
bc_steps = 3000  # behaviour-cloning gradient steps for the base policy
quantile = 0.95  # U is this quantile of U(s) over held-out demonstration states
decay_rate = 5000  # Eq. 6
total_steps = 8000  # environment steps of residual RL
eval_every = 1000
eval_episodes = 50
hidden = 64  # residual actor and critic width (the paper's robosuite networks are 256)
seed = 0
device = "auto"
# an interactive run writes to a scratch folder; the pipeline (params/00_quickstart.yaml) to the committed
# figures/ and results/
figures_dir = "../runs/scratch/figures"
results_path = "../runs/scratch/quickstart.json"

# %%
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch

from uarrl.agent import SACConfig
from uarrl.algorithm import RunConfig, run
from uarrl.episodes import evaluate, play_episode
from uarrl.gating import UncertaintyGate
from uarrl.io import write_json
from uarrl.envs import make, make_demonstrations
from uarrl.envs.point_gap import draw
from uarrl.plotting import save_figure
from uarrl.policies import GaussianMLPPolicy, train_bc
from uarrl.schedules import ExponentialDecay
from uarrl.uncertainty import DistanceToData, calibrate
from uarrl.utils import seed_everything

# Every parameter is checked before anything is written: a bad one stops here with one error
# naming it, and the figures of an earlier run stay as they were.
sac = SACConfig(hidden_sizes=(hidden, hidden), actor_lr=1e-3, critic_lr=1e-3, gamma=0.97,
                batch_size=128, learning_starts=500, device=device)
cfg = RunConfig(total_steps=total_steps, eval_every=eval_every, eval_episodes=eval_episodes, seed=seed)
ExponentialDecay(U=1.0, decay_rate=decay_rate)  # the decay rate's check; U is calibrated below
for name, value in (("num_demos", num_demos), ("bc_steps", bc_steps)):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
if not 0 < quantile < 1:
    raise ValueError(f"quantile must be in (0, 1), got {quantile!r}")

sns.set_theme(style="whitegrid")
figures = Path(figures_dir)
seed_everything(seed)


def rollouts(agent=None, switch=None, n=40):
    """Episodes of the base policy (with the learner where ``switch`` lets it act), with their states: the
    library's episode loop (the one evaluations use), for the pictures."""
    env = make("point-gap")
    return [play_episode(env, base, agent, switch, total_steps, seed=10_000 + seed * 1000 + i, record_obs=True)
            for i in range(n)]


def plot_paths(ax, episodes, title):
    draw(ax)
    for episode in episodes:
        ax.plot(*episode["obs"].T, color="tab:green" if episode["success"] else "tab:red", lw=0.8, alpha=0.7)
    ax.set_title(title)


# %% [markdown]
# ## 1. Demonstrations and the base policy
# The scripted operator is noisy and always starts near the middle, so the windy edges are
# rarely visited. Behaviour cloning fits a Gaussian $\pi_b(a|s) = \mathcal N(\mu(s), \sigma(s)^2)$
# by maximum likelihood: a stochastic base policy, like the paper's GMM and diffusion policies.

# %%
demos = make_demonstrations(num_demos, seed=seed)
held_out = make_demonstrations(max(num_demos // 5, 5), seed=seed + 10_000)
base = GaussianMLPPolicy(obs_dim=2, act_dim=2)
bc_losses = train_bc(base, demos["obs"], demos["actions"], steps=bc_steps, seed=seed)
base_eval = evaluate(make("point-gap"), base, episodes=eval_episodes, seed=seed)
print(f"{num_demos} demonstrations, {len(demos['obs'])} states; "
      f"base policy success: {base_eval['success_rate']:.2f}")

fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
draw(axes[0])
for ep in np.unique(demos["episode"]):
    axes[0].plot(*demos["obs"][demos["episode"] == ep].T, color="tab:blue", lw=0.7, alpha=0.6)
axes[0].set_title("demonstrations")
axes[1].plot(bc_losses)
axes[1].set(title="behaviour cloning", xlabel="gradient step", ylabel="negative log-likelihood")
plot_paths(axes[2], rollouts(),
           f"base policy rollouts (success {base_eval['success_rate']:.2f})")
fig.tight_layout()
save_figure(fig, figures / "quickstart_base_policy", dpi=120, formats=("png",))

# %% [markdown]
# The base policy is reliable from the middle and fails from the edges, where it never learned
# to fight the wind (red paths end at the wall).
#
# ## 2. Uncertainty: distance to data (Eq. 3)
# $U_d(s) = \min_{d \in D} \lVert s - d \rVert_2$ on states normalised by the dataset's own
# statistics. We calibrate the initial threshold $U$ as the 95 % quantile of $U_d$ over held-out
# demonstration states: the gate starts open on the least familiar 5 % of typical states and
# on everything farther away. (The pipeline, notebook 04, takes the quantile over the states of the base
# policy's *successful rollouts* instead, where a robot's base policy may leave its few demonstrations; here
# the base policy succeeds from the very states the demonstrations cover, so held-out demonstrations do.)

# %%
metric = DistanceToData(demos["obs"])
U = calibrate(metric, held_out["obs"], quantile=quantile)
xs = np.linspace(-1, 1, 161)
grid = np.stack(np.meshgrid(xs, xs), -1).reshape(-1, 2).astype(np.float32)
u_map = metric(grid).reshape(len(xs), len(xs))

fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
im = axes[0].imshow(u_map, origin="lower", extent=(-1, 1, -1, 1), cmap="magma")
fig.colorbar(im, ax=axes[0], label="$U_d(s)$")
draw(axes[0])
axes[0].set_title("distance to the demonstrations")
for ax, step in zip(axes[1:], (0, decay_rate)):
    tau = ExponentialDecay(U, decay_rate)(step)
    ax.contourf(xs, xs, (u_map >= tau).astype(float), levels=[0.5, 1.5], colors=["tab:orange"], alpha=0.5)
    draw(ax)
    ax.set_title(f"step {step}: $\\tau$ = {tau:.3f}\n(orange: gate open, $a_b + a_r$ executed)")
fig.tight_layout()
save_figure(fig, figures / "quickstart_uncertainty", dpi=120, formats=("png",))

# %% [markdown]
# ## 3. Algorithm 1
# `uarrl.algorithm.run` is the paper's loop: sample $a_r \sim \pi_r(s)$ and $a_b \sim \pi_b(s)$,
# compute $\tau$ (Eq. 6) and $U(s)$, gate (Eq. 5), step, store $(s, a_c, a_b, r, s', a'_b)$,
# update the critic on $Q(s, a_c)$ and the actor through $Q(s, a_b + a_r)$.
# Evaluations use the residual's mean and the same gate.

# %%
schedule = ExponentialDecay(U=U, decay_rate=decay_rate)
start = time.perf_counter()
records, agent = run(make("point-gap"), make("point-gap"), base, metric, schedule, sac, cfg)
minutes = (time.perf_counter() - start) / 60
curve = pd.DataFrame(records)
curve[["step", "success_rate", "base_action_fraction", "tau", "critic_loss"]]

# %%
fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
axes[0].plot(curve.step, curve.success_rate, marker="o", label="base + gated residual")
axes[0].axhline(base_eval["success_rate"], color="0.4", ls="--", label="base policy alone")
axes[0].set(xlabel="environment steps", ylabel="success rate", ylim=(-0.02, 1.02), title="learning curve")
axes[0].legend(loc="lower right")
axes[1].plot(curve.step, curve.base_action_fraction, marker="o", color="tab:purple")
axes[1].set(xlabel="environment steps", ylabel="fraction of base actions (eval)", ylim=(0, 1.02),
            title="how often the gate stays closed")
axes[2].plot(curve.step, curve.tau, color="tab:orange")
axes[2].set(xlabel="environment steps", ylabel=r"$\tau$", title=r"threshold, Eq. 6")
fig.suptitle(f"PointGap, seed {seed}, {eval_episodes} evaluation episodes per point")
fig.tight_layout()
save_figure(fig, figures / "quickstart_learning_curve", dpi=120, formats=("png",))

# %% [markdown]
# The dip right after learning starts is the residual exploring where the gate is open; as the
# critic learns, the residual corrects the edge starts and success rises above the base policy.
# As $\tau$ decays the gate opens on more states (fewer base actions) and the residual takes over.
#
# ## 4. The learned policy

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
plot_paths(axes[0], rollouts(), "base policy")
plot_paths(axes[1], rollouts(agent, UncertaintyGate(metric, schedule)),  # Eq. 5 with tau at the last step
           f"base + residual after {total_steps} steps")
fig.tight_layout()
save_figure(fig, figures / "quickstart_rollouts", dpi=120, formats=("png",))

result = {
    "seed": seed,
    "total_steps": total_steps,
    "U": U,
    "base_success_rate": base_eval["success_rate"],
    "final_success_rate": records[-1]["success_rate"],
    "final_base_action_fraction": records[-1]["base_action_fraction"],
    "curve": [{k: r[k] for k in ("step", "success_rate", "base_action_fraction", "tau")} for r in records],
}
write_json(results_path, result)
print(f"base {result['base_success_rate']:.2f} -> {result['final_success_rate']:.2f} "
      f"after {total_steps} steps ({minutes:.1f} min)")

# %% [markdown]
# ## Summary
# A stochastic base policy cloned from demonstrations succeeds where the demonstrations went and fails
# where they did not; distance to the demonstration states (Eq. 3) marks those places, and the gate (Eq. 5) lets
# the residual act only there, on more states as tau decays (Eq. 6). The critic scores the executed action
# a_b + a_r (Eq. 8), so it sees the base policy's sampled action.
#
# ## Exercises
# 1. Set `quantile` to 0.5 and then 0.99: how does the orange region of the uncertainty figure change, and what happens to the dip of the learning curve?
# 2. Halve `decay_rate`: what happens to the share of base actions, and does success rise sooner or later?
# 3. Start the demonstrations from the whole wall (`make_demonstrations(num_demos, seed=seed, start_y_range=0.9)`): does the base policy still leave room for the residual?
