"""Learner studies: a named grid of residual-learner settings, run on one base policy and read back.

A grid (``studies/grids.yaml``) names a base policy, the methods, seeds, budget and evaluation,
and its *settings*: each a condition of notebook 05 (overrides of RunSpec fields, ``sac`` merged
into the paper profile's). :func:`study_specs` turns it into run specs; the runs go through
:func:`uarrl.experiments.runs.run_experiments` like every other run, under a
:class:`~uarrl.experiments.layout.Layout` with ``study=<grid>``, so their records
(``results/paper/studies/<grid>/records/<cell>/<run_id>.csv`` and ``.json``) and checkpoints stay
apart from the pipeline's. A run writes its records when it ends; :func:`write_records_so_far` writes
those of a run under way from its checkpoint (:func:`records_so_far_every` does it every so often while a
study goes), since checkpoints stay on the machine that wrote them. After a run, :func:`critic_vs_return` on
its checkpoint writes ``critic_<run_id>.csv``: does the critic know what happened?

:func:`summarize_study` is the table a study is read by, one row per (method, setting).
"""

from __future__ import annotations

import json
import threading
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import torch
import yaml

from uarrl.agent import ResidualSAC, SACConfig
from uarrl.buffer import returns_to_go
from uarrl.experiments.layout import Layout
from uarrl.experiments.results import read_run, run_records, steps_to_target
from uarrl.experiments.runs import RunSpec, cell_specs, write_run
from uarrl.io import load_checkpoint

GRID_KEYS = {"about", "base", "methods", "seeds", "total_steps", "eval_every", "eval_episodes", "checkpoint_every",
             "settings"}
TARGET = 0.95  # the success a study counts steps to (issue 36's bar)
AT_STEPS = (10_000, 30_000)  # where the residual's entropy and |a_r| are read


def load_grid(path: str | Path, name: str) -> dict:
    """Grid ``name`` of the YAML file ``path``, checked: one clear error for an unknown name or key."""
    grids = yaml.safe_load(Path(path).read_text()) or {}
    if name not in grids:
        raise ValueError(f"no study grid {name!r} in {path}; it has {sorted(grids)}")
    grid = grids[name]
    if not isinstance(grid, dict) or set(grid) - GRID_KEYS or not {"base", "methods", "settings"} <= set(grid):
        raise ValueError(f"study grid {name!r} in {path}: need base, methods and settings, may have "
                         f"{sorted(GRID_KEYS)}; got {sorted(grid) if isinstance(grid, dict) else grid!r}")
    if not grid["settings"]:
        raise ValueError(f"study grid {name!r} in {path} has no settings")
    return grid


def study_specs(grid: dict, settings: dict, seeds: list[int] | None = None, steps: int | None = None,
                only: list[str] | None = None) -> list[RunSpec]:
    """The run specs of ``grid`` (every method x setting x seed) on notebook 05's run ``settings``
    (the paper profile's ``run``: the decay rate, the baselines' settings); ``seeds``, ``steps`` and
    ``only`` (setting names) narrow or lengthen it from the command line."""
    settings_ = grid["settings"]
    if only and (unknown := sorted(set(only) - set(settings_))):
        raise ValueError(f"unknown settings {unknown}; the grid has {sorted(settings_)}")
    run = {k: grid[k] for k in ("seeds", "total_steps", "eval_every", "eval_episodes", "checkpoint_every") if k in grid}
    if seeds is not None:
        run["seeds"] = list(seeds)
    if steps is not None:
        run["total_steps"] = steps
    conditions = {name: {**run, **(overrides or {})} for name, overrides in settings_.items()}
    cell_settings = {**settings, "conditions": conditions}
    return [spec for method in grid["methods"] for name in settings_ if not only or name in only
            for spec in cell_specs(grid["base"], method, name, cell_settings)]


def write_records_so_far(spec: RunSpec, layout: Layout, margin: int = 0) -> int | None:
    """Write the records of a run under way, read from its checkpoint, as its CSV and JSON (the settings and
    provenance it runs with, and ``stopped_at_step``); a later run continues from the checkpoint and writes the
    final ones. Returns the checkpoint's step, or None where nothing is written: the run has finished or stopped
    (its CSV says so), has no checkpoint yet, or its checkpoint is less than ``margin`` steps from the end (its own
    final write comes next, and a snapshot must not land after it)."""
    try:
        frame, state = run_records(spec, layout)
    except FileNotFoundError:
        return None
    if not state.startswith("under way"):
        return None
    saved = load_checkpoint(layout.checkpoints / f"{spec.run_id}.pt", "ResidualRun")
    if saved["step"] > spec.total_steps - margin:
        return None
    learner = {k: v for k, v in saved["fingerprint"]["config"].items() if k != "device"}
    write_run(spec, layout, frame, {**asdict(spec), "learner": learner,
                                    "provenance": saved["fingerprint"]["run"]["provenance"],
                                    "stopped_at_step": int(frame["step"].max())})
    return int(saved["step"])


