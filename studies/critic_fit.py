"""Can the residual learner's critic learn what its base policy's actions are worth? Policy evaluation on fixed data.

    python studies/critic_fit.py [--base lift-gmm] [--episodes 100] [--noise 0.1] [--updates 40000] \
        [--every 5000] [--settings default nstep3 ...] [--holdout 20] [--workers 2] [--root .] [--plot-only]

Every learner study's critic scored successes far below their return (docs/studies.md: Q 0.09-0.15 for
returns of 0.57 after 6e4 updates, demonstrations in half of each batch). This separates the critic from
the actor: ``--episodes`` episodes of the base policy with a fixed residual noise (a_r ~ tanh N(0, noise),
the learners' fixed exploration; 0: the base alone) go into a replay buffer once, then each setting's
critic trains on that buffer alone (:meth:`uarrl.agent.ResidualSAC.update` with the actor never updated: its
a'_r in the target is the collecting policy's, so the critic should converge to the data's own returns).
Every ``--every`` updates it logs Q(s, a_c) against the discounted return G on successful and timed-out
transitions, the rank correlation of Q with G, and how well Q tells a transition of a successful episode
from one of a timed-out episode (AUC; 0.5 is chance). With ``--holdout`` it measures on episodes it did
not train on, which tells a value that generalises from one that memorised each episode.

Writes ``results/paper/studies/critic_fit/<base>_noise<noise>[_holdout<k>].csv`` (one row per setting and
evaluation) and its settings as ``.json`` beside it (a rerun of some settings on the same data replaces their
rows); the collected data is cached under ``runs/paper/studies/critic_fit/``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import torch  # noqa: E402
from scipy.stats import mannwhitneyu, spearmanr  # noqa: E402

from uarrl.agent import ResidualSAC, SACConfig  # noqa: E402
from uarrl.buffer import ReplayBuffer, returns_to_go, terminal_flag  # noqa: E402
from uarrl.envs import HORIZONS, make  # noqa: E402
from uarrl.episodes import episode_seed, executed_action, start_episode  # noqa: E402
from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.io import atomic_path  # noqa: E402
from uarrl.plotting import save_figure  # noqa: E402
from uarrl.policies import load_policy  # noqa: E402
from uarrl.utils import map_jobs, progress_bar, seed_everything, torch_threads  # noqa: E402

# SACConfig overrides per setting; each keeps the collecting policy's fixed noise (added in _config)
SETTINGS = {
    "default": {},  # 2 critics, their minimum, 1-step, Polyak 0.005, lr 1e-4
    "nstep3": {"n_step": 3},
    "lr3e-4": {"critic_lr": 3e-4},
    "polyak0.02": {"polyak": 0.02},
    "one-critic": {"num_critics": 1},
    "no-layernorm": {"layer_norm": False},
    "redq10-2": {"num_critics": 10, "critic_subset": 2},
    "target-clip": {"target_clip": (0.0, 1.0)},
    "authors-ends": {"timeout_terminal": True, "success_terminal": False},
    "one-critic-nstep3": {"num_critics": 1, "n_step": 3},
    "nstep3-target-clip": {"n_step": 3, "target_clip": (0.0, 1.0)},
    "mean-target": {"target_q": "mean"},
    "mean-target-nstep3": {"target_q": "mean", "n_step": 3},
    "zero-init": {"zero_init_critic": True},
    "mean-target-zero-init": {"target_q": "mean", "zero_init_critic": True},
    "one-critic-zero-init": {"num_critics": 1, "zero_init_critic": True},
    "mean-target-zero-init-nstep3": {"target_q": "mean", "zero_init_critic": True, "n_step": 3},
    # the states standardised by the base policy's normaliser, as the base and Eq. 3 see them
    "normalized": {"normalize_obs": True},
    "mean-target-normalized": {"target_q": "mean", "normalize_obs": True},
    # no bootstrap at all: n-step returns to each episode's end, time-outs terminal, so the target is the
    # realized return G (a lower bound on time-outs): what this network can fit of E[G | s, a_c] on this data
    "monte-carlo": {"num_critics": 1, "n_step": 400, "timeout_terminal": True},
}


def _config(setting: str, noise: float) -> SACConfig:
    log_std = math.log(max(noise, 1e-6))  # a noise of 0: a'_r within 1e-6 of 0
    return SACConfig(**SETTINGS[setting], backup_entropy=False, init_log_std=log_std,
                     log_std_bounds=(log_std, log_std), device="cpu")


def collect(task: str, base_path: Path, episodes: int, noise: float, seed: int = 0) -> dict[str, np.ndarray]:
    """``episodes`` episodes of the base policy with the fixed residual noise, as replay rows (collection order)."""
    seed_everything(seed)
    env, base = make(task), load_policy(base_path)
    agent = ResidualSAC(base.obs_dim, base.act_dim, _config("default", noise))  # a_r's mean is 0
    buffer = ReplayBuffer(base.obs_dim, base.act_dim, episodes * HORIZONS[task], seed=seed)
    for episode in progress_bar(iterable=range(episodes), desc=f"collect (noise {noise})", mininterval=5.0):
        s, a_b = start_episode(env, base, None, episode_seed(seed, 0, episode))
        done = False
        while not done:
            a_c, _ = executed_action(agent if noise > 0 else None, None, s, a_b, 0)
            s_next, r, terminated, truncated, _ = env.step(a_c)
            a_b_next = base.act(s_next[None])[0]
            buffer.add(s, a_c, a_b, r, s_next, a_b_next, terminated, last=terminated or truncated)
            done = terminated or truncated
            s, a_b = s_next, a_b_next
    env.close()
    return {k: v[: len(buffer)].copy() for k, v in buffer.data.items()}


def _stored(data: dict[str, np.ndarray], cfg: SACConfig) -> ReplayBuffer:
    """The collected rows as a buffer with this setting's episode ends."""
    buffer = ReplayBuffer(data["obs"].shape[1], data["a_c"].shape[1], len(data["obs"]))
    success = data["terminated"] > 0
    terminal = terminal_flag(success, (data["last"] > 0) & ~success, cfg)
    for key in buffer.data.keys() & data.keys():  # rows collected before U was stored lack u, next_u (0)
        buffer.data[key][:] = data[key]
    buffer.data["terminated"][:] = terminal
    buffer.size, buffer.ptr = len(data["obs"]), 0
    return buffer


