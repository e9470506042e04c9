"""The start-up block of a stepper: the first ``m`` steps, coupled by Lubich's starting weights.

Row ``(n, i)`` (step ``n = 1..m``, state ``i``) of the block reads

    x_{n,i} - Σ_j c[i, n, j] (A x_j)_i = T[n, i] + h^α_i (w_n + s_n) f0_i + Σ_j c[i, n, j] b_{j,i},

with ``c = h^α (W[n, j] + w_{n-j})`` (the latter for ``j <= n``).  When the exponents of the
starting weights lie close together (small orders, or several orders whose sums cluster, such as
``0.1, 0.2, …, 0.6``) the weights ``W`` are huge with alternating signs: their row sums
``Σ_j |W[n, j]|`` reach 10⁹, while the combinations ``Σ_j W[n, j] f_j`` of a smooth ``f`` stay of
order one.  Solved in double precision such a block loses up to nine digits: its rounding, not
the discretisation, then sets the error of the whole run (a plateau near 10⁻⁶).

:func:`refined_solve` removes that loss.  The weights of the block are computed once per order in
40-digit arithmetic (mpmath, :func:`extended_start`) and kept as double-double pairs; the block is
solved in double and refined (mixed-precision iterative refinement) with residuals summed in
double-double, until the correction is below a unit in the last place; the solution, its sources
``f`` and the coefficients ``c = V^{-1} f`` of the virtual starting source are returned rounded to
double.  The result is the exact-arithmetic solution of the block rounded once.

The double-double helpers are the error-free transformations of Dekker and Knuth (``two_sum``,
``two_prod``) and a vectorised cascaded sum (Ogita, Rump and Oishi's *Sum2*): results as accurate as
if computed in twice the working precision, then rounded.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid.timesim.weights import start_exponents

__all__ = ["AMPLIFICATION_LIMIT", "ExtendedStart", "extended_start", "refined_solve", "startup_solve"]

#: Start-up blocks whose starting weights amplify rounding more than this (the largest row sum
#: ``Σ_j |W[n, j]|``) are solved by :func:`refined_solve`; below it a double solve loses less than
#: three digits and :func:`startup_solve` is used.
AMPLIFICATION_LIMIT = 1e3
#: Decimal digits of the arithmetic that computes the starting weights of a refined block.
DIGITS = 40
#: Most refinement sweeps (each gains about ``16 - log10(condition)`` digits).
MAX_SWEEPS = 6

F64 = NDArray[np.float64]
DD = tuple[F64, F64]  # a double-double array: value = hi + lo, |lo| <= ulp(hi)/2

_SPLIT = 134217729.0  # 2^27 + 1


# --------------------------------------------------------------------------- double-double helpers
def two_sum(a: Any, b: Any) -> DD:
    """``s + e = a + b`` exactly, ``s = fl(a + b)`` (Knuth)."""
    s = np.add(a, b)
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _split(a: Any) -> DD:
    c = _SPLIT * np.asarray(a, dtype=float)
    hi = c - (c - a)
    return hi, a - hi


def two_prod(a: Any, b: Any) -> DD:
    """``p + e = a b`` exactly, ``p = fl(a b)`` (Dekker; no overflow for ``|a|, |b| < 1e150``)."""
    p = np.multiply(a, b)
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def sum2(t: F64) -> DD:
    """The sum of ``t`` along its last axis as a double-double (a pairwise *Sum2*)."""
    err = np.zeros(t.shape[:-1])
    while t.shape[-1] > 1:
        if t.shape[-1] % 2:
            t = np.concatenate([t, np.zeros((*t.shape[:-1], 1))], axis=-1)
        t, e = two_sum(t[..., 0::2], t[..., 1::2])
        err = err + e.sum(axis=-1)
    return two_sum(t[..., 0], err)


def dd_mul(a: DD, b: DD | F64) -> list[F64]:
    """The terms of ``a b`` for a double-double ``a`` and ``b`` (broadcast), to be summed by
    :func:`sum2`: the exact product of the leading parts and the two cross terms."""
    b_hi, b_lo = b if isinstance(b, tuple) else (b, None)
    p, e = two_prod(a[0], b_hi)
    terms = [p, e, a[1] * b_hi]
    if b_lo is not None:
        terms.append(a[0] * b_lo)
    return [np.broadcast_to(x, p.shape) for x in terms]


def dd_sum(terms: list[F64]) -> DD:
    """``Σ terms`` (equal shapes) as a double-double."""
    return sum2(np.stack(terms, axis=-1))


def _dd_of(x: Any) -> DD:
    hi = np.array([float(v) for v in x], dtype=float)
    lo = np.array([float(v - h) for v, h in zip(x, hi, strict=True)], dtype=float)
    return hi, lo


# --------------------------------------------------------------------------- the block's weights
@dataclass(frozen=True)
class ExtendedStart:
    """Starting weights of a start-up block of one order as double-double pairs (from 40 digits).

    Attributes
    ----------
    W : tuple of ndarray
        ``W[n, j]``, rows ``n = 0..m``, columns ``j = 1..m`` (``(m + 1, m)``), ``hi`` and ``lo``.
    Vinv : tuple of ndarray
        The columns of ``V^{-1}`` for the corrected exponents (``(m, q)``): the coefficients of
        the virtual starting source are ``c = Vinv^T f``.
    """

    W: DD
    Vinv: DD


def extended_start(
    alpha: float,
    w: F64,
    s: F64,
    gammas: list[float] | tuple[float, ...],
    exact_exponents: tuple[float, ...],
) -> ExtendedStart:
    """:class:`ExtendedStart` for order ``alpha`` and the double weights ``w``, ``s`` (``>= m + 1``
    of them), in :data:`DIGITS`-digit arithmetic.

    The weights are the doubles the history uses, converted exactly, so the corrected rule is exact
    on every ``t^γ`` for the rule the run actually applies.  The residuals are those of
    :func:`frachybrid.timesim.weights.starting_weights`.
    """
    import mpmath

    ctx = mpmath.MPContext()
    ctx.dps = DIGITS
    allg = start_exponents(list(gammas), exact_exponents)
    m = len(allg)
    rows = [r for r, g in enumerate(allg) if g not in exact_exponents]
    V = ctx.matrix(m, m)
    for r, g in enumerate(allg):
        for j in range(1, m + 1):
            V[r, j - 1] = ctx.power(j, ctx.mpf(g))
    Vi = ctx.inverse(V)
    a = ctx.mpf(alpha)
    wm = [ctx.mpf(float(v)) for v in w[: m + 1]]
    R = []
    for r in rows:
        g = ctx.mpf(allg[r])
        ratio = ctx.gamma(g + 1) / ctx.gamma(g + a + 1)
        g0 = 1 if allg[r] == 0 else 0
        row = []
        for k in range(m + 1):
            quad = ctx.fsum(wm[k - j] * ctx.power(j, g) for j in range(1, k + 1)) + g0 * wm[k]
            exact = (ratio * ctx.power(k, g + a) if k else ctx.mpf(0)) - g0 * ctx.mpf(float(s[k]))
            row.append(exact - quad)
        R.append(row)
    W = [[ctx.mpf(0)] * m] + [
        [ctx.fsum(Vi[j, r] * R[q][k] for q, r in enumerate(rows)) for j in range(m)] for k in range(1, m + 1)
    ]
    flat = [v for row in W for v in row]
    W_hi, W_lo = _dd_of(flat)
    vflat = [Vi[j, r] for j in range(m) for r in rows]
    V_hi, V_lo = _dd_of(vflat)
    shape_v = (m, len(rows))
    return ExtendedStart(
        (W_hi.reshape(m + 1, m), W_lo.reshape(m + 1, m)),
        (V_hi.reshape(shape_v), V_lo.reshape(shape_v)),
    )


def amplification(W: F64) -> float:
    """The largest row sum ``Σ_j |W[n, j]|`` of a block's starting weights: how much they can
    amplify the rounding of ``f``."""
    return float(np.abs(W).sum(axis=1).max()) if W.size else 0.0


# --------------------------------------------------------------------------- the block's solves
def _block_terms(w: F64, m: int) -> F64:
    """``below[i, n-1, j-1] = w_{n-j}`` for ``j <= n`` (else 0), state ``i``."""
    steps = np.arange(1, m + 1)
    lag = steps[:, None] - steps[None, :]  # n - j
    return np.where(lag >= 0, w[:, np.maximum(lag, 0)], 0.0)


def startup_solve(A: F64, bu: F64, w: F64, s: F64, Wc: F64, ha: F64, T: F64, f0: F64, m: int) -> F64:
    """The start-up block in double precision; returns ``x_1..x_m`` (``(m, d)``).

    ``w``, ``s``: each state's weights and first-point corrections (``(d, >= m + 1)``); ``Wc``: its
    starting weights (``(d, m + 1, m)``); ``ha = h^α``; ``T``: the initial-value terms
    (``(m + 1, d)``); ``f0 = A x_0 + b_0``.  The terms of the right-hand side are added in the
    order of ``j``.
    """
    d = A.shape[0]
    c = (Wc[:, 1 : m + 1, :] + _block_terms(w, m)) * ha[:, None, None]  # c[i, n-1, j-1]
    M = np.eye(m * d) - np.einsum("inj,ik->nijk", c, A).reshape(m * d, m * d)
    rhs = T[1 : m + 1] + ha[None, :] * (w[:, 1 : m + 1] + s[:, 1 : m + 1]).T * f0[None, :]
    for j in range(m):
        rhs += c[:, :, j].T * bu[j + 1][None, :]
    rhs = rhs.reshape(m * d)
    return np.asarray(np.linalg.solve(M, rhs).reshape(m, d), dtype=np.float64)


@dataclass(frozen=True)
class RefinedStart:
    """The result of :func:`refined_solve` (all rounded to double once).

    Attributes
    ----------
    x : ndarray
        ``x_1..x_m`` (``(m, d)``).
    f : ndarray
        Their sources ``A x_n + b_n`` (``(m, d)``).
    coef : ndarray
        The coefficients ``c = V^{-1} f`` of each state's virtual starting source (``(d, q)``).
    sweeps : int
        Refinement sweeps done.
    """

    x: F64
    f: F64
    coef: F64
    sweeps: int


def refined_solve(
    A: F64,
    bu: F64,
    w: F64,
    s: F64,
    ext: list[ExtendedStart],
    ha: F64,
    T: F64,
    f0: F64,
    m: int,
) -> RefinedStart:
    """The start-up block of :func:`startup_solve`, solved to double-double accuracy.

    ``ext[i]`` holds state ``i``'s starting weights (:func:`extended_start`).  The block matrix and
    right-hand side are formed in double-double (the given doubles ``A``, ``b``, ``w``, ``s``,
    ``h^α``, ``T`` and ``f0`` are taken as exact), the block is solved in double, and the solution
    is refined with double-double residuals until a sweep changes it by less than a unit in the last
    place (at most :data:`MAX_SWEEPS`).
    """
    d = A.shape[0]
    nd = m * d
    W_hi = np.stack([e.W[0][1 : m + 1] for e in ext])  # (d, m, m): [i, n-1, j-1]
    W_lo = np.stack([e.W[1][1 : m + 1] for e in ext])
    below = _block_terms(w, m)
    c_hi, c_lo = two_sum(W_hi, below)
    c_lo = c_lo + W_lo
    c = dd_sum(dd_mul((c_hi, c_lo), ha[:, None, None]))  # c[i, n-1, j-1] = h^α (W + w)
    # M[n, i, j, k] = δ_nj δ_ik - c[i, n, j] A[i, k]
    cb = (c[0].transpose(1, 0, 2)[:, :, :, None], c[1].transpose(1, 0, 2)[:, :, :, None])
    eye = np.eye(nd).reshape(m, d, m, d)
    M = dd_sum([eye] + [-t for t in dd_mul(cb, A[None, :, None, :])])
    M_hi, M_lo = M[0].reshape(nd, nd), M[1].reshape(nd, nd)
    # right-hand side: T + h^α (w_n + s_n) f0 + Σ_j c[i, n, j] b_{j, i}
    ws = two_sum(w[:, 1 : m + 1], s[:, 1 : m + 1])  # (d, m)
    wsh = dd_sum(dd_mul(ws, ha[:, None]))
    terms = [T[1 : m + 1]] + [t.T for t in dd_mul(wsh, f0[:, None])]
    bt = bu[1 : m + 1].T  # (d, m): b_{j, i}
    for t in dd_mul(c, bt[:, None, :]):  # (d, m, m) terms of c[i, n, j] b_{j, i}
        terms.extend(t.transpose(1, 0, 2)[:, :, j] for j in range(m))
    rhs = dd_sum([np.broadcast_to(t, (m, d)) for t in terms])
    r_hi, r_lo = rhs[0].reshape(nd), rhs[1].reshape(nd)

    lu = _factor(M_hi)
    x = (_solve(lu, r_hi), np.zeros(nd))
    sweeps = 0
    for sweeps in range(1, MAX_SWEEPS + 1):  # noqa: B007 - the count is reported
        Mx = dd_mul((M_hi, M_lo), (x[0][None, :], x[1][None, :]))
        res = sum2(np.concatenate([r_hi[:, None], r_lo[:, None], *(-t for t in Mx)], axis=1))
        dx = _solve(lu, res[0] + res[1])
        hi, lo = two_sum(x[0], dx)
        x = two_sum(hi, lo + x[1])
        if not np.all(np.isfinite(x[0])) or np.max(np.abs(dx)) <= 2.0**-53 * np.max(np.abs(x[0])):
            break
    X = (x[0].reshape(m, d), x[1].reshape(m, d))
    # f_n = A x_n + b_n, n = 1..m, in double-double
    fterms = dd_mul((X[0][:, None, :], X[1][:, None, :]), A[None, :, :])  # (m, d, d): [n, i, k]
    f = sum2(np.concatenate([*fterms, bu[1 : m + 1][:, :, None]], axis=2))
    # c[i, q] = Σ_j Vinv[j, q] f[j, i]
    coef = np.empty((d, ext[0].Vinv[0].shape[1]))
    for i, e in enumerate(ext):
        ct = dd_mul((e.Vinv[0].T, e.Vinv[1].T), (f[0][None, :, i], f[1][None, :, i]))  # (q, m)
        hi, lo = sum2(np.concatenate(ct, axis=1))
        coef[i] = hi + lo
    return RefinedStart(X[0] + X[1], f[0] + f[1], coef, sweeps)


def _factor(M: F64) -> Any:
    from scipy.linalg import lu_factor

    return lu_factor(M)


def _solve(lu: Any, b: F64) -> F64:
    from scipy.linalg import lu_solve

    return np.asarray(lu_solve(lu, b), dtype=np.float64)
