"""The convolution history of a Caputo system, advanced one block of steps at a time.

:class:`CQStepper` solves ``D^{α_i} x_i = (A x + b)_i`` in Volterra form,

    x_n = T_n + h^{α_i} ( Σ_{j<=n} w_{n-j} f_j + s_n f_0 + Σ_{j<=m} W_{n,j} f_j )  (+ event corrections),

on ``t_n = t0 + n h``.  The history sum is organised as in Hairer, Lubich and Schlichte (1985):
leaves of :data:`LEAF` steps are advanced by the compiled kernel
(:func:`frachybrid.timesim.kernels.cq_leaf`); when a block of ``2^l`` leaves is complete, its
contribution to the next ``2^l`` leaves is added in one FFT convolution (small blocks directly).
The blocks are pushed lazily, when the next leaf starts, so the stepper can always roll back inside
the current leaf: an event located inside a step discards only the steps after it, and
nothing is solved twice.  Cost O(N log² N), memory O(N).

Starting weights
----------------
The first ``m`` steps, coupled by Lubich's starting weights ``W``, are solved together
(:mod:`frachybrid.timesim.startup`; a block whose weights would amplify rounding is solved to
double-double accuracy, so its steps are the exact-arithmetic scheme's, rounded once).  For every
later row the correction ``Σ_j W_{n,j} f_j`` is ``Σ_γ c_γ R_γ[n]``, a combination of the base
rule's quadrature errors of ``t^γ``; its convolution part is carried by the history itself, as a
virtual source ``v_j = -Σ_γ c_γ j^γ`` added to every source ``f_j``, and its exact part is a power
of ``n`` added to each history sum (:func:`virtual_start`).  This is the same scheme in exact
arithmetic; it needs no residual rows beyond the start-up block, so a first call does not pay one
convolution over the horizon per exponent, and no global FFT's rounding reaches the early rows.

Events with memory (``memory="keep"``)
--------------------------------------
A jump ``J`` of the state at ``τ`` inside step ``(t_{k-1}, t_k]`` enters as ``J H(t - τ)`` in ``T``
(the history is never restarted).  The right-hand side ``f`` jumps at ``τ`` too; the product
trapezoid would integrate the linear interpolant of ``f_{k-1}`` and ``f_k`` across it, an O(h)
error.  :meth:`CQStepper.apply_events` replaces that step by the exact product integral of the
piecewise-linear ``f`` split at ``τ`` (a *sub-step correction*): the step itself is solved with the
corrected implicit weight, the correction is added exactly for the next :data:`NEAR` steps, and for
all later steps it is carried by two virtual history samples at ``k`` and ``k + 1`` matched to the
exact correction at lags ``NEAR`` and ``2 NEAR`` (its far field is smooth).  The remaining error is
that of the solution's ``(t - τ)^α`` start after the event, which the starting weights (applied at
``t = 0`` only) do not cover: order ``min(2, 1 + α)`` with events present, as the tests measure.
Grünwald–Letnikov (order 1) needs no sub-step correction.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import SolverError
from frachybrid.timesim import fft, startup
from frachybrid.timesim import indicator as layout
from frachybrid.timesim.methods import Method, get_method
from frachybrid.timesim.weights import StartingData, correction_exponents, start_exponents, starting_data

sp_fft = lazy_module("scipy.fft")

kernels = lazy_module("frachybrid.timesim.kernels")
__all__ = ["LEAF", "NEAR", "CQStepper", "EventPiece", "WeightBank", "bank_for"]

#: Steps per leaf advanced by the compiled kernel.
LEAF = 512
#: Blocks with at most this many products are summed directly instead of by FFT.
DIRECT_LIMIT = 128 * 128
#: Zero lags in front of the reversed weight rows of the compiled leaves: their sums for the next
#: ``J`` steps of a group (``J = kernels._JAM``) touch ``J - 1`` lags beyond the last one used.
LEAD_ZEROS = 7
#: Steps after an in-step event that receive the exact sub-step correction.
NEAR = 16
#: Most bytes the shared weight banks may hold before they are cleared.
BANK_BYTES = 512 * 2**20
#: Rows a stepper allocates at first when its forcing is filled leaf by leaf (it doubles as needed,
#: so a segment that ends early at an event costs what it used, not its whole horizon).
INITIAL_CAPACITY = 4096
#: ``max_terms`` of the methods' defaults: up to it a start-up block that cannot be solved falls back
#: to the plain rule (``CQStepper.start_fallback``); above it, it is the caller's error.
DEFAULT_MAX_TERMS = 6
#: Placements of events in a step whose sub-step moments a stepper keeps (see ``_split_moments``).
MOMENTS_KEPT = 16


class WeightBank:
    """Weights of one method, per distinct order, computed once for the longest horizon asked.

    Shorter horizons are prefixes (the weights in units of ``h`` do not depend on ``h``), so every
    state of an order, every segment of a hybrid run and every later call share them.  Also holds
    the factored Lubich starting weights per ``(order, exponents)`` and the FFT spectra of the
    weights per power-of-two block length.
    """

    def __init__(self, method: Method, private: bool = False) -> None:
        self.method = method
        self.private = private
        self._w: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        self._start: dict[tuple[float, tuple[float, ...]], StartingData] = {}
        self._ext: dict[tuple[float, tuple[float, ...]], startup.ExtendedStart] = {}
        self._blocks: dict[tuple[float, tuple[float, ...], int], startup.Block] = {}
        self._spec: dict[tuple[float, int], NDArray[np.complex128]] = {}
        self._cut: dict[tuple[float, int], tuple[int, NDArray[np.complex128]]] = {}
        self._split: dict[tuple[float, int, int], tuple[NDArray[np.complex128], ...]] = {}
        self._stacked: dict[tuple[float, ...], NDArray[np.float64]] = {}

    @property
    def nbytes(self) -> int:
        """Bytes held."""
        return (
            sum(a.nbytes + b.nbytes for a, b in self._w.values())
            + sum(a.R.nbytes for a in self._start.values())
            + sum(a.nbytes for a in self._spec.values())
            + sum(a.nbytes for _, a in self._cut.values())
            + sum(a.nbytes for t in self._split.values() for a in t)
            + sum(a.nbytes for a in self._stacked.values())
        )

    def weights(self, alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``w_0..w_n`` and first-point corrections ``s_0..s_n`` of order ``alpha``."""
        have = self._w.get(alpha)
        if have is None or have[0].size < n + 1 or have[1].size < n + 1:
            size = max(n, 2 * (have[0].size - 1) if have is not None and have[0].size < 1 << 22 else 0)
            have = self.method.weights(alpha, size)
            self._w[alpha] = have
            self._spec = {k: v for k, v in self._spec.items() if k[0] != alpha}
            self._cut = {k: v for k, v in self._cut.items() if k[0] != alpha}
            self._split = {k: v for k, v in self._split.items() if k[0] != alpha}
            self._start = {k: v for k, v in self._start.items() if k[0] != alpha}
            self._ext = {k: v for k, v in self._ext.items() if k[0] != alpha}
            self._blocks = {k: v for k, v in self._blocks.items() if k[0] != alpha}
            self._stacked = {k: v for k, v in self._stacked.items() if alpha not in k}
        return have[0][: n + 1], have[1][: n + 1]

    def lags(self, alpha: float, n: int) -> NDArray[np.float64]:
        """``w_0..w_n`` of order ``alpha`` (what the history sums need; no first-point corrections)."""
        have = self._w.get(alpha)
        if have is not None and have[0].size >= n + 1:
            return have[0][: n + 1]
        return self.weights(alpha, n)[0]

    def release_starting(self) -> None:
        """Drop the starting data (a private bank's, once its stepper no longer needs it)."""
        self._start.clear()
        self._ext.clear()
        self._blocks.clear()

    def stacked(self, orders: tuple[float, ...], n: int) -> NDArray[np.float64]:
        """``w_0..w_n`` of each order as the rows of one array (a view: nothing is copied per call)."""
        if len(orders) == 1:
            return self.lags(orders[0], n)[None, :]
        have = self._stacked.get(orders)
        if have is None or have.shape[1] < n + 1:
            for a in orders:
                self.lags(a, n)
            size = min(self._w[a][0].size for a in orders)
            have = np.stack([self._w[a][0][:size] for a in orders])
            self._stacked[orders] = have
        return have[:, : n + 1]

    def starting(self, alpha: float, gammas: tuple[float, ...], n: int) -> StartingData:
        """Factored starting weights of order ``alpha`` for the exponents ``gammas``, rows ``0..n``."""
        key = (alpha, gammas)
        have = self._start.get(key)
        if have is None or have.R.shape[1] < n + 1:
            w, s = self.weights(alpha, n)
            have = starting_data(alpha, w, s, list(gammas), self.method.exact_exponents, w.size - 1)
            self._start[key] = have
        return have

    def block(self, alpha: float, gammas: tuple[float, ...], m: int) -> startup.Block:
        """The float64 data of a start-up block of order ``alpha`` with ``m`` starting points
        (:func:`frachybrid.timesim.startup.block`; every new segment of a hybrid run asks again)."""
        key = (alpha, gammas, m)
        have = self._blocks.get(key)
        if have is None:
            w, s = self.weights(alpha, m)
            have = self._blocks[key] = startup.block(self.starting(alpha, gammas, m), w, s, m)
        return have

    def extended(self, alpha: float, gammas: tuple[float, ...], m: int) -> startup.ExtendedStart:
        """The start-up block's starting weights of order ``alpha`` in double-double
        (:func:`frachybrid.timesim.startup.extended_start`; ``m`` starting points)."""
        key = (alpha, gammas)
        have = self._ext.get(key)
        if have is None:
            w, s = self.weights(alpha, m)
            have = self._ext[key] = startup.extended_start(alpha, w, s, gammas, self.method.exact_exponents)
        return have

    def spectrum(
        self, alpha: float, block: int, n_max: int, backend: fft.Backend | None = None
    ) -> NDArray[np.complex128]:
        """``rfft(w[:2 block], 2 block)``: the weights of one block length, transformed once.

        A block longer than half the horizon ``n_max`` never uses lags beyond ``n_max``: its weights are
        cut there, so no weights past the horizon are made (at most one such block per run; the
        spectrum of the latest horizon is kept, except in a private bank).  A private bank keeps the
        spectrum of a length only if three blocks or more of the run use it
        (:func:`_kept_in_private`).
        """
        be = backend if backend is not None else fft.backend()
        key = (alpha, block)
        if 2 * block - 1 > n_max:
            cut = self._cut.get(key)
            if cut is not None and cut[0] == n_max:
                return cut[1]
            w = self.lags(alpha, n_max)
            spec = be.spectrum(w, 2 * block)
            if not self.private:  # the latest horizon's, for repeated runs of one length
                self._cut[key] = (n_max, spec)
            return spec
        have = self._spec.get(key)
        if have is None:
            w = self.lags(alpha, 2 * block - 1)
            have = be.spectrum(w, 2 * block)
            if not self.private or _kept_in_private(block, n_max):
                self._spec[key] = have
        return have

    def split_spectra(
        self, alpha: float, block: int, n_max: int, backend: fft.Backend
    ) -> Callable[[int], NDArray[np.complex128]]:
        """The spectra (:meth:`frachybrid.timesim.fft.Backend.spectrum`, ``block`` points) of the
        weight windows starting at lags ``0``, ``block/2`` and ``block`` (index ``i`` = 0, 1, 2; the
        halves of a block, :meth:`frachybrid.timesim.fft.Backend.add_halves`) as a function of ``i``.
        Kept like :meth:`spectrum`'s (made together on two threads then); otherwise each is made
        when asked and not held (lags beyond ``n_max`` are never used and not made)."""
        cut = 2 * block - 1 > n_max
        w = self.lags(alpha, min(2 * block - 1, n_max))
        h = block // 2

        def window(i: int) -> NDArray[np.complex128]:
            return backend.spectrum(w[i * h : i * h + block], block)

        if self.private and (cut or not _kept_in_private(block, n_max)):
            return window
        key = (alpha, block, n_max if cut else -1)
        have = self._split.get(key)
        if have is None:
            (sa, sb), sc = fft.both(lambda: (window(0), window(1)), lambda: window(2))
            have = self._split[key] = (sa, sb, sc)
            if cut:  # the latest horizon's only
                for k in [k for k in self._split if k[:2] == key[:2] and k != key]:
                    del self._split[k]
        return have.__getitem__

    def release_first_point(self) -> None:
        """Drop the first-point corrections (a private bank's, once every row has its start-up terms;
        a later stepper on the bank that needs them makes them again).  The one kept is a copy: a
        view would keep all of them alive."""
        self._w = {a: (w, s[:1].copy()) for a, (w, s) in self._w.items()}


