"""Convolution weights of the fractional integration rules.

Every scheme is written in the Volterra form of the Caputo problem,
``x(t) = T(t) + I^α f(t)``, discretised on ``t_n = n h`` as

    x_n = T_n + h^α ( Σ_{j=0}^{n} w_{n-j} f_j + s_n f_0 + Σ_{j=1}^{m} W_{n,j} f_j ),

with convolution weights ``w`` (the method), a first-point correction ``s``
(trapezoid only) and optional Lubich starting weights ``W``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from itertools import product

import numpy as np
from numpy.typing import NDArray

_SERIES_FROM = 40
#: Rows of the starting-weight residuals summed directly (the rest by FFT); see :func:`starting_data`.
#: (The stepper needs the residuals of its start-up block only: see ``history.virtual_start``.)
DIRECT_ROWS = 2048
#: Points per chunk of the elementwise passes over a residual row (keeps temporaries small).
_CHUNK = 1 << 16


def _binomials(p: float, ms: range) -> NDArray[np.float64]:
    from scipy.special import binom

    return np.array([binom(p, m) for m in ms], dtype=float)


def trapezoid_weights(alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Product-integration trapezoidal weights ``w_0..w_n`` and first-point corrections ``s_0..s_n``.

    ``w_0 = 1/Γ(α+2)``, ``w_k = ((k+1)^{α+1} - 2k^{α+1} + (k-1)^{α+1})/Γ(α+2)``;
    the weight of ``f_0`` at step ``n`` is ``c_n/Γ(α+2)`` with
    ``c_n = (n-1)^{α+1} - n^α (n - α - 1)``, so ``s_n = (c_n - a_n)/Γ(α+2)``.
    Indices from ``_SERIES_FROM`` on use series expansions in ``1/k`` (no cancellation); one
    compiled pass computes both (``frachybrid.timesim.kernels.trapezoid_weights``).
    """
    from scipy.special import gamma

    from frachybrid.timesim import kernels

    p = alpha + 1.0
    w = np.empty(n + 1)
    s = np.empty(n + 1)
    kernels.trapezoid_weights(p, gamma(alpha + 2.0), _binomials(p, range(2, 16)), _SERIES_FROM, w, s)
    return w, s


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
    out: set[float] = set()
    ranges = [range(math.ceil(limit / a) + 1) for a in uniq]
    for ks in product(*ranges):
        gam = sum(k * a for k, a in zip(ks, uniq, strict=True))
        if 0 < gam < limit - 1e-12 and not float(round(gam, 12)).is_integer():
            out.add(round(gam, 12))
    return tuple(sorted(out)[:max_terms])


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
    from scipy.special import gamma

    if not gammas:
        return np.zeros((n + 1, 0))
    allg = sorted({0.0, *exact_exponents, *gammas})
    m = len(allg)
    j = np.arange(1, m + 1, dtype=float)
    V = j[None, :] ** np.asarray(allg)[:, None]  # V[g, j]
    idx = np.arange(n + 1, dtype=float)
    R = np.zeros((m, n + 1))
    for r, gam in enumerate(allg):
        if gam in exact_exponents:
            continue
        exact = gamma(gam + 1) / gamma(gam + alpha + 1) * idx ** (gam + alpha)
        g = idx**gam
        g[0] = 1.0 if gam == 0 else 0.0
        conv = _residual_sum(g, w[: n + 1])
        R[r] = exact - conv - s[: n + 1] * g[0]
    W = (np.linalg.inv(V) @ R).T  # one small inverse, then a matrix product over all N
    W[0] = 0.0
    return W


