"""Figure helpers shared by the notebooks: learning curves with 95% bands over seeds, a stamp
naming the profile and budget, and saving as PNG and PDF without leaving half-written files."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns

from uarrl.io import atomic_path


def learning_curves(ax, frame: pd.DataFrame, y: str = "success_rate", hue: str = "label",
                    ylabel: str = "success rate", title: str | None = None, hue_order: list | None = None,
                    palette: dict | None = None) -> None:
    """Mean over seeds of ``y`` vs env steps, one line per ``hue``, with a bootstrap 95% band."""
    sns.lineplot(data=frame, x="step", y=y, hue=hue, hue_order=hue_order, palette=palette, errorbar=("ci", 95),
                 seed=0, marker="o", markersize=4, ax=ax)
    ax.set_xlabel("environment steps")
    ax.set_ylabel(ylabel)
    if y in ("success_rate", "base_action_fraction", "score"):
        ax.set_ylim(-0.03, 1.03)
    if title:
        ax.set_title(title)


def panel_figure(frame: pd.DataFrame, panels: dict[str, dict[str, str]], profile: str,
                 legend_title: str | None = None, panel_width: float = 4.6, y: str = "success_rate",
                 ylabel: str = "success rate"):
    """One panel per ``{title: {curve label: cell}}`` of run records ``frame`` (with ``cell``).

    Curves are selected by cell, so one label (say "RPL") may name a different cell in each
    panel; a label keeps its colour in every panel (colours go to labels in their first order).
    The figure is stamped with the profile and budget.
    """
    labels = list(dict.fromkeys(label for curves in panels.values() for label in curves))
    palette = dict(zip(labels, sns.color_palette(n_colors=len(labels))))
    fig, axes = plt.subplots(1, len(panels), figsize=(panel_width * len(panels), 3.8), squeeze=False)
    for ax, (title, curves) in zip(axes[0], panels.items()):
        label_of = {cell: label for label, cell in curves.items()}
        learning_curves(ax, frame[frame["cell"].isin(label_of)].assign(label=lambda f: f["cell"].map(label_of)),
                        y=y, ylabel=ylabel, title=title, hue_order=list(curves), palette=palette)
        ax.legend(title=legend_title, fontsize=7)
    stamp(fig, profile, frame)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def base_lines(ax, base: float, paper: float | None = None) -> None:
    """Mark a panel's base policy alone (dashed) and the paper's base, where it reports one (dotted)."""
    ax.axhline(base, color="black", ls="--", lw=1, label=f"base policy ({base:.2f})")
    if paper is not None:
        ax.axhline(paper, color="grey", ls=":", lw=1.5, label=f"paper's base ({paper:.2f})")
    ax.legend(fontsize=7, ncol=3, loc="upper center")  # in rows along the top: a column of seven curves hid them


def budget_label(frame: pd.DataFrame) -> str:
    seeds = frame.groupby("cell")["seed"].nunique()
    count = f"{seeds.min()}" if seeds.min() == seeds.max() else f"{seeds.min()}-{seeds.max()}"
    noun = "seeds" if seeds.max() > 1 else "seed"
    return f"up to {int(frame['step'].max()):,} env steps per run, {count} {noun} per curve"


def stamp(fig, profile: str, frame: pd.DataFrame) -> None:
    """Name the profile and budget in the corner, so a quick figure is never mistaken for the paper's."""
    fig.text(0.995, 0.005, f"profile: {profile} | {budget_label(frame)} | bands: 95% CI over seeds",
             ha="right", va="bottom", fontsize=7, color="0.4")


def save_figure(fig, path_stem: str | Path, dpi: int = 120, formats: tuple[str, ...] = ("png", "pdf")) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.pdf`` (or ``formats``), each to a temporary file first; equal figures give
    equal files."""
    paths = []
    for ext in formats:
        path = Path(f"{path_stem}.{ext}")
        with atomic_path(path) as tmp:
            # no creation date in the PDF: the same figure gives the same bytes, so a redraw shows no diff
            fig.savefig(tmp, dpi=dpi, format=ext, bbox_inches="tight",
                        metadata={"CreationDate": None} if ext == "pdf" else None)
        paths.append(path)
    return paths
