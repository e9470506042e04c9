"""FFT back-ends: scipy and FFTW compute the same convolutions; choice by name, environment and scope."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import frachybrid as fh
from frachybrid import scenario
from frachybrid.timesim import fft, history
from frachybrid.timesim.history import CQStepper
from frachybrid.timesim.solver import solve_linear

pyfftw = pytest.importorskip("pyfftw")  # the dev extra installs it; the scipy path runs either way

NAMES = ["scipy", "fftw"]
RNG = np.random.default_rng(7)


def _direct(x: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """Cyclic convolution of the zero-padded rows of x with w, by numpy's FFT."""
    return np.fft.irfft(np.fft.rfft(x, n, axis=1) * np.fft.rfft(w, n), n, axis=1)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(("d", "m", "n"), [(1, 256, 512), (3, 300, 1000), (2, 40, 96)])
def test_add_convolutions_matches_numpy(name, d, m, n):
    be = fft.get_backend(name)
    x = RNG.standard_normal((d, m))
    w1, w2 = RNG.standard_normal(n), RNG.standard_normal(n // 2)
    rows = np.array([0, d - 1])
    out1, out2 = np.zeros((d, 50)), np.zeros((d, 50))
    kernels = [(None, be.spectrum(w1, n), out1), (rows, be.spectrum(w2, n), out2)]
    be.add_convolutions(x, n, kernels, 10, 40, m)
    np.testing.assert_allclose(out1[:, 10:40], _direct(x, w1, n)[:, m : m + 30], atol=1e-12)
    np.testing.assert_allclose(out2[rows, 10:40], _direct(x[rows], w2, n)[:, m : m + 30], atol=1e-12)
    assert not out2[1:-1].any()
    np.testing.assert_allclose(be.spectrum(w1, n), np.fft.rfft(w1, n) / n, atol=1e-14)


@pytest.mark.parametrize("name", NAMES)
def test_the_folded_scale_is_exact_at_powers_of_two(name):
    """The inverse's ``1/n`` lives in the spectra: at power-of-two lengths (every cached block
    spectrum) the convolutions equal those of a normalised inverse to the last bit."""
    be = fft.get_backend(name)
    n = 1024
    x, w = RNG.standard_normal((2, 512)), RNG.standard_normal(n)
    out = np.zeros((2, 512))
    be.add_convolutions(x, n, [(None, be.spectrum(w, n), out)], 0, 512, 512)
    spec = np.fft.rfft(w, n)
    ref = np.fft.irfft(np.fft.rfft(x, n, axis=1) * (spec / n), n, axis=1) * n
    np.testing.assert_allclose(out, ref[:, 512:], rtol=0, atol=1e-12)
    assert np.array_equal(be.spectrum(w, n) * n, _unscaled(be, w, n))


def _unscaled(be: fft.Backend, w: np.ndarray, n: int) -> np.ndarray:
    """The back-end's own unnormalised transform of ``w``."""
    if be.name == "scipy":
        from scipy import fft as sp_fft

        return np.asarray(sp_fft.rfft(w, n))
    return be._buffer(1, n).load(w[None, :n])[0].copy()  # type: ignore[attr-defined]


def test_long_transforms_reuse_one_buffer_in_a_scope_and_free_it(monkeypatch):
    monkeypatch.setattr(fft, "PLAN_CACHE_POINTS", 64)
    be = fft.get_backend("fftw")
    x, w = RNG.standard_normal((1, 100)), RNG.standard_normal(256)
    with fft.scope():
        out = np.zeros((1, 256))
        be.add_convolutions(x, 256, [(None, be.spectrum(w, 256), out)], 0, 100, 100)
        kept = dict(fft._SCOPE.large)
        be.add_convolutions(x, 256, [(None, be.spectrum(w, 256), out)], 100, 200, 100)
        assert dict(fft._SCOPE.large) == kept  # the same buffer, reused
        assert len(kept) == 1
        with fft.scope():  # nested: shared, not freed at the inner end
            pass
        assert fft._SCOPE.large == kept
    assert fft._SCOPE.large is None
    ref = _direct(x, w, 256)[0, 100:200]
    np.testing.assert_allclose(out[0, 0:100], ref, atol=1e-12)
    np.testing.assert_allclose(out[0, 100:200], ref, atol=1e-12)


def test_names_environment_and_scoped_choice(monkeypatch):
    with pytest.raises(fh.ModelError, match="must be one of auto, scipy, fftw, got 'mkl'"):
        fft.get_backend("mkl")
    monkeypatch.setenv("FRACHYBRID_FFT", "scipy")
    assert fft.backend().name == "scipy"
    with fft.use("fftw"):
        assert fft.backend().name == "fftw"
        seen = []
        t = threading.Thread(target=lambda: seen.append(fft.backend().name))
        t.start()
        t.join()
        assert seen == ["scipy"]  # the override is this thread's only
    assert fft.backend().name == "scipy"
    monkeypatch.setenv("FRACHYBRID_FFT", "pocket")
    with pytest.raises(fh.ModelError, match="FRACHYBRID_FFT must be one of auto, scipy, fftw, got 'pocket'"):
        fft.backend()
    monkeypatch.setenv("FRACHYBRID_FFT", "auto")
    assert fft.backend().name == "fftw"


def test_a_missing_pyfftw_is_a_clear_error(monkeypatch):
    slot = fft._FFTWSlot()
    slot.missing = "No module named 'pyfftw'"
    monkeypatch.setattr(fft, "_FFTW", slot)
    assert fft.get_backend("auto").name == "scipy"
    with pytest.raises(fh.ModelError, match=r"needs pyFFTW \(pip install \"frachybrid\[fftw\]\"\)"):
        fft.get_backend("fftw")


def _responses() -> list[np.ndarray]:
    loop = scenario.build_loop(scenario.load("servo-fpci"))
    return [
        fh.step("1/(s^0.8+1)", 30.0, 1e-3).y,
        fh.step("(s^0.5+2)/(s^1.3+0.4*s^0.6+1)", 20.0, 2e-3).y,
        fh.solve_fde([[-1.0]], 0.7, [1.0], 5.0, 1e-3).x[:, 0],
        fh.simulate(loop, t_final=2.0, dt=1e-3, memory="keep").y,
    ]


def test_scipy_and_fftw_give_the_same_responses():
    history._BANKS.clear()
    with fft.use("scipy"):
        ref = _responses()
    history._BANKS.clear()
    with fft.use("fftw"):
        got = _responses()
    for a, b in zip(ref, got, strict=True):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * max(1.0, float(np.max(np.abs(a)))))


