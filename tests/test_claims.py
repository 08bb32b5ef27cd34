"""The claims table's arithmetic (uarrl.experiments.claims): per-run measures, the bootstrap interval of a
difference, and the outcome and verdict rules, on records written here."""

import numpy as np
import pandas as pd
import pytest

from uarrl.experiments.claims import Comparison, claims_markdown, claims_table, difference, outcome, per_run, verdict


def records(path, group, curves):
    """One CSV of runs: ``curves`` = {seed: [success per evaluation]}, evaluations every 100 steps."""
    rows = [{"run_id": f"{group}_s{seed}", "seed": seed, "setting": group, "step": 100 * i, "success_rate": y,
             "base_action_fraction": 1 - y} for seed, ys in curves.items() for i, y in enumerate(ys)]
    pd.DataFrame(rows).to_csv(path, index=False)


def test_per_run_measures_take_each_run_s_final_last_three_lowest_and_mean_value(tmp_path):
    records(tmp_path / "r.csv", "a", {0: [0.8, 0.2, 0.5], 1: [0.6, 0.6, 0.9]})
    frame = pd.read_csv(tmp_path / "r.csv").sample(frac=1, random_state=0)  # order of rows must not matter
    assert per_run(frame, "final", "success_rate").tolist() == [0.5, 0.9]
    assert per_run(frame, "lowest", "success_rate").tolist() == [0.2, 0.6]
    assert np.allclose(per_run(frame, "mean", "success_rate"), [0.5, 0.7])
    records(tmp_path / "r4.csv", "a", {0: [1.0, 0.2, 0.5, 0.8]})  # the first of four evaluations is left out
    assert np.allclose(per_run(pd.read_csv(tmp_path / "r4.csv"), "last3", "success_rate"), [0.5])
    with pytest.raises(ValueError, match="no column 'score'"):
        per_run(frame, "final", "score")


def test_the_interval_of_a_difference_brackets_it_and_excludes_0_only_for_a_clear_gap():
    high, low = np.array([0.8, 0.9, 0.85, 0.95, 0.8]), np.array([0.1, 0.0, 0.05, 0.2, 0.1])
    point, lo, hi = difference(high, low)
    assert point == pytest.approx(0.77) and 0 < lo < point < hi
    assert outcome(lo, hi, ">") == "holds" and outcome(lo, hi, "<") == "opposite"
    noisy = np.array([0.0, 1.0, 0.0, 1.0, 0.5])
    _, lo, hi = difference(noisy, noisy[::-1] * 0.9)
    assert lo < 0 < hi and outcome(lo, hi, ">") == "not shown"
    assert np.isnan(difference(np.array([0.5]), np.array([0.1]))[1:]).all()
    assert difference(np.full(5, 0.6), np.zeros(5)) == pytest.approx((0.6, 0.6, 0.6))  # no spread: the point
    assert outcome(float("nan"), float("nan"), ">") == "not shown"  # one run a side: no interval, no claim
    assert difference(high, low, seed=3) == difference(high, low, seed=3)  # seeded


def test_a_claim_is_reproduced_when_every_comparison_holds_and_partly_when_some_do():
    assert verdict(["holds", "holds"]) == "reproduced"
    assert verdict(["holds", "not shown"]) == "partly"
    assert verdict(["opposite", "not shown"]) == "not"
    with pytest.raises(ValueError, match="measure must be one of"):
        Comparison("x", {}, {}, measure="best")


def test_the_claims_table_reads_the_records_a_comparison_names(tmp_path):
    records(tmp_path / "quick.csv", "to 0", {s: [0.5, 0.9 + 0.01 * s] for s in range(5)})
    records(tmp_path / "other.csv", "constant", {s: [0.5, 0.3 + 0.02 * s] for s in range(5)})
    claims = {"strategies": {"claim": "to 0 beats constant", "paper": "Fig. 9", "evidence": "teaching task",
                             "comparisons": [
                                 {"label": "success", "a": {"records": "{profile}.csv", "where": {"setting": "to 0"}},
                                  "b": {"records": ["other.csv"], "where": {"setting": "constant"}}},
                                 {"label": "base share", "y": "base_action_fraction", "expect": ">",
                                  "a": {"records": "{profile}.csv"}, "b": {"records": "other.csv"}}]}}
    table = claims_table(tmp_path, claims, "quick")
    assert table["outcome"].tolist() == ["holds", "opposite"] and set(table["verdict"]) == {"partly"}
    assert table["runs"].tolist() == ["5 / 5", "5 / 5"] and table["steps"].tolist() == [100, 100]
    page = claims_markdown(table, claims, "Claims", "a note")
    assert page.count("| success") == 1 and "partly" in page and "+0.58 [" in page
    with pytest.raises(FileNotFoundError, match="no run records match"):
        claims_table(tmp_path, claims, "paper")
    claims["strategies"]["comparisons"][0]["a"]["where"] = {"setting": "to 1"}
    with pytest.raises(ValueError, match="no records of"):
        claims_table(tmp_path, claims, "quick")


def test_the_readme_shows_the_verdicts_of_the_committed_claims_table():
    """The README's claims table is copied from results/quick/claims.csv by hand: its verdicts must follow it."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    committed = pd.read_csv(root / "results" / "quick" / "claims.csv").drop_duplicates("claim")["verdict"].tolist()
    readme = (root / "README.md").read_text()
    table = readme[readme.index("| the paper's claim |"):].split("\n\n")[0].splitlines()[2:]
    assert [row.rstrip(" |").rsplit("|", 1)[1].strip() for row in table] == committed
