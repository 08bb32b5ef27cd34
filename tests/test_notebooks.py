"""Every notebook runs under papermill with tiny parameters; bad params fail with one message."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNNER = ROOT / "scripts" / "run_notebook.py"


def run_notebook(notebook, params, out, *overrides):
    args = [sys.executable, str(RUNNER), str(ROOT / notebook), str(params), str(out)]
    for name, value in overrides:
        args += ["-p", name, str(value)]
    return subprocess.run(args, capture_output=True, text=True, cwd=ROOT)


def test_quickstart_runs_with_tiny_parameters(tmp_path):
    out = tmp_path / "quickstart.ipynb"
    result = run_notebook(
        "notebooks/00_quickstart.py", ROOT / "params" / "00_quickstart.yaml", out,
        ("num_demos", 10), ("bc_steps", 100), ("total_steps", 600), ("eval_every", 300),
        ("eval_episodes", 3), ("hidden", 16), ("device", "cpu"),
        ("figures_dir", tmp_path / "figures"), ("results_path", tmp_path / "quickstart.json"),
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert out.is_file()
    summary = json.loads((tmp_path / "quickstart.json").read_text())
    assert [p["step"] for p in summary["curve"]] == [0, 300, 600]
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == [
        "quickstart_base_policy.png", "quickstart_learning_curve.png",
        "quickstart_rollouts.png", "quickstart_uncertainty.png",
    ]


@pytest.mark.parametrize("content, message", [
    ("num_demos: [1, 2", "not valid YAML"),
    ("- 1\n- 2\n", "must hold a mapping"),
    ("num_demoz: 10\n", "unknown parameters for"),
])
def test_bad_params_fail_with_one_clear_message(tmp_path, content, message):
    params = tmp_path / "params.yaml"
    params.write_text(content)
    out = tmp_path / "out.ipynb"
    result = run_notebook("notebooks/00_quickstart.py", params, out)
    assert result.returncode != 0
    assert message in result.stderr
    assert not out.exists()


def test_missing_params_file(tmp_path):
    result = run_notebook("notebooks/00_quickstart.py", tmp_path / "nope.yaml", tmp_path / "o.ipynb")
    assert result.returncode != 0 and "params file not found" in result.stderr


def test_demonstrations_notebook_runs_with_tiny_parameters(tmp_path):
    out = tmp_path / "demos.ipynb"
    result = run_notebook(
        "notebooks/01_demonstrations.py", ROOT / "params" / "01_demonstrations.yaml", out,
        ("task", "lift"), ("num_ph", 2), ("num_mh", 6), ("data_dir", tmp_path / "data"),
        ("figures_dir", tmp_path / "figures"), ("results_dir", tmp_path / "results"),
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == ["lift_mh.hdf5", "lift_ph.hdf5"]
    assert (tmp_path / "figures" / "demonstrations_lift.png").is_file()
    summary = json.loads((tmp_path / "results" / "demonstrations_lift.json").read_text())
    assert summary["ph"]["demos"] == 2 and summary["mh"]["demos"] == 6


def test_base_policy_and_calibration_notebooks_run_with_tiny_parameters(tmp_path):
    import numpy as np

    from helpers import synthetic
    from uarrl.datasets import write_robomimic

    demos = synthetic("lift", [12, 15, 10, 14], seed=0)
    demos["actions"] = np.tanh(demos["actions"])
    write_robomimic(tmp_path / "data" / "lift_mh.hdf5", "lift", demos)
    policies = ('{"lift-gmm": {"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 4, "num_demos": 3, '
                '"policy_kwargs": {"hidden_size": 8, "num_layers": 1, "seq_len": 4}}, '
                '"lift-diffusion": {"task": "lift", "kind": "diffusion", "dataset": "mh", "steps": 4, '
                '"ensemble": 2, "policy_kwargs": {"hidden_sizes": [8]}}}')
    dirs = [("data_dir", tmp_path / "data"), ("checkpoints_dir", tmp_path / "ckpt"),
            ("figures_dir", tmp_path / "figures")]
    for name in ("lift-gmm", "lift-diffusion"):
        result = run_notebook("notebooks/02_base_policies.py", ROOT / "params" / "02_base_policies.yaml",
                              tmp_path / f"02_{name}.ipynb", ("name", name), ("policies", policies),
                              ("eval_episodes", 2), ("workers", 1), ("curve_points", 2), ("curve_episodes", 1),
                              ("device", "cpu"), ("results_dir", tmp_path / "results" / "base"), *dirs)
        assert result.returncode == 0, result.stderr[-3000:]
        summary = json.loads((tmp_path / "results" / "base" / f"{name}.json").read_text())
        assert [c["step"] for c in summary["curve"]] == [2, 4]
        assert summary["row"]["episodes"] == 2 and summary["row"]["ci_low"] <= summary["row"]["success"]
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir()) == [
        "lift-diffusion.pt", "lift-diffusion_rollouts.npz", "lift-gmm.pt", "lift-gmm_rollouts.npz"]
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == ["base_policy_lift-diffusion.png",
                                                                       "base_policy_lift-gmm.png"]
    result = run_notebook("notebooks/02_base_policies.py", ROOT / "params" / "02_base_policies.yaml",
                          tmp_path / "02_bad.ipynb", ("name", "lift-vae"), ("policies", policies), *dirs)
    assert result.returncode != 0 and "no base policy named 'lift-vae'" in result.stderr
    result = run_notebook("notebooks/03_uncertainty_calibration.py",
                          ROOT / "params" / "03_uncertainty_calibration.yaml", tmp_path / "03.ipynb",
                          ("policies", "[lift-gmm, lift-diffusion]"), ("table_policies", "[lift-gmm, lift-diffusion]"),
                          ("device", "cpu"), ("results_dir", tmp_path / "results"),
                          ("base_results_dir", tmp_path / "results" / "base"), *dirs)
    assert result.returncode == 0, result.stderr[-3000:]
    table = (tmp_path / "results" / "base_policies.csv").read_text().splitlines()
    assert table[0] == "task,policy,dataset,episodes,success,ci_low,ci_high"
    assert [line.split(",")[:2] for line in table[1:]] == [["lift", "gmm"], ["lift", "diffusion"]]
    calibration = json.loads((tmp_path / "results" / "calibration.json").read_text())
    assert sorted(calibration["U"]["lift-diffusion"]) == ["distance", "distance-authors", "ensemble", "ensemble-std"]
    assert sorted(calibration["U"]["lift-gmm"]) == ["distance", "distance-authors"]
    assert all(u > 0 for metrics in calibration["U"].values() for u in metrics.values())
    assert (tmp_path / "figures" / "uncertainty_calibration.png").is_file()
