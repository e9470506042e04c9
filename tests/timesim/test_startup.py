"""The start-up block: double-double helpers and the refined solve against 40-digit arithmetic."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frachybrid.timesim import kernels, startup
from frachybrid.timesim.history import CQStepper
from frachybrid.timesim.methods import ProductTrapezoidal
from frachybrid.timesim.weights import correction_exponents, start_exponents, trapezoid_weights
from tests.timesim.reference import RelaxationStep

moderate = st.floats(min_value=-1e100, max_value=1e100, allow_nan=False, allow_infinity=False)


@settings(deadline=None)  # the first call loads the compiled kernel
@given(moderate, moderate)
def test_two_sum_is_exact(a, b):
    s, e = kernels._two_sum(a, b)
    assert Fraction(s) + Fraction(e) == Fraction(a) + Fraction(b)
    assert s == a + b


@settings(deadline=None)
@given(moderate, moderate)
def test_two_prod_is_exact(a, b):
    p, e = kernels._two_prod(a, b)
    exact = Fraction(a) * Fraction(b)
    if exact != 0 and abs(exact) < Fraction(1, 10**280):  # the error term would be subnormal
        return
    assert Fraction(p) + Fraction(e) == exact


def test_refinement_solves_a_double_double_system():
    """``M x = r`` with ``M`` given to 106 bits (a Hilbert matrix, condition 5e11, as ill as the
    worst start-up blocks): the refined ``x`` is the exact solution (Fractions) to a relative
    1e-20 (measured 3.5e-23, about condition x 2^-106), so ``x_hi + x_lo`` rounds to it correctly,
    where a float64 solve is off by 2e-6."""
    n = 9
    H = [[Fraction(1, i + j + 1) for j in range(n)] for i in range(n)]
    M_hi = np.array([[float(v) for v in row] for row in H])
    M_lo = np.array([[float(v - Fraction(float(v))) for v in row] for row in H])
    r = [Fraction(1)] * n
    x_hi, x_lo = np.empty(n), np.empty(n)
    assert kernels.refine_solve(M_hi, M_lo, np.ones(n), np.zeros(n), 8, x_hi, x_lo) > 0
    # the exact solution of the exactly represented system
    Mq = [[Fraction(M_hi[i, j]) + Fraction(M_lo[i, j]) for j in range(n)] for i in range(n)]
    xq = _solve_fractions(Mq, r)
    err = max(abs(Fraction(x_hi[i]) + Fraction(x_lo[i]) - xq[i]) / abs(xq[i]) for i in range(n))
    assert err < Fraction(1, 10**20)
    assert [x_hi[i] + x_lo[i] for i in range(n)] == [float(v) for v in xq]
    assert np.max(np.abs(np.linalg.solve(M_hi, np.ones(n)) - x_hi) / np.abs(x_hi)) > 1e-7


def test_a_singular_block_is_reported():
    x = np.empty(2)
    assert (
        kernels.refine_solve(np.zeros((2, 2)), np.zeros((2, 2)), np.ones(2), np.zeros(2), 4, x, x.copy())
        == -1
    )


def _solve_fractions(M, r):
    n = len(r)
    a = [[*row, r[i]] for i, row in enumerate(M)]
    for k in range(n):
        p = next(i for i in range(k, n) if a[i][k] != 0)
        a[k], a[p] = a[p], a[k]
        for i in range(k + 1, n):
            f = a[i][k] / a[k][k]
            a[i] = [u - f * v for u, v in zip(a[i], a[k], strict=True)]
    x = [Fraction(0)] * n
    for i in range(n - 1, -1, -1):
        x[i] = (a[i][n] - sum(a[i][j] * x[j] for j in range(i + 1, n))) / a[i][i]
    return x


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


def _end_error(G, dt, method, alpha, lam, n=200):
    """The response, and its error at the end and RMS over the run against Mittag-Leffler."""
    import frachybrid as fh

    r = fh.step(G, n * dt, dt, method=method)
    t = np.asarray(r.t)[1:]
    e = np.abs(np.asarray(r.y)[1:] - RelaxationStep(alpha, lam, lam, 0.0)(t))
    return np.asarray(r.y), e[-1], float(np.sqrt(np.mean(e**2)))


def test_a_stiff_start_takes_the_plain_rule():
    """``100/(s^0.5+100)`` at dt = 0.479 ms: h^α λ = 2.19 puts the corrected start-up block next to
    a singular matrix (an eigenvalue of ``W + w`` times ``h^α λ`` is -1): step 1 was off by 435 and
    the error after 200 steps was 9.5e-2.  The corrected steps depart from the plain rule's by far
    more than half their size, so the segment takes the plain rule: its error there is 2.35e-5."""
    y, err, _ = _end_error("100/(s^0.5+100)", 4.79e-4, "trapezoidal", 0.5, 100.0)
    y_plain, _, _ = _end_error("100/(s^0.5+100)", 4.79e-4, "trapezoidal-plain", 0.5, 100.0)
    np.testing.assert_array_equal(y, y_plain)
    assert err < 3e-5
    _, err_kept, _ = _end_error("100/(s^0.5+100)", 4.79e-4, ProductTrapezoidal(stiff_check=False), 0.5, 100.0)
    assert err_kept > 1e-2  # the weights kept: 9.5e-2
    st = CQStepper(np.array([0.5]), "trapezoidal", 4.79e-4, 20, np.zeros(1), forcing=np.full((21, 1), 100.0))
    st.set_dynamics(np.array([[-100.0]]))
    st.advance(20)
    assert st.stiff_start
    assert st.m == 0


def test_small_orders_keep_their_starting_weights_on_stiff_starts():
    """``100/(s^0.3+100)`` at dt = 1 ms (h^α λ = 12.6): the corrected block departs from the plain
    rule by 0.21 only, the starting weights stay, and over 1000 steps the RMS error is 80x smaller
    than the plain rule's (9.6e-5 against 7.9e-3; ``benchmarks/stiff_start.py``)."""
    y, _, rms = _end_error("100/(s^0.3+100)", 1e-3, "trapezoidal", 0.3, 100.0, 1000)
    y_plain, _, rms_plain = _end_error("100/(s^0.3+100)", 1e-3, "trapezoidal-plain", 0.3, 100.0, 1000)
    assert not np.array_equal(y, y_plain)
    assert rms < rms_plain / 50


