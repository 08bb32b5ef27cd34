"""The quickstart notebook under papermill with tiny parameters; bad params fail with one message;
the figure notebook refuses broken run records.

The pipeline notebooks (01-09) run in tests/test_pipeline.py under `dvc repro` with the smoke profile; each
notebook saved as JupyterLab saves it keeps its source."""

import json
import os
import re
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from helpers import PIPELINES, load_runner, pipeline_cells, pipeline_stages, run_notebook, write_cell

ROOT = Path(__file__).resolve().parents[1]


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
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask  # as any file the user writes, not 0600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures", "quickstart.ipynb", "quickstart.json"]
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


@pytest.mark.parametrize("name, value, message", [
    ("total_steps", 0, r"RunConfig.total_steps must be an integer in \[1, inf\), got 0"),
    ("quantile", 2, r"quantile must be in \(0, 1\), got 2"),
    ("decay_rate", -5, r"ExponentialDecay.decay_rate must be a number in \(0, inf\), got -5"),
])
def test_a_bad_value_stops_the_quickstart_before_it_writes_anything(tmp_path, name, value, message):
    figures = tmp_path / "figures"
    figures.mkdir()
    (figures / "quickstart_base_policy.png").write_bytes(b"an earlier run's figure")
    out = tmp_path / "out.ipynb"
    for stale in (".out.ipynb.src-abc123.ipynb", ".out.ipynb.abc123.tmp.ipynb"):  # a killed run of it left these
        (tmp_path / stale).write_text("{}")
    result = run_notebook("notebooks/00_quickstart.py", ROOT / "params" / "00_quickstart.yaml", out,
                          (name, value), ("figures_dir", figures), ("results_path", tmp_path / "q.json"))
    assert result.returncode != 0
    assert re.search(message, result.stderr), result.stderr[-2000:]
    assert [p.name for p in figures.iterdir()] == ["quickstart_base_policy.png"]
    assert (figures / "quickstart_base_policy.png").read_bytes() == b"an earlier run's figure"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures"]  # no notebook, no temporary files (stale ones removed)


@pytest.mark.parametrize("notebook", sorted((ROOT / "notebooks").glob("*.py")), ids=lambda p: p.name)
def test_papermill_reads_every_parameter_the_runner_declares(notebook):
    """A line papermill cannot parse (an '=' in its comment, say) makes it warn "Unable to parse
    line" and then "Passed unknown parameter" on every run, though the value is passed."""
    import jupytext
    from papermill.translators import PythonTranslator

    nb = jupytext.read(notebook)
    cell = next(c for c in nb.cells if "parameters" in c.metadata.get("tags", []))
    assert {p.name for p in PythonTranslator.inspect(cell)} == load_runner().declared_parameters(nb, notebook)


def test_missing_params_file(tmp_path):
    result = run_notebook("notebooks/00_quickstart.py", tmp_path / "nope.yaml", tmp_path / "o.ipynb")
    assert result.returncode != 0 and "params file not found" in result.stderr


def test_the_active_profile_overrides_the_params(tmp_path):
    from uarrl.experiments.params import load_params

    params = tmp_path / "p.yaml"
    params.write_text("seeds: [0, 1, 2]\nbudget: {lift: 500, can: 900}\nprofiles:\n"
                      "  quick: {seeds: [0], budget: {lift: 5}}\n  smoke: {seeds: []}\n")
    profile = tmp_path / "profile.yaml"
    profile.write_text("profile: quick\n")
    assert load_params(params, [], profile) == {"seeds": [0], "budget": {"lift": 5, "can": 900},
                                                       "profile": "quick"}
    assert load_params(params, [["profile", "paper"]], profile)["seeds"] == [0, 1, 2]
    assert load_params(params, [["profile", "smoke"], ["seeds", "[7]"]], profile)["seeds"] == [7]
    merged = load_params(params, [["profile", "paper"], ["budget", "{can: 7}"]], profile)  # a mapping merges
    assert merged["budget"] == {"lift": 500, "can": 7}
    with pytest.raises(ValueError, match="unknown profile 'fast'"):
        load_params(params, [["profile", "fast"]], profile)
    params.write_text("seeds: [0]\nprofiles:\n  qiuck: {seeds: [1]}\n")
    with pytest.raises(ValueError, match="unknown: qiuck"):
        load_params(params, [], profile)


