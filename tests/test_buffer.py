import numpy as np
import pytest
import torch

from uarrl.buffer import FIELDS, ReplayBuffer, demonstration_buffer, returns_to_go, sample_mixed


def fill(buffer, n, rng):
    rows = []
    for i in range(n):
        row = (rng.normal(size=3), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), float(i),
               rng.normal(size=3), rng.uniform(-1, 1, 2), i % 5 == 0)
        buffer.add(*row)
        rows.append(row)
    return rows


def test_round_trip_every_field(rng):
    buffer = ReplayBuffer(3, 2, capacity=100, seed=0)
    rows = fill(buffer, 50, rng)
    batch = buffer.sample(64)
    assert set(batch) == set(FIELDS)
    for j in range(64):
        i = int(batch["reward"][j])  # the reward is the row index
        for field, value in zip(FIELDS, rows[i] + (rows[i][-1], 0.0, 0.0)):  # last: terminated unless given; no U
            np.testing.assert_allclose(batch[field][j].numpy(), np.float32(value))


def test_wraps_around_at_capacity(rng):
    buffer = ReplayBuffer(3, 2, capacity=10, seed=0)
    fill(buffer, 25, rng)
    assert len(buffer) == 10
    assert sorted(buffer.data["reward"].tolist()) == list(range(15, 25))


def test_state_dict_round_trip_continues_the_same_sample_stream(rng):
    a = ReplayBuffer(3, 2, capacity=40, seed=3)
    fill(a, 30, rng)
    a.sample(8)
    b = ReplayBuffer(3, 2, capacity=40, seed=99)
    b.load_state_dict(a.state_dict())
    for _ in range(3):
        x, y = a.sample(16), b.sample(16)
        assert all(torch.equal(x[k], y[k]) for k in FIELDS)
    assert len(b) == 30 and b.ptr == a.ptr


def test_bad_rows_raise():
    buffer = ReplayBuffer(3, 2, capacity=10)
    with pytest.raises(ValueError, match=r"obs has shape \(4,\)"):
        buffer.add(np.zeros(4), np.zeros(2), np.zeros(2), 0.0, np.zeros(3), np.zeros(2), False)
    with pytest.raises(ValueError, match="reward contains NaN"):
        buffer.add(np.zeros(3), np.zeros(2), np.zeros(2), np.nan, np.zeros(3), np.zeros(2), False)
    with pytest.raises(ValueError, match="empty"):
        buffer.sample(4)


def test_returns_to_go_splits_episodes_at_terminations_and_time_outs(rng):
    # three episodes: 3 steps ending in success (reward 1), 2 steps cut by a time-out, 2 steps
    # still running; each row's s' is the next row's s within an episode
    states = [rng.normal(size=3) for _ in range(10)]
    episodes = [([0, 1, 2, 3], [0, 0, 1], True), ([4, 5, 6], [0.5, 0], False), ([7, 8, 9], [0, 1.0], False)]
    buffer = ReplayBuffer(3, 2, 20)
    for ids, rewards, succeeds in episodes:
        for j, r in enumerate(rewards):
            last = j == len(rewards) - 1
            buffer.add(states[ids[j]], np.zeros(2), np.zeros(2), r, states[ids[j + 1]], np.zeros(2), succeeds and last)
    G, ended = returns_to_go({k: v[: len(buffer)] for k, v in buffer.data.items()}, gamma=0.5)
    np.testing.assert_allclose(G, [0.25, 0.5, 1.0, 0.5, 0.0, 0.5, 1.0])
    assert ended.tolist() == [True] * 3 + [False] * 4


def test_returns_to_go_reads_the_authors_episode_ends(rng):
    # their flags: the success (reward 1) is stored unterminated, the time-out terminated
    states = [rng.normal(size=3) for _ in range(7)]
    buffer = ReplayBuffer(3, 2, 20)
    for ids, rewards, timed_out in (([0, 1, 2, 3], [0, 0, 1], False), ([4, 5, 6], [0, 0], True)):
        for j, r in enumerate(rewards):
            last = j == len(rewards) - 1
            buffer.add(states[ids[j]], np.zeros(2), np.zeros(2), r, states[ids[j + 1]], np.zeros(2), timed_out and last)
    data = {k: v[: len(buffer)] for k, v in buffer.data.items()}
    G, ended = returns_to_go(data, gamma=0.5, success_terminal=False)
    np.testing.assert_allclose(G, [0.25, 0.5, 1.0, 0.0, 0.0])
    assert ended.tolist() == [True] * 3 + [False] * 2
    assert returns_to_go(data, gamma=0.5)[1].tolist() == [False] * 3 + [True] * 2  # read as if correct


