"""Run records read back from ``results/<profile>/runs/<cell>/`` (or from folders of records copied
out of them), and the numbers reported from them.

Every figure and table starts from :func:`load_cells`, which refuses a missing cell, an empty
CSV or one without the run columns with one message naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from uarrl.experiments.base_policies import BasePolicySpec
from uarrl.experiments.layout import Layout
from uarrl.experiments.runs import COLUMNS, RunSpec, provenance, records_frame
from uarrl.io import atomic_path, load_checkpoint
from uarrl.policies import load_policy

REQUIRED = COLUMNS + ["condition", "run_id", "wall_s"]


def read_run(path: str | Path) -> pd.DataFrame:
    """One run's CSV, checked."""
    path = Path(path)
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise ValueError(f"run records {path} are empty") from None
    if frame.empty:
        raise ValueError(f"run records {path} have no rows")
    missing = [c for c in REQUIRED if c not in frame.columns]
    if missing:
        raise ValueError(f"run records {path} lack the columns {missing}; a run CSV has {REQUIRED}")
    return frame


def run_records(spec: RunSpec, layout: Layout) -> tuple[pd.DataFrame, str]:
    """``(records, state)`` of one run: ``"finished"``, read from its CSV, or ``"under way"``, read
    from its last checkpoint (a run writes its CSV only when it ends, and checkpoints every
    ``checkpoint_every`` steps; an interrupted run reads the same). A CSV short of ``spec.total_steps``
    (a run continued to a longer budget) gives way to the checkpoint, or reads ``"stopped at ..."``.

    Records of an earlier run of the cell on another base policy file (a retrained base under the
    same name, :func:`uarrl.experiments.runs.provenance`) are not this run's: a CSV of an earlier
    run beside a current checkpoint reads ``"under way"``; with neither current, a ValueError names
    the files. Records of other learning code are returned, the state saying so (a rerun would
    start over). FileNotFoundError when the run has saved nothing yet."""
    now = provenance(spec, layout)
    base = layout.base_policies / f"{spec.base}.pt"
    csv = layout.runs / spec.cell / f"{spec.run_id}.csv"
    ckpt = layout.checkpoints / f"{spec.run_id}.pt"

    def note(written: dict) -> str:
        return "" if written.get("code") == now["code"] else ", with other learning code than the current"

    stale = {}  # path -> why its records are not of this base policy
    if csv.is_file():
        spec_path = csv.with_suffix(".json")
        written = json.loads(spec_path.read_text()).get("provenance") if spec_path.is_file() else None
        if written is None:  # a run from before the JSON recorded it: current if newer than its base and checkpoint
            newer = [path.name for path in (base, ckpt)
                     if path.is_file() and path.stat().st_mtime > csv.stat().st_mtime]
            if newer:
                stale[csv] = f"older than {' and '.join(newer)}"
        elif written.get("base_policy") != now["base_policy"]:
            stale[csv] = "another base policy file"
        if csv not in stale:
            frame = read_run(csv)
            last = int(frame["step"].max())
            if last >= spec.total_steps:
                return frame, "finished" + note(written or now)
            if not ckpt.is_file():  # a shorter budget's records (a study stopped early, or continued since)
                return frame, f"stopped at {last} of {spec.total_steps} steps" + note(written or now)
    if ckpt.is_file():
        saved = load_checkpoint(ckpt, expected_kind="ResidualRun")
        written = saved["fingerprint"]["run"].get("provenance", {})
        if written.get("base_policy") == now["base_policy"]:
            base_spec = BasePolicySpec(**load_policy(base).metadata["spec"])
            return records_frame(spec, base_spec, saved["records"]), "under way" + note(written)
        stale[ckpt] = "another base policy file"
    if not stale:
        raise FileNotFoundError(f"{spec.run_id} has no records yet: no CSV at {csv}, no checkpoint at {ckpt}")
    raise ValueError(f"{spec.run_id}: its records are an earlier run's: "
                     + ", ".join(f"{path} ({why})" for path, why in stale.items())
                     + f"; rerunning the cell starts it over on the current {base.name}")


