"""The Ray executor: the smoke grid on a local Ray instance gives the local executor's records, and a
task killed mid-run is retried and resumes from its checkpoint to the uninterrupted run's records."""

import dataclasses
import io
import os
import shutil
import signal
import threading
import time

import pandas as pd
import pytest

from helpers import ROOT, smoke_layout
from uarrl.experiments.cluster import RayConfig
from uarrl.experiments.params import load_params
from uarrl.experiments.runs import cell_specs, run_experiments
from uarrl.utils import progress_bar

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def layout(tmp_path_factory):
    return smoke_layout(tmp_path_factory.mktemp("cluster"))


def smoke_grid() -> list:
    """The smoke profile's run settings for two cells (ours and RPL on the smoke base), two seeds each."""
    params = load_params(ROOT / "params/05_residual_rl.yaml", [["profile", "smoke"], ["run", "{seeds: [0, 1]}"]],
                         ROOT / "params/profile.yaml")
    return [dataclasses.replace(spec, checkpoint_every=10)  # checkpoints, so that they can be looked for
            for method in ("ours-distance", "rpl") for spec in cell_specs("lift-mlp", method, "default", params["run"])]


def without_wall_time(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns="wall_s").reset_index(drop=True)


def records(layout, specs) -> pd.DataFrame:
    return pd.concat([pd.read_csv(layout.runs / s.cell / f"{s.run_id}.csv") for s in specs], ignore_index=True)


def clear(layout, specs) -> None:
    for spec in specs:
        for path in (layout.runs / spec.cell).glob(f"{spec.run_id}.*"):
            path.unlink()
    shutil.rmtree(layout.checkpoints, ignore_errors=True)


def test_the_smoke_grid_on_ray_gives_the_local_executors_records(layout, local_ray, tmp_path):
    specs = smoke_grid()
    clear(layout, specs)
    run_experiments(specs, layout, workers=1, device="cpu", progress=False)
    local = records(layout, specs)
    clear(layout, specs)
    frame = run_experiments(specs, layout, device="cpu", executor="ray", ray={"storage": str(tmp_path / "shared")})
    on_ray = records(layout, specs)
    assert sorted(on_ray["run_id"].unique()) == sorted(s.run_id for s in specs)
    pd.testing.assert_frame_equal(without_wall_time(on_ray), without_wall_time(local))
    pd.testing.assert_frame_equal(without_wall_time(frame), without_wall_time(on_ray), check_dtype=False)
    # the checkpoints went to the shared storage, none to the project's runs/
    assert sorted(p.name for p in (tmp_path / "shared/smoke/rl").glob("*.pt")) == sorted(f"{s.run_id}.pt"
                                                                                         for s in specs)
    assert not layout.checkpoints.exists()


def test_a_task_killed_mid_run_is_retried_and_ends_with_the_uninterrupted_records(layout, local_ray, tmp_path):
    spec = dataclasses.replace(smoke_grid()[0], total_steps=400, eval_every=100, checkpoint_every=20)
    clear(layout, [spec])
    run_experiments([spec], layout, workers=1, device="cpu", progress=False)
    uninterrupted = records(layout, [spec])
    clear(layout, [spec])

    storage = tmp_path / "shared"
    checkpoint = dataclasses.replace(layout, checkpoint_root=storage).checkpoints / f"{spec.run_id}.pt"
    result = {}
    job = threading.Thread(target=lambda: result.update(frame=run_experiments(
        [spec], layout, device="cpu", executor="ray", ray={"storage": str(storage), "max_retries": 2})))
    job.start()
    deadline = time.monotonic() + 300
    while not checkpoint.exists():  # the task's first checkpoint, then kill its worker process
        assert job.is_alive() and time.monotonic() < deadline, "the task wrote no checkpoint"
        time.sleep(0.02)
    lock = checkpoint.with_name(checkpoint.name + ".lock")  # "process <pid> on <host>" while the run holds it

    def holder() -> int | None:
        try:
            return int(lock.read_text().split()[1])
        except (FileNotFoundError, IndexError):  # released, or being written
            return None
    first = holder()
    os.kill(first, signal.SIGKILL)
    while holder() in (None, first):  # Ray retries the task in a new worker process, which resumes the run
        assert job.is_alive() and time.monotonic() < deadline, "the killed task was not retried"
        time.sleep(0.02)
    job.join(timeout=300)
    assert not job.is_alive() and "frame" in result
    pd.testing.assert_frame_equal(without_wall_time(records(layout, [spec])), without_wall_time(uninterrupted))


def test_ray_settings_are_checked():
    with pytest.raises(ValueError, match=r"RayConfig.num_cpus must be a number in \(0, inf\), got 0"):
        RayConfig(num_cpus=0)
    with pytest.raises(ValueError, match=r"params ray: unknown settings \['gpus'\]"):
        RayConfig.from_params({"gpus": 1})
    with pytest.raises(ValueError, match="unknown executor 'slurm'"):
        run_experiments([], None, executor="slurm")


def test_progress_in_lines_mode_is_one_whole_line_per_refresh(monkeypatch):
    monkeypatch.setenv("UARRL_TEXT_PROGRESS", "lines")
    out = io.StringIO()
    bar = progress_bar(total=100, desc="lift-mlp_rpl_s0", file=out, mininterval=0)
    bar.update(40)
    bar.set_postfix(success=0.5, refresh=False)
    bar.refresh()
    bar.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue() and len(lines) >= 2
    assert all(line.startswith("lift-mlp_rpl_s0") for line in lines)
    assert any("40/100" in line and "success=0.5" in line and "<" in line for line in lines)  # steps, postfix, ETA


def test_run_grid_submits_every_seed_of_every_cell_and_writes_their_records(layout, tmp_path):
    import subprocess
    import sys

    cells = tmp_path / "cells.yaml"
    cells.write_text("cells:\n  lift-mlp_rpl: {base: lift-mlp, method: rpl, condition: default}\n"
                     "  lift-mlp_ours-distance: {base: lift-mlp, method: ours-distance, condition: default}\n")
    specs = [s for s in smoke_grid() if s.method == "rpl"]
    clear(layout, smoke_grid())
    result = subprocess.run([sys.executable, str(ROOT / "scripts/run_grid.py"), "--cells", str(cells), "--only",
                             "lift-mlp_rpl", "--root", str(layout.root), "-p", "profile", "smoke",
                             "-p", "run", "{seeds: [0, 1]}", "-p", "ray", f"{{storage: {tmp_path / 'shared'}}}"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "2 runs of 1 cells on Ray" in result.stdout
    frame = records(layout, specs)
    assert sorted(frame["run_id"].unique()) == ["lift-mlp_rpl_s0", "lift-mlp_rpl_s1"]
    assert frame.groupby("seed")["step"].max().tolist() == [specs[0].total_steps] * 2
    assert not list((layout.runs / "lift-mlp_ours-distance").glob("*.csv"))  # --only: the other cell is left alone
    bad = subprocess.run([sys.executable, str(ROOT / "scripts/run_grid.py"), "--cells", str(cells), "--only", "x"],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "unknown cells ['x']" in bad.stderr
