"""The closed loop: matrices (typed), signals, algebraic loop, improper controllers, event sources."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh


def test_matrices_are_a_typed_record_with_mapping_access():
    m = fh.Loop("2/(s+1)", fh.pid(3.0, 1.0)).matrices(0)
    assert isinstance(m, fh.LoopMatrices)
    assert m["A"] is m.A
    # PI on 2/(s+1): x_p' = -x_p + 2u, u = 3e + x_c, e = r - x_p  =>  A = [[-1 - 6, 2], [-1, 0]]
    np.testing.assert_allclose(m.A, [[-7.0, 2.0], [-1.0, 0.0]])
    row, roww = m.signal("e")
    np.testing.assert_allclose(row, [-1.0, 0.0])
    np.testing.assert_allclose(roww, [1.0, -1.0, -1.0])  # e = r - (y + d) - n


def test_algebraic_loop_through_direct_feedthrough():
    """A biproper plant 1 + 1/(s+1) and a P controller: u = k e, y = x + u - the loop is solved exactly."""
    loop = fh.Loop("(s+2)/(s+1)", fh.pid(1.0, 0.0))
    r = fh.simulate(loop, 10.0, 1e-2)
    T = (fh.pid(1.0, 0.0) * fh.tf("(s+2)/(s+1)")).feedback()
    np.testing.assert_allclose(r.y, fh.step(T, 10.0, 1e-2).y, atol=1e-9)


def test_event_sources_of_a_loop():
    plant = fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], fh.Schedule((1.0,), (1,)))
    loop = fh.Loop(plant, fh.clegg(), reference=("steps", [0.0, 2.0], [1.0, 0.5]))
    kinds = [s.kind for s in loop.event_sources()]
    assert kinds == ["reset", "switch", "break"]
    assert loop.breakpoints == (2.0,)


def test_exogenous_left_limits_at_breakpoints():
    loop = fh.Loop("1/(s+1)", fh.pid(1.0, 1.0), reference=("steps", [0.0, 1.0], [1.0, 3.0]))
    t = np.array([0.5, 1.0])
    np.testing.assert_allclose(loop.exogenous(t)[:, 0], [1.0, 3.0])
    np.testing.assert_allclose(loop.exogenous(t, left_end=True)[:, 0], [1.0, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reference": None}, "reference"),
        ({"feedforward": "1"}, "feedforward"),
        ({"derivative_filter": -1.0}, "derivative_filter"),
        ({}, "improper"),
    ],
)
def test_bad_loops(kwargs, match):
    defaults = {"derivative_filter": 100.0}
    with pytest.raises(fh.ModelError, match=match):
        fh.Loop("1/(s+1)", fh.pid(1.0, 1.0, 0.1), **({} if not kwargs else defaults | kwargs))
