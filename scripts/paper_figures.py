"""Redraw the paper-profile figures from the run records in git, in seconds (stage ``paper_figures``).

    python scripts/paper_figures.py [names ...] [--root .]

Each figure of ``params/paper_figures.yaml`` names its curves by record globs, so a curve's seeds may come
from several cells (a run continued under another condition); it writes ``figures/paper/<name>.png``/``.pdf``
and, if asked, its table. The runs that made the records are the paper profile's (notebook 05's cells).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from uarrl.experiments.results import compare_at, read_run, steps_to_target, summarize  # noqa: E402
from uarrl.io import atomic_path  # noqa: E402
from uarrl.plotting import panel_figure, save_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TABLES = ("steps_to_target", "compare_at", "summarize")


def curves(figure: dict, root: Path) -> tuple[pd.DataFrame, dict[str, dict[str, str]]]:
    """The records of every curve (``cell``: the label, prefixed by the panel's title when there are several
    panels) and the panels as :func:`uarrl.plotting.panel_figure` takes them."""
    several = len(figure["panels"]) > 1
    frames, panels = [], {}
    for title, labels in figure["panels"].items():
        panels[title] = {}
        for label, globs in labels.items():
            cell = f"{title}: {label}" if several else label
            paths = sorted({p for g in globs for p in root.glob(g)})
            if not paths:
                raise FileNotFoundError(f"no records match {globs} (curve {label!r} of panel {title!r})")
            runs = sorted((read_run(p) for p in paths), key=lambda run: run["seed"].iloc[0])  # seeds in order
            frames += [run.assign(cell=cell) for run in runs]
            panels[title][label] = cell
            if label in figure.get("learner_copy", {}):
                copy = figure["learner_copy"][label]
                frames += [run.assign(cell=f"{title}: {copy}" if several else copy,
                                      success_rate=run["learner_success_rate"], base_action_fraction=0.0)
                           for run in runs]
                panels[title][copy] = f"{title}: {copy}" if several else copy
    frame = pd.concat(frames, ignore_index=True)
    if "max_step" in figure:
        frame = frame[frame["step"] <= figure["max_step"]]
    return frame, panels


def table(frame: pd.DataFrame, spec: dict) -> pd.DataFrame:
    if spec["kind"] not in TABLES:
        raise ValueError(f"unknown table kind {spec['kind']!r}; choose one of {TABLES}")
    if spec["kind"] == "steps_to_target":
        return steps_to_target(frame, spec["target"]).round(2)
    if spec["kind"] == "summarize":
        return summarize(frame, spec["target"])
    steps = spec["steps"]
    if steps == "common":
        steps = sorted(set.intersection(*(set(f["step"]) for _, f in frame.groupby("cell"))))
    return compare_at(frame, steps).round(2).reset_index()


def draw(name: str, figure: dict, root: Path) -> None:
    frame, panels = curves(figure, root)
    fig = panel_figure(frame, panels, "paper", legend_title=figure.get("legend_title"),
                       panel_width=figure.get("panel_width", 4.6))
    if "target" in figure:
        for ax in fig.axes:
            ax.axhline(figure["target"], color="grey", ls=":", lw=1.5)
    save_figure(fig, root / "figures/paper" / name)
    if "table" in figure:
        with atomic_path(root / figure["table"]["path"]) as tmp:
            table(frame, figure["table"]).to_csv(tmp, index=False)
    print(f"{name}: {frame['cell'].nunique()} curves, {frame['run_id'].nunique()} runs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="figures of the params file (default: all)")
    parser.add_argument("--root", type=Path, default=ROOT)
    args = parser.parse_args()
    figures = yaml.safe_load((ROOT / "params/paper_figures.yaml").read_text())
    unknown = sorted(set(args.names) - set(figures))
    if unknown:
        parser.error(f"unknown figures {unknown}; params/paper_figures.yaml has {sorted(figures)}")
    for name in args.names or figures:
        draw(name, figures[name], args.root)


if __name__ == "__main__":
    main()
