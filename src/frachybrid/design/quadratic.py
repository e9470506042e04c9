"""Quadratic stability of a switched loop: phase differences of closed-loop characteristic polynomials.

For one controller ``K`` and subsystems ``G_1..G_L`` the paper's condition (its
eq. (rL)) is ``|arg c_i(jω) - arg c_j(jω)| < π/2`` for all ``ω >= 0`` and each
loop stable, where ``c_i`` is the closed-loop characteristic (quasi-)polynomial.

Which ``c_i`` (``form``)
------------------------
``"characteristic"`` (default)
    ``c_i = den(K)·den(G_i) + num(K)·num(G_i)`` with ``K`` and ``G_i`` in their
    canonical form (:class:`~frachybrid.models.transfer.FractionalTransferFunction`:
    no common power of ``s``, leading denominator coefficient 1).  This is the
    polynomial whose zeros are the closed-loop poles, as in the paper.  A positive
    scaling of ``c_i`` leaves its phase unchanged.
``"return_difference"``
    ``c_i = 1 + K G_i``.  This differs from the above by the phase of
    ``den(K) den(G_i)``, which is not common to all ``i`` when the plants' poles
    differ, so it gives different numbers; offered for comparison only.

Phases are unwrapped along the frequency axis from the exact ``ω → 0``
asymptote (``arg c(jω) → q_0 π/2 + arg c_0`` for the lowest term ``c_0 s^{q_0}``)
and the ``ω → ∞`` limit is taken from the highest terms, so the curve over
``[0, ∞)`` is covered analytically at both ends; the maximum is refined by a
bounded scalar search around the largest grid value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from frachybrid import _checks
from frachybrid.errors import ModelError
from frachybrid.frequency.response import as_ftf
from frachybrid.frequency.stability import StabilityReport, stability_of_terms
from frachybrid.models import quasipoly as qp
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["PairPhase", "QuadraticStabilityReport", "characteristic_polynomial", "quadratic_stability"]

Form = Literal["characteristic", "return_difference"]


@dataclass(frozen=True)
class PairPhase:
    """Phase difference of one pair of closed loops.

    Attributes
    ----------
    i, j : int
        Subsystem indices (0-based).
    omega : ndarray
        Frequencies (rad/s) of the curve.
    difference_deg : ndarray
        ``|arg c_i(jω) - arg c_j(jω)|`` in degrees on ``omega``.
    limit_low_deg, limit_high_deg : float
        Exact limits as ``ω → 0`` and ``ω → ∞`` (degrees).
    max_deg : float
        Supremum over ``[0, ∞)`` (degrees).
    omega_at_max : float
        Where it occurs (rad/s; ``0`` or ``inf`` for a limit).
    """

    i: int
    j: int
    omega: NDArray[np.float64]
    difference_deg: NDArray[np.float64]
    limit_low_deg: float
    limit_high_deg: float
    max_deg: float
    omega_at_max: float


@dataclass(frozen=True)
class QuadraticStabilityReport:
    """Result of :func:`quadratic_stability`.

    Attributes
    ----------
    max_phase_difference : float
        Largest maximum over all pairs (degrees).
    is_quadratically_stable : bool
        All maxima ``< 90°`` and every closed loop stable.
    pairs : tuple of PairPhase
    loop_stability : tuple of StabilityReport
        Each closed loop's own stability (from the zeros of ``c_i``).
    form : str
        Which polynomial was used (see the module docstring).
    """

    max_phase_difference: float
    is_quadratically_stable: bool
    pairs: tuple[PairPhase, ...]
    loop_stability: tuple[StabilityReport, ...]
    form: str

    def plot(self, **kwargs: Any) -> Any:
        """Phase-difference curves against frequency; returns the figure."""
        from frachybrid.plotting.design import phase_difference_plot

        return phase_difference_plot(self, **kwargs)


def characteristic_polynomial(K: Any, G: Any) -> qp.Terms:
    """``den(K)·den(G) + num(K)·num(G)`` as quasi-polynomial terms (canonical forms of K and G)."""
    k = as_ftf(K, "controller")
    g = as_ftf(G, "plant")
    if k.delay or g.delay:
        raise ModelError("delays are not supported in the characteristic polynomial")
    return qp.add(qp.mul(k.den, g.den), qp.mul(k.num, g.num))


def _limits(terms: qp.Terms) -> tuple[float, float]:
    c0, q0 = terms[-1]
    cn, qn = terms[0]
    return q0 * math.pi / 2 + (0.0 if c0 > 0 else math.pi), qn * math.pi / 2 + (0.0 if cn > 0 else math.pi)


def _grid(polys: list[qp.Terms], n: int) -> NDArray[np.float64]:
    lo, hi = math.inf, 0.0
    for t in polys:
        if len(t) > 1:
            a, b = _scale(t)
            lo, hi = min(lo, a), max(hi, b)
    if not math.isfinite(lo):
        lo, hi = 1.0, 1.0
    return np.geomspace(lo * 1e-4, hi * 1e4, n)


def _scale(terms: qp.Terms) -> tuple[float, float]:
    from frachybrid.frequency.stability import root_scale

    return root_scale(terms)


def quadratic_stability(
    plants: Any,
    controller: Any,
    pairs: Literal["adjacent", "all"] = "adjacent",
    *,
    form: Form = "characteristic",
    n_omega: int = 4000,
    refine: bool = True,
) -> QuadraticStabilityReport:
    """Quadratic-stability test of a switched loop (the paper's eq. (rL)).

    Parameters
    ----------
    plants : sequence of models
        Subsystems ``G_1..G_L`` (transfer functions, strings or python-control models).
    controller : model
        The controller ``K``.
    pairs : {"adjacent", "all"}
        ``"adjacent"`` checks ``(1,2), (2,3), ...`` as in the paper; ``"all"`` every pair.
    form : {"characteristic", "return_difference"}
        Which polynomial ``c_i`` (see the module docstring).
    n_omega : int
        Points of the logarithmic grid.
    refine : bool
        Refine the maximum by a bounded scalar search (off inside optimisers, for speed).

    Examples
    --------
    >>> import frachybrid as fh
    >>> rep = fh.quadratic_stability(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.fpi(0.15, 0.07, 0.71))
    >>> rep.is_quadratically_stable
    True
    """
    gs = [as_ftf(g, f"plants[{i}]") for i, g in enumerate(_checks.models(plants, "plants", minimum=2))]
    if not isinstance(pairs, str) or pairs not in ("adjacent", "all"):
        raise ModelError(f"pairs must be 'adjacent' or 'all', got {_checks.show(pairs)}")
    if not isinstance(form, str) or form not in ("characteristic", "return_difference"):
        raise ModelError(f"form must be 'characteristic' or 'return_difference', got {_checks.show(form)}")
    n_omega = _checks.integer(n_omega, "n_omega", low=16, high=10**7)
    refine = _checks.boolean(refine, "refine")
    k = as_ftf(controller, "controller")
    chars = [characteristic_polynomial(k, g) for g in gs]
    values: list[Any]
    if form == "characteristic":
        values = [lambda w, t=t: qp.evaluate_jw(t, w) for t in chars]
        lims = [_limits(t) for t in chars]
    else:
        rds = [FractionalTransferFunction(((1.0, 0.0),)) + k * g for g in gs]
        values = [g.freqresp for g in rds]
        lims = []
        for g in rds:
            lo_n, hi_n = _limits(g.num)
            lo_d, hi_d = _limits(g.den)
            lims.append((lo_n - lo_d, hi_n - hi_d))
    w = _grid(chars, n_omega)
    # refine the grid until every curve turns by less than 0.2 rad between neighbours, so that the
    # phase is continued correctly (lightly damped roots turn it quickly)
    for _ in range(30):
        vals = [fn(w) for fn in values]
        turn = np.max([np.abs(np.angle(v[1:] / v[:-1])) for v in vals], axis=0)
        bad = np.nonzero(turn > 0.2)[0]
        if bad.size == 0 or w.size > 20 * n_omega:
            break
        w = np.insert(w, bad + 1, np.sqrt(w[bad] * w[bad + 1]))
    vals = [fn(w) for fn in values]
    phases = []
    limits = []
    for v, (lo_lim, hi_lim) in zip(vals, lims, strict=True):
        ph = np.unwrap(np.angle(v))
        ph += 2 * math.pi * round((lo_lim - ph[0]) / (2 * math.pi))  # anchored at the ω → 0 asymptote
        # the ω → ∞ limit on the same continuous branch (unstable roots change the net turn)
        limits.append((lo_lim, hi_lim + 2 * math.pi * round((ph[-1] - hi_lim) / (2 * math.pi))))
        phases.append(ph)
    idx_pairs = (
        list(zip(range(len(gs) - 1), range(1, len(gs)), strict=True))
        if pairs == "adjacent"
        else list(combinations(range(len(gs)), 2))
    )
    results: list[PairPhase] = []
    for i, j in idx_pairs:
        diff = np.abs(phases[i] - phases[j])
        lo = abs(limits[i][0] - limits[j][0])
        hi = abs(limits[i][1] - limits[j][1])
        kmax = int(np.argmax(diff))
        best, wbest = float(diff[kmax]), float(w[kmax])
        if refine and 0 < kmax < w.size - 1:
            a, b = math.log(w[kmax - 1]), math.log(w[kmax + 1])
            w0 = np.array([w[kmax - 1]])
            v0 = [values[i](w0)[0], values[j](w0)[0]]
            p0 = [phases[i][kmax - 1], phases[j][kmax - 1]]

            def neg(x: float, i: int = i, j: int = j, v0: Any = v0, p0: Any = p0) -> float:
                # continue each phase from the grid point below (less than 0.4 rad away)
                ww = np.array([math.exp(x)])
                pi_ = p0[0] + float(np.angle(values[i](ww)[0] / v0[0]))
                pj_ = p0[1] + float(np.angle(values[j](ww)[0] / v0[1]))
                return -abs(pi_ - pj_)

            res = minimize_scalar(neg, bounds=(a, b), method="bounded", options={"xatol": 1e-12})
            if -res.fun > best:
                best, wbest = float(-res.fun), math.exp(float(res.x))
        cands = [(best, wbest), (lo, 0.0), (hi, math.inf)]
        mx, wmx = max(cands, key=lambda c: c[0])
        results.append(
            PairPhase(i, j, w, np.degrees(diff), math.degrees(lo), math.degrees(hi), math.degrees(mx), wmx)
        )
    loops = tuple(stability_of_terms(c) for c in chars)
    max_diff = max(p.max_deg for p in results)
    ok = max_diff < 90.0 and all(r.verdict == "stable" for r in loops)
    return QuadraticStabilityReport(max_diff, ok, tuple(results), loops, form)
