"""Benchmark: a 64-case α × P_reset hybrid sweep, serial vs 2 local processes vs a 2-worker LocalCluster.

Run: ``python benchmarks/sweep.py`` (``dask[distributed]`` from the ``dask`` extra).  Prints, measured
in this run: cases per second for each executor, the speed-up against serial, the fixed start-up
of the executor, and its per-case overhead: the marginal cost per case of a trivial evaluation (a
callable returning a constant; 64 and 256 cases, the difference divided by 192), as a percentage
of a typical case.  The LocalCluster is started once (its start-up is printed) and joined by
address, as a user keeps a cluster between sweeps; it is started by
:func:`frachybrid.sweeps.local_cluster`, as ``fh.sweep`` starts its own.  Times are medians of 3.  Goals (issue 16): speed-up at least 1.7× with
2 workers, per-case overhead at most 5 % of a typical case.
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
    from frachybrid.sweeps import local_cluster

    n = 64
    warm = {"controller.alpha": [0.6, 0.7, 0.8, 0.9], "controller.p_reset": [0.3, 0.6]}
    print(
        f"{'executor':>22} {'s':>7} {'cases/s':>8} {'speed-up':>9} {'start-up s':>10} "
        f"{'overhead/case ms':>17} {'% of a case':>11}"
    )
    base = None
    cluster = None
    for ex in ("serial", "processes", "dask"):
        addr = None
        if ex == "dask":  # started after the local runs, so that its processes do not share their cores
            t0 = time.perf_counter()
            cluster = local_cluster(2)  # fh.sweep's own LocalCluster: see frachybrid.sweeps.cluster
            startup_cluster = time.perf_counter() - t0
            from distributed import Client

            addr = Client(cluster)  # one client for all the sweeps, as a user keeps one
        run(
            ex, ["metrics", "limit_cycle"], warm, addr, 1
        )  # imports and compiled kernels loaded in every worker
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
    print(f"LocalCluster start-up (once; the sweeps join it by address): {startup_cluster:.2f} s")
    if cluster is not None:
        cluster.close()


if __name__ == "__main__":
    main()
