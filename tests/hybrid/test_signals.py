"""Exogenous signals: coercion, breakpoints, left limits, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid.hybrid.signals import Constant, FunctionSignal, PiecewiseConstant, Sampled, as_signal


def test_coercions():
    assert isinstance(as_signal(2, "r"), Constant)
    assert isinstance(as_signal(np.float32(2.0), "r"), Constant)
    steps = as_signal(("steps", [0.0, 1.0], [1.0, 2.0]), "r")
    assert isinstance(steps, PiecewiseConstant)
    assert steps.breakpoints == (1.0,)
    np.testing.assert_allclose(steps(np.array([0.5, 1.0])), [1.0, 2.0])
    np.testing.assert_allclose(steps.left(np.array([1.0])), [1.0])
    assert isinstance(as_signal({"times": [0.0, 2.0], "values": [0.0, 1.0]}, "r"), PiecewiseConstant)
    sampled = as_signal(([0.0, 1.0], [0.0, 2.0]), "r")
    assert isinstance(sampled, Sampled)
    np.testing.assert_allclose(sampled(np.array([0.25])), [0.5])
    fn = as_signal(np.sin, "r")
    assert isinstance(fn, FunctionSignal)


@pytest.mark.parametrize(
    "value",
    [
        "1",
        True,
        {"times": [0.0]},
        ("steps", [1.0], [1.0]),
        ([0.0, 1.0], [1.0]),
        ([1.0, 0.0], [1.0, 2.0]),
        object(),
    ],
)
def test_bad_signals(value):
    with pytest.raises(fh.ModelError):
        as_signal(value, "reference")


def test_function_signals_are_checked():
    with pytest.raises(fh.ModelError, match="non-finite"):
        FunctionSignal(lambda t: np.full_like(t, np.inf))(np.array([1.0]))
    with pytest.raises(fh.ModelError, match="shape"):
        FunctionSignal(lambda t: np.ones(3))(np.array([1.0, 2.0]))


@given(
    st.lists(st.floats(0.01, 10.0), min_size=1, max_size=6, unique=True),
    st.lists(st.floats(-5.0, 5.0), min_size=7, max_size=7),
    st.floats(0.0, 12.0),
)
def test_one_point_values_equal_the_array_methods(times, values, t):
    """``Signal.at`` (what the simulator asks at each event) gives the array methods' numbers, value
    and left limit, at breakpoints too."""
    ts = [0.0, *sorted(times)]
    sigs = [
        PiecewiseConstant(tuple(ts), tuple(values[: len(ts)])),
        Constant(values[0]),
        Sampled(np.array(ts), np.array(values[: len(ts)])),
        FunctionSignal(np.sin),
    ]
    for point in (t, *ts):
        for sig in sigs:
            arr = np.array([point])
            assert sig.at(point) == float(sig(arr)[0])
            assert sig.at(point, left=True) == float(sig.left(arr)[0])


def test_the_loops_one_point_exogenous_equals_its_array_form():
    loop = fh.Loop("1/(s+1)", fh.pid(1.0, 1.0), reference=("steps", [0.0, 2.0], [1.0, 3.0]), disturbance=0.5)
    for t in (0.0, 1.0, 2.0, 5.0):
        np.testing.assert_array_equal(loop.exogenous_at(t), loop.exogenous(np.array([t]))[0])
        np.testing.assert_array_equal(
            loop.exogenous_at(t, left_end=True), loop.exogenous(np.array([t]), left_end=True)[0]
        )


def test_sine_signals():
    """``("sine", A, ω[, φ])`` is a :class:`Sine`; its one-point value is the array value (to an ulp:
    ``math.sin`` against ``numpy.sin``), continuous (no breakpoints, the left limit is the value)."""
    from frachybrid.hybrid.signals import Sine

    s = as_signal(("sine", 2.0, 3.0, 0.5), "r")
    assert s == Sine(2.0, 3.0, 0.5)
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_allclose(s(t), 2.0 * np.sin(3.0 * t + 0.5), rtol=0, atol=1e-15)
    np.testing.assert_allclose([s.at(float(v)) for v in t], s(t), rtol=0, atol=1e-15)
    np.testing.assert_allclose([s.at(float(v), left=True) for v in t], s(t), rtol=0, atol=1e-15)
    assert s.breakpoints == ()
    assert Sine(1.0, 1.0, offset=0.5)(np.array([0.0]))[0] == 0.5
    with pytest.raises(fh.ModelError, match="a sine is"):
        as_signal(("sine", 1.0), "r")
    with pytest.raises(fh.ModelError, match="omega"):
        Sine(1.0, float("nan"))