def test_no_stiff_check_with_an_integer_order_state():
    """With a state of order 1 the corrected start stays (the plain trapezoid rings at h|λ| >> 1)."""
    st = CQStepper(np.array([0.5, 1.0]), "trapezoidal", 0.1, 20, np.zeros(2), forcing=np.ones((21, 2)))
    st.set_dynamics(np.array([[-100.0, 0.0], [1.0, -100.0]]))
    st.advance(20)
    assert not st.stiff_start
    assert st.m > 0


@pytest.mark.parametrize(
    ("x", "x_plain", "x0", "expected"),
    [
        (np.zeros((3, 1)), np.zeros((3, 1)), np.zeros(1), 0.0),
        (np.ones((3, 1)), np.zeros((3, 1)), np.zeros(1), math.inf),
        (np.full((3, 1), 1.5), np.ones((3, 1)), np.zeros(1), 0.5),
        (np.full((3, 1), 1.5), np.ones((3, 1)), np.full(1, 2.0), 0.25),
    ],
)
def test_departure(x, x_plain, x0, expected):
    assert startup.departure(x, x_plain, x0) == expected


def test_a_stiff_start_of_grunwald_letnikov_takes_the_plain_rule():
    """GL with starting weights, ``1000/(s^0.7+1000)`` at dt = 1 ms: with the weights kept the error
    after 1000 steps is 2.3 (RMS 3.8); the check gives the plain GL's 1.9e-6."""
    from frachybrid.timesim.methods import GrunwaldLetnikov

    G = "1000/(s^0.7+1000)"
    y, err, _ = _end_error(G, 1e-3, GrunwaldLetnikov(), 0.7, 1000.0, 1000)
    y_plain, _, _ = _end_error(G, 1e-3, GrunwaldLetnikov(starting_weights=False), 0.7, 1000.0, 1000)
    _, err_kept, _ = _end_error(G, 1e-3, GrunwaldLetnikov(stiff_check=False), 0.7, 1000.0, 1000)
    np.testing.assert_array_equal(y, y_plain)
    assert err < 1e-5
    assert err_kept > 1.0


def test_the_smallest_orders_converge_with_more_sweeps():
    """α = 0.01: starting weights up to 4.7e13; the refinement takes 15 sweeps (it stopped at 6
    before, with an error of 4e-8) and the error is 8.5e-13 against Mittag-Leffler."""
    import frachybrid as fh

    r = fh.step("1/(s^0.01+1)", 1.0, 1e-3)
    t = np.asarray(r.t)[1:]
    assert np.max(np.abs(r.y[1:] - RelaxationStep(0.01, 1.0, 1.0, 0.0)(t))) < 5e-12


def test_a_block_beyond_double_double_is_an_error():
    """Nine exponents 0.1..0.9 (weights up to 9e12): the refinement cannot converge, which used to
    give an error of 1e-2 silently; now a SolverError names the remedy."""
    import frachybrid as fh

    with pytest.raises(fh.SolverError, match="max_terms"):
        fh.step("1/(s^0.1+1)", 1.0, 1e-3, method=ProductTrapezoidal(max_terms=9))


@pytest.mark.parametrize("alpha", [1e-12, 1e-9, 1e-7, 1e-4, 0.02])
def test_orders_down_to_the_schemas_bound_step_correctly(alpha):
    """Orders the schema accepts (down to 1e-12): exponents found at once (the product of ranges took
    1e7 steps at 1e-7), the start-up block falls back to the plain rule where its weights cannot be
    formed, and the step response matches Mittag-Leffler."""
    import frachybrid as fh
    from frachybrid.timesim.weights import correction_exponents

    assert correction_exponents(np.array([alpha]))[:2] == pytest.approx([alpha, 2 * alpha])
    r = fh.step(f"1/(s^{alpha}+1)", 1.0, 1e-3)
    exact = RelaxationStep(alpha, 1.0, 1.0, 0.0)(r.t[1:])
    err = np.abs(r.y[1:] - exact)
    # α = 1e-4 takes the plain rule (its exponents α, 2α, ... are too close for starting weights):
    # first-step error ~ h^(1+α) · |u''| ≈ 2.5e-5, decaying to 1e-8 by t = 1 s
    assert err[0] < 5e-5
    assert np.max(err[r.t[1:] > 0.1]) < 1e-6


@pytest.mark.parametrize("alpha", [1e-4, 0.02, 0.08])
def test_a_small_order_reset_loop_runs(alpha):
    """A CI^α beside an integer-order plant (exponents k α + l nearly equal) raised SolverError or
    LinAlgError; its start-up block now takes the plain rule and the run converges in dt."""
    import frachybrid as fh

    loop = fh.Loop("0.93/(0.61*s+1)", fh.clegg(alpha=alpha))
    a = fh.simulate(loop, 1.0, 1e-3).y[-1]
    b = fh.simulate(loop, 1.0, 5e-4).y[-1]
    assert abs(a - b) < 1e-4