def test_n_step_sums_rewards_within_an_episode_and_stops_at_its_end_or_the_newest_row():
    # episodes of 4 (success: terminated), 3 (time-out: last but not terminated) and 2 still running;
    # row i has reward i and next_obs [i, 0, 0]
    ends = {3: (True, True), 6: (False, True)}
    buffer = ReplayBuffer(3, 2, capacity=20, seed=0)
    for i in range(9):
        terminated, last = ends.get(i, (False, False))
        buffer.add(np.full(3, i), np.zeros(2), np.zeros(2), float(i), np.array([i, 0, 0]), np.zeros(2),
                   terminated, last)
    gamma, expected = 0.5, {}
    for t in range(9):
        end = min(t + 2, next(e for e in (3, 6, 8) if e >= t))  # n = 3 rows at most
        expected[t] = (sum(gamma ** (j - t) * j for j in range(t, end + 1)), end)
    batch = buffer.sample(200, n_step=3, gamma=gamma)
    for j in range(200):
        t = int(batch["obs"][j, 0])
        reward, end = expected[t]
        assert batch["reward"][j].item() == pytest.approx(reward)
        assert (batch["n"][j].item(), batch["next_obs"][j, 0].item()) == (end - t + 1, end)
        assert batch["terminated"][j].item() == float(end == 3)
    assert {int(t) for t in batch["obs"][:, 0]} == set(range(9))


class CountingBase:
    """A base policy whose action is [calls since reset, first obs entry]: shows its context."""

    obs_dim, act_dim = 3, 2

    def reset(self):
        self.calls = 0

    def act(self, obs):
        self.calls += 1
        return np.array([[self.calls / 10, obs[0, 0]]], np.float32)


def demo_data():
    # two demonstrations: 3 steps ending in success, 2 steps without a reward
    obs = np.arange(5, dtype=np.float32)[:, None].repeat(3, 1)
    return {"obs": obs, "next_obs": obs + 0.5, "actions": np.full((5, 2), 2.0, np.float32),
            "rewards": np.array([0, 0, 1, 0, 0], np.float32), "episode": np.array([0, 0, 0, 1, 1])}


@pytest.mark.parametrize("success_terminal", [True, False])
def test_demonstrations_replay_with_the_base_policys_actions_in_context(success_terminal):
    buffer = demonstration_buffer(demo_data(), CountingBase(), success_terminal)
    d = {k: v[: len(buffer)] for k, v in buffer.data.items()}
    np.testing.assert_allclose(d["a_b"][:, 0], [0.1, 0.2, 0.3, 0.1, 0.2])  # reset at each demonstration
    np.testing.assert_allclose(d["next_a_b"][:, 0], [0.2, 0.3, 0.4, 0.2, 0.3])
    np.testing.assert_allclose(d["next_a_b"][:, 1], [0.5, 1.5, 2.5, 3.5, 4.5])  # sampled at s'
    assert d["a_c"].max() == 1.0  # demonstrator actions clipped to the action box
    assert d["terminated"].tolist() == [0, 0, float(success_terminal), 0, 0]
    assert d["last"].tolist() == [0, 0, 1, 0, 1]
    with pytest.raises(ValueError, match="lack"):
        demonstration_buffer({"obs": demo_data()["obs"]}, CountingBase())


def test_mixed_batches_take_their_share_from_the_demonstrations(rng):
    online = ReplayBuffer(3, 2, capacity=50, seed=0)
    fill(online, 40, rng)
    demos = demonstration_buffer(demo_data(), CountingBase())
    demos.rng = online.rng
    batch = sample_mixed(online, demos, 16, 0.5, n_step=2, gamma=0.9)
    assert len(batch["obs"]) == 16 and set(batch) == set(FIELDS) | {"n"}
    assert (batch["a_c"][8:] == 1.0).all() and not (batch["a_c"][:8] == 1.0).all()
    assert set(sample_mixed(online, None, 16, 0.5)) == set(FIELDS)
