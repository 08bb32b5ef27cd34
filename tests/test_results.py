"""Run records read back for the figures: checks that name the bad file, and the reported numbers."""

import numpy as np
import pandas as pd
import pytest

from uarrl.experiments.results import REQUIRED, compare_at, load_cells, step_label, steps_to_target, summarize, write_rows
from uarrl.plotting import budget_label, learning_curves, panel_figure, save_figure, stamp

from helpers import write_cell


def test_steps_to_target_and_summary(tmp_path):
    write_cell(tmp_path, "a", [[0.8, 0.9, 0.95, 1.0], [0.7, 0.5, 0.9, 0.9]])
    frame = load_cells(tmp_path, ["a"])
    runs = steps_to_target(frame, 0.95)
    assert runs["steps_to_target"].iloc[0] == 200 and np.isnan(runs["steps_to_target"].iloc[1])
    assert runs["minutes_to_target"].iloc[0] == pytest.approx(2.0)
    assert runs["final_success"].tolist() == [1.0, 0.9]
    assert runs["last3_success"].tolist() == pytest.approx([(0.9 + 0.95 + 1.0) / 3, (0.5 + 0.9 + 0.9) / 3])
    assert runs["start_success"].tolist() == [0.8, 0.7] and runs["lowest_success"].tolist() == [0.8, 0.5]
    table = summarize(frame, 0.95)
    row = table.iloc[0]
    assert row["seeds"] == 2 and row["seeds_reaching_0.95"] == 1 and row["mean_steps_to_target"] == 200
    assert row["start_success"] == pytest.approx(0.75) and row["final_success"] == pytest.approx(0.95)
    assert (row["final_min"], row["final_max"]) == (0.9, 1.0)
    assert row["last3_success"] == pytest.approx((2.85 + 2.3) / 6) and row["last3_min"] == pytest.approx(2.3 / 3)



def test_the_base_alone_at_step_0_does_not_reach_the_target(tmp_path):
    """Step 0 evaluates the base before any update: 0.95 there over 20 episodes is the base's, not learned."""
    write_cell(tmp_path, "a", [[0.95, 0.6, 1.0, 0.9], [1.0, 0.5, 0.6, 0.7]])
    frame = load_cells(tmp_path, ["a"])
    runs = steps_to_target(frame, 0.95)
    assert runs["steps_to_target"].iloc[0] == 200 and np.isnan(runs["steps_to_target"].iloc[1])
    assert runs["start_success"].tolist() == [0.95, 1.0]
    assert summarize(frame, 0.95).iloc[0]["seeds_reaching_0.95"] == 1


def test_summary_of_the_kitchen_score(tmp_path):
    write_cell(tmp_path, "k", [[0.1, 0.2], [0.3, 0.4]])
    frame = load_cells(tmp_path, ["k"])
    with pytest.raises(ValueError, match="no 'score' column"):
        summarize(frame, 0.95, y="score")
    frame["score"] = [0.25, 1.0, 0.5, 0.75]
    row = summarize(frame, 0.95, y="score").iloc[0]
    assert (row["start_score"], row["final_score"], row["seeds_reaching_0.95"]) == (0.375, 0.875, 1)
    assert row["last3_score"] == pytest.approx(0.625)
    assert "final_success" not in row
    with pytest.raises(ValueError, match="measured by 'success_rate' or 'score'"):
        steps_to_target(frame, 0.5, y="return_mean")


def test_missing_cell_empty_csv_and_missing_columns_fail_clearly(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"no run records for 'nope'.*runs@nope"):
        load_cells(tmp_path, ["nope"])
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "empty_s0.csv").write_text("")
    with pytest.raises(ValueError, match=r"empty_s0.csv are empty"):
        load_cells(tmp_path, ["empty"])
    (tmp_path / "header").mkdir()
    (tmp_path / "header" / "header_s0.csv").write_text(",".join(REQUIRED) + "\n")
    with pytest.raises(ValueError, match=r"header_s0.csv have no rows"):
        load_cells(tmp_path, ["header"])
    write_cell(tmp_path, "cols", [[0.1, 0.2]])
    path = tmp_path / "cols" / "cols_s0.csv"
    pd.read_csv(path).drop(columns=["tau", "seed"]).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"cols_s0.csv lack the columns \['seed', 'tau'\]"):
        load_cells(tmp_path, ["cols"])


