import dataclasses
import json
import sys

import numpy as np
import pandas as pd
import pytest
import yaml

from helpers import ROOT, sh, smoke_layout, synthetic
from uarrl.agent import SACConfig
from uarrl.datasets import write_robomimic
from uarrl.datasets.generate_kitchen import generate_kitchen
from uarrl.experiments.base_policies import BasePolicySpec, train_base_policy
from uarrl.experiments.layout import Layout
from uarrl.experiments.params import load_params
from uarrl.experiments.results import run_records
from uarrl.experiments.runs import COLUMNS, RunSpec, calibrated_threshold, cell_specs, run_experiment, run_experiments
from uarrl.experiments.studies import (critic_vs_return, load_grid, records_so_far_every, study_specs,
                                      summarize_study, write_records_so_far)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    return smoke_layout(tmp_path_factory.mktemp("runs"))


SAC = {"learning_starts": 20, "batch_size": 16, "hidden_sizes": [8]}
HORIZON = 10  # the runner's plumbing, not learning: Lift's own 300-step evaluations would be most of the time


def run(layout, **kwargs):
    spec = RunSpec(**{"base": "lift-mlp", "total_steps": 60, "eval_every": 60, "eval_episodes": 1, "sac": SAC,
                      "horizon": HORIZON, **kwargs})
    return spec, run_experiment(spec, layout, device="cpu", progress=False)


def test_a_run_writes_tidy_records_and_its_spec(setup):
    spec, frame = run(setup)
    assert spec.run_id == "lift-mlp_ours-distance_s0" and spec.cell == "lift-mlp_ours-distance"
    on_disk = pd.read_csv(setup.runs / spec.cell / f"{spec.run_id}.csv")
    assert list(on_disk.columns[: len(COLUMNS)]) == COLUMNS
    assert on_disk["step"].tolist() == [0, 60]
    assert set(on_disk["task"]) == {"lift"} and set(on_disk["method"]) == {"ours"}
    assert on_disk["tau"].iloc[0] == 2.5  # the calibrated U starts the decay
    settings = json.loads((setup.runs / spec.cell / f"{spec.run_id}.json").read_text())
    assert settings["base"] == "lift-mlp"
    # the learner's settings as resolved: the spec's overrides and every default it left alone
    assert settings["learner"]["batch_size"] == 16 and settings["learner"]["hidden_sizes"] == [8]
    assert settings["learner"]["gamma"] == SACConfig().gamma and "device" not in settings["learner"]


def test_conditions_change_the_schedule_and_the_cell(setup):
    _, frame = run(setup, condition="tau-minimum", minimum=0.5, decay_rate=1)
    assert frame["tau"].tolist() == [2.5, 1.25]  # decayed to 0.5 U
    _, frame = run(setup, condition="tau-constant", schedule="constant", decay_rate=1)
    assert frame["tau"].tolist() == [2.5, 2.5]
    assert {p.name for p in setup.runs.iterdir()} >= {"lift-mlp_ours-distance_tau-constant",
                                                      "lift-mlp_ours-distance_tau-minimum"}


def test_cell_specs_from_params():
    settings = {"seeds": [0, 1], "total_steps": {"lift-gmm": 100}, "eval_every": 50, "eval_episodes": 2,
                "decay_rate": {"lift-gmm": 40}, "checkpoint_every": 10, "sac": {"batch_size": 8},
                "conditions": {"default": {}, "decay-fast": {"decay_scale": 0.25},
                               "residual-critic": {"sac": {"critic_input": "residual"}},
                               "long": {"seeds": [3], "total_steps": 500}}}
    specs = cell_specs("lift-gmm", "ours-distance", "default", settings)
    assert [s.run_id for s in specs] == ["lift-gmm_ours-distance_s0", "lift-gmm_ours-distance_s1"]
    assert specs[0].decay_rate == 40 and specs[0].metric == "distance"
    assert cell_specs("lift-gmm", "ours-distance", "decay-fast", settings)[0].decay_rate == 10
    critic = cell_specs("lift-gmm", "rpl", "residual-critic", settings)[0]
    assert critic.sac == {"batch_size": 8, "critic_input": "residual"} and critic.metric == "none"
    assert critic.cell == "lift-gmm_rpl_residual-critic"
    long = cell_specs("lift-gmm", "rpl", "long", settings)
    assert [(s.seed, s.total_steps) for s in long] == [(3, 500)]
    assert [s.seed for s in cell_specs("lift-gmm", "rpl", "default", settings, only_seeds=[1])] == [1]
    with pytest.raises(ValueError, match=r"only_seeds \[0\] must be some of the cell's seeds \[3\]"):
        cell_specs("lift-gmm", "rpl", "long", settings, only_seeds=[0])
    with pytest.raises(ValueError, match="unknown condition 'slow'"):
        cell_specs("lift-gmm", "rpl", "slow", settings)
    with pytest.raises(ValueError, match="total_steps has no value for base 'can-gmm'"):
        cell_specs("can-gmm", "rpl", "default", settings)
    one = cell_specs("can-gmm", "ours-distance", "default", {**settings, "total_steps": 70, "decay_rate": 30})
    assert (one[0].total_steps, one[0].decay_rate) == (70, 30)  # a number: the same for every base
    with pytest.raises(ValueError, match=r"missing \['sac'\]"):
        cell_specs("lift-gmm", "rpl", "default", {k: v for k, v in settings.items() if k != "sac"})


