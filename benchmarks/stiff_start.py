"""Benchmark: Lubich's starting weights on stiff starts, with and without the departure check.

Run: ``python benchmarks/stiff_start.py`` (about 5 s).  ``D^α y = -λ y + λ`` (the step response
of ``λ/(s^α + λ)``), α = 0.1-0.9, λ = 1-1000, dt = 1e-5-1e-2, 1000 steps, against Mittag-Leffler
(pymittagleffler).  For each case it prints the
step stiffness ``s = h^α λ``, the departure of the corrected start-up block from the plain rule's
(``timesim.startup.departure``), whether the default drops the starting weights (departure > 0.5:
"plain"), and the RMS and final errors of

* ``corrected``: the starting weights always kept (``ProductTrapezoidal(stiff_check=False)``, the
  behaviour before session 6);
* ``default``: the departure check (session 6);
* ``plain``: ``"trapezoidal-plain"`` (no starting weights).

A last line summarises the same grid for Grünwald-Letnikov with starting weights (``"gl"``).

The starting weights assume the solution's expansion in powers ``t^γ`` holds over the first steps.
On a grid coarse against the fastest state (``s >> 1``) it does not: the corrected first steps
are off by O(1), and for orders near 1 the error decays slowly over the whole run.
"""

from __future__ import annotations

import numpy as np
from pymittagleffler import mittag_leffler

import frachybrid as fh
from frachybrid.timesim import startup, weights
from frachybrid.timesim.methods import GrunwaldLetnikov, ProductTrapezoidal

N = 1000


def exact(alpha: float, lam: float, t: np.ndarray) -> np.ndarray:
    return 1.0 - np.real(mittag_leffler(-lam * t**alpha + 0j, alpha, 1.0))


def errors(G: str, dt: float, method: object, alpha: float, lam: float) -> tuple[float, float, np.ndarray]:
    r = fh.step(G, N * dt, dt, method=method)  # type: ignore[arg-type]
    t = np.asarray(r.t)[1:]
    e = np.abs(np.asarray(r.y)[1:] - exact(alpha, lam, t))
    return float(np.sqrt(np.mean(e**2))), float(e[-1]), np.asarray(r.y)


def main() -> None:
    head = f"{'alpha':>5} {'lam':>6} {'dt':>7} {'s':>8} {'depart':>8} {'start':>9}"
    print(
        f"{head} | {'rms: corrected':>14} {'default':>8} {'plain':>8} | {'end: corrected':>14} {'default':>8} {'plain':>8}"
    )
    dropped: list[tuple[float, float]] = []  # (final error ratio, RMS ratio) corrected / default
    kept_worse = 0
    for alpha in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9):
        g = weights.correction_exponents(np.array([alpha]))
        m = len(weights.start_exponents(g, (0.0, 1.0)))
        for lam in (1.0, 10.0, 100.0, 1000.0):
            for dt in (1e-5, 1e-4, 1e-3, 1e-2):
                G = f"{lam}/(s^{alpha}+{lam})"
                rc, ec, yc = errors(G, dt, ProductTrapezoidal(stiff_check=False), alpha, lam)
                rd, ed, yd = errors(G, dt, ProductTrapezoidal(), alpha, lam)
                rp, ep, yp = errors(G, dt, ProductTrapezoidal(starting_weights=False), alpha, lam)
                dep = startup.departure(yc[1 : m + 1], yp[1 : m + 1], np.zeros(1))
                kind = "plain" if np.array_equal(yd, yp) else "corrected"
                if kind == "plain":
                    dropped.append((ec / ed, rc / rd))
                elif ed > 1.5 * ep:
                    kept_worse += 1
                print(
                    f"{alpha:5.1f} {lam:6.0f} {dt:7.0e} {dt**alpha * lam:8.2e} {dep:8.2e} {kind:>9} | "
                    f"{rc:14.2e} {rd:8.2e} {rp:8.2e} | {ec:14.2e} {ed:8.2e} {ep:8.2e}"
                )
    end = [a for a, _ in dropped]
    rms = [b for _, b in dropped]
    print(
        f"\n{len(dropped)} of 144 cases take the plain rule: final error {min(end):.1f}-{max(end):.0f}x "
        f"smaller than with the weights kept; RMS {min(rms):.2f}-{max(rms):.1f}x "
        f"(smaller in {sum(r > 1 for r in rms)})"
    )
    print(f"{kept_worse} cases keep the weights with a final error above 1.5x the plain rule's")
    # Grünwald-Letnikov with starting weights, the same grid: summary only
    gl_dropped: list[tuple[float, float]] = []
    for alpha in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9):
        for lam in (1.0, 10.0, 100.0, 1000.0):
            for dt in (1e-5, 1e-4, 1e-3, 1e-2):
                G = f"{lam}/(s^{alpha}+{lam})"
                rc, ec, _ = errors(G, dt, GrunwaldLetnikov(stiff_check=False), alpha, lam)
                rd, ed, yd = errors(G, dt, GrunwaldLetnikov(), alpha, lam)
                _, _, yp = errors(G, dt, GrunwaldLetnikov(starting_weights=False), alpha, lam)
                if np.array_equal(yd, yp):
                    gl_dropped.append((ec / ed, rc / rd))
    end = [a for a, _ in gl_dropped]
    rms = [b for _, b in gl_dropped]
    print(
        f"gl: {len(gl_dropped)} of 144 cases take the plain rule: final error {min(end):.1f}-{max(end):.0f}x "
        f"smaller; RMS {min(rms):.2f}-{max(rms):.1f}x (smaller in {sum(r > 1 for r in rms)})"
    )


if __name__ == "__main__":
    main()
