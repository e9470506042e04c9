"""The start-up block of a stepper: the first ``m`` steps, coupled by Lubich's starting weights.

Row ``(n, i)`` (step ``n = 1..m``, state ``i``) of the block reads

    x_{n,i} - Σ_j c[i, n, j] (A x_j)_i = T[n, i] + h^α_i (w_n + s_n) f0_i + Σ_j c[i, n, j] b_{j,i},

with ``c = h^α (W[n, j] + w_{n-j})`` (the latter for ``j <= n``).  When the exponents of the
starting weights lie close together (small orders, or several orders whose sums cluster, such as
``0.1, 0.2, …, 0.6``) the weights ``W`` are huge with alternating signs: their row sums
``Σ_j |W[n, j]|`` reach 10⁹, while the combinations ``Σ_j W[n, j] f_j`` of a smooth ``f`` stay of
order one.  Solved in double precision such a block loses up to nine digits: its rounding, not
the discretisation, then sets the error of the whole run (a plateau near 10⁻⁶).

A block whose starting weights amplify rounding by more than :data:`AMPLIFICATION_LIMIT` is
solved by :func:`refined_solve`, which removes that loss: its weights are computed once per order
in 40-digit arithmetic (mpmath, :func:`extended_start`) and kept as double-double pairs; the block
is solved in double and refined (mixed-precision iterative refinement) with residuals summed in
double-double, until the correction is below a unit in the last place; the solution, its sources
``f`` and the coefficients ``c = V^{-1} f`` of the virtual starting source are returned rounded to
double: the exact-arithmetic solution of the block rounded once.  A block beyond double-double
(the refinement converges only while the block's condition number times 2^-53 is below 1: nine
exponents 0.1..0.9, weights up to 9e12) raises a :class:`~frachybrid.errors.SolverError` naming
the method's ``max_terms``; the default six exponents converge down to α = 0.01 (15 sweeps).
Any other block (the common
case: a single order of 0.4 or more) loses less than three digits in float64 and is solved by
numpy (:func:`float64_solve`), so the refined kernel is compiled only where it is needed (about
2 s, once per installation with numba's cache).

A refined block is formed and refined by one compiled kernel
(:func:`frachybrid.timesim.kernels.refined_block`) with the error-free transformations of Knuth
(``two_sum``) and Dekker (``two_prod``); its sums are accumulated in double-double, as accurate as
if computed in twice the working precision, then rounded (Ogita, Rump and Oishi 2005).

Stiff starts.  The starting weights assume the solution's expansion in powers ``t^γ`` over the
first steps.  On a grid coarse against the fastest state (``h^α |λ| >> 1``) it fails: the
corrected first steps are off by O(1), and where ``h^α λ μ = -1`` for an eigenvalue ``μ`` of the
block's ``W + w`` the block is singular.  When a system's orders are all below 1 and its
:func:`step_stiffness` reaches :data:`CHECK_FROM`, the corrected steps are compared with the plain
rule's; a :func:`departure` above :data:`STIFF_DEPARTURE` drops the starting weights for the
segment (``CQStepper.stiff_start``; the method's ``stiff_check=False`` keeps them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import SolverError
from frachybrid.timesim.weights import StartingData, start_exponents

kernels = lazy_module("frachybrid.timesim.kernels")

__all__ = [
    "AMPLIFICATION_LIMIT",
    "CHECK_FROM",
    "STIFF_DEPARTURE",
    "Block",
    "BlockSolution",
    "ExtendedStart",
    "amplification",
    "block",
    "departure",
    "extended_start",
    "float64_solve",
    "refined_solve",
    "step_stiffness",
]

#: Start-up blocks whose starting weights amplify rounding more than this (the largest row sum
#: ``Σ_j |W[n, j]|``) are solved by :func:`refined_solve` with weights in 40 digits
#: (:func:`extended_start`); below it a float64 solve loses less than three digits
#: (:func:`float64_solve`).
AMPLIFICATION_LIMIT = 1e3
#: Starting weights that change the start-up block's steps by more than this fraction of their size
#: (:func:`departure`) are dropped for the segment, which then takes the plain rule: the expansion in
#: powers ``t^γ`` they assume does not hold on a grid that coarse against the fastest state.  Only
#: for systems whose orders are all below 1 (where it was measured: ``benchmarks/stiff_start.py``);
#: with an integer-order state the plain trapezoid's start rings at ``h |λ| >> 1`` (it is not
#: L-stable), and the corrected start was measured to ring less.
STIFF_DEPARTURE = 0.5
#: :func:`departure` is checked only when :func:`step_stiffness` reaches this (below it the starting
#: weights are a small correction: measured departures below 0.01).
CHECK_FROM = 0.1
#: Decimal digits of the arithmetic that computes the starting weights of a refined block.
DIGITS = 40
#: Most refinement sweeps (each gains about ``16 - log10(condition)`` digits; the default exponents
#: need 3-6 down to α = 0.02, and 8 at α = 0.01).
MAX_SWEEPS = 30

F64 = NDArray[np.float64]
DD = tuple[F64, F64]  # a double-double array: value = hi + lo, |lo| <= ulp(hi)/2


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
@dataclass(frozen=True)
class BlockSolution:
    """The solved start-up block (:func:`float64_solve`, :func:`refined_solve`).

    Attributes
    ----------
    x : ndarray
        ``x_1..x_m`` (``(m, d)``).
    f : ndarray
        Their sources ``A x_n + b_n`` (``(m, d)``).
    coef : ndarray
        The coefficients ``c = V^{-1} f`` of each state's virtual starting source (``(d, q)``).
    sweeps : int
        Refinement sweeps done (0: solved in float64).
    """

    x: F64
    f: F64
    coef: F64
    sweeps: int


@dataclass(frozen=True)
class Block:
    """The float64 data of a start-up block of one order (made once per bank, see
    :meth:`frachybrid.timesim.history.WeightBank.block`).

    Attributes
    ----------
    C : ndarray
        ``W[n, j] + w_{n-j}`` (the latter for ``j <= n``), rows ``n = 1..m``, columns ``j = 1..m``.
    L : ndarray
        ``w_{n-j}`` alone (the plain rule's block, lower triangular).
    V : ndarray
        The columns of ``V^{-1}`` for the corrected exponents (``(m, q)``).
    ws : ndarray
        ``w_n + s_n``, ``n = 1..m``.
    amplification : float
        :func:`amplification` of the block's starting weights.
    """

    C: F64
    L: F64
    V: F64
    ws: F64
    amplification: float


def block(data: StartingData, w: F64, s: F64, m: int) -> Block:
    """:class:`Block` of the starting weights ``data`` and the weights ``w``, ``s`` (``>= m + 1``)."""
    W = data.weights(m + 1)
    steps = np.arange(1, m + 1)
    lag = steps[:, None] - steps[None, :]  # n - j
    below = np.where(lag >= 0, w[np.maximum(lag, 0)], 0.0)
    V = np.ascontiguousarray(data.Vinv[:, list(data.rows)])
    return Block(W[1 : m + 1] + below, below, V, w[1 : m + 1] + s[1 : m + 1], amplification(W))


def float64_solve(
    A: F64, bu: F64, blocks: list[Block], ha: F64, T: F64, f0: F64, m: int, *, plain: bool = False
) -> BlockSolution:
    """A well-conditioned start-up block, in float64 (numpy).

    ``blocks[i]``: state ``i``'s :class:`Block`; ``ha = h^α``; ``T``: the initial-value terms
    (``(m + 1, d)``); ``f0 = A x_0 + b_0``.  The terms of the right-hand side are added in the
    order of ``j``.  ``plain``: the same steps by the plain rule, without starting weights (for
    :func:`departure`; no coefficients).
    """
    d = A.shape[0]
    c = np.stack([b.L if plain else b.C for b in blocks]) * ha[:, None, None]  # c[i, n-1, j-1]
    M = np.eye(m * d) - np.einsum("inj,ik->nijk", c, A).reshape(m * d, m * d)
    rhs = T[1 : m + 1] + ha[None, :] * np.stack([b.ws for b in blocks], axis=1) * f0[None, :]
    for j in range(m):
        rhs += c[:, :, j].T * bu[j + 1][None, :]
    x = np.asarray(np.linalg.solve(M, rhs.reshape(m * d)).reshape(m, d), dtype=np.float64)
    f = x @ A.T + bu[1 : m + 1]
    if plain:
        return BlockSolution(x, f, np.zeros((d, 0)), 0)
    coef = np.array([b.V.T @ f[:, i] for i, b in enumerate(blocks)])
    return BlockSolution(x, f, coef.reshape(d, -1), 0)


def step_stiffness(A: F64, ha: F64) -> float:
    """``max_i h^{α_i} Σ_k |A_ik|``: how far one step of the fastest state reaches (an upper bound of
    the spectral radius of ``diag(h^α) A``); the start-up is checked by :func:`departure` from
    :data:`CHECK_FROM` on."""
    return float(np.max(ha * np.sum(np.abs(A), axis=1))) if A.size else 0.0


def departure(x: F64, x_plain: F64, x0: F64) -> float:
    """How much the starting weights change the block's steps: ``max |x - x_plain|`` over the
    scale ``max(|x_plain|, |x_0|)`` (0 when both are zero)."""
    num = float(np.max(np.abs(x - x_plain))) if x.size else 0.0
    scale = max(float(np.max(np.abs(x_plain))) if x_plain.size else 0.0, float(np.max(np.abs(x0))))
    if scale == 0.0:
        return 0.0 if num == 0.0 else math.inf
    return num / scale


def refined_arrays(ext: list[ExtendedStart], m: int) -> tuple[F64, F64, F64, F64]:
    """Each state's :class:`ExtendedStart` stacked as :func:`frachybrid.timesim.kernels.refined_block`
    takes them: ``W_hi, W_lo`` (``(d, m, m)``: ``[i, n-1, j-1]``, rows ``n = 1..m``) and ``V_hi,
    V_lo`` (``(d, m, q)``)."""
    W_hi = np.ascontiguousarray(np.stack([e.W[0][1 : m + 1] for e in ext]))
    W_lo = np.ascontiguousarray(np.stack([e.W[1][1 : m + 1] for e in ext]))
    V_hi = np.ascontiguousarray(np.stack([e.Vinv[0] for e in ext]))
    V_lo = np.ascontiguousarray(np.stack([e.Vinv[1] for e in ext]))
    return W_hi, W_lo, V_hi, V_lo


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
) -> BlockSolution:
    """The start-up block (module docstring), solved to double-double accuracy.

    ``w``, ``s``: each state's weights and first-point corrections (``(d, >= m + 1)``); ``ext[i]``:
    state ``i``'s starting weights (:func:`extended_start`); ``ha = h^α``;
    ``T``: the initial-value terms (``(m + 1, d)``); ``f0 = A x_0 + b_0``.  The block matrix and
    right-hand side are formed in double-double (the given doubles ``A``, ``b``, ``w``, ``s``,
    ``h^α``, ``T`` and ``f0`` are taken as exact), the block is solved in double, and the solution
    is refined with double-double residuals until a sweep changes it by less than a unit in the last
    place (at most :data:`MAX_SWEEPS`).
    """
    d = A.shape[0]
    W_hi, W_lo, V_hi, V_lo = refined_arrays(ext, m)
    x, f, coef = np.empty((m, d)), np.empty((m, d)), np.empty((d, V_hi.shape[2]))
    sweeps = kernels.refined_block(
        np.ascontiguousarray(A, dtype=float),
        np.ascontiguousarray(bu[: m + 1], dtype=float),
        np.ascontiguousarray(w, dtype=float),
        np.ascontiguousarray(s, dtype=float),
        W_hi,
        W_lo,
        np.asarray(ha, dtype=float),
        np.ascontiguousarray(T, dtype=float),
        np.asarray(f0, dtype=float),
        V_hi,
        V_lo,
        MAX_SWEEPS,
        x,
        f,
        coef,
    )
    if sweeps == -1:
        raise SolverError(
            "the start-up block is singular (I - h^alpha (W + w) A has no inverse at this dt); try another dt"
        )
    if sweeps < 0:
        amp = max(amplification(e.W[0]) for e in ext)
        raise SolverError(
            f"the start-up block of {m} starting points is too ill-conditioned to solve in "
            f"double-double (starting weights up to {amp:.1e}); use fewer correction exponents "
            "(the method's max_terms) or starting_weights=False"
        )
    return BlockSolution(x, f, coef, sweeps)
