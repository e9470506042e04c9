"""Exogenous signals: coercion, breakpoints, left limits, errors."""

from __future__ import annotations

import numpy as np
import pytest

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
