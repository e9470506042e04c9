"""FFT back-ends of the history convolutions: ``scipy.fft`` always, FFTW when pyFFTW is installed.

The time-stepping schemes spend most of their time in real FFTs (the nested history blocks of
:mod:`frachybrid.timesim.history`, the nonlinear solver's blocks and the starting weights).  Two
back-ends compute them:

``"scipy"``
    ``scipy.fft`` (pocketfft); :func:`threads` workers for transforms of :data:`SCIPY_THREADS_FROM`
    points or more in all rows (pocketfft parallelises over rows only).
``"fftw"``
    FFTW through pyFFTW (``pip install "frachybrid[fftw]"``), plans made with ``FFTW_ESTIMATE``
    (:data:`PLANNER`; measured plans gained nothing on these transforms),
    in place on one aligned buffer per thread and shape (kept up to :data:`PLAN_CACHE_POINTS`
    points and :data:`PLAN_CACHE_BYTES` per thread); :func:`threads` threads for transforms of
    :data:`FFTW_THREADS_FROM` points or more in all rows.  Its 1-D transforms are
    SIMD-vectorised and measured 2.5-4x faster than pocketfft on the 2-core benchmark machine
    (``python benchmarks/large_n.py``), and two threads 1.5-1.9x faster than one from 2^15 points
    (single rows and batches alike).  FFTW is GPL-licensed, hence an optional extra.

Threads
-------
:func:`threads` is the number of threads a large transform may use.  The first of these that is
set decides: :func:`use`'s ``threads`` in this thread; :func:`set_threads` (``fh.set_threads``)
for the process; the environment variable ``FRACHYBRID_FFT_THREADS``; ``OMP_NUM_THREADS``.
Otherwise one thread (:data:`DEFAULT_THREADS`): on a quiet 2-core machine a second thread gained
at most 3 % on a 10^6-step run, and with the other core busy it made the same run 4x slower
(FFTW's threads wait for each other; ``python benchmarks/threads.py`` measures both in one run).
A count above 1 is held, when threadpoolctl is imported, to an OpenMP limit below the core
count (inside ``with threadpool_limits(1):``, one thread; a runtime's default of one thread per
core is no limit).  The threads are the FFT library's own, started for the transform and done
when it returns; nothing else in the process changes.  Results do not depend on the number
beyond rounding (≈ 1e-16 relative).  Parallel sweeps run their cases with one thread each
(:func:`frachybrid.sweep`: one worker per core).

Both compute the same sums; results differ at the rounding level (≈ 1e-16 relative), which the
tests check.  The default ``"auto"`` uses FFTW when pyFFTW imports and scipy otherwise; set the
environment variable ``FRACHYBRID_FFT`` to ``scipy``, ``fftw`` or ``auto``, or choose for a block
of code (this thread only) with :func:`use`:

>>> from frachybrid.timesim import fft
>>> with fft.use("scipy", threads=1):
...     fft.backend().name, fft.threads()
('scipy', 1)
"""

from __future__ import annotations

import os
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from functools import lru_cache
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import ModelError

sp_fft = lazy_module("scipy.fft")

__all__ = [
    "BACKENDS",
    "PLAN_CACHE_BYTES",
    "PLAN_CACHE_POINTS",
    "Backend",
    "Halves",
    "Kernel",
    "Summed",
    "add_range_in_pieces",
    "backend",
    "both",
    "get_backend",
    "in_pieces",
    "piece_window",
    "range_pieces",
    "scope",
    "set_threads",
    "threadpool_controller",
    "threads",
    "use",
]

