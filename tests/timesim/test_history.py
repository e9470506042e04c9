"""The resumable convolution-quadrature stepper: growth, shared weights, factored start-up terms."""

from __future__ import annotations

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
    f = np.array([1.0, -0.5, 2.0, 0.25][: data.m])
    assert np.allclose(data.combine(f, n), full @ f, rtol=1e-10, atol=1e-13)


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


@pytest.mark.parametrize("fft_name", ["scipy", "fftw"])
def test_early_steps_do_not_inherit_the_ffts_rounding_of_the_starting_residuals(fft_name, monkeypatch):
    """Orders 1.3 and 0.6 (many correction exponents): the residuals behind the starting weights
    are differences of sums growing like n^(γ+α).  Summed by FFT alone, step 1 was 2-5 % off
    (0.007555 with scipy, 0.007733 with FFTW, against 0.007941); the direct sum of the early
    rows makes every back-end agree with an exact (direct) summation of all rows."""
    from frachybrid.timesim import fft, weights

    if fft_name == "fftw":
        pytest.importorskip("pyfftw")
    G = "(s^0.5+2)/(s^1.3+0.4*s^0.6+1)"
    history._BANKS.clear()
    with fft.use(fft_name):
        y = step_response(G)
    history._BANKS.clear()

    def direct(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        conv = np.convolve(a, b[: a.size])[: a.size]
        if out is None:
            return conv
        out[:] = conv
        return out

    monkeypatch.setattr(weights, "_convolve", direct)
    exact = step_response(G)
    history._BANKS.clear()
    np.testing.assert_allclose(y, exact, rtol=0, atol=1e-11)
    assert abs(y[1] - 0.0079422) < 2e-6  # dt = 1e-4 gives 0.00794222 at t = 2 ms


def step_response(G: str) -> np.ndarray:
    import frachybrid as fh

    return np.asarray(fh.step(G, 20.0, 2e-3).y)
