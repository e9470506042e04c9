"""The H_β stability condition of reset control systems (Beker, Hollot and Chait, 2004).

For an integer-order plant and a reset controller with one reset state ``x_r``
(reset to zero on ``e = 0``), order the base (no-reset) closed loop as
``x = [x_p, x_nr, x_r]`` with matrix ``A`` (zero input) and define

    H_β(s) = [β C_p, 0, ρ] (sI - A)^{-1} [0, 0, 1]^T.

The zero equilibrium is globally uniformly asymptotically stable if ``A`` is
Hurwitz and there are ``β`` and ``ρ > 0`` with ``H_β`` strictly positive real.
``ρ`` scales ``H_β`` by a positive number, so ``ρ = 1`` without loss; ``β`` is
searched on a grid and refined to maximise the worst normalised
``Re H_β(jω)``.  Strict positive realness of the strictly proper ``H_β`` is
tested as ``Re H_β(jω) > 0`` on a dense grid together with
``lim_{ω→∞} ω² Re H_β(jω) > 0`` (from the Markov parameters).

Not covered: fractional-order plants or reset states (no Lyapunov
characterisation of this kind is established for Caputo reset systems), and
more than one reset state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import ModelError
from frachybrid.hybrid.loop import Loop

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
        ``min_ω (1 + ω²/σ²) Re H_β(jω) / max_ω sqrt(1 + ω²/σ²) |H_β(jω)|`` at the
        certificate (``σ`` the largest eigenvalue modulus of ``A``; the weight undoes
        the ``1/ω²`` decay of the real part).
    high_frequency : float
        ``lim ω² Re H_β(jω)``.
    reason : str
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
    """
    ctrl = loop.controller.reset
    if ctrl is None:
        raise ModelError("the loop has no reset controller")
    if np.any(loop.alpha != 1.0):
        raise ModelError("H_beta covers integer-order plants and controllers only (see the module docstring)")
    reset_rows = np.nonzero(np.any(np.eye(ctrl.nstates) != ctrl.A_R, axis=1) | (ctrl.B_R != 0))[0]
    if reset_rows.size != 1:
        raise ModelError(f"H_beta is implemented for exactly one reset state, got {reset_rows.size}")
    m = loop.matrices(0)
    A = m["A"]
    nP = loop.n_plant
    n = A.shape[0]
    ir = nP + int(reset_rows[0])
    B0 = np.zeros(n)
    B0[ir] = 1.0
    Cp = np.zeros(n)
    Cp[:nP] = loop.plant.subsystems[0].C[0]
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

    def worst(beta: float) -> float:

        H = beta * hp + hr
        return float(np.min(H.real * weight) / np.max(np.abs(H) * np.sqrt(weight)))

    betas = np.concatenate([-np.geomspace(1e-4, 1e4, 81)[::-1], [0.0], np.geomspace(1e-4, 1e4, 81)])
    vals = np.array([worst(b) for b in betas])
    k = int(np.argmax(vals))
    lo, hi = betas[max(k - 1, 0)], betas[min(k + 1, betas.size - 1)]
    if hi > lo:
        from scipy.optimize import minimize_scalar

        res = minimize_scalar(
            lambda b: -worst(b), bounds=(lo, hi), method="bounded", options={"xatol": 1e-10}
        )
        beta = float(res.x) if -res.fun >= vals[k] else float(betas[k])
    else:
        beta = float(betas[k])
    mr = worst(beta)
    # H(jω) = C0 B0/(jω) + C0 A B0/(jω)² + ...: the real part behaves like -C0 A B0/ω²
    C0 = beta * Cp
    C0[ir] += 1.0
    hf = -float(C0 @ A @ B0)
    ok = mr > 1e-9 and hf > 0
    reason = (
        f"H_beta SPR with beta = {beta:.6g}, rho = 1"
        if ok
        else f"no beta found: best worst-case normalised Re H = {mr:.3g}, high-frequency limit {hf:.3g}"
    )
    return HBetaResult(ok, True, beta, 1.0, mr, hf, reason)
