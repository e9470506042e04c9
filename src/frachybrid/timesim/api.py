"""User-facing time responses: ``step``, ``impulse``, ``lsim``, ``solve_fde``."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid import _checks
from frachybrid.errors import DivergenceWarning, ModelError, SolverError
from frachybrid.models.statespace import FractionalStateSpace, realize
from frachybrid.models.transfer import FractionalTransferFunction
from frachybrid.timesim.methods import Method, get_method
from frachybrid.timesim.solver import solve_linear, solve_lti_exact, solve_nonlinear

__all__ = ["TimeResponse", "impulse", "lsim", "solve_fde", "step"]


@dataclass(frozen=True)
class TimeResponse:
    """A simulated time response.

    Attributes
    ----------
    t : ndarray
        Times in seconds.
    y : ndarray
        Output.
    u : ndarray
        Input.
    x : ndarray
        States, shape ``(len(t), n)``.
    method : str
        The method used (``"exact-lti"`` for the matrix-exponential path).
    diverged : float or None
        ``None`` normally.  If a state became non-finite or exceeded
        :data:`DIVERGENCE_BOUND` in magnitude, the time (s) of the first such
        sample: the arrays stop just before it and a
        :class:`~frachybrid.errors.DivergenceWarning` was issued.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.step("1/(s+1)", 1.0, 1e-3)  # 1 - e^{-t}
    >>> round(float(r.y[-1]), 6)
    0.632121
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    x: NDArray[np.float64]
    method: str
    diverged: float | None = None

    def plot(self, **kwargs: Any) -> Any:
        """Output and input against time; returns the figure."""
        from frachybrid.plotting.time import time_response_plot

        return time_response_plot(self, **kwargs)

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html

        n = int(self.t.size)
        return summary_html(
            "TimeResponse",
            [
                ("method", self.method),
                ("samples", n),
                ("t (s)", f"{self.t[0]:g} .. {self.t[-1]:g}" if n else "—"),
                ("y(t_final)", float(self.y[-1]) if n else math.nan),
                ("max |y|", float(np.max(np.abs(self.y))) if n else math.nan),
                ("diverged at (s)", "no" if self.diverged is None else self.diverged),
            ],
        )

    def to_pandas(self) -> Any:
        """A DataFrame indexed by ``t`` with columns ``y``, ``u`` and ``x0..``."""
        import pandas as pd

        data: dict[str, Any] = {"y": self.y, "u": self.u}
        for i in range(self.x.shape[1]):
            data[f"x{i}"] = self.x[:, i]
        return pd.DataFrame(data, index=pd.Index(self.t, name="t"))


#: States beyond this magnitude count as diverged (the run stops before float overflow).
DIVERGENCE_BOUND = 1e100


def _checked(
    t: NDArray[np.float64],
    y: NDArray[np.float64],
    u: NDArray[np.float64],
    x: NDArray[np.float64],
    method: str,
    skip_first: bool = False,
) -> TimeResponse:
    """A :class:`TimeResponse`, cut at the first diverged sample (with a warning) if there is one."""
    if _all_bounded(y, x):  # the common case in four reductions, without N-length temporaries
        return TimeResponse(t, y, u, x, method)
    with np.errstate(invalid="ignore", over="ignore"):
        bad = (
            ~np.isfinite(y) | np.any(~(np.abs(x) <= DIVERGENCE_BOUND), axis=1)
            if x.shape[1]
            else ~np.isfinite(y)
        )
    if skip_first:
        bad[0] = False
    if not np.any(bad):
        return TimeResponse(t, y, u, x, method)
    k = int(np.argmax(bad))
    t_div = float(t[k])
    warnings.warn(
        f"the response diverged at t = {t_div:.6g} s (states beyond {DIVERGENCE_BOUND:g} or non-finite): "
        "the result stops there (see TimeResponse.diverged)",
        DivergenceWarning,
        stacklevel=_checks.external_stacklevel(),
    )
    k = max(k, 1)
    return TimeResponse(t[:k], y[:k], u[:k], x[:k], method, t_div)


