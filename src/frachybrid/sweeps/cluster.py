"""A Dask ``LocalCluster`` for sweeps, started without leaving traces in the caller's process.

Three defaults of ``distributed`` matter for sweeps of numerical cases:

* A nanny sets ``MALLOC_TRIM_THRESHOLD_=65536`` in its worker's environment (the
  ``distributed.nanny.pre-spawn-environ`` setting).  Setting that variable at all switches off
  glibc's *dynamic* mmap threshold, so every array above 128 KiB is ``mmap``-ed and unmapped again
  and each new array pays its page faults: measured 20 % more CPU per hybrid-simulation case
  (``python benchmarks/sweep.py``), which took a 2-worker cluster from 1.8x to 1.5x over
  serial.  :func:`local_cluster` leaves the variable out; the one-thread limits for OpenMP, MKL and
  OpenBLAS stay (one worker per core).
* A worker samples its task thread's stack every 10 ms (the statistical profiler) and runs its
  system monitor and event-loop tick every 0.5 s and 20 ms; on two cores these took the task
  thread off the CPU for 5-10 % of each case (wall against thread CPU time, measured per task).
  :data:`WORKER_CONFIG` turns the profiler off (there is no dashboard to show it) and samples
  the monitors less often: the 64-case benchmark went from 1.62-1.70x to 1.74-1.88x.
* The nanny writes those variables into the *parent's* ``os.environ`` before it spawns a worker
  and never restores them: after a sweep, a user's later subprocesses would have inherited
  ``OMP_NUM_THREADS=1``.  :func:`local_cluster` restores the environment once the workers run.

A cluster of your own (``dask worker`` on other machines) keeps its own settings; to get the same
speed, start its workers with ``distributed.nanny.pre-spawn-environ`` without
``MALLOC_TRIM_THRESHOLD_`` (see ``docs`` of :func:`frachybrid.sweep`).

>>> from frachybrid.sweeps import local_cluster  # doctest: +SKIP
>>> with local_cluster(2) as cluster:  # doctest: +SKIP
...     r = fh.sweep("servo-fpi", grid={"controller.lam": [0.7, 0.8]}, executor="dask",
...                  address=cluster.scheduler_address)
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from frachybrid.errors import ModelError

#: Environment variables a sweep's worker process gets before it starts (one thread per library).
WORKER_ENV: dict[str, str] = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


#: Dask settings of the workers :func:`local_cluster` starts (see the module's notes).
WORKER_CONFIG: dict[str, object] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.tick.interval": "200ms",
}


@contextmanager
def _environ_restored() -> Iterator[None]:
    saved = dict(os.environ)
    try:
        yield
    finally:
        for key in set(os.environ) - set(saved):
            del os.environ[key]
        os.environ.update(saved)


def local_cluster(workers: int = 2, *, processes: bool = True, **kwargs: Any) -> Any:
    """Start a ``distributed.LocalCluster`` tuned for sweeps (a context manager; close it after use).

    Parameters
    ----------
    workers : int
        Number of workers, one thread each.
    processes : bool
        Workers in their own processes (default) or as threads of this process.
    **kwargs
        Passed to ``LocalCluster`` (e.g. ``memory_limit``); ``dashboard_address`` defaults to
        ``None`` (no dashboard server).

    Returns
    -------
    distributed.LocalCluster
        Its workers' environment has :data:`WORKER_ENV` and no ``MALLOC_TRIM_THRESHOLD_``, their
        settings :data:`WORKER_CONFIG`; this process's ``os.environ`` is as it was before the call.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError(f"workers must be a positive integer, got {workers!r}")
    import dask
    from distributed import LocalCluster

    kwargs.setdefault("dashboard_address", None)
    with (
        _environ_restored(),
        dask.config.set({"distributed.nanny.pre-spawn-environ": dict(WORKER_ENV), **WORKER_CONFIG}),
    ):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes, **kwargs)
