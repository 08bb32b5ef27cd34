"""The paper-profile figures of docs/ are redrawn from the records in git (stage paper_figures), and the
committed tables are the ones the stage writes."""

import shutil
import sys

import pandas as pd
import yaml

from helpers import ROOT, sh

FIGURES = yaml.safe_load((ROOT / "params/paper_figures.yaml").read_text())


def test_the_stage_redraws_every_figure_and_its_table_from_the_records(tmp_path):
    deps = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["paper_figures"]["deps"]
    for dep in (d for d in deps if d.startswith("results/")):  # the records the stage says it reads, only those
        (tmp_path / dep).parent.mkdir(parents=True, exist_ok=True)
        (shutil.copytree if (ROOT / dep).is_dir() else shutil.copy2)(ROOT / dep, tmp_path / dep)
    sh(sys.executable, str(ROOT / "scripts/paper_figures.py"), "--root", str(tmp_path), cwd=ROOT)
    for name, figure in FIGURES.items():
        for ext in ("png", "pdf"):
            drawn = tmp_path / "figures/paper" / f"{name}.{ext}"
            assert drawn.stat().st_size > 10_000, drawn
        assert (tmp_path / "figures/paper" / f"{name}.pdf").read_bytes() == (
            ROOT / "figures/paper" / f"{name}.pdf").read_bytes(), f"figures/paper/{name}.pdf is stale: dvc repro paper_figures"
        path = figure["table"]["path"]
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / path), pd.read_csv(ROOT / path), obj=path)
        page = f"docs/results/{name}.md"
        assert (tmp_path / page).read_text() == (ROOT / page).read_text(), f"{page} is stale: dvc repro paper_figures"


def test_a_curve_without_records_is_named(tmp_path):
    result = sh(sys.executable, str(ROOT / "scripts/paper_figures.py"), "lift_long_bounded", "--root", str(tmp_path),
                cwd=ROOT, check=False)
    assert result.returncode != 0
    assert "no records match ['results/paper/lift_long_bounded/lift-gmm_ours-distance_*_s?.csv'] (curve 'ours (distance)'" in result.stderr
    assert not (tmp_path / "figures").exists() or not any((tmp_path / "figures").rglob("*.png"))


def test_every_figure_the_readme_and_docs_show_is_a_pipeline_output():
    import re

    outs = [out for pipeline in ("dvc.yaml", "paper/dvc.yaml")
            for out in re.findall(r"- (figures/[^:\s]+\.(?:png|pdf))", (ROOT / pipeline).read_text())]
    patterns = [re.compile(re.sub(r"\\\$\\\{[a-z.]+\\\}", "[^/]+", re.escape(out))) for out in outs]
    shown = {m.removeprefix("../") for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
             for m in re.findall(r"(?:\.\./)?figures/[\w./-]+\.(?:png|pdf)", page.read_text())}
    assert len(shown) > 5
    missing = sorted(f for f in shown if not any(p.fullmatch(f) for p in patterns))
    assert not missing, f"figures shown but drawn by no stage of dvc.yaml or paper/dvc.yaml: {missing}"