def _kept_in_private(block: int, n_max: int) -> bool:
    """Whether a private bank keeps the spectra of a block length: when at least three blocks of a run
    of ``n_max`` steps use them (the third, ``b = 4``, reaches rows from ``1 + 5 block`` on).  The
    blocks of a length are pushed every other one, so the longest lengths are used once or twice;
    making the spectrum of a twice-used one again costs one transform, and keeping it held 3 bytes
    per step at 10^7 steps, at the run's peak."""
    return 1 + 5 * block <= n_max


_BANKS: dict[Method, WeightBank] = {}


#: Horizons of at least this many steps get a private bank (freed with the run, not kept in the
#: shared cache: at 10^7 steps the weights, spectra and starting data are ~40 bytes per step).
PRIVATE_FROM = 1 << 21


def bank_for(method: str | Method, n_steps: int = 0) -> WeightBank:
    """The shared :class:`WeightBank` of a method (cleared when the banks exceed :data:`BANK_BYTES`),
    or a new private one for horizons of :data:`PRIVATE_FROM` steps or more."""
    meth = get_method(method)
    if n_steps >= PRIVATE_FROM:
        return WeightBank(meth, private=True)
    if sum(b.nbytes for b in _BANKS.values()) > BANK_BYTES:
        _BANKS.clear()
    bank = _BANKS.get(meth)
    if bank is None:
        bank = _BANKS[meth] = WeightBank(meth)
    return bank