def test_figure_is_saved_as_png_and_pdf_with_its_stamp(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    write_cell(tmp_path, "a", [[0.1, 0.5], [0.3, 0.7]])
    frame = load_cells(tmp_path, ["a"]).assign(label="a")
    fig, ax = plt.subplots()
    learning_curves(ax, frame)
    stamp(fig, "quick", frame)
    assert "profile: quick | up to 100 env steps per run, 2 seeds per curve" in fig.texts[0].get_text()
    assert budget_label(frame[frame["seed"] == 0]).endswith(", 1 seed per curve")
    paths = save_figure(fig, tmp_path / "figs" / "curve")
    assert [p.name for p in paths] == ["curve.png", "curve.pdf"]
    assert paths[0].read_bytes()[:4] == b"\x89PNG" and paths[1].read_bytes()[:4] == b"%PDF"
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["curve.pdf", "curve.png"]  # no temp files left


def test_write_rows_replaces_its_keys_in_place_and_keeps_the_rest(tmp_path):
    path = tmp_path / "calibration.csv"
    rows = lambda policies, u: pd.DataFrame({"policy": policies, "metric": "distance", "U": u})
    write_rows(path, rows(["lift-gmm", "can-gmm", "square-gmm"], [1.0, 2.0, 3.0]), key=["policy", "metric"])
    table = write_rows(path, rows(["can-gmm", "can-diffusion"], [20.0, 5.0]), key=["policy", "metric"])
    assert table["policy"].tolist() == ["lift-gmm", "can-gmm", "square-gmm", "can-diffusion"]
    assert table["U"].tolist() == [1.0, 20.0, 3.0, 5.0]
    pd.testing.assert_frame_equal(pd.read_csv(path), table, check_dtype=False)
    pd.DataFrame({"name": ["x"]}).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"calibration.csv has no column \['policy', 'metric'\]"):
        write_rows(path, rows(["can-gmm"], [1.0]), key=["policy", "metric"])
    assert pd.read_csv(path)["name"].tolist() == ["x"]  # the foreign table is left as it was


def test_compare_at_the_common_evaluations(tmp_path):
    write_cell(tmp_path, "a", [[0.8, 0.6, 0.9], [0.6, 0.2, 0.5]])  # steps 0, 100, 200
    write_cell(tmp_path, "b", [[0.5, 0.5, 0.5], [0.5, 1.0, 0.0]])
    frame = load_cells(tmp_path, ["b", "a"])
    table = compare_at(frame, [0, 200])  # step 100 left out
    assert table.index.tolist() == ["b", "a"]
    assert table.columns.tolist() == ["seeds", "step 0", "mean at 0, 2e2", "lowest, mean of seeds", "2e2", "2e2 per seed"]
    row = table.loc["a"]
    assert row["seeds"] == 2 and row["step 0"] == pytest.approx(0.7) and row["2e2"] == pytest.approx(0.7)
    assert row["mean at 0, 2e2"] == pytest.approx((0.85 + 0.55) / 2) and row["lowest, mean of seeds"] == pytest.approx(0.65)
    assert row["2e2 per seed"] == "0.90 / 0.50" and table.loc["b", "lowest, mean of seeds"] == pytest.approx(0.25)
    with pytest.raises(ValueError, match=r"cells \['a', 'b'\] have no evaluation at steps \[200\]"):
        compare_at(frame[frame["step"] < 200], [200])
    assert [step_label(s) for s in (0, 5000, 15000, 300000)] == ["0", "5e3", "1.5e4", "3e5"]


def test_a_label_keeps_its_colour_in_every_panel(tmp_path):
    """RPL second in one panel and first in the next is still RPL's colour (Can's panels list different methods)."""
    write_cell(tmp_path, "a", [[0.1, 0.2], [0.2, 0.3]])
    write_cell(tmp_path, "b", [[0.5, 0.6], [0.4, 0.5]])
    write_cell(tmp_path, "c", [[0.7, 0.8], [0.9, 0.8]])
    frame = load_cells(tmp_path, ["a", "b", "c"])
    fig = panel_figure(frame, {"GMM": {"ours": "a", "RPL": "b"}, "diffusion": {"RPL": "c"}}, "smoke")
    colours = [{label: handle.get_color() for handle, label in zip(*ax.get_legend_handles_labels())} for ax in fig.axes]
    assert colours[0]["RPL"] == colours[1]["RPL"] != colours[0]["ours"]
