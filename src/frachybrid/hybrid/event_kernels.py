"""Compiled event path of a restarted fractional loop: many events in one call (numba).

:func:`restart_events` runs the segments of a :class:`~frachybrid.hybrid.flows.CQRestartFlow`
one after another, each a fresh convolution-quadrature solve from its event, with the same
arithmetic as the Python path (:class:`~frachybrid.timesim.history.CQStepper` and the driver of
:mod:`frachybrid.hybrid.run`): the start-up block of Lubich's starting weights solved in float64
(with the stiff-start check), the steps by :func:`frachybrid.timesim.kernels.cq_leaf`, the zero
crossings detected by :func:`frachybrid.timesim.kernels.crossing` with the driver's round-off
scale, located by the quadratic through the last three samples, and the standard reset maps.

It commits whole segments only.  A segment that needs what the kernel does not do (a crossing
inside the start-up block, an event that does not come within ``nseg`` steps (two leaves, the
second one's history by an FFT convolution in the kernel, :func:`_push_blocks`), a divergence, a
crossing inside a dwell, the event budget) ends the call with the state of its start, and the
Python path takes that segment from there: the result is the same either way.

The kernels know nothing of Python objects; :mod:`frachybrid.hybrid.compiled_events` prepares
their arrays and turns their output into the run's record.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from frachybrid.timesim.indicator import IND_DWELL_UNTIL, IND_LAST_SIGN
from frachybrid.timesim.kernels import add_start_terms, cq_leaf, crossing, lu_factor, lu_solve, refined_block

__all__ = [
    "BAIL_BUDGET",
    "BAIL_DONE",
    "BAIL_OTHER",
    "BAIL_ROWS",
    "BAIL_SEGMENT",
    "restart_events",
]

#: Why :func:`restart_events` returned: the run reached ``t_final``; the event budget or the output
#: arrays are used up; a segment outgrew the kernel's ``nseg`` steps; a segment needs the Python path.
BAIL_DONE, BAIL_BUDGET, BAIL_ROWS, BAIL_SEGMENT, BAIL_OTHER = 0, 1, 2, 3, 4

#: Steps :func:`restart_events` advances per call of the leaf kernel (a multiple of its groups of 8,
#: so the summation order is that of one call; the start-up terms of rows are added this far ahead).
PIECE = 64


@njit(cache=True)
def _copy(dst: NDArray[np.float64], src: NDArray[np.float64]) -> None:  # pragma: no cover - compiled
    """``dst[:] = src`` by elements (a slice assignment costs numba seconds more to compile)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(cache=True)
def _solve(M: NDArray[np.float64], b: NDArray[np.float64], out: NDArray[np.float64]) -> bool:
    # pragma: no cover - compiled
    """``M out = b`` (:func:`frachybrid.timesim.kernels.lu_factor`); False when ``M`` is singular
    or the solution is not finite."""
    LU, piv, ok = lu_factor(M)
    if not ok:
        return False
    x = lu_solve(LU, piv, b)
    for i in range(b.shape[0]):
        if not math.isfinite(x[i]):
            return False
        out[i] = x[i]
    return True


@njit(cache=True)
def _inverse(M: NDArray[np.float64], out: NDArray[np.float64]) -> bool:  # pragma: no cover - compiled
    """``out = M^-1``, one factorisation and a solve per column; False when ``M`` is singular."""
    n = M.shape[0]
    LU, piv, ok = lu_factor(M)
    if not ok:
        return False
    e = np.zeros(n)
    for c in range(n):
        e[c] = 1.0
        col = lu_solve(LU, piv, e)
        e[c] = 0.0
        for i in range(n):
            if not math.isfinite(col[i]):
                return False
            out[i, c] = col[i]
    return True


@njit(cache=True)
def _signal_value(
    x: NDArray[np.float64], w: NDArray[np.float64], row: NDArray[np.float64], roww: NDArray[np.float64]
) -> float:  # pragma: no cover - compiled
    acc = 0.0
    for k in range(x.shape[0]):
        acc += x[k] * row[k]
    for k in range(3):
        acc += w[k] * roww[k]
    return acc


