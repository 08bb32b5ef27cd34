import json

import numpy as np
import pandas as pd
import pytest

from helpers import synthetic
from uarrl.datasets import write_robomimic
from uarrl.experiments.base_policies import BasePolicySpec, train_base_policy
from uarrl.experiments.runs import COLUMNS, RunSpec, calibrated_threshold, run_experiment


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    demos = synthetic("lift", [12, 15, 10, 14], seed=0)
    demos["actions"] = np.tanh(demos["actions"])
    write_robomimic(root / "data" / "lift_mh.hdf5", "lift", demos)
    spec = BasePolicySpec(task="lift", kind="mlp", dataset="mh", steps=5, policy_kwargs={"hidden_sizes": [8]})
    policy, _ = train_base_policy(spec, root / "data", device="cpu", progress=False)
    (root / "base").mkdir()
    policy.save(root / "base" / "lift-mlp.pt", **policy.metadata)
    (root / "calibration.json").write_text(json.dumps({"U": {"lift-mlp": {"distance": 2.5}}}))
    return root


def run(setup, **kwargs):
    spec = RunSpec(base="lift-mlp", total_steps=60, eval_every=60, eval_episodes=1,
                   sac={"learning_starts": 20, "batch_size": 16, "hidden_sizes": [8]}, **kwargs)
    frame = run_experiment(spec, base_dir=setup / "base", checkpoint_dir=setup / "rl", results_dir=setup / "results",
                           data_dir=setup / "data", calibration_path=setup / "calibration.json", device="cpu",
                           progress=False)
    return spec, frame


def test_a_run_writes_tidy_records_and_its_spec(setup):
    spec, frame = run(setup)
    assert spec.run_id == "lift-mlp_ours-distance_s0"
    on_disk = pd.read_csv(setup / "results" / f"{spec.run_id}.csv")
    assert list(on_disk.columns[: len(COLUMNS)]) == COLUMNS
    assert on_disk["step"].tolist() == [0, 60]
    assert set(on_disk["task"]) == {"lift"} and set(on_disk["method"]) == {"ours"}
    assert on_disk["tau"].iloc[0] == 2.5  # the calibrated U starts the decay
    assert json.loads((setup / "results" / f"{spec.run_id}.json").read_text())["base"] == "lift-mlp"


def test_rpl_has_no_gate(setup):
    spec, frame = run(setup, method="rpl")
    assert spec.run_id == "lift-mlp_rpl_s0" and set(frame["metric"]) == {"none"}
    assert (frame["base_action_fraction"] == 0).all()


def test_bad_specs_and_missing_calibration(setup, tmp_path):
    with pytest.raises(ValueError, match="unknown method 'dppo'"):
        RunSpec(base="lift-mlp", method="dppo")
    with pytest.raises(ValueError, match="metric must be 'distance' or 'ensemble'"):
        RunSpec(base="lift-mlp", metric="entropy")
    with pytest.raises(ValueError, match=r"unknown SAC settings \['lr'\]"):
        RunSpec(base="lift-mlp", sac={"lr": 1e-3})
    with pytest.raises(ValueError, match=r"unknown settings \['steps'\]"):
        RunSpec.from_params({"base": "lift-mlp", "steps": 10})
    with pytest.raises(ValueError, match="no U for base 'lift-mlp' and metric 'ensemble'"):
        calibrated_threshold(setup / "calibration.json", "lift-mlp", "ensemble")
    with pytest.raises(FileNotFoundError, match="dvc repro calibration"):
        calibrated_threshold(tmp_path / "nope.json", "lift-mlp", "distance")
