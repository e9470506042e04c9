"""The PECE solver's compiled and Python leaves: same scheme, same numbers, clear fallbacks."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.timesim import nonlinear


def _van_der_pol(t, x):
    return np.array([x[1], 0.5 * (1.0 - x[0] ** 2) * x[1] - x[0] + math.sin(t)])


@pytest.mark.parametrize("alpha", [[0.8, 0.8], [0.6, 1.3]])
@pytest.mark.parametrize("iterations", [1, 3])
def test_compiled_and_python_leaves_agree(alpha, iterations):
    """Two states, one or two distinct orders, several leaves and FFT blocks (N = 3000 > LEAF)."""
    kw = {"corrector_iterations": iterations}
    py = fh.solve_fde(_van_der_pol, alpha, [1.0, 0.0], 6.0, 2e-3, jit=False, **kw)
    jit = fh.solve_fde(_van_der_pol, alpha, [1.0, 0.0], 6.0, 2e-3, jit=True, **kw)
    assert py.method.endswith("PECE")
    assert jit.method.endswith("PECE[compiled]")
    np.testing.assert_allclose(jit.x, py.x, rtol=0, atol=1e-12 * np.max(np.abs(py.x)))


def test_uncompilable_f_runs_in_python():
    class Opaque:  # numba cannot type an arbitrary object's method
        k = 2.0

    obj = Opaque()
    r = fh.solve_fde(lambda t, x: -obj.k * x, 0.5, [1.0], 1.0, 1e-3, jit=True)
    assert not r.method.endswith("[compiled]")
    ref = fh.solve_fde([[-2.0]], 0.5, [1.0], 1.0, 1e-3, method="trapezoidal-plain")
    assert abs(r.y[-1] - ref.y[-1]) < 1e-5


def test_compiled_values_must_match_python_or_it_falls_back():
    # integer arithmetic that numba and Python round differently is not trusted
    assert nonlinear.compile_rhs(lambda t, x: x * 0.0 + np.array([1.0, 2.0]), np.zeros(3)) is None
    assert nonlinear.compile_rhs(lambda t, x: -x, np.zeros(2)) is not None


def test_non_finite_f_is_reported_at_its_time_in_both_leaves():
    f = lambda t, x: np.array([np.inf]) if t >= 0.5 else -x  # noqa: E731
    for jit in (False, True):
        with pytest.raises(fh.SolverError, match=r"non-finite values at t=0\.5"):
            fh.solve_fde(f, 0.7, [1.0], 1.0, 0.01, jit=jit)


def test_jit_is_validated():
    with pytest.raises(fh.SolverError, match="jit"):
        fh.solve_fde(lambda t, x: -x, 0.5, [1.0], 1.0, 0.1, jit="yes")