@dataclass(frozen=True)
class EventPiece:
    """One event inside a step, for :meth:`CQStepper.apply_events`.

    ``tau`` (s) is the instant; ``f_minus`` and ``f_plus`` the right-hand side just before and
    after it; ``jump`` the change of the state (zero for a switch or an input breakpoint).
    """

    tau: float
    f_minus: NDArray[np.float64]
    f_plus: NDArray[np.float64]
    jump: NDArray[np.float64]


Fill = Callable[["CQStepper", int, int], None]


@dataclass
class _Indicator:
    row: NDArray[np.float64]
    state: NDArray[np.float64] = field(default_factory=lambda: np.zeros(layout.IND_SIZE))


class CQStepper:
    """Incremental convolution-quadrature solver of ``D^{α_i} x_i = (A x + b)_i``.

    Parameters
    ----------
    alpha : (d,) array
        Orders in (0, 2].
    method : str or Method
        ``"trapezoidal"`` (product trapezoid, order 2 with starting weights) or ``"gl"``.
    h : float
        Step in seconds.
    n_max : int
        Most steps this stepper will take (arrays are allocated for them).
    x0 : (d,) array
        ``x(t0)``.
    x1 : (d,) array, optional
        ``x'(t0)`` of the components with ``α > 1``.
    t0 : float
        Start time (s).
    starting : bool
        Use the method's starting weights (the first ``m`` steps are then solved together).
    bank : WeightBank, optional
        Where the weights come from (default: the method's shared bank).
    forcing : (n_max + 1, d) array, optional
        ``b`` on the whole grid, given once (then no ``fill`` callback is needed); otherwise the
        callback of :meth:`advance` fills the attribute ``bu`` leaf by leaf.
    leaf : int, optional
        Steps per leaf (default :data:`LEAF`).

    Attributes
    ----------
    start_fallback : bool
        After the first :meth:`advance`: the start-up block could not be solved even in
        double-double with the method's default exponents (very small or many orders), so this
        stepper takes the plain rule from ``t_0`` (order ``1 + min α`` near the start, 2 after).
    stiff_start : bool
        After the first :meth:`advance`: the starting weights were dropped for this stepper because
        its corrected first steps departed from the plain rule's by more than
        :data:`frachybrid.timesim.startup.STIFF_DEPARTURE` of their size (orders all below 1; a grid
        coarse against the fastest state, ``benchmarks/stiff_start.py``).

    Notes
    -----
    The start-up block (the first ``m`` steps) is solved by :mod:`frachybrid.timesim.startup`: in
    float64, or with 40-digit weights and double-double refinement when its starting weights are
    ill-conditioned.

    Memory: the states ``x``, the history sources and sums and the forcing (unless given): four
    arrays of ``capacity + 1`` rows, where the capacity starts at :data:`INITIAL_CAPACITY` (or
    ``n_max`` with ``forcing``) and doubles when a step needs it (:meth:`reserve`); and the shared
    weights (one row per distinct order, views into the bank).  The start-up terms (``f_0`` and the
    exact part of the starting weights' virtual source) are folded into the history sums as rows
    are allocated.
    """

    def __init__(
        self,
        alpha: NDArray[np.float64],
        method: str | Method,
        h: float,
        n_max: int,
        x0: NDArray[np.float64],
        *,
        x1: NDArray[np.float64] | None = None,
        t0: float = 0.0,
        starting: bool = True,
        bank: WeightBank | None = None,
        forcing: NDArray[np.float64] | None = None,
        leaf: int | None = None,
    ) -> None:
        self.method = get_method(method)
        self.fft = fft.backend()  # one FFT back-end for the whole run
        fft.threads()  # a bad FRACHYBRID_FFT_THREADS is an error here, not at the first long transform
        self.alpha = np.asarray(alpha, dtype=float).reshape(-1)
        d = self.alpha.size
        if not (math.isfinite(h) and h > 0):
            raise SolverError(f"h must be a positive number of seconds, got {h!r}")
        if n_max < 1:
            raise SolverError(f"need at least one step, got n_max={n_max}")
        self.d, self.h, self.n_max, self.t0 = d, float(h), int(n_max), float(t0)
        self.leaf = int(LEAF if leaf is None else leaf)
        self.bank = bank if bank is not None else bank_for(self.method, self.n_max)
        self._set_orders()
        x0 = np.asarray(x0, dtype=float).reshape(d)
        self.c0 = x0.copy()
        self.c1 = np.where(self.alpha > 1, 1.0, 0.0) * (np.zeros(d) if x1 is None else np.asarray(x1, float))
        self._set_starting(starting)
        self._allocate(x0, forcing)
        self._clear_solver()

    def _set_orders(self) -> None:
        """The distinct orders, each state's weight row and the lag-0 weights."""
        self.orders = sorted({float(a) for a in self.alpha})
        self.wrow = np.array([self.orders.index(float(a)) for a in self.alpha], dtype=np.int64)
        # the states of each order; for the FFT kernels, None stands for "every state" (one order)
        self._order_states = [np.nonzero(self.wrow == k)[0] for k in range(len(self.orders))]
        self._rows: list[NDArray[np.int64] | None] = (
            [None] if len(self.orders) == 1 else list(self._order_states)
        )
        self.w0 = np.array([self.bank.lags(float(a), 0)[0] for a in self.alpha])
        self.ha = np.asarray(self.h**self.alpha, dtype=float)

    def _set_starting(self, starting: bool) -> None:
        """The correction exponents, the start-up block's size ``m`` and its starting weights
        (later rows get theirs from the virtual source); none when ``starting`` is False, the
        method has none, or the block would not fit in ``n_max`` steps."""
        gammas: list[float] = (
            correction_exponents(self.alpha, self.method.correction_limit, self.method.max_terms)
            if starting and self.method.uses_starting_weights
            else []
        )
        m = len(start_exponents(gammas, self.method.exact_exponents)) if gammas else 0
        if m > self.n_max:
            gammas, m = [], 0
        self.gammas, self.m = tuple(gammas), m
        self.stiff_start = False
        self.start_fallback = False
        try:
            self._sdata = {a: self.bank.starting(a, self.gammas, m) for a in self.orders} if self.m else {}
        except np.linalg.LinAlgError:  # exponents equal in double (orders ~1e-4): see _start_block
            if self.method.max_terms > DEFAULT_MAX_TERMS:
                raise SolverError(
                    f"the starting exponents {self.gammas} are too close to form starting weights; "
                    "use fewer correction exponents (the method's max_terms) or starting_weights=False"
                ) from None
            self._drop_starting_weights()
            self.start_fallback = True
        d = self.d
        self.start_exp = np.zeros(0)
        self.start_coef = np.zeros((d, 0))
        self._e_exp = np.zeros((len(self.orders), 0))
        self._e_coef = np.zeros((d, 0))

    def _allocate(self, x0: NDArray[np.float64], forcing: NDArray[np.float64] | None) -> None:
        """The arrays of ``capacity + 1`` rows (all of ``n_max`` with a given forcing) and the
        weights up to the capacity."""
        d = self.d
        if forcing is not None:
            if forcing.shape != (self.n_max + 1, d):
                raise SolverError(f"forcing must have shape {(self.n_max + 1, d)}, got {forcing.shape}")
            self.cap = self.n_max
        else:
            self.cap = min(self.n_max, max(INITIAL_CAPACITY, 2 * self.leaf, self.m + 1))
        N = self.cap + 1
        self.wu = self.bank.stacked(tuple(self.orders), self.cap)  # one weight row per distinct order
        self.wr = self._reversed_lead()
        self.x = np.zeros((N, d))
        self.x[0] = x0
        # per-state rows: the history sums run along contiguous memory
        self.src = np.zeros((d, N))
        self.hist = np.zeros((d, N))
        # a given forcing is used as it is (a broadcast view of a constant input costs no memory)
        self.bu = np.asarray(forcing, dtype=float) if forcing is not None else np.zeros((N, d))

    def _clear_solver(self) -> None:
        """The solver's state before the first step: no indicator, no near field, no step taken."""
        d = self.d
        self.ind_off = _NO_OFFSETS
        self.near = np.zeros((1, d))
        self.vsrc = np.zeros((1, d))
        self.use_near = False
        self.f0 = np.zeros(d)
        self.n = 0
        self.solved = 0
        self._pushed = 0
        self._started = False
        self._indicator: _Indicator | None = None
        self.A = np.zeros((d, d))
        self.Minv = np.eye(d)
        self._inv_gamma: NDArray[np.float64] | None = None
        self._start_upto = 0  # rows below have their start-up terms (see _ensure_start)
        #: True when the starting weights were dropped for this segment (a stiff start, see
        #: :data:`frachybrid.timesim.startup.STIFF_DEPARTURE`).
        self._stiff_check = self.method.stiff_check and bool(np.all(self.alpha < 1.0))
        self._f0_start = np.zeros(d)
        self._vpow: NDArray[np.float64] | None = None  # see _start_powers
        self._moment_cache: dict[tuple[float, ...], NDArray[np.float64]] = {}
        self._vpow_from = 0

    # ------------------------------------------------------------------ set-up
    def weight_rows(self, lags: Any) -> NDArray[np.float64]:
        """``w_i[lags]`` for every state ``i``: shape ``(d, len(lags))``."""
        lags = np.asarray(lags, dtype=np.int64)
        return np.asarray(self.wu[self.wrow[:, None], lags[None, :]])

    @property
    def capacity(self) -> int:
        """The last step index the arrays hold now (grows up to ``n_max``, see :meth:`reserve`)."""
        return self.cap

    def reserve(self, n: int) -> None:
        """Make the arrays hold steps up to ``n`` (``<= n_max``); at least doubles when it grows.

        The history sums of the new rows get what the finished blocks owe them (the blocks were
        cut at the old capacity) and the start-up terms, so growing changes no result.
        """
        n = min(int(n), self.n_max)
        if n <= self.cap:
            return
        old = self.cap
        new = min(self.n_max, max(n, 2 * old))
        extra = new - old

        def grown(a: NDArray[np.float64]) -> NDArray[np.float64]:
            out = np.zeros((new + 1, *a.shape[1:]))
            out[: old + 1] = a
            return out

        def grown_rows(a: NDArray[np.float64]) -> NDArray[np.float64]:
            out = np.zeros((a.shape[0], new + 1))
            out[:, : old + 1] = a
            return out

        self.x, self.bu = grown(self.x), grown(self.bu)
        self.src, self.hist = grown_rows(self.src), grown_rows(self.hist)
        if self.ind_off is not _NO_OFFSETS:
            self.ind_off = grown(self.ind_off)
        if self.use_near:
            self.near, self.vsrc = grown(self.near), grown(self.vsrc)
        self.cap = new
        self.wu = self.bank.stacked(tuple(self.orders), new)
        self.wr = self._reversed_lead()
        assert extra > 0
        # blocks pushed so far were cut at the old capacity: add what they owe the new rows
        for a, B in self._pushed_blocks():
            lo, hi = max(a + B, old + 1), min(a + 2 * B, new + 1)
            if lo < hi:
                self._add_range(a, a + B, lo, hi)

    def _reversed_lead(self) -> NDArray[np.float64]:
        """``wr[o, P - 1 - k] = w_o[k]`` for ``k < R``: the weights the leaf and the direct blocks use,
        reversed so that their sums run forward through memory (``R = 2 max(leaf, √DIRECT_LIMIT) + 1``,
        at most the capacity + 1, in :attr:`wr_lags`).  ``P = R + J - 1``: ``J - 1`` zero lags beyond
        ``R`` (:data:`LEAD_ZEROS`), which the leaf kernel's sums for its next ``J`` steps may touch
        but never use."""
        R = min(self.cap + 1, 2 * max(self.leaf, math.isqrt(DIRECT_LIMIT)) + 1)
        self.wr_lags = R
        pad = LEAD_ZEROS
        out = np.zeros((self.wu.shape[0], R + pad))
        out[:, pad:] = self.wu[:, :R][:, ::-1]
        return out

    def _pushed_blocks(self) -> list[tuple[int, int]]:
        """``(first source, length)`` of every block pushed so far (the schedule of :meth:`_push`)."""
        out = []
        L = self.leaf
        for c in range(1, self._pushed + 1):
            level = 0
            while c % (1 << level) == 0:
                b = (c >> level) - 1
                if b % 2 == 0:
                    B = L << level
                    out.append((1 + b * B, B))
                level += 1
        return out

    def set_dynamics(self, A: NDArray[np.float64]) -> None:
        """Use ``A`` from the next step on (a mode switch); precomputes the implicit step's inverse.

        Raises
        ------
        SolverError
            When the implicit step's matrix ``I - h^α w_0 A`` is singular (``h^α w_0 λ = 1`` for an
            eigenvalue ``λ`` of ``A``): the step has no unique solution; another ``dt`` avoids it.
        """
        A = np.ascontiguousarray(A, dtype=float)
        M = np.eye(self.d) - (self.ha * self.w0)[:, None] * A
        # one state (every new segment of a hybrid loop's reset state): LAPACK's 1/m, without its call
        if self.d == 1 and M[0, 0] != 0.0:
            Minv = 1.0 / M
        else:
            try:
                Minv = np.linalg.inv(M)
            except np.linalg.LinAlgError:
                raise self._singular_step() from None
        self.A, self.Minv = A, np.ascontiguousarray(Minv)

    @property
    def indicating(self) -> bool:
        """Whether a linear indicator is set (then ``ind_off`` must be filled with the steps)."""
        return self._indicator is not None

    def set_indicator(
        self, row: NDArray[np.float64] | None, state: NDArray[np.float64] | None = None
    ) -> None:
        """A linear indicator ``row · x_n + ind_off[n]`` checked by the kernel at every step (or none)."""
        if row is None:
            self._indicator = None
            return
        if self.ind_off is _NO_OFFSETS:
            self.ind_off = np.zeros(self.cap + 1)
        ind = _Indicator(np.ascontiguousarray(row, dtype=float))
        if state is not None:
            ind.state = state
        self._indicator = ind

    def time(self, n: int | NDArray[np.int64]) -> Any:
        """``t_n`` in seconds (a float for an ``int``, the same number numpy gives)."""
        if type(n) is int:
            return self.t0 + n * self.h
        return self.t0 + np.asarray(n) * self.h

    # ------------------------------------------------------------------ stepping
    def _startup(self, fill: Fill | None) -> None:
        m = self.m
        if fill is not None:
            fill(self, 0, m + 1)
        self.f0 = self.A @ self.x[0] + self.bu[0]
        if m:
            data = self._sdata
            T = self.c0[None, :] + self.c1[None, :] * self.time(np.arange(m + 1))[:, None]
            blocks = {a: self.bank.block(a, self.gammas, m) for a in self.orders}
            per_block = [blocks[float(a)] for a in self.alpha]
            block = self._start_block(blocks, per_block, T, m)
            if block is None:  # beyond double-double with the default exponents: the plain rule
                self._drop_starting_weights()
                self.start_fallback = True
                m = 0
            elif self._stiff_check and startup.step_stiffness(self.A, self.ha) >= startup.CHECK_FROM:
                plain = startup.float64_solve(self.A, self.bu, per_block, self.ha, T, self.f0, m, plain=True)
                if startup.departure(block.x, plain.x, self.x[0]) > startup.STIFF_DEPARTURE:
                    self._drop_starting_weights()
                    m = 0
            if m:
                self.x[1 : m + 1] = block.x
                self.src[:, 1 : m + 1] = block.f.T
                self._virtual_start([data[float(a)] for a in self.alpha], block.coef)
        self._f0_start = self.f0 + self._virtual(np.zeros(1, dtype=np.int64))[:, 0]  # 0^0 = 1: γ = 0
        self._ensure_start(m + 1)
        if m:
            self.n = m
            self.solved += m
        self._started = True

    def _start_block(self, blocks: Any, per_block: Any, T: NDArray[np.float64], m: int) -> Any:
        """The start-up block's solution, in double or double-double; ``None`` when it cannot be solved
        with the method's default number of exponents (small or many orders make nearly equal
        exponents ``Σ k_i α_i``: a clegg CI^0.08 beside an integer-order plant had weights beyond
        double-double).  An explicitly raised ``max_terms`` keeps the error that names it."""
        try:
            if max(b.amplification for b in blocks.values()) > startup.AMPLIFICATION_LIMIT:
                s_small = np.stack([self.bank.weights(float(a), m)[1] for a in self.alpha])
                w_small = self.weight_rows(np.arange(m + 1))
                ext = [self.bank.extended(float(a), self.gammas, m) for a in self.alpha]
                return startup.refined_solve(self.A, self.bu, w_small, s_small, ext, self.ha, T, self.f0, m)
            return startup.float64_solve(self.A, self.bu, per_block, self.ha, T, self.f0, m)
        except (SolverError, np.linalg.LinAlgError):
            if self.method.max_terms > DEFAULT_MAX_TERMS:
                raise
            return None

    def _drop_starting_weights(self) -> None:
        """This segment takes the plain rule (see :data:`frachybrid.timesim.startup.STIFF_DEPARTURE`):
        no start-up block, no virtual source; the leaf kernel steps from ``x_0``."""
        self.gammas, self.m, self._sdata = (), 0, {}
        self.stiff_start = True

    def _virtual_start(self, data: list[StartingData], coef: NDArray[np.float64]) -> None:
        """The starting weights of every later row as a virtual source (see :func:`virtual_start`),
        added to the start-up block's sources ``src[:, 1..m]``."""
        exps, c, e_exp, e_coef = virtual_start(self.alpha, self.orders, data, coef)
        self.start_exp, self.start_coef, self._e_exp, self._e_coef = exps, c, e_exp, e_coef
        self._vpow = None
        self.src[:, 1 : self.m + 1] += self._virtual(np.arange(1, self.m + 1))

    def _virtual(self, n: NDArray[np.int64]) -> NDArray[np.float64]:
        """The virtual starting source ``v_n`` at steps ``n`` (``(d, len(n))``)."""
        if not self.start_exp.size:
            return np.zeros((self.d, np.size(n)))
        return np.asarray(self.start_coef @ (np.asarray(n, dtype=float)[None, :] ** self.start_exp[:, None]))

    def _ensure_start(self, upto: int) -> None:
        """Give rows ``< upto`` their start-up terms (:meth:`_add_startup`), lazily: at least twice
        the rows done so far, at most the capacity, so a segment that ends early at an event pays
        for the rows it used and a long run for O(log N) passes.  Once every row has them, a private
        bank's first-point corrections are dropped: a private bank's stepper whose rows are all
        allocated (a long run with its forcing given) does every row at once, so those ``N``
        corrections are freed at the start, not half-way through the run."""
        done = self._start_upto
        if upto <= done:
            return
        hi = min(self.cap + 1, max(upto, 2 * done))
        if self.bank.private and self.cap == self.n_max:
            hi = self.cap + 1
        self._add_startup(done, hi)
        self._start_upto = hi
        if hi == self.n_max + 1 and self.bank.private:
            self._sdata = {}
            self.bank.release_starting()
            self.bank.release_first_point()

    def _add_startup(self, lo: int, hi: int) -> None:
        """Add the start-up terms (``f_0`` with the first-point corrections, and the exact integrals
        of the virtual starting source) to the history sums of rows ``lo..hi-1``, :data:`POWER_ROWS`
        rows at a time (the powers of ``n`` of a full chunk made by numpy)."""
        for o, (a, rows) in enumerate(zip(self.orders, self._order_states, strict=True)):
            w, s = self.bank.weights(a, hi - 1)
            expo = self._e_exp[o]
            for c in range(lo, hi, POWER_ROWS):
                e = min(hi, c + POWER_ROWS)
                # a short range computes its powers in the kernel (a numpy call would cost more)
                pw = _powers(expo, c, e) if e - c == POWER_ROWS and expo.size else _NO_POWERS
                kernels.add_start_terms(self.hist, c, e, rows, w, s, self._f0_start, expo, pw, self._e_coef)

    def _start_powers(self, lo: int, hi: int) -> tuple[NDArray[np.float64], int]:
        """``n^start_exp`` for rows ``lo <= n < hi`` (what the leaf kernel needs of the virtual source)
        and the first row they start at, from a buffer made ahead; none for a stepper's first leaf
        (the kernel computes those: a short segment of a hybrid run makes no numpy call), then a
        leaf's rows, twice as many each time it runs out, up to :data:`POWER_ROWS`."""
        if not self.start_exp.size or lo <= self.leaf:
            return _NO_POWERS, 0
        have = self._vpow
        if have is None or lo < self._vpow_from or hi > self._vpow_from + have.shape[1]:
            rows = self.leaf if have is None else min(POWER_ROWS, 2 * have.shape[1])
            have = self._vpow = _powers(self.start_exp, lo, min(self.n_max + 1, max(hi, lo + rows)))
            self._vpow_from = lo
        return have, self._vpow_from

    def _push(self, leaf_index: int) -> None:
        """Add the contributions of the blocks completed by leaves ``< leaf_index`` (lazily, in order)."""
        L = self.leaf
        while self._pushed < leaf_index:
            c = self._pushed + 1  # number of completed leaves
            level = 0
            while c % (1 << level) == 0:
                b = (c >> level) - 1
                if b % 2 == 0:
                    B = L << level
                    a = 1 + b * B
                    lo, hi = a + B, min(a + 2 * B, self.cap + 1)
                    if lo < hi:
                        self._add_block(a, a + B, hi, B)
                level += 1
            self._pushed += 1

    def _add_range(self, a: int, b: int, lo: int, hi: int) -> None:
        """``hist[r] += Σ_{a <= j < b} w_{r-j} src_j`` for ``lo <= r < hi`` (``lo >= b``), any lengths."""
        if (b - a) * (hi - lo) <= DIRECT_LIMIT and hi - 1 - a < self.wr_lags:
            kernels.direct_block(a, b, lo, hi, self.wr, self.wrow, self.src, self.hist)
            return
        # targets r - a in [lo - a, hi - a) of a linear convolution whose last index is
        # (b - 1 - a) + (hi - 1 - a): with S >= hi - a points the wrap-around lands below b - a <= lo - a
        nfft = int(sp_fft.next_fast_len(hi - a, real=True))
        be = self.fft
        if fft.in_pieces(a, b, lo, hi):  # sources far longer than targets
            weights = [(rows, self.wu[o], self.hist) for o, rows in enumerate(self._rows)]
            fft.add_range_in_pieces(be, self.src, a, b, lo, hi, weights)
            return
        convs = [
            (rows, be.spectrum(self.wu[k, : hi - a], nfft), self.hist) for k, rows in enumerate(self._rows)
        ]
        be.add_convolutions(self.src[:, a:b], nfft, convs, lo, hi, lo - a)

    def _add_block(self, a: int, b: int, c: int, B: int) -> None:
        if B * B <= DIRECT_LIMIT:
            kernels.direct_block(a, b, b, c, self.wr, self.wrow, self.src, self.hist)
            return
        if c < a + 2 * B and (self.cap < self.n_max or self.bank.private):
            # cut at a capacity that will grow, or at the end of a long run (a private bank keeps
            # no spectrum of it): a shorter transform of the lags used, with smaller buffers
            self._add_range(a, b, b, c)
            return
        if self.fft.splits(2 * B):  # two halves of B points, on two threads
            kern = [
                (rows, self.bank.split_spectra(order, B, self.n_max, self.fft), self.hist)
                for order, rows in zip(self.orders, self._rows, strict=True)
            ]
            self.fft.add_halves(self.src[:, a:b], kern, b, c)
            return
        convs = [
            (rows, self.bank.spectrum(order, B, self.n_max, self.fft), self.hist)
            for order, rows in zip(self.orders, self._rows, strict=True)
        ]
        self.fft.add_convolutions(self.src[:, a:b], 2 * B, convs, b, c, B)

    def advance(self, n_stop: int, fill: Fill | None = None) -> int:
        """Compute steps up to ``n_stop`` (at most to the end of the current leaf); return the last index.

        With an indicator set, the kernel stops at the first step where it fires; that step is
        computed (``self.n`` points at it) and can be rolled back with :meth:`rollback`.
        """
        n_stop = min(int(n_stop), self.n_max)
        if self.n + self.leaf > self.cap:
            self.reserve(self.n + self.leaf)
        if not self._started:
            self._startup(fill)
            if self.n >= n_stop:
                return self.n
        if self.n >= n_stop:
            return self.n
        n_next = self.n + 1
        L = self.leaf
        i = (n_next - 1) // L
        if i > self._pushed:
            self._push(i)
        n_local = 1 + i * L
        end = min(n_local + L, n_stop + 1)
        if fill is not None:
            fill(self, n_next, end)
        self._ensure_start(end)
        ind = self._indicator
        row, state = (ind.row, ind.state) if ind is not None else (_no_row(self.d), _NO_STATE)
        k = kernels.cq_leaf(
            n_next,
            end,
            n_local,
            self.wr,
            self.wrow,
            self.hist,
            self.src,
            self.c0,
            self.c1,
            self.t0,
            self.h,
            self.bu,
            self.A,
            self.Minv,
            self.ha,
            self.x,
            self.near,
            self.vsrc,
            self.use_near,
            row,
            self.ind_off,
            state,
            self.start_exp,
            *self._start_powers(n_next, end),
            self.start_coef,
        )
        last = k if k < end else end - 1
        self.solved += last - self.n
        self.n = last
        return last

    def can_roll_back(self, k: int) -> bool:
        """Whether steps ``>= k`` can be forgotten: ``k`` is after the start-up block and its leaf
        is not pushed yet (the blocks of a leaf are pushed when the next leaf's first step runs)."""
        return not (self.m and k <= self.m) and (k - 1) // self.leaf >= self._pushed

    def rollback(self, k: int) -> None:
        """Forget steps ``>= k`` (they must lie in the current, not yet pushed leaf)."""
        if k <= self.m and self.m:
            raise SolverError("cannot roll back into the start-up block")
        if (k - 1) // self.leaf < self._pushed:
            raise SolverError("cannot roll back past a pushed leaf")
        self.n = k - 1

    # ------------------------------------------------------------------ events with memory
    def physical_f(self, n: int) -> NDArray[np.float64]:
        """``f_n = A x_n + b_n``: the stored source without the virtual history samples of events and
        the virtual starting source."""
        if n == 0:
            return self.f0.copy()
        return self.src[:, n] - (self.vsrc[n] if self.use_near else 0.0) - self._virtual(np.array([n]))[:, 0]

    def _ensure_near(self) -> None:
        if not self.use_near:
            self.near = np.zeros((self.cap + 1, self.d))
            self.vsrc = np.zeros((self.cap + 1, self.d))
            self.use_near = True

    def _moments(
        self, t: NDArray[np.float64], starts: NDArray[np.float64], ends: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``(2, P, M, d)``: for each piece ``p`` from ``a = starts[p]`` to ``b = ends[p]``, the
        integrals ``(1/Γ(α)) ∫ (t - s)^{α-1} ds`` and ``(1/Γ(α)) ∫ (t - s)^{α-1} (s - a)/(b - a) ds``
        at the ``M`` times ``t >= b`` (zero for a piece shorter than ``1e-14``), all pieces in one
        set of numpy calls; times in steps (``h = 1``: multiply by ``h^α`` for seconds).  A linear
        ``L_p`` from ``fl`` to ``fr`` integrates to ``fl · first + (fr - fl) · second``."""
        if self._inv_gamma is None:
            from scipy.special import gamma

            self._inv_gamma = 1.0 / gamma(self.alpha)
        out = np.zeros((2, starts.size, t.size, self.d))
        used = np.nonzero(ends - starts > 1e-14)[0]
        if not used.size:
            return out
        # (pieces, times, states)
        a = starts[used][:, None, None]
        width = ends[used][:, None, None] - a
        al = self.alpha[None, None, :]
        ta = t[None, :, None] - a
        r = np.minimum(width / ta, 1.0)
        with np.errstate(divide="ignore"):
            lg = np.log1p(-r)  # -inf at t = b: (1 - r)^α = 0
        e_a = -np.expm1(al * lg)  # 1 - (1 - r)^α
        e_a1 = -np.expm1((al + 1) * lg)
        out[0, used] = ta**al * e_a / al
        out[1, used] = ta ** (al + 1) * (e_a / al - e_a1 / (al + 1)) / width
        out *= self._inv_gamma
        return out

    def _split_moments(self, k: int, taus: list[float], n_times: int) -> NDArray[np.float64]:
        """:meth:`_moments` (in seconds) of step ``k``'s pieces split at ``taus`` and of the plain step
        (the last piece), at ``t_k`` and the ``n_times - 1`` steps after it.

        They depend on the events' places in the step, not on ``k``: an event within ``1e-9`` of a
        step from ``t_k`` sits on it (as :meth:`frachybrid.hybrid.flows.CQKeepFlow.event` decides),
        and the moments of recent placements are kept (a sampled loop with ``Ts`` a multiple of
        ``dt`` reuses one set for every sample).  Made in steps from ``t_{k-1}``, they carry no
        rounding of the absolute times (at ``t = 60 s`` and ``h = 2.5 ms`` that was 3e-12 of each)."""
        t_prev = self.t0 + (k - 1) * self.h
        # an event on the step's left end (moved there from the previous step's right end, see
        # CQKeepFlow.event) may lie before it by the times' rounding
        theta = [min(1.0, max(0.0, (tau - t_prev) / self.h)) for tau in taus]
        key = tuple(1.0 if abs(x - 1.0) <= 1e-9 else x for x in theta)
        mom = self._moment_cache.get(key)
        if mom is None:  # at t_k and the 2 NEAR steps after it (fewer are used at the horizon)
            knots = np.array([0.0, *key, 1.0])
            starts = np.append(knots[:-1], 0.0)
            ends = np.append(knots[1:], 1.0)
            mom = self._moments(np.arange(1.0, 2.0 * NEAR + 2.0), starts, ends) * self.ha
            while self._moment_cache and len(self._moment_cache) >= MOMENTS_KEPT:
                self._moment_cache.pop(next(iter(self._moment_cache)))  # the oldest placement
            if MOMENTS_KEPT:
                self._moment_cache[key] = mom
        return mom[:, :, :n_times]

    @staticmethod
    def _pieces(
        moments: NDArray[np.float64], fl: list[NDArray[np.float64]], fr: list[NDArray[np.float64]]
    ) -> NDArray[np.float64]:
        """``Σ_p`` of the integrals of the linear ``L_p`` from ``fl[p]`` to ``fr[p]`` (``(M, d)``),
        from :meth:`_moments` of those pieces."""
        lo = np.asarray(fl)[:, None, :]
        return np.asarray(np.sum(lo * moments[0] + (np.asarray(fr)[:, None, :] - lo) * moments[1], axis=0))

    def apply_events(self, k: int, events: list[EventPiece], fill: Fill) -> None:
        """Apply events located inside step ``(t_{k-1}, t_k]`` and solve step ``k`` again with memory kept.

        ``self.n`` must be ``>= k - 1`` with step ``k`` rolled back or never computed; afterwards
        ``self.n == k``.  The dynamics after the events must already be set (:meth:`set_dynamics`).
        """
        if not events:
            return
        self.n = k - 1
        for ev in events:
            self.c0 = self.c0 + ev.jump
        fill(self, k, k + 1)
        if not self.method.product_integration:
            # first-order methods: the jump enters T, the step is solved again as usual
            self._solve_step(k, np.zeros(self.d), np.zeros(self.d))
            return
        self.reserve(k + 2 * NEAR + 2)
        self._ensure_near()
        f_prev = self.physical_f(k - 1)
        left = [f_prev] + [ev.f_plus for ev in events]
        right_known = [ev.f_minus for ev in events]
        last = min(k + 2 * NEAR, self.n_max)
        m = np.arange(k + 1, last + 1)
        mom = self._split_moments(k, [ev.tau for ev in events], last - k + 1)
        # the correction (split pieces minus the plain step: the plain piece enters with its
        # values negated); at t_k, the part independent of f_k and the coefficient of f_k
        zero = np.zeros(self.d)
        fl = [*left, -f_prev]
        base = self._pieces(mom[:, :, :1], fl, [*right_known, zero, zero])[0]
        coef = mom[1, -2, 0] - mom[1, -1, 0]  # the last piece's and the step's ramp ending at f_k
        f_k = self._solve_step(k, base, coef)
        # later steps: exact near field, then two virtual history samples for the far field
        if last <= k:
            return
        C = self._pieces(mom[:, :, 1:], fl, [*right_known, f_k, -f_k])
        v_k = np.zeros(self.d)
        v_k1 = np.zeros(self.d)
        if k + 2 * NEAR <= self.n_max:
            P = NEAR
            wP = self.weight_rows([P, P - 1, 2 * P, 2 * P - 1])
            for i in range(self.d):
                v_k[i], v_k1[i] = _two_samples(
                    self.ha[i] * wP[i, 0],
                    self.ha[i] * wP[i, 1],
                    self.ha[i] * wP[i, 2],
                    self.ha[i] * wP[i, 3],
                    float(C[P - 1, i]),
                    float(C[2 * P - 1, i]),
                )
            near_end = min(k + P, self.n_max + 1)
        else:
            near_end = last + 1
        lags = m - k
        virtual = self.ha[None, :] * (
            self.weight_rows(lags).T * v_k[None, :]
            + np.where(lags[:, None] >= 2, self.weight_rows(np.maximum(lags - 1, 0)).T, 0.0) * v_k1[None, :]
        )
        sel = m < near_end
        self.near[m[sel]] += C[sel] - virtual[sel]
        self.src[:, k] += v_k
        self.vsrc[k] += v_k
        if k + 1 <= self.n_max:
            self.vsrc[k + 1] += v_k1

    def _singular_step(self) -> SolverError:
        return SolverError(
            f"the implicit step's matrix I - h^alpha w_0 A is singular at h={self.h!r} "
            "(h^alpha w_0 times an eigenvalue of A is 1); choose another dt"
        )

    def _solve_step(
        self, k: int, base: NDArray[np.float64], coef: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Solve step ``k`` with an extra ``base + coef ⊙ f_k`` in the right-hand side; return ``f_k``."""
        i0 = ((k - 1) // self.leaf) * self.leaf + 1
        self._push((k - 1) // self.leaf)
        local = (
            np.einsum("ij,ij->i", self.weight_rows(k - np.arange(i0, k)), self.src[:, i0:k])
            if k > i0
            else 0.0
        )
        self._ensure_start(k + 1)
        H = self.hist[:, k] + local
        tk = float(self.time(k))
        near = self.near[k] if self.use_near else 0.0
        v_k = self._virtual(np.array([k]))[:, 0]
        rhs = self.c0 + self.c1 * tk + self.ha * (H + self.w0 * (self.bu[k] + v_k)) + near + base
        rhs = rhs + coef * self.bu[k]
        G = self.ha * self.w0 + coef
        # one state: what LAPACK's solve computes, without its call (a singular matrix still raises)
        m = 1.0 - float(G[0]) * float(self.A[0, 0]) if self.d == 1 else 0.0
        if m != 0.0:
            xk = rhs / m
        else:
            try:
                xk = np.linalg.solve(np.eye(self.d) - G[:, None] * self.A, rhs)
            except np.linalg.LinAlgError:
                raise self._singular_step() from None
        self.x[k] = xk
        f_k = self.A @ xk + self.bu[k]
        self.src[:, k] = f_k + v_k + (self.vsrc[k] if self.use_near else 0.0)
        self.n = k
        self.solved += 1
        return np.asarray(f_k)


_NO_STATE = np.zeros(layout.IND_SIZE)
_NO_OFFSETS = np.zeros(1)
_NO_ROWS: dict[int, NDArray[np.float64]] = {}


def _no_row(d: int) -> NDArray[np.float64]:
    row = _NO_ROWS.get(d)
    if row is None:
        row = _NO_ROWS[d] = np.zeros(d)
    return row


def _two_samples(m00: float, m01: float, m10: float, m11: float, c0: float, c1: float) -> tuple[float, float]:
    """The two virtual history samples ``(v_k, v_k1)`` with ``[[m00, m01], [m10, m11]] v = c``: Cramer's
    rule when the matrix is well conditioned (a 2x2 solve in Python, 20 µs less per event than
    ``lstsq``), else the least-squares solution with ``rcond = 1e-10`` (for α = 1 the kernel is
    constant, the matrix singular, and one sample suffices).  An exactly singular matrix (α = 1:
    all four entries equal) is rank one, whose pseudo-inverse is ``M^T / ||M||_F^2``: the
    least-squares solution without the call (30 µs per event of every integer-order state)."""
    det = m00 * m11 - m01 * m10
    scale = max(abs(m00), abs(m01), abs(m10), abs(m11))
    if abs(det) > 1e-8 * scale * scale:
        return (c0 * m11 - m01 * c1) / det, (m00 * c1 - m10 * c0) / det
    if det == 0.0:
        n2 = m00 * m00 + m01 * m01 + m10 * m10 + m11 * m11
        if n2 == 0.0:
            return 0.0, 0.0
        return (m00 * c0 + m10 * c1) / n2, (m01 * c0 + m11 * c1) / n2
    sol = np.linalg.lstsq(np.array([[m00, m01], [m10, m11]]), np.array([c0, c1]), rcond=1e-10)[0]
    return float(sol[0]), float(sol[1])


#: Rows of powers of ``n`` made per numpy call for the start-up terms and the virtual source.
POWER_ROWS = 1 << 13
_NO_POWERS = np.zeros((0, 1))


def _powers(expo: NDArray[np.float64], lo: int, hi: int) -> NDArray[np.float64]:
    """``n^e`` for each exponent ``e`` (rows) and ``lo <= n < hi`` (columns; ``0^e = 0`` for ``e > 0``
    and ``0^0 = 1``), by numpy's vectorised power (within 0.66 ulp, see
    :func:`frachybrid.timesim.weights._powers`)."""
    n = np.arange(lo, hi, dtype=np.float64)
    return np.power(n[None, :], np.asarray(expo, dtype=np.float64)[:, None])


def virtual_start(
    alpha: NDArray[np.float64],
    orders: list[float],
    data: list[StartingData],
    coef: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Lubich's starting weights of every row after the start-up block, as a virtual source.

    With ``c = coefficients(f_1..f_m)`` (``coef``, ``(d, q)``) the correction of row ``n`` is
    ``Σ_γ c_γ R_γ[n]``, where
    ``R_γ[n] = Γ(γ+1)/Γ(γ+α+1) n^{γ+α} - Σ_{j<=n} w_{n-j} j^γ`` for each exponent ``γ > 0`` the
    base rule does not integrate exactly (units ``h = 1``).  Its convolution part is the history
    sum of ``v_j = -Σ_γ c_γ j^γ``: adding ``v_j`` to every source ``f_j`` lets the history carry
    it (the same sum, with the blocks' local rounding instead of one convolution over the horizon),
    and the exact part is a power of ``n`` added to each history sum.  So no residual is computed
    beyond the start-up block, the same correction in exact arithmetic.

    Returns ``(exponents (q,), source coefficients (d, q), exact exponents (orders, q), exact
    coefficients (d, q))``: ``v_n = coef · n^exponents`` and the exact part of state ``i`` is
    ``Σ_k e_coef[i, k] n^{e_exp[o_i, k]}``.
    """
    exps = np.array(data[0].exponents if data else (), dtype=float)  # the same for every order
    if not exps.size:
        return exps, np.zeros((alpha.size, 0)), np.zeros((len(orders), 0)), np.zeros((alpha.size, 0))
    c = np.asarray(coef, dtype=float).reshape(alpha.size, exps.size)
    exact = np.array([_exact_ratios(float(a), tuple(exps.tolist())) for a in alpha])
    e_exp = exps[None, :] + np.asarray(orders, dtype=float)[:, None]
    return exps, -c, e_exp, c * exact


@lru_cache(maxsize=256)
def _exact_ratios(alpha: float, exps: tuple[float, ...]) -> tuple[float, ...]:
    """``Γ(γ+1)/Γ(γ+α+1)`` for each exponent ``γ`` (cached: every new segment asks again)."""
    from scipy.special import gamma

    g = np.asarray(exps)
    return tuple((gamma(g + 1) / gamma(g + alpha + 1)).tolist())
