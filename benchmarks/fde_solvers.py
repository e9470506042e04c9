"""Benchmark: D^a y = -y + 1, y(0) = 0 on [0, 10] — frachybrid vs pycaputo and a plain FFT-PECE.

Run: ``python benchmarks/fde_solvers.py [--quick]`` (pycaputo from the ``bench`` extra; skipped if
absent).  Everything is measured side by side in this process (warm JIT, best of 3; pycaputo once).

Tables:

1. linear solver (``fh.solve_fde(A, ...)``, i.e. ``fh.step``'s engine) vs pycaputo's PECE
   (``evolve(m, dtinit=dt)``, so that its grid is the intended one), with the max error against
   the Mittag-Leffler solution;
2. nonlinear solver (``fh.solve_fde(f, ...)``, PECE with one corrector) vs the same PECE scheme
   written as a 30-line numpy/scipy program (one FFT convolution of the whole history per step
   block, below) and vs ``fh.step`` per step at equal N.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pymittagleffler import mittag_leffler
from scipy.signal import fftconvolve

import frachybrid as fh
from frachybrid.timesim.methods import get_method
from frachybrid.timesim.weights import rectangle_weights


def exact(a: float, t: np.ndarray) -> np.ndarray:
    return 1 - np.real(mittag_leffler(-(t**a) + 0j, a, 1.0))


def best(fn, repeat: int = 3) -> tuple[float, object]:
    out = None
    tmin = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        tmin = min(tmin, time.perf_counter() - t0)
    return tmin, out


def linear(a: float, n: int, method: str) -> tuple[float, float]:
    el, r = best(lambda: fh.solve_fde([[-1.0]], a, [0.0], 10.0, 10.0 / n, np.ones((n + 1, 1)), method=method))
    return el, float(np.max(np.abs(r.y - exact(a, r.t))))  # type: ignore[attr-defined]


def pycaputo_pece(a: float, n: int) -> tuple[float, float] | None:
    try:
        from pycaputo.controller import make_fixed_controller
        from pycaputo.derivatives import CaputoDerivative
        from pycaputo.events import StepCompleted
        from pycaputo.fode.caputo import PECE
        from pycaputo.stepping import evolve
    except ImportError:
        return None
    dt = 10.0 / n

    def run():
        m = PECE(
            ds=(CaputoDerivative(a),),
            control=make_fixed_controller(dt, tstart=0.0, tfinal=10.0),
            source=lambda t, y: -y + 1.0,
            y0=(np.zeros(1),) if a <= 1 else (np.zeros(1), np.zeros(1)),
            corrector_iterations=1,
        )
        ts, ys = [0.0], [0.0]
        for ev in evolve(m, dtinit=dt):  # the intended grid t_n = n dt
            if isinstance(ev, StepCompleted):
                ts.append(ev.t)
                ys.append(float(ev.y[0]))
        return np.array(ts), np.array(ys)

    el, (t, y) = best(run, 1)  # type: ignore[misc]
    return el, float(np.max(np.abs(y - exact(a, t))))


def naive_fft_pece(a: float, n: int, leaf: int = 64) -> np.ndarray:
    """The PECE scheme of ``fh.solve_fde(f, ...)`` (trapezoid corrector, rectangle predictor, one
    corrector) in plain numpy/scipy: recursive halving, one ``fftconvolve`` per split."""
    dt = 10.0 / n
    wc, sc = get_method("trapezoidal").weights(a, n)
    wp = rectangle_weights(a, n)
    ha = dt**a
    f = lambda y: 1.0 - y  # noqa: E731
    y = np.zeros(n + 1)
    F = np.zeros(n + 1)
    F[0] = f(0.0)
    hc = (wc + sc) * F[0]
    hp = wp * F[0]
    W = np.vstack([wc, wp])

    def split(n1: int, n2: int) -> None:
        if n2 - n1 <= leaf:
            for k in range(n1, n2):
                lags = k - np.arange(n1, k)
                yp = ha * (hp[k] + wp[lags] @ F[n1:k])
                yk = ha * (hc[k] + wc[lags] @ F[n1:k] + wc[0] * f(yp))
                y[k], F[k] = yk, f(yk)
            return
        mid = (n1 + n2) // 2
        split(n1, mid)
        conv = fftconvolve(F[n1:mid][None, :], W[:, : n2 - n1], axes=1)
        hc[mid:n2] += conv[0, mid - n1 : n2 - n1]
        hp[mid:n2] += conv[1, mid - n1 : n2 - n1]
        split(mid, n2)

    split(1, n + 1)
    return y


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller N (a smoke run)")
    args = ap.parse_args()
    big = 100_000 if args.quick else 1_000_000
    linear(0.5, 1000, "trapezoidal")  # warm the JIT
    print("1. linear solver vs pycaputo PECE (evolve(m, dtinit=dt))")
    print(
        f"{'a':>4} {'N':>8} {'method':>18} {'ours s':>9} {'max err':>9} {'pycaputo s':>10} {'its err':>9} {'ratio':>7}"
    )
    for a in (0.5, 0.8, 1.5):
        for n in (1_000, 10_000, 100_000):
            peer = pycaputo_pece(a, n) if n <= 10_000 else None
            for method in ("trapezoidal", "trapezoidal-plain", "gl"):
                el, err = linear(a, n, method)
                line = f"{a:4} {n:8d} {method:>18} {el:9.4f} {err:9.2e}"
                if peer is not None and method == "trapezoidal":
                    line += f" {peer[0]:10.3f} {peer[1]:9.2e} {peer[0] / el:7.0f}"
                print(line)

    print()
    print(
        "2. nonlinear PECE (one corrector): fh.solve_fde(f) vs the same scheme in plain numpy, and vs fh.step"
    )
    print(
        f"{'a':>4} {'N':>8} {'ours s':>8} {'us/step':>8} {'max err':>9} {'naive s':>8} {'naive err':>9} "
        f"{'naive/ours':>10} {'step s':>7} {'ours/step':>9}"
    )
    f = lambda t, y: 1.0 - y  # noqa: E731
    for a in (0.5, 0.8):
        for n in (10_000, 100_000, big):
            fh.solve_fde(f, a, [0.0], 10.0, 10.0 / 1000, jit=True)  # compiled once (cached per f)
            el, r = best(lambda a=a, n=n: fh.solve_fde(f, a, [0.0], 10.0, 10.0 / n, jit=True))
            err = float(np.max(np.abs(r.y - exact(a, r.t))))  # type: ignore[attr-defined]
            el_n, yn = best(lambda a=a, n=n: naive_fft_pece(a, n), 1)
            err_n = float(np.max(np.abs(yn - exact(a, r.t))))  # type: ignore[attr-defined,arg-type]
            el_s, _ = best(lambda a=a, n=n: fh.step(f"1/(s^{a}+1)", 10.0, 10.0 / n))
            print(
                f"{a:4} {n:8d} {el:8.3f} {1e6 * el / n:8.2f} {err:9.2e} {el_n:8.3f} {err_n:9.2e} "
                f"{el_n / el:10.1f} {el_s:7.3f} {el / el_s:9.2f}"
            )
    t0 = time.perf_counter()
    fh.solve_fde(lambda t, y: 1.0 - y, 0.8, [0.0], 10.0, 1e-4, jit=True)
    print(f"first call with a new f (numba compiles it), N=1e5: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
