"""Bad thresholds and schedules: a NaN or negative U would open the gate everywhere (Eq. 5
compares U(s) >= tau), so each is refused with one error naming it (table: docs/bad_inputs.md)."""

import pytest

from uarrl.schedules import Constant, ExponentialDecay, Progressive, make_schedule

NAN = float("nan")

CASES = [
    ("ExponentialDecay(decay_rate=nan)", lambda tmp: ExponentialDecay(U=0.3, decay_rate=NAN),
     r"ExponentialDecay.decay_rate must be a number in \(0, inf\), got nan"),
    ("ExponentialDecay(decay_rate=-5)", lambda tmp: ExponentialDecay(U=0.3, decay_rate=-5),
     r"ExponentialDecay.decay_rate .* got -5"),
    ("ExponentialDecay(U=nan)", lambda tmp: ExponentialDecay(U=NAN, decay_rate=1e4),
     r"ExponentialDecay.U must be a number in \[0, inf\), got nan"),
    ("ExponentialDecay(U=-1)", lambda tmp: ExponentialDecay(U=-1, decay_rate=1e4), r"ExponentialDecay.U .* got -1"),
    ("ExponentialDecay(minimum above U)", lambda tmp: ExponentialDecay(U=0.3, decay_rate=1e4, minimum=0.5),
     r"ExponentialDecay.minimum must be a number in \[0, 0.3\], got 0.5"),
    ("Constant(U=nan)", lambda tmp: Constant(NAN), r"Constant.U must be a number in \[0, inf\), got nan"),
    ("Constant(U=-1)", lambda tmp: Constant(-1), r"Constant.U .* got -1"),
    ("Progressive(H=0)", lambda tmp: Progressive(0), r"Progressive.H must be a number in \(0, inf\)"),
    ("make_schedule('linear')", lambda tmp: make_schedule("linear", U=0.3), r"unknown schedule 'linear'"),
    ("make_schedule('constant', tau=0.3)", lambda tmp: make_schedule("constant", tau=0.3),
     r"bad parameters for schedule 'constant'"),
]


@pytest.mark.parametrize("what, call, message", CASES, ids=[c[0] for c in CASES])
def test_a_bad_schedule_is_named(tmp_path, what, call, message):
    with pytest.raises(ValueError, match=message):
        call(tmp_path)


def test_the_boundaries_are_admitted():
    assert ExponentialDecay(U=0.0, decay_rate=1.0)(10) == 0.0  # tau = 0: the residual acts everywhere
    assert ExponentialDecay(U=0.3, decay_rate=1.0, minimum=0.3)(10**6) == 0.3
    assert Constant(0)(5) == 0
