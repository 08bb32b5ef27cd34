import math

import numpy as np
import pytest
import torch

from uarrl.episodes import executed_action
from uarrl.gating import UncertaintyGate
from uarrl.schedules import Constant, ExponentialDecay, Progressive, make_schedule
from uarrl.uncertainty import DistanceToData


def test_eq6_values():
    s = ExponentialDecay(U=2e-5, decay_rate=75_000)
    assert s(0) == pytest.approx(2e-5)
    assert s(75_000) == pytest.approx(2e-5 / math.e)
    assert s(150_000) == pytest.approx(2e-5 * math.exp(-2))
    assert s(10_000_000) < 1e-60  # decays towards 0


def test_decay_to_a_minimum_stops_at_the_minimum():
    s = ExponentialDecay(U=1.0, decay_rate=100, minimum=0.2)
    assert s(0) == 1.0
    assert s(100) == pytest.approx(math.exp(-1))
    # exp(-t/100) = 0.2 at t = 100 ln 5 ~ 160.9; beyond that tau stays at the minimum
    assert s(161) == pytest.approx(0.2)
    assert s(10_000) == 0.2


def test_constant_and_progressive():
    assert Constant(0.3)(0) == Constant(0.3)(10**9) == 0.3
    p = Progressive(H=400_000)
    assert p(0) == 0.0 and p(100_000) == pytest.approx(0.25) and p(800_000) == 1.0


def test_make_schedule_and_its_errors():
    assert make_schedule("exponential", U=1.0, decay_rate=10)(10) == pytest.approx(math.exp(-1))
    with pytest.raises(ValueError, match="unknown schedule 'linear'"):
        make_schedule("linear", U=1.0)
    with pytest.raises(ValueError, match="bad parameters for schedule 'constant'"):
        make_schedule("constant", U=1.0, decay_rate=3)
    with pytest.raises(ValueError, match="decay_rate"):
        ExponentialDecay(U=1.0, decay_rate=0)


class FixedU:
    """A metric that returns the given U for every state (counts its resets)."""

    def __init__(self, u):
        self.u, self.resets = u, 0

    def reset(self):
        self.resets += 1

    def __call__(self, obs):
        return np.full(len(obs), self.u)


class ConstantResidual:
    """An agent whose residual is fixed: a_c = clip(a_b + a_r)."""

    def __init__(self, a_r):
        self.a_r = np.asarray(a_r, np.float32)

    def act(self, obs, a_b, deterministic=False):
        return np.clip(a_b + self.a_r, -1, 1), np.zeros(len(a_b), bool)


def test_eq5_at_and_around_the_threshold():
    tau = 0.5
    obs, a_b, agent = np.zeros(2, np.float32), np.array([0.1, 0.2], np.float32), ConstantResidual([0.3, -0.4])
    outcomes = [executed_action(agent, UncertaintyGate(FixedU(u), Constant(tau)), obs, a_b, step=0)
                for u in (tau - 1e-9, tau, tau + 1e-9)]
    # below tau: the base action alone; at and above tau: base + residual
    assert [acted for _, acted in outcomes] == [False, True, True]
    np.testing.assert_allclose(outcomes[0][0], [0.1, 0.2])
    np.testing.assert_allclose([a for a, _ in outcomes[1:]], [[0.4, -0.2]] * 2, rtol=1e-6)


def test_eq5_follows_the_schedule_and_no_metric_means_no_gate():
    gate = UncertaintyGate(FixedU(0.3), ExponentialDecay(U=1.0, decay_rate=100))
    assert not gate(np.zeros(2), step=0) and gate(np.zeros(2), step=200)  # tau(200) = 0.135 < 0.3
    assert gate.describe(100) == {"tau": pytest.approx(math.exp(-1))}
    assert UncertaintyGate(None, Constant(0.0))(np.zeros(2), step=0)
    metric = FixedU(0.0)
    UncertaintyGate(metric, Constant(1.0)).reset(seed=3)
    assert metric.resets == 1


def test_combined_action_is_clipped_and_nan_uncertainty_fails():
    agent = ConstantResidual([0.5, -0.5])
    a_c, acted = executed_action(agent, UncertaintyGate(FixedU(1.0), Constant(0.5)), np.zeros(2),
                                 np.array([0.9, -0.9], np.float32), step=0)
    np.testing.assert_allclose(a_c, [1.0, -1.0])
    assert acted
    with pytest.raises(ValueError, match="NaN"):
        UncertaintyGate(FixedU(np.nan), Constant(0.1))(np.zeros(2), step=0)


def test_a_replayed_batch_is_gated_as_eq5_would_gate_it_now():
    gate = UncertaintyGate(DistanceToData(np.zeros((5, 2), np.float32), normalize=False, device="cpu"),
                           ExponentialDecay(U=1.0, decay_rate=100))
    assert [gate.uncertainty(np.array(s, np.float32)) for s in ([0.0, 0.0], [0.0, 0.5])] == [0.0, 0.5]
    batch = {"u": torch.tensor([0.0, 0.5]), "next_u": torch.tensor([0.2, 2.0])}  # U at s and s', as stored
    # tau(0) = 1, tau(100) = 0.37, tau(200) = 0.14
    assert {k: v.tolist() for k, v in gate.replayed(batch, 0).items()} == {"acts": [0, 0], "next_acts": [0, 1]}
    assert {k: v.tolist() for k, v in gate.replayed(batch, 100).items()} == {"acts": [0, 1], "next_acts": [0, 1]}
    assert gate.replayed(batch, 200)["next_acts"].tolist() == [1, 1]
    no_gate = UncertaintyGate(None, Constant(1.0))
    assert no_gate.uncertainty(np.zeros(2)) == 0.0 and no_gate.replayed(batch, 0)["acts"].tolist() == [1, 1]
    with pytest.raises(ValueError, match="state alone"):
        UncertaintyGate(FixedU(0.3), Constant(1.0)).uncertainty(np.zeros(2))
