import json
import re

import h5py
import numpy as np
import pytest

from uarrl.datasets import load_robomimic, write_robomimic
from uarrl.envs.manipulation import TASKS, obs_dim, obs_layout

from helpers import synthetic

FIELDS = ("obs", "next_obs", "actions", "rewards", "dones", "episode", "states")


def assert_same(loaded, demos, rows=slice(None)):
    for key in FIELDS:
        if key in demos and key != "episode":
            np.testing.assert_array_equal(loaded[key], demos[key][rows], err_msg=key)
            assert loaded[key].dtype == demos[key].dtype, key


@pytest.mark.parametrize("task", sorted(TASKS))
def test_round_trip_gives_identical_arrays(tmp_path, task):
    demos = synthetic(task, [5, 3, 7])
    path = tmp_path / f"{task}.hdf5"
    write_robomimic(path, task, demos, extra_attrs={"note": "synthetic"},
                    demo_attrs={"operator": ["ann", "bob", "ann"]})
    loaded = load_robomimic(path, task)
    assert_same(loaded, demos)
    np.testing.assert_array_equal(loaded["episode"], demos["episode"])
    assert loaded["demo_names"].tolist() == ["demo_0", "demo_1", "demo_2"]
    with h5py.File(path) as f:  # robomimic's layout
        assert f["data"].attrs["total"] == 15 and f["data"].attrs["note"] == "synthetic"
        assert json.loads(f["data"].attrs["env_args"])["env_name"] == TASKS[task].env_name
        demo = f["data/demo_2"]
        assert demo.attrs["num_samples"] == 7 and demo.attrs["operator"] == "ann"
        assert {k: demo[f"next_obs/{k}"].shape for k, _ in obs_layout(task)} == {k: (7, n) for k, n in obs_layout(task)}
        assert demo["dones"][()].tolist() == [0] * 6 + [1]


def test_round_trip_without_states(tmp_path):
    demos = synthetic("lift", [4, 2], states=False)
    write_robomimic(tmp_path / "d.hdf5", "lift", demos)
    loaded = load_robomimic(tmp_path / "d.hdf5", "lift")
    assert "states" not in loaded
    assert_same(loaded, demos)


def test_demos_load_in_numeric_order(tmp_path):
    demos = synthetic("lift", [2] * 12)
    write_robomimic(tmp_path / "d.hdf5", "lift", demos)
    with h5py.File(tmp_path / "d.hdf5") as f:
        assert list(f["data"])[:3] == ["demo_0", "demo_1", "demo_10"]  # h5py's order is by name
    loaded = load_robomimic(tmp_path / "d.hdf5", "lift")
    assert loaded["demo_names"].tolist() == [f"demo_{i}" for i in range(12)]
    np.testing.assert_array_equal(loaded["actions"][:, 0], np.repeat(np.arange(12), 2))


def test_filter_keys_select_the_listed_demos(tmp_path):
    demos = synthetic("can", [2, 3, 4, 1] * 3)
    path = tmp_path / "d.hdf5"
    write_robomimic(path, "can", demos, masks={"train": [10, 0, 2], "valid": [1], "okay": []})
    with h5py.File(path) as f:
        assert f["mask/train"][()].tolist() == [b"demo_10", b"demo_0", b"demo_2"]
    loaded = load_robomimic(path, "can", filter_key="train")
    assert loaded["demo_names"].tolist() == ["demo_0", "demo_2", "demo_10"]
    assert_same(loaded, demos, np.isin(demos["episode"], [0, 2, 10]))
    np.testing.assert_array_equal(loaded["episode"], np.repeat([0, 1, 2], [2, 4, 4]))
    assert load_robomimic(path, "can", filter_key="valid")["demo_names"].tolist() == ["demo_1"]