@contextmanager
def records_so_far_every(specs: list[RunSpec], layout: Layout, seconds: float):
    """While the block runs (a study's runs), write each run's records so far every ``seconds`` (0: never), from a
    thread of this process: :func:`write_records_so_far`, keeping a checkpoint interval's distance from each run's
    end. A snapshot that fails is reported and the study goes on."""
    stop = threading.Event()

    def snapshots() -> None:
        while not stop.wait(seconds):
            for spec in specs:
                try:
                    step = write_records_so_far(spec, layout, margin=spec.checkpoint_every)
                except Exception as err:  # noqa: BLE001: a snapshot must not end hours of runs
                    print(f"{spec.run_id}: records so far not written ({type(err).__name__}: {err})", flush=True)
                else:
                    if step is not None:
                        print(f"{spec.run_id}: records so far written (checkpoint at step {step})", flush=True)

    thread = threading.Thread(target=snapshots, name="records-so-far", daemon=True)
    if seconds > 0:
        thread.start()
    try:
        yield
    finally:
        stop.set()
        if thread.is_alive():
            thread.join()


def critic_vs_return(checkpoint: str | Path, window: int = 10_000) -> pd.DataFrame:
    """Q(s, a_c) of a ResidualSAC run's critics (reduced as its target reduces them) against the return
    reached from the same stored transitions, per window of env steps (a tail under a tenth of a
    window, the steps a checkpoint runs past its step to end an episode, joins the window before).

    On episodes that ended in success the return is exact (gamma^k for a success k steps later);
    on timed-out ones it is 0, a lower bound. ``learner`` rows are the transitions where the residual
    was executed (a_c != a_b). A critic nearly constant, alike on both kinds of episode and above
    the returns, gives the actor an action gradient that is noise.

    Where the checkpoint's actor has gone, on each window's states: ``mean_a_r``, its deterministic
    residual's mean |a_r| per dimension (exploration noise excluded: what an evaluation executes),
    ``bias_a_r``, the part of it a constant offset explains (|mean over the window's states of a_r| per
    dimension, averaged over dimensions: equal to ``mean_a_r`` for a drift, near 0 for a residual that
    varies with the state), and the critic at the base action and at the one that residual makes,
    ``Q_base`` and ``Q_mean``: an actor far from 0 on a critic that scores both alike follows the
    critic's errors.
    """
    state = load_checkpoint(checkpoint, expected_kind="ResidualRun")
    if state["fingerprint"]["agent"] != "ResidualSAC":
        raise ValueError(f"{checkpoint}: a {state['fingerprint']['agent']} run; this reads ResidualSAC runs only")
    agent = ResidualSAC(*state["agent"]["dims"], SACConfig(**{**state["agent"]["config"], "device": "cpu"}))
    agent.load_state_dict(state["agent"])
    buffer = state["buffer"]
    data = buffer["data"]  # rows in collection order unless the buffer wrapped
    if len(data["obs"]) == buffer["capacity"] and buffer["ptr"] != 0:
        raise ValueError(f"{checkpoint}: its replay buffer wrapped; the returns need the rows in collection order")
    G, succeeded = returns_to_go(data, agent.cfg.gamma, agent.cfg.success_terminal)
    learner = np.abs(data["a_c"] - data["a_b"]).max(axis=-1) > 0
    obs, a_b = torch.as_tensor(data["obs"]), torch.as_tensor(data["a_b"])
    a_r = torch.as_tensor(agent.residual(data["obs"], deterministic=True))
    q, q_base, q_mean = (agent.value(obs, action).numpy() for action in
                         (torch.as_tensor(data["a_c"]), agent.critic_action(torch.zeros_like(a_r), a_b),
                          agent.critic_action(a_r, a_b)))
    a_r = a_r.numpy()

    def mean(values, where):
        return float(values[where].mean()) if where.any() else np.nan
    # a checkpoint lands at the first episode end past its step: a tail under a tenth of a window joins the one before
    starts = list(range(0, max(len(G) - window // 10, 1), window))
    rows = []
    for lo, hi in zip(starts, starts[1:] + [len(G)]):
        s = slice(lo, hi)
        ok, out, acted = succeeded[s], ~succeeded[s], learner[s]
        rows.append({"step_from": lo, "step_to": hi, "success_share": float(ok.mean()),
                     "Q_success": mean(q[s], ok), "G_success": mean(G[s], ok), "Q_timeout": mean(q[s], out),
                     "learner_share": float(acted.mean()), "Q_learner": mean(q[s], acted),
                     "G_learner": mean(G[s], acted), "mean_a_r": float(np.abs(a_r[s]).mean()),
                     "bias_a_r": float(np.abs(a_r[s].mean(axis=0)).mean()),
                     "Q_base": float(q_base[s].mean()), "Q_mean": float(q_mean[s].mean())})
    return pd.DataFrame(rows)


def _mean(values) -> float:
    """The mean of the numbers that are not NaN (NaN if none)."""
    values = [v for v in values if not np.isnan(v)]
    return float(np.mean(values)) if values else np.nan


def _at(run: pd.DataFrame, column: str, step: int) -> float:
    """A run's training statistic logged at the evaluation of ``step`` (the mean since the one before)."""
    if column not in run:
        return np.nan
    row = run[run["step"] == step]
    return float(row[column].iloc[0]) if len(row) else np.nan


def record_paths(runs_dir: str | Path) -> list[Path]:
    """A study's run CSVs (``<cell>/<run_id>.csv``), without the critic files beside them."""
    return sorted(p for p in Path(runs_dir).glob("*/*.csv") if not p.name.startswith("critic_"))


def study_records(runs_dir: str | Path) -> pd.DataFrame:
    """Every run record of a study, with a ``cell`` column (its folder), as :func:`~uarrl.experiments.results.
    load_cells` reads a pipeline's."""
    paths = record_paths(runs_dir)
    if not paths:
        raise FileNotFoundError(f"no study records in {runs_dir}; run studies/run_study.py first")
    return pd.concat([read_run(p).assign(cell=p.parent.name) for p in paths], ignore_index=True)


def summarize_study(runs_dir: str | Path) -> pd.DataFrame:
    """One row per cell (method x setting) of a study's records: seeds, budget, the first step after 0
    each seed reached :data:`TARGET` (``seeds_at_target`` of them; the mean step among those),
    the mean over seeds of each seed's last three evaluations and of its lowest, the lowest
    single evaluation (per run from :func:`~uarrl.experiments.results.steps_to_target`), the residual's
    entropy and mean |a_r| at :data:`AT_STEPS`, and the critic against the return on the last window of
    each run's ``critic_<run_id>.csv`` (means over seeds)."""
    runs_dir = Path(runs_dir)
    frame = study_records(runs_dir)
    rows = []
    for cell, runs in steps_to_target(frame, TARGET).groupby("cell", sort=True):
        cell_dir = runs_dir / cell
        spec = json.loads(sorted(cell_dir.glob("*_s*.json"))[0].read_text())
        reached = runs["steps_to_target"].dropna()
        row = {"cell": cell, "method": spec["method"], "setting": spec["condition"],
               "sac": json.dumps(spec["sac"], sort_keys=True), "seeds": len(runs),
               "budget_steps": int(runs["budget_steps"].min()),
               "start_success": float(runs["start_success"].mean()),
               "seeds_at_target": len(reached),
               "mean_steps_to_target": float(reached.mean()) if len(reached) else np.nan,
               "last3_mean": float(runs["last3_success"].mean()),
               "last3_min_seed": float(runs["last3_success"].min()),
               "lowest_mean": float(runs["lowest_success"].mean()),
               "lowest": float(runs["lowest_success"].min())}
        seeds = [run for _, run in frame[frame["cell"] == cell].groupby("run_id")]
        for step in AT_STEPS:
            k = f"{step // 1000}k"
            row[f"entropy_{k}"] = _mean([_at(r, "entropy", step) for r in seeds])
            row[f"abs_a_r_{k}"] = _mean([_at(r, "abs_a_r", step) for r in seeds])
        critics = [pd.read_csv(p).iloc[-1] for p in sorted(cell_dir.glob("critic_*.csv"))]
        row["critic_window_to"] = _mean([c["step_to"] for c in critics])  # the last checkpoint's step
        for column in ("Q_success", "G_success", "Q_timeout", "Q_learner", "G_learner", "mean_a_r", "bias_a_r",
                       "Q_base", "Q_mean"):
            row[f"last_{column}"] = _mean([c.get(column, np.nan) for c in critics])  # earlier files lack the later columns
        rows.append(row)
    return pd.DataFrame(rows)