def _all_bounded(y: NDArray[np.float64], x: NDArray[np.float64]) -> bool:
    """Whether ``y`` is finite and every state within :data:`DIVERGENCE_BOUND` (a NaN anywhere makes
    its extremes NaN, so it is seen)."""
    if not y.size or not (math.isfinite(float(y.min())) and math.isfinite(float(y.max()))):
        return False
    return not x.size or bool(x.max() <= DIVERGENCE_BOUND and x.min() >= -DIVERGENCE_BOUND)


def _orders(alpha: Any, n: int) -> NDArray[np.float64]:
    """One order per component, each in (0, 2]."""
    a = _checks.real_array(alpha, "alpha", SolverError)
    if a.size not in (1, n):
        raise SolverError(f"alpha: expected 1 or {n} orders, got {a.size}")
    return np.array([_checks.order(v, "alpha", SolverError) for v in np.broadcast_to(a.ravel(), (n,))])


def _as_system(G: Any) -> FractionalStateSpace:
    if isinstance(G, FractionalStateSpace):
        return G
    return realize(G)


def _signals_per_step(n_states: int) -> int:
    """float64 arrays of the grid's length a linear solve keeps alive (for the up-front size check)."""
    return 17 * max(1, n_states) + 4


def _grid(
    t_final: Any, dt: Any, n_states: int = 1, default_steps: int = 2000, allow_default: bool = True
) -> tuple[float, int]:
    if dt is None and allow_default:
        t_f = _checks.real(t_final, "t_final", SolverError, low=0.0, low_open=True)
        dt = t_f / default_steps
    _, h, n = _checks.time_grid(t_final, dt, _signals_per_step(n_states))
    return h, n


def lsim(
    G: Any,
    u: ArrayLike | Callable[[NDArray[np.float64]], ArrayLike],
    t: ArrayLike,
    x0: ArrayLike | None = None,
    method: str | Method = "trapezoidal",
) -> TimeResponse:
    """Response of a linear (fractional) system to an input.

    Parameters
    ----------
    G : FractionalTransferFunction, FractionalStateSpace, python-control model or str
        A transfer function is realised with :func:`frachybrid.models.statespace.realize`.
    u : array_like or callable
        Input sampled on ``t``, or a function of the time array.
    t : array_like
        Uniformly spaced times in seconds starting at 0.
    x0 : array_like, optional
        Initial state (default zero).
    method : str or Method
        ``"trapezoidal"`` (default, order 2), ``"gl"`` (order 1), ...; an integer-order
        system with the default method is stepped exactly (matrix exponential,
        first-order hold on ``u``).

    Examples
    --------
    >>> import numpy as np
    >>> from frachybrid import tf, lsim
    >>> t = np.linspace(0, 1, 101)
    >>> r = lsim(tf("1/(s+1)"), np.ones_like(t), t)
    >>> round(float(r.y[-1]), 6)
    0.632121
    """
    sys = _as_system(G)
    tt = _checks.real_array(t, "t", SolverError, ndim=1)
    if tt.size < 2:
        raise SolverError("t must be a 1-D array of at least two times")
    _checks.check_samples(tt.size, _signals_per_step(sys.nstates), "lsim")
    if tt[0] != 0.0:
        raise SolverError(f"t must start at 0, got t[0]={tt[0]!r}")
    dt = float(tt[1] - tt[0])
    if dt <= 0 or np.max(np.abs(np.diff(tt) - dt)) > 1e-9 * max(1.0, abs(tt[-1])):
        raise SolverError("t must be uniformly spaced and increasing")
    uu = _checks.real_array(u(tt) if callable(u) else u, "u", SolverError)
    if uu.shape != tt.shape:
        raise SolverError(f"u must have the shape of t {tt.shape}, got {uu.shape}")
    n = sys.nstates
    xi = np.zeros(n) if x0 is None else _checks.real_array(x0, "x0", SolverError, shape=(n,))
    return _lsim(sys, uu, tt, xi, dt, method)


