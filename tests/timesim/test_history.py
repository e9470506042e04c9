"""The resumable convolution-quadrature stepper: growth, shared weights, factored start-up terms."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from frachybrid.timesim import history
from frachybrid.timesim.history import CQStepper
from frachybrid.timesim.weights import starting_data, starting_weights, trapezoid_weights

A = np.array([[-1.0, 0.5], [-0.3, -2.0]])
ALPHA = np.array([0.6, 1.3])


def _forcing(n: int, h: float) -> np.ndarray:
    t = np.arange(n + 1) * h
    return np.c_[np.sin(3 * t), np.cos(t)]


def _run(n: int, h: float, capacity: int | None, monkeypatch) -> np.ndarray:
    b = _forcing(n, h)
    if capacity is None:
        st = CQStepper(ALPHA, "trapezoidal", h, n, np.array([1.0, 0.5]), forcing=b)
    else:
        monkeypatch.setattr(history, "INITIAL_CAPACITY", capacity)
        st = CQStepper(ALPHA, "trapezoidal", h, n, np.array([1.0, 0.5]))
    st.set_dynamics(A)

    def fill(s: CQStepper, a: int, c: int) -> None:
        s.bu[a:c] = b[a:c]

    while st.n < n:
        st.advance(n, None if capacity is None else fill)
    assert st.capacity == n
    return st.x


@pytest.mark.parametrize("capacity", [130, 777, 1000, 4096])
def test_growing_capacity_changes_no_result(capacity, monkeypatch):
    """Blocks cut at the old capacity owe the new rows their contributions (incl. FFT-sized ones)."""
    full = _run(20_000, 1e-4, None, monkeypatch)
    grown = _run(20_000, 1e-4, capacity, monkeypatch)
    assert np.max(np.abs(grown - full)) < 1e-13


def test_a_segment_allocates_what_it_uses(monkeypatch):
    monkeypatch.setattr(history, "INITIAL_CAPACITY", 256)
    st = CQStepper(ALPHA, "trapezoidal", 1e-3, 10**7, np.zeros(2))
    st.set_dynamics(A)
    while st.n < 1000:
        st.advance(1000)
    assert st.capacity < 4000
    assert st.x.shape[0] == st.capacity + 1


@pytest.mark.parametrize("alpha", [0.3, 0.45, 0.7])
def test_factored_starting_weights_equal_the_full_matrix(alpha):
    n = 3000
    w, s = trapezoid_weights(alpha, n)
    gammas = [g for g in (alpha, 2 * alpha) if g < 1]
    full = starting_weights(alpha, w, s, gammas, (1.0,), n)
    data = starting_data(alpha, w, s, gammas, (1.0,), n)
    assert np.allclose(data.weights(n + 1), full, rtol=0, atol=1e-12 * np.max(np.abs(full)))


def test_compiled_trapezoid_weights_match_the_closed_form_below_the_series():
    alpha, n = 0.45, 60
    w, s = trapezoid_weights(alpha, n)
    from scipy.special import gamma

    k = np.arange(1, 40, dtype=float)
    p = alpha + 1
    a = ((k + 1) ** p - 2 * k**p + (k - 1) ** p) / gamma(alpha + 2)
    c = ((k - 1) ** p - k**alpha * (k - p)) / gamma(alpha + 2)
    assert np.allclose(w[1:40], a, rtol=1e-13)
    assert np.allclose(s[1:40], c - a, rtol=1e-10, atol=1e-14)
    # the series part joins smoothly: second differences of log w stay small across k = 40
    lw = np.log(w[30:50])
    assert np.max(np.abs(np.diff(lw, 2))) < 1e-3


@pytest.mark.parametrize("alpha", [0.05, 0.45, 0.8, 1.3, 1.99])
def test_series_weights_match_the_closed_form_in_extended_precision(alpha):
    """From k = 40 on the weights come from Horner series with a number of terms fixed per range
    of k (12 at 40, 9 from 100, 6 from 1000): against the closed form in long double.  That
    reference loses about 4 eps k² / (p (p - 1)) to cancellation (eps of long double, p = α + 1),
    so each weight is checked to that bound plus 2e-15 (measured 1.2e-15 near k = 40 when ``k^{p-2}``
    was ``exp((p - 2) log k)``; numpy's power now)."""
    from scipy.special import gamma

    n = 2000
    w, s = trapezoid_weights(alpha, n)
    k = np.arange(40, n + 1).astype(np.longdouble)
    p = np.longdouble(alpha) + 1
    g = np.longdouble(gamma(alpha + 2))
    a = ((k + 1) ** p - 2 * k**p + (k - 1) ** p) / g
    c = ((k - 1) ** p - k ** (p - 1) * (k - p)) / g
    ref_err = 4 * np.finfo(np.longdouble).eps * k.astype(float) ** 2 / float(p * (p - 1))
    a, sc = a.astype(float), (c - a).astype(float)
    assert np.all(np.abs(w[40:] - a) <= (2e-15 + 2 * ref_err) * np.abs(a))
    assert np.all(np.abs(s[40:] - sc) <= (4e-15 + 4 * ref_err) * np.abs(sc))


@pytest.mark.parametrize("alpha", [0.1, 0.5, 0.8, 1.5])
def test_far_weights_are_correctly_rounded_to_a_few_ulp(alpha):
    """Far in the series range (k up to 10^6, where ``exp((p-2) log k)`` had lost up to 8 ulp) each
    weight and first-point correction is within 1e-15 relative of its 40-digit value (measured
    4.7e-16): the powers ``k^{p-2}`` come from numpy's vectorised power (within 0.66 ulp)."""
    mpmath = pytest.importorskip("mpmath")
    ctx = mpmath.MPContext()
    ctx.dps = 40
    n = 10**6
    w, s = trapezoid_weights(alpha, n)
    p = ctx.mpf(alpha + 1.0)  # the order the kernel is given (α + 1 rounded: 1e-16 ln k at k)
    g = ctx.gamma(p + 1)
    for k in (41, 997, 12_345, 99_991, 654_321, 10**6):
        K = ctx.mpf(k)
        a = ((K + 1) ** p - 2 * K**p + (K - 1) ** p) / g
        c = ((K - 1) ** p - K ** (p - 1) * (K - p)) / g - a
        assert abs(float((w[k] - a) / a)) < 1e-15
        assert abs(float((s[k] - c) / c)) < 1e-15


def test_powers_of_the_start_up_terms():
    """``n^e`` by rows of exponents (``0^e = 0`` for ``e > 0``, ``0^0 = 1``), as the kernels use them."""
    from frachybrid.timesim.history import _powers

    pw = _powers(np.array([0.0, 0.8, 1.6]), 0, 5)
    n = np.arange(5.0)
    assert pw.shape == (3, 5)
    assert np.array_equal(pw[0], np.ones(5))
    assert np.array_equal(pw[1:, 0], [0.0, 0.0])
    assert np.allclose(pw[1:], n[None, :] ** np.array([[0.8], [1.6]]), rtol=2e-16, atol=0)


@pytest.mark.parametrize("fft_name", ["scipy", "fftw"])
def test_early_steps_do_not_depend_on_the_fft(fft_name):
    """Orders 1.3 and 0.6 (six correction exponents).  The starting weights enter every row after
    the start-up block as a virtual source of the history (no residual is convolved over the
    horizon), so both FFT back-ends agree to rounding.  When the residuals were made by one FFT
    over the horizon, step 1 was 0.007555 with scipy and 0.007733 with FFTW."""
    from frachybrid.timesim import fft

    if fft_name == "fftw":
        pytest.importorskip("pyfftw")
    G = "(s^0.5+2)/(s^1.3+0.4*s^0.6+1)"
    history._BANKS.clear()
    with fft.use("scipy"):
        ref = step_response(G)
    history._BANKS.clear()
    with fft.use(fft_name):
        y = step_response(G)
    history._BANKS.clear()
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-11)
    assert abs(y[1] - START_STEP_1.value) < START_STEP_1.tolerance


