"""Exact integer-order LTI flow with first-order hold on the input: written once, used everywhere.

For ``x' = A x + B w`` with ``w`` linear on a step ``[0, h]`` from ``w0`` to ``w1``, the state at
``τ`` into the step is read off the exponential of the augmented matrix
``M = [[A, B, 0], [0, 0, I/h], [0, 0, 0]]``::

    expm(M τ) = [[Φ(τ), Γ0(τ), Γ1(τ)], ...],   x(τ) = Φ x0 + Γ0 w0 + Γ1 (w1 - w0)

(the same discretisation as ``control.forced_response``).  Over a whole step this gives
``x_{n+1} = Ad x_n + G0 w_n + G1 w_{n+1}`` with ``G0 = Γ0(h) - Γ1(h)`` and ``G1 = Γ1(h)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["DyadicFOH", "FOHStep", "foh_state", "foh_step"]


def _augmented(A: NDArray[np.float64], B: NDArray[np.float64], h: float, tau: float) -> NDArray[np.float64]:
    from scipy.linalg import expm

    d, p = A.shape[0], B.shape[1]
    M = np.zeros((d + 2 * p, d + 2 * p))
    M[:d, :d] = A
    M[:d, d : d + p] = B
    M[d : d + p, d + p :] = np.eye(p) / h
    return np.asarray(expm(M * tau))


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


#: Most halvings :class:`DyadicFOH` makes (2^-64 of a step is below any event tolerance).
MAX_LEVELS = 64


class DyadicFOH:
    """The exact first-order-hold flow of one step at the dyadic points ``τ = h·k/2^J``, for locating a
    crossing by bisection at one ``expm`` per step (:func:`foh_state` makes one per evaluation).

    The augmented system ``v' = M v``, ``v = [x, w(τ), (w1 - w0)/h]``, is autonomous, so
    ``v(τ + h 2^-j) = E_j v(τ)`` with ``E_j = expm(M h 2^-j)``.  ``E_J`` comes from ``expm`` (a small
    norm: no squaring) and ``E_{j-1} = E_j²``: the scaling-and-squaring chain of ``expm(M h)`` itself,
    kept.  A loop of huge gain (``kp = 2^64`` on the micro-actuator, ``|A h| ~ 1e19``) made every
    ``expm`` square 60 times, 21 times per crossing (Brent); bisection needs ``J`` matrix-vector
    products.

    Parameters
    ----------
    A, B : arrays
        ``x' = A x + B w``.
    h : float
        Step (s).
    levels : int
        ``J``: the bracket ends ``h/2^J`` wide (at most :data:`MAX_LEVELS`).
    """

    def __init__(self, A: NDArray[np.float64], B: NDArray[np.float64], h: float, levels: int) -> None:
        from scipy.linalg import expm

        d, p = A.shape[0], B.shape[1]
        self.d, self.p, self.h = d, p, float(h)
        self.levels = max(1, min(int(levels), MAX_LEVELS))
        M = np.zeros((d + 2 * p, d + 2 * p))
        M[:d, :d] = A
        M[:d, d : d + p] = B
        M[d : d + p, d + p :] = np.eye(p)
        E = [np.asarray(expm(M * (h * 2.0**-self.levels)))]
        for _ in range(self.levels):
            E.append(E[-1] @ E[-1])
        self.E = E[::-1]  # E[j] = expm(M h 2^-j), j = 0 .. levels

    def start(self, x0: NDArray[np.float64], w0: NDArray[np.float64], w1: NDArray[np.float64]) -> Any:
        """The augmented state at ``τ = 0``."""
        return np.concatenate([x0, w0, (w1 - w0) / self.h])

    def bisect(self, value: Any, v0: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """``(τ, x(τ))`` at the sign change of ``value(v)`` in ``[0, h]`` (``value(v0)`` and
        ``value(E_0 v0)`` of opposite signs): the end of the final bracket, ``h/2^J`` wide, where
        ``|value|`` is smaller."""
        lo, v_lo, f_lo = 0.0, v0, value(v0)
        v_hi = self.E[0] @ v0
        f_hi = value(v_hi)
        for j in range(1, self.levels + 1):
            v_mid = self.E[j] @ v_lo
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