def test_sac_by_base_overrides_the_shared_sac_settings():
    kitchen = {"hidden_sizes": [256, 256, 256], "actor_lr": 1e-5, "critic_lr": 1e-3}
    settings = {"seeds": [0], "total_steps": {"lift-gmm": 100, "kitchen-complete-diffusion": 900},
                "eval_every": 50, "eval_episodes": 2, "decay_rate": {"lift-gmm": 40, "kitchen-complete-diffusion": 200},
                "checkpoint_every": 10, "sac": {"batch_size": 8, "actor_lr": 1e-4},
                "sac_by_base": {"kitchen-complete-diffusion": kitchen},
                "conditions": {"default": {}, "slow-actor": {"sac": {"actor_lr": 3e-6}}}}
    spec = cell_specs("kitchen-complete-diffusion", "ours-ensemble", "default", settings)[0]
    assert spec.sac == {"batch_size": 8, **kitchen}  # the base's settings win over the shared ones
    assert cell_specs("lift-gmm", "ours-distance", "default", settings)[0].sac == {"batch_size": 8, "actor_lr": 1e-4}
    # a condition's sac settings win over the base's
    assert cell_specs("kitchen-complete-diffusion", "rpl", "slow-actor", settings)[0].sac["actor_lr"] == 3e-6
    assert cell_specs("lift-gmm", "rpl", "default", {**settings, "sac_by_base": None})[0].sac["actor_lr"] == 1e-4
    settings["sac_by_base"] = {"kitchen-complete-diffusion": {"hidden": [256]}}
    with pytest.raises(ValueError, match=r"unknown sac settings \['hidden'\]"):
        cell_specs("kitchen-complete-diffusion", "rpl", "default", settings)


def test_a_kitchen_run_records_the_normalized_reward(tmp_path):
    layout = Layout("smoke", tmp_path)
    for folder in (layout.data, layout.base_policies, layout.calibrations):
        folder.mkdir(parents=True)
    generate_kitchen("complete", 1, layout.data / "kitchen_complete.hdf5", workers=1, progress=False)
    spec = BasePolicySpec(task="kitchen-complete", kind="diffusion", dataset="complete", steps=3,
                          policy_kwargs={"hidden_sizes": [8], "denoising_steps": 4})
    policy, _ = train_base_policy(spec, layout.data, device="cpu", progress=False)
    policy.save(layout.base_policies / "kitchen-complete-diffusion.pt", **policy.metadata)
    run_spec = RunSpec(base="kitchen-complete-diffusion", method="rpl", total_steps=20, eval_every=20,
                       eval_episodes=1, horizon=10, sac=SAC)
    frame = run_experiment(run_spec, layout, device="cpu", progress=False)
    on_disk = pd.read_csv(layout.runs / run_spec.cell / f"{run_spec.run_id}.csv")
    assert on_disk["step"].tolist() == [0, 20] and set(on_disk["task"]) == {"kitchen-complete"}
    np.testing.assert_allclose(on_disk["score"], on_disk["return_mean"] / 4)
    assert on_disk["score"].between(0, 1).all() and "score" in frame


def test_baseline_cells_from_params():
    settings = {"seeds": [0], "total_steps": {"lift-gmm": 100}, "eval_every": 50, "eval_episodes": 2,
                "decay_rate": {"lift-gmm": 40}, "checkpoint_every": 10, "sac": {"batch_size": 8},
                "policy_decorator": {"residual_scale": {"lift-gmm": 0.2}, "H": {"lift-gmm": 600}},
                "ibrl": {"hidden_sizes": [64]},
                "conditions": {"default": {}, "alpha-0.05": {"sac": {"residual_scale": 0.05}},
                               "greedy": {"ibrl": {"beta": 1e9}}}}
    pd_spec = cell_specs("lift-gmm", "policy-decorator", "default", settings)[0]
    # the bound by its one name, residual_scale, over the shared sac settings; H a field of the spec
    assert (pd_spec.sac, pd_spec.H, pd_spec.cell) == ({"batch_size": 8, "residual_scale": 0.2}, 600,
                                                      "lift-gmm_policy-decorator")
    assert cell_specs("lift-gmm", "policy-decorator", "alpha-0.05", settings)[0].sac["residual_scale"] == 0.05
    greedy = cell_specs("lift-gmm", "ibrl-rpl", "greedy", settings)[0]
    assert greedy.ibrl == {"hidden_sizes": [64], "beta": 1e9} and greedy.run_id == "lift-gmm_ibrl-rpl_greedy_s0"
    table = {**settings, "total_steps": {"can-diffusion": 100}, "horizon": 30,
             "decay_rate": {"can-diffusion": {"distance": 400, "ensemble": 500}}}
    ensemble = cell_specs("can-diffusion", "ours-ensemble", "default", table)[0]
    assert (ensemble.decay_rate, ensemble.horizon) == (500, 30)  # Table 3: a decay rate per metric
    assert cell_specs("can-diffusion", "ours-distance", "default", table)[0].decay_rate == 400
    table["decay_rate"] = {"can-diffusion": {"distance": 400}}
    with pytest.raises(ValueError, match="no value for metric 'ensemble'"):
        cell_specs("can-diffusion", "ours-ensemble", "default", table)
    with pytest.raises(ValueError, match=r"missing \['policy_decorator'\]"):
        cell_specs("lift-gmm", "policy-decorator", "default",
                   {k: v for k, v in settings.items() if k != "policy_decorator"})
    with pytest.raises(ValueError, match="policy_decorator.residual_scale has no value for base 'can-gmm'"):
        cell_specs("can-gmm", "policy-decorator", "default", {**settings, "total_steps": {"can-gmm": 1},
                                                              "decay_rate": {"can-gmm": 1}})


