"""Helpers shared by the tests (importable because pytest puts tests/ on sys.path)."""

import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from uarrl.envs.manipulation import obs_dim
from uarrl.experiments.results import write_rows

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ("data/", "runs/", "results/smoke/", "figures/smoke/", "dvc.lock", "paper/dvc.lock")
# the two pipelines: the main job (dvc.yaml, `dvc repro`) and the rest of the paper's grid, each with its run cells
PIPELINES = {"": ("dvc.yaml", "params/cells.yaml"), "paper/dvc.yaml:": ("paper/dvc.yaml", "params/paper_cells.yaml")}


def pipeline_cells(prefix=None) -> dict:
    """The run cells of one pipeline (its stage-address prefix: "" or "paper/dvc.yaml:"), or of both."""
    prefixes = PIPELINES if prefix is None else [prefix]
    return {key: cell for p in prefixes
            for key, cell in yaml.safe_load((ROOT / PIPELINES[p][1]).read_text())["cells"].items()}


def pipeline_stages() -> dict:
    """Every stage definition of both pipelines, by DVC address ("claims", "paper/dvc.yaml:figures")."""
    return {prefix + name: stage for prefix, (path, _) in PIPELINES.items()
            for name, stage in yaml.safe_load((ROOT / path).read_text())["stages"].items()}


def load_runner():
    """scripts/run_notebook.py as a module (its params loading is what every stage reads)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("run_notebook", ROOT / "scripts" / "run_notebook.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_notebook(notebook, params, out, *overrides):
    """``scripts/run_notebook.py notebook params out -p name value ...`` in a subprocess, as a stage runs it."""
    args = [sys.executable, str(ROOT / "scripts" / "run_notebook.py"), str(ROOT / notebook), str(params), str(out)]
    for name, value in overrides:
        args += ["-p", name, str(value)]
    return subprocess.run(args, capture_output=True, text=True, cwd=ROOT)


def synthetic(task, lengths, seed=0, states=True):
    """Flat demos as collect_demonstrations returns them; actions[:, 0] is the demo index."""
    rng = np.random.default_rng(seed)
    rows, dim = sum(lengths), obs_dim(task)
    episode = np.repeat(np.arange(len(lengths)), lengths)
    dones = np.zeros(rows, np.float32)
    dones[np.cumsum(lengths) - 1] = 1
    actions = rng.uniform(-1, 1, (rows, 7)).astype(np.float32)
    actions[:, 0] = episode
    demos = dict(obs=rng.normal(size=(rows, dim)).astype(np.float32), actions=actions,
                 rewards=dones.copy(), dones=dones,
                 next_obs=rng.normal(size=(rows, dim)).astype(np.float32), episode=episode,
                 success_rate=np.float64(1.0))
    if states:
        demos["states"] = rng.normal(size=(rows, 32))
    return demos


def write_cell(runs, cell, curves, wall_per_eval=60.0):
    """A run cell's records as the runner writes them: one CSV per seed of `curves` (success per evaluation)."""
    (runs / cell).mkdir(parents=True)
    for seed, successes in enumerate(curves):
        steps = np.arange(len(successes)) * 100
        frame = pd.DataFrame({"task": "lift", "base": "gmm", "method": "ours", "metric": "distance", "seed": seed,
                              "step": steps, "success_rate": successes, "base_action_fraction": 0.5, "tau": 1.0,
                              "condition": "default", "run_id": f"{cell}_s{seed}",
                              "wall_s": np.arange(len(successes)) * wall_per_eval})
        frame.to_csv(runs / cell / f"{cell}_s{seed}.csv", index=False)


def _env():
    """This interpreter first on PATH (DVC stages call `python`)."""
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}", "DVC_NO_ANALYTICS": "1"}


def sh(*args, cwd, check=True):
    """Run a command in the tests' environment (`_env`)."""
    result = subprocess.run(args, cwd=cwd, capture_output=True, text=True, env=_env())
    if check:
        assert result.returncode == 0, f"{' '.join(args)} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    return result


def lock_file(project, stage):
    """The dvc.lock holding a stage address ("runs@x", "paper/dvc.yaml:runs@x") and the stage's name in it."""
    prefix, _, name = stage.rpartition(":")
    return project / (Path(prefix).parent / "dvc.lock" if prefix else "dvc.lock"), name