#: Names accepted by :func:`get_backend`, :func:`use` and ``FRACHYBRID_FFT``.
BACKENDS = ("auto", "scipy", "fftw")
#: FFTW plans (and their buffers) of at most this many points in all rows are kept for reuse, at
#: most :data:`PLAN_CACHE_SIZE` of them and :data:`PLAN_CACHE_BYTES` of buffers per thread (the
#: least recently used go first); longer transforms plan and allocate each time (see :func:`scope`).
PLAN_CACHE_POINTS = 1 << 21
PLAN_CACHE_SIZE = 64
PLAN_CACHE_BYTES = 96 * 2**20
#: Buffers above :data:`PLAN_CACHE_POINTS` points a :func:`scope` keeps (the most recent ones).
SCOPE_KEEPS = 1
#: scipy transforms of at least this many points in all rows run on :func:`threads` workers
#: (measured 1.9x for 20 rows of 2^16 points; pocketfft gains nothing on a single row).
SCIPY_THREADS_FROM = 1 << 20
#: FFTW transforms of at least this many points in all rows run on :func:`threads` threads
#: (measured: 2^15 points 1.6x, 2^18 1.9x; below 2^13 two threads are slower than one).
FFTW_THREADS_FROM = 1 << 15
#: FFTW's planner effort for the transforms of the schemes.  ``FFTW_MEASURE`` (plans timed on this
#: machine, kept as wisdom) made the in-place transforms of a 10^6-step run no faster (0.133 against
#: 0.134 s, interleaved in one process) and cost 31 s of planning the first time; its gain is on
#: out-of-place transforms of one long row (2.6x at 2^21 points), which the schemes do not make
#: (``python benchmarks/large_n.py --measure`` measures both).
PLANNER = "FFTW_ESTIMATE"
#: Threads a transform uses unless told otherwise (see :func:`threads`).
DEFAULT_THREADS = 1
#: scipy back-end: convolutions of at least this many points are made as two halves on two threads
#: (:meth:`Backend.add_halves`), since pocketfft does not parallelise a single row
#: (measured per block of 2^16 / 2^18 / 2^20 / 2^22 sources: 1.46 / 1.51 / 1.71 / 1.90x faster on
#: two threads; 2^15 sources: 0.64x, the threads cost more than they save).  From 2^17 points the
#: whole runs were no faster and a 10^7-step run's peak grew by 5 bytes per step (two threads'
#: transient arrays), hence 2^18.
SPLIT_FROM = 1 << 18
#: Ranges whose single transform would have at least this many points, and whose sources are at
#: least twice as many as their targets, are summed in pieces (:func:`in_pieces`).
PIECES_FROM = 1 << 20

#: ``(rows, spectrum, out)``: add the convolution with ``spectrum`` into ``out[rows]`` (``rows`` None:
#: every row of the source, in order).
Kernel = tuple[NDArray[np.int64] | None, NDArray[np.complex128], NDArray[np.float64]]
#: ``(rows, spectrum of piece p, out)``: see :meth:`Backend.add_sum`.
Summed = tuple[NDArray[np.int64] | None, Callable[[int], NDArray[np.complex128]], NDArray[np.float64]]
#: ``(rows, spectrum of the weight window from lag i B/2, out)``: see :meth:`Backend.add_halves`.
Halves = tuple[NDArray[np.int64] | None, Callable[[int], NDArray[np.complex128]], NDArray[np.float64]]


class Backend(Protocol):
    """What the schemes need from an FFT library."""

    name: str

    def spectrum(self, w: NDArray[np.float64], n: int) -> NDArray[np.complex128]:
        """``rfft(w, n) / n`` as a new array (``w`` zero-padded or cut to ``n`` points): a kernel's
        spectrum with the inverse transform's ``1/n`` folded in (exactly, when ``n`` is a power of
        two, so the convolutions are those of a normalised inverse to the last bit)."""
        ...

    def add_convolutions(
        self, x: NDArray[np.float64], n: int, kernels: Sequence[Kernel], lo: int, hi: int, shift: int
    ) -> None:
        """``out[rows, lo:hi] += n irfft(rfft(x, n) * spectrum, n)[:, shift : shift + hi - lo]``
        (the unnormalised inverse) for each kernel ``(rows, spectrum, out)`` whose spectrum comes
        from :meth:`spectrum`; ``x`` is ``(d, m)`` with ``m <= n``."""
        ...

    def add_sum(
        self,
        pieces: Sequence[NDArray[np.float64]],
        n: int,
        kernels: Sequence[Summed],
        lo: int,
        hi: int,
        shift: int,
    ) -> None:
        """``out[rows, lo:hi] += n irfft(Σ_p rfft(pieces[p], n) spectrum(p), n)[:, shift : shift + hi - lo]``
        for each kernel ``(rows, spectrum, out)``, ``spectrum(p)`` giving piece ``p``'s spectrum (made
        when needed: one piece's spectra and transform are alive at a time)."""
        ...

    def splits(self, n: int) -> bool:
        """Whether a block convolution of ``n`` points is better made as two halves (:meth:`add_halves`)."""
        ...

    def add_halves(self, x: NDArray[np.float64], kernels: Sequence[Halves], b: int, c: int) -> None:
        """The convolutions of a block ``x`` (``(d, B)``, the sources just before row ``b``) into
        ``out[rows, b:c]`` (``c <= b + B``) made of its two halves; ``kernels``: ``(rows, spectrum,
        out)``, ``spectrum(i)`` giving the spectrum of the weight window from lag ``i h`` (``i`` = 0,
        1, 2; ``h = B/2``).

        The first half reaches the first ``h`` rows at lags ``h+1..B+h-1`` and the next ``h`` at
        ``B+1..2B-1``, the second half at ``1..B-1`` and ``h+1..B+h-1``: four convolutions of ``B``
        points with the windows from lags ``h``, ``B``, ``0`` and ``h``, summed in pairs before the
        inverse transforms, each half of the rows at ``h`` in its convolution."""
        ...


