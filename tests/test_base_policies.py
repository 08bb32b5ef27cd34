import numpy as np
import pytest
import torch

from helpers import synthetic
from uarrl.datasets import load_kitchen, write_robomimic
from uarrl.datasets.generate_kitchen import generate_kitchen
from uarrl.envs.kitchen import normalized_score
from uarrl.episodes import rollouts
from uarrl.experiments.base_policies import (BasePolicySpec, file_sha256, held_out_demos, load_training_data,
                                             select_demos, train_base_policy)
from uarrl.policies import Ensemble, GMMRNNPolicy, MLPPolicy, load_policy

SMALL = {"gmm": {"hidden_size": 16, "num_layers": 1, "seq_len": 4}, "mlp": {"hidden_sizes": [16]},
         "diffusion": {"hidden_sizes": [16, 16]}}


@pytest.fixture
def data_dir(tmp_path):
    demos = synthetic("lift", [12, 15, 10, 14, 11], seed=0)
    demos["actions"] = np.tanh(demos["actions"])
    write_robomimic(tmp_path / "lift_mh.hdf5", "lift", demos, masks={"worse": [1, 3]})
    return tmp_path


@pytest.mark.parametrize("kind", ["gmm", "mlp", "diffusion"])
def test_trained_policy_saves_its_metadata_and_round_trips(kind, data_dir, tmp_path):
    spec = BasePolicySpec(task="lift", kind=kind, dataset="mh", steps=5, num_demos=3, policy_kwargs=SMALL[kind],
                          batch_size=8)
    policy, losses = train_base_policy(spec, data_dir, device="cpu", progress=False)
    assert len(losses) == 5 and np.isfinite(losses).all()
    meta = policy.metadata
    assert meta["dataset_sha256"] == file_sha256(data_dir / "lift_mh.hdf5")
    assert (meta["demos"], meta["task"], meta["spec"]["kind"]) == (3, "lift", kind)
    policy.save(tmp_path / "p.pt", **meta)
    loaded = load_policy(tmp_path / "p.pt", task="lift")
    assert loaded.metadata["spec"] == meta["spec"]
    obs = np.random.default_rng(0).normal(size=(4, 19)).astype(np.float32)
    torch.manual_seed(1)
    policy.reset()
    a = policy.act(obs)
    torch.manual_seed(1)
    loaded.reset()
    np.testing.assert_array_equal(a, loaded.act(obs))
    with pytest.raises(ValueError, match="task='lift', expected 'can'"):
        load_policy(tmp_path / "p.pt", task="can")


def test_filter_key_and_ensemble(data_dir):
    spec = BasePolicySpec(task="lift", kind="mlp", dataset="mh", steps=3, filter_key="worse", ensemble=3,
                          policy_kwargs=SMALL["mlp"])
    policy, _ = train_base_policy(spec, data_dir, device="cpu", progress=False)
    assert isinstance(policy, Ensemble) and len(policy.members) == 3
    assert all(isinstance(m, MLPPolicy) for m in policy.members)
    assert policy.metadata["demos"] == 2 and policy.metadata["samples"] == 15 + 14
    w0, w1 = (m.net[0].weight for m in policy.members[:2])
    assert not np.allclose(w0.detach(), w1.detach())  # independently seeded members


def test_select_demos_is_a_seeded_renumbered_subset():
    data = synthetic("lift", [3, 4, 5, 6, 7], seed=0)
    data["demo_names"] = [f"demo_{i}" for i in range(5)]
    a, b, c = select_demos(data, 3, seed=0), select_demos(data, 3, seed=0), select_demos(data, 3, seed=1)
    np.testing.assert_array_equal(a["obs"], b["obs"])
    assert sorted(np.unique(a["episode"])) == [0, 1, 2]
    assert np.all(np.diff(a["episode"]) >= 0)
    kept = [int(n.split("_")[1]) for n in a["demo_names"]]
    assert len(a["obs"]) == sum([3, 4, 5, 6, 7][i] for i in kept)
    assert a["demo_names"] != c["demo_names"] or not np.array_equal(a["obs"], c["obs"])
    assert select_demos(data, None, seed=0) is data
    with pytest.raises(ValueError, match="asked for 9 demonstrations but the dataset has 5"):
        select_demos(data, 9, seed=0)


