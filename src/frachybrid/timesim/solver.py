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
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import SolverError
from frachybrid.timesim import fft
from frachybrid.timesim import indicator as layout
from frachybrid.timesim.history import CQStepper
from frachybrid.timesim.lti import foh_step
from frachybrid.timesim.methods import Method, get_method

kernels = lazy_module("frachybrid.timesim.kernels")
__all__ = ["LinearSolution", "solve_linear", "solve_lti_exact", "solve_nonlinear"]


@dataclass(frozen=True)
class LinearSolution:
    """States ``x`` (``(N+1, n)``) on ``t_n = n dt`` and diagnostics."""

    x: NDArray[np.float64]
    method: str
    starting_exponents: tuple[float, ...]
    dt: float

    @cached_property
    def t(self) -> NDArray[np.float64]:
        """The grid in seconds (made when first read: callers with a grid of their own never pay
        for one)."""
        t = np.arange(self.x.shape[0], dtype=float)
        t *= self.dt
        return t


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
    b = np.asarray(b, dtype=float)  # not copied: a broadcast view of a constant input stays one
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
    # a known additive term enters T: fold it into the forcing's Volterra image exactly by
    # solving for z = x - g, with D^α z = A z + (b + A g) (g is given on the grid)
    forcing = b if source is None else np.ascontiguousarray(b + src @ A.T)
    with fft.scope():
        st = CQStepper(alpha, meth, float(dt), n_steps, x0, x1=v0, forcing=forcing)
        st.set_dynamics(A)
        while st.n < n_steps:
            st.advance(n_steps)
    x = st.x if source is None else st.x + src
    return LinearSolution(x, type(meth).__name__, st.gammas, float(dt))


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


_INACTIVE = np.zeros(layout.IND_SIZE)


def _NO_ROW(d: int) -> NDArray[np.float64]:
    return np.zeros(d)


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
    jit: bool | None = None,
) -> LinearSolution:
    """Predictor–corrector solution of ``D^{α_i} x_i = f_i(t, x)`` (Diethelm–Ford–Freed PECE).

    Predictor: explicit product rectangle rule; corrector: the method's weights (trapezoid or GL),
    applied ``corrector_iterations`` times.  Both history sums use the nested-block FFT splitting
    (both weight sets convolved from one transform of each block).  Starting weights are not used:
    the order is ``min(2, 1 + α)`` for smooth solutions with one corrector iteration (Diethelm, Ford
    and Freed 2004) and the method's order with more.  See :mod:`frachybrid.timesim.nonlinear`.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> array (d,)``; ``t`` in seconds.
    alpha, x0, dt, n_steps, method, x1
        As in :func:`solve_linear`.
    corrector_iterations : int
        Corrector evaluations per step (>= 1).
    jit : bool or None
        Compile ``f`` with numba and run the leaf compiled: ``True`` tries it always, ``False``
        never, ``None`` (default) for runs of at least
        :data:`frachybrid.timesim.nonlinear.JIT_FROM` steps.  An ``f`` numba cannot compile (or
        whose compiled values differ from Python's) runs in Python either way.
    """
    from frachybrid.timesim.nonlinear import pece

    meth = get_method(method)
    alpha = np.asarray(alpha, dtype=float).reshape(-1)
    d = alpha.size
    _check_inputs(np.zeros((d, d)), alpha, dt, n_steps)
    if not isinstance(corrector_iterations, int) or corrector_iterations < 1:
        raise SolverError(f"corrector_iterations must be an integer >= 1, got {corrector_iterations!r}")
    if jit is not None and not isinstance(jit, bool):
        raise SolverError(f"jit must be True, False or None, got {jit!r}")
    x0 = np.asarray(x0, dtype=float).reshape(d)
    v0 = np.zeros(d) if x1 is None else np.asarray(x1, dtype=float).reshape(d)
    _, x, compiled = pece(f, alpha, x0, v0, dt, n_steps, meth, corrector_iterations, jit)
    name = type(meth).__name__ + "-PECE" + ("[compiled]" if compiled else "")
    return LinearSolution(x, name, (), float(dt))
