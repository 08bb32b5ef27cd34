"""The main job and the paper grid's robosuite chain, demonstrations -> figures and claims, under `dvc repro` with
the smoke profile.

A copy of the project (as a fresh clone has it: no data, runs or smoke-profile results) runs every
stage that the figures and the claims table need (test_notebooks.py has the figure notebook refuse broken run
records). Franka Kitchen's chain is independent of it and has its own project (test_pipeline_kitchen.py), so the
two run on the two test workers at once; the run cells of both pipelines, most of its minutes, and then the figure
stages run two at a time (`run_stages`).
"""

import json

import pandas as pd
import pytest
import yaml

from helpers import PIPELINES, pipeline_cells, run_stages, sh, smoke_project

FIGURES = ("paper/dvc.yaml:figures", "paper/dvc.yaml:critic_ablation", "paper/dvc.yaml:threshold_ablations", "claims")


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    project = smoke_project(tmp_path_factory.mktemp("project"), "calibration_lift", "paper/dvc.yaml:calibration_robosuite")
    run_stages(project, ["point_gap_claims"] + [f"{prefix}runs@{key}" for prefix in PIPELINES
                                                for key, cell in pipeline_cells(prefix).items()
                                                if not cell["base"].startswith("kitchen")])
    ran = run_stages(project, list(FIGURES))
    assert sorted(ran) == sorted(FIGURES)  # every cell (and the 2-D task the claims read) found up to date
    return project


def test_smoke_pipeline_trains_and_calibrates_every_base_policy(project):
    results = project / "results" / "smoke"
    table = pd.concat([pd.read_csv(results / f"base_policies_{family}.csv") for family in ("lift", "robosuite")])
    assert sorted(table["policy"]) == sorted(["gmm", "gmm", "gmm", "mlp", "diffusion", "diffusion"])
    assert (table["episodes"] == 2).all() and "score" not in table  # the normalized reward is Kitchen's
    calibrated = {p.stem: json.loads(p.read_text())["U"] for p in (results / "calibration").iterdir()}
    assert sorted(calibrated) == ["can-diffusion", "can-gmm", "lift-gmm", "lift-mlp", "square-diffusion", "square-gmm"]
    assert list(pd.read_csv(results / "calibration_lift.csv")["policy"].unique()) == ["lift-gmm"]  # the main job's
    assert sorted(calibrated["lift-mlp"]) == ["distance", "distance-authors"]
    assert sorted(calibrated["can-diffusion"]) == ["distance", "distance-authors", "ensemble", "ensemble-std"]
    assert all(u > 0 for metrics in calibrated.values() for u in metrics.values())
    assert (project / "data" / "smoke" / "square_mh.hdf5").is_file()
    assert not (project / "data" / "smoke" / "kitchen_complete.hdf5").exists()  # Kitchen's chain never ran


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
    assert (summary["seeds"] == 1).all() and (summary["budget_steps"] == 40).all()
    records = pd.read_csv(project / "results" / "smoke" / "runs" / "lift-gmm_rpl" / "lift-gmm_rpl_s0.csv")
    assert records["step"].tolist() == [0, 20, 40] and set(records["metric"]) == {"none"}
    assert (records["base_action_fraction"] == 0).all()  # RPL: never the base action alone
    dppo = pd.read_csv(project / "results" / "smoke" / "runs" / "can-diffusion_dppo" / "can-diffusion_dppo_s0.csv")
    assert set(dppo["method"]) == {"dppo"} and dppo["tau"].isna().all()
    decorator = pd.read_csv(project / "results" / "smoke" / "runs" / "lift-gmm_policy-decorator"
                            / "lift-gmm_policy-decorator_s0.csv")
    assert decorator["learner_success_rate"].between(0, 1).all()  # its own evaluation protocol too
    status = sh("dvc", "status", *FIGURES, cwd=project).stdout
    assert "up to date" in status  # the cells run in the project's copy are committed as if run here


def test_smoke_main_job_writes_the_claims_table_and_its_stage_times(project):
    results = project / "results" / "smoke"
    assert (project / "figures" / "smoke" / "lift_main.png").stat().st_size > 0
    table = pd.read_csv(results / "claims.csv")
    claims = yaml.safe_load((project / "params" / "11_claims.yaml").read_text())["claims"]
    assert list(table["claim"].unique()) == list(claims)  # every claim, in the params' order
    assert set(table["outcome"]) <= {"holds", "opposite", "not shown"}
    assert set(table["verdict"]) <= {"reproduced", "partly", "not"}
    smoke = table[table["claim"].isin(["early-phase", "baselines", "threshold-strategies", "decay-rates"])]
    assert (smoke["runs"] == "1 / 1").all() and smoke["low"].isna().all()  # one seed a cell: no interval
    page = (results / "claims.md").read_text()
    assert all(claim["claim"] in page for claim in claims.values()) and "profile `smoke`" in page
    times = pd.read_csv(results / "stage_times.csv")  # every notebook stage that ran here records its wall time
    assert {"11_claims", "10_point_gap_claims", "03_base_policies_lift-gmm", "05_lift-gmm_rpl"} <= set(times["notebook"])
    assert (times["seconds"] > 0).all() and times["notebook"].is_unique
