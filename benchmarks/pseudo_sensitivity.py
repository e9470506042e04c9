"""Benchmark: the closed-loop frequency response of a reset loop against one simulation per frequency.

Run: ``python benchmarks/pseudo_sensitivity.py``.  For a PI+CgLp on a resonant plant and for a
fractional plant with a FORE it times, in the same process:

1. :func:`frachybrid.pseudo_sensitivity` at 1000 frequencies with 21 harmonics (``tol=None``, the
   issue's figure; goal <= 1 s on 2 cores), and with the default adaptive truncation (``tol=1e-4``);
2. the simulated check it replaces: the loop driven by ``sin ωt`` for 40 periods at 2000 points per
   period (``memory="keep"``) at a few frequencies, extrapolated to the 1000;

and prints the ratio, and the largest relative difference of the peaks at the simulated frequencies
(where two resets per period hold).
"""

from __future__ import annotations

import math
import time

import numpy as np

import frachybrid as fh

CASES = {
    "PI+CgLp on 1/(s^2+0.5s+1)": ("1/(s^2+0.5*s+1)", fh.pi_cglp(1.0, 0.2, 0.5, 50.0, 0.2)),
    "FORE on 1/(s^1.5+1.5s^0.5+1)": ("1/(s^1.5+1.5*s^0.5+1)", fh.fore(1.0, 0.0, k=2.0)),
}
W = np.logspace(-1, 2, 1000)
SIMULATED = [0.5, 2.0, 5.0, 20.0]


def simulated_peak(plant: str, C: fh.ResetController, w: float, periods: int = 40, ppp: int = 2000) -> float:
    T = 2 * math.pi / w
    res = fh.simulate(
        fh.Loop(plant, C, reference=lambda t: np.sin(w * t)), periods * T, T / ppp, memory="keep"
    )
    return float(np.max(np.abs(res.e[res.t >= (periods - 1) * T])))


def timed(fn, repeat: int = 3) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    for name, (plant, C) in CASES.items():
        loop = fh.Loop(plant, C)
        fh.pseudo_sensitivity(loop, W[:5], tol=None)  # warm-up (imports)
        t_fixed, _ = timed(lambda loop=loop: fh.pseudo_sensitivity(loop, W, tol=None))
        t_adapt, ps = timed(lambda loop=loop: fh.pseudo_sensitivity(loop, W), repeat=1)
        simulated_peak(plant, C, 1.0, periods=2)  # compile
        t0 = time.perf_counter()
        peaks = [simulated_peak(plant, C, w) for w in SIMULATED]
        t_sim = (time.perf_counter() - t0) / len(SIMULATED)
        check = fh.pseudo_sensitivity(loop, SIMULATED)
        ok = check.two_resets
        err = (
            np.max(np.abs(check.magnitude[ok] - np.array(peaks)[ok]) / np.array(peaks)[ok])
            if ok.any()
            else math.nan
        )
        print(f"{name}:")
        print(f"  pseudo_sensitivity, 1000 frequencies, 21 harmonics: {t_fixed:.3f} s (goal <= 1 s)")
        print(
            f"  adaptive (tol 1e-4, up to {int(ps.harmonics_used.max())} harmonics): {t_adapt:.3f} s"  # type: ignore[attr-defined]
        )
        print(f"  one simulation per frequency: {t_sim:.3f} s each, {1000 * t_sim:.0f} s for 1000")
        print(f"  ratio simulation / pseudo_sensitivity (21 harmonics): {1000 * t_sim / t_fixed:.0f}x")
        print(f"  largest relative peak difference at {SIMULATED} rad/s (two resets): {err:.2e}")


if __name__ == "__main__":
    main()
