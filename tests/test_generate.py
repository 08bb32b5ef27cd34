"""Dataset generation: robomimic-shaped files from the scripted operators, in worker processes."""

import h5py
import numpy as np
import pytest

from uarrl.datasets import load_robomimic
from uarrl.datasets.generate import JOB_SIZE, generate, plan
from uarrl.demonstrators import MH_OPERATORS


def test_plan_splits_demos_over_operators_with_disjoint_seeds():
    jobs = plan("can", "mh", 2 * JOB_SIZE * 6 + 3, seed=1)
    per_operator = {}
    for job in jobs:
        per_operator[job.operator.name] = per_operator.get(job.operator.name, 0) + job.num_demos
    assert sorted(per_operator.values()) == [2 * JOB_SIZE] * 3 + [2 * JOB_SIZE + 1] * 3
    attempt_seeds = [set(range(j.seed, j.seed + 10 * j.num_demos)) for j in jobs]
    assert sum(map(len, attempt_seeds)) == len(set().union(*attempt_seeds))
    with pytest.raises(ValueError, match="unknown dataset kind 'expert'"):
        plan("can", "expert", 10)
    with pytest.raises(ValueError, match="at least 6"):
        plan("can", "mh", 5)


def test_same_dataset_whatever_the_number_of_workers(tmp_path):
    one = generate("lift", "ph", 3, tmp_path / "a.hdf5", workers=1, progress=False)
    two = generate("lift", "ph", 3, tmp_path / "b.hdf5", workers=2, progress=False)
    a, b = load_robomimic(tmp_path / "a.hdf5", "lift"), load_robomimic(tmp_path / "b.hdf5", "lift")
    for key in ("obs", "actions", "rewards", "dones", "states"):
        np.testing.assert_array_equal(a[key], b[key])
    assert one["demos"] == two["demos"] == 3
    assert a["rewards"][a["dones"] == 1].min() == 1.0  # every demonstration ends in success


def test_mh_dataset_has_robomimics_filter_keys_and_operators(tmp_path):
    path = tmp_path / "lift_mh.hdf5"
    summary = generate("lift", "mh", 6, path, workers=1, progress=False)  # the pool: the test above
    assert summary["demos"] == 6 and set(summary["attempt_success_rate"]) == {o.name for o in MH_OPERATORS}
    with h5py.File(path) as f:
        masks = sorted(f["mask"])
        operators = [f[f"data/demo_{i}"].attrs["operator"] for i in range(6)]
    assert {"train", "valid", "better", "okay", "worse"} <= set(masks)
    assert sorted(operators) == sorted(o.name for o in MH_OPERATORS)
    for skill in ("better", "okay", "worse"):
        assert len(np.unique(load_robomimic(path, "lift", filter_key=skill)["episode"])) == 2
    train = load_robomimic(path, "lift", filter_key="train")
    valid = load_robomimic(path, "lift", filter_key="valid")
    assert set(train["demo_names"]).isdisjoint(valid["demo_names"])
    assert len(train["demo_names"]) + len(valid["demo_names"]) == 6
