"""Bad demonstration files and data: one error that names the file, the field and the fix
(table: docs/bad_inputs.md). The files are written here in the real formats, then broken."""

from dataclasses import asdict

import h5py
import numpy as np
import pytest

from uarrl.datasets import load_d4rl, load_robomimic, write_d4rl, write_robomimic
from uarrl.experiments.base_policies import BasePolicySpec, base_training_data, file_sha256
from uarrl.policies import MLPPolicy, train_bc

from helpers import synthetic
from test_kitchen_datasets import synthetic as kitchen_episode


def nan_obs(tmp):
    demos = synthetic("lift", [3, 2])
    demos["obs"][4, 1] = np.nan
    write_robomimic(tmp / "d.hdf5", "lift", demos)


def nan_in_file(tmp):
    write_robomimic(tmp / "d.hdf5", "lift", synthetic("lift", [3, 2]))
    with h5py.File(tmp / "d.hdf5", "a") as f:
        f["data/demo_1/obs/object"][0, 2] = np.inf
    load_robomimic(tmp / "d.hdf5", "lift")


def truncated(tmp):
    write_robomimic(tmp / "d.hdf5", "lift", synthetic("lift", [30, 20]))
    data = (tmp / "d.hdf5").read_bytes()
    (tmp / "d.hdf5").write_bytes(data[:len(data) // 2])  # a download cut short
    load_robomimic(tmp / "d.hdf5", "lift")


def d4rl_nan(tmp):
    episode = kitchen_episode("kitchen-complete", 4, {})
    episode.actions[1, 3] = np.nan
    write_d4rl(tmp / "k.hdf5", "kitchen-complete", [episode])
    load_d4rl(tmp / "k.hdf5", "kitchen-complete")


def bc_nan(tmp):
    obs, actions = np.zeros((8, 2), np.float32), np.zeros((8, 2), np.float32)
    actions[3, 0] = np.nan
    train_bc(MLPPolicy(2, 2, hidden_sizes=(8,)), obs, actions, steps=1, progress=False)


def swapped_dataset(tmp):
    """A base trained on one file, then another valid file put in its place."""
    spec = BasePolicySpec(task="lift", kind="mlp", dataset="ph", steps=1, policy_kwargs={"hidden_sizes": [8]})
    write_robomimic(spec.dataset_path(tmp), "lift", synthetic("lift", [3, 2], seed=0))
    policy = spec.build()
    policy.metadata = {"spec": asdict(spec), "dataset_sha256": file_sha256(spec.dataset_path(tmp))}
    write_robomimic(spec.dataset_path(tmp), "lift", synthetic("lift", [3, 2], seed=1))
    base_training_data(policy, tmp)


CASES = [
    ("write_robomimic with a NaN observation", nan_obs, r"write_robomimic: obs contains NaN or inf \(first at index \(4, 1\)\)"),
    ("load_robomimic of a file holding inf", nan_in_file, r"d.hdf5: demo_1: obs/object contains NaN or inf"),
    ("a truncated robomimic HDF5 file", truncated, r"d.hdf5: cannot (open|read) the robomimic dataset: the HDF5 file is truncated"),
    ("a text file as a robomimic dataset", lambda tmp: (tmp / "t.hdf5").write_text("x") and load_robomimic(tmp / "t.hdf5", "lift"),
     r"t.hdf5 is not an HDF5 file \(expected a robomimic dataset\)"),
    ("a D4RL kitchen file with a NaN action", d4rl_nan, r"k.hdf5: actions contains NaN or inf"),
    ("train_bc on NaN actions", bc_nan, r"train_bc: actions contains NaN or inf \(first at index \(3, 0\)\)"),
    ("another valid dataset swapped in under a trained base", swapped_dataset,
     r"lift_ph.hdf5 is not the dataset this lift mlp base policy was trained on"),
]


@pytest.mark.parametrize("what, call, message", CASES, ids=[c[0] for c in CASES])
def test_a_bad_dataset_is_named(tmp_path, what, call, message):
    with pytest.raises(ValueError, match=message):
        call(tmp_path)


def test_the_training_data_of_an_untouched_dataset_loads(tmp_path):
    spec = BasePolicySpec(task="lift", kind="mlp", dataset="ph", steps=1, policy_kwargs={"hidden_sizes": [8]})
    write_robomimic(spec.dataset_path(tmp_path), "lift", synthetic("lift", [3, 2]))
    policy = spec.build()
    policy.metadata = {"spec": asdict(spec), "dataset_sha256": file_sha256(spec.dataset_path(tmp_path))}
    assert len(base_training_data(policy, tmp_path)["obs"]) == 5
