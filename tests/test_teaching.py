"""The 2-D teaching runs of notebook 10: PointGap's play data and drift, the run specs, a tiny seeded run."""

import numpy as np
import pandas as pd
import pytest

from helpers import ROOT, run_notebook
from uarrl.envs import make, make_demonstrations, make_play
from uarrl.experiments.teaching import TeachingSpec, run_spec, specs, uncertainty_map

TINY = dict(num_demos=5, bc_steps=20, total_steps=120, eval_every=60, eval_episodes=2, hidden=8)


def test_play_covers_the_windy_edges_that_the_demonstrations_miss():
    demos = make_demonstrations(20, seed=0)
    play = make_play(40, seed=0, horizon=10)
    windy = lambda obs: np.mean(np.abs(obs[:, 1]) > 0.4)  # noqa: E731
    assert windy(demos["obs"]) < 0.05 and windy(play["obs"]) > 0.3
    assert len(np.unique(play["episode"])) == 40 and len(play["obs"]) <= 400  # kept whether or not they succeed


def test_drift_pushes_the_point_down_where_there_is_no_wind():
    still = np.zeros(2, np.float32)
    for drift, dy in ((0.0, 0.0), (0.03, -0.03)):
        env = make("point-gap", drift=drift)
        env.reset(seed=0)
        env.unwrapped.pos = np.array([-0.5, 0.0], np.float32)
        obs, *_ = env.step(still)
        assert obs[1] == pytest.approx(dy)


def test_specs_cross_settings_with_seeds_and_refuse_bad_ones():
    built = specs({"to 0": {}, "constant": {"schedule": "constant"}}, [0, 1], total_steps=100)
    assert [(s.setting, s.seed, s.schedule, s.total_steps) for s in built] == [
        ("to 0", 0, "exponential", 100), ("to 0", 1, "exponential", 100),
        ("constant", 0, "constant", 100), ("constant", 1, "constant", 100)]
    with pytest.raises(ValueError, match="ensemble variance needs members >= 2"):
        TeachingSpec(metric="ensemble")
    with pytest.raises(ValueError, match="schedule must be one of"):
        TeachingSpec(schedule="linear")
    with pytest.raises(ValueError, match="demo_start_y"):
        TeachingSpec(demo_start_y=0.0)
    with pytest.raises(ValueError, match="needs settings and seeds"):
        specs({"a": {}}, [])


def test_a_seeded_run_gives_the_same_records_twice_and_logs_its_settings():
    spec = TeachingSpec(setting="drift", drift=0.03, metric="ensemble", members=2, play=5, **TINY)
    first, second = run_spec(spec), run_spec(spec)
    pd.testing.assert_frame_equal(first.drop(columns="wall_s"), second.drop(columns="wall_s"))
    assert first["step"].tolist() == [0, 60, 120]
    assert (first["setting"] == "drift").all() and (first["drift"] == 0.03).all() and (first["U"] > 0).all()
    assert first["success_rate"].between(0, 1).all() and first["base_action_fraction"].between(0, 1).all()
    rpl = run_spec(TeachingSpec(setting="rpl", method="rpl", **TINY))
    assert (rpl["base_action_fraction"] == 0).all()  # the residual acts at every step


def test_the_uncertainty_map_is_small_on_the_demonstrations_and_large_far_from_them():
    xs, u, U = uncertainty_map(TeachingSpec(**TINY), resolution=21)
    assert u.shape == (21, 21) and U > 0
    middle, corner = u[10, 2], u[0, 20]  # (x -0.8, y 0): where the demonstrations start; (x 1, y -1)
    assert middle < U < corner


def test_notebook_10_draws_the_threshold_claims_in_the_smoke_profile(tmp_path):
    result = run_notebook("notebooks/10_point_gap_claims.py", ROOT / "params/10_point_gap_claims.yaml",
                          tmp_path / "10.ipynb", ("profile", "smoke"), ("root", tmp_path))
    assert result.returncode == 0, result.stderr[-2000:]
    records = pd.read_csv(tmp_path / "results/smoke/point_gap_claims.csv")
    # five settings (one label shared by both groups runs once), one seed, evaluated at 0, 30, 60
    assert records.groupby("setting")["step"].apply(list).to_dict() == {
        s: [0, 30, 60] for s in ("to 0, decay rate 5000", "to 0.5 U", "constant U", "decay rate 1500", "decay rate 20000")}
    assert (records["drift"] == 0.03).all() and set(records["schedule"]) == {"exponential", "constant"}
    summary = pd.read_csv(tmp_path / "results/smoke/point_gap_claims_summary.csv")
    assert sorted(summary["cell"]) == sorted(records["setting"].unique())
    for name in ("point_gap_drift.png", "point_gap_gates.png", "point_gap_strategies.pdf", "point_gap_decay_rates.png"):
        assert (tmp_path / "figures/smoke" / name).stat().st_size > 5_000