def load_cells(runs_dir: str | Path, cells: list[str]) -> pd.DataFrame:
    """The records of every seed of ``cells`` (folders under ``runs_dir``), with a ``cell`` column."""
    frames = []
    for cell in cells:
        folder = Path(runs_dir) / cell
        # s[0-9]: a cell's summary.csv, or another cell's records copied beside it, are not its runs
        paths = sorted(folder.glob(f"{cell}_s[0-9]*.csv"))
        if not paths:
            raise FileNotFoundError(f"no run records for {cell!r} in {folder}; run `dvc repro` (stage runs@{cell})")
        frames += [read_run(p).assign(cell=cell) for p in paths]
    return pd.concat(frames, ignore_index=True)


def at_target(run: pd.DataFrame, target: float, y: str = "success_rate") -> pd.DataFrame:
    """The evaluations of one run (sorted by step) with ``y`` >= target after step 0. The evaluation at step 0 is the
    base policy's before any update: a base that scores 0.95 over 20 episodes there has not learned it."""
    return run[(run["step"] > 0) & (run[y] >= target)]


def last_three(values: pd.Series) -> float:
    """The mean of a run's last three evaluations (sorted by step): one evaluation of 20 episodes is noisy."""
    return float(values.iloc[-3:].mean())


def steps_to_target(frame: pd.DataFrame, target: float, y: str = "success_rate") -> pd.DataFrame:
    """Per run of ``frame`` (from :func:`load_cells`): the first evaluated step after 0 with ``y`` >= target (NaN if
    never; :func:`at_target`), its wall minutes, ``y`` at step 0, at its lowest (a residual's early dip shows there),
    at the end and over the last three evaluations (one evaluation of 20 episodes is noisy), and the budget. ``y`` is
    a record column: ``success_rate``, or ``score`` (Franka Kitchen's normalized reward); the columns are named by
    :func:`measure` (``start_success``, ``lowest_success``, ``final_success``, ``last3_success``, or ``..._score``)."""
    name = measure(y)
    if y not in frame.columns:
        raise ValueError(f"the run records have no {y!r} column (only Franka Kitchen runs record 'score')")
    rows = []
    for run_id, run in frame.sort_values("step").groupby("run_id", sort=True):
        hit = at_target(run, target, y)
        rows.append({"cell": run["cell"].iloc[0],
                     "seed": int(run["seed"].iloc[0]),
                     "steps_to_target": int(hit["step"].iloc[0]) if len(hit) else np.nan,
                     "minutes_to_target": float(hit["wall_s"].iloc[0]) / 60 if len(hit) else np.nan,
                     f"start_{name}": float(run[y].iloc[0]),
                     f"lowest_{name}": float(run[y].min()),
                     f"final_{name}": float(run[y].iloc[-1]),
                     f"last3_{name}": last_three(run[y]),
                     "budget_steps": int(run["step"].iloc[-1]),
                     "minutes": float(run["wall_s"].iloc[-1]) / 60})
    return pd.DataFrame(rows)


def measure(y: str) -> str:
    """The name a table gives a record column: ``success_rate`` -> ``success``, ``score`` -> ``score``."""
    if y not in ("success_rate", "score"):
        raise ValueError(f"runs are measured by 'success_rate' or 'score', got {y!r}")
    return y.removesuffix("_rate")


def cell_settings(runs_dir: str | Path, cell: str) -> dict:
    """The run spec (``<run_id>.json``) of the cell's first seed: what its curve was run with."""
    paths = sorted((Path(runs_dir) / cell).glob(f"{cell}_s*.json"))
    if not paths:
        raise FileNotFoundError(f"no run spec for {cell!r} in {Path(runs_dir) / cell}")
    return json.loads(paths[0].read_text())


