import json

import h5py
import numpy as np
import pytest

from uarrl.datasets import load_d4rl, load_kitchen, load_minari, write_d4rl, write_minari
from uarrl.datasets.generate_kitchen import MAX_PLAN, SCRIPTED, generate_kitchen, plan_episode, plan_jobs
from uarrl.datasets.kitchen import Episode
from uarrl.envs.kitchen import ELEMENT_GOALS, ELEMENT_INDICES, TASK_ELEMENTS, goal_vector


def synthetic(task, T, done_at, terminated=False, seed=0):
    """An episode of ``task`` whose sub-tasks ``done_at`` reach their goal at the given steps
    (observation index); positions elsewhere are random but far from every goal."""
    rng = np.random.default_rng(seed)
    qpos = rng.uniform(0.5, 1.0, (T + 1, 30)) + 2.0  # nothing near a goal
    for element, step in done_at.items():
        qpos[step:, list(ELEMENT_INDICES[element])] = ELEMENT_GOALS[element]
    goal = goal_vector(TASK_ELEMENTS[task.split("-")[1]])
    obs = np.concatenate([qpos, np.tile(goal, (T + 1, 1))], axis=1).astype(np.float32)
    states = np.concatenate([qpos, rng.normal(size=(T + 1, 29))], axis=1)
    return Episode(obs, rng.uniform(-1, 1, (T, 9)).astype(np.float32), states, terminated, not terminated, seed)


def expected(episodes, task):
    """The transitions the loaders must return: env rewards at first completion, done at success."""
    targets = TASK_ELEMENTS[task.split("-")[1]]
    rows = {k: [] for k in ("obs", "next_obs", "actions", "rewards", "dones", "episode")}
    for i, e in enumerate(episodes):
        seen = set()
        for t in range(len(e.actions)):
            now = {el for el in targets if np.allclose(e.obs[t + 1, list(ELEMENT_INDICES[el])], ELEMENT_GOALS[el])}
            rows["rewards"].append(len(now - seen))
            seen |= now
            rows["dones"].append(float(seen == set(targets)))
            for key, value in (("obs", e.obs[t]), ("next_obs", e.obs[t + 1]), ("actions", e.actions[t]),
                               ("episode", i)):
                rows[key].append(value)
    return {k: np.array(v) for k, v in rows.items()}


@pytest.fixture
def episodes():
    return [synthetic("kitchen-complete", 6, {"microwave": 2, "kettle": 4}),
            synthetic("kitchen-complete", 5, {"microwave": 1, "kettle": 2, "light switch": 3, "slide cabinet": 5},
                      terminated=True, seed=1),
            synthetic("kitchen-complete", 3, {}, seed=2)]


def assert_transitions(loaded, want):
    for key, value in want.items():
        np.testing.assert_allclose(loaded[key], value, err_msg=key)
    assert loaded["obs"].dtype == np.float32 and loaded["rewards"].dtype == np.float32


def test_d4rl_round_trip_and_layout(tmp_path, episodes):
    path = tmp_path / "kitchen.hdf5"
    write_d4rl(path, "kitchen-complete", episodes)
    loaded = load_d4rl(path, "kitchen-complete")
    assert_transitions(loaded, expected(episodes, "kitchen-complete"))
    assert loaded["rewards"].tolist() == [0, 1, 0, 1, 0, 0] + [1, 1, 1, 0, 1] + [0, 0, 0]
    assert loaded["dones"].tolist() == [0] * 10 + [1] + [0] * 3
    np.testing.assert_allclose(loaded["states"], np.concatenate([e.states[:-1] for e in episodes]))
    with h5py.File(path) as f:  # D4RL's keys; its reward counts the sub-tasks done in each observation
        assert {"observations", "actions", "rewards", "terminals", "timeouts"} <= set(f)
        assert f["observations"].shape == (14, 60) and f["infos/qpos"].shape == (14, 30)
        assert f["rewards"][:6].tolist() == [0, 0, 1, 1, 2, 2]
        assert np.flatnonzero(f["terminals"][()]).tolist() == [10]
        assert np.flatnonzero(f["timeouts"][()]).tolist() == [5, 13]
    assert_transitions(load_kitchen(path, "kitchen-complete"), expected(episodes, "kitchen-complete"))


