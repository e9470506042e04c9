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

from dataclasses import dataclass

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


@dataclass(frozen=True)
class Case:
    alpha: float
    lam: float
    dt: float
    departure: float
    plain_taken: bool
    rms: tuple[float, float, float]  # corrected, default, plain
    end: tuple[float, float, float]


def grid(family: type[ProductTrapezoidal] | type[GrunwaldLetnikov]) -> list[Case]:
    """Every case of the grid with the method ``family``: weights kept, the default, plain."""
    out = []
    for alpha in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9):
        g = weights.correction_exponents(np.array([alpha]))
        m = len(weights.start_exponents(g, family.exact_exponents))
        for lam in (1.0, 10.0, 100.0, 1000.0):
            for dt in (1e-5, 1e-4, 1e-3, 1e-2):
                G = f"{lam}/(s^{alpha}+{lam})"
                rc, ec, yc = errors(G, dt, family(stiff_check=False), alpha, lam)
                rd, ed, yd = errors(G, dt, family(), alpha, lam)
                rp, ep, yp = errors(G, dt, family(starting_weights=False), alpha, lam)
                dep = startup.departure(yc[1 : m + 1], yp[1 : m + 1], np.zeros(1))
                out.append(
                    Case(alpha, lam, dt, dep, bool(np.array_equal(yd, yp)), (rc, rd, rp), (ec, ed, ep))
                )
    return out


def summary(name: str, cases: list[Case]) -> str:
    taken = [c for c in cases if c.plain_taken]
    end = [c.end[0] / c.end[1] for c in taken]
    rms = [c.rms[0] / c.rms[1] for c in taken]
    return (
        f"{name}: {len(taken)} of {len(cases)} cases take the plain rule: final error "
        f"{min(end):.1f}-{max(end):.0f}x smaller than with the weights kept; RMS "
        f"{min(rms):.2f}-{max(rms):.1f}x (smaller in {sum(r > 1 for r in rms)})"
    )


def main() -> None:
    head = f"{'alpha':>5} {'lam':>6} {'dt':>7} {'s':>8} {'depart':>8} {'start':>9}"
    print(
        f"{head} | {'rms: corrected':>14} {'default':>8} {'plain':>8} | {'end: corrected':>14} {'default':>8} {'plain':>8}"
    )
    trapezoid = grid(ProductTrapezoidal)
    for c in trapezoid:
        kind = "plain" if c.plain_taken else "corrected"
        print(
            f"{c.alpha:5.1f} {c.lam:6.0f} {c.dt:7.0e} {c.dt**c.alpha * c.lam:8.2e} {c.departure:8.2e} "
            f"{kind:>9} | {c.rms[0]:14.2e} {c.rms[1]:8.2e} {c.rms[2]:8.2e} | "
            f"{c.end[0]:14.2e} {c.end[1]:8.2e} {c.end[2]:8.2e}"
        )
    print("\n" + summary("trapezoidal", trapezoid))
    kept_worse = sum(not c.plain_taken and c.end[1] > 1.5 * c.end[2] for c in trapezoid)
    print(f"{kept_worse} cases keep the weights with a final error above 1.5x the plain rule's")
    print(summary("gl", grid(GrunwaldLetnikov)))


if __name__ == "__main__":
    main()
