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
from dataclasses import dataclass, field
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


def pece(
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
    run = _PeceRun.make(f, alpha, x0, x1, dt, n_steps, get_method(method))
    jf = compile_rhs(f, x0) if jit or (jit is None and n_steps >= JIT_FROM) else None
    leaf = run.leaf(f, x0, corrector_iterations, jf)
    be = fft.backend()
    fft.threads()  # a bad FRACHYBRID_FFT_THREADS is an error now, not at the first long transform
    with fft.scope():
        for i in range(math.ceil(n_steps / LEAF)):
            n1, n2 = 1 + i * LEAF, min(1 + (i + 1) * LEAF, n_steps + 1)
            bad = leaf(n1, n2)
            if bad >= 0:
                raise SolverError(f"f returned non-finite values at t={float(run.t[bad])!r}")
            run.push_completed(be, i + 1)
    return run.t, run.x, jf is not None


@dataclass(eq=False)
class _PeceRun:
    """One PECE run's arrays: the grid ``t``, the corrector's and the predictor's weights (``wc``,
    ``wp``: one row per distinct order; ``wcr``, ``wpr``: their first lags reversed for the leaf),
    the history sums ``hc``, ``hp`` (started with the ``f_0`` terms), the right-hand sides ``F``
    and the states ``x``; the FFT kernels are kept per block length."""

    t: NDArray[np.float64]
    orders: list[float]
    wrow: NDArray[np.int64]
    groups: list[NDArray[np.int64] | None]
    bank: Any
    pbank: Any
    wc: NDArray[np.float64]
    wp: NDArray[np.float64]
    wcr: NDArray[np.float64]
    wpr: NDArray[np.float64]
    ha: NDArray[np.float64]
    c1: NDArray[np.float64]
    hc: NDArray[np.float64]
    hp: NDArray[np.float64]
    F: NDArray[np.float64]
    x: NDArray[np.float64]
    level_kernels: dict[int, list[fft.Kernel]] = field(default_factory=dict)

    @property
    def N(self) -> int:
        """The number of steps."""
        return int(self.t.size - 1)

    @classmethod
    def make(
        cls,
        f: Rhs,
        alpha: NDArray[np.float64],
        x0: NDArray[np.float64],
        x1: NDArray[np.float64],
        dt: float,
        N: int,
        meth: Method,
    ) -> _PeceRun:
        """The arrays before the first leaf; ``f`` is evaluated once, at ``(0, x0)``."""
        d = alpha.size
        orders = sorted({float(a) for a in alpha})
        wrow = np.array([orders.index(float(a)) for a in alpha], dtype=np.int64)
        bank = bank_for(meth, N)
        pbank = bank_for(PREDICTOR, N)  # the predictor's weights and spectra, shared like the corrector's
        wc = bank.stacked(tuple(orders), N)  # one row per order (a view for one order: no copy)
        wp = pbank.stacked(tuple(orders), N)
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
        groups: list[NDArray[np.int64] | None] = (
            [None] if len(orders) == 1 else [np.nonzero(wrow == k)[0] for k in range(len(orders))]
        )
        return cls(np.arange(N + 1, dtype=float) * dt, orders, wrow, groups, bank, pbank, wc, wp,
                   _reversed_lead(wc, N), _reversed_lead(wp, N), np.asarray(dt**alpha, dtype=float),
                   np.where(alpha > 1, 1.0, 0.0) * x1, hc, hp, F, x)  # fmt: skip

    def leaf(
        self, f: Rhs, x0: NDArray[np.float64], iterations: int, jf: Any | None
    ) -> Callable[[int, int], int]:
        """Steps ``n1 .. n2 - 1`` (returns the first step where ``f`` was not finite, or -1):
        compiled when ``jf`` (``f`` compiled by :func:`compile_rhs`) is given, else in Python."""
        arrays = (
            self.t,
            x0,
            self.c1,
            self.ha,
            self.wcr,
            self.wpr,
            self.wrow,
            self.hc,
            self.hp,
            self.F,
            self.x,
        )
        if jf is not None:
            bound = _bound_leaf(jf)
            return lambda n1, n2: int(bound(n1, n2, *arrays, iterations))
        return lambda n1, n2: _python_leaf(f, n1, n2, *arrays, iterations)

    def push_completed(self, be: Any, c: int) -> None:
        """After ``c`` leaves: add what each block they complete owes the later steps."""
        level = 0
        while c % (1 << level) == 0:
            b = (c >> level) - 1
            if b % 2 == 0:
                B = LEAF << level
                self.add_block(be, 1 + b * B, B)
            level += 1

    def add_block(self, be: Any, a: int, B: int) -> None:
        """What the block of sources ``a .. a + B - 1`` owes steps ``a + B .. a + 2B - 1`` (both
        history sums), by FFT convolution."""
        lo, hi = a + B, min(a + 2 * B, self.N + 1)
        if lo >= hi:
            return
        F = self.F
        if hi < a + 2 * B and self.bank.private:
            # the last block of a long run: a shorter transform of the lags used (smaller buffers)
            if fft.in_pieces(a, a + B, lo, hi):  # sources far longer than targets
                weights = [(rows, ws[o], out) for o, rows in enumerate(self.groups)
                           for ws, out in ((self.wc, self.hc), (self.wp, self.hp))]  # fmt: skip
                fft.add_range_in_pieces(be, F, a, a + B, lo, hi, weights)
                return
            nfft = int(sp_fft.next_fast_len(hi - a, real=True))
            kernels: list[fft.Kernel] = []
            for k, rows in enumerate(self.groups):
                kernels += [(rows, be.spectrum(self.wc[k, : hi - a], nfft), self.hc),
                            (rows, be.spectrum(self.wp[k, : hi - a], nfft), self.hp)]  # fmt: skip
        elif be.splits(2 * B):  # two halves of B points, on two threads
            kern: list[fft.Halves] = [
                (rows, bk.split_spectra(order, B, self.N, be), out)
                for order, rows in zip(self.orders, self.groups, strict=True)
                for bk, out in ((self.bank, self.hc), (self.pbank, self.hp))
            ]
            be.add_halves(F[:, a : a + B], kern, a + B, hi)
            return
        else:
            nfft, kernels = 2 * B, self.block_kernels(be, B)
        be.add_convolutions(F[:, a : a + B], nfft, kernels, lo, hi, B)

    def block_kernels(self, be: Any, B: int) -> list[fft.Kernel]:
        """The spectra and sums of every full block of length ``B`` (made once per length)."""
        kernels = self.level_kernels.get(B, [])
        if not kernels:
            for order, rows in zip(self.orders, self.groups, strict=True):
                kernels += [(rows, self.bank.spectrum(order, B, self.N, be), self.hc),
                            (rows, self.pbank.spectrum(order, B, self.N, be), self.hp)]  # fmt: skip
            self.level_kernels[B] = kernels
        return kernels


def _reversed_lead(w: NDArray[np.float64], N: int) -> NDArray[np.float64]:
    """The first ``min(N + 1, LEAF + 1)`` lags of each row of ``w``, reversed, so the leaf's sums run
    forward; :data:`LEAD_ZEROS` zero lags in front, which the compiled leaf's sums for its next
    steps may touch but never use."""
    R = min(N + 1, LEAF + 1)
    out = np.zeros((w.shape[0], R + LEAD_ZEROS))
    out[:, LEAD_ZEROS:] = w[:, :R][:, ::-1]
    return out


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
