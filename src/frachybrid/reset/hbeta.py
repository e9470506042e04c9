"""The H_β stability condition of reset control systems (Beker, Hollot and Chait, 2004).

For an integer-order plant and a reset controller with one reset state ``x_r``
(reset to zero on ``e = 0``), order the base (no-reset) closed loop as
``x = [x_p, x_nr, x_r]`` with matrix ``A`` (zero input) and define

    H_β(s) = [β C_p, 0, ρ] (sI - A)^{-1} [0, 0, 1]^T.

The zero equilibrium is globally uniformly asymptotically stable if ``A`` is
Hurwitz and there are ``β`` and ``ρ > 0`` with ``H_β`` strictly positive real.
``ρ`` scales ``H_β`` by a positive number, so ``ρ = 1`` without loss.  The
conditions are linear in ``β``, so the ``β`` that meet them form an interval,
computed exactly on the frequency grid; ``β`` is the point of it that maximises
the worst normalised ``Re H_β(jω)`` (quasi-concave there, so a bounded scalar
search finds it; see :func:`_best_beta`).  Strict positive realness of the strictly proper ``H_β`` is
tested as ``Re H_β(jω) > 0`` on a dense grid together with
``lim_{ω→∞} ω² Re H_β(jω) > 0`` (from the Markov parameters).

The test concerns the unforced loop (reference, disturbance and noise zero):
the loop's own signals are ignored.  ``C_p x_p`` is the loop's output row, so a
plant with feedthrough is covered (``y = C_p x_p + D_p u`` written in the loop
state).  The jump part of the Lyapunov argument needs the reset to happen on
``e = 0`` and to map ``x_r`` to ``γ x_r`` with ``|γ| ≤ 1``: with ``P`` the
KYP matrix, the ``x_r`` row of ``P x`` is ``β y + ρ x_r = ρ x_r`` on ``e = 0``,
so a reset changes ``V = xᵀPx`` by ``ρ (γ² - 1) x_r² ≤ 0``.  Partial resets
with ``|γ| ≤ 1`` are therefore covered by the same certificate.

Not covered (refused with :class:`~frachybrid.errors.ModelError`):
fractional-order plants or reset states (no Lyapunov characterisation of this
kind is established for Caputo reset systems), more than one reset state,
resets at fixed instants or by predicate (not on ``e = 0``), resets to a
non-zero value, a reset row coupling states (``A_R`` off-diagonal) and
``|γ| > 1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import ModelError
from frachybrid.hybrid.loop import Loop
from frachybrid.hybrid.reset_controllers import ResetController, ToZero, ZeroCrossing

__all__ = ["HBetaResult", "hbeta_condition"]


@dataclass(frozen=True)
class HBetaResult:
    """Verdict of the H_β test.

    Attributes
    ----------
    satisfied : bool
    base_stable : bool
        ``A`` Hurwitz.
    beta, rho : float
        The certificate (``rho = 1``).
    min_real_part : float
        ``min_ω (1 + ω²/σ²) Re H_β(jω) / max_ω sqrt(1 + ω²/σ²) |H_β(jω)|`` at
        ``beta`` (``σ`` the largest eigenvalue modulus of ``A``; the weight undoes
        the ``1/ω²`` decay of the real part).  ``beta`` maximises it over the β that
        meet both conditions, else over those that meet the grid condition; when no
        β makes ``Re H_β > 0`` on the whole grid, ``beta`` maximises the weighted
        worst real part ``min_ω (1 + ω²/σ²) Re H_β(jω)`` instead.
    high_frequency : float
        ``lim ω² Re H_β(jω)``.
    reason : str

    Examples
    --------
    >>> import frachybrid as fh
    >>> h = fh.hbeta_condition(fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0))
    >>> h.satisfied, -1.0 < h.beta < 0.0  # H = (β + s + 1)/(s² + s + 1) is SPR for -1 < β < 0
    (True, True)
    """

    satisfied: bool
    base_stable: bool
    beta: float
    rho: float
    min_real_part: float
    high_frequency: float
    reason: str


def hbeta_condition(loop: Loop, omega: NDArray[np.float64] | None = None) -> HBetaResult:
    """Test the H_β condition for an integer-order loop with one reset state.

    Parameters
    ----------
    loop : Loop
        Integer-order plant and a reset controller with one reset state.
    omega : ndarray, optional
        Frequency grid (rad/s) for the positive-realness test; default spans the
        loop's eigenvalues by five decades each way.

    Examples
    --------
    >>> import frachybrid as fh
    >>> fh.hbeta_condition(fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0)).satisfied
    True
    """
    ctrl = loop.controller.reset
    if ctrl is None:
        raise ModelError("the loop has no reset controller")
    if np.any(loop.alpha != 1.0):
        raise ModelError("H_beta covers integer-order plants and controllers only (see the module docstring)")
    row = _reset_row(ctrl)
    if loop.plant.n_modes != 1:
        raise ModelError("H_beta is implemented for one plant, not a switched set")
    m = loop.matrices(0)
    A = m["A"]
    n = A.shape[0]
    ir = loop.n_plant + row
    B0 = np.zeros(n)
    B0[ir] = 1.0
    Cp = np.asarray(m["Y"], dtype=float)  # y = C_p x_p (+ D_p u) in the loop state
    eig = np.linalg.eigvals(A)
    base_stable = bool(np.all(eig.real < 0))
    if not base_stable:
        return HBetaResult(False, False, math.nan, 1.0, math.nan, math.nan, "base linear loop is not stable")
    scale = float(np.max(np.abs(eig)))
    w = np.geomspace(scale * 1e-5, scale * 1e5, 3000) if omega is None else np.asarray(omega, dtype=float)
    G = np.linalg.solve(
        1j * w[:, None, None] * np.eye(n)[None] - A[None], np.broadcast_to(B0, (w.size, n))[..., None]
    )[..., 0]
    hp = G @ Cp  # response of C_p x
    hr = G[:, ir]  # response of x_r

    weight = 1.0 + (w / scale) ** 2  # Re H decays like 1/ω²: weigh it back so the tail does not dominate
    # H(jω) = C0 B0/(jω) + C0 A B0/(jω)² + ...: the real part behaves like -C0 A B0/ω², with
    # C0 = β C_p + e_r, so ω² Re H -> β c + d
    c, d = -float(Cp @ A @ B0), -float(A[ir, ir])

    def worst(beta: float) -> float:
        H = beta * hp + hr
        return float(np.min(H.real * weight) / np.max(np.abs(H) * np.sqrt(weight)))

    beta = _best_beta(hp.real * weight, hr.real * weight, c, d, worst)
    mr = worst(beta)
    hf = beta * c + d
    ok = mr > 1e-9 and hf > 0
    reason = (
        f"H_beta SPR with beta = {beta:.6g}, rho = 1"
        if ok
        else f"no beta meets both conditions: at beta = {beta:.6g} the worst normalised Re H is {mr:.3g} "
        f"and the high-frequency limit {hf:.3g}"
    )
    return HBetaResult(ok, True, beta, 1.0, mr, hf, reason)


#: Half-width of the β range searched where the constraints leave it unbounded.
BETA_RANGE = 1e4


def feasible_betas(a: NDArray[np.float64], b: NDArray[np.float64]) -> tuple[float, float]:
    """The open interval of ``β`` with ``β a_k + b_k > 0`` for every ``k``, as ``(low, high)``
    (``low >= high``: empty; infinite ends where no constraint bounds that side).

    Parameters
    ----------
    a, b : ndarray
        The constraints' slopes and offsets.

    Examples
    --------
    >>> feasible_betas(np.array([1.0, -1.0, 0.0]), np.array([1.0, 2.0, 3.0]))  # β > -1, β < 2
    (-1.0, 2.0)
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = -b / a
    low = float(np.max(roots[a > 0], initial=-math.inf))
    high = float(np.min(roots[a < 0], initial=math.inf))
    if np.any(b[a == 0] <= 0):  # a constraint no β meets
        return math.inf, -math.inf
    return low, high