def test_loads_a_file_in_robomimic_own_layout(tmp_path):
    """A Can file as robomimic ships it: float64, extra obs keys, integer dones, byte masks."""
    rng = np.random.default_rng(1)
    path, expected = tmp_path / "can_ph_low_dim.hdf5", {k: [] for k in FIELDS}
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["env_args"] = json.dumps({"env_name": "PickPlaceCan", "type": 1,
                                             "env_kwargs": {"robots": ["Panda"], "control_freq": 20}})
        for i, length in ((10, 3), (2, 4), (0, 2)):  # written out of order
            demo = data.create_group(f"demo_{i}")
            demo.attrs["num_samples"] = length
            demo.attrs["model_file"] = "<mujoco/>"
            for field in ("obs", "next_obs"):
                pos, quat, rel_pos, rel_quat, eef_pos, eef_quat, grip = (
                    rng.normal(size=(length, n)) for n in (3, 4, 3, 4, 3, 4, 2))
                group = demo.create_group(field)
                group["object"] = np.concatenate([pos, quat, rel_pos, rel_quat], axis=1)
                group["robot0_eef_pos"], group["robot0_eef_quat"] = eef_pos, eef_quat
                group["robot0_gripper_qpos"] = grip
                group["robot0_joint_pos"] = rng.normal(size=(length, 7))  # ignored
                group["robot0_eef_vel_lin"] = rng.normal(size=(length, 3))
                expected[field].append(np.concatenate([pos, quat, rel_pos, rel_quat, eef_pos, eef_quat, grip], axis=1))
            demo["actions"] = rng.uniform(-1, 1, (length, 7))
            demo["rewards"] = np.eye(length)[-1]
            demo["dones"] = np.eye(length, dtype=np.int64)[-1]
            demo["states"] = rng.normal(size=(length, 71))
            for key in ("actions", "rewards", "dones", "states"):
                expected[key].append(demo[key][()])
        data.attrs["total"] = 9
        f["mask/train"] = np.array([b"demo_0", b"demo_10"])
        f["mask/valid"] = np.array([b"demo_2"])

    order = [2, 1, 0]  # demo_0, demo_2, demo_10
    loaded = load_robomimic(path, "can")
    assert loaded["demo_names"].tolist() == ["demo_0", "demo_2", "demo_10"]
    for key in ("obs", "next_obs", "actions", "rewards", "dones"):
        want = np.concatenate([expected[key][j] for j in order]).astype(np.float32)
        np.testing.assert_array_equal(loaded[key], want, err_msg=key)
        assert loaded[key].dtype == np.float32
    np.testing.assert_array_equal(loaded["states"], np.concatenate([expected["states"][j] for j in order]))
    np.testing.assert_array_equal(loaded["episode"], [0, 0, 1, 1, 1, 1, 2, 2, 2])
    assert load_robomimic(path, "can", "train")["demo_names"].tolist() == ["demo_0", "demo_10"]


def edit(path, fn):
    with h5py.File(path, "a") as f:
        fn(f)


def replace(key, value):
    def fn(f):
        del f[key]
        f[key] = value
    return fn


def claim_lift(f):
    f["data"].attrs["env_args"] = json.dumps({"env_name": "Lift", "type": 1})


def fresh_file(p):
    p.unlink()
    h5py.File(p, "w").close()


