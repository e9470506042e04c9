"""Switched plants and switching rules."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.hybrid.switching import output_realization


def test_output_realization_keeps_y_as_the_first_state():
    sys = output_realization("4.39/(s+0.1746)")
    np.testing.assert_allclose(sys.C[0], [1.0])
    np.testing.assert_allclose(sys.B[:, 0], [4.39])


def test_schedule_and_random_switching():
    assert fh.Schedule((1.0, 2.0), (1, 0)).scheduled(1.5, 2) == [(1.0, 1)]
    rs = fh.RandomSwitching(2.0, 0.5, seed=3)
    a, b = rs.scheduled(50.0, 3), rs.scheduled(50.0, 3)
    assert a == b
    assert all(m in (0, 1, 2) for _, m in a)
    assert np.all(np.diff([0.0] + [t for t, _ in a]) >= 0.5)


@pytest.mark.parametrize(
    "make",
    [
        lambda: fh.Schedule((2.0, 1.0), (1, 0)),
        lambda: fh.Schedule((1.0,), (1, 0)),
        lambda: fh.Schedule((1.0,), ("a",)),
        lambda: fh.RandomSwitching(-1.0),
        lambda: fh.SignalRule(3),
        lambda: fh.SignalRule(lambda t, s, m: m, -1.0),
    ],
)
def test_bad_rules(make):
    with pytest.raises(fh.ModelError):
        make()


def test_signal_rule_requests_wait_out_the_dwell():
    """A level-triggered rule: asked during the dwell, the switch happens when the dwell ends."""
    rule = fh.SignalRule(lambda t, s, m: 1 - m, min_dwell=0.5)  # always asks for the other mode
    plant = fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], rule)
    r = fh.simulate(fh.Loop(plant, fh.pid(1.0, 1.0)), 3.0, 1e-2)
    np.testing.assert_allclose(np.diff(r.switch_times), 0.5, atol=1.5e-2)


def test_out_of_range_mode_is_an_error():
    rule = fh.SignalRule(lambda t, s, m: 5 if t > 0.5 else 0)
    plant = fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], rule)
    with pytest.raises(fh.ModelError, match="mode 5"):
        fh.simulate(fh.Loop(plant, fh.pid(1.0, 1.0)), 1.0, 1e-2)
