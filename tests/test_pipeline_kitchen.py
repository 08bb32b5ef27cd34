"""Franka Kitchen's pipeline, datasets -> base policies -> calibration -> runs -> figures, under
`dvc repro paper/dvc.yaml:kitchen_figures` with the smoke profile, in a project of its own (see test_pipeline.py)."""

import json

import pandas as pd
import pytest

from helpers import sh, smoke_project


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    return smoke_project(tmp_path_factory.mktemp("kitchen"), "paper/dvc.yaml:kitchen_figures")


def test_smoke_pipeline_trains_and_calibrates_the_kitchen_base_policies(project):
    results = project / "results" / "smoke"
    table = pd.read_csv(results / "base_policies_kitchen.csv")
    assert sorted(table["dataset"]) == ["complete", "mixed", "partial"] and (table["episodes"] == 2).all()
    assert (table["score_low"] <= table["score"]).all() and (table["score"] <= table["score_high"]).all()
    assert table["score"].between(0, 1).all()
    for kind in ("complete", "partial", "mixed"):
        assert (project / "data" / "smoke" / f"kitchen_{kind}.hdf5").is_file()
        U = json.loads((results / "calibration" / f"kitchen-{kind}-diffusion.json").read_text())["U"]
        assert sorted(U) == ["distance", "distance-authors", "ensemble", "ensemble-std"]
        assert all(u > 0 for u in U.values())
    assert not (project / "runs" / "smoke" / "base_policies" / "lift-gmm.pt").exists()  # robosuite's never ran


def test_smoke_pipeline_runs_and_draws_franka_kitchen(project):
    figures = project / "figures" / "smoke"
    for name in ("kitchen_complete", "kitchen_ablation"):
        assert (figures / f"{name}.png").stat().st_size > 0 and (figures / f"{name}.pdf").stat().st_size > 0
    summary = pd.read_csv(project / "results" / "smoke" / "kitchen_summary.csv")
    assert sorted(summary["cell"]) == sorted(
        [f"kitchen-complete-diffusion_{m}" for m in ("ours-distance", "ours-ensemble", "rpl", "policy-decorator", "ibrl", "dppo")]
        + [f"kitchen-{d}-diffusion_ours-{m}" for d in ("partial", "mixed") for m in ("distance", "ensemble")])
    assert (summary["seeds"] == 1).all() and (summary["budget_steps"] == 40).all()
    assert summary["final_score"].between(0, 1).all()
    cell = project / "results" / "smoke" / "runs" / "kitchen-mixed-diffusion_ours-ensemble"
    records = pd.read_csv(cell / "kitchen-mixed-diffusion_ours-ensemble_s0.csv")
    assert set(records["task"]) == {"kitchen-mixed"} and set(records["metric"]) == {"ensemble"}
    assert (records["score"] == records["return_mean"] / 4).all()
    decorator = pd.read_csv(project / "results" / "smoke" / "runs" / "kitchen-complete-diffusion_policy-decorator"
                            / "kitchen-complete-diffusion_policy-decorator_s0.csv")
    assert (decorator["learner_score"] == decorator["learner_return_mean"] / 4).all()  # residual always on
    sac = json.loads((cell / "kitchen-mixed-diffusion_ours-ensemble_s0.json").read_text())["sac"]
    assert (sac["actor_lr"], sac["critic_lr"]) == (1e-5, 1e-3)  # the paper's Kitchen learning rates
    assert "up to date" in sh("dvc", "status", "paper/dvc.yaml:kitchen_figures", cwd=project).stdout