@pytest.mark.parametrize("params, message", [
    ({"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 10, "stepz": 3}, r"unknown settings \['stepz'\]"),
    ({"task": "lift", "kind": "vae", "dataset": "mh", "steps": 10}, "unknown kind 'vae'"),
    ({"task": "lift", "kind": "gmm", "dataset": "xx", "steps": 10}, "lift trains on dataset 'ph' or 'mh', got 'xx'"),
    ({"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 0}, "steps must be an integer >= 1"),
    ({"task": "lift", "kind": "gmm", "dataset": "mh"}, "steps"),
    ({"task": "mars", "kind": "gmm", "dataset": "mh", "steps": 1}, "unknown task 'mars'"),
    ({"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 1, "lr_min": -1e-4}, "lr_min must be null or a number >= 0"),
    ({"task": "lift", "kind": "gmm", "dataset": "mh", "steps": 1, "lr": "fast"}, "lr must be null or a number > 0"),
    ("gmm", "expected a mapping"),
])
def test_bad_specs_fail_with_one_clear_error(params, message):
    with pytest.raises(ValueError, match=message):
        BasePolicySpec.from_params("lift-gmm", params)


def test_missing_dataset_names_the_file(tmp_path):
    spec = BasePolicySpec(task="lift", kind="gmm", dataset="ph", steps=1)
    with pytest.raises(FileNotFoundError, match="lift_ph.hdf5"):
        train_base_policy(spec, tmp_path, progress=False)


def test_gmm_spec_builds_the_robomimic_sizes_by_default():
    policy = BasePolicySpec(task="can", kind="gmm", dataset="mh", steps=1).build()
    assert isinstance(policy, GMMRNNPolicy)
    assert (policy.hidden_size, policy.num_layers, policy.seq_len, policy.num_modes) == (400, 2, 10, 5)
    assert policy.obs_dim == 23


@pytest.mark.parametrize("fields, message", [
    ({"task": "kitchen-complete", "dataset": "mh"}, "kitchen-complete trains on dataset 'complete', got 'mh'"),
    ({"task": "kitchen-mixed", "dataset": "partial"}, "kitchen-mixed trains on dataset 'mixed', got 'partial'"),
    ({"task": "lift", "dataset": "complete"}, "lift trains on dataset 'ph' or 'mh', got 'complete'"),
    ({"task": "kitchen-partial", "dataset": "partial", "filter_key": "train"}, "kitchen datasets have no filter keys"),
    ({"task": "kitchen", "dataset": "complete"}, "unknown task 'kitchen'"),
])
def test_kitchen_specs_are_checked(fields, message):
    with pytest.raises(ValueError, match=message):
        BasePolicySpec(**{"kind": "diffusion", "steps": 1, **fields})


def test_kitchen_spec_names_its_file_and_dims(tmp_path):
    spec = BasePolicySpec(task="kitchen-partial", kind="diffusion", dataset="partial", steps=1, ensemble=2,
                          policy_kwargs=SMALL["diffusion"])
    assert spec.dataset_path(tmp_path) == tmp_path / "kitchen_partial.hdf5"
    policy = spec.build()
    assert isinstance(policy, Ensemble) and (policy.obs_dim, policy.act_dim) == (60, 9)


def test_kitchen_diffusion_trains_on_its_d4rl_file_and_plays(tmp_path):
    generate_kitchen("complete", 2, tmp_path / "kitchen_complete.hdf5", workers=1, progress=False)
    spec = BasePolicySpec(task="kitchen-complete", kind="diffusion", dataset="complete", steps=5, num_demos=1,
                          ensemble=2, batch_size=16, policy_kwargs={**SMALL["diffusion"], "denoising_steps": 4})
    policy, losses = train_base_policy(spec, tmp_path, device="cpu", progress=False)
    assert len(losses) == 5 and np.isfinite(losses).all()
    assert policy.metadata["demos"] == 1 and policy.metadata["task"] == "kitchen-complete"
    train = load_training_data(spec, tmp_path)
    assert len(train["demo_names"]) == 1 and train["obs"].shape[1] == 60
    assert policy.metadata["samples"] == len(train["obs"])
    held_out = held_out_demos(spec, tmp_path)  # the episode it did not train on
    full = load_kitchen(tmp_path / "kitchen_complete.hdf5", "kitchen-complete")
    assert len(held_out) == 1 and len(held_out[0]) + len(train["obs"]) == len(full["obs"])
    records = rollouts("kitchen-complete", policy, episodes=1, workers=1, progress=False)
    score = normalized_score("kitchen-complete", [r["return"] for r in records])
    assert records[0]["steps"] == 280 and not records[0]["success"]  # 5 BC steps solve nothing
    assert score.tolist() == [records[0]["return"] / 4] and 0.0 <= score[0] <= 1.0
