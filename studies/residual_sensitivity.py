"""How large a residual can a base policy take? Its success under a fixed residual, no learning.

    python studies/residual_sensitivity.py [--base lift-gmm] [--episodes 20] [--workers 2] [--root .] [--plot-only]

The learner studies found the residual learner collapsing Lift-GMM within 5e3 steps however small
its exploration noise or slow its actor (docs/studies.md). This asks what a residual of a given size
does by itself: the base policy acts, and every step executes ``clip(a_b + a_r)`` with a_r either a
constant bias b on one group of action dimensions (robosuite's OSC: position deltas 0-2, rotation
deltas 3-5) or Gaussian noise of std sigma on all seven. A constant bias in a delta
controller integrates: b on the rotation dims turns the gripper by b x 0.5 rad every step. Writes
``results/paper/studies/sensitivity/<base>.csv`` (one row per residual, its settings in the row) and
``figures/paper/studies/sensitivity_<base>.png``; ``--plot-only`` redraws the figure from that CSV (stage
``sensitivity_figure``, seconds).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from uarrl.episodes import evaluate  # noqa: E402
from uarrl.envs import make  # noqa: E402
from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.io import atomic_path  # noqa: E402
from uarrl.plotting import save_figure  # noqa: E402
from uarrl.policies import load_policy  # noqa: E402
from uarrl.utils import map_jobs  # noqa: E402

GROUPS = {"position": [0, 1, 2], "rotation": [3, 4, 5], "all": list(range(7))}
SIZES = (0.01, 0.03, 0.1)


@dataclass
class FixedResidual:
    """An agent (as :func:`uarrl.episodes.evaluate` takes one) whose residual is set, not learned:
    a constant ``bias`` on ``dims``, or Gaussian noise of std ``noise`` on every dimension."""

    kind: str  # "bias" | "noise"
    group: str
    size: float
    seed: int = 0

    def __post_init__(self):
        self.rng = np.random.default_rng(self.seed)

    def act(self, obs: np.ndarray, a_b: np.ndarray, deterministic: bool = True):
        a_r = np.zeros_like(a_b)
        if self.kind == "bias":
            a_r[:, GROUPS[self.group]] = self.size
        else:
            a_r[:, GROUPS[self.group]] = self.size * self.rng.standard_normal((len(a_b), len(GROUPS[self.group])))
        return np.clip(a_b + a_r, -1.0, 1.0), np.zeros(len(a_b), bool)


def job(args) -> dict:
    base_path, task, residual, episodes = args
    result = evaluate(make(task), load_policy(base_path), residual, None, episodes=episodes, seed=0)
    about = {"kind": "none", "group": "none", "size": 0.0} if residual is None else \
        {"kind": residual.kind, "group": residual.group, "size": residual.size}
    return {**about, "success_rate": result["success_rate"], "episodes": episodes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="lift-gmm")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1])
    parser.add_argument("--plot-only", action="store_true", help="redraw the figure from the committed CSV")
    args = parser.parse_args()
    out = args.root / "results/paper/studies/sensitivity" / f"{args.base}.csv"
    if args.plot_only:
        draw(pd.read_csv(out), args.base, args.root)
        return
    layout = Layout("paper", args.root)
    base_path = layout.base_policies / f"{args.base}.pt"
    task = load_policy(base_path).metadata["task"]
    residuals = [None] + [FixedResidual("bias", g, b) for g in ("position", "rotation") for b in SIZES] \
        + [FixedResidual("noise", "all", s) for s in SIZES]
    rows = map_jobs(job, [(base_path, task, r, args.episodes) for r in residuals], args.workers,
                    desc="fixed residuals")
    frame = pd.DataFrame(rows).assign(base=args.base, task=task, seed=0)
    with atomic_path(out) as tmp:
        frame.to_csv(tmp, index=False)
    draw(frame, args.base, args.root)
    print(frame.to_string(index=False))


def draw(frame: pd.DataFrame, base: str, root: Path) -> None:
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    alone = frame.loc[frame["kind"] == "none", "success_rate"].iloc[0]
    ax.axhline(alone, color="grey", ls="--", lw=1, label="base alone")
    for (kind, group), part in frame[frame["kind"] != "none"].groupby(["kind", "group"]):
        label = f"bias on {group} dims" if kind == "bias" else "noise on all dims (std)"
        ax.plot(part["size"], part["success_rate"], marker="o", label=label)
    ax.set_xscale("log")
    ax.set_xlabel("residual size (|a_r| per dimension, or its std)")
    ax.set_ylabel(f"success rate ({frame['episodes'].iloc[0]} episodes)")
    ax.set_ylim(-0.03, 1.03)
    ax.set_title(f"{base}: the base policy under a fixed residual", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, root / "figures/paper/studies" / f"sensitivity_{base}")


if __name__ == "__main__":  # map_jobs spawns worker processes
    main()