# case: (task written, edit of the written file, task loaded, filter key, expected message)
BAD_FILES = {
    "not hdf5": ("lift", lambda p: p.write_text("obs,actions\n1,2\n"), "lift", None, "is not an HDF5 file"),
    "no data group": ("lift", fresh_file, "lift", None, "has no 'data' group"),
    "no demos": ("lift", lambda p: edit(p, lambda f: [f["data"].pop(k) for k in list(f["data"])]), "lift", None,
                 "holds no demos"),
    "missing obs key": ("lift", lambda p: edit(p, lambda f: f.pop("data/demo_1/next_obs/robot0_eef_quat")),
                        "lift", None, "demo_1 has no next_obs/robot0_eef_quat"),
    "object dims of another task": ("can", lambda p: edit(p, claim_lift), "lift", None,
                                    r"demo_0/obs/object has shape \(3, 14\); lift expects 10 object dims; it fits can/square"),
    "env of another task": ("lift", None, "can", None,
                            r"holds a Lift dataset \(uarrl task 'lift'\), not can \(PickPlaceCan\)"),
    "unknown filter key": ("lift", None, "lift", "test", r"no filter key 'test'; available: \['train', 'valid'\]"),
    "mask naming a missing demo": ("lift", lambda p: edit(p, replace("mask/valid", np.array([b"demo_9"]))),
                                   "lift", "valid", r"mask/valid lists demos not in data: \['demo_9'\]"),
    "actions not 7-D": ("lift", lambda p: edit(p, replace("data/demo_0/actions", np.zeros((3, 8)))), "lift", None,
                        r"demo_0/actions has shape \(3, 8\); uarrl needs 7-D actions"),
    "inconsistent lengths": ("lift", lambda p: edit(p, replace("data/demo_1/rewards", np.zeros(2))), "lift", None,
                             "demo_1 has inconsistent lengths .*'rewards': 2"),
    "states in some demos only": ("lift", lambda p: edit(p, lambda f: f.pop("data/demo_0/states")), "lift", None,
                                  r"demos disagree on states: demo_0 has no states, demo_1 has \(32,\)"),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_bad_files_raise_one_clear_error(tmp_path, case):
    written, how, task, filter_key, message = BAD_FILES[case]
    path = tmp_path / "bad.hdf5"
    write_robomimic(path, written, synthetic(written, [3, 4]), masks={"train": [0], "valid": [1]})
    if how:
        how(path)
    with pytest.raises(ValueError, match=message) as err:
        load_robomimic(path, task, filter_key)
    assert str(path) in str(err.value)


def test_missing_file_raises(tmp_path):
    with pytest.raises(FileNotFoundError, match=re.escape(f"robomimic dataset not found: {tmp_path / 'nope.hdf5'}")):
        load_robomimic(tmp_path / "nope.hdf5", "lift")


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("next_obs"), r"demos lacks \['next_obs'\]"),
    (lambda d: d.update(obs=d["obs"][:, :19]), r"obs has shape \(7, 19\), expected \(7, 23\) for can"),
    (lambda d: d.update(episode=d["episode"][::-1].copy()), "episode must number demos 0, 1, 2"),
    (lambda d: d["dones"].__setitem__(0, 0.5), "dones must be 0 or 1"),
])
def test_bad_demos_are_refused(tmp_path, change, message):
    demos = synthetic("can", [3, 4])
    change(demos)
    with pytest.raises(ValueError, match=message):
        write_robomimic(tmp_path / "d.hdf5", "can", demos)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("kwargs, message", [
    (dict(masks={"train": [0, 2]}), r"masks\['train'\] must hold demo indices in \[0, 2\)"),
    (dict(extra_attrs={"total": 3}), "'total' is written by write_robomimic itself"),
    (dict(demo_attrs={"operator": ["ann"]}), r"demo_attrs\['operator'\] needs one value per demo \(2\), got 1"),
])
def test_bad_metadata_is_refused(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        write_robomimic(tmp_path / "d.hdf5", "lift", synthetic("lift", [3, 4]), **kwargs)


def test_unknown_task_raises(tmp_path):
    with pytest.raises(ValueError, match=r"unknown robomimic task 'stack'; available: \['can', 'lift', 'square'\]"):
        load_robomimic(tmp_path / "d.hdf5", "stack")


def test_failed_write_leaves_no_partial_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    path = tmp_path / "lift.hdf5"
    old = synthetic("lift", [3, 4], seed=0)
    write_robomimic(path, "lift", old)
    before = path.read_bytes()

    calls, create = [0], h5py.Group.create_dataset

    def failing_create(self, *args, **kwargs):  # a lift demo has 12 datasets: fail in the second
        calls[0] += 1
        if calls[0] > 15:
            raise OSError("disk full")
        return create(self, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", failing_create)
    for target in (path, tmp_path / "new.hdf5"):  # over an old dataset, and to a new path
        calls[0] = 0
        with pytest.raises(OSError, match="disk full"):
            write_robomimic(target, "lift", synthetic("lift", [5, 5], seed=1))
        assert calls[0] == 16  # it did fail midway
    monkeypatch.undo()

    assert [p.name for p in tmp_path.iterdir()] == ["lift.hdf5"]
    assert path.read_bytes() == before
    assert_same(load_robomimic(path, "lift"), old)