@dataclass(frozen=True)
class StartingData:
    """Lubich starting weights in factored form: ``W[n, j] = Σ_r Vinv[j, r] R[r, n]``.

    ``R`` holds the base rule's quadrature errors only for the exponents it does not integrate
    exactly (``rows`` says which rows of the full ``(m, N+1)`` matrix they are; the others are zero),
    so it costs one array of length ``N`` per such exponent.
    """

    Vinv: NDArray[np.float64]  # (m, m): rows j = 1..m, columns r (exponents)
    R: NDArray[np.float64]  # (len(rows), N + 1)
    rows: tuple[int, ...]

    @property
    def m(self) -> int:
        """Number of starting points."""
        return int(self.Vinv.shape[0])

    def weights(self, n_rows: int) -> NDArray[np.float64]:
        """``W[0..n_rows-1, :]`` (small: the start-up block)."""
        W = (
            self.R[:, :n_rows].T @ self.Vinv[:, list(self.rows)].T
            if self.rows
            else np.zeros((n_rows, self.m))
        )
        W[0] = 0.0
        return np.asarray(W)

    def coefficients(self, f: NDArray[np.float64]) -> NDArray[np.float64]:
        """``c`` with ``Σ_j W[k, j] f_j = c · R[:, k]`` for ``k >= 1`` (``f``: ``(m,)``)."""
        return np.asarray(self.Vinv[:, list(self.rows)].T @ f) if self.rows else np.zeros(0)

    def combine(self, f: NDArray[np.float64], n: int) -> NDArray[np.float64]:
        """``Σ_j W[k, j] f_j`` for ``k = 0..n`` (``f``: ``(m,)``) without forming ``W``."""
        if not self.rows:
            return np.zeros(n + 1)
        c = self.Vinv[:, list(self.rows)].T @ f  # (len(rows),)
        out = c @ self.R[:, : n + 1]
        out[0] = 0.0
        return np.asarray(out)


def starting_data(
    alpha: float,
    w: NDArray[np.float64],
    s: NDArray[np.float64],
    gammas: list[float],
    exact_exponents: tuple[float, ...],
    n: int,
) -> StartingData:
    """The factored starting weights of :func:`starting_weights` (same definition, less memory)."""
    from scipy.special import gamma

    allg = sorted({0.0, *exact_exponents, *gammas})
    m = len(allg)
    j = np.arange(1, m + 1, dtype=float)
    V = j[None, :] ** np.asarray(allg)[:, None]  # V[g, j]
    Vinv = np.linalg.inv(V)  # Vinv[j, g]
    rows = [r for r, gam in enumerate(allg) if gam not in exact_exponents]
    R = np.empty((len(rows), n + 1))
    for q, r in enumerate(rows):
        gam = allg[r]
        # R = Γ(γ+1)/Γ(γ+α+1) n^{γ+α} - Σ_j w_{n-j} j^γ - s_n 0^γ, built in its row: j^γ is written
        # there, convolved in place, and the exact term is added in chunks (no length-N temporaries)
        out = R[q]
        g0 = 1.0 if gam == 0 else 0.0
        for lo in range(0, n + 1, _CHUNK):
            k = np.arange(lo, min(n + 1, lo + _CHUNK), dtype=float)
            np.power(k, gam, out=out[lo : lo + k.size])
        out[0] = g0
        _residual_sum(out, w[: n + 1], out=out)
        c = gamma(gam + 1) / gamma(gam + alpha + 1)
        for lo in range(0, n + 1, _CHUNK):
            k = np.arange(lo, min(n + 1, lo + _CHUNK), dtype=float)
            exact = np.power(k, gam + alpha)
            exact *= c
            if g0:
                exact -= s[lo : lo + k.size] * g0
            np.subtract(exact, out[lo : lo + k.size], out=out[lo : lo + k.size])
    return StartingData(Vinv, R, tuple(rows))


def _residual_sum(
    g: NDArray[np.float64], w: NDArray[np.float64], out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """``Σ_j w_{n-j} g_j`` for ``n < len(g)``: by FFT, the first :data:`DIRECT_ROWS` rows summed directly.

    The starting-weight residuals are differences of two sums growing like ``n^(γ+α)``; an FFT's
    rounding, relative to the largest terms, would swamp the small early rows that the start-up
    block solves with (measured: step 1 of a system of orders 1.3 and 0.6 was 2-5 % off, and
    the FFT libraries disagreed there), so those rows are summed directly.
    """
    k = min(g.size, DIRECT_ROWS)
    head = np.convolve(g[:k], w[:k])[:k]  # before out (which may be g) is written
    out = _convolve(g, w, out)
    out[:k] = head
    return out


def _convolve(
    a: NDArray[np.float64], b: NDArray[np.float64], out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """The first ``len(a)`` terms of the linear convolution (FFT for long ones; into ``out``, which
    may be ``a``)."""
    if a.size <= 64:
        conv = np.convolve(a, b)[: a.size]
        if out is None:
            return conv
        out[:] = conv
        return out
    from frachybrid.timesim import fft

    return fft.backend().convolve(a, b, out)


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