@njit(cache=True)
def _exogenous(
    t: float,
    left: bool,
    kind: NDArray[np.int64],
    tt: NDArray[np.float64],
    vv: NDArray[np.float64],
    cnt: NDArray[np.int64],
    par: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``w = [r, d, n]`` at ``t``, or its left limit, as :mod:`frachybrid.hybrid.signals` gives it:
    ``kind`` 0 piecewise constant (``vv[k, i]`` on ``[tt[k, i], tt[k, i + 1])``, right-continuous;
    the left limit by ``searchsorted`` left), 1 a sine (``par[k] = amplitude, omega, phase,
    offset``), 2 samples linearly interpolated (``numpy.interp``)."""
    for k in range(3):
        c = cnt[k]
        if kind[k] == 1:
            out[k] = par[k, 3] + par[k, 0] * math.sin(par[k, 1] * t + par[k, 2])
            continue
        if kind[k] == 2:
            out[k] = _interp(t, tt[k, :c], vv[k, :c])
            continue
        if c == 1:
            out[k] = vv[k, 0]
            continue
        lo, hi = 0, c
        while lo < hi:  # the insertion point of t: side "right" (value) or "left" (left limit)
            mid = (lo + hi) // 2
            if tt[k, mid] < t or (not left and tt[k, mid] == t):
                lo = mid + 1
            else:
                hi = mid
        out[k] = vv[k, max(lo - 1, 0)]


@njit(cache=True)
def _interp(x: float, xp: NDArray[np.float64], fp: NDArray[np.float64]) -> float:  # pragma: no cover
    """``numpy.interp(x, xp, fp)`` at one point (its cases and arithmetic)."""
    n = xp.shape[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    if x < xp[0]:
        return fp[0]
    if x == xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1  # xp[lo] <= x < xp[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    j = lo
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    res = slope * (x - xp[j]) + fp[j]
    if math.isnan(res):
        res = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(res) and fp[j] == fp[j + 1]:
            res = fp[j]
    return res


@njit(cache=True)
def _block_solve(
    A: NDArray[np.float64],
    bu: NDArray[np.float64],
    Cb: NDArray[np.float64],
    wsb: NDArray[np.float64],
    ha: NDArray[np.float64],
    c0: NDArray[np.float64],
    f0: NDArray[np.float64],
    m: int,
    xb: NDArray[np.float64],
) -> bool:  # pragma: no cover - compiled
    """The start-up block in float64 (:func:`frachybrid.timesim.startup.float64_solve`): ``x_1..x_m``
    into ``xb``; False when the block is singular."""
    d = A.shape[0]
    size = m * d
    M = np.zeros((size, size))
    for q in range(size):
        M[q, q] = 1.0
    for i in range(d):
        for n in range(m):
            for j in range(m):
                cij = Cb[i, n, j] * ha[i]
                for k in range(d):
                    M[n * d + i, j * d + k] -= cij * A[i, k]
    rhs = np.empty(size)
    for n in range(m):
        for i in range(d):
            rhs[n * d + i] = c0[i] + ha[i] * wsb[i, n] * f0[i]
    for j in range(m):
        for n in range(m):
            for i in range(d):
                rhs[n * d + i] += Cb[i, n, j] * ha[i] * bu[j + 1, i]
    sol = np.empty(size)
    if not _solve(M, rhs, sol):  # singular: the caller hands the segment to the Python path
        return False
    for n in range(m):
        for i in range(d):
            xb[n, i] = sol[n * d + i]
    return True


@njit(cache=True)
def _departure(xb: NDArray[np.float64], xp: NDArray[np.float64], x0: NDArray[np.float64]) -> float:
    # pragma: no cover - compiled
    num = 0.0
    scale = 0.0
    for n in range(xb.shape[0]):
        for i in range(xb.shape[1]):
            num = max(num, abs(xb[n, i] - xp[n, i]))
            scale = max(scale, abs(xp[n, i]))
    for i in range(x0.shape[0]):
        scale = max(scale, abs(x0[i]))
    if scale == 0.0:
        return 0.0 if num == 0.0 else math.inf
    return num / scale


@njit(cache=True)
def _crossing_time(  # noqa: PLR0912 (a numba kernel: the Python path's cases in one function)
    t: NDArray[np.float64], v: NDArray[np.float64], Z: NDArray[np.float64], out: NDArray[np.float64]
) -> float:  # pragma: no cover - compiled
    """:func:`frachybrid.hybrid.flows._interpolate_crossing`: the root in ``(t[-2], t[-1]]`` of the
    polynomial through the 2 or 3 samples, and the state there (into ``out``)."""
    p = t.shape[0]
    lo, hi = t[p - 2], t[p - 1]
    h = hi - lo
    if p >= 3 and h > 0:
        x0, x1, x2 = (t[0] - lo) / h, (t[1] - lo) / h, (t[2] - lo) / h
        scale = max(abs(v[0]), abs(v[1]), abs(v[2]))
        if scale == 0.0:
            scale = 1.0
        y0, y1, y2 = v[0] / scale, v[1] / scale, v[2] / scale
        d01 = (y1 - y0) / (x1 - x0)
        d12 = (y2 - y1) / (x2 - x1)
        a = (d12 - d01) / (x2 - x0)
        b = d01 - a * (x0 + x1)
        c = y0 - d01 * x0 + a * x0 * x1
        best = math.inf
        found = False
        if abs(a) > 1e-14 * (abs(b) + abs(c)):
            disc = b * b - 4.0 * a * c
            if disc >= 0.0:
                sq = math.sqrt(disc)
                q = -0.5 * (b + math.copysign(sq, b))
                r1 = q / a
                r2 = c / q if q != 0.0 else r1
                for r in (r1, r2):
                    if -1e-12 <= r <= 1 + 1e-12 and r < best:
                        best, found = r, True
            else:  # complex pair: accepted when nearly real (np.roots' imaginary part below 1e-9)
                r = -b / (2.0 * a)
                if math.sqrt(-disc) / (2.0 * abs(a)) <= 1e-9 and -1e-12 <= r <= 1 + 1e-12:
                    best, found = r, True
        elif b != 0.0:
            r = -c / b
            if -1e-12 <= r <= 1 + 1e-12:
                best, found = r, True
        frac = min(max(best, 0.0), 1.0) if found else v[p - 2] / (v[p - 2] - v[p - 1])
        tau = lo + h * frac
    else:
        tau = lo + h * v[p - 2] / (v[p - 2] - v[p - 1]) if v[p - 2] != v[p - 1] else hi
    tau = min(max(tau, lo), hi)
    d = Z.shape[1]
    for i in range(d):
        out[i] = 0.0
    for j in range(p):
        wj = 1.0
        for q in range(p):
            if q != j:
                wj *= (tau - t[q]) / (t[j] - t[q])
        for i in range(d):
            out[i] += wj * Z[j, i]
    return tau


@njit(cache=True)
def _reset_map(
    Zm: NDArray[np.float64],
    w: NDArray[np.float64],
    n_p: int,
    AR: NDArray[np.float64],
    BR: NDArray[np.float64],
    map_kind: int,
    mpar: NDArray[np.float64],
    Emap: NDArray[np.float64],
    E: NDArray[np.float64],
    Ew: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``x_r⁺ = A_R x_r + B_R v`` of the standard maps (0 :class:`ToZero`, 1 :class:`ToValue`,
    2 :class:`VariableValue`, 3 :class:`StateFeedbackValue`; ``mpar = (K, n_R, c_r, D_r, G)``)."""
    r = w[0]
    if map_kind == 0:
        v = 0.0
    elif map_kind == 1:
        v = mpar[0] * r / (mpar[1] * mpar[2])
    elif map_kind == 2:
        e = _signal_value(Zm, w, E, Ew)
        v = (mpar[0] * r - mpar[3] * e) / (mpar[1] * mpar[2])
    else:
        acc = 0.0
        for k in range(n_p):
            acc += Emap[k] * Zm[k]
        v = acc + mpar[4] * r
    nr = AR.shape[0]
    for i in range(Zm.shape[0]):
        out[i] = Zm[i]
    for i in range(nr):
        acc = 0.0
        for k in range(nr):
            acc += AR[i, k] * Zm[n_p + k]
        out[n_p + i] = acc + BR[i] * v


@njit(cache=True)
def _fill(
    lo: int,
    hi: int,
    n_max: int,
    t0: float,
    h: float,
    B: NDArray[np.float64],
    roww: NDArray[np.float64],
    level: float,
    ekind: NDArray[np.int64],
    tt: NDArray[np.float64],
    vv: NDArray[np.float64],
    cnt: NDArray[np.int64],
    par: NDArray[np.float64],
    W: NDArray[np.float64],
    bu: NDArray[np.float64],
    ind_off: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """The exogenous rows ``lo <= j < hi`` of a segment (the last one, ``n_max``, as a left limit),
    their forcing ``B w`` and the indicator's offsets (``CQRestartFlow._fill``)."""
    d = B.shape[0]
    for j in range(lo, hi):
        _exogenous(t0 + j * h, j == n_max, ekind, tt, vv, cnt, par, W[j])
        for i in range(d):
            bu[j, i] = W[j, 0] * B[i, 0] + W[j, 1] * B[i, 1] + W[j, 2] * B[i, 2]
        ind_off[j] = W[j, 0] * roww[0] + W[j, 1] * roww[1] + W[j, 2] * roww[2] - level


@njit(cache=True)
def _start_terms(
    hist: NDArray[np.float64],
    lo: int,
    hi: int,
    order_rows: NDArray[np.int64],
    order_cnt: NDArray[np.int64],
    wts: NDArray[np.float64],
    fpc: NDArray[np.float64],
    f0s: NDArray[np.float64],
    e_exp: NDArray[np.float64],
    e_coef: NDArray[np.float64],
    no_pow: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    for o in range(order_cnt.shape[0]):
        add_start_terms(
            hist, lo, hi, order_rows[o, : order_cnt[o]], wts[o], fpc[o], f0s, e_exp[o], no_pow, e_coef
        )


@njit(cache=True)
def _fft(a: NDArray[np.complex128], tw: NDArray[np.complex128], inverse: bool) -> None:
    # pragma: no cover - compiled
    """In-place radix-2 FFT of ``a`` (length a power of two dividing ``2 len(tw)``), with the
    twiddles ``tw[k] = exp(-2πik/N_max)`` made once (accurate to an ulp each, no recurrence)."""
    n = a.shape[0]
    j = 0
    for i in range(1, n):  # bit reversal
        bit = n >> 1
        while j & bit:
            j ^= bit
            bit >>= 1
        j ^= bit
        if i < j:
            a[i], a[j] = a[j], a[i]
    n_max = 2 * tw.shape[0]
    length = 2
    while length <= n:
        half = length // 2
        stride = n_max // length
        for start in range(0, n, length):
            for k in range(half):
                w = tw[k * stride]
                if inverse:
                    w = w.conjugate()
                u = a[start + k]
                v = a[start + k + half] * w
                a[start + k] = u + v
                a[start + k + half] = u - v
        length *= 2
    if inverse:
        for i in range(n):
            a[i] /= n


@njit(cache=True)
def _push_blocks(
    c: int,
    L: int,
    rows_end: int,
    src: NDArray[np.float64],
    hist: NDArray[np.float64],
    wrow: NDArray[np.int64],
    spec: NDArray[np.complex128],
    spec_off: NDArray[np.int64],
    tw: NDArray[np.complex128],
    buf: NDArray[np.complex128],
) -> None:  # pragma: no cover - compiled
    """The blocks completed by the ``c``-th leaf, added to the history sums of the rows they owe
    (``CQStepper._push``): block ``b`` of ``B = L 2^l`` sources from ``a = 1 + b B`` adds
    ``Σ_j w_{r-j} src_j`` to rows ``a + B <= r < min(a + 2B, rows_end)``, by one FFT convolution of
    ``2B`` points with the weights' spectrum ``spec[o, spec_off[l]:]``."""
    d = src.shape[0]
    level = 0
    while c % (1 << level) == 0:
        b = (c >> level) - 1
        if b % 2 == 0:
            B = L << level
            a = 1 + b * B
            hi = min(a + 2 * B, rows_end)
            if a + B < hi:
                n = 2 * B
                off = spec_off[level]
                for i in range(d):
                    for q in range(n):
                        buf[q] = src[i, a + q] if q < B else 0.0
                    _fft(buf[:n], tw, False)
                    o = wrow[i]
                    for q in range(n):
                        buf[q] *= spec[o, off + q]
                    _fft(buf[:n], tw, True)
                    for r in range(a + B, hi):
                        hist[i, r] += buf[r - a].real
        level += 1


@njit(cache=True)
def _start_segment(  # noqa: C901, PLR0912 (a numba kernel: CQStepper._startup in one function)
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    alpha: NDArray[np.float64],
    w0: NDArray[np.float64],
    sig_roww: NDArray[np.float64],
    level: float,
    m_all: int,
    Cb: NDArray[np.float64],
    Lb: NDArray[np.float64],
    Vb: NDArray[np.float64],
    wsb: NDArray[np.float64],
    exact: NDArray[np.float64],
    stiff_check: bool,
    check_from: float,
    stiff_departure: float,
    refined: bool,
    w_small: NDArray[np.float64],
    s_small: NDArray[np.float64],
    W_hi: NDArray[np.float64],
    W_lo: NDArray[np.float64],
    V_hi: NDArray[np.float64],
    V_lo: NDArray[np.float64],
    max_sweeps: int,
    t0: float,
    h: float,
    n_max: int,
    Z0: NDArray[np.float64],
    ekind: NDArray[np.int64],
    tt: NDArray[np.float64],
    vv: NDArray[np.float64],
    cnt: NDArray[np.int64],
    par: NDArray[np.float64],
    x: NDArray[np.float64],
    src: NDArray[np.float64],
    hist: NDArray[np.float64],
    bu: NDArray[np.float64],
    W: NDArray[np.float64],
    ind_off: NDArray[np.float64],
    ha: NDArray[np.float64],
    Minv: NDArray[np.float64],
    xb: NDArray[np.float64],
    xpl: NDArray[np.float64],
    fb: NDArray[np.float64],
    Tm: NDArray[np.float64],
    coef: NDArray[np.float64],
    s_coef: NDArray[np.float64],
    e_coef: NDArray[np.float64],
    f0: NDArray[np.float64],
    zero_to: int,
) -> int:  # pragma: no cover - compiled
    """A new segment's step data and start-up block (``CQStepper.set_dynamics`` and ``_startup``):
    ``h^α``, the implicit step's inverse, rows ``0..m`` of the forcing, ``x_1..x_m`` and their
    sources, the virtual source's coefficients.  Returns ``m`` (0: the plain rule), -1 when the
    segment needs the Python path (a singular step or block)."""
    d = A.shape[0]
    for i in range(d):
        ha[i] = h ** alpha[i]
    Mst = np.empty((d, d))
    for i in range(d):
        for k in range(d):
            Mst[i, k] = (1.0 if i == k else 0.0) - ha[i] * w0[i] * A[i, k]
    if d == 1 and Mst[0, 0] != 0.0:
        Minv[0, 0] = 1.0 / Mst[0, 0]
    elif not _inverse(Mst, Minv):  # the implicit step is singular: the Python path says so
        return -1
    m = m_all if m_all <= n_max else 0
    for i in range(d):
        for j in range(zero_to):
            hist[i, j] = 0.0
            src[i, j] = 0.0
    _copy(x[0], Z0)
    zero = n_max - n_max  # not a literal: a literal argument compiles its own specialisation
    _fill(zero, m + 1, n_max, t0, h, B, sig_roww, level, ekind, tt, vv, cnt, par, W, bu, ind_off)
    for i in range(d):
        acc = 0.0
        for k in range(d):
            acc += A[i, k] * Z0[k]
        f0[i] = acc + bu[0, i]
    if not m:
        return 0
    q = coef.shape[1]
    if refined:  # weights beyond float64: double-double (startup.refined_solve)
        for j in range(m + 1):
            _copy(Tm[j], Z0)
        sweeps = refined_block(
            A,
            bu[: m + 1],
            w_small,
            s_small,
            W_hi,
            W_lo,
            ha,
            Tm,
            f0,
            V_hi,
            V_lo,
            max_sweeps,
            xb[:m],
            fb[:m],
            coef,
        )
        if sweeps < 0:
            return -1  # singular or not converged: the Python path says which
    elif not _block_solve(A, bu, Cb, wsb, ha, Z0, f0, m, xb):
        return -1
    stiffness = 0.0
    for i in range(d):
        sa = 0.0
        for k in range(d):
            sa += abs(A[i, k])
        stiffness = max(stiffness, ha[i] * sa)
    if stiff_check and stiffness >= check_from:
        if not _block_solve(A, bu, Lb, wsb, ha, Z0, f0, m, xpl):
            return -1
        if _departure(xb[:m], xpl[:m], Z0) > stiff_departure:
            return 0  # a stiff start: the plain rule (startup.STIFF_DEPARTURE)
    if not refined:
        for n in range(m):
            for i in range(d):
                acc = 0.0
                for k in range(d):
                    acc += A[i, k] * xb[n, k]
                fb[n, i] = acc + bu[n + 1, i]
        for i in range(d):
            for r in range(q):
                acc = 0.0
                for n in range(m):
                    acc += Vb[i, n, r] * fb[n, i]
                coef[i, r] = acc
    for i in range(d):
        for r in range(q):
            s_coef[i, r] = -coef[i, r]
            e_coef[i, r] = coef[i, r] * exact[i, r]
    return m


@njit(cache=True)
def _virtual_sources(
    m: int,
    x: NDArray[np.float64],
    src: NDArray[np.float64],
    xb: NDArray[np.float64],
    fb: NDArray[np.float64],
    start_exp: NDArray[np.float64],
    start_coef: NDArray[np.float64],
    f0: NDArray[np.float64],
    f0s: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """The start-up block's steps and sources with the virtual starting source, and ``f_0``'s
    (``CQStepper._virtual_start``)."""
    d = x.shape[1]
    nq = start_exp.shape[0]
    for n in range(m):
        for i in range(d):
            x[n + 1, i] = xb[n, i]
            vs = 0.0
            for r in range(nq):
                vs += start_coef[i, r] * float(n + 1) ** start_exp[r]
            src[i, n + 1] = fb[n, i] + vs
    for i in range(d):
        vs = 0.0
        for r in range(nq):
            vs += start_coef[i, r] * (0.0 ** start_exp[r])
        f0s[i] = f0[i] + vs


@njit(cache=True)
def _scan(
    x: NDArray[np.float64],
    W: NDArray[np.float64],
    a: int,
    last: int,
    n_max: int,
    t0: float,
    h: float,
    t_stop: float,
    row: NDArray[np.float64],
    roww: NDArray[np.float64],
    level: float,
    auth: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """The driver's detection (``Watch.scan`` with its round-off scales) on samples ``a+1..last``:
    the first that fires, else -1."""
    d = x.shape[1]
    for j in range(a + 1, last + 1):
        tj = t_stop if j == n_max else t0 + j * h
        val = _signal_value(x[j], W[j], row, roww) - level
        sc = 0.0
        for i in range(d):
            sc += abs(x[j, i]) * abs(row[i])
        for i in range(3):
            sc += abs(W[j, i]) * abs(roww[i])
        sc += abs(level)
        if crossing(val, sc, tj, auth):
            return j
    return -1


@njit(cache=True)
def _bounded(x: NDArray[np.float64], a: int, last: int, bound: float) -> bool:  # pragma: no cover
    for j in range(a, last + 1):
        for i in range(x.shape[1]):
            if not abs(x[j, i]) <= bound:
                return False
    return True


@njit(cache=True)
def _record(
    out_t: NDArray[np.float64],
    out_Z: NDArray[np.float64],
    out_W: NDArray[np.float64],
    rows: int,
    x: NDArray[np.float64],
    W: NDArray[np.float64],
    lo: int,
    hi: int,
    t0: float,
    h: float,
    n_max: int,
    t_stop: float,
) -> int:  # pragma: no cover - compiled
    """Samples ``lo <= j < hi`` of the segment into the output; returns the rows written."""
    for j in range(lo, hi):
        out_t[rows] = t_stop if j == n_max else t0 + j * h
        _copy(out_Z[rows], x[j])
        _copy(out_W[rows], W[j])
        rows += 1
    return rows


@njit(cache=True)
def _locate(
    x: NDArray[np.float64],
    W: NDArray[np.float64],
    a: int,
    k: int,
    n_max: int,
    t0: float,
    h: float,
    t_stop: float,
    row: NDArray[np.float64],
    roww: NDArray[np.float64],
    level: float,
    Zm: NDArray[np.float64],
) -> float:  # pragma: no cover - compiled
    """``CQRestartFlow.locate`` after the start-up block: the crossing through samples
    ``max(a, k-2)..k`` of the chunk that starts at ``a``, and the state there (into ``Zm``)."""
    lo = max(a, k - 2)
    p = k + 1 - lo
    tpts = np.empty(p)
    vals = np.empty(p)
    zpts = np.empty((p, x.shape[1]))
    for j in range(p):
        jj = lo + j
        tpts[j] = t_stop if jj == n_max else t0 + jj * h
        vals[j] = _signal_value(x[jj], W[jj], row, roww) - level
        _copy(zpts[j], x[jj])
    return _crossing_time(tpts, vals, zpts, Zm)


@njit(cache=True)
def restart_events(  # noqa: C901, PLR0912, PLR0915 (the driver loop, as the Python one)
    # the loop (one mode) and its watched signal
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    alpha: NDArray[np.float64],
    sig_row: NDArray[np.float64],
    sig_roww: NDArray[np.float64],
    level: float,
    watching: bool,
    # the method: weights per distinct order, reversed lead rows, starting data per state
    w0: NDArray[np.float64],
    wr: NDArray[np.float64],
    wrow: NDArray[np.int64],
    wts: NDArray[np.float64],
    fpc: NDArray[np.float64],
    order_rows: NDArray[np.int64],
    order_cnt: NDArray[np.int64],
    m_start: int,
    Cb: NDArray[np.float64],
    Lb: NDArray[np.float64],
    Vb: NDArray[np.float64],
    wsb: NDArray[np.float64],
    exps: NDArray[np.float64],
    e_base: NDArray[np.float64],
    exact: NDArray[np.float64],
    stiff_check: bool,
    check_from: float,
    stiff_departure: float,
    leaf: int,
    nseg: int,
    spec: NDArray[np.complex128],
    spec_off: NDArray[np.int64],
    tw: NDArray[np.complex128],
    refined: bool,
    w_small: NDArray[np.float64],
    s_small: NDArray[np.float64],
    W_hi: NDArray[np.float64],
    W_lo: NDArray[np.float64],
    V_hi: NDArray[np.float64],
    V_lo: NDArray[np.float64],
    max_sweeps: int,
    # the reset map
    n_p: int,
    AR: NDArray[np.float64],
    BR: NDArray[np.float64],
    map_kind: int,
    mpar: NDArray[np.float64],
    Emap: NDArray[np.float64],
    E: NDArray[np.float64],
    Ew: NDArray[np.float64],
    # the schedule: times and kinds (0 a jump of the exogenous signals, 1 a reset), the exogenous tables
    sched_t: NDArray[np.float64],
    sched_kind: NDArray[np.int64],
    si0: int,
    has_breaks: bool,
    ekind: NDArray[np.int64],
    tt: NDArray[np.float64],
    vv: NDArray[np.float64],
    cnt: NDArray[np.int64],
    par: NDArray[np.float64],
    # where the run is
    t_start: float,
    Z_start: NDArray[np.float64],
    state: NDArray[np.float64],
    t_final: float,
    dt: float,
    eps_t: float,
    max_state: float,
    budget: int,
    # outputs: samples, then one row per instant
    out_t: NDArray[np.float64],
    out_Z: NDArray[np.float64],
    out_W: NDArray[np.float64],
    ins_tau: NDArray[np.float64],
    ins_Zm: NDArray[np.float64],
    ins_Zp: NDArray[np.float64],
    ins_applied: NDArray[np.bool_],
    ins_rows: NDArray[np.int64],
    ins_si: NDArray[np.int64],
    ins_solved: NDArray[np.int64],
    ins_state: NDArray[np.float64],
    counts: NDArray[np.int64],
) -> int:  # pragma: no cover - compiled
    """Segments from ``(t_start, Z_start)`` until the run ends or one needs the Python path.

    Returns why it stopped (``BAIL_*``); ``counts = [instants, rows, solved steps]`` committed
    (``ins_rows``, ``ins_solved``: the rows and solved steps up to each instant).
    ``state`` is the watch's detection state (:mod:`frachybrid.timesim.indicator`), advanced
    through the committed segments (``ins_state[j]``: after instant ``j``).  Both are written at
    each commit only, so a return (or an exception) anywhere leaves them at the last commit.
    """
    counts[0], counts[1], counts[2] = 0, 0, 0
    d = A.shape[0]
    L = leaf
    # constants as variables: a literal argument makes numba compile the callee once more
    zero = L - L
    one = zero + 1
    no = L < 0
    N = nseg + L + 2 + PIECE
    buf = np.empty(2 * tw.shape[0], dtype=np.complex128)
    x, src, hist = np.zeros((N, d)), np.zeros((d, N)), np.zeros((d, N))
    bu, W, ind_off = np.zeros((N, d)), np.zeros((N, 3)), np.zeros(N)
    near, inactive, c1 = np.zeros((1, d)), np.zeros(state.shape[0]), np.zeros(d)
    no_pow = np.zeros((0, 1))
    ha, Minv = np.empty(d), np.empty((d, d))
    mb = max(m_start, 1)
    xb, xpl, fb, Tm = np.empty((mb, d)), np.empty((mb, d)), np.empty((mb, d)), np.empty((m_start + 1, d))
    q = exps.shape[0]
    coef, s_coef, e_coef = np.zeros((d, q)), np.zeros((d, q)), np.zeros((d, q))
    none_coef, none_exp, none_eexp = np.zeros((d, 0)), np.zeros(0), np.zeros((e_base.shape[0], 0))
    f0, f0s = np.empty(d), np.empty(d)
    auth, hint = state.copy(), state.copy()
    Zm, Zp, wp, wm = np.empty(d), np.empty(d), np.empty(3), np.empty(3)
    t0 = t_start
    Z0 = Z_start.copy()
    si, ns = si0, sched_t.shape[0]
    n_ins, rows, solved_all, n_events = 0, 0, 0, 0
    while True:
        # ---------------------------------------------------------------- a new segment
        if n_ins >= ins_tau.shape[0] or rows + nseg + L + 4 > out_t.shape[0]:
            return BAIL_ROWS
        while si < ns and sched_t[si] <= t0 + eps_t:
            si += 1
        t_stop = sched_t[si] if si < ns else t_final
        n_max = max(1, math.ceil((t_stop - t0) / dt - 1e-9))
        h = (t_stop - t0) / n_max
        if not h > 0:
            return BAIL_OTHER
        end = min(1 + L, n_max + 1)
        m = _start_segment(
            A,
            B,
            alpha,
            w0,
            sig_roww,
            level,
            m_start,
            Cb,
            Lb,
            Vb,
            wsb,
            exact,
            stiff_check,
            check_from,
            stiff_departure,
            refined,
            w_small,
            s_small,
            W_hi,
            W_lo,
            V_hi,
            V_lo,
            max_sweeps,
            t0,
            h,
            n_max,
            Z0,
            ekind,
            tt,
            vv,
            cnt,
            par,
            x,
            src,
            hist,
            bu,
            W,
            ind_off,
            ha,
            Minv,
            xb,
            xpl,
            fb,
            Tm,
            coef,
            s_coef,
            e_coef,
            f0,
            end + PIECE,
        )
        if m < 0:
            return BAIL_OTHER
        start_exp, start_coef, ee, ec = none_exp, none_coef, none_eexp, none_coef
        if m:
            start_exp, start_coef, ee, ec = exps, s_coef, e_base, e_coef
        _virtual_sources(m, x, src, xb, fb, start_exp, start_coef, f0, f0s)
        _start_terms(hist, zero, m + 1, order_rows, order_cnt, wts, fpc, f0s, ee, ec, no_pow)
        filled = started = m + 1
        n = solved = m
        n_local = one  # the current leaf's first step
        zeroed = end + PIECE  # hist rows below are cleared for this segment
        a = 0  # the first sample of the current chunk (as the Python driver cuts them)
        _copy(hint, auth)
        k_fire = -1
        while True:
            # ------------------------------------------------------------ one advance of the flow
            if n < n_max:
                n_from, k = n + 1, end
                while n_from < end:  # pieces of whole groups: the summation order of one call
                    piece_end = min(n_from + PIECE, end)
                    if piece_end > filled:
                        _fill(
                            filled,
                            piece_end,
                            n_max,
                            t0,
                            h,
                            B,
                            sig_roww,
                            level,
                            ekind,
                            tt,
                            vv,
                            cnt,
                            par,
                            W,
                            bu,
                            ind_off,
                        )
                        filled = piece_end
                    if piece_end > started:
                        _start_terms(
                            hist, started, piece_end, order_rows, order_cnt, wts, fpc, f0s, ee, ec, no_pow
                        )
                        started = piece_end
                    k = cq_leaf(
                        n_from,
                        piece_end,
                        n_local,
                        wr,
                        wrow,
                        hist,
                        src,
                        Z0,
                        c1,
                        t0,
                        h,
                        bu,
                        A,
                        Minv,
                        ha,
                        x,
                        near,
                        near,
                        no,
                        sig_row,
                        ind_off,
                        hint if watching else inactive,
                        start_exp,
                        no_pow,
                        zero,
                        start_coef,
                    )
                    if k < piece_end:
                        break
                    n_from, k = piece_end, end
                last = k if k < end else end - 1
                solved += last - n
                n = last
            if not _bounded(x, a, n, max_state):  # divergence: the Python path stops the run there
                return BAIL_OTHER
            if watching:
                k_fire = _scan(x, W, a, n, n_max, t0, h, t_stop, sig_row, sig_roww, level, auth)
            if k_fire >= 0 or n == n_max:
                break
            if n >= end - 1:  # a leaf done without an event: push its blocks, then the next leaf
                if n >= nseg:  # longer than the kernel's arrays: the Python path goes on
                    return BAIL_SEGMENT
                c = (n - 1) // L + 1
                rows_end = min(n_max + 1, nseg + 1)
                reach = min(rows_end, n + 1 + (c & -c) * L)  # the rows the completed blocks owe
                for i in range(d):
                    for j in range(zeroed, max(reach, n + 1 + L + PIECE)):
                        hist[i, j] = 0.0
                zeroed = max(zeroed, reach, n + 1 + L + PIECE)
                _push_blocks(c, L, rows_end, src, hist, wrow, spec, spec_off, tw, buf)
                n_local = n + 1
                end = min(n_local + L, n_max + 1)
            # a hint of the leaf kernel that the driver's scan does not confirm: the chunk is kept
            a = n
            _copy(hint, auth)
        # ---------------------------------------------------------------- the segment's instant
        if k_fire >= 0:
            if m and k_fire <= m:  # inside the start-up block: the Python path solves it again
                return BAIL_OTHER
            tau = _locate(x, W, a, k_fire, n_max, t0, h, t_stop, sig_row, sig_roww, level, Zm)
            if tau < auth[IND_DWELL_UNTIL]:  # suppressed by a dwell: the Python path counts it
                return BAIL_OTHER
            keep_to, todo_reset = k_fire, True
        elif t_stop >= t_final - eps_t:  # the run's last segment
            rows = _record(out_t, out_Z, out_W, rows, x, W, one, n_max + 1, t0, h, n_max, t_stop)
            counts[0], counts[1], counts[2] = n_ins, rows, solved_all + solved
            _copy(state, auth)
            return BAIL_DONE
        else:  # the scheduled instant it ends on
            tau, keep_to, todo_reset = t_stop, n_max, False
            _copy(Zm, x[n_max])
            while si < ns and abs(sched_t[si] - tau) <= eps_t:
                todo_reset = todo_reset or sched_kind[si] == 1
                si += 1
            if todo_reset and tau < auth[IND_DWELL_UNTIL]:
                return BAIL_OTHER
        if todo_reset and n_events >= budget:
            return BAIL_BUDGET
        # ---------------------------------------------------------------- commit the segment
        rows = _record(out_t, out_Z, out_W, rows, x, W, one, keep_to, t0, h, n_max, t_stop)
        _exogenous(tau, no, ekind, tt, vv, cnt, par, wp)
        _exogenous(tau, has_breaks, ekind, tt, vv, cnt, par, wm)
        if todo_reset:
            _reset_map(Zm, wp, n_p, AR, BR, map_kind, mpar, Emap, E, Ew, Zp)
            auth[IND_LAST_SIGN] = 0.0
            auth[IND_DWELL_UNTIL] = tau
            n_events += 1
        else:
            _copy(Zp, Zm)
        for z, w in ((Zm, wm), (Zp, wp)):
            out_t[rows] = tau
            _copy(out_Z[rows], z)
            _copy(out_W[rows], w)
            rows += 1
        ins_tau[n_ins], ins_applied[n_ins], ins_rows[n_ins], ins_si[n_ins] = tau, todo_reset, rows, si
        _copy(ins_Zm[n_ins], Zm)
        _copy(ins_Zp[n_ins], Zp)
        _copy(ins_state[n_ins], auth)
        n_ins += 1
        solved_all += solved
        ins_solved[n_ins - 1] = solved_all
        counts[0], counts[1], counts[2] = n_ins, rows, solved_all
        _copy(state, auth)
        t0 = tau
        _copy(Z0, Zp)
