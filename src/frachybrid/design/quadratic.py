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
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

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
    note : str
        A remark on the verdict: with one subsystem there is no pair, the maximum is ``0`` and the
        condition holds trivially (the verdict is then the loop's own stability).

    Examples
    --------
    >>> import frachybrid as fh
    >>> q = fh.quadratic_stability(["4.39/(s+0.1746)", "4.45/(s+0.2)"], fh.fpi(0.15, 0.07, 0.71))
    >>> q.is_quadratically_stable, q.max_phase_difference < 90.0
    (True, True)
    """

    max_phase_difference: float
    is_quadratically_stable: bool
    pairs: tuple[PairPhase, ...]
    loop_stability: tuple[StabilityReport, ...]
    form: str
    note: str = ""

    def to_pandas(self) -> Any:
        """One row per pair of subsystems: its maximum phase difference (deg) and where (rad/s)."""
        import pandas as pd

        return pd.DataFrame(
            [{"i": p.i, "j": p.j, "max_deg": p.max_deg, "omega_at_max": p.omega_at_max} for p in self.pairs]
        )

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html, table_html

        pairs = table_html(
            ["pair", "max |Δ arg| (deg)", "at ω (rad/s)"],
            [(f"{p.i}-{p.j}", p.max_deg, p.omega_at_max) for p in self.pairs],
        )
        return summary_html(
            "Quadratic stability: " + ("yes" if self.is_quadratically_stable else "no"),
            [
                *([("note", self.note)] if self.note else []),
                ("max phase difference (deg)", self.max_phase_difference),
                ("bound (deg)", 90.0),
                ("every closed loop stable", all(r.is_stable for r in self.loop_stability)),
                ("polynomial", self.form),
            ],
            pairs,
        )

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
    if len(k.den) * len(g.den) + len(k.num) * len(g.num) <= 64:
        fast = _small_characteristic(k, g)
        if fast is not None:
            return fast
    return qp.add(qp.mul(k.den, g.den), qp.mul(k.num, g.num))


def _small_characteristic(k: FractionalTransferFunction, g: FractionalTransferFunction) -> qp.Terms | None:
    """``qp.add(qp.mul(den, den), qp.mul(num, num))`` for small factors, summed in the same order (so
    the same floats) without the general path's per-call overhead; ``None`` defers to that path for
    anything it would reject (underflow, overflow, exponents below the resolution)."""
    out: dict[float, float] = {}
    for a, b in ((k.den, g.den), (k.num, g.num)):
        part: dict[float, float] = {}
        for ca, qa in a:
            for cb, qb in b:
                c = ca * cb
                q = round(qa + qb, qp.EXPONENT_DECIMALS) + 0.0
                if c == 0.0 or not math.isfinite(c) or (q == 0.0 and qa + qb != 0.0):
                    return None
                part[q] = part.get(q, 0.0) + c
        for q, c in sorted(part.items(), key=lambda t: -t[0]):
            if c != 0.0:
                out[q] = out.get(q, 0.0) + c
    return tuple(sorted(((c, q) for q, c in out.items() if c != 0.0), key=lambda t: -t[1]))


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


class _Curves:
    """The ``L`` curves ``c_i(jω)`` evaluated together: a coefficient matrix over the union of the
    exponents times the powers ``(jω)^q`` (one matrix product per grid), and their exact limits."""

    def __init__(
        self,
        values: Any,
        limits: list[tuple[float, float]],
    ) -> None:
        self.values = values  # omega -> (L, n) complex
        self.limits = limits

    @classmethod
    def of_polynomials(cls, chars: list[qp.Terms]) -> _Curves:
        exps = sorted({q for t in chars for _, q in t})
        col = {q: i for i, q in enumerate(exps)}
        C = np.zeros((len(chars), len(exps)))
        for i, t in enumerate(chars):
            for c, q in t:
                C[i, col[q]] = c
        powers = np.array(exps)
        rot = np.array([qp.evaluate_jw(((1.0, e),), np.ones(1))[0] for e in exps])

        def values(w: NDArray[np.float64]) -> NDArray[np.complex128]:
            P = np.power(w[None, :], powers[:, None]) * rot[:, None]
            return np.asarray(C @ P)

        return cls(values, [_limits(t) for t in chars])

    @classmethod
    def of_return_differences(cls, k: FractionalTransferFunction, gs: list[Any]) -> _Curves:
        rds = [FractionalTransferFunction(((1.0, 0.0),)) + k * g for g in gs]
        lims = []
        for g in rds:
            lo_n, hi_n = _limits(g.num)
            lo_d, hi_d = _limits(g.den)
            lims.append((lo_n - lo_d, hi_n - hi_d))
        return cls(lambda w: np.array([g.freqresp(w) for g in rds]), lims)


def _phases(
    curves: _Curves, w: NDArray[np.float64], n_omega: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Continuous phases of every curve on a grid refined until no curve turns by more than 0.2 rad
    between neighbours (lightly damped roots turn it quickly).

    Returns the grid, the phases ``(L, n)`` (radians, on the branch of each curve's exact ``ω → 0``
    asymptote) and the limits ``(L, 2)`` as ``ω → 0`` and ``ω → ∞`` on the same branches.  The phase
    is ``angle`` plus whole turns: each step between neighbours is wrapped to ``(-π, π]`` and the
    whole turns are summed exactly (integers), so the phases do not drift along the grid.
    """
    for attempt in range(31):
        ang = np.angle(curves.values(w))
        d = np.diff(ang, axis=1)
        turns = np.round(d / (2 * math.pi))
        bad = np.nonzero(np.max(np.abs(d - 2 * math.pi * turns), axis=0) > 0.2)[0]
        if bad.size == 0 or w.size > 20 * n_omega or attempt == 30:
            break
        w = np.insert(w, bad + 1, np.sqrt(w[bad] * w[bad + 1]))
    phases = ang
    phases[:, 1:] -= 2 * math.pi * np.cumsum(turns, axis=1)
    limits = np.array(curves.limits, dtype=float).reshape(-1, 2)
    # the ω → 0 asymptote fixes each branch
    phases += (2 * math.pi * np.round((limits[:, 0] - phases[:, 0]) / (2 * math.pi)))[:, None]
    # the ω → ∞ limit on the same continuous branch (unstable roots change the net turn)
    limits[:, 1] += 2 * math.pi * np.round((phases[:, -1] - limits[:, 1]) / (2 * math.pi))
    return w, phases, limits


def _pair_indices(L: int, pairs: str) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    if pairs == "adjacent":
        return np.arange(L - 1), np.arange(1, L)
    i, j = np.triu_indices(L, 1)
    return i, j


def _pair_phases(
    curves: _Curves, w: NDArray[np.float64], n_omega: int, pairs: str, refine: bool
) -> list[PairPhase]:
    """Each pair's phase-difference curve and its supremum over ``[0, ∞)`` (see :func:`_phases`)."""
    w, phases, limits = _phases(curves, w, n_omega)
    results: list[PairPhase] = []
    for i, j in zip(*_pair_indices(phases.shape[0], pairs), strict=True):
        i, j = int(i), int(j)
        diff = np.abs(phases[i] - phases[j])
        lo = abs(limits[i, 0] - limits[j, 0])
        hi = abs(limits[i, 1] - limits[j, 1])
        kmax = int(np.argmax(diff))
        best, wbest = float(diff[kmax]), float(w[kmax])
        if refine and 0 < kmax < w.size - 1:
            best, wbest = _refine(curves, w, phases, i, j, kmax, best, wbest)
        mx, wmx = max([(best, wbest), (lo, 0.0), (hi, math.inf)], key=lambda c: c[0])
        results.append(
            PairPhase(i, j, w, np.degrees(diff), math.degrees(lo), math.degrees(hi), math.degrees(mx), wmx)
        )
    return results


def _max_pair_phase(curves: _Curves, w: NDArray[np.float64], n_omega: int, pairs: str) -> float:
    """The largest supremum over the pairs (degrees), as ``_pair_phases(..., refine=False)`` gives
    it, computed for all pairs at once without building their curves."""
    w, phases, limits = _phases(curves, w, n_omega)
    i, j = _pair_indices(phases.shape[0], pairs)
    on_grid = float(np.max(np.abs(phases[i] - phases[j])))
    at_limits = float(np.max(np.abs(limits[i] - limits[j])))
    return math.degrees(max(on_grid, at_limits))


def _refine(
    curves: _Curves,
    w: NDArray[np.float64],
    phases: NDArray[np.float64],
    i: int,
    j: int,
    kmax: int,
    best: float,
    wbest: float,
) -> tuple[float, float]:
    """A bounded scalar search for the maximum between the grid neighbours of ``kmax``."""
    from scipy.optimize import minimize_scalar

    a, b = math.log(w[kmax - 1]), math.log(w[kmax + 1])
    v0 = curves.values(np.array([w[kmax - 1]]))[[i, j], 0]
    p0 = (phases[i, kmax - 1], phases[j, kmax - 1])

    def neg(x: float) -> float:
        # continue each phase from the grid point below (less than 0.4 rad away)
        v = curves.values(np.array([math.exp(x)]))[[i, j], 0]
        return -abs(p0[0] + float(np.angle(v[0] / v0[0])) - p0[1] - float(np.angle(v[1] / v0[1])))

    res = minimize_scalar(neg, bounds=(a, b), method="bounded", options={"xatol": 1e-12})
    if -res.fun > best:
        return float(-res.fun), math.exp(float(res.x))
    return best, wbest


def max_phase_difference(
    plants: list[FractionalTransferFunction],
    controller: FractionalTransferFunction,
    pairs: str = "adjacent",
    n_omega: int = 600,
) -> float:
    """Largest pairwise phase difference (degrees) of the characteristic polynomials, without the
    loops' own stability tests or the refinement (what a tuner evaluates at every point)."""
    chars = [characteristic_polynomial(controller, g) for g in plants]
    return _max_pair_phase(_Curves.of_polynomials(chars), _grid(chars, n_omega), n_omega, pairs)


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
        Subsystems ``G_1..G_L`` (transfer functions, strings or python-control models).  With one
        subsystem there is no pair: the maximum is ``0``, ``note`` says the condition holds
        trivially, and the verdict is that loop's own stability.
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
    gs = [as_ftf(g, f"plants[{i}]") for i, g in enumerate(_checks.models(plants, "plants", minimum=1))]
    if not isinstance(pairs, str) or pairs not in ("adjacent", "all"):
        raise ModelError(f"pairs must be 'adjacent' or 'all', got {_checks.show(pairs)}")
    if not isinstance(form, str) or form not in ("characteristic", "return_difference"):
        raise ModelError(f"form must be 'characteristic' or 'return_difference', got {_checks.show(form)}")
    n_omega = _checks.integer(n_omega, "n_omega", low=16, high=10**7)
    refine = _checks.boolean(refine, "refine")
    k = as_ftf(controller, "controller")
    chars = [characteristic_polynomial(k, g) for g in gs]
    if form == "characteristic":
        curves = _Curves.of_polynomials(chars)
    else:
        curves = _Curves.of_return_differences(k, gs)
    results = _pair_phases(curves, _grid(chars, n_omega), n_omega, pairs, refine) if len(gs) > 1 else []
    loops = tuple(stability_of_terms(c) for c in chars)
    max_diff = max((p.max_deg for p in results), default=0.0)
    ok = max_diff < 90.0 and all(r.verdict == "stable" for r in loops)
    note = "" if len(gs) > 1 else "one subsystem: no pair to compare, so the condition holds trivially"
    return QuadraticStabilityReport(max_diff, ok, tuple(results), loops, form, note)
