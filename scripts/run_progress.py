"""Where the runs of a cell stand: each seed's evaluations so far and its steps to the target success.

    python scripts/run_progress.py lift-gmm ours-distance long-bounded --profile paper [--out DIR] [--root DIR] \
        [-p NAME VALUE ...]

A finished run is read from its CSV (``results/<profile>/runs/<cell>/``); a run still under way,
or interrupted, from its last checkpoint (``runs/<profile>/rl/``, saved every ``checkpoint_every``
env steps), since a run writes its CSV only when it ends. Records of an earlier run of the cell,
on another base policy file, are named and left out; those of other learning code are marked.
``--out`` also writes the records of each seed found to ``DIR/<run_id>.csv`` and the table of
steps to the target to ``DIR/<cell>_steps_to_target.csv`` (one folder can gather the cells of an
ablation). The cell's settings come from params/05_residual_rl.yaml, with the ``-p`` overrides
the cell's notebook was run with (as ``scripts/run_notebook.py`` takes them: ``-p run "{seeds: [0, 1]}"``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.experiments.params import parse_run_params  # noqa: E402
from uarrl.experiments.results import run_records, steps_to_target  # noqa: E402
from uarrl.experiments.runs import cell_specs  # noqa: E402
from uarrl.io import atomic_path  # noqa: E402

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base")
    parser.add_argument("method")
    parser.add_argument("condition", nargs="?", default="default")
    parser.add_argument("--out", type=Path, default=None)
    args, params = parse_run_params(parser, ROOT, "the workspace holding results/ and runs/")
    layout = Layout(params["profile"], args.root)
    frames = []
    for spec in cell_specs(args.base, args.method, args.condition, params["run"]):
        try:
            frame, state = run_records(spec, layout)
        except (FileNotFoundError, ValueError) as err:
            print(err)
            continue
        print(f"\n{spec.run_id} ({state}, {frame['step'].iloc[-1]} of {spec.total_steps} steps evaluated)")
        columns = ["step", "success_rate", *(["score"] if "score" in frame else []),  # Kitchen's normalized reward
                   "base_action_fraction", "tau", "wall_s"]
        print(frame[columns]
              .assign(wall_s=lambda f: (f["wall_s"] / 60).round(1)).rename(columns={"wall_s": "minutes"})
              .to_string(index=False))
        frames.append(frame.assign(cell=spec.cell))
        if args.out is not None:
            with atomic_path(args.out / f"{spec.run_id}.csv") as tmp:
                frame.to_csv(tmp, index=False)
    if not frames:
        sys.exit(f"no run of cell ({args.base}, {args.method}, {args.condition}) has records yet")
    target = params["target_success"]
    print(f"\nfirst evaluation at or above {target}:")
    table = steps_to_target(pd.concat(frames, ignore_index=True), target)
    print(table.to_string(index=False))
    if args.out is not None:
        with atomic_path(args.out / f"{frames[0]['cell'].iloc[0]}_steps_to_target.csv") as tmp:
            table.to_csv(tmp, index=False)