def run_stages(project, stages):
    """`dvc repro` of independent `stages` of `project` (the run cells, the figures), two at a
    time; returns the names of the stages that ran (those of the copy too).

    DVC runs one stage at a time in a project, so every other stage runs in a copy of the project
    at the same time; then their outputs (as the copy's dvc.lock lists them), their cached files
    and their dvc.lock entries move into `project`, as if `dvc repro` had run them in place.
    (`dvc commit` would record them too, but it parses the whole dvc.yaml and dvc.lock again for
    every stage: 6 s a stage, 100 s on the 2-core machine for 17 cells.)"""
    spare = Path(f"{project}-spare")
    shutil.copytree(project, spare, symlinks=True)
    here, there = stages[::2], stages[1::2]
    with open(spare / "repro.log", "w") as log:
        other = subprocess.Popen(["dvc", "repro", *there], cwd=spare, stdout=log, stderr=subprocess.STDOUT,
                                 env=_env(), start_new_session=True)
        try:
            ours = sh("dvc", "repro", *here, cwd=project).stdout
        except BaseException:  # a failure here must not leave the copy's repro (and its kernels) busy
            os.killpg(other.pid, signal.SIGKILL)
            raise
        finally:
            other.wait()
    theirs = (spare / "repro.log").read_text()
    assert other.returncode == 0, f"dvc repro in {spare} failed:\n{theirs[-3000:]}"
    locks, entries = {}, {}  # the copy's dvc.lock files, each parsed once, and the entry of each stage it ran
    for stage in there:
        path, name = lock_file(spare, stage)
        entries[stage] = locks.setdefault(path, yaml.safe_load(path.read_text()))["stages"][name]
    for entry in entries.values():
        for out in entry["outs"]:
            source, target = spare / out["path"], project / out["path"]
            if source.is_dir():
                shutil.copytree(source, target, dirs_exist_ok=True)
            else:
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, target)
    shutil.copytree(spare / ".dvc" / "cache", project / ".dvc" / "cache", dirs_exist_ok=True,
                    copy_function=lambda src, dst: Path(dst).exists() or shutil.copy2(src, dst))  # read-only files
    for target in {lock_file(project, stage)[0] for stage in there}:  # each lock file read and written once
        merged = yaml.safe_load(target.read_text()) if target.exists() else {"schema": "2.0", "stages": {}}
        merged["stages"].update({lock_file(project, stage)[1]: entry for stage, entry in entries.items()
                                 if lock_file(project, stage)[0] == target})
        target.write_text(yaml.safe_dump(merged, sort_keys=False))
    for times in spare.glob("results/*/stage_times.csv"):  # the stage times the copy's notebooks recorded
        write_rows(project / times.relative_to(spare), pd.read_csv(times), key=["notebook"])
    shutil.rmtree(spare)
    return re.findall(r"Running stage '([^']+)'", ours + theirs)


def smoke_project(dest, *targets):
    """A copy of the project as a fresh clone has it (no data, runs or smoke-profile results and figures), in the
    smoke profile, after `dvc repro <targets>`."""
    files = sh("git", "ls-files", "-co", "--exclude-standard", cwd=ROOT).stdout.split()
    for name in files:
        if not name.startswith(GENERATED) and (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    profile = dest / "params" / "profile.yaml"
    profile.write_text(profile.read_text().replace("profile: quick", "profile: smoke"))
    sh("git", "init", "-q", cwd=dest)
    sh("dvc", "repro", *targets, cwd=dest)
    return dest


def smoke_layout(root):
    """A smoke-profile workspace under ``root`` for runner tests: synthetic Lift demonstrations in robomimic's
    format, two tiny base policies trained on them (``lift-mlp``, ``lift-diffusion``) and a calibrated U of 2.5
    for lift-mlp. Seeded: the same files on every call."""
    import json

    from uarrl.datasets import write_robomimic
    from uarrl.experiments.base_policies import BasePolicySpec, train_base_policy
    from uarrl.experiments.layout import Layout

    layout = Layout("smoke", root)
    for folder in (layout.data, layout.base_policies, layout.calibrations):
        folder.mkdir(parents=True)
    demos = synthetic("lift", [12, 15, 10, 14], seed=0)
    demos["actions"] = np.tanh(demos["actions"])
    write_robomimic(layout.data / "lift_mh.hdf5", "lift", demos)
    for name, kwargs in (("lift-mlp", {"hidden_sizes": [8]}),
                         ("lift-diffusion", {"hidden_sizes": [8], "denoising_steps": 4})):
        spec = BasePolicySpec(task="lift", kind=name.removeprefix("lift-"), dataset="mh", steps=5, policy_kwargs=kwargs)
        policy, _ = train_base_policy(spec, layout.data, device="cpu", progress=False)
        policy.save(layout.base_policies / f"{name}.pt", **policy.metadata)
    layout.calibration("lift-mlp").write_text(json.dumps({"U": {"distance": 2.5}}))
    return layout
