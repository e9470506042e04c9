"""Reset controllers: conditions, maps, partial resets, the generic builders."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.hybrid.reset_controllers import ResetContext


def test_reset_mask_and_partial_reset():
    C = fh.pi_ci(2.0, 0.5, 0.25, 0.8)
    np.testing.assert_array_equal(C.reset_mask, [False, True])
    ctx = ResetContext(1.0, 1.0, 0.0, np.array([3.0, 4.0]), np.zeros(1))
    np.testing.assert_array_equal(C.reset(ctx), [3.0, 0.0])
    # C_r = k_p [(1 - P)/τ_i, P/τ_i]
    np.testing.assert_allclose(C.C_r, [2.0 * 0.75 / 0.5, 2.0 * 0.25 / 0.5])


def test_pi_ci_limits():
    assert fh.pi_ci(1.0, 0.5, 1.0).nstates == 1  # the PCI alone
    assert fh.pi_ci(1.0, 0.5, 0.0).nstates == 2
    with pytest.raises(fh.ModelError, match="p_reset"):
        fh.pi_ci(1.0, 0.5, 1.5)


def test_maps():
    ctx = ResetContext(0.0, 2.0, 0.5, np.zeros(1), np.array([1.0, 3.0]))
    assert fh.ToZero().value(ctx) == 0.0
    assert fh.ToValue(3.0, 2, 1.5).value(ctx) == pytest.approx(3.0 * 2.0 / 3.0)
    assert fh.VariableValue(3.0, 1, 2.0, 0.4).value(ctx) == pytest.approx((6.0 - 0.2) / 2.0)
    assert fh.StateFeedbackValue((1.0, 2.0), 0.5).value(ctx) == pytest.approx(1.0 + 6.0 + 1.0)
    assert fh.CallableValue(lambda c: c.r * 10).value(ctx) == 20.0
    with pytest.raises(fh.ModelError, match="entries"):
        fh.StateFeedbackValue((1.0,), 0.0).value(ctx)
    with pytest.raises(fh.ModelError, match="non-zero"):
        fh.ToValue(1.0, 1, 0.0)


def test_reset_pi_and_base():
    C = fh.reset_pi(0.08, 8 / 3 * 1e-4, 0.9)
    assert C.base() == fh.fpi(0.08, 0.08 / (8 / 3 * 1e-4), 0.9)


@pytest.mark.parametrize(
    "make",
    [
        lambda: fh.ResetController([[0.0, 1.0]], 1.0, 1.0, 0.0),
        lambda: fh.ResetController(0.0, 1.0, 1.0, 0.0, 2.5),
        lambda: fh.ResetController(0.0, 1.0, 1.0, 0.0, condition="zero"),
        lambda: fh.ResetController(0.0, 1.0, 1.0, 0.0, reset_map=0.0),
        fh.FixedInstants,
        lambda: fh.FixedInstants(-1.0),
        lambda: fh.ZeroCrossing("up"),
    ],
)
def test_bad_controllers(make):
    with pytest.raises(fh.ModelError):
        make()
