"""Solvers for linear Caputo systems ``D^{α_i} x_i = (A x + b(t))_i`` on a uniform grid.

The history sum of the convolution schemes is evaluated with the nested block splitting of
Hairer, Lubich and Schlichte, implemented once in :class:`frachybrid.timesim.history.CQStepper`
(compiled leaves, FFT blocks, weights shared per order).  Cost O(N log² N), memory O(N).
Integer-order LTI systems are stepped exactly by the first-order-hold matrix exponential of
:mod:`frachybrid.timesim.lti`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import fftconvolve

from frachybrid.errors import SolverError
from frachybrid.timesim import kernels
from frachybrid.timesim.history import CQStepper
from frachybrid.timesim.lti import foh_step
from frachybrid.timesim.methods import Method, get_method
from frachybrid.timesim.weights import rectangle_weights

__all__ = ["LinearSolution", "solve_linear", "solve_lti_exact", "solve_nonlinear"]


@dataclass(frozen=True)
class LinearSolution:
    """States ``x`` (``(N+1, n)``) on ``t`` (``N+1`` seconds) and diagnostics."""

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    method: str
    starting_exponents: tuple[float, ...]


def _check_inputs(A: NDArray[np.float64], alpha: NDArray[np.float64], dt: float, n_steps: int) -> None:
    if not (isinstance(dt, float) and math.isfinite(dt) and dt > 0):
        raise SolverError(f"dt must be a finite positive number of seconds, got {dt!r}")
    if n_steps < 1:
        raise SolverError(f"need at least one step, got n_steps={n_steps}")
    if np.any(~np.isfinite(alpha)) or np.any(alpha <= 0) or np.any(alpha > 2):
        raise SolverError(f"orders alpha must lie in (0, 2], got {alpha.tolist()}")
    if not np.all(np.isfinite(A)):
        raise SolverError("A must be finite")


def solve_linear(
    A: NDArray[np.float64],
    alpha: NDArray[np.float64],
    b: NDArray[np.float64],
    x0: NDArray[np.float64],
    dt: float,
    n_steps: int,
    method: str | Method = "trapezoidal",
    *,
    x1: NDArray[np.float64] | None = None,
    source: NDArray[np.float64] | None = None,
) -> LinearSolution:
    """Solve ``D^{α_i} x_i = (A x + b_n)_i`` on ``t_n = n dt``, ``n = 0..n_steps``.

    Parameters
    ----------
    A : (d, d) array
    alpha : (d,) array
        Orders in (0, 2].
    b : (n_steps + 1, d) array
        Forcing sampled on the grid (e.g. ``B u(t_n)``).
    x0 : (d,) array
        Initial values ``x(0)``.
    dt : float
        Step in seconds.
    n_steps : int
    method : str or Method
    x1 : (d,) array, optional
        Initial derivatives ``x'(0)`` for components with ``α > 1`` (default 0).
    source : (n_steps + 1, d) array, optional
        A known term ``g(t_n)`` added to the Volterra equation,
        ``x = x0 + t x1 + g + I^α(A x + b)``, with ``g(0) = 0``.

    Returns
    -------
    LinearSolution
    """
    meth = get_method(method)
    A = np.ascontiguousarray(A, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    d = A.shape[0]
    _check_inputs(A, alpha, dt, n_steps)
    b = np.ascontiguousarray(b, dtype=float)
    if b.shape != (n_steps + 1, d):
        raise SolverError(f"forcing must have shape {(n_steps + 1, d)}, got {b.shape}")
    if not np.all(np.isfinite(b)):
        raise SolverError("forcing (input) contains non-finite values")
    x0 = np.asarray(x0, dtype=float).reshape(d)
    v0 = None if x1 is None else np.asarray(x1, dtype=float).reshape(d)
    if not (np.all(np.isfinite(x0)) and (v0 is None or np.all(np.isfinite(v0)))):
        raise SolverError("initial values must be finite")
    if source is not None:
        src = np.asarray(source, dtype=float)
        if src.shape != (n_steps + 1, d) or not np.all(np.isfinite(src)):
            raise SolverError(f"source must be finite with shape {(n_steps + 1, d)}")
    st = CQStepper(alpha, meth, float(dt), n_steps, x0, x1=v0)
    st.set_dynamics(A)
    st.bu = b
    if source is not None:
        # a known additive term enters T: fold it into the forcing's Volterra image exactly by
        # solving for z = x - g, with D^α z = A z + (b + A g) (g is given on the grid)
        st.bu = np.ascontiguousarray(b + src @ A.T)

    def fill(_s: CQStepper, _a: int, _b: int) -> None:
        return None

    while st.n < n_steps:
        st.advance(n_steps, fill)
    x = st.x if source is None else st.x + src
    return LinearSolution(st.time(np.arange(n_steps + 1)), x, type(meth).__name__, st.gammas)


def solve_lti_exact(
    A: NDArray[np.float64], B: NDArray[np.float64], u: NDArray[np.float64], x0: NDArray[np.float64], dt: float
) -> NDArray[np.float64]:
    """Exact integer-order LTI steps ``x' = A x + B u``, first-order hold on ``u`` (shape ``(N+1, p)``)."""
    step = foh_step(np.asarray(A, dtype=float), np.asarray(B, dtype=float), dt)
    u = np.ascontiguousarray(u, dtype=float)
    x = np.zeros((u.shape[0], A.shape[0]))
    x[0] = np.asarray(x0, dtype=float)
    kernels.lti_scan(step.Ad, step.G0, step.G1, u, x, 0.0, dt, _NO_ROW(A.shape[0]), np.zeros(1), _INACTIVE)
    return x


