"""Benchmark: ``fh.step`` at large N against the floor of one FFT convolution of length N.

Run: ``python benchmarks/large_n.py [--quick]`` (FFTW needs the ``fftw`` or ``bench`` extra).
Prints, measured side by side in this process, for each FFT back-end (``scipy`` and, when pyFFTW is
installed, ``fftw``; see :mod:`frachybrid.timesim.fft`):

1. ``fh.step("1/(s^0.8+1)")`` at N = 1e6 (median of 5, warm JIT and weight cache) against one
   full linear convolution of two length-N float64 arrays (median of 5) made with ``scipy.fft``
   (the floor named in issue 13; pocketfft has no threads for a single row) and with FFTW (the same
   library as the step, with the step's threads, :func:`frachybrid.timesim.fft.threads`), and against the
   O(N) floor of one compiled pass over the N steps with no memory (``x_{k+1} = a x_k + b u_k``);
   the share of a first call (empty weight cache) spent making weights, starting weights and
   spectra ("setup %"), and making the weights and starting weights alone ("weights %"); and the
   largest error against the exact response ``1 - E_0.8(-t^0.8)``
   (pymittagleffler);
   With ``--measure`` (FFTW only; about 2 minutes of planning): the floor planned with
   ``FFTW_MEASURE`` (an out-of-place convolution of ``2^k >= 2N`` points), and the step with its own
   transforms planned by ``FFTW_MEASURE`` against ``FFTW_ESTIMATE`` (:data:`frachybrid.timesim.fft.PLANNER`),
   interleaved (plans made afresh for each, medians of 3 after one run that plans);
2. N = 1e7 in a child process: wall time and peak resident memory beyond the output arrays, in
   bytes per step (the child's ``VmHWM`` after the run, minus its ``VmHWM`` after a warm-up at
   N = 1e3 and the outputs ``t`` and ``y``; Linux).  Until 2026-12-15 this read ``ru_maxrss``,
   which a child started by ``fork`` inherits from the parent's resident size: after part 1 the
   parent held a few hundred MB, the warm-up's baseline was that, and the bytes per step came out
   25-35 too low (48-57 printed, 79-90 true).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from typing import Any

import numpy as np
from scipy import fft as sp_fft

import frachybrid as fh

G = "1/(s^0.8+1)"
ALPHA = 0.8
DT = 1e-4

CHILD = """
import sys, time
import frachybrid as fh


def high_water():
    # the peak resident memory of this process's own address space (VmHWM, Linux), in bytes;
    # getrusage's ru_maxrss would start from the parent's resident size at the fork
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