def _measure(agent: ResidualSAC, data: dict[str, np.ndarray], G: np.ndarray, succeeded: np.ndarray) -> dict:
    q = agent.value(torch.as_tensor(data["obs"]), torch.as_tensor(data["a_c"])).numpy()
    auc = mannwhitneyu(q[succeeded], q[~succeeded]).statistic / (succeeded.sum() * (~succeeded).sum())
    return {"Q_success": float(q[succeeded].mean()), "G_success": float(G[succeeded].mean()),
            "Q_timeout": float(q[~succeeded].mean()), "abs_error_success": float(np.abs(q - G)[succeeded].mean()),
            "spearman_Q_G": float(spearmanr(q, G).statistic) if np.ptp(q) > 0 else np.nan,  # a zero-init critic
            "auc_success": float(auc)}


def fit(job: tuple[str, dict, dict, float, int, int, int, tuple]) -> list[dict]:
    """Train one setting's critic on ``data``, measure it on ``measured`` (the same rows, or held-out
    episodes); one row per evaluation. ``normalizer``: the base policy's (mean, std) of states."""
    setting, data, measured, noise, updates, every, seed, normalizer = job
    cfg = _config(setting, noise)
    with torch_threads(1):
        seed_everything(seed)
        agent = ResidualSAC(data["obs"].shape[1], data["a_c"].shape[1], cfg)
        if cfg.normalize_obs:
            agent.set_obs_normalizer(*normalizer)
        buffer = _stored(data, cfg)
        buffer.rng = np.random.default_rng(seed)
        G, succeeded = returns_to_go(measured, cfg.gamma)  # the true returns, whatever the setting's ends
        rows = []
        for u in range(updates + 1):
            if u % every == 0:
                rows.append({"setting": setting, "updates": u, **_measure(agent, measured, G, succeeded)})
            if u < updates:
                agent.update(buffer.sample(cfg.batch_size, "cpu", cfg.n_step, cfg.gamma), update_actor=False)
    return rows


def _takes_a_minimum(setting: str) -> bool:
    cfg = SACConfig(**SETTINGS[setting])
    return cfg.num_critics > 1 and cfg.target_q == "min"