_INACTIVE = np.zeros(kernels.IND_SIZE)


def _NO_ROW(d: int) -> NDArray[np.float64]:
    return np.zeros(d)


#: Steps per leaf of the nonlinear solver (its leaf is a Python loop calling ``f``).
NONLINEAR_LEAF = 64


def solve_nonlinear(
    f: Any,
    alpha: NDArray[np.float64],
    x0: NDArray[np.float64],
    dt: float,
    n_steps: int,
    method: str | Method = "trapezoidal",
    *,
    x1: NDArray[np.float64] | None = None,
    corrector_iterations: int = 1,
) -> LinearSolution:
    """Predictor–corrector solution of ``D^{α_i} x_i = f_i(t, x)`` (Diethelm–Ford–Freed PECE).

    Predictor: explicit product rectangle rule; corrector: the method's weights
    (trapezoid or GL), applied ``corrector_iterations`` times.  Both history sums
    use the nested-block FFT splitting of :func:`solve_linear` (the two weight
    sets are stacked and convolved together); only the leaf loop, which calls
    the Python function ``f``, runs in Python.  Starting weights are not used:
    the order is ``min(2, 1 + α)`` for smooth solutions with one corrector
    iteration (Diethelm, Ford and Freed 2004) and the method's order with more.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> array (d,)``; ``t`` in seconds.
    alpha, x0, dt, n_steps, method, x1
        As in :func:`solve_linear`.
    corrector_iterations : int
        Corrector evaluations per step (>= 1).
    """
    meth = get_method(method)
    alpha = np.asarray(alpha, dtype=float).reshape(-1)
    d = alpha.size
    _check_inputs(np.zeros((d, d)), alpha, dt, n_steps)
    if not isinstance(corrector_iterations, int) or corrector_iterations < 1:
        raise SolverError(f"corrector_iterations must be an integer >= 1, got {corrector_iterations!r}")
    N = n_steps
    t = np.arange(N + 1, dtype=float) * dt
    x0 = np.asarray(x0, dtype=float).reshape(d)
    v0 = np.zeros(d) if x1 is None else np.asarray(x1, dtype=float).reshape(d)
    wc = np.empty((d, N + 1))
    sc = np.empty((d, N + 1))
    wp = np.empty((d, N + 1))
    for i, a in enumerate(alpha):
        wc[i], sc[i] = meth.weights(float(a), N)
        wp[i] = rectangle_weights(float(a), N)
    ha = np.asarray(dt**alpha, dtype=float)
    taylor = x0[None, :] + np.where(alpha > 1, 1.0, 0.0)[None, :] * v0[None, :] * t[:, None]

    def rhs(tn: float, xn: NDArray[np.float64]) -> NDArray[np.float64]:
        val = np.asarray(f(tn, xn), dtype=float).reshape(d)
        if not np.all(np.isfinite(val)):
            raise SolverError(f"f returned non-finite values at t={tn!r}")
        return val

    x = np.zeros((N + 1, d))
    F = np.zeros((N + 1, 2 * d))  # f duplicated: columns [corrector | predictor]
    x[0] = x0
    f0 = rhs(0.0, x0)
    extra_c = (wc + sc).T * f0[None, :]
    extra_p = wp.T * f0[None, :]
    W = np.ascontiguousarray(np.vstack([wc, wp]))
    hist = np.zeros((N + 1, 2 * d))

    def leaf(n1: int, n2: int) -> None:
        for n in range(max(n1, 1), n2):
            lags = n - np.arange(n1, n)
            local = (W[:, lags] * F[n1:n].T).sum(axis=1) if n > n1 else np.zeros(2 * d)
            Hc = hist[n, :d] + local[:d]
            Hp = hist[n, d:] + local[d:]
            xn = taylor[n] + ha * (Hp + extra_p[n])
            fn = rhs(t[n], xn)
            for _ in range(corrector_iterations):
                xn = taylor[n] + ha * (Hc + extra_c[n] + wc[:, 0] * fn)
                fn = rhs(t[n], xn)
            x[n] = xn
            F[n, :d] = fn
            F[n, d:] = fn

    def split(n1: int, n2: int) -> None:
        if n2 - n1 <= NONLINEAR_LEAF:
            leaf(n1, n2)
            return
        mid = (n1 + n2) // 2
        split(n1, mid)
        conv = fftconvolve(F[n1:mid], W[:, : n2 - n1].T, axes=0)
        hist[mid:n2] += conv[mid - n1 : n2 - n1]
        split(mid, n2)

    split(1, N + 1)
    return LinearSolution(t, x, type(meth).__name__ + "-PECE", ())