def summarize(frame: pd.DataFrame, target: float, y: str = "success_rate") -> pd.DataFrame:
    """Per cell: seeds, budget, ``y`` at step 0 and at the end (mean, min, max over seeds), each seed's mean over
    its last three evaluations (mean and min over seeds), how many seeds reached ``target`` and their mean steps to
    it (see :func:`steps_to_target`)."""
    name = measure(y)
    runs = steps_to_target(frame, target, y)
    rows = []
    for cell, group in runs.groupby("cell", sort=False):
        reached = group["steps_to_target"].dropna()
        final = group[f"final_{name}"]
        rows.append({"cell": cell, "seeds": len(group), "budget_steps": int(group["budget_steps"].max()),
                     f"start_{name}": float(group[f"start_{name}"].mean()), f"final_{name}": float(final.mean()),
                     "final_min": float(final.min()), "final_max": float(final.max()),
                     f"last3_{name}": float(group[f"last3_{name}"].mean()),
                     "last3_min": float(group[f"last3_{name}"].min()),
                     f"seeds_reaching_{target:g}": len(reached),
                     "mean_steps_to_target": float(reached.mean()) if len(reached) else np.nan,
                     "minutes_per_run": float(group["minutes"].mean())})
    return pd.DataFrame(rows)


def step_label(step: int) -> str:
    """A step count as the tables write it: 0, 5e3, 1.5e4, 3e5."""
    if step == 0:
        return "0"
    mantissa, exponent = f"{step:.1e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def compare_at(frame: pd.DataFrame, steps: list[int], y: str = "success_rate") -> pd.DataFrame:
    """Per cell, on its evaluations at ``steps`` (those every compared cell made): seeds, ``y`` at
    the first and the last of them (mean of seeds, and per seed at the last), each seed's mean over
    them and its lowest (both averaged over seeds). Cells in the order they first appear."""
    at = frame[frame["step"].isin(steps)]
    if missing := sorted(set(frame["cell"]) - set(at["cell"])):
        raise ValueError(f"cells {missing} have no evaluation at steps {steps}")
    runs = at.groupby(["cell", "seed"], sort=False)[y]
    first, last = (at[at["step"] == s].groupby("cell", sort=False)[y] for s in (min(steps), max(steps)))
    labels = [step_label(s) for s in steps]
    return pd.DataFrame({"seeds": runs.mean().groupby("cell", sort=False).size(),
                         f"step {labels[0]}": first.mean(),
                         f"mean at {', '.join(labels)}": runs.mean().groupby("cell", sort=False).mean(),
                         "lowest, mean of seeds": runs.min().groupby("cell", sort=False).mean(),
                         labels[-1]: last.mean(),
                         f"{labels[-1]} per seed": last.agg(lambda v: " / ".join(f"{x:.2f}" for x in v))})


def write_rows(path: str | Path, rows: pd.DataFrame, key: list[str]) -> pd.DataFrame:
    """Write ``rows`` into the CSV table at ``path``, replacing the old rows with the same ``key``.

    A notebook run on some base policies updates their rows in place and keeps the others'
    (``dvc repro`` removes its outputs first, so there the table is exactly ``rows``). The file
    is replaced atomically; returns the table written.
    """
    path = Path(path)
    if path.exists():
        old = pd.read_csv(path)
        if missing := [k for k in key if k not in old.columns]:
            raise ValueError(f"{path} has no column {missing}: not this table; move it away and rerun")
        ids = lambda frame: list(frame[key].astype(str).itertuples(index=False, name=None))
        new = set(ids(rows))
        rank = {k: i for i, k in enumerate(dict.fromkeys(ids(old) + ids(rows)))}  # old keys in place, new last
        table = pd.concat([old[[k not in new for k in ids(old)]], rows], ignore_index=True)
        rows = table.iloc[np.argsort([rank[k] for k in ids(table)], kind="stable")].reset_index(drop=True)
    with atomic_path(path) as tmp:
        rows.to_csv(tmp, index=False, float_format="%.6g")
    return rows