@dataclass(frozen=True)
class Reference:
    value: float
    tolerance: float
    source: str


#: Step 1 of ``(s^0.5+2)/(s^1.3+0.4 s^0.6+1)`` at dt = 2 ms.
START_STEP_1 = Reference(
    0.0078994773112,
    1e-11,
    "the start-up block solved in 40-digit arithmetic (mpmath) with the trapezoid weights in 40 "
    "digits gives 0.00789947731125, with the float64 weights the scheme uses 0.00789947731047.  "
    "The block is ill-conditioned (six correction exponents, starting weights up to 6e8); solved "
    "in plain float64, step 1 was 0.0079283, and 1e-15 changes of its residuals moved it by 4e-4",
)


@pytest.mark.parametrize("alpha", [0.4, 0.8, 1.5])
def test_virtual_starting_source_equals_lubichs_starting_weights(alpha):
    """After the start-up block the stepper carries the starting weights as a virtual source;
    each row equals Lubich's explicit form ``Σ w_{n-j} f_j + s_n f_0 + Σ_j W[n, j] f_j`` (the
    weights of all rows, residuals summed directly), solved here step by step."""
    from frachybrid.timesim.weights import correction_exponents, trapezoid_weights

    h, n, lam = 0.01, 700, -1.3
    st = CQStepper(np.array([alpha]), "trapezoidal", h, n, np.array([0.5]), forcing=np.ones((n + 1, 1)))
    st.set_dynamics(np.array([[lam]]))
    while st.n < n:
        st.advance(n)
    w, s = trapezoid_weights(alpha, n)
    gam = correction_exponents(np.array([alpha]))
    W = starting_weights(alpha, w, s, gam, (0.0, 1.0), n)  # every row, summed directly
    m = W.shape[1]
    x = st.x[:, 0].copy()
    ha = h**alpha
    for k in range(m + 1, n + 1):
        f = lam * x[:k] + 1.0
        known = w[k - np.arange(1, k)] @ f[1:k] + (w[k] + s[k]) * f[0] + W[k] @ f[1 : m + 1]
        # x_k = 0.5 + ha (known + w_0 (lam x_k + 1))
        x[k] = (0.5 + ha * (known + w[0])) / (1.0 - ha * w[0] * lam)
    np.testing.assert_allclose(st.x[:, 0], x, rtol=0, atol=1e-12)


