"""Stability of fractional-order (quasi-)polynomials and transfer functions (the poles of a model).

This is model algebra: it needs nothing above :mod:`frachybrid.models`, so a model's own
:meth:`~frachybrid.models.transfer.FractionalTransferFunction.is_stable` calls it without an import
back up.  The closed loop (the Nyquist count, delays) is :mod:`frachybrid.frequency.stability`, which
re-exports these names.

Two methods are offered, chosen by name or automatically:

``"matignon"``
    For a commensurate quasi-polynomial ``D(s) = P(s^q)`` the roots ``w`` of the
    polynomial ``P`` are computed; a root is a pole on the principal Riemann
    sheet when ``|arg w| < q*pi`` and then ``s = w^(1/q)``.  Matignon's theorem:
    stable iff every such root has ``|arg w| > q*pi/2``.  Orders ``q > 1`` are
    subdivided to ``q/ceil(q)`` so that the sheet condition is simple.
``"argument"``
    Argument principle on the boundary of the right half plane of the principal
    sheet, which does not cross the branch cut: the number of zeros with
    ``Re s > 0`` is ``N = q_n/2 - Δarg D(jω)|_{0}^{∞} / π`` where ``q_n`` is the
    highest exponent.  The phase is tracked on an adaptively refined logarithmic
    grid whose ends are replaced by the exact asymptotes.  Works for any real
    exponents (non-commensurate systems).

A zero of ``D`` at ``s = 0`` (a factor ``s^m``, e.g. an integrator) or on the
imaginary axis gives the verdict ``"marginal"``; any zero with ``Re s > 0``
gives ``"unstable"``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from frachybrid._checks import real
from frachybrid.errors import ModelError
from frachybrid.models import quasipoly as qp

__all__ = [
    "ANGLE_TOL",
    "MATIGNON_MAX_DEGREE",
    "TRACK_DECADES",
    "StabilityReport",
    "phase_track",
    "root_scale",
    "routh_unstable",
    "stability",
    "stability_of_terms",
]

Verdict = Literal["stable", "marginal", "unstable"]

#: Largest polynomial degree in ``w = s^q`` for which Matignon's test is used by ``"auto"``.
MATIGNON_MAX_DEGREE = 60
#: Angular tolerance (rad) for classifying a root as lying on the stability boundary.
ANGLE_TOL = 1e-8


@dataclass(frozen=True)
class StabilityReport:
    """Result of a stability test.

    Attributes
    ----------
    verdict : {"stable", "marginal", "unstable"}
    method : {"matignon", "argument"}
    reason : str
        A sentence explaining the verdict.
    poles : ndarray of complex
        Poles on the principal sheet (``"matignon"`` only; empty otherwise).
    unstable_count : int
        Number of poles with ``Re s > 0``.
    origin_order : float
        Exponent ``m`` of a factor ``s^m`` of the denominator (``0`` if none).
    commensurate_order : float or None
        Order ``q`` used by Matignon's test.

    Examples
    --------
    >>> import frachybrid as fh
    >>> rep = fh.tf("1/(s^0.5+1)").is_stable()
    >>> rep.verdict, rep.unstable_count
    ('stable', 0)
    """

    verdict: Verdict
    method: str
    reason: str
    poles: NDArray[np.complex128] = field(default_factory=lambda: np.zeros(0, complex))
    unstable_count: int = 0
    origin_order: float = 0.0
    commensurate_order: float | None = None

    @property
    def is_stable(self) -> bool:
        """True only for the verdict ``"stable"``."""
        return self.verdict == "stable"

    def __bool__(self) -> bool:
        return self.is_stable

    def to_pandas(self) -> Any:
        """The poles found (principal sheet), with their real part and ``|arg|`` (rad)."""
        import pandas as pd

        p = np.asarray(self.poles, dtype=complex)
        return pd.DataFrame({"pole": p, "real": p.real, "abs_arg": np.abs(np.angle(p))})

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html

        return summary_html(
            f"Stability: {self.verdict}",
            [
                ("method", self.method),
                ("reason", self.reason),
                ("poles found", int(np.size(self.poles))),
                ("unstable poles", self.unstable_count),
                (
                    "commensurate order",
                    "none" if self.commensurate_order is None else self.commensurate_order,
                ),
            ],
        )


def stability(G: Any, *, method: str = "auto", tol: float = 1e-9) -> StabilityReport:
    """Stability of a transfer function's poles.

    Parameters
    ----------
    G : FractionalTransferFunction
    method : {"auto", "matignon", "argument"}
        ``"auto"`` uses Matignon for commensurate systems of modest degree
        (``<= MATIGNON_MAX_DEGREE`` in ``w``) and the argument principle otherwise.
    tol : float
        Tolerance for detecting a commensurate order.

    Examples
    --------
    >>> from frachybrid import tf
    >>> tf("1/(s^1.5+1)").is_stable().verdict
    'stable'
    >>> tf("1/(s^2.5+1)").is_stable().verdict
    'unstable'
    >>> tf("1/s").is_stable().verdict
    'marginal'
    """
    from frachybrid.models.transfer import as_ftf

    return stability_of_terms(as_ftf(G).den, method=method, tol=tol)


def stability_of_terms(terms: qp.Terms, *, method: str = "auto", tol: float = 1e-9) -> StabilityReport:
    """Stability of the zeros of a quasi-polynomial (see :func:`stability`)."""
    if not isinstance(method, str) or method not in ("auto", "matignon", "argument"):
        raise ModelError(f"method must be 'auto', 'matignon' or 'argument', got {method!r}")
    tol = real(tol, "tol", low=0.0, low_open=True)
    if not terms:
        raise ModelError("the zero quasi-polynomial has no defined zeros")
    m = qp.lowest(terms)
    reduced = qp.shift(terms, -m) if m else terms
    q = qp.commensurate_order([e for _, e in reduced], tol=tol)
    if method == "matignon" and q is None:
        raise ModelError("Matignon's test needs a commensurate order; use method='argument'")
    use_matignon = method == "matignon" or (
        method == "auto" and q is not None and qp.degree(reduced) / _sheet_order(q) <= MATIGNON_MAX_DEGREE
    )
    if qp.degree(reduced) == 0:
        rep = StabilityReport("stable", "matignon", "no poles", commensurate_order=q)
    elif use_matignon:
        assert q is not None
        rep = _matignon(reduced, q)
    else:
        rep = _argument(reduced)
    if m:
        reason = f"pole of order {m:g} at the origin (factor s^{m:g})"
        if rep.verdict == "unstable":
            reason = rep.reason + "; also " + reason
        return StabilityReport(
            "unstable" if rep.verdict == "unstable" else "marginal",
            rep.method,
            reason,
            rep.poles,
            rep.unstable_count,
            m,
            rep.commensurate_order,
        )
    return rep


def _sheet_order(q: float) -> float:
    return q / math.ceil(q) if q > 1 else q


def _matignon(terms: qp.Terms, q: float) -> StabilityReport:
    qs = _sheet_order(q)
    deg = round(qp.degree(terms) / qs)
    coeffs = np.zeros(deg + 1)
    for c, e in terms:
        coeffs[deg - round(e / qs)] += c
    w = np.roots(coeffs)
    arg = np.angle(w)
    # for q = 1 every root is a pole (no branch cut); otherwise the principal sheet |arg w| < q*pi
    on_sheet = np.ones(w.size, dtype=bool) if qs == 1.0 else np.abs(arg) < qs * math.pi - ANGLE_TOL
    w = w[on_sheet]
    arg = arg[on_sheet]
    poles = w.astype(complex) if qs == 1.0 else np.abs(w) ** (1 / qs) * np.exp(1j * arg / qs)
    unstable = np.abs(arg) < qs * math.pi / 2 - ANGLE_TOL
    marginal = np.abs(np.abs(arg) - qs * math.pi / 2) <= ANGLE_TOL
    n_unst = int(np.count_nonzero(unstable))
    nz = np.abs(coeffs[coeffs != 0])
    doubtful = bool(np.any(np.abs(np.abs(arg) - math.pi / 2) < 1e-6)) or nz.max() > 1e15 * nz.min()
    if qs == 1.0 and doubtful:  # a pole near the axis, or coefficients spread over 15 decades
        exact = routh_unstable(coeffs)
        if exact is not None and exact != n_unst:
            # the roots' side of the axis is below float64's resolution (coefficients spanning 300
            # decades put a pole at Re s = -905 beside |s| = 1.7e148); Routh's count is exact
            n_unst = exact
            unstable = np.zeros(w.size, dtype=bool)
            marginal = np.zeros(w.size, dtype=bool)
            if exact:
                return StabilityReport(
                    "unstable",
                    "matignon",
                    f"{exact} pole(s) with Re s > 0 (Routh, exact)",
                    poles,
                    exact,
                    0.0,
                    q,
                )
            return StabilityReport(
                "stable",
                "matignon",
                f"no pole with Re s >= 0 (Routh, exact; all {len(w)} poles)",
                poles,
                0,
                0.0,
                q,
            )
    if n_unst:
        verdict: Verdict = "unstable"
        reason = f"{n_unst} pole(s) with |arg w| < q*pi/2 (q = {qs:g}): Re s > 0"
    elif np.any(marginal):
        verdict = "marginal"
        reason = f"pole(s) on the imaginary axis (|arg w| = q*pi/2, q = {qs:g})"
    else:
        verdict = "stable"
        reason = f"all {len(w)} principal-sheet poles satisfy |arg w| > q*pi/2 (q = {qs:g})"
    return StabilityReport(verdict, "matignon", reason, poles, n_unst, 0.0, q)


def routh_unstable(coeffs: NDArray[np.float64]) -> int | None:
    """Roots in ``Re s > 0`` of the real polynomial ``coeffs`` (highest power first), counted exactly
    by Routh's array in rational arithmetic (the floats are exact rationals); None when the array
    meets a zero pivot (roots on or symmetric about the axis: the root-based answer stands).

    Examples
    --------
    >>> routh_unstable(np.array([1.0, 1810.0, 3e296, 3e296]))
    0
    >>> routh_unstable(np.array([1.0, -1.0, 2.0]))
    2
    """
    from fractions import Fraction

    c = [Fraction(float(x)) for x in np.trim_zeros(np.asarray(coeffs, dtype=float), "f")]
    if len(c) <= 1:
        return 0
    rows = [c[0::2], c[1::2]]
    while len(rows[-1]) < len(rows[-2]):
        rows[-1].append(Fraction(0))
    for _ in range(len(c) - 2):
        top, mid = rows[-2], rows[-1]
        if mid[0] == 0:
            return None
        new = [(mid[0] * top[i + 1] - top[0] * mid[i + 1]) / mid[0] for i in range(len(top) - 1)]
        rows.append([*new, Fraction(0)][: len(mid)])
    first = [r[0] for r in rows[: len(c)]]
    if any(x == 0 for x in first):
        return None
    return sum(1 for a, b in itertools.pairwise(first) if (a > 0) != (b > 0))


def phase_track(
    terms: qp.Terms, w_lo: float, w_hi: float, *, per_decade: int = 60
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.complex128]]:
    """Unwrapped phase of a quasi-polynomial on ``[w_lo, w_hi]`` rad/s, adaptively refined.

    Intervals whose wrapped phase step exceeds 0.2 rad are bisected until it does
    not (up to 40 levels), so that unwrapping never skips a turn.

    Returns
    -------
    omega, phase, value
    """
    decades = math.log10(w_hi) - math.log10(w_lo)
    n = max(8, int(per_decade * min(decades, 2 * TRACK_DECADES)) + 1)
    w = np.geomspace(w_lo, w_hi, n)
    v = qp.evaluate_jw(terms, w)
    if np.any(v == 0):
        return w, np.full(w.shape, np.nan), v
    for _ in range(40):
        with np.errstate(over="ignore", invalid="ignore"):
            step = np.nan_to_num(np.abs(np.angle(v[1:] / v[:-1])), nan=0.0)
        bad = np.nonzero(step > 0.2)[0]
        if bad.size == 0:
            break
        mid = np.sqrt(w[bad] * w[bad + 1])
        vm = qp.evaluate_jw(terms, mid)
        w = np.insert(w, bad + 1, mid)
        v = np.insert(v, bad + 1, vm)
        if np.any(vm == 0):
            return w, np.full(w.shape, np.nan), v
    ph = np.concatenate(([np.angle(v[0])], np.angle(v[0]) + np.cumsum(np.angle(v[1:] / v[:-1]))))
    return w, ph, v


#: Decades either side of 1 rad/s the argument principle may track: the phase of every term
#: ``c ω^q`` stays finite there (``q <= 300/TRACK_DECADES``, tighter for higher orders).
TRACK_DECADES = 290


def root_scale(terms: qp.Terms) -> tuple[float, float]:
    """Crude bounds ``(lo, hi)`` in rad/s between which every non-zero root modulus lies, kept where
    float64 can evaluate the quasi-polynomial.

    The bounds are formed from logarithms: terms whose orders differ by 1e-4 put roots at moduli
    like ``0.75^(1e4)`` (an FPI of order 1e-4 made ``(c0/c)^(1/1e-4)`` underflow to 0 and the
    tracked band infinite).  They are then clamped to ``10^±E``, ``E = min(TRACK_DECADES, 300/q_n)``
    (``q_n`` the highest order): beyond, no term can be evaluated, and the phase there turns by at
    most the orders involved times π/2, which the exact end asymptotes of :func:`_argument` absorb."""
    cn, qn = terms[0]
    c0, q0 = terms[-1]
    n = math.log10(len(terms))
    log_hi, log_lo = 0.0, 0.0
    for c, e in terms[1:]:
        log_hi = max(log_hi, (n + math.log10(abs(c)) - math.log10(abs(cn))) / (qn - e))
    for c, e in terms[:-1]:
        log_lo = min(log_lo, (math.log10(abs(c0)) - n - math.log10(abs(c))) / (e - q0))
    # every |c| ω^q below 1e290 at the top end (the tracking margin of 1e6 included)
    top = min([TRACK_DECADES] + [min(290.0 - math.log10(abs(c)), 300.0) / e for c, e in terms if e > 0]) - 6
    return 10.0 ** max(log_lo, -TRACK_DECADES + 6), 10.0 ** min(log_hi, top)


def _argument(terms: qp.Terms) -> StabilityReport:
    # the zeros do not change with a positive scale: the largest coefficient becomes 1, so that every
    # term stays finite over the tracked band (coefficients of 3e306 overflowed their sum)
    big = max(abs(c) for c, _ in terms)
    terms = tuple((c / big, e) for c, e in terms)
    if min(abs(c) for c, _ in terms) < 1e-300:
        raise ModelError(
            "the characteristic quasi-polynomial's coefficients span more than 300 decades "
            f"({', '.join(f'{c * big:.3g} s^{e:g}' for c, e in terms)}): it cannot be evaluated in float64"
        )
    cn, qn = terms[0]
    c0, _ = terms[-1]
    lo, hi = root_scale(terms)
    w, ph, v = phase_track(terms, lo * 1e-6, hi * 1e6)
    # exact asymptotes at both ends
    ph0 = 0.0 if c0 > 0 else math.pi
    ph_inf = qn * math.pi / 2 + (0.0 if cn > 0 else math.pi)
    start = ph[0] + _wrap(ph0 - ph[0])
    end = ph[-1] + _wrap(ph_inf - ph[-1])
    delta = (end - ph[-1]) + (ph[-1] - ph[0]) + (ph[0] - start)
    n_rhp = qn / 2 - delta / math.pi
    # |D(jω)| against the sum of its terms' magnitudes: a relative cancellation, whatever the spread of
    # the coefficients (a near-zero of the largest term's scale is not a zero of D)
    with np.errstate(over="ignore", invalid="ignore"):
        size = sum(abs(c) * w**e for c, e in terms)
        near_zero = float(np.min(np.abs(v) / size))
    if not math.isfinite(n_rhp) or near_zero < 1e-10 or abs(n_rhp - round(n_rhp)) > 0.05:
        return StabilityReport(
            "marginal",
            "argument",
            f"zero(s) on or very near the imaginary axis (winding count {n_rhp:.3f})",
        )
    n_int = round(n_rhp)
    if n_int > 0:
        return StabilityReport(
            "unstable",
            "argument",
            f"{n_int} zero(s) with Re s > 0 (argument principle)",
            unstable_count=n_int,
        )
    return StabilityReport("stable", "argument", "no zeros with Re s >= 0 (argument principle)")


def _wrap(x: float) -> float:
    return (x + math.pi) % (2 * math.pi) - math.pi


#: Most frequency points one delayed closed-loop stability test may track (a stated budget).