def _lsim(
    sys: FractionalStateSpace,
    uu: NDArray[np.float64],
    tt: NDArray[np.float64],
    xi: NDArray[np.float64],
    dt: float,
    method: str | Method,
    constant_input: bool = False,
) -> TimeResponse:
    """:func:`lsim` on checked arrays (kept, not copied: they become the result's ``u`` and ``t``);
    with ``constant_input`` (``u ≡ u[0]``) the forcing is a broadcast view, not an array."""
    meth = get_method(method)
    n = sys.nstates
    if n == 0:
        return TimeResponse(tt, sys.D * uu, uu, np.zeros((tt.size, 0)), "static")
    with np.errstate(all="ignore"):
        if sys.is_integer_order and method == "trapezoidal":
            x = solve_lti_exact(np.asarray(sys.A), np.asarray(sys.B), uu[:, None], xi, dt)
            name = "exact-lti"
        else:
            b = (
                np.broadcast_to(uu[0] * sys.B[:, 0], (uu.size, n))
                if constant_input
                else uu[:, None] * sys.B[:, 0][None, :]
            )
            x = solve_linear(np.asarray(sys.A), np.asarray(sys.alpha), b, xi, dt, tt.size - 1, meth).x
            del b
            name = type(meth).__name__
        y = x @ sys.C[0]
        y += sys.D * uu
    return _checked(tt, y, uu, x, name)


def step(
    G: Any, t_final: float, dt: float | None = None, method: str | Method = "trapezoidal"
) -> TimeResponse:
    """Unit-step response on ``[0, t_final]`` seconds with step ``dt`` (default ``t_final/2000``).

    Parameters
    ----------
    G : model
        Transfer function, fractional state space, python-control model or string.
    t_final, dt : float
        Horizon and step in seconds.
    method : str or Method
        As in :func:`lsim`.

    Examples
    --------
    >>> from frachybrid import tf, step
    >>> r = step(tf("1/(s^0.5+1)"), 10.0, 0.01)
    >>> round(float(r.y[-1]), 3)
    0.829
    """
    sys = _as_system(G)
    h, n = _grid(t_final, dt, sys.nstates)
    t = np.arange(n + 1, dtype=float)
    t *= h
    if sys.nstates:
        get_method(method)  # a clear error before any work
    u = np.broadcast_to(1.0, (n + 1,))  # read-only, no memory: a unit step is one number
    return _lsim(sys, u, t, np.zeros(sys.nstates), h, method, constant_input=True)


def impulse(
    G: Any, t_final: float, dt: float | None = None, method: str | Method = "trapezoidal"
) -> TimeResponse:
    """Impulse response of a strictly proper system.

    Parameters
    ----------
    G : model
        Strictly proper transfer function (or string, python-control model).
    t_final, dt : float
        Horizon and step in seconds.
    method : str or Method
        As in :func:`lsim`.

    Notes
    -----

    With relative degree ``>= 1`` it is the step response of the proper ``s·G``.
    Otherwise (``0 < r < 1``) the response is unbounded at ``t = 0`` like
    ``t^{r-1}``: the state is split as ``x = Σ_{m<M} v_m + z`` with the singular
    terms ``v_0 = B t^{α-1}/Γ(α)``, ``v_{m+1} = I^α[A v_m]`` computed exactly
    (fractional integrals of powers of ``t``) until every exponent of ``v_M`` is
    at least 1, so that the remainder, which solves ``z = v_M + I^α[A z]``
    numerically, is smooth enough for the method's full order.  ``y[0]`` is the
    sign of the leading singular term times ``inf``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.impulse("1/(s+1)", 1.0, 1e-3)  # e^{-t}
    >>> round(float(r.y[-1]), 6)
    0.367879
    """
    from frachybrid.frequency.response import as_ftf

    g = as_ftf(G)
    if not g.is_strictly_proper:
        raise ModelError(f"impulse response of a non-strictly-proper system contains a Dirac delta: {g}")
    if g.relative_degree >= 1:
        sg = g * FractionalTransferFunction(((1.0, 1.0),))
        r = step(sg, t_final, dt, method)
        return TimeResponse(r.t, r.y, np.zeros_like(r.u), r.x, r.method, r.diverged)
    return _singular_impulse(realize(g), t_final, dt, method)


