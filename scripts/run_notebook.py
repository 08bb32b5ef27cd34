"""Execute a jupytext notebook with papermill, parameterised from a YAML params file.

    python scripts/run_notebook.py notebooks/00_quickstart.py params/00_quickstart.yaml \\
        runs/notebooks/00_quickstart.ipynb [-p name value ...]

The .py source (jupytext percent format) is the notebook's source of truth; it is converted
in memory, run with the notebook's own folder as working directory (as in JupyterLab), and the
executed notebook is written to a temporary file first and renamed when the run succeeded
(:func:`uarrl.io.atomic_path`).
``-p`` values are parsed as YAML (``-p device cpu``); a mapping merges into the file's
(``-p run "{total_steps: 100}"`` changes one of notebook 05's run settings).

Budget profiles (:func:`uarrl.experiments.params.load_params`): a params file may hold a ``profiles:``
mapping, profile name -> overrides of its top-level values. The active profile is ``profile`` in
``params/profile.yaml`` (or ``-p profile NAME``); it is passed to notebooks that declare a
``profile`` parameter, which keep their files under that profile's folders
(:mod:`uarrl.experiments.layout`).

A stage's run (an output under ``runs/``, as every DVC stage writes it) records its wall time in
``results/<profile>/stage_times.csv`` (one row per executed notebook, replaced when it runs again), so a
change to the pipeline shows in git what it cost.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

# nbformat validates notebooks with jsonschema, whose import builds the grammar of an optional
# IRI format checker (rfc3987_syntax: 2 s of the 4 s a trivial notebook took to run); no
# notebook field is an IRI, so every stage skips it. Marked absent, jsonschema leaves that one
# format unchecked.
sys.modules.setdefault("rfc3987_syntax", None)

import jupytext  # noqa: E402
import nbformat  # noqa: E402
import papermill  # noqa: E402
import yaml  # noqa: E402

from uarrl.experiments.params import load_params  # noqa: E402
from uarrl.io import atomic_path  # noqa: E402


def declared_parameters(notebook, source: Path) -> set[str]:
    """The names its cell tagged 'parameters' assigns, one ``name = value`` per unindented line."""
    cells = [c for c in notebook.cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    if not cells:
        sys.exit(f"{source} has no cell tagged 'parameters'")
    declared = set()
    for line in cells[0].source.splitlines():
        name = line.split("=")[0].strip()
        if "=" in line and name.isidentifier() and not line[:1].isspace():
            declared.add(name)
    return declared


def check_names(notebook, params: dict, source: Path) -> None:
    """Refuse parameters the notebook does not declare: a typo would otherwise be ignored."""
    declared = declared_parameters(notebook, source)
    if "profile" not in declared:
        params.pop("profile", None)  # only notebooks with per-profile folders take it
    unknown = sorted(set(params) - declared)
    if unknown:
        sys.exit(f"unknown parameters for {source}: {', '.join(unknown)} (declared: {', '.join(sorted(declared))})")


def record_time(output: Path, profile: str, seconds: float) -> None:
    """Replace the output's row in ``results/<profile>/stage_times.csv`` (for a stage's output: relative, under runs/)."""
    if output.is_absolute() or output.parts[0] != "runs":
        return
    import pandas as pd

    from uarrl.experiments.results import write_rows

    row = pd.DataFrame([{"notebook": output.stem, "seconds": round(seconds, 1), "cores": os.cpu_count(),
                         "finished": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}])
    write_rows(Path("results") / profile / "stage_times.csv", row, key=["notebook"])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebook", type=Path)
    parser.add_argument("params", type=Path)
    parser.add_argument("output", type=Path)
    parser.add_argument("-p", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    parser.add_argument("--profile-file", type=Path, default=Path("params/profile.yaml"))
    args = parser.parse_args(argv)

    try:
        params = load_params(args.params, args.p, args.profile_file)
    except (OSError, ValueError) as err:  # one line naming the file and the problem, no traceback
        sys.exit(str(err))
    profile = params["profile"]
    notebook = jupytext.read(args.notebook)
    check_names(notebook, params, args.notebook)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    os.environ["UARRL_TEXT_PROGRESS"] = "1"  # the kernel inherits it: text bars show in the log
    # the source papermill reads, beside the output; one an interrupted run of this output left goes first
    for stale in args.output.parent.glob(f".{glob.escape(args.output.name)}.src-*.ipynb"):
        stale.unlink(missing_ok=True)
    fd, source = tempfile.mkstemp(suffix=".ipynb", dir=args.output.parent, prefix=f".{args.output.name}.src-")
    os.close(fd)
    try:
        nbformat.write(notebook, source)
        # shutdown_kernel="immediate": every cell writes its files itself (atomically), so the kernel
        # has nothing left to do at exit; a graceful shutdown waited 2.5 s for it to quit, then
        # sent SIGTERM, 3.1 s idle after every run notebook (0.3 s this way)
        # the user's umask, stale temporaries removed; ".ipynb" last, as papermill wants it
        start = time.perf_counter()
        with atomic_path(args.output, suffix=".tmp.ipynb") as tmp_out:
            papermill.execute_notebook(
                source, tmp_out, parameters=params, cwd=str(args.notebook.resolve().parent),
                kernel_name="python3", progress_bar=False, log_output=True, shutdown_kernel="immediate",
            )
    finally:
        Path(source).unlink(missing_ok=True)
    record_time(args.output, profile, time.perf_counter() - start)


if __name__ == "__main__":
    main()