def _best_beta(
    a: NDArray[np.float64], b: NDArray[np.float64], c: float, d: float, worst: Callable[[float], float]
) -> float:
    """The β of the certificate, found without a grid in β.

    ``Re H_β(jω) > 0`` on the grid and ``ω² Re H_β → β c + d > 0`` are linear in β, so the β that
    meet them form an interval, computed exactly (:func:`feasible_betas`).  On it the normalised
    worst real part ``worst`` is positive and quasi-concave (a positive concave function, the
    weighted minimum of affine functions of β, over a positive convex one, the maximum of their
    moduli), so a bounded scalar search finds its maximum.  Without the high-frequency condition
    the same holds on the grid's interval (the verdict then fails on ``β c + d``); when even that is
    empty, the β maximising the weighted worst real part itself (concave) is reported.
    """
    from scipy.optimize import minimize_scalar

    def argmax(f: Callable[[float], float], lo: float, hi: float) -> float:
        # an unbounded side: BETA_RANGE times the other end's size beyond it (or ±BETA_RANGE)
        if not math.isfinite(lo):
            lo = hi - BETA_RANGE * max(1.0, abs(hi)) if math.isfinite(hi) else -BETA_RANGE
        if not math.isfinite(hi):
            hi = lo + BETA_RANGE * max(1.0, abs(lo))
        res = minimize_scalar(lambda x: -f(x), bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
        return float(res.x)

    lo, hi = feasible_betas(np.append(a, c), np.append(b, d))
    if lo < hi:
        return argmax(worst, lo, hi)
    lo, hi = feasible_betas(a, b)
    if lo < hi:
        return argmax(worst, lo, hi)
    return argmax(lambda x: float(np.min(x * a + b)), -math.inf, math.inf)


def _reset_row(ctrl: ResetController) -> int:
    """The one reset state's index; refuse what the certificate does not cover (module docstring)."""
    rows = np.nonzero(ctrl.reset_mask)[0]
    if rows.size != 1:
        raise ModelError(f"H_beta is implemented for exactly one reset state, got {rows.size}")
    i = int(rows[0])
    if ctrl.shaping is not None:
        raise ModelError(
            "H_beta: the certificate's jump part uses y = 0 at e = 0; with a shaping filter the loop "
            "resets at C_s e = 0 instead, which this condition does not cover"
        )
    if not isinstance(ctrl.condition, ZeroCrossing):
        raise ModelError(
            f"H_beta needs resets on e = 0 (ZeroCrossing), got {type(ctrl.condition).__name__}: "
            "the jump part of the certificate uses y = 0 at the reset"
        )
    if not isinstance(ctrl.reset_map, ToZero) and ctrl.B_R[i] != 0:
        raise ModelError(
            f"H_beta covers resets to zero (x_r+ = gamma x_r), got reset map {type(ctrl.reset_map).__name__}"
        )
    others = np.delete(ctrl.A_R[i], i)
    gamma = float(ctrl.A_R[i, i])
    if np.any(others != 0) or abs(gamma) > 1.0:
        raise ModelError(
            f"H_beta covers x_r+ = gamma x_r with |gamma| <= 1, got A_R row {ctrl.A_R[i].tolist()}: "
            "a larger jump can increase the Lyapunov function"
        )
    return i