def _accumulate(
    out: NDArray[np.float64], rows: NDArray[np.int64] | None, lo: int, hi: int, part: NDArray[np.float64]
) -> None:
    """``out[rows, lo:hi] += part`` (``rows`` None: every row)."""
    if rows is None:
        out[:, lo:hi] += part
    else:
        out[rows, lo:hi] += part


class ScipyFFT:
    """``scipy.fft`` (pocketfft)."""

    name = "scipy"

    @staticmethod
    def _workers(points: int) -> int:
        return threads() if points >= SCIPY_THREADS_FROM else 1

    def spectrum(self, w: NDArray[np.float64], n: int) -> NDArray[np.complex128]:
        return np.asarray(sp_fft.rfft(w[:n], n, norm="forward", workers=self._workers(n)))

    def add_convolutions(
        self, x: NDArray[np.float64], n: int, kernels: Sequence[Kernel], lo: int, hi: int, shift: int
    ) -> None:
        workers = self._workers(x.shape[0] * n)
        fs = sp_fft.rfft(x, n, axis=1, workers=workers)
        last = len(kernels) - 1
        for k, (rows, spec, out) in enumerate(kernels):
            if rows is None:
                prod = fs * spec if k < last else np.multiply(fs, spec, out=fs)
            else:
                prod = fs[rows] * spec
            conv = sp_fft.irfft(prod, n, axis=1, norm="forward", workers=workers, overwrite_x=True)
            _accumulate(out, rows, lo, hi, conv[:, shift : shift + hi - lo])

    def add_sum(
        self,
        pieces: Sequence[NDArray[np.float64]],
        n: int,
        kernels: Sequence[Summed],
        lo: int,
        hi: int,
        shift: int,
    ) -> None:
        # one piece at a time: run on two threads, the pieces' transforms and products held the
        # largest transient arrays of a 10^7-step run twice (measured 77 against 61 bytes per step)
        accs = _sum_products(pieces, kernels, lambda piece: sp_fft.rfft(piece, n, axis=1))
        for (rows, _, out), acc in zip(kernels, accs, strict=True):
            conv = sp_fft.irfft(acc, n, axis=1, norm="forward", overwrite_x=True)
            _accumulate(out, rows, lo, hi, conv[:, shift : shift + hi - lo])

    def splits(self, n: int) -> bool:
        return n >= SPLIT_FROM and threads() >= 2

    def add_halves(self, x: NDArray[np.float64], kernels: Sequence[Halves], b: int, c: int) -> None:
        B = x.shape[1]
        h, mid = B // 2, min(c, b + B // 2)
        X1, X2 = both(lambda: sp_fft.rfft(x[:, :h], B, axis=1), lambda: sp_fft.rfft(x[:, h:], B, axis=1))
        # each spectrum made when needed and dropped after use, the last product in place: at most
        # five arrays of a half's spectrum alive, one more than the unsplit transform
        jobs: list[tuple[Any, NDArray[np.complex128], NDArray[np.float64], int, int]] = []
        for k, (rows, spectrum, out) in enumerate(kernels):
            x1 = X1 if rows is None else X1[rows]
            x2 = X2 if rows is None else X2[rows]
            kb = spectrum(1)
            if c > mid:  # the second half of the rows: lags B+1.. from the first half, h+1.. from the second
                y2 = x1 * spectrum(2)
                y2 += x2 * kb
                jobs.append((rows, y2, out, mid, c))
            if rows is None and k == len(kernels) - 1:
                y1 = np.multiply(x1, kb, out=x1)
                del kb
                y1 += np.multiply(x2, spectrum(0), out=x2)
            else:
                y1 = x1 * kb
                y1 += x2 * spectrum(0)
            jobs.append((rows, y1, out, b, mid))
        del X1, X2, x1, x2

        def run(ks: range) -> None:
            for k in ks:
                rows, y, out, lo, hi = jobs[k]
                conv = sp_fft.irfft(y, B, axis=1, norm="forward", overwrite_x=True)
                _accumulate(out, rows, lo, hi, conv[:, h : h + hi - lo])

        both(lambda: run(range(0, len(jobs), 2)), lambda: run(range(1, len(jobs), 2)))


