"""Benchmark: vehicle FPI tuning from 16 Sobol starts; the phase-difference test over 1e4 frequencies;
tuning for 50 plants, and one spec evaluation against the naive evaluation it replaces.

Run: ``python benchmarks/tuning.py``. Prints best-of-3 wall times on this machine.

The naive evaluation is what a user would write with the public API: ``fh.margins(K * G)`` for the
phase margin and crossover of every plant (a sweep per plant) plus ``fh.quadratic_stability``.
The tuner evaluates the phase at the one frequency the spec names, with the plants' frequency
responses cached, and the quadratic-stability spec by the maximum phase difference alone.
"""

from __future__ import annotations

import time

import numpy as np

import frachybrid as fh
from frachybrid.design.tuning import _shortcut_specs

PLANTS = [fh.tf("4.39/(s+0.1746)"), fh.tf("4.45/(s+0.445)")]


def best(fn, repeat: int = 3) -> float:
    out = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def main() -> None:
    K = fh.fpi(0.15, 0.07, 0.71)
    fh.quadratic_stability(PLANTS, K)  # warm caches
    t_q = best(lambda: fh.quadratic_stability(PLANTS, K, n_omega=10_000, refine=False), 10)
    t_qr = best(lambda: fh.quadratic_stability(PLANTS, K, n_omega=10_000), 10)
    print(
        f"phase-difference test, 1e4 frequencies: {1e3 * t_q:.2f} ms (with refinement of the maximum "
        f"and both closed-loop stability tests: {1e3 * t_qr:.2f} ms)"
    )
    for family in ("fpi", "pid"):
        t = best(
            lambda family=family: fh.tune_switching(
                PLANTS, family, phase_margin=80, crossover=0.8, n_starts=16
            )
        )
        r = fh.tune_switching(PLANTS, family, phase_margin=80, crossover=0.8, n_starts=16)
        print(
            f"vehicle {family.upper()} tuning, 16 starts: {t:.2f} s, feasible={r.feasible}, "
            f"{r.diagnostics['function_evaluations']} evaluations, {r.diagnostics['feasible_candidates']}/16 "
            f"starts feasible"
        )

    ks, poles = np.linspace(4.39, 4.45, 50), np.linspace(0.1746, 0.445, 50)
    plants = [fh.tf(f"{k}/(s+{a})") for k, a in zip(ks, poles, strict=True)]
    t = best(lambda: fh.tune_switching(plants, "fpi", phase_margin=80, crossover=0.8, n_starts=16), 1)
    r = fh.tune_switching(plants, "fpi", phase_margin=80, crossover=0.8, n_starts=16)
    pm, wc = (row for row in r.table if row.name in ("phase_margin", "gain_crossover"))
    print(
        f"50 plants (k 4.39..4.45, pole 0.1746..0.445), FPI, 16 starts: {t:.2f} s, feasible={r.feasible}, "
        f"{r.diagnostics['function_evaluations']} evaluations; the specs met: PM {pm.achieved:.4f} deg on "
        f"the worst plant, |L(j0.8)| {wc.achieved:+.1e} dB (invariant); this member of the one-parameter "
        f"family of solutions: { {k: round(v, 5) for k, v in r.parameters.items()} }"
    )
    specs = _shortcut_specs({"phase_margin": 80, "crossover": 0.8})
    K = r.controller
    [sp.evaluate(K, plants) for sp in specs]
    t_ours = best(lambda: [sp.evaluate(K, plants) for sp in specs], 10)

    def naive() -> None:
        for G in plants:
            fh.margins(K * G)
        fh.quadratic_stability(plants, K)

    t_naive = best(naive, 3)
    print(
        f"one evaluation of the specs for 50 plants: {1e3 * t_ours:.1f} ms; naive (margins per plant + "
        f"quadratic_stability): {1e3 * t_naive:.0f} ms; ratio {t_naive / t_ours:.0f}x"
    )


if __name__ == "__main__":
    main()