@pytest.mark.parametrize("method", ["policy-decorator", "ibrl", "ibrl-rpl"])
def test_baselines_run_through_the_runner(setup, method):
    spec, frame = run(setup, method=method, H=30, sac={**SAC, "residual_scale": 0.1}, ibrl={**SAC, "hidden_sizes": [8]})
    assert spec.run_id == f"lift-mlp_{method}_s0" and set(frame["metric"]) == {"none"}
    on_disk = pd.read_csv(setup.runs / spec.cell / f"{spec.run_id}.csv")
    assert list(on_disk.columns[: len(COLUMNS)]) == COLUMNS and on_disk["step"].tolist() == [0, 60]
    assert np.isfinite(on_disk["critic_loss"].iloc[-1])
    if method == "policy-decorator":  # no threshold; both evaluations recorded
        assert on_disk["tau"].isna().all() and on_disk["residual_probability"].tolist() == [0.0, 1.0]
        assert on_disk["learner_success_rate"].between(0, 1).all()


def test_dppo_runs_through_the_runner_on_a_diffusion_base_only(setup):
    dppo = {"ft_denoising_steps": 2, "n_steps": 20, "minibatch_size": 16, "update_epochs": 1,
            "critic_warmup_updates": 0, "critic_hidden_sizes": [8]}
    spec = RunSpec(base="lift-diffusion", method="dppo", total_steps=60, eval_every=60, eval_episodes=1, dppo=dppo,
                   horizon=15)
    frame = run_experiment(spec, setup, device="cpu", progress=False)
    assert frame["episodes"].iloc[-1] == 4 and np.isfinite(frame["critic_loss"].iloc[-1])  # 15-step episodes
    on_disk = pd.read_csv(setup.runs / "lift-diffusion_dppo" / "lift-diffusion_dppo_s0.csv")
    assert list(on_disk.columns[: len(COLUMNS)]) == COLUMNS and on_disk["step"].tolist() == [0, 60]
    assert set(frame["method"]) == {"dppo"} and (frame["base_action_fraction"] == 0).all()
    with pytest.raises(ValueError, match="DPPO fine-tunes a diffusion base policy, got MLPPolicy"):
        run_experiment(RunSpec(base="lift-mlp", method="dppo", total_steps=10, eval_every=10, eval_episodes=1),
                       setup, device="cpu", progress=False)


def test_parallel_workers_run_every_seed(setup):
    specs = [RunSpec(base="lift-mlp", method="rpl", seed=s, total_steps=30, eval_every=30, eval_episodes=1,
                     sac=SAC, condition="parallel", horizon=HORIZON) for s in (0, 1)]
    frame = run_experiments(specs, setup, workers=2, device="cpu", progress=False)
    assert sorted(frame["run_id"].unique()) == ["lift-mlp_rpl_parallel_s0", "lift-mlp_rpl_parallel_s1"]
    assert len(list((setup.runs / "lift-mlp_rpl_parallel").glob("*.csv"))) == 2


def test_rpl_has_no_gate(setup):
    spec, frame = run(setup, method="rpl")
    assert spec.run_id == "lift-mlp_rpl_s0" and set(frame["metric"]) == {"none"}
    assert (frame["base_action_fraction"] == 0).all()


def test_bad_specs_and_missing_calibration(setup, tmp_path):
    with pytest.raises(ValueError, match="unknown method 'bc'"):
        RunSpec(base="lift-mlp", method="bc")
    with pytest.raises(ValueError, match="metric must be 'distance' or 'ensemble'"):
        RunSpec(base="lift-mlp", metric="entropy")
    with pytest.raises(ValueError, match=r"unknown sac settings \['lr'\]"):
        RunSpec(base="lift-mlp", sac={"lr": 1e-3})
    with pytest.raises(ValueError, match=r"unknown settings \['steps'\]"):
        RunSpec.from_params({"base": "lift-mlp", "steps": 10})
    with pytest.raises(ValueError, match="no U for metric 'ensemble'"):
        calibrated_threshold(setup.calibration("lift-mlp"), "ensemble")
    with pytest.raises(ValueError, match="minimum is a fraction of U"):
        RunSpec(base="lift-mlp", minimum=2.0)
    with pytest.raises(FileNotFoundError, match="dvc repro calibration"):
        calibrated_threshold(tmp_path / "nope.json", "distance")


