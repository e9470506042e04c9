"""Predictor–corrector (PECE) solver of nonlinear Caputo systems ``D^{α_i} x_i = f_i(t, x)``.

The scheme is Diethelm, Ford and Freed's: an explicit product-rectangle predictor and the
method's corrector weights (product trapezoid or Grünwald–Letnikov), ``corrector_iterations``
corrector evaluations per step.  Both history sums use the nested block splitting of Hairer,
Lubich and Schlichte (as :class:`frachybrid.timesim.history.CQStepper`): a leaf of
:data:`LEAF` steps sums its own lags directly, and every completed block of ``2^l`` leaves is
convolved by FFT with the spectra of both weight sets at once.

The leaf calls ``f`` once per evaluation.  When ``f`` compiles with numba (``numba.njit(f)``
accepts it and returns the same values as ``f``), the whole leaf runs compiled; otherwise it
runs in Python.  Which one ran is recorded in the solution's ``method`` (``...-PECE[compiled]``).
"""

from __future__ import annotations

import contextlib
import math
import warnings
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import SolverError
from frachybrid.timesim import fft
from frachybrid.timesim.history import LEAD_ZEROS, bank_for
from frachybrid.timesim.methods import Method, get_method
from frachybrid.timesim.weights import rectangle_weights

sp_fft = lazy_module("scipy.fft")
__all__ = ["JIT_FROM", "LEAF", "compile_rhs", "pece"]

#: Steps per leaf.
LEAF = 512
#: With ``jit=None`` (automatic) ``f`` is compiled for runs of at least this many steps (below,
#: numba's compilation, ~0.5-2 s per new ``f``, costs more than it saves).
JIT_FROM = 20_000

Rhs = Callable[[float, NDArray[np.float64]], Any]

#: Compiled right-hand sides by the Python function they came from (a function used again is not
#: compiled again).
_COMPILED: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()
#: The compiled leaf per compiled right-hand side (see :func:`_bound_leaf`).
_BOUND: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def _bound_leaf(jf: Any) -> Any:
    """:func:`~frachybrid.timesim.kernels.pece_leaf` with ``jf`` bound as a compile-time constant:
    a call then passes arrays only (typing a dispatcher argument on every call cost 10 % of a run)."""
    leaf = _BOUND.get(jf)
    if leaf is None:
        from numba import njit

        from frachybrid.timesim import kernels

        pece_leaf = kernels.pece_leaf

        @njit
        def leaf(n1, n2, t, x0, c1, ha, wcr, wpr, wrow, hc, hp, F, x, iterations):  # type: ignore[no-untyped-def]
            return pece_leaf(jf, n1, n2, t, x0, c1, ha, wcr, wpr, wrow, hc, hp, F, x, iterations)

        with contextlib.suppress(TypeError):
            _BOUND[jf] = leaf
    return leaf


def compile_rhs(f: Rhs, x0: NDArray[np.float64]) -> Any | None:
    """``numba.njit(f)`` if it compiles, returns a float64 array of shape ``x0.shape`` and agrees
    with ``f`` at ``(0, x0)`` and a perturbed point; otherwise ``None`` (the Python leaf is used)."""
    try:
        import numba
        from numba.core.errors import NumbaError
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
    jf: Any
    if isinstance(f, numba.core.registry.CPUDispatcher):
        jf = f
    elif f in _COMPILED:
        jf = _COMPILED[f]
    else:
        try:
            jf = numba.njit(f)
        except Exception:
            return None
    probe = x0 + 0.125 * (1.0 + np.abs(x0))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            got = [np.asarray(jf(t, np.array(x, dtype=float))) for t, x in ((0.0, x0), (0.5, probe))]
            want = [
                np.asarray(f(t, np.array(x, dtype=float)), dtype=float) for t, x in ((0.0, x0), (0.5, probe))
            ]
    except (NumbaError, Exception):
        return None
    for g, w in zip(got, want, strict=True):
        if g.dtype != np.float64 or g.shape != x0.shape or w.shape != x0.shape:
            return None
        both = np.isfinite(g) & np.isfinite(w)
        if not np.array_equal(np.isfinite(g), np.isfinite(w)) or not np.allclose(
            g[both], w[both], rtol=1e-12, atol=1e-300
        ):
            return None
    with contextlib.suppress(TypeError):  # not weak-referenceable: compiled again next time
        _COMPILED[f] = jf
    return jf