PowerTerms = list[dict[float, float]]  # per component: exponent -> coefficient of t^exponent


def _frac_integrate(v: PowerTerms, A: NDArray[np.float64], alpha: NDArray[np.float64]) -> PowerTerms:
    """``I^{α_i}[(A v)_i]`` for ``v`` a sum of powers of ``t`` (exact)."""
    from scipy.special import gamma

    out: PowerTerms = [{} for _ in alpha]
    for i, a in enumerate(alpha):
        for k, terms in enumerate(v):
            if A[i, k] == 0.0:
                continue
            for e, c in terms.items():
                ne = round(e + a, 12)
                out[i][ne] = out[i].get(ne, 0.0) + A[i, k] * c * gamma(e + 1) / gamma(e + 1 + a)
    return out


def _eval_terms(v: PowerTerms, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Evaluate at ``t > 0``; row 0 (``t = 0``) is set to ``nan`` where a negative power appears."""
    out = np.zeros((t.size, len(v)))
    tt = t.copy()
    tt[0] = 1.0  # placeholder, overwritten below
    for i, terms in enumerate(v):
        for e, c in terms.items():
            out[:, i] += c * (tt**e if e != 0 else np.ones_like(tt))
        if any(e < 0 for e in terms):
            out[0, i] = np.nan
        else:
            out[0, i] = sum(c for e, c in terms.items() if e == 0)
    return out


def _singular_impulse(
    sys: FractionalStateSpace, t_final: float, dt: float | None, method: str | Method
) -> TimeResponse:
    from scipy.special import gamma

    h, n = _grid(t_final, dt, sys.nstates)
    t = np.arange(n + 1, dtype=float) * h
    A = np.asarray(sys.A)
    alpha = np.asarray(sys.alpha)
    v: PowerTerms = [
        {round(a - 1, 12): float(b) / gamma(a)} if b != 0 else {}
        for a, b in zip(alpha, sys.B[:, 0], strict=True)
    ]
    singular: list[PowerTerms] = []
    for _ in range(200):
        if all(e >= 1 for terms in v for e in terms):
            break
        singular.append(v)
        v = _frac_integrate(v, A, alpha)
    else:  # pragma: no cover - orders are bounded below by a positive number
        raise SolverError("singular expansion of the impulse response did not terminate")
    vm = _eval_terms(v, t)
    z = solve_linear(A, alpha, np.zeros((n + 1, sys.nstates)), vm[0], h, n, method, source=vm - vm[0]).x
    x = z.copy()
    for s_terms in singular:
        x += _eval_terms(s_terms, t)
    with np.errstate(invalid="ignore"):
        y = x @ sys.C[0]
    lead: dict[float, float] = {}
    for s_terms in singular:
        for i, terms in enumerate(s_terms):
            for e, c in terms.items():
                lead[e] = lead.get(e, 0.0) + sys.C[0, i] * c
    nonzero = [(e, c) for e, c in lead.items() if c != 0.0]
    if nonzero:
        e0, c0 = min(nonzero)
        y[0] = math.copysign(math.inf, c0) if e0 < 0 else y[0]
    return _checked(
        t, y, np.zeros(n + 1), x, type(get_method(method)).__name__ + "+singular", skip_first=True
    )


def solve_fde(
    A: ArrayLike | Callable[[float, NDArray[np.float64]], ArrayLike],
    alpha: ArrayLike,
    x0: ArrayLike,
    t_final: float,
    dt: float,
    forcing: ArrayLike | Callable[[NDArray[np.float64]], ArrayLike] | None = None,
    *,
    x1: ArrayLike | None = None,
    method: str | Method = "trapezoidal",
    corrector_iterations: int = 1,
    jit: bool | None = None,
) -> TimeResponse:
    """Solve ``D^{α_i} x_i = (A x + b(t))_i`` (linear) or ``D^{α_i} x_i = f_i(t, x)`` (general).

    Parameters
    ----------
    A : (n, n) array_like or callable
        The matrix of a linear system (exact linear solve per step, starting
        weights, compiled kernel), or a function ``f(t, x)`` of a general system
        (predictor–corrector, see :func:`frachybrid.timesim.solver.solve_nonlinear`).
    alpha : float or (n,) array_like
        Order of each component, in (0, 2].
    x0 : (n,) array_like
        ``x(0)``.
    t_final, dt : float
        Horizon and step in seconds.
    forcing : callable or (N+1, n) array_like, optional
        ``b(t)``; a callable receives the time array and returns ``(N+1, n)`` values.
    x1 : (n,) array_like, optional
        ``x'(0)`` for components with ``α > 1``.
    method : str or Method
    corrector_iterations : int
        Corrector evaluations per step (general systems only).
    jit : bool or None
        General systems: compile ``f`` with numba (``None``: for long runs; see
        :func:`frachybrid.timesim.solver.solve_nonlinear`).

    Returns
    -------
    TimeResponse
        ``y`` is the first component; ``x`` holds all.

    Examples
    --------
    >>> r = solve_fde([[-1.0]], 0.5, [1.0], 1.0, 1e-3)
    >>> round(float(r.x[-1, 0]), 6)  # E_0.5(-1) = e erfc(1)
    0.427584
    """
    corrector_iterations = _checks.integer(corrector_iterations, "corrector_iterations", SolverError, low=1)
    if callable(A):
        if forcing is not None:
            raise SolverError("forcing is for linear systems; put it inside f(t, x)")
        x0f = np.atleast_1d(_checks.real_array(x0, "x0", SolverError))
        alf = _orders(alpha, x0f.size)
        h, steps = _grid(t_final, dt, x0f.size, allow_default=False)
        sol = solve_nonlinear(
            A,
            alf,
            x0f,
            h,
            steps,
            method,
            x1=None if x1 is None else _checks.real_array(x1, "x1", SolverError, shape=(x0f.size,)),
            corrector_iterations=corrector_iterations,
            jit=jit,
        )
        return _checked(sol.t, sol.x[:, 0], np.zeros(steps + 1), sol.x, sol.method)
    Am = np.atleast_2d(_checks.real_array(A, "A", SolverError))
    n = Am.shape[0]
    if Am.ndim != 2 or Am.shape != (n, n):
        raise SolverError(f"A must be square, got shape {Am.shape}")
    al = _orders(alpha, n)
    h, steps = _grid(t_final, dt, n, allow_default=False)
    t = np.arange(steps + 1, dtype=float) * h
    if forcing is None:
        b = np.zeros((steps + 1, n))
    else:
        b = _checks.real_array(
            forcing(t) if callable(forcing) else forcing, "forcing", SolverError, shape=(steps + 1, n)
        )
    x0a = _checks.real_array(x0, "x0", SolverError, shape=(n,))
    x1a = None if x1 is None else _checks.real_array(x1, "x1", SolverError, shape=(n,))
    sol = solve_linear(Am, al, b, x0a, h, steps, method, x1=x1a)
    return _checked(t, sol.x[:, 0], np.zeros(steps + 1), sol.x, sol.method)
