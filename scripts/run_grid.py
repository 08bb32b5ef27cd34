"""Every run of a grid's cells at once on a Ray cluster, before ``dvc repro`` collects them.

    python scripts/run_grid.py [--profile paper] [--cells params/cells.yaml params/paper_cells.yaml] \
        [--only CELL ...] [--root DIR] [-p NAME VALUE ...]

``dvc repro`` runs one stage, one cell's seeds, at a time: on a cluster that keeps five runs busy. This
submits every seed of every cell of the cell files as one Ray task each (params/05_residual_rl.yaml's
``ray`` settings, with the ``-p`` overrides), so the cluster runs as many as it has room for; each run's
records are written to ``results/<profile>/runs/<cell>/`` as it ends and its checkpoint stays in the
``ray.storage`` folder. Then ``dvc repro`` (or ``dvc repro paper/dvc.yaml``) with ``executor: ray`` and the
same storage finds every run finished in its checkpoint and only writes its notebook, records and figure
(docs/cluster.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
from uarrl.experiments.layout import Layout  # noqa: E402
from uarrl.experiments.params import parse_run_params  # noqa: E402
from uarrl.experiments.runs import cell_specs, run_experiments  # noqa: E402

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=Path, nargs="+",
                        default=[ROOT / "params/cells.yaml", ROOT / "params/paper_cells.yaml"])
    parser.add_argument("--only", nargs="+", help="run only these cells")
    args, params = parse_run_params(parser, ROOT, "the workspace holding data/, runs/ and results/")
    cells = {name: cell for path in args.cells for name, cell in yaml.safe_load(path.read_text())["cells"].items()}
    unknown = sorted(set(args.only or []) - set(cells))
    if unknown:
        raise SystemExit(f"run_grid: unknown cells {unknown}; the cell files name {sorted(cells)}")
    specs = [spec for name, cell in cells.items() if not args.only or name in args.only
             for spec in cell_specs(cell["base"], cell["method"], cell["condition"], params["run"])]
    print(f"{len(specs)} runs of {len(cells) if not args.only else len(args.only)} cells on Ray", flush=True)
    layout = Layout(params["profile"], args.root)
    run_experiments(specs, layout, device=params["device"], executor="ray", ray=params["ray"])
    print(f"records in {layout.runs}", flush=True)
