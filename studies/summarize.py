"""A learner study's table and figure, redrawn from its committed records in seconds.

    python studies/summarize.py h1-noise [--root .]

Reads ``results/paper/studies/<grid>/records/`` (studies/run_study.py) and writes
``results/paper/studies/<grid>/summary.csv`` (:func:`uarrl.experiments.studies.summarize_study`,
one row per method x setting) and ``figures/paper/studies/<grid>.png``/``.pdf``: success rate,
the residual's entropy and its mean |a_r| against env steps, one curve per setting with a 95% band
over seeds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.experiments.studies import study_records, summarize_study  # noqa: E402
from uarrl.io import atomic_path  # noqa: E402
from uarrl.plotting import learning_curves, save_figure, stamp  # noqa: E402

PANELS = {"success_rate": "success rate (evaluation)", "entropy": "residual entropy (training)",
          "abs_a_r": "mean |a_r| (training)"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("grid")
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1])
    args = parser.parse_args()
    layout = Layout("paper", args.root, study=args.grid)
    try:
        summary = summarize_study(layout.runs)
    except (FileNotFoundError, ValueError) as err:  # no records, or a broken one: say which
        sys.exit(f"summarize {args.grid}: {err}")
    with atomic_path(layout.runs.parent / "summary.csv") as tmp:
        summary.to_csv(tmp, index=False, float_format="%.4g")
    frame = study_records(layout.runs)
    frame["label"] = frame["method"] + " " + frame["condition"]
    panels = [y for y in PANELS if y in frame and frame[y].notna().any()]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
    for ax, y in zip(axes[0], panels):
        learning_curves(ax, frame.dropna(subset=[y]), y=y, ylabel=PANELS[y],
                        hue_order=sorted(frame["label"].unique()))
        ax.legend(fontsize=7)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k"))
    base = frame["base_policy"].iloc[0]
    fig.suptitle(f"study {args.grid}: {base}", fontsize=10)
    stamp(fig, "paper", frame)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    out = layout.figures / "studies" / args.grid
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, out)
    print(summary.to_string(index=False))


if __name__ == "__main__":
    main()