@pytest.mark.parametrize("profile", ["paper", "quick", "smoke"])
def test_every_cell_and_condition_of_the_params_builds_valid_run_specs(profile):
    """A typo in a condition of params/04 (an unknown SAC field, a base without a budget) fails here, not hours in."""
    import yaml

    from uarrl.agent import SACConfig
    from uarrl.baselines.dppo import DPPOConfig
    from uarrl.baselines.ibrl import IBRLConfig
    from uarrl.experiments.runs import cell_specs

    from uarrl.experiments.params import load_params

    settings = load_params(ROOT / "params/05_residual_rl.yaml", [["profile", profile]],
                           ROOT / "params/profile.yaml")["run"]  # notebook 05's run settings, as it reads them
    cells = pipeline_cells().values()
    built = 0
    for cell in cells:
        for condition in settings["conditions"]:
            for spec in cell_specs(cell["base"], cell["method"], condition, settings):
                SACConfig(**spec.sac)
                if spec.method in ("ibrl", "ibrl-rpl"):
                    IBRLConfig(**spec.ibrl)
                if spec.method == "dppo":
                    DPPOConfig(**spec.dppo)
                built += 1
    assert built >= len(cells) * len(settings["conditions"])
    bounded = cell_specs("lift-gmm", "ours-distance", "long-bounded", settings)
    assert [s.seed for s in bounded] == [0, 1, 2] and {s.sac["residual_scale"] for s in bounded} == {0.1}
    ibrl = cell_specs("lift-gmm", "ibrl", "baselines-short", settings)
    assert [s.seed for s in ibrl] == [0, 1, 2] and {tuple(s.ibrl["hidden_sizes"]) for s in ibrl} == {(256, 256)}
    can = cell_specs("can-gmm", "rpl", "baselines-short-bounded", settings)
    assert [(s.seed, s.total_steps, s.sac["residual_scale"]) for s in can] == [(0, 30000, 0.1), (1, 30000, 0.1), (2, 30000, 0.1)]


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_the_run_cells_track_every_value_of_their_params_file(pipeline):
    """Each pipeline's runs stage lists the params keys a run cell reads (its own base's and condition's only); a
    key added to params/05 but not listed there would not rerun the cells when edited. Both list the same. The
    executor's keys are the exception: local or Ray, a run's records are the same (tests/test_cluster.py)."""
    from uarrl.experiments.layout import PROFILES

    stage = pipeline_stages()[f"{pipeline}runs"]["do"]
    assert stage["params"] == pipeline_stages()["runs"]["do"]["params"]
    tracked = next(entry["params/05_residual_rl.yaml"] for entry in stage["params"]
                   if "params/05_residual_rl.yaml" in entry)
    params = yaml.safe_load((ROOT / "params/05_residual_rl.yaml").read_text())
    untracked = {"executor", "ray"}
    assert sorted({key.split(".")[0] for key in tracked} | untracked) == sorted(params)
    assert not untracked & {key.split(".")[0] for key in tracked}
    assert sorted({key.split(".")[1] for key in tracked if key.startswith("run.")}) == sorted(params["run"])
    assert {"run.total_steps.${item.base}", "run.decay_rate.${item.base}", "run.conditions.${item.condition}",
            "profiles.${profile}"} <= set(tracked)
    assert sorted(params["profiles"]) == sorted(PROFILES)  # DVC refuses a stage whose profiles.<active> is missing


def leaves(value):
    """The string values (not keys) of a params tree: the cells a figure's panels name."""
    if isinstance(value, dict):
        return {leaf for v in value.values() for leaf in leaves(v)}
    if isinstance(value, list):
        return {leaf for v in value for leaf in leaves(v)}
    return {value} if isinstance(value, str) else set()


FIGURE_STAGES = {"paper/dvc.yaml:critic_ablation": "06_critic_ablation",
                 "paper/dvc.yaml:threshold_ablations": "07_threshold_ablations",
                 "paper/dvc.yaml:kitchen_figures": "08_kitchen", "paper/dvc.yaml:figures": "09_figures"}


@pytest.mark.parametrize("stage", FIGURE_STAGES)
def test_a_figure_stage_depends_on_exactly_the_cells_its_params_draw(stage):
    """A cell drawn but not a dependency would leave the figure stale after that cell reran; one named in the
    panels but in neither pipeline's cells would have no stage to make it."""
    cells = pipeline_cells()
    drawn = leaves(yaml.safe_load((ROOT / f"params/{FIGURE_STAGES[stage]}.yaml").read_text()))
    deps = pipeline_stages()[stage]["deps"]
    prefix = "results/${profile}/runs/"
    assert drawn and drawn <= set(cells), f"cells drawn by {stage} but in no pipeline's cells: {drawn - set(cells)}"
    assert {d.removeprefix(prefix) for d in deps if d.startswith(prefix)} == drawn