def test_a_stale_checkpoint_is_not_resumed(setup, capsys):
    layout = Layout("smoke", setup.root)
    spec = RunSpec(base="lift-mlp", method="rpl", condition="stale", total_steps=30, eval_every=30,
                   eval_episodes=1, checkpoint_every=1, horizon=HORIZON, sac=SAC)
    path = layout.checkpoints / f"{spec.run_id}.pt"
    path.parent.mkdir(parents=True, exist_ok=True)
    fresh = run_experiment(spec, layout, device="cpu", progress=False)
    # a checkpoint written by other code: same settings, another provenance
    import torch
    state = {"kind": "ResidualRun", "fingerprint": {"run": {"provenance": {"code": "old"}}}}
    torch.save(state, path)
    again = run_experiment(spec, layout, device="cpu", progress=False)
    assert "lift-mlp_rpl_stale_s0: checkpoint" in capsys.readouterr().out
    pd.testing.assert_frame_equal(again.drop(columns="wall_s"), fresh.drop(columns="wall_s"))
    kept = list(path.parent.glob(f"{path.stem}.replaced-*.pt"))  # the stale one is renamed, not overwritten
    assert len(kept) == 1 and torch.load(kept[0], weights_only=False) == state


def test_the_records_of_a_run_under_way_are_read_from_its_checkpoint(setup):
    spec = RunSpec(base="lift-mlp", method="rpl", condition="under-way", total_steps=60, eval_every=20,
                   eval_episodes=1, checkpoint_every=1, horizon=HORIZON, sac=SAC)
    with pytest.raises(FileNotFoundError, match="lift-mlp_rpl_under-way_s0 has no records yet"):
        run_records(spec, setup)
    final = run_experiment(spec, setup, device="cpu", progress=False)
    done, state = run_records(spec, setup)
    assert state == "finished"
    pd.testing.assert_frame_equal(done, final, check_dtype=False)
    longer = dataclasses.replace(spec, total_steps=120)  # continued to a longer budget: its CSV is not the end
    assert run_records(longer, setup)[1] == "under way"
    (setup.runs / spec.cell / f"{spec.run_id}.csv").unlink()  # as if the run were still under way
    saved, state = run_records(spec, setup)
    # the last checkpoint came at the last episode's end (step 60), before the final evaluation
    assert state == "under way"
    assert saved["step"].tolist() == [0, 20, 40] and final["step"].tolist() == [0, 20, 40, 60]
    pd.testing.assert_frame_equal(saved, final.iloc[:3])
    final.to_csv(setup.runs / spec.cell / f"{spec.run_id}.csv", index=False)
    (setup.checkpoints / f"{spec.run_id}.pt").unlink()  # a stopped study's records, its checkpoint gone
    assert run_records(longer, setup)[1] == "stopped at 60 of 120 steps"


def test_the_records_so_far_of_a_run_under_way_are_written_from_its_checkpoint(setup):
    layout = Layout("smoke", setup.root, study="so-far")
    spec = RunSpec(base="lift-mlp", method="rpl", total_steps=60, eval_every=20, eval_episodes=1, checkpoint_every=1,
                   horizon=HORIZON, sac=SAC)
    assert write_records_so_far(spec, layout) is None  # nothing saved yet
    final = run_experiment(spec, layout, device="cpu", progress=False)
    csv = layout.runs / spec.cell / f"{spec.run_id}.csv"
    written = csv.read_bytes(), json.loads(csv.with_suffix(".json").read_text())
    assert write_records_so_far(spec, layout) is None and csv.read_bytes() == written[0]  # finished: they stand
    csv.unlink()  # as if the run were under way, its last checkpoint at step 60 (the last episode's end)
    assert write_records_so_far(spec, layout, margin=1) is None and not csv.exists()  # its own final write is next
    assert write_records_so_far(spec, layout) == 60
    pd.testing.assert_frame_equal(pd.read_csv(csv), final.iloc[:3], check_dtype=False)
    settings = json.loads(csv.with_suffix(".json").read_text())
    assert settings.pop("stopped_at_step") == 40 and settings == written[1]  # what the run itself writes, and where


