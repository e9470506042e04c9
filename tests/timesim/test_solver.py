from __future__ import annotations

import control
import numpy as np
import pytest

import frachybrid as fh
from frachybrid.timesim.methods import METHODS, get_method
from frachybrid.timesim.solver import solve_linear
from tests.timesim.reference import ImpulseOneOverSAlphaPlusOne, RelaxationStep, ml, order_of


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8, 1.0, 1.5])
@pytest.mark.parametrize(("lam", "c", "y0"), [(1.0, 1.0, 0.0), (2.0, 0.5, 1.0)])
def test_relaxation_against_mittag_leffler(alpha, lam, c, y0):
    ref = RelaxationStep(alpha, lam, c, y0)
    r = fh.solve_fde([[-lam]], alpha, [y0], 10.0, 1e-3, lambda t: np.full((t.size, 1), c))
    err = np.max(np.abs(r.x[:, 0] - ref(r.t)))
    assert err < (2e-5 if alpha < 0.6 else 2e-6)


def test_issue_target_half_order_step():
    """D^0.5 y = -y + 1 on [0, 10] with N = 1e5: max error <= 1e-8 (plain trapezoid: ~1.4e-5)."""
    ref = RelaxationStep(0.5, 1.0, 1.0, 0.0)
    r = fh.solve_fde([[-1.0]], 0.5, [0.0], 10.0, 1e-4, lambda t: np.ones((t.size, 1)))
    assert np.max(np.abs(r.y - ref(r.t))) <= 1e-8
    plain = fh.solve_fde([[-1.0]], 0.5, [0.0], 10.0, 1e-4, np.ones((100001, 1)), method="trapezoidal-plain")
    assert np.max(np.abs(plain.y - ref(plain.t))) > 1e-6


@pytest.mark.parametrize("name", ["gl", "trapezoidal"])
@pytest.mark.parametrize("alpha", [0.5, 0.8, 1.0, 1.5])
def test_convergence_order(name, alpha):
    method = get_method(name)
    ref = RelaxationStep(alpha, 1.0, 1.0, 0.0)
    steps, errors = [], []
    for n in (500, 1000, 2000, 4000):
        dt = 5.0 / n
        r = fh.solve_fde([[-1.0]], alpha, [0.0], 5.0, dt, np.ones((n + 1, 1)), method=method)
        steps.append(dt)
        errors.append(float(np.max(np.abs(r.y - ref(r.t)))))
    assert order_of(errors, steps) >= method.order - 0.25


@pytest.mark.parametrize("alpha", [0.5, 0.8, 1.5])
def test_step_of_transfer_function(alpha):
    g = fh.tf(f"1/(s^{alpha}+1)")
    r = fh.step(g, 5.0, 1e-3)
    np.testing.assert_allclose(r.y, 1 - ml(alpha, 1.0, -(r.t**alpha)), atol=1e-6)


@pytest.mark.parametrize(("alpha", "tol"), [(0.3, 2e-5), (0.5, 2e-6), (0.8, 2e-7), (1.0, 2e-6), (1.5, 2e-6)])
def test_impulse_of_transfer_function(alpha, tol):
    r = fh.impulse(fh.tf(f"1/(s^{alpha}+1)"), 5.0, 1e-3)
    np.testing.assert_allclose(r.y[1:], ImpulseOneOverSAlphaPlusOne(alpha)(r.t[1:]), atol=tol, rtol=0)
    if alpha < 1:
        assert r.y[0] == np.inf


def test_impulse_with_a_dirac_is_refused():
    with pytest.raises(fh.ModelError, match="delta"):
        fh.impulse(fh.tf("(s^0.5+2)/(s^0.5+1)"), 1.0)


def test_two_state_mixed_orders():
    """Decoupled mixed orders (each an exact ML), coupled through B only."""
    A = np.array([[-1.0, 0.0], [0.0, -2.0]])
    r = fh.solve_fde(A, [0.6, 1.2], [1.0, 0.5], 4.0, 1e-3)
    np.testing.assert_allclose(r.x[:, 0], ml(0.6, 1.0, -(r.t**0.6)), atol=1e-6)
    np.testing.assert_allclose(r.x[:, 1], 0.5 * ml(1.2, 1.0, -2 * r.t**1.2), atol=1e-6)


def test_coupled_commensurate_system_against_eigen_decomposition():
    """D^α x = A x, x(0)=x0 with diagonalisable A: x = V E_α(Λ t^α) V^{-1} x0."""
    A = np.array([[-1.0, 0.5], [0.2, -2.0]])
    lam, V = np.linalg.eig(A)
    x0 = np.array([1.0, -1.0])
    c = np.linalg.solve(V, x0)
    r = fh.solve_fde(A, 0.7, x0, 3.0, 1e-3)
    exact = np.stack([ml(0.7, 1.0, lam[k] * r.t**0.7) for k in range(2)], axis=1) * c[None, :]
    np.testing.assert_allclose(r.x, (V @ exact.T).T.real, atol=1e-6)


def test_integer_order_matches_python_control():
    G = fh.tf("3e6/(s^2+1810*s+1e6)")
    t = np.linspace(0, 0.01, 2001)
    u = np.sin(2000 * t)
    mine = fh.lsim(G, u, t)
    assert mine.method == "exact-lti"
    ref = control.forced_response(control.ss(G.to_control()), t, u)
    np.testing.assert_allclose(mine.y, ref.outputs, atol=1e-10 * np.max(np.abs(ref.outputs)))