def _sum_products(
    pieces: Sequence[NDArray[np.float64]],
    kernels: Sequence[Summed],
    transform: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
) -> list[NDArray[np.complex128]]:
    """``Σ_p transform(pieces[p])[rows] spectrum(p)`` for each kernel ``(rows, spectrum, out)``, one
    piece at a time (each piece's spectra are made before its transform, which may reuse the buffer
    they were made in)."""
    accs: list[Any] = [None] * len(kernels)
    for p, piece in enumerate(pieces):
        specs: list[Any] = [spectrum(p) for _, spectrum, _ in kernels]
        X = transform(piece)
        for i, (rows, _, _) in enumerate(kernels):
            term = (X if rows is None else X[rows]) * specs[i]
            specs[i] = None  # freed as soon as used
            if accs[i] is None:
                accs[i] = term
            else:
                accs[i] += term
            del term
        # freed before the next piece's are made (a reference kept to the end of the iteration cost
        # a 10^7-step run 5.6 bytes per step at its peak)
        del specs, X
    return accs


def both(first: Callable[[], Any], second: Callable[[], Any]) -> tuple[Any, Any]:
    """``(first(), second())``, the first on a thread of its own while this one runs the second
    (numpy and pocketfft release the GIL on long arrays); an exception of either is raised here."""
    box: list[Any] = [None, None]

    def target() -> None:
        try:
            box[0] = first()
        except BaseException as exc:  # re-raised in the calling thread
            box[1] = exc

    helper = threading.Thread(target=target, name="frachybrid-fft", daemon=True)
    helper.start()
    try:
        out2 = second()
    finally:
        helper.join()
    if box[1] is not None:
        raise box[1]
    return box[0], out2