n = int(sys.argv[1])
fh.step({G!r}, 1000 * {DT!r}, {DT!r})
base = high_water()
t0 = time.perf_counter()
r = fh.step({G!r}, n * {DT!r}, {DT!r})
el = time.perf_counter() - t0
peak = high_water()
out = r.t.nbytes + r.y.nbytes
print(el, (peak - base - out) / n, out / 1e6)
"""


def median(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def linear_pass(n: int) -> Any:
    """The O(N) floor: one compiled pass ``x_{k+1} = a x_k + b u_k`` over N steps (an integer-order
    first-order scan, the cost of a time step with no memory), writing every state like the step."""
    from numba import njit

    @njit(cache=False)
    def scan(u: np.ndarray, a: float, b: float, out: np.ndarray) -> None:  # pragma: no cover
        x = 0.0
        for k in range(u.size):
            x = a * x + b * u[k]
            out[k] = x

    u = np.ones(n + 1)
    out = np.empty(n + 1)
    scan(u[:10], 0.9, 0.1, out[:10])

    def run() -> np.ndarray:
        scan(u, 0.9999, 1e-4, out)
        return out

    return run


def fft_convolution(x: np.ndarray) -> np.ndarray:
    m = sp_fft.next_fast_len(2 * x.size, real=True)
    return sp_fft.irfft(sp_fft.rfft(x, m) * sp_fft.rfft(x, m), m)[: 2 * x.size - 1]


def fftw_convolution(x: np.ndarray, threads: int) -> Any:
    """The same convolution with FFTW (planned once, like the step's cached plans; estimate flags;
    ``threads`` threads, the step's count for transforms this long)."""
    import pyfftw

    m = sp_fft.next_fast_len(2 * x.size, real=True)
    a = pyfftw.zeros_aligned(m)
    fa = pyfftw.builders.rfft(a, planner_effort="FFTW_ESTIMATE", threads=threads)
    fb = pyfftw.builders.rfft(a, planner_effort="FFTW_ESTIMATE", threads=threads)
    inv = pyfftw.builders.irfft(fa.output_array, m, planner_effort="FFTW_ESTIMATE", threads=threads)

    def run() -> np.ndarray:
        a[: x.size] = x
        s = fa() * fb()
        return np.asarray(inv(s)[: 2 * x.size - 1])

    return run


def measured_floor(x: np.ndarray) -> tuple[float, float]:
    """(planning s, median s of 5) of the FFTW convolution of ``x`` with itself planned with
    ``FFTW_MEASURE``, out of place, on the power of two ``>= 2 x.size`` (one thread)."""
    import pyfftw

    m = 1 << (2 * x.size - 1).bit_length()
    a = pyfftw.zeros_aligned(m)
    t0 = time.perf_counter()
    fa = pyfftw.builders.rfft(a, planner_effort="FFTW_MEASURE", threads=1)
    inv = pyfftw.builders.irfft(fa.output_array, m, planner_effort="FFTW_MEASURE", threads=1)
    planning = time.perf_counter() - t0

    def run() -> np.ndarray:
        a[: x.size] = x
        s = fa()
        s *= s
        return np.asarray(inv(s)[: 2 * x.size - 1])

    np.testing.assert_allclose(run(), fft_convolution(x), atol=1e-6)
    return planning, median(run, 5)


def planner_ab(n: int) -> dict[str, list[float]]:
    """The step with its FFTW plans made by each planner effort, interleaved (4 rounds of 3)."""
    from frachybrid.timesim import fft

    be = fft.get_backend("fftw")
    times: dict[str, list[float]] = {"FFTW_ESTIMATE": [], "FFTW_MEASURE": []}
    saved = fft.PLANNER
    try:
        with fft.use("fftw"):
            for _ in range(4):
                for effort, got in times.items():
                    fft.PLANNER = effort
                    be._local.plans = None  # plans made afresh with this effort
                    fh.step(G, n * DT, DT)  # plans (MEASURE: timed once, then from FFTW's wisdom)
                    got.extend(median(lambda: fh.step(G, n * DT, DT), 1) for _ in range(3))
    finally:
        fft.PLANNER = saved
        be._local.plans = None
    return times


def max_error(t: np.ndarray, y: np.ndarray) -> float:
    """Largest error against the exact step response 1 - E_0.8(-t^0.8) (pymittagleffler, from the
    ``dev`` extra) on 2000 points of the grid; NaN without pymittagleffler."""
    try:
        from pymittagleffler import mittag_leffler
    except ImportError:
        return math.nan
    k = np.unique(np.linspace(0, t.size - 1, 2000).astype(int))
    exact = 1.0 - np.real(mittag_leffler(-(t[k] ** 0.8) + 0j, 0.8, 1.0))
    return float(np.max(np.abs(y[k] - exact)))


def setup_share(n: int) -> tuple[float, float]:
    """Time of one step with an empty weight cache (weights, starting weights and spectra made),
    and of making the weights and starting weights alone (what issue 13 calls the setup), each the
    median of 3."""
    from frachybrid.timesim import history
    from frachybrid.timesim.weights import correction_exponents

    ts, tw = [], []
    gammas = tuple(correction_exponents(np.array([ALPHA])))
    for _ in range(3):
        history._BANKS.clear()
        t0 = time.perf_counter()
        fh.step(G, n * DT, DT)
        ts.append(time.perf_counter() - t0)
        history._BANKS.clear()
        bank = history.bank_for("trapezoidal", n)
        t0 = time.perf_counter()
        bank.weights(ALPHA, n)
        bank.starting(ALPHA, gammas, len({0.0, 1.0, *gammas}))
        tw.append(time.perf_counter() - t0)
    return float(np.median(ts)), float(np.median(tw))


def main() -> None:
    from frachybrid.timesim import fft

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 1e5 and 1e6 instead of 1e6 and 1e7")
    ap.add_argument("--measure", action="store_true", help="the FFTW_MEASURE floor and planner A/B")
    args = ap.parse_args()
    n1, n2 = (100_000, 1_000_000) if args.quick else (1_000_000, 10_000_000)
    x = np.random.default_rng(0).random(n1)
    t_conv = median(lambda: fft_convolution(x), 5)
    try:
        run = fftw_convolution(x, fft.threads())
        np.testing.assert_allclose(run(), fft_convolution(x), atol=1e-6)
        t_fftw: float | None = median(run, 5)
    except ImportError:
        t_fftw = None
    names = ["scipy", "fftw"] if t_fftw is not None else ["scipy"]
    fftw_text = f"{t_fftw:.3f} s" if t_fftw is not None else "pyFFTW not installed"
    t_pass = median(linear_pass(n1), 5)
    print(
        f"1. fh.step({G}), N = {n1:.0e}; one convolution of length N: scipy.fft {t_conv:.3f} s, "
        f"FFTW {fftw_text} ({fft.threads()} threads, as the step's long transforms); "
        f"one O(N) compiled pass: {1e3 * t_pass:.2f} ms"
    )
    print(
        f"   {'back-end':>8} {'step s':>7} {'/ scipy conv':>12} {'/ FFTW conv':>11} {'/ O(N) pass':>11} "
        f"{'first call s':>12} {'setup %':>8} {'weights %':>9} {'max err':>9}"
    )
    for name in names:
        with fft.use(name):
            fh.step(G, 1000 * DT, DT)
            t_step = median(lambda: fh.step(G, n1 * DT, DT), 5)
            t_cold, t_weights = setup_share(n1)
            r = fh.step(G, n1 * DT, DT)  # leaves the cache warm
        t_setup = max(t_cold - t_step, 0.0)
        vs_fftw = f"{t_step / t_fftw:11.1f}" if t_fftw is not None else f"{'-':>11}"
        print(
            f"   {name:>8} {t_step:7.3f} {t_step / t_conv:12.1f} {vs_fftw} {t_step / t_pass:11.0f} "
            f"{t_cold:12.3f} {100 * t_setup / t_cold:8.0f} {100 * t_weights / t_cold:9.0f} "
            f"{max_error(r.t, r.y):9.2e}"
        )
    if args.measure and t_fftw is not None:
        planning, t_floor = measured_floor(x)
        ab = planner_ab(n1)
        est, mea = (float(np.median(ab[k])) for k in ("FFTW_ESTIMATE", "FFTW_MEASURE"))
        print(
            f"   FFTW_MEASURE floor: {t_floor:.4f} s (planned in {planning:.0f} s); the step with "
            f"FFTW_ESTIMATE plans {est:.3f} s ({est / t_floor:.1f}x that floor), with FFTW_MEASURE "
            f"plans {mea:.3f} s ({mea / t_floor:.1f}x; MEASURE / ESTIMATE {mea / est:.3f})"
        )
    code = CHILD.format(G=G, DT=DT)
    print(f"2. N = {n2:.0e} (child process)")
    for name in names:
        env = {**os.environ, "FRACHYBRID_FFT": name}
        res = subprocess.run(
            [sys.executable, "-c", code, str(n2)], capture_output=True, text=True, check=True, env=env
        )
        el, per_step, out_mb = (float(v) for v in res.stdout.split())
        print(
            f"   {name:>8}: {el:.1f} s; outputs {out_mb:.0f} MB; peak RSS beyond outputs {per_step:.0f} bytes/step"
        )


if __name__ == "__main__":
    main()
