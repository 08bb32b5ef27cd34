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