def step_response(G: str) -> np.ndarray:
    import frachybrid as fh

    return np.asarray(fh.step(G, 20.0, 2e-3).y)


@dataclass(frozen=True)
class Samples:
    t: tuple[float, ...]
    y: tuple[float, ...]
    source: str


#: Unit-step response of ``(s^0.5+2)/(s^1.3+0.4 s^0.6+1)`` (orders 0.5, 0.1 and 0.7 in its
#: realisation: six correction exponents) at ``t`` seconds.
TALBOT_STEP = Samples(
    (0.004, 0.02, 0.1, 0.5, 1.0, 2.0),
    (
        0.0141792374861069,
        0.0564215954972064,
        0.238539671256402,
        0.984158296512503,
        1.61380455192633,
        2.17567007631814,
    ),
    "mpmath.invertlaplace(G(s)/s, t, method='talbot') at 30 digits (40 digits agree to 1e-41)",
)


#: Errors of the step response of :data:`TALBOT_STEP` at its sample times (max over them) per dt.
TALBOT_ERRORS = Samples(
    (4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4),
    (1.9e-4, 3.1e-5, 5.4e-6, 1.0e-6, 2.1e-7),
    "measured with the start-up block in double-double (agrees with a 40-digit block to 4e-13); "
    "with the block in float64 they were 8.3e-5, 6.5e-6, 4.8e-6, 4.0e-6, 5.3e-6: rounding, "
    "not discretisation, set them from dt = 2 ms on",
)


def test_many_starting_exponents_converge_at_order_two():
    """The system whose start-up block is the most ill-conditioned in the suite (starting weights up
    to 6e8): against the inverse Laplace transform, the error falls at the method's order 2 or
    better down to dt = 0.25 ms (measured 2.46), each within 10 % of the recorded value."""
    import frachybrid as fh
    from tests.timesim.reference import order_of

    errors = []
    for dt in TALBOT_ERRORS.t:
        r = fh.step("(s^0.5+2)/(s^1.3+0.4*s^0.6+1)", 2.0, dt)
        idx = [round(t / dt) for t in TALBOT_STEP.t]
        errors.append(float(np.max(np.abs(r.y[idx] - np.array(TALBOT_STEP.y)))))
    assert 2.3 < order_of(errors, list(TALBOT_ERRORS.t)) < 2.6
    np.testing.assert_allclose(errors, TALBOT_ERRORS.y, rtol=0.1)


def test_the_reversed_weights_lead_with_the_zeros_the_leaf_groups_touch():
    """The compiled leaves sum ``_JAM`` steps per pass; the reversed weight rows carry one zero lag
    fewer than that in front (a mismatch would read past the row or into used lags)."""
    from frachybrid.timesim import kernels
    from frachybrid.timesim.history import LEAD_ZEROS

    assert kernels._JAM - 1 == LEAD_ZEROS
    st = CQStepper(np.array([0.6]), "trapezoidal", 0.01, 600, np.zeros(1))
    assert np.array_equal(st.wr[0, :LEAD_ZEROS], np.zeros(LEAD_ZEROS))
    assert st.wr[0, -1] == st.wu[0, 0]


