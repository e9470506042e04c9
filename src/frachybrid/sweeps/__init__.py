"""Sweeps and Monte Carlo robustness studies (serial, local processes, Dask distributed).

>>> import frachybrid as fh
>>> r = fh.sweep("vehicle-fpi", samples=4, vary={"plant.subsystems[0]@0": "±20%"},
...              evaluate="quadratic", executor="serial")
>>> r.data.shape[0]
4
"""

from frachybrid.sweeps.cluster import WORKER_ENV, close_shared_cluster, local_cluster, shared_cluster
from frachybrid.sweeps.core import EVALUATIONS, EXECUTORS, SweepResult, run_chunk, sweep
from frachybrid.sweeps.params import (
    Distribution,
    LogNormal,
    Normal,
    Uniform,
    get_path,
    parse_distribution,
    parse_values,
    set_path,
)

__all__ = [
    "EVALUATIONS",
    "EXECUTORS",
    "WORKER_ENV",
    "Distribution",
    "LogNormal",
    "Normal",
    "SweepResult",
    "Uniform",
    "close_shared_cluster",
    "get_path",
    "local_cluster",
    "parse_distribution",
    "parse_values",
    "run_chunk",
    "set_path",
    "shared_cluster",
    "sweep",
]
