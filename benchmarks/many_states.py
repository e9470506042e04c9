"""Benchmark: a chain of equal-order fractional states against one scalar state.

Run: ``python benchmarks/many_states.py [--quick]``. The chain is G(s) = (1/(s^0.7 + 1))^n as a
state-space system with n states of order 0.7 (``fh.solve_fde`` with a lower-bidiagonal A), stepped
at N = 1e5 (1e4 with ``--quick``); the scalar is the same solver with n = 1.  States of equal order
share weights, spectra and starting weights, so the ratio measures the per-state history work only.
Median of 5, warm JIT and caches, in one process.  The floor column is n full-length FFT
convolutions (one per state's history), batched in one scipy.fft call with the step's number of
threads (:func:`frachybrid.timesim.fft.threads`).

The column "bound" is the lowest ratio to the scalar run that any scheme can reach which gives each
state its own history: the scalar run plus, for each of the n - 1 extra states, its share of the
floor and nothing else (no near-field sums, no steps, no online levels): ``1 + (n - 1)/n · floor /
scalar``.  The last line says what a ratio of 5 leaves the extra states for all the rest.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import frachybrid as fh
from frachybrid.timesim import fft

ALPHA = 0.7


def chain(n: int) -> np.ndarray:
    return -np.eye(n) + np.diag(np.ones(n - 1), -1)


def run(n: int, n_steps: int) -> float:
    A = chain(n)
    x0 = np.zeros(n)
    u = np.zeros((n_steps + 1, n))
    u[:, 0] = 1.0
    dt = 10.0 / n_steps
    fh.solve_fde(A, ALPHA, x0, 10.0, dt, u)
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        fh.solve_fde(A, ALPHA, x0, 10.0, dt, u)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def floor(n: int, n_steps: int) -> float:
    """n full FFT convolutions of length N, batched (the history work a chain cannot share)."""
    from scipy import fft as sp_fft

    x = np.random.default_rng(0).random((n, n_steps))
    w = np.random.default_rng(1).random(n_steps)
    m = sp_fft.next_fast_len(2 * n_steps, real=True)
    k = fft.threads()  # as many workers as the step's long transforms
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        sp_fft.irfft(sp_fft.rfft(x, m, axis=1, workers=k) * sp_fft.rfft(w, m), m, axis=1, workers=k)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 1e4")
    args = ap.parse_args()
    n_steps = 10_000 if args.quick else 100_000
    t1 = run(1, n_steps)
    print(f"N = {n_steps:.0e}, order {ALPHA}: one state {1e3 * t1:.1f} ms")
    print(
        f"{'states':>7} {'time ms':>9} {'x scalar':>9} {'per state':>10} {'n FFT convs ms':>15} {'x floor':>8}"
        f" {'bound':>6}"
    )
    for n in (2, 5, 10, 20):
        t = run(n, n_steps)
        fl = floor(n, n_steps)
        bound = 1 + (n - 1) / n * fl / t1
        print(
            f"{n:7d} {1e3 * t:9.1f} {t / t1:9.1f} {t / t1 / n:10.2f} {1e3 * fl:15.1f} {t / fl:8.1f} {bound:6.1f}"
        )
    # n = 20: what "at most 5x a scalar" leaves the 19 extra states beyond their convolutions
    left = 5 * t1 - t1 - 19 / 20 * fl
    now = t - t1 - 19 / 20 * fl
    print(
        f"5x a scalar leaves the 19 extra states {1e3 * left:.1f} ms beyond their convolutions for their"
        f" near-field sums, steps and online levels ({1e3 * left / 19:.2f} ms each); they take"
        f" {1e3 * now:.1f} ms ({1e3 * now / 19:.2f} ms each)"
    )


if __name__ == "__main__":
    main()