@pytest.mark.parametrize("fft_name", ["scipy", "fftw"])
def test_a_long_run_holds_at_most_58_bytes_per_step_beyond_its_outputs(fft_name, monkeypatch):
    """Memory of a long run (issue 13: at most 64 bytes per step at 10^7 steps, where FFTW's plans,
    which the tracer does not see, add about 3): numpy's traced peak, with the bank private as for
    10^7 steps.  Measured 52.7-53.3 bytes per step at 2^20 steps; before session 7 it was 64.5 (a
    kept view of the first-point corrections, and the horizon-cut last block in one transform)."""
    import tracemalloc

    import frachybrid as fh
    from frachybrid.timesim import fft

    if fft_name == "fftw":
        pytest.importorskip("pyfftw")
    monkeypatch.setattr(history, "PRIVATE_FROM", 1 << 16)
    n, dt = 1 << 20, 1e-4
    with fft.use(fft_name):
        fh.step("1/(s^0.8+1)", 1000 * dt, dt)  # compiled and planned before the count
        tracemalloc.start()
        try:
            r = fh.step("1/(s^0.8+1)", n * dt, dt)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert (peak - r.t.nbytes - r.y.nbytes) / n <= 58


@pytest.mark.parametrize("d", [1, 2])
def test_a_singular_implicit_step_is_a_solver_error_naming_the_step(d):
    """``h^α w_0 λ = 1`` leaves the implicit step without a unique solution: a typed error, not
    numpy's ``LinAlgError`` (one state took that path through ``inv``, as two states do)."""
    import frachybrid as fh

    probe = CQStepper(np.full(d, 0.5), "trapezoidal", 0.01, 100, np.zeros(d))
    lam = 1.0 / (probe.ha[0] * probe.w0[0])
    A = np.diag([lam] + [-1.0] * (d - 1))
    with pytest.raises(fh.SolverError, match=r"singular at h=0\.01"):
        fh.solve_fde(A, 0.5, np.ones(d), 1.0, 0.01, method="trapezoidal")


@pytest.mark.parametrize("m", [0.1, 1.0, 1.7])
def test_two_virtual_samples_of_a_constant_kernel_are_the_least_squares_ones(m):
    """α = 1: the 2x2 matrix of the two virtual samples is singular (four equal weights); the
    closed-form rank-one pseudo-inverse gives lstsq's solution (half of the least-squares sum each)."""
    from fractions import Fraction

    for c0, c1 in [(1.0, 1.0), (0.3, -0.7), (-2.5, 1e-3)]:
        v = history._two_samples(m, m, m, m, c0, c1)
        exact = float((Fraction(c0) + Fraction(c1)) / (4 * Fraction(m)))
        ref = np.linalg.lstsq(np.full((2, 2), m), np.array([c0, c1]), rcond=1e-10)[0]
        scale = (abs(c0) + abs(c1)) / (4 * m)
        assert abs(v[0] - exact) <= 4e-16 * scale
        assert abs(v[1] - exact) <= 4e-16 * scale
        np.testing.assert_allclose(v, ref, rtol=0, atol=4e-15 * scale)


def test_kept_sub_step_moments_change_no_result_beyond_rounding(monkeypatch):
    """A sampled loop on a fractional plant puts every sample on a grid point: one set of sub-step
    moments serves them all (made in steps, without the absolute times' rounding)."""
    import frachybrid as fh

    C = fh.discretize(fh.fpi(0.138, 0.0673, 0.71), 2.5e-3, "oustaloup-tustin")
    loop = fh.Loop("1/(s^0.5+1)", C)
    made = []
    real = CQStepper._moments
    monkeypatch.setattr(CQStepper, "_moments", lambda self, *a: made.append(1) or real(self, *a))
    kept = fh.simulate(loop, 5.0, 1.25e-3, sampled="event-loop")
    assert len(made) == 1  # every sample on a grid point
    monkeypatch.setattr(history, "MOMENTS_KEPT", 0)
    fresh = fh.simulate(loop, 5.0, 1.25e-3, sampled="event-loop")
    assert len(made) > 1000
    np.testing.assert_allclose(kept.y, fresh.y, rtol=0, atol=1e-13)
