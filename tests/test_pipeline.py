"""The whole pipeline, demonstrations -> figures (Franka Kitchen's too), under `dvc repro` with the smoke profile.

A copy of the project (as a fresh clone has it: no data, runs, results or figures) runs every
stage that the figures need; then the figure notebook must refuse broken run records.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ("data/", "runs/", "results/", "figures/", "dvc.lock")


def sh(*args, cwd, check=True):
    path = f"{Path(sys.executable).parent}:{os.environ['PATH']}"  # stages call `python`: this one
    result = subprocess.run(args, cwd=cwd, capture_output=True, text=True,
                            env={**os.environ, "PATH": path, "DVC_NO_ANALYTICS": "1"})
    if check:
        assert result.returncode == 0, f"{' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    return result


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    dest = tmp_path_factory.mktemp("project")
    files = sh("git", "ls-files", "-co", "--exclude-standard", cwd=ROOT).stdout.split()
    for name in files:
        if not name.startswith(GENERATED) and (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    profile = dest / "params" / "profile.yaml"
    profile.write_text(profile.read_text().replace("profile: quick", "profile: smoke"))
    sh("git", "init", "-q", cwd=dest)
    sh("dvc", "repro", "figures", "critic_ablation", "threshold_ablations", "kitchen_figures", cwd=dest)
    return dest


def test_smoke_pipeline_trains_and_calibrates_every_base_policy(project):
    results = project / "results" / "smoke"
    table = pd.read_csv(results / "base_policies.csv")
    assert sorted(table["policy"]) == sorted(["gmm", "gmm", "gmm", "mlp"] + ["diffusion"] * 5)
    assert (table["episodes"] == 2).all()
    kitchen = table[table["task"].str.startswith("kitchen")]
    assert sorted(kitchen["dataset"]) == ["complete", "mixed", "partial"]
    assert (kitchen["score_low"] <= kitchen["score"]).all() and (kitchen["score"] <= kitchen["score_high"]).all()
    assert kitchen["score"].between(0, 1).all() and table.loc[~table.index.isin(kitchen.index), "score"].isna().all()
    calibration = json.loads((results / "calibration.json").read_text())["U"]
    assert sorted(calibration) == ["can-diffusion", "can-gmm", "kitchen-complete-diffusion", "kitchen-mixed-diffusion",
                                   "kitchen-partial-diffusion", "lift-gmm", "square-diffusion", "square-gmm"]
    for name in ("can-diffusion", "kitchen-mixed-diffusion"):
        assert sorted(calibration[name]) == ["distance", "distance-authors", "ensemble", "ensemble-std"]
    assert all(u > 0 for metrics in calibration.values() for u in metrics.values())
    assert (project / "data" / "smoke" / "square_mh.hdf5").is_file()
    for kind in ("complete", "partial", "mixed"):
        assert (project / "data" / "smoke" / f"kitchen_{kind}.hdf5").is_file()


def test_smoke_pipeline_draws_every_figure(project):
    figures = project / "figures" / "smoke"
    for name in ("gmm_success", "diffusion_success", "critic_ablation", "threshold_strategies", "decay_rates"):
        assert (figures / f"{name}.png").stat().st_size > 0 and (figures / f"{name}.pdf").stat().st_size > 0
    summary = pd.read_csv(project / "results" / "smoke" / "summary.csv")
    gmm = [f"{t}-gmm_{m}" for t in ("lift", "can", "square")
           for m in ("ours-distance", "rpl", "policy-decorator", "ibrl", "ibrl-rpl")]
    diffusion = [f"{t}-diffusion_{m}" for t in ("can", "square")
                 for m in ("ours-distance", "ours-ensemble", "rpl", "policy-decorator", "ibrl", "dppo")]
    assert sorted(summary["cell"]) == sorted(gmm + diffusion)  # every method of both figures
    assert (summary["seeds"] == 2).all() and (summary["budget_steps"] == 40).all()
    records = pd.read_csv(project / "results" / "smoke" / "runs" / "lift-gmm_rpl" / "lift-gmm_rpl_s1.csv")
    assert records["step"].tolist() == [0, 20, 40] and set(records["metric"]) == {"none"}
    assert (records["base_action_fraction"] == 0).all()  # RPL: never the base action alone
    dppo = pd.read_csv(project / "results" / "smoke" / "runs" / "can-diffusion_dppo" / "can-diffusion_dppo_s0.csv")
    assert set(dppo["method"]) == {"dppo"} and dppo["tau"].isna().all()
    decorator = pd.read_csv(project / "results" / "smoke" / "runs" / "lift-gmm_policy-decorator"
                            / "lift-gmm_policy-decorator_s0.csv")
    assert decorator["learner_success_rate"].between(0, 1).all()  # its own evaluation protocol too
    status = sh("dvc", "status", "figures", cwd=project).stdout
    assert "up to date" in status


def test_smoke_pipeline_runs_and_draws_franka_kitchen(project):
    figures = project / "figures" / "smoke"
    for name in ("kitchen_complete", "kitchen_ablation"):
        assert (figures / f"{name}.png").stat().st_size > 0 and (figures / f"{name}.pdf").stat().st_size > 0
    summary = pd.read_csv(project / "results" / "smoke" / "kitchen_summary.csv")
    assert sorted(summary["cell"]) == sorted(
        [f"kitchen-complete-diffusion_{m}" for m in ("ours-distance", "ours-ensemble", "rpl")]
        + [f"kitchen-{d}-diffusion_ours-{m}" for d in ("partial", "mixed") for m in ("distance", "ensemble")])
    assert (summary["seeds"] == 2).all() and (summary["budget_steps"] == 40).all()
    assert summary["final_score"].between(0, 1).all()
    cell = project / "results" / "smoke" / "runs" / "kitchen-mixed-diffusion_ours-ensemble"
    records = pd.read_csv(cell / "kitchen-mixed-diffusion_ours-ensemble_s0.csv")
    assert set(records["task"]) == {"kitchen-mixed"} and set(records["metric"]) == {"ensemble"}
    assert (records["score"] == records["return_mean"] / 4).all()
    sac = json.loads((cell / "kitchen-mixed-diffusion_ours-ensemble_s0.json").read_text())["sac"]
    assert (sac["actor_lr"], sac["critic_lr"]) == (1e-5, 1e-3)  # the paper's Kitchen learning rates
    assert "up to date" in sh("dvc", "status", "kitchen_figures", cwd=project).stdout


@pytest.mark.parametrize("damage, message", [
    ("empty", "are empty"),
    ("columns", "lack the columns ['tau']"),
])
def test_figure_notebook_refuses_broken_records(project, tmp_path, damage, message):
    runs = tmp_path / "results" / "smoke" / "runs"
    shutil.copytree(project / "results" / "smoke" / "runs", runs)
    path = runs / "can-gmm_rpl" / "can-gmm_rpl_s0.csv"
    if damage == "empty":
        path.write_text("")
    else:
        pd.read_csv(path).drop(columns=["tau"]).to_csv(path, index=False)
    result = sh(sys.executable, "scripts/run_notebook.py", "notebooks/09_figures.py", "params/09_figures.yaml",
                str(tmp_path / "09.ipynb"), "-p", "profile", "smoke", "-p", "root", str(tmp_path),
                cwd=project, check=False)
    assert result.returncode != 0
    assert message in result.stderr and "can-gmm_rpl_s0.csv" in result.stderr
