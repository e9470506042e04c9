"""Describing functions of reset elements and reset controllers.

For an input ``e = sin(ωt)`` the steady-state output is periodic; its first
harmonic ``b_1 sin ωt + a_1 cos ωt`` defines ``N(ω) = b_1 + j a_1`` (higher odd
harmonics ``k`` give the HOSIDF ``N_k``).  Reset elements here are linear
between resets, so ``N`` does not depend on the amplitude.

Closed forms (``method="closed_form"``)
---------------------------------------
Clegg integrator
    ``N(ω) = (1/(jω)) (1 + j 4/π)``: magnitude ``1.619/ω``, phase ``-38.15°``.
CI^α (restart memory)
    Between resets the state is ``x = ω^{-α} X(ωt)`` with
    ``X(τ) = I^α[sin](τ) = τ^{α+1} E_{2,α+2}(-τ²)`` and half-wave symmetry, so
    ``N(ω) = ω^{-α} (2j/π) ∫_0^π X(τ) e^{-jτ} dτ``.  The integral is evaluated by
    400-point Gauss–Legendre quadrature of the (entire) Mittag-Leffler series:
    this is the exact describing function of the CI^α under memory restart,
    computed to ~1e-13.
CI^α (keep memory)
    With the whole history kept (:class:`~frachybrid.hybrid.memory.Keep`), the steady state is
    the Weyl integral ``ω^{-α} sin(ωt - φ)``, ``φ = απ/2``, minus the jumps that zero the state at
    each crossing ``t_k = kπ/ω``, where it equals ``∓ω^{-α} sin φ``: on ``(0, π/ω)``
    ``x = ω^{-α}(sin(ωt - φ) + sin φ)``.  Its first harmonic is exactly
    ``N(ω) = ω^{-α}((4/π) sin φ + e^{-jφ}) = (4/(πω^α))(sin(απ/2) + (π/4) e^{-jαπ/2})``, and the
    odd harmonics ``k > 1`` are ``N_k = 4 sin φ/(π k ω^α)``.
The paper's eq. (DF_FPICI)
    prints the CI^α term as ``P_reset / [(4τ_i/(πω^α))(sin(απ/2) + (π/4)e^{-jαπ/2})]``,
    which grows like ``ω^α`` and at ``α = 1`` is *not* the Clegg DF.  Its reciprocal
    ``(4/(πω^α))(sin(απ/2) + (π/4)e^{-jαπ/2})`` is exactly the keep-memory DF above (and the
    Clegg DF at ``α = 1``); :func:`frachybrid.paper.paper_cialpha_df` implements that reading.
    It differs from the restart-memory DF for ``α ≠ 1``: the paper's formula describes a CI^α
    whose state keeps its history through resets.

Numerical (``method="numerical"``)
----------------------------------
The reset controller is driven by ``e = sin(ωt)`` in the hybrid simulator for
``periods`` periods and the last period is projected onto the harmonics.  A
controller with independent states (diagonal ``A_r``) is split: its non-reset
states are linear (their frequency response is exact) and each reset state is
simulated alone, so non-reset fractional memory is never cut.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.polynomial.legendre import leggauss
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import frequencies, integer, order, show
from frachybrid.errors import ModelError
from frachybrid.hybrid.reset_controllers import ResetController, ZeroCrossing

__all__ = ["cialpha_df", "clegg_df", "describing_function", "paper_cialpha_df"]

_NODES, _WEIGHTS = leggauss(400)


def _ml2(beta: float, z: NDArray[np.float64], terms: int = 80) -> NDArray[np.float64]:
    """``E_{2,β}(z)`` by its series (used for ``|z| <= π² ≈ 9.9``: terms decay like 1/Γ(2k))."""
    from scipy.special import gamma

    k = np.arange(terms)
    return np.sum(z[:, None] ** k / gamma(2 * k + beta), axis=1)


def clegg_df(omega: ArrayLike) -> NDArray[np.complex128]:
    """Clegg integrator ``(1/(jω))(1 + 4j/π)`` at ``omega`` (rad/s)."""
    w = frequencies(omega)
    return np.asarray((1 + 4j / math.pi) / (1j * w), dtype=np.complex128)


def cialpha_df(
    omega: ArrayLike, alpha: float, harmonic: int = 1, memory: str = "restart"
) -> NDArray[np.complex128]:
    """Exact describing function (harmonic ``k``) of CI^α at ``omega`` (rad/s).

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s.
    alpha : float
        Order of the CI^α, in (0, 2].
    harmonic : int
        Odd harmonic (1: the describing function).
    memory : {"restart", "keep"}
        What the state remembers at a reset (see the module docstring for both closed forms).

    Examples
    --------
    >>> bool(np.allclose(cialpha_df([2.0], 1.0), clegg_df([2.0])))
    True
    >>> bool(np.allclose(cialpha_df([2.0], 1.0, memory="keep"), clegg_df([2.0])))
    True
    """
    alpha = order(alpha, "alpha")
    harmonic = integer(harmonic, "harmonic", low=1)
    if harmonic % 2 == 0:
        raise ModelError(f"harmonic must be an odd positive integer, got {harmonic!r}")
    w = frequencies(omega)
    if not isinstance(memory, str) or memory not in ("restart", "keep"):
        raise ModelError(f"closed forms exist for memory 'restart' and 'keep', got {show(memory)}")
    if memory == "keep":
        phi = alpha * math.pi / 2
        if harmonic == 1:
            n = 4 / math.pi * math.sin(phi) + complex(math.cos(phi), -math.sin(phi))
        else:
            n = complex(4 * math.sin(phi) / (math.pi * harmonic), 0.0)
        return np.asarray(n * w ** (-alpha), dtype=np.complex128)
    tau = (_NODES + 1) * math.pi / 2
    wq = _WEIGHTS * math.pi / 2
    X = tau ** (alpha + 1) * _ml2(alpha + 2, -(tau**2))
    # k-th harmonic of a half-wave antisymmetric signal: (2/π) ∫_0^π X (sin kτ + j cos kτ) dτ
    n1 = 2j / math.pi * np.sum(wq * X * np.exp(-1j * harmonic * tau))
    return n1 * w ** (-alpha)


def paper_cialpha_df(omega: ArrayLike, alpha: float) -> NDArray[np.complex128]:
    """The corrected (reciprocal) reading of the paper's CI^α term:
    ``(4/(πω^α))(sin(απ/2) + (π/4) e^{-jαπ/2})``, the exact CI^α DF under memory keep.

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s.
    alpha : float
        Order of the CI^α.
    """
    w = frequencies(omega)
    alpha = order(alpha, "alpha")
    return (
        4
        / (math.pi * w**alpha)
        * (math.sin(alpha * math.pi / 2) + math.pi / 4 * np.exp(-1j * alpha * math.pi / 2))
    )


def _harmonics(t: NDArray[np.float64], y: NDArray[np.float64], omega: float, k: int) -> complex:
    """``b_k + j a_k`` over one period ``[t[0], t[0] + 2π/ω]`` (trapezoid on the given points)."""
    T = t[-1] - t[0]
    s = np.sin(k * omega * t)
    c = np.cos(k * omega * t)
    b = 2 / T * float(np.sum(0.5 * ((y * s)[1:] + (y * s)[:-1]) * np.diff(t)))
    a = 2 / T * float(np.sum(0.5 * ((y * c)[1:] + (y * c)[:-1]) * np.diff(t)))
    return complex(b, a)


def _numerical_state(
    alpha: float, a_rr: float, omega: float, harmonic: int, memory: Any, periods: int, points_per_period: int
) -> complex:
    """DF of one reset state ``D^α x = a x + e``, reset to 0 at zero crossings, ``u = x``."""
    from frachybrid.hybrid.loop import Loop
    from frachybrid.hybrid.simulate import simulate

    el = ResetController(a_rr, 1.0, 1.0, 0.0, alpha, ZeroCrossing())
    T = 2 * math.pi / omega
    loop = Loop("0", el, reference=lambda t: np.sin(omega * t))
    res = simulate(loop, periods * T, T / points_per_period, memory=memory)
    sel = res.t >= (periods - 1) * T - 1e-12 * T
    return _harmonics(res.t[sel], res.u[sel], omega, harmonic)


def describing_function(
    element: Any,
    omega: ArrayLike,
    method: str = "closed_form",
    harmonics: int = 1,
    memory: Any = "restart",
    *,
    periods: int = 6,
    points_per_period: int = 4000,
) -> NDArray[np.complex128]:
    """Describing function of a reset element or controller.

    Parameters
    ----------
    element : ResetController
        Reset at zero crossings of ``e``; diagonal ``A_r`` for ``"closed_form"``.
    omega : array_like
        Frequencies in rad/s.
    method : {"closed_form", "numerical"}
    harmonics : int
        ``1`` for the describing function; ``k > 1`` returns an array of shape
        ``(len(omega), (k+1)//2)`` with the odd harmonics ``1, 3, ..., k`` (HOSIDF).
    memory : str or MemoryPolicy
        Memory semantics: for ``"closed_form"`` ``"restart"`` or ``"keep"``; for ``"numerical"``
        any policy of :func:`frachybrid.simulate`.
    periods, points_per_period : int
        Simulation length and resolution for ``"numerical"``.

    Returns
    -------
    ndarray of complex
    """
    if not isinstance(element, ResetController):
        raise ModelError(f"element must be a ResetController, got {type(element).__name__}")
    if not isinstance(element.condition, ZeroCrossing) or element.condition.direction != "either":
        raise ModelError("describing functions are defined here for resets at every zero crossing of e")
    if not isinstance(method, str) or method not in ("closed_form", "numerical"):
        raise ModelError(f"method must be 'closed_form' or 'numerical', got {show(method)}")
    harmonics = integer(harmonics, "harmonics", low=1)
    if harmonics % 2 == 0:
        raise ModelError(f"harmonics must be an odd positive integer, got {harmonics!r}")
    periods = integer(periods, "periods", low=2, high=10_000)
    points_per_period = integer(points_per_period, "points_per_period", low=16, high=10**7)
    A = np.asarray(element.A_r)
    if np.any(A - np.diag(np.diag(A))):
        raise ModelError("only independent controller states (diagonal A_r) are supported")
    from frachybrid.hybrid.reset_controllers import ToZero

    if not isinstance(element.reset_map, ToZero):
        raise ModelError("describing functions need reset to zero (ToZero)")
    w = frequencies(omega)
    ks = list(range(1, harmonics + 1, 2))
    out = np.zeros((w.size, len(ks)), dtype=complex)
    reset_rows = np.any(np.eye(element.nstates) != element.A_R, axis=1) | (element.B_R != 0)
    for col, k in enumerate(ks):
        if k == 1:
            out[:, col] += element.D_r
        for i in range(element.nstates):
            gain = element.C_r[i] * element.B_r[i]
            if gain == 0:
                continue
            a, aii = float(element.alpha[i]), float(A[i, i])
            if not reset_rows[i]:
                if k == 1:
                    out[:, col] += gain / ((1j * w) ** a - aii)
                continue
            if method == "closed_form":
                if aii != 0:
                    raise ModelError(
                        "closed forms exist for pure (CI^α) reset integrators only (A_r[i,i] = 0)"
                    )
                out[:, col] += gain * cialpha_df(w, a, k, memory)
            else:
                out[:, col] += gain * np.array(
                    [_numerical_state(a, aii, float(wk), k, memory, periods, points_per_period) for wk in w]
                )
    return out[:, 0] if harmonics == 1 else out
