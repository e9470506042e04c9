"""Reset element families of frequency-domain reset design: FORE, SORE, CgLp and PI+CgLp.

Each factory returns a :class:`~frachybrid.ResetController` reset at the zero crossings of its
input ``e``, with the reset element *first* in the series chain (its state is driven by ``e`` alone,
so the reset is triggered by ``e``), and the linear filters after it.  The partial reset
``x⁺ = γ x`` (``A_R = γ`` on the reset states) is the generalised element of Guo, Wang and Xie
(GFORE, GSORE): ``γ = 0`` resets to zero, ``γ = 1`` never resets.

FORE (first-order reset element)
    ``D^α x = -ω_r^α x + ω_r^α e``, ``u = k x``: base ``k/((s/ω_r)^α + 1)``; ``α = 1`` is the
    classic FORE, ``ω_r → 0`` with ``k ω_r^α`` fixed the CI^α.
SORE (second-order reset element)
    ``x_1' = x_2``, ``x_2' = -ω_r² x_1 - 2ζω_r x_2 + ω_r² e``, ``u = k x_1``, both states reset by
    ``γ``: base ``k/(s²/ω_r² + 2ζ s/ω_r + 1)``.
CgLp (constant in gain, lead in phase; Saikumar, Valappil and HosseinNia 2019)
    A GFORE with corner ``ω_r`` followed by the lead ``(s/ω_r + 1)/(s/ω_f + 1)``: the base linear
    system is the low-pass ``k/(s/ω_f + 1)`` (the lag's pole cancels the lead's zero), flat in gain,
    while the reset adds first-harmonic phase lead between ``ω_r`` and ``ω_f``.
    :func:`cglp_design` returns the parameters for a lead ``θ`` at ``ω_c`` with unit first-harmonic
    gain there.
PI+CgLp
    The CgLp followed by ``k_p (1 + ω_i/s)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frachybrid import _checks
from frachybrid.errors import ModelError, TuningError
from frachybrid.hybrid.reset_controllers import ResetController, ZeroCrossing

__all__ = ["CgLpDesign", "cglp", "cglp_design", "fore", "pi_cglp", "sore"]


def _gamma(gamma: float) -> float:
    g = _checks.real(gamma, "gamma")
    if not -1.0 < g <= 1.0:
        raise ModelError(
            f"gamma (the partial reset x⁺ = γ x) must be in (-1, 1], got {g!r}: |γ| ≥ 1 at γ ≠ 1 "
            "has no bounded periodic steady state for every input"
        )
    return g


def fore(omega_r: float, gamma: float = 0.0, k: float = 1.0, alpha: float = 1.0) -> ResetController:
    """First-order reset element (GFORE for ``γ ≠ 0``, fractional for ``α ≠ 1``).

    Parameters
    ----------
    omega_r : float
        Corner frequency ``ω_r`` in rad/s (``> 0``).
    gamma : float
        Partial reset ``x⁺ = γ x``, in (-1, 1]; 0 resets to zero.
    k : float
        Gain.
    alpha : float
        Order of the state, in (0, 2].

    Returns
    -------
    ResetController
        ``D^α x = -ω_r^α x + ω_r^α e``, ``u = k x``, base ``k/((s/ω_r)^α + 1)``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.fore(10.0, gamma=0.2)
    >>> C.A_r.tolist(), C.A_R.tolist()
    ([[-10.0]], [[0.2]])
    """
    w = _checks.positive(omega_r, "omega_r")
    g, k, a = _gamma(gamma), _checks.real(k, "k"), _checks.order(alpha, "alpha")
    wa = w**a
    return ResetController(-wa, wa, k, 0.0, a, ZeroCrossing(), A_R=g, B_R=0.0, name=f"FORE(γ={g:g})")


def sore(omega_r: float, zeta: float, gamma: float = 0.0, k: float = 1.0) -> ResetController:
    """Second-order reset element (GSORE for ``γ ≠ 0``): both states reset by ``γ``.

    Parameters
    ----------
    omega_r : float
        Natural frequency ``ω_r`` in rad/s (``> 0``).
    zeta : float
        Damping ratio ``ζ`` (``> 0``).
    gamma : float
        Partial reset ``x⁺ = γ x`` of both states, in (-1, 1].
    k : float
        Gain.

    Returns
    -------
    ResetController
        Base ``k/(s²/ω_r² + 2ζ s/ω_r + 1)``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.sore(5.0, 0.7)
    >>> C.nstates, C.A_r.tolist()
    (2, [[0.0, 1.0], [-25.0, -7.0]])
    """
    w = _checks.positive(omega_r, "omega_r")
    z = _checks.positive(zeta, "zeta")
    g, k = _gamma(gamma), _checks.real(k, "k")
    A = [[0.0, 1.0], [-(w**2), -2.0 * z * w]]
    return ResetController(
        A, [0.0, w**2], [k, 0.0], 0.0, 1.0, ZeroCrossing(), A_R=g * np.eye(2), B_R=[0.0, 0.0], name="SORE"
    )


def _chain(
    omega_r: float, gamma: float, alpha: float, lead: tuple[float, float], pi: tuple[float, float] | None
) -> ResetController:
    """GFORE(ω_r, γ, α) → lead (s/z + 1)/(s/p + 1) → optional PI k_p(1 + ω_i/s), in state space."""
    wa = omega_r**alpha
    z, p = lead
    # states: x0 reset element, x1 lead filter; u_lead = (p/z) x0 + (1 - p/z) x1 with x1' = -p x1 + p x0
    A = [[-wa, 0.0], [p, -p]]
    B = [wa, 0.0]
    C = [p / z, 1.0 - p / z]
    alphas = [alpha, 1.0]
    if pi is not None:
        kp, wi = pi
        A = [[*row, 0.0] for row in A] + [[p / z, 1.0 - p / z, 0.0]]  # x2' = u_lead (integrator)
        B = [*B, 0.0]
        C = [kp * c for c in C] + [kp * wi]
        alphas = [*alphas, 1.0]
    n = len(B)
    R = np.eye(n)
    R[0, 0] = gamma
    return ResetController(A, B, C, 0.0, alphas, ZeroCrossing(), A_R=R, B_R=np.zeros(n))  # named by callers


def cglp(omega_r: float, omega_f: float, gamma: float, k: float = 1.0, alpha: float = 1.0) -> ResetController:
    """CgLp: a GFORE at ``ω_r`` followed by the lead ``(s/ω_r + 1)/(s/ω_f + 1)`` and the gain ``k``.

    Parameters
    ----------
    omega_r : float
        Corner of the reset lag and zero of the lead, rad/s (``> 0``).
    omega_f : float
        Pole of the lead, rad/s (``> omega_r``).
    gamma : float
        Partial reset of the GFORE state, in (-1, 1].
    k : float
        Gain.
    alpha : float
        Order of the reset state (a fractional GFORE ``1/((s/ω_r)^α + 1)``; the lead then cancels
        its pole only at ``α = 1``).

    Returns
    -------
    ResetController
        Two states ``[x_reset, x_lead]``; base ``k (s/ω_r + 1)/(((s/ω_r)^α + 1)(s/ω_f + 1))``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.cglp(1.0, 100.0, 0.0)
    >>> round(abs(complex(C.base().freqresp([10.0])[0])), 4)  # the base: a flat low-pass below ω_f
    0.995
    """
    wr = _checks.positive(omega_r, "omega_r")
    wf = _checks.positive(omega_f, "omega_f")
    if wf <= wr:
        raise ModelError(f"omega_f must exceed omega_r, got omega_r = {wr!r}, omega_f = {wf!r}")
    g, k, a = _gamma(gamma), _checks.real(k, "k"), _checks.order(alpha, "alpha")
    base = _chain(wr, g, a, (wr, wf), None)
    return ResetController(
        base.A_r,
        base.B_r,
        k * base.C_r,
        0.0,
        base.alpha,
        ZeroCrossing(),
        A_R=base.A_R,
        B_R=base.B_R,
        name="CgLp",
    )


def pi_cglp(
    kp: float, omega_i: float, omega_r: float, omega_f: float, gamma: float, alpha: float = 1.0
) -> ResetController:
    """PI+CgLp: the CgLp of :func:`cglp` followed by ``k_p (1 + ω_i/s)``.

    Parameters
    ----------
    kp : float
        Proportional gain.
    omega_i : float
        PI corner in rad/s (``> 0``).
    omega_r, omega_f, gamma, alpha
        The CgLp's, as in :func:`cglp`.

    Returns
    -------
    ResetController
        Three states ``[x_reset, x_lead, x_integral]``; only the first is reset.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.pi_cglp(2.0, 0.5, 1.0, 100.0, 0.0)
    >>> C.nstates, C.reset_mask.tolist()
    (3, [True, False, False])
    """
    kp = _checks.real(kp, "kp")
    wi = _checks.positive(omega_i, "omega_i")
    wr = _checks.positive(omega_r, "omega_r")
    wf = _checks.positive(omega_f, "omega_f")
    if wf <= wr:
        raise ModelError(f"omega_f must exceed omega_r, got omega_r = {wr!r}, omega_f = {wf!r}")
    C = _chain(wr, _gamma(gamma), _checks.order(alpha, "alpha"), (wr, wf), (kp, wi))
    return ResetController(
        C.A_r, C.B_r, C.C_r, 0.0, C.alpha, ZeroCrossing(), A_R=C.A_R, B_R=C.B_R, name="PI+CgLp"
    )


@dataclass(frozen=True)
class CgLpDesign:
    """Parameters of a CgLp designed by :func:`cglp_design`.

    Attributes
    ----------
    omega_r, omega_f : float
        Corner of the reset lag (and lead zero) and pole of the lead, rad/s.
    gamma : float
        Partial reset.
    k : float
        Gain giving ``|N_1(ω_c)| = 1``.
    theta : float
        Achieved first-harmonic phase lead at ``ω_c``, degrees.

    Examples
    --------
    >>> import frachybrid as fh
    >>> d = fh.cglp_design(30.0, 10.0)
    >>> round(d.theta, 6)
    30.0
    """

    omega_r: float
    omega_f: float
    gamma: float
    k: float
    theta: float

    def element(self) -> ResetController:
        """The CgLp as a :class:`~frachybrid.ResetController`."""
        return cglp(self.omega_r, self.omega_f, self.gamma, self.k)


def _lead(gamma: float, wr: float, wf: float, wc: float) -> complex:
    from frachybrid.reset.describing import linear_reset_hosidf

    return complex(linear_reset_hosidf(cglp(wr, wf, gamma), [wc])[0, 0])


def cglp_design(theta: float, omega_c: float, *, r: float = 10.0, f: float = 10.0) -> CgLpDesign:
    """CgLp with a first-harmonic phase lead ``θ`` at ``ω_c`` and unit first-harmonic gain there.

    With ``ω_r = ω_c/r`` and ``ω_f = f ω_c`` fixed, the lead at ``ω_c`` falls monotonically in
    ``γ`` (full reset gives the most); ``γ`` is found by bracketing and Brent's method on the
    closed-form DF (:func:`~frachybrid.reset.describing.linear_reset_hosidf`), then ``k = 1/|N_1(ω_c)|``.

    Parameters
    ----------
    theta : float
        Phase lead in degrees.
    omega_c : float
        Crossover frequency in rad/s.
    r, f : float
        ``ω_r = ω_c/r``, ``ω_f = f ω_c`` (both ``> 1``).

    Returns
    -------
    CgLpDesign

    Raises
    ------
    TuningError
        If ``θ`` is outside the leads reachable with ``γ ∈ (-1, 1]`` for these ``r`` and ``f``
        (the message gives the range).

    Examples
    --------
    >>> import frachybrid as fh
    >>> d = fh.cglp_design(20.0, 5.0)
    >>> N = fh.describing_function(d.element(), [5.0])[0]
    >>> round(float(abs(N)), 9), round(float(np.degrees(np.angle(N))), 6)
    (1.0, 20.0)
    """
    from scipy.optimize import brentq

    th = _checks.real(theta, "theta")
    wc = _checks.positive(omega_c, "omega_c")
    r = _checks.real(r, "r", low=1.0, low_open=True)
    f = _checks.real(f, "f", low=1.0, low_open=True)
    wr, wf = wc / r, wc * f

    def lead(g: float) -> float:
        N = _lead(g, wr, wf, wc)
        return math.degrees(math.atan2(N.imag, N.real))

    g_lo, g_hi = -0.99, 1.0
    lo, hi = lead(g_hi), lead(g_lo)
    if not lo <= th <= hi:
        raise TuningError(
            f"theta = {th!r}°: a CgLp with omega_r = omega_c/{r:g}, omega_f = {f:g} omega_c reaches "
            f"leads from {lo:.4g}° (gamma = 1) to {hi:.4g}° (gamma = -0.99) at omega_c = {wc:g} rad/s"
        )
    g = float(brentq(lambda x: lead(x) - th, g_lo, g_hi, xtol=1e-14, rtol=1e-14))
    N = _lead(g, wr, wf, wc)
    return CgLpDesign(wr, wf, g, 1.0 / abs(N), math.degrees(math.atan2(N.imag, N.real)))