def range_pieces(a: int, b: int, lo: int, hi: int) -> tuple[int, int, int]:
    """``(m, k, n)``: the sources ``a <= j < b`` into rows ``lo <= r < hi`` as ``k`` pieces of ``m``
    sources (the last may be shorter), each a convolution of ``n >= m + (hi - lo) - 1`` points.

    The pieces are about as long as the targets (at most eight of them): a long block whose
    targets are cut by the horizon makes transforms of about twice the targets, not of the whole
    block (at 10^7 steps the last block's single transform of 10^7 points held 330 MB with its
    spectrum and FFTW's plans).  Piece ``p`` covers ``a + p m <= j < min(b, a + (p + 1) m)``; its
    weight window starts at lag ``lo - a - (p + 1) m + 1`` (:func:`piece_window`), and every piece's
    targets sit at ``m - 1`` in its convolution.
    """
    T = hi - lo
    m = max(T, -(-(b - a) // 8))
    k = -(-(b - a) // m)
    return m, k, int(sp_fft.next_fast_len(m + T - 1, real=True))


def in_pieces(a: int, b: int, lo: int, hi: int) -> bool:
    """Whether the sources ``a <= j < b`` into rows ``lo <= r < hi`` are summed in pieces
    (:func:`add_range_in_pieces`): their single transform would have :data:`PIECES_FROM` points or
    more, and the sources are at least twice as many as the targets."""
    return int(sp_fft.next_fast_len(hi - a, real=True)) >= PIECES_FROM and b - a >= 2 * (hi - lo)


def add_range_in_pieces(
    be: Backend,
    src: NDArray[np.float64],
    a: int,
    b: int,
    lo: int,
    hi: int,
    weights: Sequence[tuple[NDArray[np.int64] | None, NDArray[np.float64], NDArray[np.float64]]],
) -> None:
    """``out[rows, r] += Σ_{a <= j < b} w[r - j] src[:, j]`` for ``lo <= r < hi`` and each
    ``(rows, w, out)`` of ``weights`` (``w`` the lags from 0), in pieces (:func:`range_pieces`,
    :meth:`Backend.add_sum`)."""
    m, k, n = range_pieces(a, b, lo, hi)
    pieces = [src[:, a + p * m : min(b, a + (p + 1) * m)] for p in range(k)]

    def spectra(w: NDArray[np.float64]) -> Callable[[int], NDArray[np.complex128]]:
        return lambda p: be.spectrum(piece_window(w, a, m, p, lo, hi), n)

    be.add_sum(pieces, n, [(rows, spectra(w), out) for rows, w, out in weights], lo, hi, m - 1)


def piece_window(w: NDArray[np.float64], a: int, m: int, p: int, lo: int, hi: int) -> NDArray[np.float64]:
    """The lags piece ``p`` of :func:`range_pieces` needs, ``m + (hi - lo) - 1`` of them from lag
    ``lo - a - (p + 1) m + 1`` (zeros before lag 0: they meet only the zeros that pad a short last
    piece)."""
    first = lo - a - (p + 1) * m + 1
    span = m + (hi - lo) - 1
    if first >= 0:
        return w[first : first + span]
    return np.concatenate((np.zeros(-first), w[: span + first]))


class _InPlace:
    """An aligned ``(d, n//2 + 1)`` complex buffer with in-place r2c and c2r plans over it.

    The real view holds ``n`` points per row (row stride ``n + 2`` reals): one buffer per shape
    carries the input, the spectrum and the output, so a transform of ``n`` points costs ``8 n``
    bytes per row and no more.
    """

    def __init__(self, pyfftw: Any, d: int, n: int, threads: int = 1) -> None:
        self.buf = pyfftw.empty_aligned((d, n // 2 + 1), dtype="complex128")
        self.real = self.buf.view(np.float64)
        data = self.real[:, :n]
        self.forward = pyfftw.FFTW(data, self.buf, axes=(1,), flags=(PLANNER,), threads=threads)
        self.inverse = pyfftw.FFTW(
            self.buf,
            data,
            axes=(1,),
            direction="FFTW_BACKWARD",
            flags=(PLANNER, "FFTW_DESTROY_INPUT"),
            threads=threads,
        )

    def load(self, x: NDArray[np.float64]) -> NDArray[np.complex128]:
        """``rfft`` of ``x`` (rows zero-padded to ``n``) into the buffer; returns the buffer."""
        m = x.shape[1]
        self.real[:, :m] = x
        self.real[:, m:] = 0.0
        self.forward.execute()
        return np.asarray(self.buf)


class FFTWBackend:
    """FFTW through pyFFTW: in-place planned transforms on aligned buffers, kept per thread and shape.

    FFTW's inverse is unnormalised, like the protocol's: the ``1/n`` is in the spectra.
    """

    name = "fftw"

    def __init__(self) -> None:
        import pyfftw

        self._pyfftw = pyfftw
        self._local = threading.local()

    def _buffer(self, d: int, n: int, tag: str = "") -> _InPlace:
        k = threads() if d * n >= FFTW_THREADS_FROM else 1
        if d * n > PLAN_CACHE_POINTS:
            kept = getattr(_SCOPE, "large", None)
            if kept is None:  # outside a scope: a buffer for this transform only
                return _InPlace(self._pyfftw, d, n, k)
            key = (tag, d, n, k)
            plan = kept.pop(key, None)
            if plan is None:
                while len(kept) >= SCOPE_KEEPS:  # the oldest is freed before the next is made
                    kept.pop(next(iter(kept)))
                plan = _InPlace(self._pyfftw, d, n, k)
            kept[key] = plan  # now the most recent
            return plan
        cache = getattr(self._local, "plans", None)
        if cache is None:
            cache = self._local.plans = OrderedDict()
        key = (tag, d, n, k)
        plan = cache.get(key)
        if plan is None:
            plan = cache[key] = _InPlace(self._pyfftw, d, n, k)
            held = sum(p.buf.nbytes for p in cache.values())
            while len(cache) > 1 and (len(cache) > PLAN_CACHE_SIZE or held > PLAN_CACHE_BYTES):
                _, old = cache.popitem(last=False)
                held -= old.buf.nbytes
        else:
            cache.move_to_end(key)
        return plan

    def spectrum(self, w: NDArray[np.float64], n: int) -> NDArray[np.complex128]:
        return np.multiply(self._buffer(1, n).load(w[None, :n])[0], 1.0 / n)

    def add_convolutions(
        self, x: NDArray[np.float64], n: int, kernels: Sequence[Kernel], lo: int, hi: int, shift: int
    ) -> None:
        main = self._buffer(x.shape[0], n)
        fs = main.load(x[:, :n])
        if len(kernels) == 1 and kernels[0][0] is None:  # one product, in place
            _, spec, out = kernels[0]
            np.multiply(fs, spec, out=fs)
            main.inverse.execute()
            _accumulate(out, None, lo, hi, main.real[:, shift : shift + hi - lo])
            return
        # several products (the orders' row groups, the predictor and corrector sums): one batched
        # inverse over all their rows, which FFTW runs on threads() threads from FFTW_THREADS_FROM
        # points (measured 1.6-1.9x for two rows of 2^14-2^16 points)
        sizes = [fs.shape[0] if rows is None else rows.size for rows, _, _ in kernels]
        work = self._buffer(sum(sizes), n, "batch")
        r = 0
        for (rows, spec, _), size in zip(kernels, sizes, strict=True):
            np.multiply(fs if rows is None else fs[rows], spec, out=work.buf[r : r + size])
            r += size
        work.inverse.execute()
        r = 0
        for (rows, _, out), size in zip(kernels, sizes, strict=True):
            _accumulate(out, rows, lo, hi, work.real[r : r + size, shift : shift + hi - lo])
            r += size

    def add_sum(
        self,
        pieces: Sequence[NDArray[np.float64]],
        n: int,
        kernels: Sequence[Summed],
        lo: int,
        hi: int,
        shift: int,
    ) -> None:
        d = pieces[0].shape[0]
        accs = _sum_products(pieces, kernels, lambda piece: self._buffer(d, n).load(piece))
        for (rows, _, out), acc in zip(kernels, accs, strict=True):
            work = self._buffer(acc.shape[0], n, "" if acc.shape[0] == d else "aux")
            work.buf[...] = acc
            work.inverse.execute()
            _accumulate(out, rows, lo, hi, work.real[:, shift : shift + hi - lo])

    def splits(self, n: int) -> bool:
        return False  # FFTW parallelises a single transform itself (see threads())

    def add_halves(self, x: NDArray[np.float64], kernels: Sequence[Halves], b: int, c: int) -> None:
        B = x.shape[1]
        h, mid = B // 2, min(c, b + B // 2)
        f1 = self._buffer(x.shape[0], B).load(x[:, :h]).copy()
        f2 = self._buffer(x.shape[0], B).load(x[:, h:]).copy()
        for rows, spectrum, out in kernels:
            parts = [(b, mid, 1, 0)] + ([(mid, c, 2, 1)] if c > mid else [])
            for lo, hi, i1, i2 in parts:
                s1, s2 = spectrum(i1), spectrum(i2)  # before the load below: they share its buffer
                aux = self._buffer(f1.shape[0] if rows is None else rows.size, B, "aux")
                np.multiply(f1 if rows is None else f1[rows], s1, out=aux.buf)
                aux.buf += (f2 if rows is None else f2[rows]) * s2
                aux.inverse.execute()
                _accumulate(out, rows, lo, hi, aux.real[:, h : h + hi - lo])


_SCIPY = ScipyFFT()
_SCOPE = threading.local()


@contextmanager
def scope() -> Iterator[None]:
    """Within the block, this thread keeps its last transform buffers above :data:`PLAN_CACHE_POINTS`
    points (with their plans) for the next transforms of those shapes, and frees them at the end.

    A run's long transforms repeat a few shapes (the spectrum and the blocks of one level); making a
    buffer afresh costs its page faults and FFTW's twiddle factors each time (measured 0.2-0.5 s
    at 2^24 points).  At most :data:`SCOPE_KEEPS` buffers are kept (the oldest is freed before a
    new one is made), so the peak memory grows by at most the second-largest transform.  The
    drivers ``solve_linear`` (``step``, ``lsim``, ...), ``solve_fde`` and ``simulate`` open one per
    run; nested scopes share it.
    """
    outer = getattr(_SCOPE, "large", None)
    if outer is None:
        _SCOPE.large = {}
    try:
        yield
    finally:
        if outer is None:
            _SCOPE.large = None


_OVERRIDE = threading.local()


class _FFTWSlot:
    """The FFTW back-end, made on first use (pyFFTW imported then), or why it cannot be."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.value: FFTWBackend | None = None
        self.missing: str | None = None

    def get(self) -> FFTWBackend | None:
        if self.value is None and self.missing is None:
            with self.lock:
                if self.value is None and self.missing is None:
                    try:
                        self.value = FFTWBackend()
                    except ImportError as exc:
                        self.missing = str(exc)
        return self.value


_FFTW = _FFTWSlot()


def get_backend(name: str = "auto") -> Backend:
    """The back-end called ``name`` (one of :data:`BACKENDS`); ``"auto"``: FFTW if pyFFTW imports.

    Raises
    ------
    ModelError
        For an unknown name, or ``"fftw"`` without pyFFTW installed.
    """
    if name not in BACKENDS:
        raise ModelError(f"FFT back-end must be one of {', '.join(BACKENDS)}, got {name!r}")
    if name == "scipy":
        return _SCIPY
    fftw = _FFTW.get()
    if fftw is not None:
        return fftw
    if name == "fftw":
        raise ModelError(
            f"FFT back-end 'fftw' needs pyFFTW (pip install \"frachybrid[fftw]\"): {_FFTW.missing}"
        )
    return _SCIPY


def backend() -> Backend:
    """The back-end in force: :func:`use`'s in this thread, else ``FRACHYBRID_FFT``, else ``"auto"``."""
    chosen = getattr(_OVERRIDE, "backend", None)
    if chosen is not None:
        return chosen
    name = os.environ.get("FRACHYBRID_FFT", "auto").strip().lower() or "auto"
    if name not in BACKENDS:
        raise ModelError(f"FRACHYBRID_FFT must be one of {', '.join(BACKENDS)}, got {name!r}")
    return get_backend(name)


def _check_threads(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or int(value) < 1:
        raise ModelError(f"{name} must be a whole number of threads >= 1, got {value!r}")
    return int(value)


def threads() -> int:
    """Threads a large transform may use: :func:`use`'s ``threads`` in this thread, else
    :func:`set_threads`'s, else ``FRACHYBRID_FFT_THREADS``, else ``OMP_NUM_THREADS``, else
    :data:`DEFAULT_THREADS`; a count above 1 held to threadpoolctl's OpenMP limit.

    Returns
    -------
    int
        At least 1.

    Raises
    ------
    ModelError
        If ``FRACHYBRID_FFT_THREADS`` or ``OMP_NUM_THREADS`` is not a whole number >= 1.

    Examples
    --------
    >>> from frachybrid.timesim import fft
    >>> with fft.use(threads=1):
    ...     fft.threads()
    1
    """
    chosen = getattr(_OVERRIDE, "threads", None)
    if chosen is None:
        chosen = _PROCESS_THREADS[0]
    if chosen is None:
        chosen = _environment_threads()
    if chosen > 1:
        chosen = min(chosen, _openmp_limit())
    return int(chosen)


#: :func:`set_threads`'s count for the whole process (None: not set).
_PROCESS_THREADS: list[int | None] = [None]


def _environment_threads() -> int:
    for variable in ("FRACHYBRID_FFT_THREADS", "OMP_NUM_THREADS"):
        text = os.environ.get(variable, "").strip()
        if variable == "OMP_NUM_THREADS":
            text = text.split(",")[0].strip()  # OpenMP's nested form "4,2": the outer level
        if text:
            try:
                value: object = int(text)
            except ValueError:
                value = text
            return _check_threads(value, variable)
    return DEFAULT_THREADS


def _openmp_limit() -> int:
    """threadpoolctl's OpenMP thread limit when the user has imported threadpoolctl, else no limit.

    ``threadpool_limits(n)`` sets the OpenMP runtimes' thread counts; FFTW's threads are set per
    plan, so the limit is read here and applied to them as well.
    """
    if "threadpoolctl" not in sys.modules:
        return 1 << 30
    try:
        counts = [
            int(info["num_threads"])
            for info in threadpool_controller().select(user_api="openmp").info()
            if info.get("num_threads")
        ]
    except Exception:  # pragma: no cover - a threadpoolctl that cannot read a runtime
        return 1 << 30
    limit = min(counts) if counts else 1 << 30
    # an OpenMP runtime's own default is one thread per core: only a smaller count is a limit
    # someone set (threadpool_limits, omp_set_num_threads or OMP_NUM_THREADS at its start)
    return limit if limit < _cores() else 1 << 30


@lru_cache(maxsize=1)
def _cores() -> int:
    """The cores this process may run on, read once."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1


#: Modules that bring thread pools of their own when imported (FFTW's OpenMP, scipy's OpenBLAS).
_POOL_MODULES = ("pyfftw", "scipy.linalg")


def threadpool_controller() -> Any:
    """threadpoolctl's view of the loaded thread pools, made once and again only when a module of
    :data:`_POOL_MODULES` has been imported since (a fresh controller scans every loaded library:
    1.4 ms and more).

    Returns
    -------
    threadpoolctl.ThreadpoolController

    Examples
    --------
    >>> from frachybrid.timesim import fft
    >>> fft.threadpool_controller() is fft.threadpool_controller()
    True
    """
    return _controller(tuple(m in sys.modules for m in _POOL_MODULES))


@lru_cache(maxsize=4)
def _controller(loaded: tuple[bool, ...]) -> Any:
    import threadpoolctl

    return threadpoolctl.ThreadpoolController()


def set_threads(n: int | None) -> int | None:
    """Set the threads a large transform may use in this process (None: back to the default).

    A :func:`use` block still decides inside it.  More than one thread pays only on a quiet
    machine, and little there (see ``python benchmarks/threads.py``).

    Parameters
    ----------
    n : int or None
        Threads per transform, at least 1; None clears the setting (then ``FRACHYBRID_FFT_THREADS``,
        ``OMP_NUM_THREADS`` or one thread).

    Returns
    -------
    int or None
        The previous setting, to restore it with.

    Raises
    ------
    ModelError
        If ``n`` is not None or a whole number >= 1.

    Examples
    --------
    >>> import frachybrid as fh
    >>> previous = fh.set_threads(1)
    >>> fh.set_threads(previous)
    1
    """
    count = None if n is None else _check_threads(n, "n")
    previous = _PROCESS_THREADS[0]
    _PROCESS_THREADS[0] = count
    return previous


@contextmanager
def use(name: str | None = None, *, threads: int | None = None) -> Iterator[Backend]:
    """Use the back-end ``name`` (None: the one in force) and at most ``threads`` threads per
    transform (None: as before) in this thread inside the ``with`` block.

    Raises
    ------
    ModelError
        For an unknown back-end name, or ``threads`` not a whole number >= 1.
    """
    chosen = get_backend(name) if name is not None else backend()
    count = _check_threads(threads, "threads") if threads is not None else None
    previous = getattr(_OVERRIDE, "backend", None), getattr(_OVERRIDE, "threads", None)
    _OVERRIDE.backend = chosen
    if count is not None:
        _OVERRIDE.threads = count
    try:
        yield chosen
    finally:
        _OVERRIDE.backend, _OVERRIDE.threads = previous
