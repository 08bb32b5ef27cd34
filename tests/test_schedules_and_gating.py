import math

import numpy as np
import pytest

from uarrl.gating import gate
from uarrl.schedules import Constant, ExponentialDecay, Progressive, make_schedule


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


def test_eq5_at_and_around_the_threshold():
    a_b = np.array([[0.1, 0.2]] * 3)
    a_r = np.array([[0.3, -0.4]] * 3)
    tau = 0.5
    u = np.array([tau - 1e-9, tau, tau + 1e-9])
    a_c, used = gate(a_b, a_r, u, tau)
    # below tau: the base action alone; at and above tau: base + residual
    assert used.tolist() == [False, True, True]
    np.testing.assert_allclose(a_c[0], [0.1, 0.2])
    np.testing.assert_allclose(a_c[1:], [[0.4, -0.2]] * 2)


def test_eq5_clips_the_combined_action_and_counts_base_steps():
    a_b = np.array([[0.9, -0.9], [0.9, -0.9]])
    a_r = np.array([[0.5, -0.5], [0.5, -0.5]])
    a_c, used = gate(a_b, a_r, np.array([0.0, 1.0]), tau=0.5)
    np.testing.assert_allclose(a_c, [[0.9, -0.9], [1.0, -1.0]])
    assert 1.0 - used.mean() == 0.5  # fraction of base actions


def test_gate_rejects_bad_shapes_and_nan():
    with pytest.raises(ValueError, match="disagree"):
        gate(np.zeros((2, 2)), np.zeros((2, 3)), np.zeros(2), 0.1)
    with pytest.raises(ValueError, match="NaN"):
        gate(np.zeros((1, 2)), np.zeros((1, 2)), np.array([np.nan]), 0.1)
