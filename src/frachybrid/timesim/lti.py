"""Exact integer-order LTI flow with first-order hold on the input: written once, used everywhere.

For ``x' = A x + B w`` with ``w`` linear on a step ``[0, h]`` from ``w0`` to ``w1``, the state at
``τ`` into the step is read off the exponential of the augmented matrix
``M = [[A, B, 0], [0, 0, I/h], [0, 0, 0]]``::

    expm(M τ) = [[Φ(τ), Γ0(τ), Γ1(τ)], ...],   x(τ) = Φ x0 + Γ0 w0 + Γ1 (w1 - w0)

(the same discretisation as ``control.forced_response``).  Over a whole step this gives
``x_{n+1} = Ad x_n + G0 w_n + G1 w_{n+1}`` with ``G0 = Γ0(h) - Γ1(h)`` and ``G1 = Γ1(h)``.  The
exponential is :func:`expm1_chain` (Taylor series and squaring of ``expm - I``), accurate to 1e-15
relative for stiff steps where scipy's ``expm`` is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["DyadicFOH", "FOHStep", "foh_state", "foh_step"]


#: Terms of the Taylor series of ``expm(X) - I`` for ``‖X‖_1 <= 1/8`` (the 17th is below 2e-30).
TAYLOR_TERMS = 16


def _levels(M: NDArray[np.float64]) -> int:
    """Halvings that bring ``‖M‖_1`` to at most 1/8."""
    norm = float(np.max(np.sum(np.abs(M), axis=0))) if M.size else 0.0
    if not (norm > 0 and math.isfinite(norm)):
        return 0
    return max(0, math.ceil(math.log2(norm)) + 3)


def expm1_chain(M: NDArray[np.float64], levels: int) -> list[NDArray[np.float64]]:
    """``F_j = expm(M 2^-j) - I`` for ``j = 0 .. L``, ``L = max(levels, halvings to ‖M 2^-L‖ <= 1/8)``.

    ``F_L`` is the Taylor series of ``expm(X) - I`` (:data:`TAYLOR_TERMS` terms), and
    ``F_{j-1} = 2 F_j + F_j²``: scaling and squaring in the "minus identity" form, which keeps the
    increments that ``I + F`` rounds away.  Against the exponential in 40-digit arithmetic it is
    within 1e-15 relative where scipy's ``expm`` (Padé 13, squaring ``expm`` itself) is off by
    6e-11 for a mode of norm 1e6 and 3e-5 for 1e12 (``tests/timesim/test_dyadic.py``); the flow of
    a loop of gain 2^64 was 10 % off.
    """
    L = max(int(levels), _levels(M))
    X = M * 2.0**-L
    eye = np.eye(M.shape[0])
    T = eye
    for k in range(TAYLOR_TERMS, 1, -1):
        T = eye + (X @ T) / k
    F = X @ T
    out = [F]
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(L):
            F = 2.0 * F + F @ F
            out.append(F)
    return out[::-1]


def _augmented_matrix(A: NDArray[np.float64], B: NDArray[np.float64], rate: float) -> NDArray[np.float64]:
    """``M = [[A, B, 0], [0, 0, rate·I], [0, 0, 0]]``."""
    d, p = A.shape[0], B.shape[1]
    M = np.zeros((d + 2 * p, d + 2 * p))
    M[:d, :d] = A
    M[:d, d : d + p] = B
    M[d : d + p, d + p :] = np.eye(p) * rate
    return M


def _augmented(A: NDArray[np.float64], B: NDArray[np.float64], h: float, tau: float) -> NDArray[np.float64]:
    """``expm(M τ)`` for ``M`` with ``rate = 1/h`` (see the module docstring), by :func:`expm1_chain`."""
    M = _augmented_matrix(A, B, 1.0 / h) * tau
    return np.eye(M.shape[0]) + expm1_chain(M, 0)[0]


@dataclass(frozen=True)
class FOHStep:
    """``x_{n+1} = Ad x_n + G0 w_n + G1 w_{n+1}`` for one step ``h`` (exact for ``w`` linear on the step)."""

    Ad: NDArray[np.float64]
    G0: NDArray[np.float64]
    G1: NDArray[np.float64]
    h: float


def foh_step(A: NDArray[np.float64], B: NDArray[np.float64], h: float) -> FOHStep:
    """The exact first-order-hold step of ``x' = A x + B w`` for a step of ``h`` seconds.

    Parameters
    ----------
    A : (d, d) array
    B : (d, p) array
    h : float
        Step in seconds.

    Examples
    --------
    >>> s = foh_step(np.array([[-1.0]]), np.array([[1.0]]), 0.1)
    >>> round(float(s.Ad[0, 0] + s.G0[0, 0] + s.G1[0, 0]), 12)  # input 1 from x = 1: stays at 1
    1.0
    """
    d, p = A.shape[0], B.shape[1]
    E = _augmented(np.asarray(A, dtype=float), np.asarray(B, dtype=float), h, h)
    G1 = E[:d, d + p :]
    return FOHStep(
        np.ascontiguousarray(E[:d, :d]),
        np.ascontiguousarray(E[:d, d : d + p] - G1),
        np.ascontiguousarray(G1),
        float(h),
    )


def foh_state(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    x0: NDArray[np.float64],
    w0: NDArray[np.float64],
    w1: NDArray[np.float64],
    h: float,
    tau: float,
) -> NDArray[np.float64]:
    """Exact state ``τ`` seconds into a step of length ``h`` with ``w`` linear from ``w0`` to ``w1``."""
    d, p = A.shape[0], B.shape[1]
    E = _augmented(A, B, h, tau)
    return np.asarray(E[:d, :d] @ x0 + E[:d, d : d + p] @ w0 + E[:d, d + p :] @ (w1 - w0))


#: Most halvings :class:`DyadicFOH` makes.
MAX_LEVELS = 128


class DyadicFOH:
    """The exact first-order-hold flow of one step at the dyadic points ``τ = h·k/2^J``, for locating a
    crossing by bisection at the cost of about one exponential per step (:func:`foh_state` forms
    one per evaluation).

    The augmented system ``v' = M v``, ``v = [x, w(τ), (w1 - w0)/h]``, is autonomous, so
    ``v(τ + h 2^-j) = v(τ) + F_j v(τ)`` with ``F_j = expm(M h 2^-j) - I`` from
    :func:`expm1_chain` (squaring ``expm`` itself from 2^-44 of a step lost six digits).  A loop of
    huge gain (``kp = 2^64`` on the micro-actuator, ``‖A h‖ ~ 1e19``) made every ``expm`` square 60
    times, 21 times per crossing (Brent); bisection needs ``J`` matrix-vector products.

    Parameters
    ----------
    A, B : arrays
        ``x' = A x + B w``.
    h : float
        Step (s).
    levels : int
        The bracket ends at most ``h/2^levels`` wide (more levels when ``‖M h‖`` needs them).
    """

    def __init__(self, A: NDArray[np.float64], B: NDArray[np.float64], h: float, levels: int) -> None:
        self.d, self.p, self.h = A.shape[0], B.shape[1], float(h)
        M = _augmented_matrix(A, B, 1.0) * self.h
        self.F = expm1_chain(M, min(int(levels), MAX_LEVELS))  # F[j] = expm(M h 2^-j) - I
        self.levels = len(self.F) - 1
        self.finite = bool(np.all(np.isfinite(self.F[0])))

    def start(self, x0: NDArray[np.float64], w0: NDArray[np.float64], w1: NDArray[np.float64]) -> Any:
        """The augmented state at ``τ = 0``."""
        return np.concatenate([x0, w0, (w1 - w0) / self.h])

    def advance(self, v: NDArray[np.float64], j: int) -> NDArray[np.float64]:
        """The augmented state ``h 2^-j`` seconds after ``v``."""
        return np.asarray(v + self.F[j] @ v)

    def bisect(self, value: Any, v0: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """``(τ, x(τ))`` at the sign change of ``value(v)`` in ``[0, h]`` (``value(v0)`` and its value a
        step later of opposite signs): the end of the final bracket, ``h/2^J`` wide, where
        ``|value|`` is smaller."""
        lo, v_lo, f_lo = 0.0, v0, value(v0)
        v_hi = self.advance(v0, 0)
        f_hi = value(v_hi)
        for j in range(1, self.levels + 1):
            v_mid = self.advance(v_lo, j)
            f_mid = value(v_mid)
            if f_mid == 0.0:
                return lo + self.h * 2.0**-j, v_mid[: self.d]
            if (f_mid < 0) == (f_lo < 0):
                lo, v_lo, f_lo = lo + self.h * 2.0**-j, v_mid, f_mid
            else:
                v_hi, f_hi = v_mid, f_mid
        if abs(f_lo) <= abs(f_hi):
            return lo, v_lo[: self.d]
        return lo + self.h * 2.0**-self.levels, v_hi[: self.d]