def test_a_study_writes_its_records_so_far_while_it_goes_and_a_failed_snapshot_does_not_stop_it(setup, capsys):
    import threading
    import time

    layout = Layout("smoke", setup.root, study="snapshots")
    spec = RunSpec(base="lift-mlp", method="rpl", total_steps=60, eval_every=20, eval_episodes=1, checkpoint_every=1,
                   horizon=HORIZON, sac=SAC)
    run_experiment(spec, layout, device="cpu", progress=False)
    longer = dataclasses.replace(spec, total_steps=120)  # continued to a longer budget: under way at step 60
    broken = dataclasses.replace(spec, seed=1)
    (layout.checkpoints / f"{broken.run_id}.pt").write_bytes(b"not a checkpoint")
    json_path = (layout.runs / spec.cell / f"{spec.run_id}.json")
    with records_so_far_every([longer], layout, 0):  # 0: no snapshots
        time.sleep(0.2)
    assert "stopped_at_step" not in json.loads(json_path.read_text())
    with records_so_far_every([broken, longer], layout, 0.05):
        deadline = time.monotonic() + 60
        while "stopped_at_step" not in json.loads(json_path.read_text()) and time.monotonic() < deadline:
            time.sleep(0.05)
    assert json.loads(json_path.read_text())["stopped_at_step"] == 40
    assert pd.read_csv(layout.runs / spec.cell / f"{spec.run_id}.csv")["step"].tolist() == [0, 20, 40]
    out = capsys.readouterr().out
    assert f"{broken.run_id}: records so far not written" in out
    assert f"{longer.run_id}: records so far written (checkpoint at step 60)" in out
    assert "records-so-far" not in {thread.name for thread in threading.enumerate()}  # stopped with the block


def test_an_earlier_runs_records_are_not_taken_for_the_current_runs(setup, tmp_path):
    import os
    import shutil

    layout = Layout("smoke", tmp_path / "workspace")
    shutil.copytree(setup.root, layout.root)
    spec = RunSpec(base="lift-mlp", method="rpl", condition="rerun", total_steps=40, eval_every=20,
                   eval_episodes=1, checkpoint_every=1, horizon=HORIZON, sac=SAC)
    csv, ckpt = layout.runs / spec.cell / f"{spec.run_id}.csv", layout.checkpoints / f"{spec.run_id}.pt"
    run_experiment(spec, layout, device="cpu", progress=False)
    earlier = {path: path.read_bytes() for path in (csv, csv.with_suffix(".json"), ckpt)}
    # the base policy retrained: another file under the same name
    base_spec = BasePolicySpec(task="lift", kind="mlp", dataset="mh", steps=6, policy_kwargs={"hidden_sizes": [8]})
    policy, _ = train_base_policy(base_spec, layout.data, device="cpu", progress=False)
    policy.save(layout.base_policies / "lift-mlp.pt", **policy.metadata)
    with pytest.raises(ValueError, match=rf"earlier run's: {csv} \(another base policy file\), {ckpt} \(another base "
                                         r"policy file\)"):
        run_records(spec, layout)
    # the rerun on the new base has checkpointed but not ended: the earlier run's CSV is still there
    rerun = run_experiment(spec, layout, device="cpu", progress=False)
    latest = {path: path.read_bytes() for path in (csv, csv.with_suffix(".json"))}
    for path in (csv, csv.with_suffix(".json")):
        path.write_bytes(earlier[path])
    saved, state = run_records(spec, layout)
    assert state == "under way"
    pd.testing.assert_frame_equal(saved, rerun.iloc[:len(saved)])
    # the rerun ended, and the learning code has changed since: still this base's run, the state says so
    csv.write_bytes(latest[csv])
    settings = json.loads(latest[csv.with_suffix(".json")])
    settings["provenance"]["code"] = "old"
    csv.with_suffix(".json").write_text(json.dumps(settings))
    done, state = run_records(spec, layout)
    assert state == "finished, with other learning code than the current"
    pd.testing.assert_frame_equal(done, rerun, check_dtype=False)
    # a run written before its JSON recorded the provenance: its CSV is current if newer than its base and checkpoint
    settings = json.loads(csv.with_suffix(".json").read_text())
    del settings["provenance"]
    csv.with_suffix(".json").write_text(json.dumps(settings))
    base = layout.base_policies / "lift-mlp.pt"
    os.utime(csv, (ckpt.stat().st_mtime - 10,) * 2)
    assert run_records(spec, layout)[1] == "under way"
    os.utime(csv, (ckpt.stat().st_mtime + 10,) * 2)
    assert run_records(spec, layout)[1] == "finished"
    os.utime(base, (csv.stat().st_mtime + 10,) * 2)
    assert run_records(spec, layout)[1] == "under way"
    ckpt.unlink()
    with pytest.raises(ValueError, match=rf"earlier run's: {csv} \(older than lift-mlp.pt\)"):
        run_records(spec, layout)


