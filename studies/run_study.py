"""Run a learner study: every method x setting x seed of a grid in studies/grids.yaml.

    python studies/run_study.py h1-noise [--seeds 0 1] [--steps 60000] [--only std0.1 ...] \
        [--workers 2] [--root .] [--ray ADDRESS --ray-storage DIR]

The runs use the paper profile's demonstrations, base policy and calibration under ``--root``
(`dvc repro` with profile paper, or notebooks 01, 03 and 04 on the base) and notebook 05's paper-profile
settings (decay rate, the baselines'), two side by side on one thread each. They checkpoint into
``runs/paper/studies/<grid>/`` and resume from there (a longer ``--steps`` continues them); each
writes ``results/paper/studies/<grid>/records/<cell>/<run_id>.csv``, its settings as ``.json`` and the
critic against the return as ``critic_<run_id>.csv``. While they go, each one's records so far are written
from its checkpoint every ``--snapshot-every`` minutes (checkpoints stay on the machine); ``--stopped`` writes
them and the critic of a study stopped early. Then `python studies/summarize.py <grid>`.

A long study runs from a worktree pinned to a commit, ``PYTHONPATH=<worktree> python
<worktree>/studies/run_study.py ... --root <checkout>``, so edits to the checkout do not reach
its workers. ``--ray`` runs them as tasks of a Ray cluster instead (``auto``: the cluster this machine
belongs to; ``local``: a Ray instance here), checkpointing into ``--ray-storage`` (docs/cluster.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

HERE = Path(__file__).resolve().parent
from uarrl import methods  # noqa: E402
from uarrl.agent import SACConfig  # noqa: E402
from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.experiments.params import load_params  # noqa: E402
from uarrl.experiments.runs import run_experiments  # noqa: E402
from uarrl.experiments.studies import (critic_vs_return, load_grid, records_so_far_every, study_specs,  # noqa: E402
                                       write_records_so_far)
from uarrl.io import atomic_path  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("grid")
    parser.add_argument("--seeds", type=int, nargs="+")
    parser.add_argument("--steps", type=int)
    parser.add_argument("--only", nargs="+", help="run only these settings of the grid")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--root", type=Path, default=HERE.parent)
    parser.add_argument("--ray", metavar="ADDRESS", help="run on Ray: a cluster address, 'auto' or 'local'")
    parser.add_argument("--ray-storage", metavar="DIR", help="the checkpoints' folder on the cluster's shared storage")
    parser.add_argument("--stopped", action="store_true",
                        help="run nothing: write the records so far and the critic of each run from its checkpoint "
                             "(a study stopped early; its JSON says where)")
    parser.add_argument("--snapshot-every", type=float, default=20, metavar="MINUTES",
                        help="while the runs go, write their records so far this often (0: only at the end)")
    args = parser.parse_args()
    if args.snapshot_every < 0:
        parser.error(f"--snapshot-every is minutes >= 0, got {args.snapshot_every}")
    grid = load_grid(HERE / "grids.yaml", args.grid)
    code = HERE.parent
    params = load_params(code / "params/05_residual_rl.yaml", [["profile", "paper"]], code / "params/profile.yaml")
    specs = study_specs(grid, params["run"], args.seeds, args.steps, args.only)
    layout = Layout("paper", args.root, study=args.grid, checkpoint_root=args.ray_storage)
    print(f"{len(specs)} runs of {args.grid}:", " ".join(s.run_id for s in specs), flush=True)
    if args.stopped:
        for spec in specs:
            write_records_so_far(spec, layout)
    else:
        ray = {"address": None if args.ray == "local" else args.ray, "storage": args.ray_storage}
        with records_so_far_every(specs, layout, args.snapshot_every * 60):
            run_experiments(specs, layout, workers=args.workers, device=args.device,
                            executor="ray" if args.ray else "local", ray=ray)
    for spec in specs:
        if methods.get(spec.method).config is SACConfig:  # ResidualSAC learners, whose critic critic_vs_return reads
            with atomic_path(layout.runs / spec.cell / f"critic_{spec.run_id}.csv") as tmp:
                critic_vs_return(layout.checkpoints / f"{spec.run_id}.pt").to_csv(tmp, index=False, float_format="%.5g")
    print(f"records in {layout.runs}; summarize with: python studies/summarize.py {args.grid}")


if __name__ == "__main__":  # the runs are spawned worker processes
    main()
