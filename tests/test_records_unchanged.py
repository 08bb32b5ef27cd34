"""The numbers a run produces do not move when the code is reorganised: every method's fixed-seed smoke run
gives the records committed in ``tests/data/records/`` (written before a refactor, on CPU).

A change meant to alter the numbers (a new default, another order of floating-point operations) rewrites them:
``UARRL_WRITE_RECORDS=1 python -m pytest tests/test_records_unchanged.py``, and says so in its commit message.
"""

import os

import numpy as np
import pandas as pd
import pytest

from helpers import ROOT, smoke_layout
from uarrl.experiments.runs import RunSpec, run_experiment

RECORDS = ROOT / "tests" / "data" / "records"
SAC = {"learning_starts": 20, "batch_size": 16, "hidden_sizes": [8]}
DPPO = {"ft_denoising_steps": 2, "n_steps": 20, "minibatch_size": 16, "update_epochs": 1, "critic_warmup_updates": 0,
        "critic_hidden_sizes": [8]}
SPECS = {  # run_id -> the spec's fields besides the shared ones below
    "ours": dict(method="ours", sac=SAC),
    "ours-recipe": dict(method="ours", condition="recipe",  # the opt-in parts of the update
                        sac={**SAC, "utd_ratio": 2, "actor_every": 2, "num_critics": 4, "critic_subset": 2, "n_step": 3,
                             "demo_ratio": 0.5, "critic_burn_in": 30, "init_log_std": -2.3, "residual_l2": 0.1}),
    "rpl-residual-critic": dict(method="rpl", condition="residual-critic", sac={**SAC, "critic_input": "residual"}),
    "policy-decorator": dict(method="policy-decorator", H=30, sac={**SAC, "residual_scale": 0.1}),
    "ibrl": dict(method="ibrl", ibrl=SAC),
    "ibrl-rpl": dict(method="ibrl-rpl", ibrl=SAC),
    "dppo": dict(method="dppo", base="lift-diffusion", dppo=DPPO, horizon=15),
}
TIMES = ("wall_s",)  # columns that measure the machine, not the run


@pytest.fixture(scope="module")
def layout(tmp_path_factory):
    return smoke_layout(tmp_path_factory.mktemp("records"))


@pytest.mark.parametrize("name", SPECS)
def test_a_fixed_seed_run_gives_the_committed_records(layout, name):
    fields = {"base": "lift-mlp", "total_steps": 60, "eval_every": 30, "eval_episodes": 1, "horizon": 10, "seed": 3,
              **SPECS[name]}
    frame = run_experiment(RunSpec(**fields), layout, device="cpu", progress=False)
    frame = frame.drop(columns=[c for c in TIMES if c in frame])
    path = RECORDS / f"{name}.csv"
    if os.environ.get("UARRL_WRITE_RECORDS"):
        path.parent.mkdir(parents=True, exist_ok=True)
        frame.to_csv(path, index=False, float_format="%.9g")
    expected = pd.read_csv(path)
    frame = pd.read_csv(pd.io.common.StringIO(frame.to_csv(index=False, float_format="%.9g")))  # as written
    assert list(frame.columns) == list(expected.columns), f"{name}: the records' columns changed"
    assert len(frame) == len(expected) and len(frame) >= 2
    numbers = expected.select_dtypes("number").columns
    assert frame[numbers].notna().to_numpy().sum() > len(frame) * 3  # the records say something
    for column in numbers:
        np.testing.assert_allclose(frame[column], expected[column], rtol=1e-5, atol=1e-7, equal_nan=True,
                                   err_msg=f"{name}: column {column} moved")
    others = [c for c in expected.columns if c not in numbers]
    pd.testing.assert_frame_equal(frame[others].astype(str), expected[others].astype(str))