def test_run_progress_reads_finished_runs_and_runs_under_way(setup, tmp_path):
    import subprocess
    import sys

    params = load_params(ROOT / "params/05_residual_rl.yaml", [["profile", "smoke"], ["run", "{seeds: [0, 1]}"]],
                         ROOT / "params/profile.yaml")
    specs = cell_specs("lift-mlp", "rpl", "default", params["run"])
    for spec in specs:  # a checkpoint at every episode's end
        run_experiment(dataclasses.replace(spec, checkpoint_every=1), setup, device="cpu", progress=False)
    csv = setup.runs / specs[1].cell / f"{specs[1].run_id}.csv"
    csv.unlink()  # seed 1 as if still running: only its checkpoint is there
    result = subprocess.run([sys.executable, str(ROOT / "scripts/run_progress.py"), "lift-mlp", "rpl", "--profile",
                             "smoke", "--root", str(setup.root), "--out", str(tmp_path), "-p", "run", "{seeds: [0, 1]}"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "lift-mlp_rpl_s0 (finished" in result.stdout and "lift-mlp_rpl_s1 (under way" in result.stdout
    under_way, _ = run_records(specs[1], setup)
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "lift-mlp_rpl_s1.csv"), under_way, check_dtype=False)
    table = pd.read_csv(tmp_path / f"{specs[0].cell}_steps_to_target.csv")
    assert table["seed"].tolist() == [0, 1]
    # the last evaluated step: the end for the finished seed, the last checkpoint's for the other
    assert table["budget_steps"].tolist() == [specs[0].total_steps,
                                              int(under_way["step"].iloc[-1])]


def test_a_study_keeps_its_runs_apart_and_reads_its_critic(setup):
    layout = Layout("smoke", setup.root, study="probe")
    spec = RunSpec(base="lift-mlp", method="rpl", condition="std0.1", total_steps=60, eval_every=30,
                   eval_episodes=1, checkpoint_every=10, sac={**SAC, "init_log_std": -2.3}, horizon=HORIZON)
    frame = run_experiment(spec, layout, device="cpu", progress=False)
    assert (setup.root / "results/smoke/studies/probe/records" / spec.cell / f"{spec.run_id}.csv").is_file()
    assert (setup.root / "runs/smoke/studies/probe" / f"{spec.run_id}.pt").is_file()
    assert not (setup.runs / spec.cell).exists()  # not in the pipeline's folders
    assert layout.run_figures == setup.root / "figures/smoke/studies/probe"  # notebook 05's figure too
    assert Layout("smoke", setup.root).run_figures == setup.root / "figures/smoke/runs"
    assert frame["abs_a_r"].iloc[-1] < 0.3  # the residual starts with a small noise (std 0.1)
    critic = critic_vs_return(layout.checkpoints / f"{spec.run_id}.pt", window=25)
    assert (critic["step_from"].tolist(), critic["step_to"].tolist()) == ([0, 25, 50], [25, 50, 60])  # 10-step episodes
    windows = critic_vs_return(layout.checkpoints / f"{spec.run_id}.pt", window=55)
    assert (windows["step_from"].tolist(), windows["step_to"].tolist()) == ([0], [60])  # a tail of 5 joins the window
    assert critic["learner_share"].eq(1.0).all()  # RPL: the residual acts at every step
    assert np.isfinite(critic["Q_timeout"]).all()  # 10-step episodes time out
    assert critic["mean_a_r"].between(0, 1).all() and np.isfinite(critic[["Q_base", "Q_mean"]]).all().all()
    assert (critic["bias_a_r"] <= critic["mean_a_r"] + 1e-6).all()  # |E a_r| <= E |a_r|, per dimension
    critic.to_csv(layout.runs / spec.cell / f"critic_{spec.run_id}.csv", index=False)
    row = summarize_study(layout.runs).iloc[0]
    assert (row["method"], row["setting"], row["seeds"], row["budget_steps"]) == ("rpl", "std0.1", 1, 60)
    assert row["last_Q_timeout"] == pytest.approx(critic["Q_timeout"].iloc[-1])
    assert row["last_mean_a_r"] == pytest.approx(critic["mean_a_r"].iloc[-1])
    assert row["last_bias_a_r"] == pytest.approx(critic["bias_a_r"].iloc[-1])


def write_study_records(folder):
    """Two seeds of one study cell "c" (rpl, setting "a") with known success, entropy and |a_r|."""
    for seed, success in ((0, [0.7, 0.2, 0.96, 1.0, 0.9]), (1, [0.6, 0.5, 0.8, 0.9, 0.7])):
        frame = pd.DataFrame({"task": "lift", "base": "gmm", "method": "rpl", "metric": "none", "seed": seed,
                              "step": [0, 10_000, 20_000, 30_000, 40_000], "success_rate": success,
                              "base_action_fraction": 0.0, "tau": np.nan, "condition": "a", "run_id": f"c_s{seed}",
                              "wall_s": 1.0, "entropy": [np.nan, 4.0 + seed, 3.0, 2.0 + seed, 1.0],
                              "abs_a_r": [np.nan, 0.5, 0.4, 0.3, 0.2]})
        frame["base_policy"] = "lift-gmm"
        (folder / "c").mkdir(parents=True, exist_ok=True)
        frame.to_csv(folder / "c" / f"c_s{seed}.csv", index=False)
        (folder / "c" / f"c_s{seed}.json").write_text(json.dumps({"method": "rpl", "condition": "a", "sac": {}}))