def test_the_claims_stage_depends_on_every_record_its_comparisons_read():
    """Notebook 11 draws the main job's cells and compares record groups: each must be a dependency of its stage
    (so a rerun of a cell or a new paper record redoes the table), and its cells must be the main job's."""
    params = yaml.safe_load((ROOT / "params/11_claims.yaml").read_text())
    deps = set(pipeline_stages()["claims"]["deps"])
    drawn = leaves(params["panels"])
    assert drawn == set(pipeline_cells("")), "the main job's figure draws exactly the main job's cells"
    globs = leaves([[c["a"]["records"], c["b"]["records"]] for claim in params["claims"].values()
                    for c in claim["comparisons"]])
    for pattern in globs:
        folder = pattern.replace("{profile}", "${profile}")
        folder = folder.rsplit("/", 1)[0] if set("*?[") & set(folder) else folder  # a glob: its folder
        assert folder in deps, f"{pattern}: {folder} is not a dependency of the claims stage"
    assert {f"results/${{profile}}/runs/{cell}" for cell in drawn} <= deps


def test_every_study_with_records_in_git_has_its_summary_stage():
    """A grid whose records are committed but missing from study_summaries' list would be left out of the probe
    table (docs/study_results.md), which reads every summary.csv under the folder its stage depends on."""
    stages = pipeline_stages()
    recorded = {p.parent.name for p in (ROOT / "results/paper/studies").glob("*/records")}
    assert recorded and set(stages["study_summaries"]["foreach"]) == recorded
    assert "results/paper/studies" in stages["study_table"]["deps"]


def test_every_cell_is_named_by_its_base_method_and_condition():
    """The stage name runs@<cell> and the records' folder are the cell's name: it must say what runs there. No
    cell is in both pipelines."""
    main, paper = pipeline_cells(""), pipeline_cells("paper/dvc.yaml:")
    assert main and paper and not set(main) & set(paper)
    for name, cell in {**main, **paper}.items():
        suffix = "" if cell["condition"] == "default" else f"_{cell['condition']}"
        assert name == f"{cell['base']}_{cell['method']}{suffix}"


@pytest.mark.parametrize("damage, message", [
    ("empty", "are empty"),
    ("columns", "lack the columns ['tau']"),
])
def test_figure_notebook_refuses_broken_records(tmp_path, damage, message):
    runs = tmp_path / "results" / "smoke" / "runs"
    params = yaml.safe_load((ROOT / "params" / "09_figures.yaml").read_text())
    for group in ("panels", "diffusion_panels"):
        for curves in params[group].values():
            for cell in curves.values():
                write_cell(runs, cell, [[0.2, 0.4]])
    path = runs / "can-gmm_rpl" / "can-gmm_rpl_s0.csv"
    if damage == "empty":
        path.write_text("")
    else:
        pd.read_csv(path).drop(columns=["tau"]).to_csv(path, index=False)
    result = run_notebook("notebooks/09_figures.py", ROOT / "params" / "09_figures.yaml", tmp_path / "09.ipynb",
                          ("profile", "smoke"), ("root", tmp_path))
    assert result.returncode != 0
    assert message in result.stderr and "can-gmm_rpl_s0.csv" in result.stderr
    assert not (tmp_path / "figures").exists()  # nothing drawn from broken records


NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.py"))


def test_the_notebooks_are_numbered_in_order_once_each_with_their_params():
    assert [p.name[:2] for p in NOTEBOOKS] == [f"{i:02d}" for i in range(len(NOTEBOOKS))]
    assert sorted(p.stem for p in (ROOT / "params").glob("[01]*.yaml")) == [p.stem for p in NOTEBOOKS]


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.name)
def test_saving_a_notebook_in_jupyterlab_leaves_its_source_as_it_was(notebook, tmp_path):
    """JupyterLab saves through jupytext's contents manager: a plain save must not rewrite the header."""
    from jupyter_server.services.contents.largefilemanager import LargeFileManager
    from jupytext.sync_contentsmanager import build_sync_jupytext_contents_manager_class

    copy = tmp_path / notebook.name
    copy.write_bytes(notebook.read_bytes())
    manager = build_sync_jupytext_contents_manager_class(LargeFileManager)(root_dir=str(tmp_path))
    model = manager.get(notebook.name)
    assert model["type"] == "notebook" and len(model["content"].cells) > 3  # opened as a notebook, not as text
    manager.save(model, notebook.name)
    assert copy.read_text() == notebook.read_text()


def test_jupyterlab_of_this_environment_opens_py_files_as_notebooks():
    overrides = Path(sys.prefix) / "share/jupyter/lab/settings/overrides.json"
    assert overrides.is_file(), f"no {overrides}: scripts/setup.sh writes it (jupytext-config set-default-viewer)"
    viewers = json.loads(overrides.read_text())["@jupyterlab/docmanager-extension:plugin"]["defaultViewers"]
    assert viewers["python"] == "Jupytext Notebook"