def test_minari_round_trip_and_layout(tmp_path, episodes):
    write_minari(tmp_path / "complete", "kitchen-complete", episodes)
    want = expected(episodes, "kitchen-complete")
    for path in (tmp_path / "complete", tmp_path / "complete" / "data" / "main_data.hdf5"):
        assert_transitions(load_minari(path, "kitchen-complete"), want)
        assert_transitions(load_kitchen(path, "kitchen-complete"), want)
    metadata = json.loads((tmp_path / "complete" / "data" / "metadata.json").read_text())
    assert metadata["total_episodes"] == 3 and metadata["total_steps"] == 14 and metadata["data_format"] == "hdf5"
    assert json.loads(metadata["observation_space"])["subspaces"]["observation"]["shape"] == [59]
    assert json.loads(metadata["env_spec"])["id"] == "FrankaKitchen-v1"
    with h5py.File(tmp_path / "complete" / "data" / "main_data.hdf5") as f:
        episode = f["episode_1"]
        assert episode.attrs["total_steps"] == 5 and episode.attrs["seed"] == 1
        assert episode["observations/observation"].shape == (6, 59) and episode["actions"].shape == (5, 9)
        assert episode["terminations"][()].tolist() == [False] * 4 + [True]
        assert not episode["truncations"][()].any() and f["episode_0/truncations"][()][-1]
        assert episode["rewards"][()].tolist() == [1, 2, 3, 3, 4]  # Minari's kitchen reward: sub-tasks done
        np.testing.assert_allclose(episode["observations/desired_goal/microwave"][()], -0.75)
        # FrankaKitchen-v1's observation: robot qpos, robot qvel, object qpos, object qvel
        e = episodes[1]
        np.testing.assert_allclose(episode["observations/observation"][:, :9], e.obs[:, :9])
        np.testing.assert_allclose(episode["observations/observation"][:, 9:18], e.states[:, 30:39])
        np.testing.assert_allclose(episode["observations/observation"][:, 18:39], e.obs[:, 9:30])


def test_mixed_targets_their_own_goal(tmp_path):
    episode = synthetic("kitchen-mixed", 4, {"bottom burner": 1, "slide cabinet": 2})
    write_d4rl(tmp_path / "mixed.hdf5", "kitchen-mixed", [episode])
    loaded = load_d4rl(tmp_path / "mixed.hdf5", "kitchen-mixed")
    assert loaded["rewards"].tolist() == [1, 0, 0, 0]  # the slide cabinet is no target of mixed
    with pytest.raises(ValueError, match=r"bottom burner.*kitchen-mixed.*not kitchen-complete"):
        load_d4rl(tmp_path / "mixed.hdf5", "kitchen-complete")


def test_loads_a_file_in_d4rls_own_layout(tmp_path):
    """As D4RL's kitchen files are: no next observations, every demo's end terminal, float32."""
    demos = [synthetic("kitchen-partial", 5, {"microwave": 2}), synthetic("kitchen-partial", 4, {"kettle": 3}, seed=1)]
    path = tmp_path / "kitchen_microwave_kettle_light_slider-v0.hdf5"
    with h5py.File(path, "w") as f:
        f["observations"] = np.concatenate([d.obs[:-1] for d in demos])
        f["actions"] = np.concatenate([d.actions for d in demos])
        f["rewards"] = np.zeros((9, 1), np.float32)  # d4rl takes (N, 1) too
        f["terminals"] = np.isin(np.arange(9), [4, 8]).astype(np.float32)
    loaded = load_d4rl(path, "kitchen-partial")
    # an episode's last row has no next observation in such a file: it is dropped
    np.testing.assert_array_equal(loaded["episode"], [0] * 4 + [1] * 3)
    np.testing.assert_array_equal(loaded["obs"], np.concatenate([demos[0].obs[:4], demos[1].obs[:3]]))
    np.testing.assert_array_equal(loaded["next_obs"], np.concatenate([demos[0].obs[1:5], demos[1].obs[1:4]]))
    assert loaded["rewards"].tolist() == [0, 1, 0, 0] + [0, 0, 1] and not loaded["dones"].any()
    assert "states" not in loaded


def write_hdf5(path, tree):
    with h5py.File(path, "w") as f:
        for key, value in tree.items():
            f[key] = value


@pytest.mark.parametrize("case, message", [
    ("text", "not an HDF5 file"),
    ("robomimic", "robomimic"),
    ("minari_as_d4rl", "a Minari file"),
    ("raw_obs", "FrankaKitchen-v1's raw observation"),
    ("actions", r"actions has shape \(3, 7\)"),
    ("no_goal", "not a kitchen goal"),
])
def test_bad_d4rl_files_raise_one_clear_error(tmp_path, episodes, case, message):
    path = tmp_path / "bad.hdf5"
    good = {"observations": np.concatenate([e.obs[:-1] for e in episodes])[:3], "actions": np.zeros((3, 9)),
            "rewards": np.zeros(3), "terminals": np.zeros(3)}
    if case == "text":
        path.write_text("not hdf5")
    elif case == "robomimic":
        write_hdf5(path, {"data/demo_0/actions": np.zeros((3, 7))})
    elif case == "minari_as_d4rl":
        write_minari(tmp_path / "m", "kitchen-complete", episodes)
        path = tmp_path / "m" / "data" / "main_data.hdf5"
    else:
        bad = dict(good)
        if case == "raw_obs":
            bad["observations"] = np.zeros((3, 59))
        elif case == "actions":
            bad["actions"] = np.zeros((3, 7))
        else:
            bad["observations"] = np.zeros((3, 60))
        write_hdf5(path, bad)
    with pytest.raises(ValueError, match=message):
        load_d4rl(path, "kitchen-complete")


