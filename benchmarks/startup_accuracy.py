"""Benchmark: the start-up block's starting weights in float64 against 40 digits, side by side.

Run: ``python benchmarks/startup_accuracy.py``.  Two systems whose start-up blocks are
ill-conditioned (six close correction exponents, starting weights up to 2e9):

* ``D^0.1 y = -y + 1`` (``1/(s^0.1+1)``), against Mittag-Leffler (pymittagleffler), max error over
  ``t <= 1 s``;
* ``(s^0.5+2)/(s^1.3+0.4 s^0.6+1)`` (orders 0.5, 0.1, 0.7), against the inverse Laplace transform
  (mpmath Talbot, 30 digits) at six times up to 2 s.

"float64" is the block as every block was solved before session 6 and as well-conditioned blocks
still are (float64 weights, numpy solve; ``AMPLIFICATION_LIMIT = inf`` forces it); "40-digit" is
the default for these blocks: weights computed in 40 digits, the block solved by the compiled
kernel with double-double refinement.  The last columns are the time of one ``fh.step`` of 0.05 s
(50 steps: the start-up dominates), best of 30, warm caches.
"""

from __future__ import annotations

import time

import numpy as np

import frachybrid as fh
from frachybrid.timesim import startup

DTS = (4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4)
TALBOT_T = (0.004, 0.02, 0.1, 0.5, 1.0, 2.0)


def talbot_reference() -> np.ndarray:
    """The unit-step response of the three-order system at ``TALBOT_T``: mpmath's Talbot inversion
    of ``G(s)/s`` in 30 digits (the values the tests record in ``TALBOT_STEP``)."""
    import mpmath

    mp = mpmath.MPContext()
    mp.dps = 30
    half, p13, p06, c04 = mp.mpf("0.5"), mp.mpf("1.3"), mp.mpf("0.6"), mp.mpf("0.4")

    def G(s: object) -> object:
        return (s**half + 2) / (s**p13 + c04 * s**p06 + 1) / s  # type: ignore[operator]

    return np.array([float(mp.invertlaplace(G, t, method="talbot")) for t in TALBOT_T])


TALBOT_Y = talbot_reference()


def errors(G: str, t_final: float, reference: object) -> list[float]:
    out = []
    for dt in DTS:
        r = fh.step(G, t_final, dt)
        out.append(float(reference(r, dt)))  # type: ignore[operator]
    return out


def ml_error(r: fh.TimeResponse, dt: float) -> float:
    from pymittagleffler import mittag_leffler

    t = np.asarray(r.t)[1:]
    y = 1.0 - np.real(mittag_leffler(-(t**0.1) + 0j, 0.1, 1.0))
    return float(np.max(np.abs(r.y[1:] - y)))


def talbot_error(r: fh.TimeResponse, dt: float) -> float:
    idx = [round(t / dt) for t in TALBOT_T]
    return float(np.max(np.abs(r.y[idx] - TALBOT_Y)))


def startup_time(G: str) -> float:
    fh.step(G, 0.05, 1e-3)
    best = float("inf")
    for _ in range(30):
        t0 = time.perf_counter()
        fh.step(G, 0.05, 1e-3)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    cases = [("1/(s^0.1+1)", 1.0, ml_error), ("(s^0.5+2)/(s^1.3+0.4*s^0.6+1)", 2.0, talbot_error)]
    default = startup.AMPLIFICATION_LIMIT
    print(f"{'system':<32}{'dt ms':>7}{'float64':>17}{'40-digit':>18}")
    timing = []
    for G, t_final, ref in cases:
        startup.AMPLIFICATION_LIMIT = float("inf")
        e64, t64 = errors(G, t_final, ref), startup_time(G)
        startup.AMPLIFICATION_LIMIT = default
        e40, t40 = errors(G, t_final, ref), startup_time(G)
        for dt, a, b in zip(DTS, e64, e40, strict=True):
            print(f"{G:<32}{1e3 * dt:>7.2f}{a:>17.2e}{b:>18.2e}")
        timing.append((G, t64, t40))
    print(f"\n{'system':<32}{'fh.step 50 steps, float64 ms':>30}{'40-digit ms':>13}{'ratio':>7}")
    for G, a, b in timing:
        print(f"{G:<32}{1e3 * a:>30.3f}{1e3 * b:>13.3f}{b / a:>7.2f}")


if __name__ == "__main__":
    main()
