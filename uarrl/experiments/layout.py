"""Where a budget profile keeps its files: the project's directory layout in one place.

Every pipeline stage reads and writes under its profile's folders, so the ``quick``,
``paper`` and ``smoke`` profiles never overwrite each other's datasets, policies or results::

    data/<profile>/<task>_<ph|mh>.hdf5            demonstrations (notebook 01)
    data/<profile>/kitchen_<complete|partial|mixed>.hdf5   Franka Kitchen datasets (01_kitchen)
    runs/<profile>/base_policies/<name>.pt        base policies (notebook 03)
    runs/<profile>/rl/<run_id>.pt                 residual-RL checkpoints (notebook 05)
    runs/<profile>/studies/<study>/<run_id>.pt    a learner study's checkpoints (studies/run_study.py)
    runs/<profile>/notebooks/*.ipynb              executed notebooks
    results/<profile>/calibration/<name>.json     U per metric of a base policy (notebook 04)
    results/<profile>/studies/<study>/records/<cell>/  a learner study's run records, committed
    results/<profile>/...                         small tables, committed
    figures/<profile>/...                         figures, committed
    figures/<profile>/studies/<study>/<cell>.png  a study's (or an interactive notebook 05 run's) cell figures
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

PROFILES = ("quick", "paper", "smoke")


@dataclass(frozen=True)
class Layout:
    profile: str
    root: Path = Path(".")
    study: str | None = None  # a learner study keeps its runs apart from the pipeline's
    # where run checkpoints live instead of <root>/runs (a folder every node of a cluster sees:
    # docs/cluster.md); the checkpoints go under <checkpoint_root>/<profile>/ as they would under runs/
    checkpoint_root: Path | None = None

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f"unknown profile {self.profile!r}; choose one of {PROFILES}")
        object.__setattr__(self, "root", Path(self.root))
        if self.checkpoint_root is not None:
            object.__setattr__(self, "checkpoint_root", Path(self.checkpoint_root))
        if self.study is not None and not self.study.replace("-", "").replace("_", "").isalnum():
            raise ValueError(f"a study name is letters, digits, '-' and '_', got {self.study!r}")

    @property
    def data(self) -> Path:
        return self.root / "data" / self.profile

    @property
    def base_policies(self) -> Path:
        return self.root / "runs" / self.profile / "base_policies"

    @property
    def checkpoints(self) -> Path:
        runs = (self.root / "runs" if self.checkpoint_root is None else self.checkpoint_root) / self.profile
        return runs / "studies" / self.study if self.study is not None else runs / "rl"

    @property
    def results(self) -> Path:
        return self.root / "results" / self.profile

    @property
    def runs(self) -> Path:
        """One folder per run cell (base, method, condition) holding a CSV per seed."""
        if self.study is not None:
            return self.results / "studies" / self.study / "records"  # committed: not named runs/, which git ignores
        return self.results / "runs"

    @property
    def run_figures(self) -> Path:
        """One learning-curve figure per run cell (notebook 05)."""
        if self.study is not None:
            return self.figures / "studies" / self.study
        return self.figures / "runs"

    @property
    def calibrations(self) -> Path:
        """One JSON of U per metric for each calibrated base policy."""
        return self.results / "calibration"

    def calibration(self, base: str) -> Path:
        return self.calibrations / f"{base}.json"

    @property
    def figures(self) -> Path:
        return self.root / "figures" / self.profile