def test_bad_minari_files_raise_one_clear_error(tmp_path, episodes):
    write_d4rl(tmp_path / "d4rl.hdf5", "kitchen-complete", episodes)
    with pytest.raises(ValueError, match="no episode_<i> groups.*D4RL file"):
        load_minari(tmp_path / "d4rl.hdf5", "kitchen-complete")
    write_hdf5(tmp_path / "m.hdf5", {"episode_0/actions": np.zeros((3, 9)),
                                     "episode_0/observations/observation": np.zeros((4, 30)),
                                     "episode_0/observations/desired_goal/microwave": np.zeros((4, 1))})
    with pytest.raises(ValueError, match=r"observation has shape \(4, 30\), expected \(4, 59\)"):
        load_minari(tmp_path / "m.hdf5", "kitchen-complete")
    write_hdf5(tmp_path / "f.hdf5", {"episode_0/actions": np.zeros((3, 9)),
                                     "episode_0/observations": np.zeros((3, 60))})
    with pytest.raises(ValueError, match=r"observations has shape \(3, 60\), expected \(4, 60\)"):
        load_minari(tmp_path / "f.hdf5", "kitchen-complete")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="main_data.hdf5"):
        load_minari(tmp_path / "empty", "kitchen-complete")


def test_missing_paths_and_unknown_tasks(tmp_path, episodes):
    for load in (load_d4rl, load_minari, load_kitchen):
        with pytest.raises(FileNotFoundError):
            load(tmp_path / "nothing.hdf5", "kitchen-complete")
    with pytest.raises(ValueError, match="unknown kitchen task"):
        write_d4rl(tmp_path / "x.hdf5", "kitchen-hinge", episodes)
    with pytest.raises(ValueError, match="goal"):  # mixed episodes written as complete
        write_d4rl(tmp_path / "x.hdf5", "kitchen-complete", [synthetic("kitchen-mixed", 3, {})])
    with pytest.raises(ValueError, match=r"obs has shape \(4, 60\), expected \(5, 60\)"):
        Episode(np.zeros((4, 60)), np.zeros((4, 9)), np.zeros((4, 59)), False, True)


def test_episode_plans_follow_d4rls_datasets():
    rng = np.random.default_rng(0)
    assert plan_episode("complete", rng) == TASK_ELEMENTS["complete"]
    mixed = [plan_episode("mixed", rng) for _ in range(300)]
    assert all(2 <= len(p) <= MAX_PLAN and len(set(p)) == len(p) and set(p) <= set(SCRIPTED) for p in mixed)
    assert not any(set(TASK_ELEMENTS["mixed"]) <= set(p) for p in mixed)  # none can solve mixed
    assert len(set(mixed)) > 50  # undirected: many orders and subsets
    partial = [plan_episode("partial", rng, full_share=0.3) for _ in range(1000)]
    share = np.mean([p == TASK_ELEMENTS["partial"] for p in partial])
    assert 0.25 < share < 0.4
    with pytest.raises(ValueError, match="unknown kitchen dataset kind"):
        plan_episode("undirected", rng)


def test_jobs_use_disjoint_seeds():
    for kind in ("complete", "mixed"):
        jobs = plan_jobs(kind, 25, seed=3)
        assert [j.count for j in jobs] == [10, 10, 5]
        stride = jobs[1].first - jobs[0].first
        assert stride >= jobs[0].count * (10 if kind == "complete" else 1)
    with pytest.raises(ValueError, match="at least one episode"):
        plan_jobs("mixed", 0)


def test_generated_complete_dataset_is_positive_and_reproducible(tmp_path):
    summary = generate_kitchen("complete", 1, tmp_path / "a.hdf5", workers=1, progress=False)
    assert summary["episodes"] == 1 and summary["success_rate"] == 1.0 and summary["mean_score"] == 1.0
    data = load_d4rl(tmp_path / "a.hdf5", "kitchen-complete")
    assert data["rewards"].sum() == 4 and data["dones"][-1] == 1 and data["dones"][:-1].sum() == 0
    assert len(data["obs"]) == summary["steps"] < 280
    generate_kitchen("complete", 1, tmp_path / "b", layout="minari", workers=1, progress=False)
    again = load_minari(tmp_path / "b", "kitchen-complete")
    for key in ("obs", "actions", "rewards", "dones"):
        np.testing.assert_array_equal(again[key], data[key], err_msg=key)