def draw(frame: pd.DataFrame, name: str, root: Path) -> None:
    """Q on successful (solid) and timed-out (dashed) transitions against updates, the return on the
    successes as a black line, and below the AUC of Q telling the two apart: settings whose target takes
    a minimum over critics on the left, one critic or their mean on the right."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, sharey="row")
    colors = dict(zip(SETTINGS, plt.get_cmap("tab20").colors))  # a setting's colour is the same in every figure
    for col, minimum in enumerate((True, False)):
        top, bottom = axes[:, col]
        for setting, part in frame.groupby("setting", sort=False):
            if _takes_a_minimum(setting) != minimum:
                continue
            top.plot(part["updates"], part["Q_success"], color=colors[setting], label=setting)
            top.plot(part["updates"], part["Q_timeout"], color=colors[setting], ls="--", lw=1)
            bottom.plot(part["updates"], part["auc_success"], color=colors[setting])
        top.axhline(frame["G_success"].iloc[0], color="black", lw=1.5, label="return on successes")
        top.axhline(0.0, color="grey", lw=0.8, ls=":")
        top.set_title("target: the minimum over critics" if minimum else "target: one critic or the mean", fontsize=9)
        top.legend(fontsize=7, ncol=2)
        bottom.axhline(0.5, color="grey", lw=0.8, ls=":")
        bottom.set(xlabel="critic updates", ylim=(0.45, 1.0))
    axes[0, 0].set_ylabel("Q(s, a_c): successes (solid), time-outs (dashed)")
    axes[1, 0].set_ylabel("AUC of Q: success vs time-out episodes")
    fig.suptitle(f"{name}: the critic alone on fixed data of its base policy (policy evaluation)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, root / "figures/paper/studies" / f"critic_fit_{name}")
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="lift-gmm")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--noise", type=float, default=0.1)
    parser.add_argument("--updates", type=int, default=40_000)
    parser.add_argument("--every", type=int, default=5_000)
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--holdout", type=int, default=0,
                        help="train on all but the last this many episodes and measure on those (0: measure on all)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parent.parent)
    parser.add_argument("--plot-only", action="store_true", help="redraw the figure from the committed CSV")
    args = parser.parse_args()
    layout = Layout("paper", args.root, study="critic_fit")
    data_name = f"{args.base}_noise{args.noise:g}"  # the collected data's; the fit's adds its holdout
    name = data_name + (f"_holdout{args.holdout}" if args.holdout else "")
    out = layout.results / "studies" / "critic_fit" / f"{name}.csv"
    if args.plot_only:
        draw(pd.read_csv(out), name, args.root)
        return
    cache = layout.checkpoints / f"{data_name}_ep{args.episodes}_s{args.seed}.npz"
    if cache.exists():
        with np.load(cache) as f:
            data = dict(f)
    else:
        data = collect(args.base.split("-")[0], layout.base_policies / f"{args.base}.pt", args.episodes, args.noise,
                       args.seed)
        cache.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(cache) as tmp, open(tmp, "wb") as f:
            np.savez(f, **data)
    G, succeeded = returns_to_go(data, 0.99)
    print(f"{len(data['obs'])} transitions, {int((data['terminated'] > 0).sum())} successes of "
          f"{int((data['last'] > 0).sum())} episodes; mean return on successful transitions {G[succeeded].mean():.3f}")
    train, measured = data, data
    if args.holdout:  # the base's episodes are i.i.d. (one seed each): the last ones are a fair test set
        episode = np.concatenate([[0], np.cumsum(data["last"][:-1] > 0)])
        trained = episode < episode.max() + 1 - args.holdout
        train, measured = ({k: v[rows] for k, v in data.items()} for rows in (trained, ~trained))
        print(f"held out: {int((measured['last'] > 0).sum())} episodes, {len(measured['obs'])} transitions, "
              f"{int((measured['terminated'] > 0).sum())} successes")
    base = load_policy(layout.base_policies / f"{args.base}.pt")
    normalizer = (base.obs_mean.numpy(), base.obs_std.numpy())
    jobs = [(s, train, measured, args.noise, args.updates, args.every, args.seed, normalizer) for s in args.settings]
    rows = [row for part in map_jobs(fit, jobs, args.workers, desc="settings") for row in part]
    run = {"base": args.base, "episodes": args.episodes, "noise": args.noise, "seed": args.seed,
           "transitions": len(data["obs"]), "successes": int((data["terminated"] > 0).sum()),
           **({"holdout": args.holdout} if args.holdout else {})}
    frame, settings = pd.DataFrame(rows), {}
    if out.exists():  # a rerun replaces its settings' rows and keeps the others, if they fit the same data
        settings = json.loads(out.with_suffix(".json").read_text())
        if {k: settings.get(k) for k in run} != run:
            raise SystemExit(f"{out} holds fits on other data ({ {k: settings.get(k) for k in run} }); move it away")
        kept = pd.read_csv(out)
        frame = pd.concat([kept[~kept["setting"].isin(args.settings)], frame], ignore_index=True)
    settings = {**run, "settings": {**settings.get("settings", {}), **{
        s: {"updates": args.updates, "every": args.every,
            "sac": {k: v for k, v in vars(_config(s, args.noise)).items() if k != "device"}} for s in args.settings}}}
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.4g")
    with atomic_path(out.with_suffix(".json")) as tmp:
        Path(tmp).write_text(json.dumps(settings, indent=2, default=list) + "\n")
    draw(frame, name, args.root)
    print(frame.round(3).to_string(index=False))


if __name__ == "__main__":  # the settings train in spawned worker processes
    main()