def pece(  # noqa: C901, PLR0915 (issue 28: to split)
    f: Rhs,
    alpha: NDArray[np.float64],
    x0: NDArray[np.float64],
    x1: NDArray[np.float64],
    dt: float,
    n_steps: int,
    method: str | Method,
    corrector_iterations: int,
    jit: bool | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    """``(t, x, compiled)`` of the PECE scheme (inputs already checked; see ``solve_nonlinear``)."""
    meth = get_method(method)
    d, N = alpha.size, n_steps
    t = np.arange(N + 1, dtype=float) * dt
    orders = sorted({float(a) for a in alpha})
    wrow = np.array([orders.index(float(a)) for a in alpha], dtype=np.int64)
    bank = bank_for(meth, N)
    pbank = bank_for(PREDICTOR, N)  # the predictor's weights and spectra, shared like the corrector's
    wc = bank.stacked(tuple(orders), N)  # one row per order (a view for one order: no copy)
    wp = pbank.stacked(tuple(orders), N)
    R = min(N + 1, LEAF + 1)
    # reversed, so the leaf's sums run forward; LEAD_ZEROS zero lags in front, which the compiled
    # leaf's sums for its next steps may touch but never use
    pad = LEAD_ZEROS
    wcr = np.zeros((len(orders), R + pad))
    wcr[:, pad:] = wc[:, :R][:, ::-1]
    wpr = np.zeros((len(orders), R + pad))
    wpr[:, pad:] = wp[:, :R][:, ::-1]
    ha = np.asarray(dt**alpha, dtype=float)
    c1 = np.where(alpha > 1, 1.0, 0.0) * x1
    f0 = np.asarray(f(0.0, x0.copy()), dtype=float).reshape(d)
    if not np.all(np.isfinite(f0)):
        raise SolverError("f returned non-finite values at t=0.0")
    # the f_0 terms (with the corrector's first-point correction) start the history sums
    hc = np.empty((d, N + 1))
    hp = np.empty((d, N + 1))
    for i, a in enumerate(alpha):
        w_i, s_i = bank.weights(float(a), N)
        np.multiply(w_i + s_i, f0[i], out=hc[i])
        np.multiply(wp[wrow[i]], f0[i], out=hp[i])
    F = np.zeros((d, N + 1))
    F[:, 0] = f0
    x = np.zeros((N + 1, d))
    x[0] = x0
    jf = None
    if jit or (jit is None and N >= JIT_FROM):
        jf = compile_rhs(f, x0)
    if jf is not None:
        bound = _bound_leaf(jf)

        def leaf(n1: int, n2: int) -> int:
            return int(bound(n1, n2, t, x0, c1, ha, wcr, wpr, wrow, hc, hp, F, x, corrector_iterations))
    else:

        def leaf(n1: int, n2: int) -> int:
            return _python_leaf(f, n1, n2, t, x0, c1, ha, wcr, wpr, wrow, hc, hp, F, x, corrector_iterations)

    groups: list[NDArray[np.int64] | None] = (
        [None] if len(orders) == 1 else [np.nonzero(wrow == k)[0] for k in range(len(orders))]
    )
    be = fft.backend()
    fft.threads()  # a bad FRACHYBRID_FFT_THREADS is an error now, not at the first long transform
    level_kernels: dict[int, list[fft.Kernel]] = {}

    def add_block(a: int, B: int) -> None:
        lo, hi = a + B, min(a + 2 * B, N + 1)
        if lo >= hi:
            return
        kernels: list[fft.Kernel] = []
        if hi < a + 2 * B and bank.private:
            # the last block of a long run: a shorter transform of the lags used (smaller buffers)
            nfft = int(sp_fft.next_fast_len(hi - a, real=True))
            if fft.in_pieces(a, a + B, lo, hi):  # sources far longer than targets
                weights = [
                    (rows, ws[o], out) for o, rows in enumerate(groups) for ws, out in ((wc, hc), (wp, hp))
                ]
                fft.add_range_in_pieces(be, F, a, a + B, lo, hi, weights)
                return
            for k, rows in enumerate(groups):
                kernels += [
                    (rows, be.spectrum(wc[k, : hi - a], nfft), hc),
                    (rows, be.spectrum(wp[k, : hi - a], nfft), hp),
                ]
        elif be.splits(2 * B):  # two halves of B points, on two threads
            kern: list[fft.Halves] = [
                (rows, bk.split_spectra(order, B, N, be), out)
                for order, rows in zip(orders, groups, strict=True)
                for bk, out in ((bank, hc), (pbank, hp))
            ]
            be.add_halves(F[:, a : a + B], kern, a + B, hi)
            return
        else:
            nfft = 2 * B
            kernels = level_kernels.get(B, [])
            if not kernels:  # the same spectra and sums for every block of a length
                for order, rows in zip(orders, groups, strict=True):
                    kernels += [
                        (rows, bank.spectrum(order, B, N, be), hc),
                        (rows, pbank.spectrum(order, B, N, be), hp),
                    ]
                level_kernels[B] = kernels
        be.add_convolutions(F[:, a : a + B], nfft, kernels, lo, hi, B)

    n_leaves = math.ceil(N / LEAF)
    with fft.scope():
        for i in range(n_leaves):
            n1, n2 = 1 + i * LEAF, min(1 + (i + 1) * LEAF, N + 1)
            bad = leaf(n1, n2)
            if bad >= 0:
                raise SolverError(f"f returned non-finite values at t={float(t[bad])!r}")
            c = i + 1  # leaves completed: push the blocks they complete
            level = 0
            while c % (1 << level) == 0:
                b = (c >> level) - 1
                if b % 2 == 0:
                    B = LEAF << level
                    add_block(1 + b * B, B)
                level += 1
    return t, x, jf is not None


@dataclass(frozen=True)
class ProductRectangle(Method):
    """The explicit product-rectangle rule (the PECE predictor): weights
    :func:`~frachybrid.timesim.weights.rectangle_weights`, no first-point corrections.  Not a
    stand-alone method of :data:`~frachybrid.timesim.methods.METHODS`; it exists so that a
    :class:`~frachybrid.timesim.history.WeightBank` keeps its weights and spectra between runs."""

    name: ClassVar[str] = "product-rectangle (predictor)"
    order: ClassVar[float] = 1.0
    starting_weights: bool = False

    def weights(self, alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return rectangle_weights(alpha, n), np.zeros(n + 1)


#: The predictor of :func:`pece`.
PREDICTOR = ProductRectangle()


def _python_leaf(
    f: Rhs,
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
) -> int:
    """The leaf of :func:`frachybrid.timesim.kernels.pece_leaf` in Python (any callable ``f``)."""
    R = wcr.shape[1]
    d = x0.size
    wc_rows, wp_rows = wcr[wrow], wpr[wrow]
    w0 = wc_rows[:, R - 1]
    for n in range(n1, n2):
        tn = float(t[n])
        lo, hi = R - 1 - n + n1, R - 1
        Fl = F[:, n1:n]
        taylor = x0 + c1 * tn
        xn = taylor + ha * (hp[:, n] + np.einsum("ij,ij->i", wp_rows[:, lo:hi], Fl))
        base = taylor + ha * (hc[:, n] + np.einsum("ij,ij->i", wc_rows[:, lo:hi], Fl))
        fn = np.asarray(f(tn, xn), dtype=float).reshape(d)
        if not math.isfinite(float(fn.sum())):
            return n
        for _ in range(iterations):
            xn = base + ha * w0 * fn
            fn = np.asarray(f(tn, xn), dtype=float).reshape(d)
            if not math.isfinite(float(fn.sum())):
                return n
        x[n] = xn
        F[:, n] = fn
    return -1
