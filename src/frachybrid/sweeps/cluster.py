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

``fh.sweep(executor="dask")`` without an address runs on :func:`shared_cluster`: one such cluster
per process and worker count, started by the first sweep that needs it, reused by the later ones
(starting a cluster took 1.0-2.9 s, more than a 64-case sweep gains from it) and closed when the
process exits or by :func:`close_shared_cluster`.

Several machines
----------------
Start a scheduler on one machine and workers on each (one thread per worker, one worker per
core)::

    dask scheduler --port 8786
    OMP_NUM_THREADS=1 dask worker tcp://HOST:8786 --nthreads 1 --nworkers 2

then ``fh.sweep(..., executor="dask", address="tcp://HOST:8786")``.  Every machine needs the same
frachybrid and numerical packages (the sweep's ``versions`` are this process's).  Such workers
keep their own Dask settings; for the speed of :func:`local_cluster`'s, start them with
``DASK_DISTRIBUTED__NANNY__PRE_SPAWN_ENVIRON='{"OMP_NUM_THREADS": 1}'`` (no
``MALLOC_TRIM_THRESHOLD_``) and ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False``.

>>> from frachybrid.sweeps import local_cluster  # doctest: +SKIP
>>> with local_cluster(2) as cluster:  # doctest: +SKIP
...     r = fh.sweep("servo-fpi", grid={"controller.lam": [0.7, 0.8]}, executor="dask",
...                  address=cluster.scheduler_address)
"""

from __future__ import annotations

import atexit
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress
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


#: The process's shared clusters and their clients, by (workers, processes).
_SHARED: dict[tuple[int, bool], tuple[Any, Any]] = {}
_SHARED_LOCK = threading.Lock()


def shared_cluster(workers: int = 2, *, processes: bool = True) -> Any:
    """A client of this process's shared :func:`local_cluster` with ``workers`` workers.

    Started on the first call (for each ``workers`` and ``processes``), reused by later calls while
    it runs (a cluster whose scheduler has stopped is started again) and closed at exit or by
    :func:`close_shared_cluster`.  ``fh.sweep(executor="dask")`` without an address uses it.

    Parameters
    ----------
    workers : int
        Number of workers, one thread each.
    processes : bool
        Workers in their own processes (default) or as threads of this process.

    Returns
    -------
    distributed.Client
        Connected to the shared cluster; do not close it (:func:`close_shared_cluster` does).

    Examples
    --------
    >>> from frachybrid.sweeps import shared_cluster, close_shared_cluster  # doctest: +SKIP
    >>> client = shared_cluster(2)  # doctest: +SKIP
    >>> shared_cluster(2) is client  # doctest: +SKIP
    True
    >>> close_shared_cluster()  # doctest: +SKIP
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError(f"workers must be a positive integer, got {workers!r}")
    key = (workers, bool(processes))
    with _SHARED_LOCK:
        have = _SHARED.get(key)
        if have is not None and _running(*have):
            return have[1]
        if have is not None:
            _close(*have)
        from distributed import Client

        cluster = local_cluster(workers, processes=processes)
        client = Client(cluster, set_as_default=False)
        if not _SHARED:
            atexit.register(close_shared_cluster)
        _SHARED[key] = (cluster, client)
        return client


def _running(cluster: Any, client: Any) -> bool:
    return str(getattr(cluster, "status", "")).endswith("running") and client.status == "running"


def _close(cluster: Any, client: Any) -> None:
    for thing in (client, cluster):
        with suppress(Exception):  # closing at exit: a cluster already gone is closed
            thing.close()


def close_shared_cluster() -> None:
    """Close the process's shared clusters (:func:`shared_cluster`); a later sweep starts anew.

    Examples
    --------
    >>> from frachybrid.sweeps import close_shared_cluster
    >>> close_shared_cluster()  # nothing to close: no sweep has started one
    """
    with _SHARED_LOCK:
        for cluster, client in list(_SHARED.values()):
            _close(cluster, client)
        _SHARED.clear()
