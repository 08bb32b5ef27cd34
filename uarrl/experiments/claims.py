"""The claims table: each of the paper's claims beside what this project's run records show.

A claim is tested by one or more comparisons of two groups of runs (say ours and RPL). Each run gives
one number, a *measure* of one record column over its evaluations: its ``final`` value, the mean of its
last three (``last3``: one evaluation of 20 episodes is noisy), its ``lowest`` or its ``mean``. A
comparison is the difference of the two groups' means with a 95% bootstrap interval over runs
(``scipy.stats.bootstrap``, seeded); it *holds* when the interval lies on the side the paper's claim
expects, is *opposite* when it lies on the other side, and is *not shown* when it spans 0. A claim is
``reproduced`` when all its comparisons hold, ``partly`` when some do, ``not`` when none does. Notebook 11
writes the table to ``results/<profile>/claims.md``.
"""

from __future__ import annotations

import glob
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from uarrl.experiments.results import last_three

MEASURES = ("final", "last3", "lowest", "mean")


@dataclass(frozen=True)
class Comparison:
    """``a`` against ``b`` (record selections: :func:`select`), the paper expecting ``a`` > ``b`` (or <)."""
    label: str
    a: dict
    b: dict
    measure: str = "final"
    y: str = "success_rate"
    expect: str = ">"

    def __post_init__(self):
        if self.measure not in MEASURES:
            raise ValueError(f"comparison {self.label!r}: measure must be one of {MEASURES}, got {self.measure!r}")
        if self.expect not in (">", "<"):
            raise ValueError(f"comparison {self.label!r}: expect must be '>' or '<', got {self.expect!r}")


def select(root: str | Path, selection: dict, profile: str) -> pd.DataFrame:
    """The records a selection names: ``records`` (a glob or a list of globs relative to ``root``, ``{profile}``
    filled in) and an optional ``where`` ({column: value}) that keeps matching rows."""
    patterns = selection["records"]
    patterns = [patterns] if isinstance(patterns, str) else list(patterns)
    paths = sorted({p for pattern in patterns
                    for p in glob.glob(str(Path(root) / pattern.format(profile=profile)))})
    if not paths:
        raise FileNotFoundError(f"no run records match {patterns} under {root}; run `dvc repro` first")
    frame = pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
    for column, value in (selection.get("where") or {}).items():
        if column not in frame:
            raise ValueError(f"records {patterns} have no column {column!r} to select on")
        frame = frame[frame[column] == value]
    if frame.empty:
        raise ValueError(f"no records of {patterns} where {selection.get('where')}")
    return frame


def per_run(frame: pd.DataFrame, measure: str, y: str) -> np.ndarray:
    """One number per run (``run_id``): ``y`` at its last evaluation, its mean over the last three, its lowest or
    its mean over evaluations."""
    if y not in frame:
        raise ValueError(f"the records have no column {y!r}")
    runs = frame.dropna(subset=[y]).sort_values("step").groupby("run_id")[y]
    if measure == "last3":
        return runs.apply(last_three).to_numpy(dtype=float)
    return {"final": runs.last, "lowest": runs.min, "mean": runs.mean}[measure]().to_numpy(dtype=float)


def difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> tuple[float, float, float]:
    """Mean of ``a`` minus mean of ``b``, with a 95% percentile-bootstrap interval over runs (9999 resamples);
    no interval (NaN) with fewer than 2 runs a side."""
    point = float(a.mean() - b.mean())
    if min(len(a), len(b)) < 2:
        return point, math.nan, math.nan
    if np.ptp(np.concatenate([a, b])) == 0:  # every run equal: no spread to resample
        return point, point, point
    result = stats.bootstrap((a, b), lambda x, z, axis=-1: x.mean(axis=axis) - z.mean(axis=axis),
                             confidence_level=0.95, n_resamples=9999, method="percentile",
                             random_state=np.random.default_rng(seed))
    return point, float(result.confidence_interval.low), float(result.confidence_interval.high)


def outcome(low: float, high: float, expect: str) -> str:
    """Where the interval lies against the paper's expected sign: ``holds``, ``opposite`` or ``not shown`` (also
    without an interval)."""
    above, below = low > 0, high < 0
    if (above and expect == ">") or (below and expect == "<"):
        return "holds"
    if above or below:
        return "opposite"
    return "not shown"


def verdict(outcomes: list[str]) -> str:
    """``reproduced`` (every comparison holds), ``partly`` (some) or ``not``."""
    held = sum(o == "holds" for o in outcomes)
    return "reproduced" if held == len(outcomes) else "partly" if held else "not"


def compare(root: str | Path, comparison: Comparison, profile: str, seed: int = 0) -> dict:
    """One comparison's row: both groups' means and run counts, the budget (the last evaluated step), the
    difference and its interval, the outcome."""
    frames = [select(root, side, profile) for side in (comparison.a, comparison.b)]
    a, b = (per_run(frame, comparison.measure, comparison.y) for frame in frames)
    point, low, high = difference(a, b, seed)
    return {"comparison": comparison.label, "measure": f"{comparison.measure} {comparison.y}",
            "a": float(a.mean()), "b": float(b.mean()), "runs": f"{len(a)} / {len(b)}",
            "steps": int(max(frame["step"].max() for frame in frames)),
            "difference": point, "low": low, "high": high, "expect": comparison.expect,
            "outcome": outcome(low, high, comparison.expect)}


def claims_table(root: str | Path, claims: dict, profile: str, seed: int = 0) -> pd.DataFrame:
    """Every comparison of every claim (``{name: {claim, paper, evidence, budget, comparisons: [...]}}``, as
    params/11_claims.yaml writes them), one row each, with its claim's verdict."""
    rows = []
    for name, claim in claims.items():
        found = [compare(root, Comparison(**c), profile, seed) for c in claim["comparisons"]]
        claim_verdict = verdict([row["outcome"] for row in found])
        rows += [{"claim": name, "verdict": claim_verdict, **row} for row in found]
    return pd.DataFrame(rows)


def claims_markdown(table: pd.DataFrame, claims: dict, title: str, note: str) -> str:
    """The claims page: per claim, the paper's result, the evidence and budget, and its comparisons."""
    lines = [f"# {title}", "", note, "",
             "| claim | paper | evidence | comparison (per-run measure) | a vs b (runs, env steps) | a - b [95% CI] | outcome | verdict |",
             "|---|---|---|---|---|---|---|---|"]
    for name, rows in table.groupby("claim", sort=False):
        claim = claims[name]
        for i, row in enumerate(rows.itertuples()):
            head = (f"{claim['claim']} | {claim['paper']} | {claim['evidence']}" if i == 0 else " | | ")
            interval = "no interval (one run a side)" if math.isnan(row.low) else f"[{row.low:+.2f}, {row.high:+.2f}]"
            lines.append(f"| {head} | {row.comparison} ({row.measure}) | {row.a:.2f} vs {row.b:.2f} ({row.runs}, "
                         f"{row.steps:,}) | {row.difference:+.2f} {interval} | {row.outcome} | "
                         f"{row.verdict if i == 0 else ''} |")
    return "\n".join(lines) + "\n"
