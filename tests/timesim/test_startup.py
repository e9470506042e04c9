"""The start-up block: double-double helpers and the refined solve against 40-digit arithmetic."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from frachybrid.timesim import startup
from frachybrid.timesim.history import CQStepper
from frachybrid.timesim.weights import correction_exponents, start_exponents, trapezoid_weights
from tests.timesim.reference import RelaxationStep

moderate = st.floats(min_value=-1e100, max_value=1e100, allow_nan=False, allow_infinity=False)


@given(moderate, moderate)
def test_two_sum_is_exact(a, b):
    s, e = startup.two_sum(np.float64(a), np.float64(b))
    assert Fraction(float(s)) + Fraction(float(e)) == Fraction(a) + Fraction(b)
    assert float(s) == a + b


@given(moderate, moderate)
def test_two_prod_is_exact(a, b):
    p, e = startup.two_prod(np.float64(a), np.float64(b))
    exact = Fraction(a) * Fraction(b)
    if exact != 0 and abs(exact) < Fraction(1, 10**280):  # the error term would be subnormal
        return
    assert Fraction(float(p)) + Fraction(float(e)) == exact


@given(st.lists(moderate, min_size=1, max_size=70))
def test_sum2_is_as_accurate_as_twice_the_precision(xs):
    hi, lo = startup.sum2(np.array(xs))
    exact = sum((Fraction(x) for x in xs), Fraction(0))
    bound = 4 * len(xs) * Fraction(2.0**-106) * sum(abs(Fraction(x)) for x in xs)
    assert abs(Fraction(float(hi)) + Fraction(float(lo)) - exact) <= bound
    assert float(hi) == math.fsum(xs) or abs(Fraction(float(hi)) - exact) <= Fraction(2.0**-52) * abs(exact)


def _block_in_40_digits(alpha, A, b, x0, h):
    """The start-up block of ``D^α x = A x + b`` (constant ``b``) built and solved from scratch in
    40-digit arithmetic from the float64 trapezoid weights: ``x_1..x_m``."""
    import mpmath

    ctx = mpmath.MPContext()
    ctx.dps = 40
    d = len(alpha)
    gammas = correction_exponents(np.asarray(alpha))
    allg = start_exponents(gammas, (0.0, 1.0))
    m = len(allg)
    V = ctx.matrix([[ctx.power(j, ctx.mpf(g)) for j in range(1, m + 1)] for g in allg])
    Vi = ctx.inverse(V)
    W, w, s = {}, {}, {}
    for a in sorted(set(alpha)):
        wd, sd = trapezoid_weights(a, m)
        w[a] = [ctx.mpf(float(v)) for v in wd]
        s[a] = [ctx.mpf(float(v)) for v in sd]
        R = {}
        for r, g in enumerate(allg):
            if g in (0.0, 1.0):
                continue
            gm, am = ctx.mpf(g), ctx.mpf(a)
            ratio = ctx.gamma(gm + 1) / ctx.gamma(gm + am + 1)
            R[r] = [
                (ratio * ctx.power(k, gm + am) if k else 0)
                - sum(w[a][k - j] * ctx.power(j, gm) for j in range(1, k + 1))
                for k in range(m + 1)
            ]
        W[a] = [[sum(Vi[j, r] * R[r][n] for r in R) for j in range(m)] for n in range(m + 1)]
    Am = [[ctx.mpf(float(v)) for v in row] for row in A]
    f0 = [sum(Am[i][k] * ctx.mpf(float(x0[k])) for k in range(d)) + ctx.mpf(float(b[i])) for i in range(d)]
    M = ctx.matrix(m * d, m * d)
    rhs = ctx.matrix(m * d, 1)
    for n in range(1, m + 1):
        for i in range(d):
            a = alpha[i]
            ha = ctx.mpf(float(h ** np.float64(a)))
            row = (n - 1) * d + i
            M[row, row] += 1
            rhs[row] = ctx.mpf(float(x0[i])) + ha * (w[a][n] + s[a][n]) * f0[i]
            for j in range(1, m + 1):
                c = ha * (W[a][n][j - 1] + (w[a][n - j] if j <= n else 0))
                rhs[row] += c * ctx.mpf(float(b[i]))
                for k in range(d):
                    M[row, (j - 1) * d + k] -= c * Am[i][k]
    sol = ctx.lu_solve(M, rhs)
    return np.array([[float(sol[(n - 1) * d + i]) for i in range(d)] for n in range(1, m + 1)])


@pytest.mark.parametrize(
    ("alpha", "A"),
    [
        ((0.1,), [[-1.0]]),
        ((0.5, 0.1, 0.7), [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -0.4, 0.0]]),
        ((0.3, 0.6), [[-2.0, 1.0], [0.5, -1.0]]),
    ],
)
def test_refined_block_equals_the_block_in_40_digits(alpha, A):
    """The block is solved to double-double accuracy: it equals the 40-digit solution of the same
    equations rounded once, where a float64 solve loses up to nine digits."""
    A = np.array(A)
    d, h, n = len(alpha), 1e-3, 40
    x0 = np.linspace(0.2, 0.7, d)
    b = np.ones(d)
    stp = CQStepper(np.array(alpha), "trapezoidal", h, n, x0, forcing=np.ones((n + 1, d)))
    stp.set_dynamics(A)
    stp.advance(n)
    ref = _block_in_40_digits(alpha, A, b, x0, h)
    np.testing.assert_allclose(stp.x[1 : stp.m + 1], ref, rtol=4e-16, atol=0)


def test_small_order_converges_where_float64_stalled():
    """``D^0.1 y = -y + 1``: six correction exponents 0.1..0.6, starting weights up to 4e8.  With
    the block in float64 the error stalled at 2e-6 (3.3e-6, 3.3e-6, 5.2e-7, 1.6e-6 for dt = 4, 2,
    1, 0.5 ms); refined it is 2.9e-9, 1.9e-9, 1.2e-9, 7.1e-10 against Mittag-Leffler."""
    import frachybrid as fh

    ref = RelaxationStep(0.1, 1.0, 1.0, 0.0)
    errors = []
    for dt in (4e-3, 2e-3, 1e-3, 5e-4):
        r = fh.step("1/(s^0.1+1)", 1.0, dt)
        errors.append(float(np.max(np.abs(r.y[1:] - ref(np.asarray(r.t)[1:])))))
    assert max(errors) < 4e-9
    assert errors == sorted(errors, reverse=True)


@pytest.mark.parametrize(("alpha", "refined"), [(0.5, False), (0.7, False), (0.3, True), (0.1, True)])
def test_only_ill_conditioned_blocks_are_refined(alpha, refined):
    """A block is refined when its starting weights can amplify rounding by more than
    ``AMPLIFICATION_LIMIT`` (row sums of ``|W|``: 5.6 at α = 0.5, 1.3e3 at 0.3, 4e8 at 0.1)."""
    gammas = correction_exponents(np.array([alpha]))
    m = len(start_exponents(gammas, (0.0, 1.0)))
    w, s = trapezoid_weights(alpha, m)
    ext = startup.extended_start(alpha, w, s, gammas, (0.0, 1.0))
    assert (startup.amplification(ext.W[0]) > startup.AMPLIFICATION_LIMIT) is refined