def test_a_study_summary_counts_steps_to_target_last_three_and_lowest(tmp_path):
    write_study_records(tmp_path)
    row = summarize_study(tmp_path).iloc[0]
    assert (row["seeds_at_target"], row["mean_steps_to_target"]) == (1, 20_000)
    assert row["last3_mean"] == pytest.approx(((0.96 + 1.0 + 0.9) / 3 + (0.8 + 0.9 + 0.7) / 3) / 2)
    assert row["last3_min_seed"] == pytest.approx(0.8)
    assert (row["lowest"], row["lowest_mean"]) == (pytest.approx(0.2), pytest.approx(0.35))
    assert (row["entropy_10k"], row["entropy_30k"], row["abs_a_r_30k"]) == (4.5, 2.5, 0.3)
    assert np.isnan(row["last_Q_success"])  # no critic file: not made up
    seed1 = tmp_path / "c" / "c_s1.csv"  # the base alone at 0.96 on step 0 has not reached the target
    pd.read_csv(seed1).assign(success_rate=[0.96, 0.5, 0.8, 0.9, 0.7]).to_csv(seed1, index=False)
    assert summarize_study(tmp_path).iloc[0]["seeds_at_target"] == 1


def test_the_study_grids_load_and_build_their_runs():
    grids = yaml.safe_load((ROOT / "studies/grids.yaml").read_text())
    params = load_params(ROOT / "params/05_residual_rl.yaml", [["profile", "paper"]],
                         ROOT / "params/profile.yaml")["run"]
    for name in grids:
        grid = load_grid(ROOT / "studies/grids.yaml", name)
        specs = study_specs(grid, params)
        assert len(specs) == len(grid["methods"]) * len(grid["settings"]) * len(grid["seeds"])
        assert {s.base for s in specs} == {grid["base"]} and {s.total_steps for s in specs} == {grid["total_steps"]}
    first = next(iter(grids))
    specs = study_specs(load_grid(ROOT / "studies/grids.yaml", first), params, seeds=[7], steps=123,
                        only=[next(iter(grids[first]["settings"]))])
    assert [(s.seed, s.total_steps) for s in specs] == [(7, 123)] * len(grids[first]["methods"])
    with pytest.raises(ValueError, match="unknown settings"):
        study_specs(grids[first], params, only=["nope"])
    with pytest.raises(ValueError, match="no study grid 'nope'"):
        load_grid(ROOT / "studies/grids.yaml", "nope")


def test_summarize_writes_a_studys_table_and_figure(tmp_path):
    write_study_records(tmp_path / "results/paper/studies/g/records")
    sh(sys.executable, str(ROOT / "studies/summarize.py"), "g", "--root", str(tmp_path), cwd=tmp_path)
    table = pd.read_csv(tmp_path / "results/paper/studies/g/summary.csv")
    assert table["cell"].tolist() == ["c"] and table["seeds_at_target"].tolist() == [1]
    assert all((tmp_path / f"figures/paper/studies/g.{ext}").stat().st_size > 0 for ext in ("png", "pdf"))
    failed = sh(sys.executable, str(ROOT / "studies/summarize.py"), "other", "--root", str(tmp_path), cwd=tmp_path,
                check=False)
    assert failed.returncode != 0 and "no study records" in failed.stderr


def test_a_fixed_residual_moves_only_its_dimensions(monkeypatch):
    import importlib.util
    spec = importlib.util.spec_from_file_location("sensitivity", ROOT / "studies" / "residual_sensitivity.py")
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "sensitivity", module)  # dataclasses look their module up there
    spec.loader.exec_module(module)
    a_b = np.full((2, 7), 0.95, np.float32)
    a, from_base = module.FixedResidual("bias", "rotation", 0.1).act(None, a_b)
    np.testing.assert_allclose(a[:, [0, 1, 2, 6]], 0.95)
    np.testing.assert_allclose(a[:, 3:6], 1.0)  # 1.05 clipped to the action box
    assert not from_base.any()
    noisy = [module.FixedResidual("noise", "all", 0.1, seed=3).act(None, np.zeros((1, 7)))[0] for _ in range(2)]
    np.testing.assert_array_equal(noisy[0], noisy[1])  # seeded: the same draws for the same seed
    assert 0 < np.abs(noisy[0]).mean() < 0.5


