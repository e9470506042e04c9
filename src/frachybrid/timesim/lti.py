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

import numpy as np
from numpy.typing import NDArray

__all__ = ["FOHStep", "foh_state", "foh_step"]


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