def test_threads_running_at_once_get_their_own_buffers():
    ref = fh.step("1/(s^0.6+1)", 40.0, 1e-3).y
    out: dict[int, np.ndarray] = {}

    def run(k: int) -> None:
        with fft.use("fftw"):
            out[k] = fh.step("1/(s^0.6+1)", 40.0, 1e-3).y

    threads = [threading.Thread(target=run, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(3):
        np.testing.assert_allclose(out[k], ref, atol=1e-13)


@pytest.mark.parametrize("name", NAMES)
def test_a_private_bank_gives_the_shared_banks_results(name, monkeypatch):
    """Long runs use a private bank (no kept spectra of single-use lengths, a shorter last block,
    first-point corrections dropped after the start-up): the same numbers."""
    b = np.c_[np.sin(np.arange(30001) * 1e-3)]
    with fft.use(name):
        history._BANKS.clear()
        ref = solve_linear(np.array([[-1.0]]), np.array([0.7]), b, np.zeros(1), 1e-3, 30000).x
        monkeypatch.setattr(history, "PRIVATE_FROM", 1000)
        monkeypatch.setattr(fft, "PLAN_CACHE_POINTS", 4096)
        got = solve_linear(np.array([[-1.0]]), np.array([0.7]), b, np.zeros(1), 1e-3, 30000).x
        bank = history.bank_for("trapezoidal", 30000)
        st = CQStepper(np.array([0.7]), "trapezoidal", 1e-3, 30000, np.zeros(1), bank=bank, forcing=b)
        st.set_dynamics(np.array([[-1.0]]))
        while st.n < 30000:
            st.advance(30000)
        again = CQStepper(np.array([0.7]), "trapezoidal", 1e-3, 30000, np.zeros(1), bank=bank, forcing=b)
        again.set_dynamics(np.array([[-1.0]]))
        while again.n < 30000:  # a second stepper on the released bank makes what it needs again
            again.advance(30000)
    np.testing.assert_allclose(got, ref, atol=1e-13)
    np.testing.assert_allclose(st.x, ref, atol=1e-13)
    np.testing.assert_allclose(again.x, ref, atol=1e-13)


def test_the_plan_cache_is_bounded_in_bytes(monkeypatch):
    """A guest in the user's process: kept FFTW buffers never exceed PLAN_CACHE_BYTES per thread."""
    monkeypatch.setattr(fft, "PLAN_CACHE_BYTES", 200_000)
    be = fft.FFTWBackend()
    for n in (1024, 2048, 4096, 8192, 16384):
        be.spectrum(RNG.standard_normal(n), n)
    held = sum(p.buf.nbytes for p in be._local.plans.values())
    assert held <= 200_000
    assert list(be._local.plans)[-1] == ("", 1, 16384, 1)  # the most recent is kept (one thread)


def test_threads_by_scope_environment_and_default(monkeypatch):
    monkeypatch.delenv("FRACHYBRID_FFT_THREADS", raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert fft.threads() == fft.DEFAULT_THREADS == 1  # one thread unless told: issue 32
    monkeypatch.setenv("FRACHYBRID_FFT_THREADS", "3")
    assert fft.threads() == 3
    with fft.use(threads=1) as be:  # the back-end in force is kept
        assert fft.threads() == 1
        assert be is fft.backend()
        with fft.use("scipy"):  # an inner scope without threads keeps the outer count
            assert fft.threads() == 1
    assert fft.threads() == 3
    for bad in ("0", "two", "1.5"):
        monkeypatch.setenv("FRACHYBRID_FFT_THREADS", bad)
        with pytest.raises(fh.ModelError, match="FRACHYBRID_FFT_THREADS must be a whole number"):
            fft.threads()


def test_threads_precedence_scope_process_environment_openmp(monkeypatch):
    """use() > fh.set_threads > FRACHYBRID_FFT_THREADS > OMP_NUM_THREADS > one thread."""
    monkeypatch.delenv("FRACHYBRID_FFT_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "2,1")  # OpenMP's nested form: the outer level counts
    assert fft.threads() == 2
    monkeypatch.setenv("FRACHYBRID_FFT_THREADS", "3")
    assert fft.threads() == 3
    previous = fh.set_threads(4)
    try:
        assert previous is None
        assert fft.threads() == 4
        with fft.use(threads=1):
            assert fft.threads() == 1
        assert fh.set_threads(None) == 4
        assert fft.threads() == 3
    finally:
        fh.set_threads(previous)
    monkeypatch.setenv("OMP_NUM_THREADS", "lots")
    monkeypatch.delenv("FRACHYBRID_FFT_THREADS")
    with pytest.raises(
        fh.ModelError, match="OMP_NUM_THREADS must be a whole number of threads >= 1, got 'lots'"
    ):
        fft.threads()


@pytest.mark.parametrize("bad", [0, -1, 2.0, True, "2"])
def test_set_threads_refuses_a_bad_count(bad):
    with pytest.raises(fh.ModelError, match=r"n must be a whole number of threads >= 1, got"):
        fh.set_threads(bad)


def test_threadpoolctl_limits_hold_the_fft_threads(monkeypatch):
    """``with threadpool_limits(1):`` is honoured: FFTW's threads are held to the OpenMP limit."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    pytest.importorskip("pyfftw")  # FFTW's OpenMP runtime
    controller = threadpoolctl.ThreadpoolController()
    if not controller.select(user_api="openmp").lib_controllers:
        pytest.skip("no OpenMP runtime loaded in this process")
    monkeypatch.setenv("FRACHYBRID_FFT_THREADS", "2")
    with threadpoolctl.threadpool_limits(limits=1, user_api="openmp"):
        assert fft.threads() == 1
    assert fft.threads() == 2


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "2"])
def test_a_bad_thread_count_is_a_clear_error(bad):
    with (
        pytest.raises(fh.ModelError, match=r"threads must be a whole number of threads >= 1, got"),
        fft.use(threads=bad),
    ):
        pass


@pytest.mark.parametrize("name", NAMES)
def test_threaded_transforms_give_the_one_thread_results(name, monkeypatch):
    """Long transforms run on several threads (FFTW from 2^15 points, scipy from 2^20 in all rows);
    the responses agree with one thread's to rounding, and the plans are kept per thread count."""
    monkeypatch.setattr(fft, "FFTW_THREADS_FROM", 1 << 10)
    monkeypatch.setattr(fft, "SCIPY_THREADS_FROM", 1 << 10)
    history._BANKS.clear()
    A = np.array([[-1.0, 0.0], [1.0, -1.0]])
    u = np.zeros((20_001, 2))
    u[:, 0] = 1.0
    with fft.use(name, threads=1):
        one = fh.solve_fde(A, 0.7, np.zeros(2), 20.0, 1e-3, u)
    with fft.use(name, threads=2):
        two = fh.solve_fde(A, 0.7, np.zeros(2), 20.0, 1e-3, u)
    np.testing.assert_allclose(two.x, one.x, rtol=0, atol=1e-13)
    if name == "fftw":
        counts = {key[-1] for key in fft.get_backend("fftw")._local.plans}  # type: ignore[attr-defined]
        assert counts == {1, 2}


def test_parallel_sweep_cases_run_their_transforms_on_one_thread(monkeypatch):
    """One worker per core: a case's transforms must not start threads of their own."""
    from frachybrid.sweeps import core

    seen: list[int] = []
    monkeypatch.setattr(core, "run_chunk", lambda spec, idx: seen.append(fft.threads()) or [])
    monkeypatch.setenv("FRACHYBRID_FFT_THREADS", "2")
    core.run_chunk_single_threaded(None, [0])  # type: ignore[arg-type]
    assert seen == [1]
    assert fft.threads() == 2


def _toeplitz(x: np.ndarray, w: np.ndarray, a: int, lo: int, hi: int) -> np.ndarray:
    """``Σ_j w[r - j] x[:, j - a]`` for ``lo <= r < hi``: the direct sums a range convolution makes."""
    out = np.zeros((x.shape[0], hi - lo))
    for r in range(lo, hi):
        j = np.arange(a, a + x.shape[1])
        out[:, r - lo] = x @ w[r - j]
    return out


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize(
    ("a", "b", "lo", "hi"), [(0, 1000, 1000, 1100), (5, 1006, 1006, 1400), (0, 999, 1200, 1301)]
)
def test_a_range_summed_in_pieces_equals_the_direct_sums(name, a, b, lo, hi):
    """Sources far longer than their targets (the last block of a long run, cut by the horizon) are
    summed as pieces about as long as the targets, each with its own window of lags."""
    be = fft.get_backend(name)
    d = 3
    x = RNG.standard_normal((d, b - a))
    w = RNG.standard_normal(hi)
    m, k, n = fft.range_pieces(a, b, lo, hi)
    assert k * m >= b - a > (k - 1) * m
    assert n >= m + (hi - lo) - 1
    pieces = [x[:, p * m : min(b - a, (p + 1) * m)] for p in range(k)]
    rows = np.array([0, 2])
    out1, out2 = np.zeros((d, hi)), np.zeros((d, hi))
    summed = [
        (None, lambda p: be.spectrum(fft.piece_window(w, a, m, p, lo, hi), n), out1),
        (rows, lambda p: be.spectrum(fft.piece_window(w[::-1].copy(), a, m, p, lo, hi), n), out2),
    ]
    be.add_sum(pieces, n, summed, lo, hi, m - 1)
    np.testing.assert_allclose(out1[:, lo:hi], _toeplitz(x, w, a, lo, hi), rtol=0, atol=1e-11)
    np.testing.assert_allclose(out2[rows, lo:hi], _toeplitz(x[rows], w[::-1].copy(), a, lo, hi), atol=1e-11)
    assert not out2[1].any()


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("cut", [512, 300, 100])
def test_a_block_made_of_its_halves_equals_the_direct_sums(name, cut):
    """A block of B sources into the next B rows (or fewer, cut by the horizon) as four half-size
    convolutions, summed in pairs before two inverse transforms."""
    be = fft.get_backend(name)
    B, d = 512, 2
    x = RNG.standard_normal((d, B))
    w = RNG.standard_normal(2 * B)
    h = B // 2

    def spectrum(i: int) -> np.ndarray:
        return be.spectrum(w[i * h : i * h + B], B)

    out = np.zeros((d, 2 * B))
    other = np.zeros((d, 2 * B))
    rows = np.array([1])
    be.add_halves(x, [(rows, spectrum, other), (None, spectrum, out)], B, B + cut)
    ref = _toeplitz(x, w, 0, B, B + cut)
    np.testing.assert_allclose(out[:, B : B + cut], ref, rtol=0, atol=1e-11)
    np.testing.assert_allclose(other[rows, B : B + cut], ref[rows], rtol=0, atol=1e-11)
    assert not out[:, B + cut :].any()
    assert not other[0].any()


def test_both_runs_two_calls_and_raises_what_either_raised():
    assert fft.both(lambda: 1, lambda: 2) == (1, 2)
    with pytest.raises(ZeroDivisionError):
        fft.both(lambda: 1 / 0, lambda: 2)
    with pytest.raises(KeyError):
        fft.both(lambda: 1, lambda: {}[0])


@pytest.mark.parametrize("solver", ["linear", "nonlinear"])
def test_halves_and_pieces_give_the_plain_transforms_results(solver, monkeypatch):
    """With the thresholds lowered, a run on scipy splits its blocks into halves on two threads and
    its cut last block into pieces; the responses equal the plain transforms' to rounding."""
    history._BANKS.clear()
    monkeypatch.setattr(history, "PRIVATE_FROM", 1 << 12)  # a private bank: the last block is cut
    n, dt = 20_000, 1e-3

    def run() -> np.ndarray:
        if solver == "linear":
            A = np.array([[-1.0, 0.0], [1.0, -1.0]])
            u = np.zeros((n + 1, 2))
            u[:, 0] = 1.0
            return fh.solve_fde(A, np.array([0.7, 0.4]), np.zeros(2), n * dt, dt, u).x
        return fh.solve_fde(lambda t, x: -x + 1.0, 0.7, np.zeros(1), n * dt, dt, jit=False).x

    with fft.use("scipy", threads=1):
        plain = run()
    monkeypatch.setattr(fft, "SPLIT_FROM", 1 << 11)
    monkeypatch.setattr(fft, "PIECES_FROM", 1 << 11)
    with fft.use("scipy", threads=2):
        assert fft.get_backend("scipy").splits(1 << 11)
        split = run()
    np.testing.assert_allclose(split, plain, rtol=0, atol=1e-12)


def test_a_private_bank_keeps_the_spectra_three_blocks_use():
    assert history._kept_in_private(1 << 20, 1 + 5 * (1 << 20))
    assert not history._kept_in_private(1 << 20, 5 * (1 << 20))
    bank = history.WeightBank(history.get_method("trapezoidal"), private=True)
    be = fft.get_backend("scipy")
    bank.weights(0.6, 10 * 1024)  # the horizon's weights first (growing them drops the spectra)
    bank.split_spectra(0.6, 1024, 10 * 1024, be)
    bank.split_spectra(0.6, 4096, 10 * 1024, be)  # used twice in 10 240 steps: made when asked
    assert [k[1] for k in bank._split] == [1024]
    sp = bank.split_spectra(0.6, 1024, 10 * 1024, be)
    w = bank.lags(0.6, 2047)
    np.testing.assert_allclose(sp(1), np.fft.rfft(w[512:1536], 1024) / 1024, atol=1e-15)


def test_a_private_run_frees_the_first_point_corrections():
    """Once every row has its start-up terms the N corrections are dropped, and the one kept is a
    copy: a view had kept all of them alive to the end of a long run (8 bytes per step)."""
    bank = history.WeightBank(history.get_method("trapezoidal"), private=True)
    st = CQStepper(
        np.array([0.6]), "trapezoidal", 1e-3, 5000, np.zeros(1), bank=bank, forcing=np.ones((5001, 1))
    )
    st.advance(10)
    s = bank._w[0.6][1]
    assert s.size == 1
    assert s.base is None


def test_a_bad_thread_count_in_the_environment_fails_any_run_at_once(monkeypatch):
    """Not only runs long enough to reach a threaded transform."""
    monkeypatch.setenv("FRACHYBRID_FFT_THREADS", "many")
    with pytest.raises(
        fh.ModelError, match="FRACHYBRID_FFT_THREADS must be a whole number of threads >= 1, got 'many'"
    ):
        fh.step("1/(s^0.5+1)", 1.0, 0.01)


#: The measurement of :func:`test_pieces_hold_one_piece_at_a_time`, run in a fresh interpreter:
#: tracemalloc's peak counts every thread's allocations, and in the full suite other threads (a
#: sweep's process-wide Dask cluster, servers) allocated during the call (4.26-4.27 measured there
#: against 4.0 alone, even as the least of three calls).
_PIECES_PEAK = """
import gc, sys, tracemalloc
import numpy as np
from frachybrid.timesim import fft

be = fft.get_backend(sys.argv[1])
rng = np.random.default_rng(7)
a, b, lo, hi = 0, 6 * 65536, 6 * 65536, 7 * 65536
x = rng.standard_normal((1, b - a))
w = rng.standard_normal(hi)
m, k, n = fft.range_pieces(a, b, lo, hi)
pieces = [x[:, p * m : min(b - a, (p + 1) * m)] for p in range(k)]
out = np.zeros((1, hi))
summed = [(None, lambda p: be.spectrum(fft.piece_window(w, a, m, p, lo, hi), n), out)]
be.add_sum(pieces, n, summed, lo, hi, m - 1)  # plans and buffers made before the count
peaks = []
for _ in range(3):
    gc.collect()
    tracemalloc.start()
    try:
        be.add_sum(pieces, n, summed, lo, hi, m - 1)
        peaks.append(tracemalloc.get_traced_memory()[1])
    finally:
        tracemalloc.stop()
print(k, min(peaks) / ((n // 2 + 1) * 16))
"""


@pytest.mark.parametrize(("name", "most"), [("scipy", 4.0), ("fftw", 3.0)])
def test_pieces_hold_one_piece_at_a_time(name, most):
    """The peak of summing a cut block in pieces, in arrays of one piece's spectrum: the sum, the
    piece's transform and spectrum, and their product (scipy; FFTW transforms in its own buffer).
    Measured 4 and 3; a helper that kept a piece's arrays to the next piece had 7 and 4 (+5.6 bytes
    per step at 10^7 steps).  Measured in a fresh interpreter (see :data:`_PIECES_PEAK`)."""
    import subprocess
    import sys

    if name == "fftw":
        pytest.importorskip("pyfftw")
    done = subprocess.run(
        [sys.executable, "-c", _PIECES_PEAK, name], capture_output=True, text=True, check=True, timeout=120
    )
    k, ratio = done.stdout.split()
    assert int(k) == 6
    assert float(ratio) <= most + 0.1


def test_an_openmp_runtimes_default_is_no_limit(monkeypatch):
    """With threadpoolctl and FFTW's OpenMP loaded (as after a sweep), an explicit count above the
    runtime's default of one thread per core is kept: only a smaller OpenMP count is a limit."""
    pytest.importorskip("threadpoolctl")
    pytest.importorskip("pyfftw")
    monkeypatch.setenv("FRACHYBRID_FFT_THREADS", "7")
    assert fft.threads() == 7