def test_integer_order_trapezoid_matches_matrix_exponential():
    G = fh.tf("1/(s^2+s+1)")
    a = fh.step(G, 10.0, 1e-3)
    b = fh.step(G, 10.0, 1e-3, method=fh.ProductTrapezoidal())
    assert np.max(np.abs(a.y - b.y)) < 1e-6


def test_fft_history_matches_direct(monkeypatch):
    import frachybrid.timesim.history as sv

    A = np.array([[-1.0, 0.3], [-0.2, -0.5]])
    b = np.column_stack([np.ones(4097), np.sin(np.arange(4097) * 1e-3)])
    ref = solve_linear(A, np.array([0.6, 0.9]), b, np.zeros(2), 1e-3, 4096)
    monkeypatch.setattr(sv, "DIRECT_LIMIT", 10**12)
    direct = solve_linear(A, np.array([0.6, 0.9]), b, np.zeros(2), 1e-3, 4096)
    np.testing.assert_allclose(ref.x, direct.x, atol=1e-12, rtol=0)


def test_realize_matches_frequency_response():
    for text in ["1/(s^1.5+0.5*s^0.71+1)", "(s^0.3+2)/(s^0.9+s^0.3+1)", "(2*s+1)/(s+3)", "1/(s^4.5+1)"]:
        g = fh.tf(text)
        sys = fh.realize(g)
        w = np.array([0.1, 1.0, 7.0])
        np.testing.assert_allclose(sys.freqresp(w), g.freqresp(w), rtol=1e-10)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": -1.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"t_final": 0.0}, "t_final"),
        ({"t_final": 1.0, "dt": 0.3}, "whole number"),
    ],
)
def test_step_errors(kwargs, match):
    args = {"t_final": 1.0, "dt": 0.01} | kwargs
    with pytest.raises(fh.SolverError, match=match):
        fh.step(fh.tf("1/(s+1)"), args["t_final"], args["dt"])


def test_other_errors():
    with pytest.raises(fh.SolverError, match="valid names"):
        fh.step(fh.tf("1/(s+1)"), 1.0, 0.1, method="rk4")
    with pytest.raises(fh.ModelError, match="improper"):
        fh.step(fh.tf("s^1.5/(s+1)"), 1.0, 0.1)
    with pytest.raises(fh.ModelError, match="alpha"):
        fh.FractionalStateSpace([[-1.0]], [1.0], [1.0], 0.0, 2.5)
    t = np.linspace(0, 1, 11)
    with pytest.raises(fh.SolverError, match="non-finite"):
        fh.lsim(fh.tf("1/(s+1)"), np.full(11, np.nan), t)
    with pytest.raises(fh.SolverError, match="uniformly"):
        fh.lsim(fh.tf("1/(s+1)"), np.ones(3), [0.0, 0.1, 0.3])
    with pytest.raises(fh.SolverError, match="orders"):
        solve_linear(np.array([[-1.0]]), np.array([0.0]), np.ones((3, 1)), np.zeros(1), 0.1, 2)


def test_registry_lists_names():
    assert {"gl", "trapezoidal"} <= set(METHODS)
    assert get_method(fh.GrunwaldLetnikov()).order == 1.0


def test_time_response_helpers():
    r = fh.step(fh.tf("1/(s^0.5+1)"), 1.0, 0.01)
    df = r.to_pandas()
    assert list(df.columns[:2]) == ["y", "u"]
    assert r.plot() is not None


def _manufactured(alpha, power):
    """y = t^p solves D^α y = Γ(p+1)/Γ(p+1-α) t^{p-α} + y² - t^{2p} (nonlinear), y(0) = y'(0) = 0."""
    from scipy.special import gamma

    c = gamma(power + 1) / gamma(power + 1 - alpha)
    return lambda t, y: c * t ** (power - alpha) + y**2 - t ** (2 * power)


@pytest.mark.parametrize(
    ("alpha", "power", "iterations", "expected"),
    [(0.5, 2, 1, 1.5), (0.8, 2, 1, 1.8), (1.0, 2, 1, 2.0), (0.5, 2, 2, 2.0), (1.5, 3, 1, 2.0)],
)
def test_nonlinear_pece_order(alpha, power, iterations, expected):
    """Diethelm-Ford-Freed: order min(2, 1+α) with one corrector; 2 with more (smooth f)."""
    f = _manufactured(alpha, power)
    steps, errors = [], []
    for n in (200, 400, 800, 1600):
        r = fh.solve_fde(f, alpha, [0.0], 1.0, 1.0 / n, corrector_iterations=iterations)
        steps.append(1.0 / n)
        errors.append(float(np.max(np.abs(r.y - r.t**power))))
    assert order_of(errors, steps) >= expected - 0.25


def test_nonlinear_matches_linear_on_a_linear_problem():
    lin = fh.solve_fde([[-1.0]], 0.7, [1.0], 2.0, 1e-3, method="trapezoidal-plain")
    non = fh.solve_fde(lambda t, x: -x, 0.7, [1.0], 2.0, 1e-3, corrector_iterations=30)
    np.testing.assert_allclose(non.y, lin.y, atol=1e-10)


def test_nonlinear_errors():
    with pytest.raises(fh.SolverError, match="non-finite"):
        fh.solve_fde(lambda t, x: x * np.nan, 0.5, [1.0], 1.0, 0.1)
    with pytest.raises(fh.SolverError, match="corrector_iterations"):
        fh.solve_fde(lambda t, x: -x, 0.5, [1.0], 1.0, 0.1, corrector_iterations=0)
