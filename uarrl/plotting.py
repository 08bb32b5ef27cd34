"""Figure helpers shared by the notebooks: learning curves with 95% bands over seeds, a stamp
naming the profile and budget, and saving as PNG and PDF without leaving half-written files."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import seaborn as sns

from uarrl.io import atomic_path


def learning_curves(ax, frame: pd.DataFrame, y: str = "success_rate", hue: str = "label",
                    ylabel: str = "success rate", title: str | None = None) -> None:
    """Mean over seeds of ``y`` vs env steps, one line per ``hue``, with a bootstrap 95% band."""
    sns.lineplot(data=frame, x="step", y=y, hue=hue, errorbar=("ci", 95), seed=0, marker="o",
                 markersize=4, ax=ax)
    ax.set_xlabel("environment steps")
    ax.set_ylabel(ylabel)
    if y in ("success_rate", "base_action_fraction"):
        ax.set_ylim(-0.03, 1.03)
    if title:
        ax.set_title(title)


def budget_label(frame: pd.DataFrame) -> str:
    seeds = frame.groupby("cell")["seed"].nunique()
    count = f"{seeds.min()}" if seeds.min() == seeds.max() else f"{seeds.min()}-{seeds.max()}"
    return f"up to {int(frame['step'].max()):,} env steps per run, {count} seeds per curve"


def stamp(fig, profile: str, frame: pd.DataFrame) -> None:
    """Name the profile and budget in the corner, so a quick figure is never mistaken for the paper's."""
    fig.text(0.995, 0.005, f"profile: {profile} | {budget_label(frame)} | bands: 95% CI over seeds",
             ha="right", va="bottom", fontsize=7, color="0.4")


def save_figure(fig, path_stem: str | Path, dpi: int = 120) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.pdf``, each to a temporary file first."""
    paths = []
    for ext in ("png", "pdf"):
        path = Path(f"{path_stem}.{ext}")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=ext, bbox_inches="tight")
        paths.append(path)
    return paths
