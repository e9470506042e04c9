"""Benchmark: a 64-case α × P_reset hybrid sweep, serial vs 2 local processes vs a 2-worker LocalCluster.

Run: ``python benchmarks/sweep.py`` (``dask[distributed]`` from the ``dask`` extra).  Prints, measured
in this run: cases per second for each executor, the speed-up against serial, the fixed start-up
of the executor, and its per-case overhead: the marginal cost per case of a trivial evaluation (a
callable returning a constant; 64 and 256 cases, the difference divided by 192), as a percentage
of a typical case.  The Dask sweeps give no address: the first starts the process's shared
LocalCluster (:func:`frachybrid.sweeps.shared_cluster`; that first sweep's time is printed) and
the later ones reuse it.  Times are medians of 3.  Goals: speed-up at least 1.7x with 2 workers,
per-case overhead at most 5 % of a typical case (issue 16); a later 64-case Dask sweep at least
1.8x serial (issue 32).
"""

from __future__ import annotations

import time

import numpy as np

import frachybrid as fh

GRID = {
    "controller.alpha": list(np.linspace(0.55, 1.0, 8)),
    "controller.p_reset": list(np.linspace(0.2, 0.9, 8)),
}
BASE = {
    "name": "servo-pi-ci",
    "plant": {"model": "0.93/(0.61*s+1)"},
    "controller": {"kind": "pi_ci", "kp": 1.6, "ti": 1.6 / 18.5, "p_reset": 0.5, "alpha": 0.8},
    "simulation": {"t_final": 8.0, "dt": 2e-4},
}
BIG = {
    "controller.alpha": list(np.linspace(0.55, 1.0, 16)),
    "controller.p_reset": list(np.linspace(0.2, 0.9, 16)),
}


def trivial(s: object) -> dict[str, float]:
    return {"x": 1.0}


def run(
    executor: str,
    evaluate: object,
    grid: dict[str, list[float]] = GRID,
    address: object = None,
    chunk_size: int = 4,
) -> float:
    from frachybrid.scenario import parse

    t0 = time.perf_counter()
    fh.sweep(
        parse(BASE),
        grid=grid,
        evaluate=evaluate,
        executor=executor,
        workers=2,
        chunk_size=chunk_size,
        progress=False,
        address=address,
    )
    return time.perf_counter() - t0


def main() -> None:
    from frachybrid.sweeps import close_shared_cluster

    n = 64
    warm = {"controller.alpha": [0.6, 0.7, 0.8, 0.9], "controller.p_reset": [0.3, 0.6]}
    print(
        f"{'executor':>22} {'s':>7} {'cases/s':>8} {'speed-up':>9} {'start-up s':>10} "
        f"{'overhead/case ms':>17} {'% of a case':>11}"
    )
    base = None
    first_dask = 0.0
    for ex in ("serial", "processes", "dask"):
        addr = None
        t0 = time.perf_counter()  # the shared cluster starts after the local runs (no shared cores)
        run(ex, ["metrics", "limit_cycle"], warm, addr, 1)  # imports and kernels loaded in every worker
        first_dask = time.perf_counter() - t0 if ex == "dask" else first_dask
        el = float(np.median([run(ex, ["metrics", "limit_cycle"], address=addr) for _ in range(3)]))
        t_small = run(ex, trivial, address=addr)
        t_big = run(ex, trivial, BIG, address=addr)
        per_case = (t_big - t_small) / (256 - 64)
        start = max(t_small - 64 * per_case, 0.0)
        base = base or el
        case = base / n  # a typical case, serial
        label = {"serial": "serial", "processes": "2 processes", "dask": "LocalCluster, 2 workers"}[ex]
        print(
            f"{label:>22} {el:7.2f} {n / el:8.1f} {base / el:9.2f} {start:10.2f} {1e3 * per_case:17.2f} "
            f"{100 * per_case / case:11.1f}"
        )
    print(f"first Dask sweep (8 cases, starting the shared LocalCluster): {first_dask:.2f} s")
    close_shared_cluster()


if __name__ == "__main__":
    main()
