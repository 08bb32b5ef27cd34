import numpy as np
import pytest
import torch

from uarrl.buffer import FIELDS, ReplayBuffer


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
        for k, field in enumerate(FIELDS):
            np.testing.assert_allclose(batch[field][j].numpy(), np.float32(rows[i][k]))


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
