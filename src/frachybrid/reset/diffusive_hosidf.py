"""Describing functions and HOSIDFs of a fractional reset element under each diffusive reset rule,
from the periodic steady state solved exactly in the diffusive modes.

In its diffusive modes (:mod:`frachybrid.hybrid.diffusive`) a reset element is integer-order,
``Ż = Â Z + B̂ e``, ``u = c Z + D_r e``, and a reset to zero (``x⁺ = A_R x``) is the rule's linear map
``Z⁺ = R Z`` (erase, dc-jump and project are linear; scale is for a reset row ``γ e_i`` of ``A_R``,
``z ↦ γ z``).  For ``e = sin(ωt + θ)``, with the resets at ``t = 0`` and ``π/ω`` (``θ`` the phase of
the reset trigger, :func:`~frachybrid.reset.describing.reset_phase`), the steady state is
half-wave antisymmetric: ``Z(0⁺) = -R Z(π/ω⁻)`` with ``Z(π/ω⁻) = Φ Z(0⁺) + g``, so

``(I + R Φ) Z(0⁺) = -R g``,

``Φ`` and ``g`` from one matrix exponential of the modes augmented with the sinusoid.  The odd
harmonics ``H_k = 2j (ω/π) ∫_0^{π/ω} u(t) e^{-jkωt} dt · e^{-jkθ}`` are again one exponential each
(the integral as an augmented state).  Nothing is simulated: the only error is the quadrature's
(``tol``), on ``[period/4000, 200 periods]``.

Under ``erase`` a pure CI^α is the Caputo restart, so this equals
:func:`~frachybrid.reset.describing.periodic_restart_hosidf`; under ``dc-jump`` it equals
:func:`~frachybrid.reset.describing.keep_hosidf` (both tested); ``scale`` and ``project`` have no
other method but simulation, which they are tested against.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import frequencies
from frachybrid.errors import ModelError

__all__ = ["PERIODS", "diffusive_hosidf", "reset_matrix"]

#: The quadrature covers ``[period/4000, PERIODS periods]`` of each frequency.
PERIODS = 200


def reset_matrix(coords: Any, A_R: NDArray[np.float64], mask: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``R`` with ``Z⁺ = R Z`` for a reset ``x⁺ = A_R x`` of the states in ``mask`` under the
    coordinates' rule (raises for ``"scale"`` with a reset row of ``A_R`` not ``γ e_i``: then the
    map is not linear)."""
    L = np.asarray(coords.L)
    nZ = L.shape[1]
    if coords.rule != "scale":
        eye = np.eye(nZ)
        return np.column_stack([coords.state(eye[j], A_R @ L @ eye[j], mask) for j in range(nZ)])
    expanded, column = coords._targets
    R = np.eye(nZ)
    for i in np.flatnonzero(mask).tolist():
        others = np.delete(A_R[i], i)
        if np.any(others != 0.0):
            raise ModelError(
                f"the scale rule is linear only for a reset row x_{i}⁺ = γ x_{i}; A_R row {i} is "
                f"{A_R[i].tolist()} (use method='numerical')"
            )
        if i in expanded:
            sl = expanded[i][0]
            R[sl, :] = 0.0
            R[sl, sl] = A_R[i, i] * np.eye(sl.stop - sl.start)
        else:
            R[column[i], :] = (A_R @ L)[i]
    return R


def _harmonics_at(element: Any, w: float, ks: list[int], rule: str, tol: float, theta: float) -> Any:
    from scipy.linalg import expm

    from frachybrid.hybrid.diffusive import diffusive_coordinates

    period = 2 * math.pi / w
    coords: Any = diffusive_coordinates(
        np.asarray(element.alpha, dtype=float), PERIODS * period, period / 4000, tol, rule
    )
    A, B = coords.lift(np.asarray(element.A_r), np.asarray(element.B_r)[:, None])
    nZ, h = A.shape[0], math.pi / w
    c = np.asarray(element.C_r) @ np.asarray(coords.L)
    R = reset_matrix(coords, np.asarray(element.A_R, dtype=float), np.asarray(element.reset_mask))
    M = np.zeros((nZ + 2, nZ + 2))
    M[:nZ, :nZ], M[:nZ, nZ] = A, B[:, 0]
    M[nZ, nZ + 1], M[nZ + 1, nZ] = w, -w  # (sin, cos)(ωt + θ)
    E = expm(M * h)
    s0 = np.array([math.sin(theta), math.cos(theta)])
    Phi, g = E[:nZ, :nZ], E[:nZ, nZ:] @ s0
    K = np.eye(nZ) + R @ Phi
    if np.linalg.cond(K) > 1e13:
        raise ModelError(f"no periodic steady state at omega = {w:g} rad/s: I + R Φ is singular")
    Z0 = np.linalg.solve(K, -R @ g)
    out = np.empty(len(ks), dtype=complex)
    for j, k in enumerate(ks):  # ∫ u e^{-jkωt}: states Z e^{-jkωt}, (sin, cos) e^{-jkωt}, the integral
        Mk = np.zeros((nZ + 3, nZ + 3), dtype=complex)
        Mk[: nZ + 2, : nZ + 2] = M - 1j * k * w * np.eye(nZ + 2)
        Mk[nZ + 2, :nZ], Mk[nZ + 2, nZ] = c, element.D_r
        integral = expm(Mk * h)[nZ + 2, : nZ + 2] @ np.concatenate([Z0, s0])
        out[j] = 2j * (w / math.pi) * integral * np.exp(-1j * k * theta)
    return out


def diffusive_hosidf(
    element: Any, omega: ArrayLike, ks: list[int], rule: str, *, tol: float = 1e-9
) -> NDArray[np.complex128]:
    """Odd HOSIDFs of a reset element under a diffusive reset ``rule``, exactly in its modes.

    Parameters
    ----------
    element : ResetController
        Reset to zero (any ``A_R``; ``"scale"`` needs each reset row ``γ e_i``) at every zero crossing
        of ``e`` (or of a shaping filter's output).
    omega : array_like
        Frequencies in rad/s.
    ks : list of int
        Odd harmonics.
    rule : {"erase", "project", "scale", "dc-jump"}
    tol : float
        Relative accuracy of the diffusive quadrature.

    Returns
    -------
    ndarray of complex
        Shape ``(len(omega), len(ks))``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> H = diffusive_hosidf(fh.clegg(1.0, 0.5), [1.0], [1], "erase")
    >>> bool(abs(H[0, 0] - fh.cialpha_df([1.0], 0.5)[0]) < 1e-6)   # erase: the restart DF
    True
    """
    from frachybrid.hybrid.diffusive import RULES
    from frachybrid.reset.describing import reset_phase

    if rule not in RULES:
        raise ModelError(f"rule must be one of {RULES}, got {rule!r}")
    if any(k % 2 == 0 or k < 1 for k in ks):
        raise ModelError(f"ks must be odd positive harmonics, got {ks}")
    w = frequencies(omega)
    thetas = reset_phase(element, w)
    return np.array(
        [
            _harmonics_at(element, float(wk), ks, rule, tol, float(th))
            for wk, th in zip(w, thetas, strict=True)
        ]
    )
