"""Closed-loop stability: the Nyquist count of ``L/(1 + L)``, delays by the argument principle.

The stability of a model's own poles (Matignon's theorem, the argument principle on the principal
sheet, Routh's count in rational arithmetic) is model algebra and lives in
:mod:`frachybrid.models.stability`; its names are re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import ModelError
from frachybrid.models import quasipoly as qp
from frachybrid.models.stability import (
    ANGLE_TOL,
    MATIGNON_MAX_DEGREE,
    TRACK_DECADES,
    StabilityReport,
    Verdict,
    _wrap,
    phase_track,
    root_scale,
    routh_unstable,
    stability,
    stability_of_terms,
)
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = [
    "ANGLE_TOL",
    "MATIGNON_MAX_DEGREE",
    "TRACK_DECADES",
    "ClosedLoopStability",
    "StabilityReport",
    "closed_loop_stability",
    "phase_track",
    "root_scale",
    "routh_unstable",
    "stability",
    "stability_of_terms",
]

MAX_DELAY_POINTS = 2_000_000


@dataclass(frozen=True)
class ClosedLoopStability:
    """Closed-loop stability of ``L/(1 + L)`` with the Nyquist count that explains it.

    Attributes
    ----------
    verdict : {"stable", "marginal", "unstable"}
        ``"marginal"`` when a closed-loop pole lies on the imaginary axis (the origin included).
    closed_loop_unstable : int
        ``Z``: closed-loop poles with ``Re s > 0`` (principal sheet); ``-1`` for infinitely many
        (a delayed biproper loop with ``|L(j∞)| > 1``).
    open_loop_unstable : int
        ``P``: poles of ``L`` with ``Re s > 0``.
    encirclements : int
        ``N = Z - P``: clockwise encirclements of ``-1`` by the Nyquist curve of ``L`` (the contour
        indented to the right around poles of ``L`` at the origin).  A stable closed loop needs
        ``N = -P``.
    method : str
        ``"characteristic"`` (zeros of ``den + num``, :func:`stability_of_terms`) or ``"argument"``
        (argument principle on ``den + num e^{-sτ}`` for a delayed loop).
    reason : str
        A sentence explaining the verdict.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.closed_loop_stability(fh.tf("2/(s-1)"))  # one unstable open-loop pole, encircled once
    >>> r.verdict, r.open_loop_unstable, r.encirclements
    ('stable', 1, -1)
    """

    verdict: Verdict
    closed_loop_unstable: int
    open_loop_unstable: int
    encirclements: int
    method: str
    reason: str

    @property
    def is_stable(self) -> bool:
        """True only for the verdict ``"stable"``."""
        return self.verdict == "stable"

    def explain(self) -> str:
        """The Nyquist reading of the verdict, as one sentence."""
        if self.verdict == "marginal":
            return f"a closed-loop pole lies on the imaginary axis ({self.reason})"
        if self.closed_loop_unstable < 0:
            return f"infinitely many closed-loop poles in Re s > 0 ({self.reason})"
        z, p, n = self.closed_loop_unstable, self.open_loop_unstable, self.encirclements
        if n == 0:
            curve = "the Nyquist curve of L does not encircle -1"
        else:
            curve = (
                f"the Nyquist curve of L encircles -1 {abs(n)} time(s) "
                f"{'clockwise' if n > 0 else 'counter-clockwise'}"
            )
        need = (
            "a stable loop's does not encircle it"
            if p == 0
            else f"a stable loop's encircles it {p} time(s) counter-clockwise (once per open-loop pole "
            "in Re s > 0)"
        )
        return f"{z} closed-loop pole(s) in Re s > 0 (Z = N + P = {n} + {p}): {curve}, where {need}"


def closed_loop_stability(L: Any, G: Any = None) -> ClosedLoopStability:
    """Stability of the unity negative-feedback loop around the open loop ``L``, with its Nyquist count.

    Parameters
    ----------
    L : FractionalTransferFunction or python-control model or str
        Open loop; a delay ``e^{-sτ}`` is allowed when the loop is strictly proper (a retarded
        characteristic quasi-polynomial).  With ``G`` given, ``L`` is the controller ``K``.
    G : model, optional
        The plant: the loop is then ``K·G`` with no common factor cancelled (the characteristic
        polynomial ``den(K) den(G) + num(K) num(G)``, as :func:`~frachybrid.quadratic_stability` uses).

    Returns
    -------
    ClosedLoopStability
        Verdict and ``Z = N + P``.

    Notes
    -----
    Without a delay, ``Z`` counts the zeros of ``den + num`` in ``Re s > 0``
    (:func:`stability_of_terms`).  With a delay, ``Z = q_n/2 - Δarg D(jω)|_0^∞ / π`` for
    ``D = den + num e^{-sτ}`` (``q_n`` the degree of ``den``): the phase of ``D`` is tracked up to a
    frequency past which ``|L| < 1/2``, on a grid fine enough for the delay's rotation, and beyond
    it as the phase of ``den`` plus the principal angle of ``1 + L`` (which cannot turn while
    ``|L| < 1/2``).

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.closed_loop_stability(fh.pid(1.6, 18.5) * fh.tf("1/(s-1)"))
    >>> r.verdict, r.open_loop_unstable, r.encirclements
    ('stable', 1, -1)
    """
    from frachybrid.frequency.response import as_ftf

    if G is None:
        g = as_ftf(L, "L")
        num, den, tau = g.num, g.den, float(g.delay)
    else:
        k, p_ = as_ftf(L, "controller"), as_ftf(G, "plant")
        num, den, tau = qp.mul(k.num, p_.num), qp.mul(k.den, p_.den), float(k.delay + p_.delay)
    p = stability_of_terms(den).unstable_count
    if not num:
        return ClosedLoopStability(
            "stable" if p == 0 else "unstable", p, p, 0, "characteristic", "L = 0: the loop is open"
        )
    if not tau:
        rep = stability_of_terms(qp.add(den, num))
        z, verdict, method, reason = rep.unstable_count, rep.verdict, "characteristic", rep.reason
    else:
        z, verdict, reason = _delayed_count(num, den, tau)
        method = "argument"
    return ClosedLoopStability(verdict, z, p, z - p if z >= 0 else -1, method, reason)


def _delayed_count(num: qp.Terms, den: qp.Terms, tau: float) -> tuple[int, Verdict, str]:
    """``(Z, verdict, reason)`` for ``D = den + num e^{-sτ}`` by the argument principle.

    A biproper loop (a neutral-type quasi-polynomial, ``L(∞) = c e^{-jωτ}``) is counted the same
    way when ``|c| < 1``: ``|L| < ρ < 1`` then holds on the tail of the axis and on the large arc,
    where ``1 + L`` stays in the right half-plane and cannot wind.  ``|c| > 1`` puts infinitely
    many zeros in ``Re s > 0`` (reported as ``Z = -1``); ``|c| = 1`` is marginal.
    """
    qn, cn = den[0][1], den[0][0]
    c_inf = abs(num[0][0] / cn) if qp.degree(num) == qn else 0.0
    early = _delay_type(num, den, c_inf)
    if early is not None:
        return early
    rho = max(0.5, (1.0 + c_inf) / 2)
    bottom, top = _tracked_band(num, den, rho)
    w, v = _refined_arg(_quasi(num, den, tau), _axis_grid(bottom, top, tau))
    scale = max(abs(c) for c, _ in (*den, *num))
    near_zero = float(np.min(np.abs(v) / (scale * np.maximum(1.0, w**qn))))
    d0 = sum(c for c, q in den if q == 0.0) + sum(c for c, q in num if q == 0.0)
    if d0 == 0.0 or near_zero < 1e-10:
        return 0, "marginal", "a zero of den + num e^{-sτ} on or very near the imaginary axis"
    n_rhp = _right_half_plane_zeros(den, w, v, d0, top)
    if abs(n_rhp - round(n_rhp)) > 0.05:
        return 0, "marginal", f"zero(s) near the imaginary axis (winding count {n_rhp:.3f})"
    z = round(n_rhp)
    if z > 0:
        return z, "unstable", f"{z} zero(s) of den + num e^(-s*{tau:g}) with Re s > 0 (argument principle)"
    return 0, "stable", f"no zeros of den + num e^(-s*{tau:g}) with Re s >= 0 (argument principle)"


def _delay_type(num: qp.Terms, den: qp.Terms, c_inf: float) -> tuple[int, Verdict, str] | None:
    """The verdict an advanced or neutral quasi-polynomial has from its leading terms alone, given
    ``c_inf = |L(j∞)|`` (None: retarded, or neutral with ``|L(j∞)| < 1``, to be counted)."""
    qn = den[0][1]
    if qp.degree(num) > qn:
        # advanced type: along |s| → ∞ the zeros need |e^{-sτ}| = |den/num| → 0, i.e. Re s → +∞
        return (
            -1,
            "unstable",
            (
                f"an improper delayed loop (degree of num {qp.degree(num):g} > degree of den {qn:g}, "
                "advanced type): infinitely many zeros of den + num e^(-sτ) in Re s > 0"
            ),
        )
    if c_inf > 1.0:
        return (
            -1,
            "unstable",
            (
                f"neutral type with |L(j∞)| = {c_inf:.6g} > 1: infinitely many zeros of den + num e^(-sτ) "
                "in Re s > 0"
            ),
        )
    if c_inf == 1.0:
        return 0, "marginal", "neutral type with |L(j∞)| = 1: a chain of zeros approaches the imaginary axis"
    return None


def _tracked_band(num: qp.Terms, den: qp.Terms, rho: float) -> tuple[float, float]:
    """``(bottom, top)`` (rad/s): six decades below the lowest root scale of ``num`` and ``den``,
    and a frequency beyond which ``|L| = |num/den| < ρ`` everywhere (the first point of a
    60-per-decade grid past the last with ``|L| ≥ ρ``, raised tenfold until the peak gain above it
    is below ρ)."""
    from frachybrid.frequency.peaks import _refined, peak_gain

    lo = min(root_scale(den)[0], root_scale(num)[0] if len(num) > 1 else math.inf)
    hi = max(root_scale(den)[1], root_scale(num)[1] if len(num) > 1 else 0.0)
    bottom = lo * 1e-6
    rational = FractionalTransferFunction(num, den)
    n_grid = int(60 * math.log10(hi * 1e12 / lo)) + 1
    wr, vr = _refined(rational.freqresp, np.geomspace(bottom, hi * 1e6, n_grid))
    above = np.nonzero(np.abs(vr) >= rho)[0]
    top = float(wr[min(above[-1] + 1, wr.size - 1)]) if above.size else bottom * 10
    for _ in range(60):
        if peak_gain(rational, (top, math.inf)).gain_db < 20 * math.log10(rho):
            return bottom, top
        top *= 10.0
    raise ModelError("closed-loop stability of a delayed loop: |L| does not fall below 1/2")


def _axis_grid(bottom: float, top: float, tau: float) -> NDArray[np.float64]:
    """``[bottom, top]`` (rad/s) at 60 points per decade and in linear steps of at most ``0.2/τ``
    (the delay's phase ``τω`` turns by at most 0.2 rad between neighbours)."""
    n_lin = math.ceil((top - bottom) * tau / 0.2)
    if n_lin > MAX_DELAY_POINTS:
        raise ModelError(
            f"closed-loop stability of a delayed loop would track {n_lin} frequency points "
            f"(delay {tau:g} s up to {top:.3g} rad/s), more than MAX_DELAY_POINTS = {MAX_DELAY_POINTS}"
        )
    return np.union1d(
        np.geomspace(bottom, top, max(8, int(60 * math.log10(top / bottom)) + 1)),
        np.linspace(bottom, top, n_lin + 1),  # n_lin steps of at most 0.2/τ
    )


def _quasi(num: qp.Terms, den: qp.Terms, tau: float) -> Any:
    """``ω ↦ D(jω) = den(jω) + num(jω) e^{-jωτ}``."""

    def d_of(x: NDArray[np.float64]) -> NDArray[np.complex128]:
        return np.asarray(qp.evaluate_jw(den, x) + qp.evaluate_jw(num, x) * np.exp(-1j * tau * x))

    return d_of


def _refined_arg(d_of: Any, w: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """``(w, D(jw))`` with geometric midpoints inserted until ``arg D`` turns by at most 0.2 rad
    between neighbours (at most 40 rounds and :data:`MAX_DELAY_POINTS` points)."""
    v = d_of(w)
    for _ in range(40):
        bad = np.nonzero(np.abs(np.angle(v[1:] / v[:-1])) > 0.2)[0]
        if bad.size == 0:
            break
        mid = np.sqrt(w[bad] * w[bad + 1])
        w, v = np.insert(w, bad + 1, mid), np.insert(v, bad + 1, d_of(mid))
        if w.size > MAX_DELAY_POINTS:
            raise ModelError(f"closed-loop stability of a delayed loop: more than {MAX_DELAY_POINTS} points")
    return w, v


def _right_half_plane_zeros(
    den: qp.Terms, w: NDArray[np.float64], v: NDArray[np.complex128], d0: float, top: float
) -> float:
    """The zeros of ``D`` in ``Re s > 0`` from the change of ``arg D`` along the axis (a real
    number: an integer unless a zero lies near the axis)."""
    qn, cn = den[0][1], den[0][0]
    start = 0.0 if d0 > 0 else math.pi
    # from omega = 0 (D(0) = d0, real) to ``top``: the first small step, then the tracked steps
    delta_low = _wrap(float(np.angle(v[0])) - start) + float(np.sum(np.angle(v[1:] / v[:-1])))
    # beyond ``top``: the phase of den plus the principal angle of 1 + L (|L| < 1/2 there)
    _, ph_d, _ = phase_track(den, top, top * 1e6)
    ph_inf = qn * math.pi / 2 + (0.0 if cn > 0 else math.pi)
    delta_den = (ph_d[-1] - ph_d[0]) + _wrap(ph_inf - ph_d[-1])
    one_plus_l = v[-1] / qp.evaluate_jw(den, w[-1:])[0]
    delta = delta_low + delta_den - float(np.angle(one_plus_l))
    return float(qn / 2 - delta / math.pi)