def test_a_method_added_to_the_registry_alone_runs_through_the_runner(setup, monkeypatch):
    from uarrl import methods
    from uarrl.agent import ResidualSAC

    class EveryOtherStep:  # a toy switch: the residual acts on odd steps
        def reset(self, seed):
            pass

        def __call__(self, obs, step):
            return step % 2 == 1

        def describe(self, step):
            return {"tau": float("nan")}

    monkeypatch.setattr(methods, "METHODS", dict(methods.METHODS))  # the test's registration ends with it
    methods.register("toy", methods.Method("a residual on every other step", SACConfig, agent=ResidualSAC,
                                           switch=lambda spec, gate: EveryOtherStep()))
    spec, frame = run(setup, method="toy")
    assert spec.run_id == "lift-mlp_toy_s0" and set(frame["method"]) == {"toy"}
    assert frame["train_base_action_fraction"].iloc[-1] == pytest.approx(0.5, abs=0.05)
    assert (setup.runs / "lift-mlp_toy" / "lift-mlp_toy_s0.csv").is_file()
    assert cell_specs("lift-mlp", "toy", "default", {"seeds": [1], "total_steps": 10, "eval_every": 5,
                                                     "eval_episodes": 1, "decay_rate": 1, "checkpoint_every": 5,
                                                     "sac": {"batch_size": 4}, "conditions": {"default": {}}}
                      )[0].sac == {"batch_size": 4}
    with pytest.raises(ValueError, match="registered already"):
        methods.register("toy", methods.METHODS["toy"])
    with pytest.raises(ValueError, match="unknown method 'nope'; choose from .*'toy'"):
        RunSpec(base="lift-mlp", method="nope")


def test_the_code_hash_covers_every_module_a_run_imports(setup):
    """Run ours and DPPO in a fresh interpreter; every uarrl module it then holds is in the hashed files."""
    from uarrl.utils import package_imports
    program = f"""
import sys
from uarrl.experiments.layout import Layout
from uarrl.experiments.runs import RunSpec, run_experiment
layout = Layout("smoke", {str(setup.root)!r})
run_experiment(RunSpec(base="lift-mlp", condition="imports", total_steps=30, eval_every=30, eval_episodes=1,
                       horizon=10, sac={{"learning_starts": 10, "batch_size": 8, "hidden_sizes": [8]}}),
               layout, device="cpu", progress=False)
run_experiment(RunSpec(base="lift-diffusion", method="dppo", condition="imports", total_steps=30, eval_every=30,
                       eval_episodes=1, horizon=10, dppo={{"ft_denoising_steps": 2, "n_steps": 10, "minibatch_size": 8,
                       "update_epochs": 1, "critic_hidden_sizes": [8]}}), layout, device="cpu", progress=False)
print("\\n".join(m.__file__ for name, m in sys.modules.items() if name.split(".")[0] == "uarrl"))
"""
    result = sh(sys.executable, "-c", program, cwd=ROOT)
    loaded = {p for p in result.stdout.split()}
    hashed = {str(p) for p in package_imports("uarrl.experiments.runs")}
    assert len(loaded) > 20 and loaded <= hashed, sorted(loaded - hashed)
    assert {"envs/manipulation.py", "policies/gmm_rnn.py", "methods.py", "utils.py"} <= {
        p.split("uarrl/", 1)[1] for p in hashed}


def test_a_critic_fit_on_fixed_data_learns_which_episode_succeeded(monkeypatch):
    import importlib.util
    spec = importlib.util.spec_from_file_location("critic_fit", ROOT / "studies" / "critic_fit.py")
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "critic_fit", module)
    spec.loader.exec_module(module)
    # two 5-step episodes, told apart by the sign of obs[0]: a success (reward 1 at its end) and a time-out
    obs = np.array([[sign, t / 5, 0.0] for sign in (1.0, -1.0) for t in range(6)], np.float32)
    rows = [i for i in range(12) if i % 6 < 5]
    data = {"obs": obs[rows], "next_obs": obs[[i + 1 for i in rows]], "a_c": np.zeros((10, 2), np.float32),
            "a_b": np.zeros((10, 2), np.float32), "next_a_b": np.zeros((10, 2), np.float32),
            "reward": np.zeros(10, np.float32), "terminated": np.zeros(10, np.float32), "last": np.zeros(10, np.float32)}
    data["reward"][4] = data["terminated"][4] = data["last"][4] = data["last"][9] = 1.0
    authors = module._stored(data, module._config("authors-ends", 0.1))
    np.testing.assert_array_equal(authors.data["terminated"][[4, 9]], [0.0, 1.0])  # time-out terminal, success not
    fitted = module.fit(("lr3e-4", data, data, 0.1, 1000, 500, 0, None))
    assert [row["updates"] for row in fitted] == [0, 500, 1000]
    assert fitted[0]["G_success"] == pytest.approx(np.mean(0.99 ** np.arange(4, -1, -1)))
    assert fitted[-1]["abs_error_success"] < 0.5 * fitted[0]["abs_error_success"]
    assert fitted[-1]["auc_success"] == 1.0 and fitted[-1]["Q_success"] > fitted[-1]["Q_timeout"]
    # with the states standardised (as by a base policy's normaliser: its std floored above 0) it learns too
    normalizer = (obs.mean(0), np.maximum(obs.std(0), 1e-6))
    normed = module.fit(("mean-target-normalized", data, data, 0.1, 1000, 500, 0, normalizer))
    assert normed[-1]["auc_success"] == 1.0 and normed[-1]["Q_success"] > normed[-1]["Q_timeout"]
