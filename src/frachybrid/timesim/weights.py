"""Convolution weights of the fractional integration rules.

Every scheme is written in the Volterra form of the Caputo problem,
``x(t) = T(t) + I^α f(t)``, discretised on ``t_n = n h`` as

    x_n = T_n + h^α ( Σ_{j=0}^{n} w_{n-j} f_j + s_n f_0 + Σ_{j=1}^{m} W_{n,j} f_j ),

with convolution weights ``w`` (the method), a first-point correction ``s``
(trapezoid only) and optional Lubich starting weights ``W``.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

_SERIES_FROM = 40


def _binomials(p: float, ms: range) -> NDArray[np.float64]:
    from scipy.special import binom

    return np.array([binom(p, m) for m in ms], dtype=float)


def trapezoid_weights(alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Product-integration trapezoidal weights ``w_0..w_n`` and first-point corrections ``s_0..s_n``.

    ``w_0 = 1/Γ(α+2)``, ``w_k = ((k+1)^{α+1} - 2k^{α+1} + (k-1)^{α+1})/Γ(α+2)``;
    the weight of ``f_0`` at step ``n`` is ``c_n/Γ(α+2)`` with
    ``c_n = (n-1)^{α+1} - n^α (n - α - 1)``, so ``s_n = (c_n - a_n)/Γ(α+2)``.
    Indices from ``_SERIES_FROM`` on use series expansions in ``1/k`` (no cancellation) times
    ``k^{α-1}``; those powers are made by :func:`_powers`, then one compiled pass computes both
    (``frachybrid.timesim.kernels.trapezoid_weights``).
    """
    from scipy.special import gamma

    from frachybrid.timesim import kernels

    p = alpha + 1.0
    w = np.empty(n + 1)
    s = np.empty(n + 1)
    _powers(p - 2.0, _SERIES_FROM, w)
    kernels.trapezoid_weights(p, gamma(alpha + 2.0), _binomials(p, range(2, 16)), _SERIES_FROM, w, s)
    return w, s


#: Indices per chunk of :func:`_powers` (its temporary index array stays this small).
_POWER_CHUNK = 1 << 16


def _powers(q: float, k0: int, out: NDArray[np.float64]) -> None:
    """``out[k] = k^q`` for ``k >= k0``, in place, by ``numpy.power``.

    numpy's SIMD power is within 0.66 ulp of the exact power (measured against 40-digit mpmath on
    3000 indices up to 10^7 for six exponents; the C library's is within 0.5 ulp and
    ``exp(q log k)`` within ``|q log k|/2`` ulp, up to 8 ulp at ``k = 10^7``) and about 4x faster
    than a compiled scalar loop: the N powers were most of the cost of the weights.
    """
    n = out.shape[0]
    for lo in range(k0, n, _POWER_CHUNK):
        hi = min(n, lo + _POWER_CHUNK)
        np.power(np.arange(lo, hi, dtype=np.float64), q, out=out[lo:hi])


def gl_weights(alpha: float, n: int) -> NDArray[np.float64]:
    """Grünwald–Letnikov (BDF1 convolution quadrature) weights of ``(1-ζ)^{-α}``.

    ``w_0 = 1``, ``w_k = w_{k-1} (k - 1 + α)/k``.
    """
    k = np.arange(1, n + 1, dtype=float)
    return np.concatenate(([1.0], np.cumprod((k - 1 + alpha) / k)))


def correction_exponents(alphas: NDArray[np.float64], limit: float = 1.0, max_terms: int = 6) -> list[float]:
    """Exponents ``γ = Σ k_i α_i < limit`` (``k_i >= 0``, not all zero) of the solution's singular start.

    These are the powers of ``t`` that limit the product trapezoid rule to
    order ``1 + γ``; starting weights that integrate them exactly restore order 2.
    At most ``max_terms`` of the smallest are returned.
    """
    return list(_exponents(tuple(sorted({float(a) for a in alphas})), float(limit), int(max_terms)))


@lru_cache(maxsize=256)
def _exponents(uniq: tuple[float, ...], limit: float, max_terms: int) -> tuple[float, ...]:
    """:func:`correction_exponents` of the distinct orders ``uniq`` (cached: every new segment of a
    hybrid run asks again)."""
    # the sums in increasing order from a heap: O(max_terms x orders) work, however small an order
    # is (the product of ranges(limit/α) took 1e7 steps at α = 1e-7)
    out: list[float] = []
    seen: set[float] = set()
    heap = [round(a, 12) for a in uniq if a > 0]
    heapq.heapify(heap)
    while heap and len(out) < max_terms:
        gam = heapq.heappop(heap)
        if gam in seen:
            continue
        seen.add(gam)
        if gam >= limit - 1e-12:
            break
        if not float(gam).is_integer():
            out.append(gam)
        for a in uniq:
            heapq.heappush(heap, round(gam + a, 12))
    return tuple(out)


def start_exponents(
    gammas: list[float] | tuple[float, ...], exact_exponents: tuple[float, ...]
) -> list[float]:
    """The exponents of the starting weights, ``{0} ∪ exact_exponents ∪ gammas`` in increasing order
    (one per starting point ``j = 1..m``)."""
    return sorted({0.0, *exact_exponents, *gammas})


