"""Compiled (numba) inner loops of the time-stepping schemes.

The kernels know nothing of models, methods or events: they receive arrays of weights and
coefficients, advance the state over a block of steps and, when given a linear indicator, stop at
the first step where it changes sign (the state machine of :func:`crossing`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

#: Layout of the indicator state vector shared by the kernels and ``frachybrid.hybrid.events``.
IND_ACTIVE, IND_DIRECTION, IND_LAST_SIGN, IND_DWELL_UNTIL, IND_SUPPRESSED = 0, 1, 2, 3, 4
IND_SIZE = 5


#: Values within this fraction of the round-off scale of their terms count as zero.
ZERO_BAND = 1e-12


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


@njit(cache=True)
def cq_leaf(
    n_from: int,
    n_to: int,
    n_local: int,
    w: NDArray[np.float64],
    hist: NDArray[np.float64],
    src: NDArray[np.float64],
    extra: NDArray[np.float64],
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
) -> int:  # pragma: no cover - compiled
    """Advance ``x_n`` for ``n_from <= n < n_to`` of a convolution-quadrature scheme; return where it stopped.

    ``x_n = Minv (c0 + c1 t_n + h^α (H_n + extra_n + w_0 b_n) + near_n)``, the history ``H_n`` being
    ``hist[n]`` (finished blocks) plus the local sum ``Σ_{n_local <= j < n} w_{n-j} src_j``; then
    ``src_n = A x_n + b_n (+ vsrc_n)``.  With an active indicator the kernel returns ``n`` at the first
    step whose value ``ind_row · x_n + ind_off[n]`` fires (see :func:`crossing`), else ``n_to``.
    """
    d = x.shape[1]
    rhs = np.empty(d)
    active = ind_state[IND_ACTIVE] != 0.0
    for n in range(n_from, n_to):
        tn = t0 + n * h
        for i in range(d):
            acc = hist[n, i]
            for j in range(n_local, n):
                acc += w[i, n - j] * src[j, i]
            r = c0[i] + c1[i] * tn + ha[i] * (acc + extra[n, i] + w[i, 0] * bu[n, i])
            if use_near:
                r += near[n, i]
            rhs[i] = r
        for i in range(d):
            acc = 0.0
            for k in range(d):
                acc += Minv[i, k] * rhs[k]
            x[n, i] = acc
        for i in range(d):
            acc = bu[n, i]
            if use_near:
                acc += vsrc[n, i]
            for k in range(d):
                acc += A[i, k] * x[n, k]
            src[n, i] = acc
        if active:
            e = ind_off[n]
            scale = abs(ind_off[n])
            for k in range(d):
                e += ind_row[k] * x[n, k]
                scale += abs(ind_row[k] * x[n, k])
            if crossing(e, scale, tn, ind_state):
                return n
    return n_to


@njit(cache=True)
def direct_block(
    a: int, b: int, c: int, w: NDArray[np.float64], src: NDArray[np.float64], hist: NDArray[np.float64]
) -> None:  # pragma: no cover - compiled
    """``hist[n] += Σ_{a <= j < b} w[n - j] src[j]`` for ``b <= n < c`` (small blocks)."""
    d = src.shape[1]
    for n in range(b, c):
        for i in range(d):
            acc = 0.0
            for j in range(a, b):
                acc += w[i, n - j] * src[j, i]
            hist[n, i] += acc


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
