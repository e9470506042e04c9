"""Compiled (numba) inner loops of the time-stepping schemes.

The kernels know nothing of models, methods or events: they receive arrays of weights and
coefficients, advance the state over a block of steps and, when given a linear indicator, stop at
the first step where it changes sign (the state machine of :func:`crossing`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from frachybrid.timesim.indicator import (  # noqa: F401 - re-exported layout
    IND_ACTIVE,
    IND_DIRECTION,
    IND_DWELL_UNTIL,
    IND_LAST_SIGN,
    IND_SIZE,
    IND_SUPPRESSED,
    ZERO_BAND,
)


@njit(cache=True)
def crossing(e: float, scale: float, t: float, state: NDArray[np.float64]) -> bool:  # pragma: no cover
    """One step of the zero-crossing state machine; True at a crossing that fires.

    ``state[IND_LAST_SIGN]`` is the sign of the last non-zero value (0: not yet known, as after a
    reset); a crossing needs a strict sign change between non-zero values, in the direction
    ``state[IND_DIRECTION]`` (0 either, +1 rising, -1 falling), at or after
    ``state[IND_DWELL_UNTIL]`` (earlier ones are counted in ``state[IND_SUPPRESSED]`` and consumed).
    A value within ``ZERO_BAND * scale`` of zero (``scale``: the magnitude of the terms it was
    computed from) is zero: round-off around an indicator held at zero never fires.
    The caller updates the state after an event fires.
    """
    if e > ZERO_BAND * scale:
        s = 1.0
    elif e < -ZERO_BAND * scale:
        s = -1.0
    else:
        return False
    last = state[IND_LAST_SIGN]
    if last == 0.0 or s == last:  # noqa: PLR1714 - compiled
        state[IND_LAST_SIGN] = s
        return False
    direction = state[IND_DIRECTION]
    if direction != 0.0 and s != direction:  # noqa: PLR1714 - compiled
        state[IND_LAST_SIGN] = s
        return False
    if t < state[IND_DWELL_UNTIL]:
        state[IND_SUPPRESSED] += 1.0
        state[IND_LAST_SIGN] = s
        return False
    return True


#: Reassociation lets the compiler vectorise the history sums (rounding-level changes only; no
#: assumptions about NaN or infinity, so divergence is still seen).
_SUMS = {"reassoc", "contract"}


#: Steps whose history sums :func:`cq_leaf` makes in one pass (unroll-and-jam: measured 1.5x on the
#: leaf sums at 256 steps per leaf with 4, and 4-11 % more with 8).  The reversed weight rows carry
#: ``_JAM - 1`` zero lags in front (``R > leaf + _JAM``).
_JAM = 8


@njit(cache=True, fastmath=_SUMS)
def _group_sums(
    wr: NDArray[np.float64], src: NDArray[np.float64], off: int, lo: int, hi: int, out: NDArray[np.float64]
) -> None:  # pragma: no cover - compiled
    """``out[q] = Σ_{lo <= j < hi} wr[off - q + j] src[j]`` for ``q < _JAM``: the history sums of the
    next ``_JAM`` steps in one pass over ``src`` (reversed weights, ``off = R - 1 - hi``)."""
    # slices indexed from 0: indices the compiler knows are not negative need no wrap-around
    # check, so the loop vectorises (measured 4x on the leaf sums against ``wr[off + j]``)
    s = src[lo:hi]
    w0 = wr[off + lo : off + hi]
    w1 = wr[off - 1 + lo : off - 1 + hi]
    w2 = wr[off - 2 + lo : off - 2 + hi]
    w3 = wr[off - 3 + lo : off - 3 + hi]
    w4 = wr[off - 4 + lo : off - 4 + hi]
    w5 = wr[off - 5 + lo : off - 5 + hi]
    w6 = wr[off - 6 + lo : off - 6 + hi]
    w7 = wr[off - 7 + lo : off - 7 + hi]
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    a3 = 0.0
    a4 = 0.0
    a5 = 0.0
    a6 = 0.0
    a7 = 0.0
    for k in range(hi - lo):
        sk = s[k]
        a0 += w0[k] * sk
        a1 += w1[k] * sk
        a2 += w2[k] * sk
        a3 += w3[k] * sk
        a4 += w4[k] * sk
        a5 += w5[k] * sk
        a6 += w6[k] * sk
        a7 += w7[k] * sk
    out[0] = a0
    out[1] = a1
    out[2] = a2
    out[3] = a3
    out[4] = a4
    out[5] = a5
    out[6] = a6
    out[7] = a7


@njit(cache=True, fastmath=_SUMS)
def cq_leaf(  # noqa: C901, PLR0912 (a numba kernel: one loop on purpose)
    n_from: int,
    n_to: int,
    n_local: int,
    w: NDArray[np.float64],
    wrow: NDArray[np.int64],
    hist: NDArray[np.float64],
    src: NDArray[np.float64],
    c0: NDArray[np.float64],
    c1: NDArray[np.float64],
    t0: float,
    h: float,
    bu: NDArray[np.float64],
    A: NDArray[np.float64],
    Minv: NDArray[np.float64],
    ha: NDArray[np.float64],
    x: NDArray[np.float64],
    near: NDArray[np.float64],
    vsrc: NDArray[np.float64],
    use_near: bool,
    ind_row: NDArray[np.float64],
    ind_off: NDArray[np.float64],
    ind_state: NDArray[np.float64],
    start_exp: NDArray[np.float64],
    start_pow: NDArray[np.float64],
    pow_from: int,
    start_coef: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """Advance ``x_n`` for ``n_from <= n < n_to`` of a convolution-quadrature scheme; return where it stopped.

    ``x_n = Minv (c0 + c1 t_n + h^α (H_n + w_0 (b_n + v_n)) + near_n)``, the history ``H_n`` being
    ``hist[:, n]`` (finished blocks and the start-up terms) plus the local sum
    ``Σ_{n_local <= j < n} w_{n-j} src[:, j]``; state ``i`` uses the reversed weight row
    ``wr[wrow[i]]`` (one row per distinct order, ``wr[o, R-1-k] = w_o[k]``, ``R > n_to - n_local + 3``);
    then ``src[:, n] = A x_n + b_n + v_n (+ vsrc_n)``.  ``v_n = start_coef · n^start_exp`` is the
    virtual source of the starting weights (``(d, q)`` coefficients, ``q`` exponents; ``q = 0``: none),
    its powers taken from ``start_pow[k, n - pow_from] = n^start_exp[k]`` where given (made by
    numpy's vectorised power, about 4x faster than a compiled scalar one) and computed here
    elsewhere.
    With an active indicator the kernel returns ``n`` at the first step whose value
    ``ind_row · x_n + ind_off[n]`` fires (see :func:`crossing`), else ``n_to``.
    """
    d = x.shape[1]
    R = w.shape[1]
    rhs = np.empty(d)
    part = np.empty((d, _JAM))
    nq = start_exp.shape[0]
    n_pow = start_pow.shape[1] if start_pow.shape[0] == nq else 0
    pw = np.empty(nq)
    v = np.zeros(d)
    active = ind_state[IND_ACTIVE] != 0.0
    n0 = n_from
    while n0 < n_to:
        # the sums over the steps already done, for the next _JAM steps in one pass over src; the
        # steps of the group itself are added one by one below
        off = R - 1 - n0
        for i in range(d):
            _group_sums(w[wrow[i]], src[i], off, n_local, n0, part[i])
        for q in range(min(_JAM, n_to - n0)):
            n = n0 + q
            tn = t0 + n * h
            if nq:
                j = n - pow_from
                if 0 <= j < n_pow:
                    for k in range(nq):
                        pw[k] = start_pow[k, j]
                else:
                    for k in range(nq):
                        pw[k] = float(n) ** start_exp[k]
                for i in range(d):
                    acc = 0.0
                    for k in range(nq):
                        acc += start_coef[i, k] * pw[k]
                    v[i] = acc
            for i in range(d):
                wi = w[wrow[i]]
                si = src[i]
                acc = part[i, q]
                for p in range(q):
                    acc += wi[R - 1 - (q - p)] * si[n0 + p]
                r = c0[i] + c1[i] * tn + ha[i] * (hist[i, n] + acc + wi[R - 1] * (bu[n, i] + v[i]))
                if use_near:
                    r += near[n, i]
                rhs[i] = r
            for i in range(d):
                acc = 0.0
                for k in range(d):
                    acc += Minv[i, k] * rhs[k]
                x[n, i] = acc
            for i in range(d):
                acc = bu[n, i] + v[i]
                if use_near:
                    acc += vsrc[n, i]
                for k in range(d):
                    acc += A[i, k] * x[n, k]
                src[i, n] = acc
            if active:
                e = ind_off[n]
                scale = abs(ind_off[n])
                for k in range(d):
                    e += ind_row[k] * x[n, k]
                    scale += abs(ind_row[k] * x[n, k])
                if crossing(e, scale, tn, ind_state):
                    return n
        n0 += _JAM
    return n_to


@njit(cache=True, fastmath=_SUMS)
def direct_block(
    a: int,
    b: int,
    lo: int,
    hi: int,
    wr: NDArray[np.float64],
    wrow: NDArray[np.int64],
    src: NDArray[np.float64],
    hist: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``hist[i, n] += Σ_{a <= j < b} w_{n-j} src[i, j]`` for ``lo <= n < hi`` (``lo >= b``), with the
    reversed weight rows ``wr[wrow[i]]`` (``wr[o, R-1-k] = w_o[k]``, ``R > hi - 1 - a``)."""
    d = src.shape[0]
    R = wr.shape[1]
    for i in range(d):
        wi = wr[wrow[i]]
        si = src[i]
        hi_row = hist[i]
        seg = si[a:b]
        for n in range(lo, hi):
            off = R - 1 - n
            wseg = wi[off + a : off + b]  # zero-based slices vectorise (see _group_sums)
            acc = 0.0
            for k in range(b - a):
                acc += wseg[k] * seg[k]
            hi_row[n] += acc


@njit(cache=True)
def add_start_terms(
    hist: NDArray[np.float64],
    lo: int,
    hi: int,
    rows: NDArray[np.int64],
    w: NDArray[np.float64],
    s: NDArray[np.float64],
    f0: NDArray[np.float64],
    expo: NDArray[np.float64],
    given: NDArray[np.float64],
    coef: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``hist[i, n] += (w[n] + s[n]) f0[i] + Σ_k coef[i, k] n^expo[k]`` for ``lo <= n < hi`` and the
    states ``i`` in ``rows`` (all of one order: weights ``w``, first-point corrections ``s``; one
    power per exponent per ``n``, shared by those states; ``0^e = 0``).  The powers are
    ``given[k, n - lo]`` when ``given`` has the rows' columns (numpy's vectorised power, for long
    ranges), else computed here."""
    nq = expo.shape[0]
    inline = given.shape[0] != nq or given.shape[1] < hi - lo
    pw = np.zeros(nq)
    for n in range(lo, hi):
        if inline:
            if n > 0:
                nf = float(n)
                for k in range(nq):
                    pw[k] = nf ** expo[k]
        else:
            for k in range(nq):
                pw[k] = given[k, n - lo]
        ws = w[n] + s[n]
        for r in range(rows.shape[0]):
            i = rows[r]
            acc = ws * f0[i]
            for k in range(nq):
                acc += coef[i, k] * pw[k]
            hist[i, n] += acc


@njit(cache=True)
def _two_sum(a: float, b: float) -> tuple[float, float]:  # pragma: no cover - compiled
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@njit(cache=True)
def _two_prod(a: float, b: float) -> tuple[float, float]:  # pragma: no cover - compiled
    p = a * b
    c = 134217729.0 * a
    ah = c - (c - a)
    c = 134217729.0 * b
    bh = c - (c - b)
    return p, ((ah * bh - p) + ah * (b - bh) + (a - ah) * bh) + (a - ah) * (b - bh)


@njit(cache=True)
def lu_factor(M: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64], bool]:
    # pragma: no cover - compiled
    """Gaussian elimination with partial pivoting: ``(LU, piv, ok)`` for :func:`lu_solve`
    (``ok`` False when ``M`` is singular).  Numba's LAPACK bindings would cost seconds of
    compilation in every kernel that solves a small system."""
    n = M.shape[0]
    LU = M.copy()
    piv = np.arange(n)
    for k in range(n):
        p = k
        big = abs(LU[k, k])
        for i in range(k + 1, n):
            if abs(LU[i, k]) > big:
                big = abs(LU[i, k])
                p = i
        if big == 0.0:
            return LU, piv, False
        if p != k:
            for j in range(n):
                LU[k, j], LU[p, j] = LU[p, j], LU[k, j]
            piv[k], piv[p] = piv[p], piv[k]
        for i in range(k + 1, n):
            f = LU[i, k] / LU[k, k]
            LU[i, k] = f
            for j in range(k + 1, n):
                LU[i, j] -= f * LU[k, j]
    return LU, piv, True


@njit(cache=True)
def lu_solve(
    LU: NDArray[np.float64], piv: NDArray[np.int64], b: NDArray[np.float64]
) -> NDArray[np.float64]:  # pragma: no cover
    n = b.shape[0]
    y = np.empty(n)
    for i in range(n):
        y[i] = b[piv[i]]
    for i in range(n):
        acc = y[i]
        for j in range(i):
            acc -= LU[i, j] * y[j]
        y[i] = acc
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * y[j]
        y[i] = acc / LU[i, i]
    return y


@njit(cache=True)
def refine_solve(
    M_hi: NDArray[np.float64],
    M_lo: NDArray[np.float64],
    r_hi: NDArray[np.float64],
    r_lo: NDArray[np.float64],
    max_sweeps: int,
    x_hi: NDArray[np.float64],
    x_lo: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """Solve ``M x = r`` (both double-double) to double-double accuracy into ``x_hi + x_lo``.

    Gaussian elimination with partial pivoting of ``M_hi`` in double, then mixed-precision
    iterative refinement: residuals ``r - M x`` accumulated in double-double (error-free products
    and sums), corrections from the double factors, until a correction is below half an ulp of the
    largest component.  Returns the sweeps done, ``-1`` for a singular ``M_hi``, ``-2`` when
    ``max_sweeps`` sweeps did not get there (``M`` too ill-conditioned for double precision
    factors: the refinement converges only while ``cond(M) · 2^-53 < 1``).
    """
    n = M_hi.shape[0]
    LU, piv, ok = lu_factor(M_hi)
    if not ok:
        return -1
    x0 = lu_solve(LU, piv, r_hi)
    for i in range(n):  # element loops: a slice assignment costs numba ~1.8 s more to compile
        x_hi[i] = x0[i]
        x_lo[i] = 0.0
    res = np.empty(n)
    for sweep in range(1, max_sweeps + 1):
        for i in range(n):
            sh = r_hi[i]
            sl = r_lo[i]
            for j in range(n):
                pr, e = _two_prod(M_hi[i, j], x_hi[j])
                e += M_hi[i, j] * x_lo[j] + M_lo[i, j] * x_hi[j]
                sh, t = _two_sum(sh, -pr)
                sl += t - e
            res[i] = sh + sl
        dx = lu_solve(LU, piv, res)
        step = 0.0
        size = 0.0
        for i in range(n):
            h, lo = _two_sum(x_hi[i], dx[i])
            x_hi[i], x_lo[i] = _two_sum(h, lo + x_lo[i])
            step = max(step, abs(dx[i]))
            size = max(size, abs(x_hi[i]))
        if step <= 2.0**-53 * size:
            return sweep
        if not math.isfinite(step):
            return -2
    return -2


@njit(cache=True)
def _dd_add(ah: float, al: float, bh: float, bl: float) -> tuple[float, float]:  # pragma: no cover
    s, e = _two_sum(ah, bh)
    return _two_sum(s, e + al + bl)


@njit(cache=True)
def _dd_mul(ah: float, al: float, b: float) -> tuple[float, float]:  # pragma: no cover - compiled
    p, e = _two_prod(ah, b)
    return _two_sum(p, e + al * b)


@njit(cache=True)
def refined_block(
    A: NDArray[np.float64],
    bu: NDArray[np.float64],
    w: NDArray[np.float64],
    s: NDArray[np.float64],
    W_hi: NDArray[np.float64],
    W_lo: NDArray[np.float64],
    ha: NDArray[np.float64],
    T: NDArray[np.float64],
    f0: NDArray[np.float64],
    V_hi: NDArray[np.float64],
    V_lo: NDArray[np.float64],
    max_sweeps: int,
    x: NDArray[np.float64],
    f: NDArray[np.float64],
    coef: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """The start-up block in double-double (see :mod:`frachybrid.timesim.startup`).

    Forms ``M = I - c ⊗ A`` and the right-hand side with ``c[i, n, j] = h^α_i (W[i, n, j] +
    w_{n-j})`` in double-double (``W_hi + W_lo``: rows ``n = 1..m``, columns ``j = 1..m``), solves
    with :func:`refine_solve`, and writes ``x_1..x_m`` and ``f_n = A x_n + b_n`` (``(m, d)``) and the
    virtual source coefficients ``coef[i, q] = Σ_j V[i, j, q] f[j, i]`` (``(d, q)``), each rounded
    once.  Returns the sweeps (``-1``: singular, ``-2``: not converged; see :func:`refine_solve`).
    """
    d = A.shape[0]
    m = W_hi.shape[1]
    nd = m * d
    c_hi = np.empty((d, m, m))
    c_lo = np.empty((d, m, m))
    for i in range(d):
        for n in range(m):
            for j in range(m):
                below = w[i, n - j] if j <= n else 0.0
                h, lo = _two_sum(W_hi[i, n, j], below)
                c_hi[i, n, j], c_lo[i, n, j] = _dd_mul(h, lo + W_lo[i, n, j], ha[i])
    M_hi = np.empty((nd, nd))
    M_lo = np.empty((nd, nd))
    r_hi = np.empty(nd)
    r_lo = np.empty(nd)
    for n in range(m):
        for i in range(d):
            row = n * d + i
            for j in range(m):
                for k in range(d):
                    p, e = _two_prod(c_hi[i, n, j], A[i, k])
                    e += c_lo[i, n, j] * A[i, k]
                    h, lo = _two_sum(1.0 if (j == n and k == i) else 0.0, -p)
                    M_hi[row, j * d + k] = h
                    M_lo[row, j * d + k] = lo - e
            # T + h^α (w_n + s_n) f0 + Σ_j c[i, n, j] b_{j, i}
            wh, wl = _two_sum(w[i, n + 1], s[i, n + 1])
            wh, wl = _dd_mul(wh, wl, ha[i])
            wh, wl = _dd_mul(wh, wl, f0[i])
            acc_h, acc_l = _two_sum(T[n + 1, i], wh)
            acc_l += wl
            for j in range(m):
                p, e = _dd_mul(c_hi[i, n, j], c_lo[i, n, j], bu[j + 1, i])
                acc_h, acc_l = _dd_add(acc_h, acc_l, p, e)
            r_hi[row], r_lo[row] = _two_sum(acc_h, acc_l)
    x_hi = np.empty(nd)
    x_lo = np.empty(nd)
    sweeps = refine_solve(M_hi, M_lo, r_hi, r_lo, max_sweeps, x_hi, x_lo)
    f_hi = np.empty((m, d))
    f_lo = np.empty((m, d))
    for n in range(m):
        for i in range(d):
            acc_h = bu[n + 1, i]
            acc_l = 0.0
            for k in range(d):
                p, e = _two_prod(A[i, k], x_hi[n * d + k])
                e += A[i, k] * x_lo[n * d + k]
                acc_h, acc_l = _dd_add(acc_h, acc_l, p, e)
            f_hi[n, i], f_lo[n, i] = _two_sum(acc_h, acc_l)
            x[n, i] = x_hi[n * d + i] + x_lo[n * d + i]
            f[n, i] = f_hi[n, i] + f_lo[n, i]
    for i in range(d):
        for q in range(coef.shape[1]):
            acc_h = 0.0
            acc_l = 0.0
            for j in range(m):
                p, e = _two_prod(V_hi[i, j, q], f_hi[j, i])
                e += V_hi[i, j, q] * f_lo[j, i] + V_lo[i, j, q] * f_hi[j, i]
                acc_h, acc_l = _dd_add(acc_h, acc_l, p, e)
            coef[i, q] = acc_h + acc_l
    return sweeps


@njit(cache=True)
def lti_scan(
    Ad: NDArray[np.float64],
    G0: NDArray[np.float64],
    G1: NDArray[np.float64],
    w: NDArray[np.float64],
    x: NDArray[np.float64],
    t0: float,
    h: float,
    ind_row: NDArray[np.float64],
    ind_off: NDArray[np.float64],
    ind_state: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """``x_{k+1} = Ad x_k + G0 w_k + G1 w_{k+1}`` from ``x[0]`` for ``k < len(w) - 1``; return the last index.

    Stops at the first index whose indicator ``ind_row · x_k + ind_off[k]`` fires (see :func:`crossing`).
    """
    n = w.shape[0]
    d = x.shape[1]
    active = ind_state[IND_ACTIVE] != 0.0
    for k in range(n - 1):
        for i in range(d):
            acc = 0.0
            for j in range(d):
                acc += Ad[i, j] * x[k, j]
            for j in range(w.shape[1]):
                acc += G0[i, j] * w[k, j] + G1[i, j] * w[k + 1, j]
            x[k + 1, i] = acc
        if active:
            e = ind_off[k + 1]
            scale = abs(ind_off[k + 1])
            for j in range(d):
                e += ind_row[j] * x[k + 1, j]
                scale += abs(ind_row[j] * x[k + 1, j])
            if crossing(e, scale, t0 + (k + 1) * h, ind_state):
                return k + 1
    return n - 1


@njit(cache=True)
def controller_sample(
    sections: NDArray[np.float64],
    taps_b: NDArray[np.float64],
    taps_a: NDArray[np.float64],
    cstate: NDArray[np.float64],
    x: float,
) -> float:  # pragma: no cover - compiled
    """One sample ``u`` of a linear discrete controller for the input ``x``; ``cstate`` advances.

    ``sections`` (rows ``b0, b1, b2, a1, a2``, transposed direct form II, two states each) or, with
    no sections, the taps ``taps_b``, ``taps_a`` (``cstate``: the past inputs, then the past
    outputs, most recent first): the arithmetic of :meth:`frachybrid.discrete.DiscreteController.step`.
    """
    n_sec = sections.shape[0]
    if n_sec:
        for s_ in range(n_sec):
            y = sections[s_, 0] * x + cstate[2 * s_]
            cstate[2 * s_] = sections[s_, 1] * x - sections[s_, 3] * y + cstate[2 * s_ + 1]
            cstate[2 * s_ + 1] = sections[s_, 2] * x - sections[s_, 4] * y
            x = y
        return x
    nb = taps_b.shape[0] - 1
    na = taps_a.shape[0] - 1
    u = taps_b[0] * x
    for m in range(nb):
        u += taps_b[m + 1] * cstate[m]
    for m in range(na):
        u -= taps_a[m + 1] * cstate[nb + m]
    for m in range(nb - 1, 0, -1):
        cstate[m] = cstate[m - 1]
    if nb:
        cstate[0] = x
    for m in range(na - 1, 0, -1):
        cstate[nb + m] = cstate[nb + m - 1]
    if na:
        cstate[nb] = u
    return u


@njit(cache=True)
def superposed_samples(
    base: NDArray[np.float64],
    g: NDArray[np.float64],
    past: NDArray[np.float64],
    lo: int,
    hi: int,
    du: NDArray[np.float64],
    u_prev: float,
    sections: NDArray[np.float64],
    taps_b: NDArray[np.float64],
    taps_a: NDArray[np.float64],
    cstate: NDArray[np.float64],
) -> float:  # pragma: no cover - compiled
    """Samples ``lo <= k < hi`` of a sampled loop by superposition: the controller reads
    ``x_k = base[k] + past[k] + Σ_{lo <= i < k} g[k - i] du[i]`` (``past``: what the samples before
    ``lo`` contribute), its output changes by ``du[k]``; returns the last output (``u_prev``: the
    one held before ``lo``)."""
    u = u_prev
    for k in range(lo, hi):
        x = base[k] + past[k]
        for i in range(lo, k):
            x += g[k - i] * du[i]
        v = controller_sample(sections, taps_b, taps_a, cstate, x)
        du[k] = v - u
        u = v
    return u


@njit(cache=True)
def sampled_grid(
    bounds: NDArray[np.float64], dt: float, chunk: int
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:  # pragma: no cover - compiled
    """The time grid of an exact LTI flow between consecutive ``bounds`` (``[0, τ_1, ..., t_final]``):
    steps of ``dt`` from each bound, in chunks of at most ``chunk`` steps that restart from their
    last time, the last step shortened to end on the next bound (the arithmetic of
    :meth:`frachybrid.hybrid.flows.LTIFlow.advance`).  Returns the times, segment after segment,
    each from its first bound to its last (both included), and the offsets of the segments."""
    n_seg = bounds.shape[0] - 1
    offsets = np.zeros(n_seg + 1, dtype=np.int64)
    for pass_ in range(2):
        times = np.empty(offsets[n_seg] if pass_ else 0)
        pos = 0
        for i in range(n_seg):
            t, t_stop = bounds[i], bounds[i + 1]
            if pass_:
                times[pos] = t
            pos += 1
            while True:
                n_need = max(1, math.ceil((t_stop - t) / dt - 1e-9))
                n = min(n_need, chunk)
                if pass_:
                    for j in range(1, n + 1):
                        times[pos + j - 1] = t + dt * j
                    if n == n_need:
                        times[pos + n - 1] = t_stop
                pos += n
                if n == n_need:
                    break
                t = t + dt * n
            if not pass_:
                offsets[i + 1] = pos
    return times, offsets


@njit(cache=True)
def lti_segment(
    i: int,
    offsets: NDArray[np.int64],
    times: NDArray[np.float64],
    W: NDArray[np.float64],
    W_left: NDArray[np.float64],
    short: NDArray[np.int64],
    Ad: NDArray[np.float64],
    G0: NDArray[np.float64],
    G1: NDArray[np.float64],
    As: NDArray[np.float64],
    G0s: NDArray[np.float64],
    G1s: NDArray[np.float64],
    z: NDArray[np.float64],
    zn: NDArray[np.float64],
    bound: float,
    out_t: NDArray[np.float64],
    out_Z: NDArray[np.float64],
    out_W: NDArray[np.float64],
    pos: int,
) -> tuple[int, float, int]:  # pragma: no cover - compiled
    """Segment ``i`` of :func:`sampled_lti`'s grid: ``z`` (in place; ``zn`` scratch of its size) from
    its first point to its last; writes its inner points, then its last (the left point of the
    instant that ends it; for the last segment, ``t_final``).  Returns the next write position, the
    time of the first state not finite or beyond ``bound`` (NaN: none; nothing is written from
    there) and the steps taken."""
    d = z.shape[0]
    nw = W.shape[1]
    lo, hi = offsets[i], offsets[i + 1]
    steps = 0
    for k in range(lo, hi - 1):
        j = k + 1
        q = short[i] if j == hi - 1 else -1  # the segment's shortened last step, if any
        M, P0, P1 = (As[q], G0s[q], G1s[q]) if q >= 0 else (Ad, G0, G1)
        wj = W_left[i] if j == hi - 1 else W[j]
        wk = W[k]
        top = 0.0
        for r in range(d):
            acc = 0.0
            for c in range(d):
                acc += M[r, c] * z[c]
            for c in range(nw):
                acc += P0[r, c] * wk[c] + P1[r, c] * wj[c]
            zn[r] = acc
            a = abs(acc)
            if not a <= top:  # NaN stays
                top = a
        steps += 1
        if not top <= bound:
            return pos, times[j], steps
        for r in range(d):
            z[r] = zn[r]
        out_t[pos] = times[j]
        for r in range(d):
            out_Z[pos, r] = z[r]
        for c in range(nw):
            out_W[pos, c] = wj[c]
        pos += 1
    return pos, math.nan, steps


@njit(cache=True)
def sampled_lti(
    offsets: NDArray[np.int64],
    times: NDArray[np.float64],
    W: NDArray[np.float64],
    W_left: NDArray[np.float64],
    samples: NDArray[np.bool_],
    short: NDArray[np.int64],
    Ad: NDArray[np.float64],
    G0: NDArray[np.float64],
    G1: NDArray[np.float64],
    As: NDArray[np.float64],
    G0s: NDArray[np.float64],
    G1s: NDArray[np.float64],
    z0: NDArray[np.float64],
    e_row: NDArray[np.float64],
    e_w: NDArray[np.float64],
    u_col: int,
    sections: NDArray[np.float64],
    taps_b: NDArray[np.float64],
    taps_a: NDArray[np.float64],
    cstate: NDArray[np.float64],
    bound: float,
    out_t: NDArray[np.float64],
    out_Z: NDArray[np.float64],
    out_W: NDArray[np.float64],
) -> tuple[int, float, int]:  # pragma: no cover - compiled
    """A sampled-data loop of an exact integer-order flow and a linear discrete controller.

    On the grid of :func:`sampled_grid` (segment ``i``: points ``offsets[i]..offsets[i+1]-1``,
    exogenous ``W`` there, the last row of a segment its left limit ``W_left``), ``Z`` steps by
    ``Ad, G0, G1`` (``x_{k+1} = Ad x_k + G0 w_k + G1 w_{k+1}``); a segment's last step by the
    shortened step ``short[i]`` of ``As, G0s, G1s`` when ``short[i] >= 0``.  At the end of a
    segment that is a sample, the controller reads ``e = e_row · Z + e_w · w`` (the right limit
    ``w``) and its output becomes ``Z[u_col]`` (held until the next sample).  The controller is
    ``sections`` (rows ``b0, b1, b2, a1, a2``, transposed direct form II, two states each in
    ``cstate``) or, with no sections, the taps ``taps_b``, ``taps_a`` (``cstate``: the past errors,
    then the past outputs, most recent first).

    Writes what :func:`frachybrid.simulate` records after its first point: each segment's inner
    points, then at its end the left and the right point (the last segment: all its points).
    Returns the points written, the time of the first state that is not finite or beyond
    ``bound`` in magnitude (NaN: none; the run stops there) and the steps taken.
    """
    n_seg = offsets.shape[0] - 1
    d = z0.shape[0]
    nw = W.shape[1]
    z = z0.copy()
    zn = np.empty(d)
    pos = 0
    steps = 0
    for i in range(n_seg):
        last_seg = i == n_seg - 1
        pos, t_bad, taken = lti_segment(
            i,
            offsets,
            times,
            W,
            W_left,
            short,
            Ad,
            G0,
            G1,
            As,
            G0s,
            G1s,
            z,
            zn,
            bound,
            out_t,
            out_Z,
            out_W,
            pos,
        )
        steps += taken
        if not math.isnan(t_bad):
            return pos, t_bad, steps
        if last_seg:
            break
        hi = offsets[i + 1]
        tau = times[hi - 1]
        w_plus = W[hi]  # the next segment's first point: the right limit
        if samples[i]:
            x = 0.0
            for r in range(d):
                x += e_row[r] * z[r]
            for c in range(nw):
                x += e_w[c] * w_plus[c]
            z[u_col] = controller_sample(sections, taps_b, taps_a, cstate, x)
        out_t[pos] = tau
        for r in range(d):
            out_Z[pos, r] = z[r]
        for c in range(nw):
            out_W[pos, c] = w_plus[c]
        pos += 1
        top = 0.0
        for r in range(d):
            a = abs(z[r])
            if not a <= top:
                top = a
        if not top <= bound:
            return pos, tau, steps
    return pos, math.nan, steps


@njit(cache=True)
def crossing_scan(
    values: NDArray[np.float64],
    scales: NDArray[np.float64],
    t: NDArray[np.float64],
    first: int,
    last: int,
    state: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """First index in ``[first, last)`` where :func:`crossing` fires (state advanced up to it), else -1."""
    for k in range(first, last):
        if crossing(values[k], scales[k], t[k], state):
            return k
    return -1


@njit(cache=True)
def trapezoid_weights(
    p: float,
    g: float,
    binom: NDArray[np.float64],
    series_from: int,
    w: NDArray[np.float64],
    s: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Product-trapezoid weights ``w_k`` and first-point corrections ``s_k``.

    ``p = α + 1`` and ``g = Γ(α + 2)``.

    ``a_k = (k+1)^p - 2k^p + (k-1)^p`` and ``c_k = (k-1)^p - k^{p-1}(k - p)``; from ``series_from`` on
    both come from the series in ``u = 1/k`` (``binom[i] = C(p, 2 + i)``):
    ``a_k = 2 k^{p-2} E(u²)`` and ``c_k = k^{p-2} (E(u²) - u O(u²))`` with the even and odd parts
    ``E = Σ_i C(p, 2+2i) u^{2i}``, ``O = Σ_i C(p, 3+2i) u^{2i}``, summed by Horner's rule to the
    ``D`` terms with ``k^{-D} < 1e-18`` (``D`` fixed over each range of ``k``; 12 at ``k = 40``, 3 from
    ``k = 10^6``).  On entry ``w[k] = k^{p-2}`` for ``k >= series_from`` (numpy's vectorised power,
    :func:`frachybrid.timesim.weights._powers`); each is replaced by the weight.
    """
    n = w.shape[0] - 1
    w[0] = 1.0 / g
    s[0] = 0.0
    for k in range(1, min(n, series_from - 1) + 1):
        kf = float(k)
        a = (kf + 1.0) ** p - 2.0 * kf**p + (kf - 1.0) ** p
        c = (kf - 1.0) ** p - kf ** (p - 1.0) * (kf - p)
        w[k] = a / g
        s[k] = (c - a) / g
    k = series_from
    while k <= n:
        terms = min(binom.shape[0], math.ceil(18.0 / math.log10(float(k))))
        # the first k where one term fewer suffices (k^{-(terms-1)} < 1e-18)
        nxt = n + 1 if terms <= 2 else math.ceil(10.0 ** (18.0 / (terms - 1)))
        stop = min(n + 1, max(nxt, k + 1))
        ne = (terms + 1) // 2
        no = terms // 2
        for kk in range(k, stop):
            kf = float(kk)
            u = 1.0 / kf
            u2 = u * u
            e = binom[2 * (ne - 1)]
            for i in range(ne - 2, -1, -1):
                e = e * u2 + binom[2 * i]
            o = 0.0
            if no:
                o = binom[2 * no - 1]
                for i in range(no - 2, -1, -1):
                    o = o * u2 + binom[2 * i + 1]
            term = w[kk]  # k^{p-2}, made by the caller
            a = 2.0 * term * e
            c = term * (e - u * o)
            w[kk] = a / g
            s[kk] = (c - a) / g
        k = stop


@njit(fastmath=_SUMS)
def pece_leaf(
    f: Any,
    n1: int,
    n2: int,
    t: NDArray[np.float64],
    x0: NDArray[np.float64],
    c1: NDArray[np.float64],
    ha: NDArray[np.float64],
    wcr: NDArray[np.float64],
    wpr: NDArray[np.float64],
    wrow: NDArray[np.int64],
    hc: NDArray[np.float64],
    hp: NDArray[np.float64],
    F: NDArray[np.float64],
    x: NDArray[np.float64],
    iterations: int,
) -> int:  # pragma: no cover - compiled
    """Steps ``n1 <= n < n2`` of the PECE scheme with a compiled ``f(t, x)``; ``-1``, or the first
    step where ``f`` returned a non-finite value.

    Predictor ``x_n^P = x0 + c1 t_n + h^α (hp[:, n] + Σ_{n1 <= j < n} wp_{n-j} F[:, j])``, corrector
    ``x_n = x0 + c1 t_n + h^α (hc[:, n] + Σ_j wc_{n-j} F[:, j] + wc_0 f(t_n, x_n))`` iterated; the
    weight rows are reversed (``wcr[o, R-1-k] = wc_o[k]``, ``R > n2 - n1 + 3``) so the sums run
    forward; the sums of :data:`_JAM` steps share one pass, as in :func:`cq_leaf`.  Not cached on
    disk: it is compiled for each ``f``.
    """
    d = x0.shape[0]
    R = wcr.shape[1]
    xp = np.empty(d)
    xc = np.empty(d)
    base = np.empty(d)
    part = np.empty((d, 2 * _JAM))  # corrector then predictor sums for the next _JAM steps
    n0 = n1
    while n0 < n2:
        off = R - 1 - n0
        for i in range(d):
            _group_sums(wcr[wrow[i]], F[i], off, n1, n0, part[i, :_JAM])
            _group_sums(wpr[wrow[i]], F[i], off, n1, n0, part[i, _JAM:])
        for q in range(min(_JAM, n2 - n0)):
            n = n0 + q
            tn = t[n]
            for i in range(d):
                wc_i = wcr[wrow[i]]
                wp_i = wpr[wrow[i]]
                sc = part[i, q]
                sp = part[i, _JAM + q]
                for p in range(q):
                    fj = F[i, n0 + p]
                    sc += wc_i[R - 1 - (q - p)] * fj
                    sp += wp_i[R - 1 - (q - p)] * fj
                taylor = x0[i] + c1[i] * tn
                xp[i] = taylor + ha[i] * (hp[i, n] + sp)
                base[i] = taylor + ha[i] * (hc[i, n] + sc)
            fn = f(tn, xp)
            for i in range(d):
                if not math.isfinite(fn[i]):
                    return n
            xn = xp
            for _ in range(iterations):
                for i in range(d):
                    xc[i] = base[i] + ha[i] * wcr[wrow[i], R - 1] * fn[i]
                xn = xc
                fn = f(tn, xn)
                for i in range(d):
                    if not math.isfinite(fn[i]):
                        return n
            for i in range(d):
                x[n, i] = xn[i]
                F[i, n] = fn[i]
        n0 += _JAM
    return -1