def _residuals(
    alpha: float, w: NDArray[np.float64], s: NDArray[np.float64], exps: list[float], n: int
) -> NDArray[np.float64]:
    """``R[q, k] = Γ(γ+1)/Γ(γ+α+1) k^{γ+α} - Σ_{j<=k} w_{k-j} j^γ - s_k 0^γ`` for each ``γ`` of
    ``exps`` and ``k = 0..n``: the base rule's quadrature errors of ``t^γ`` (units ``h = 1``).

    Summed directly, for the few rows a start-up block needs (and for references in tests); the
    rows of a whole horizon are carried by the history instead (``history.virtual_start``).
    """
    from scipy.special import gamma

    idx = np.arange(n + 1, dtype=float)
    R = np.empty((len(exps), n + 1))
    for q, gam in enumerate(exps):
        g0 = 1.0 if gam == 0 else 0.0
        g = np.power(idx, gam)
        g[0] = g0
        exact = np.power(idx, gam + alpha)
        exact *= gamma(gam + 1) / gamma(gam + alpha + 1)
        if g0:
            exact -= s[: n + 1] * g0
        R[q] = exact - np.convolve(g, w[: n + 1])[: n + 1]
    return R


def starting_weights(
    alpha: float,
    w: NDArray[np.float64],
    s: NDArray[np.float64],
    gammas: list[float],
    exact_exponents: tuple[float, ...],
    n: int,
) -> NDArray[np.float64]:
    """Lubich starting weights ``W[n, j]`` (``n = 0..N``, ``j = 1..m``).

    The rows are the exponents ``{0} ∪ exact_exponents ∪ gammas``.  For each
    row ``γ``, ``Σ_j W[n, j] j^γ`` equals the base rule's quadrature error of ``t^γ``
    at ``t_n`` (units ``h = 1``):
    ``Γ(γ+1)/Γ(γ+α+1) n^{γ+α} - (Σ_{j=0}^{n} w_{n-j} j^γ + s_n 0^γ)``; for the
    exponents the base rule already integrates exactly (``exact_exponents``) the
    correction is set to vanish, so the corrected rule stays exact for them.
    """
    if not gammas:
        return np.zeros((n + 1, 0))
    allg = start_exponents(gammas, exact_exponents)
    j = np.arange(1, len(allg) + 1, dtype=float)
    V = j[None, :] ** np.asarray(allg)[:, None]  # V[g, j]
    R = np.zeros((len(allg), n + 1))
    for r, gam in enumerate(allg):
        if gam not in exact_exponents:
            R[r] = _residuals(alpha, w, s, [gam], n)[0]
    W = (np.linalg.inv(V) @ R).T  # one small inverse, then a matrix product over all N
    W[0] = 0.0
    return W


@dataclass(frozen=True)
class StartingData:
    """Lubich starting weights in factored form: ``W[n, j] = Σ_r Vinv[j, r] R[r, n]``.

    ``R`` holds the base rule's quadrature errors only for the exponents it does not integrate
    exactly (``exponents``; ``rows`` says which rows of the full ``(m, N+1)`` matrix they are, the
    others are zero).
    """

    Vinv: NDArray[np.float64]  # (m, m): rows j = 1..m, columns r (exponents)
    R: NDArray[np.float64]  # (len(rows), N + 1)
    rows: tuple[int, ...]
    exponents: tuple[float, ...]  # the exponent of each row of R

    @property
    def m(self) -> int:
        """Number of starting points."""
        return int(self.Vinv.shape[0])

    def weights(self, n_rows: int) -> NDArray[np.float64]:
        """``W[0..n_rows-1, :]``."""
        W = (
            self.R[:, :n_rows].T @ self.Vinv[:, list(self.rows)].T
            if self.rows
            else np.zeros((n_rows, self.m))
        )
        W[0] = 0.0
        return np.asarray(W)


def starting_data(
    alpha: float,
    w: NDArray[np.float64],
    s: NDArray[np.float64],
    gammas: list[float],
    exact_exponents: tuple[float, ...],
    n: int,
) -> StartingData:
    """The starting weights of :func:`starting_weights` in factored form, rows ``0..n``."""
    allg = start_exponents(gammas, exact_exponents)
    j = np.arange(1, len(allg) + 1, dtype=float)
    V = j[None, :] ** np.asarray(allg)[:, None]  # V[g, j]
    rows = [r for r, gam in enumerate(allg) if gam not in exact_exponents]
    exps = [allg[r] for r in rows]
    return StartingData(np.linalg.inv(V), _residuals(alpha, w, s, exps, n), tuple(rows), tuple(exps))


def rectangle_weights(alpha: float, n: int) -> NDArray[np.float64]:
    """Explicit product-rectangle (predictor) weights, shifted to the convolution index.

    ``p_0 = 0`` and ``p_k = (k^α - (k-1)^α)/Γ(α+1)`` for ``k >= 1``, so that the
    predictor ``Σ_{j=0}^{n-1} b_{n-1-j} f_j`` is ``Σ_{j=0}^{n} p_{n-j} f_j``.
    """
    from scipy.special import gamma

    k = np.arange(n + 1, dtype=float)
    p = np.zeros(n + 1)
    p[1:] = (k[1:] ** alpha - (k[1:] - 1) ** alpha) / gamma(alpha + 1)
    return p
