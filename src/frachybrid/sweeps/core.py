"""Sweeps and Monte Carlo studies over scenarios: serial, local processes, or a Dask cluster.

Each case is a pure function of the sweep's specification, the seed and the case's index: its
parameters are set in a copy of the base scenario (grid values, or draws from
``numpy.random.default_rng([seed, index])``), the scenario is validated, and the chosen
evaluations run.  Cases are grouped into chunks (one task each); results are placed by case
index, so they are bit-identical whatever the executor, the number of workers or the order of
completion; a case runs with one BLAS and one FFT thread under every executor (serial too), since
a multi-threaded reduction sums in another order.  Chunks are cut from the number of cases alone
(:func:`default_chunk_size`), so a sweep resumes under any ``workers`` or executor.

A case that fails (an invalid value, a model a method refuses) is a row of data: ``status`` is
``"error"`` (a frachybrid error) or ``"internal-error"`` (any other exception) and ``message`` says
why; the other cases go on, and a :class:`~frachybrid.SweepWarning` reports the failures at the
end (:attr:`SweepResult.errors` lists them).  Only a sweep whose every case failed raises.

With ``out=DIR`` every chunk is written as ``DIR/chunks/chunk-NNNNNN.parquet`` as it completes (a
temporary file, flushed to disk and renamed), each tagged with the sweep's fingerprint, and a sweep
started again with the same specification skips the chunks on disk.  ``DIR/sweep.json`` is written
the same way; a damaged one (empty, truncated) is rewritten, and a damaged chunk is recomputed,
each with a warning.  Worker processes exit when the sweep's process dies (even by ``kill -9``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from frachybrid._process import exit_with_parent
from frachybrid.errors import ModelError, ScenarioError
from frachybrid.sweeps.params import Distribution, get_path, parse_distribution, set_path

__all__ = ["EVALUATIONS", "EXECUTORS", "SweepResult", "sweep"]

EVALUATIONS = ("metrics", "margins", "quadratic", "limit_cycle", "specs")
EXECUTORS = ("serial", "processes", "dask")
#: Cases per sweep (the assembled result holds them all; larger studies are split).
MAX_CASES = 10**7


# ----------------------------------------------------------------------------- evaluations
def _eval_metrics(s: Any, r: Any) -> dict[str, Any]:
    m = r.metrics()
    out: dict[str, Any] = {k: float(m[k]) for k in m if k not in ("window", "limit_cycle")}
    out["resets"] = int(r.reset_times.size)
    out["switches"] = int(r.switch_times.size)
    g = r.growth
    out["diverged"] = r.diverged is not None or bool(g is not None and g.flagged)
    out["growth"] = float("nan") if g is None else g.ratio
    out["growth_verdict"] = "" if g is None else g.verdict
    return out


def _eval_limit_cycle(s: Any, r: Any) -> dict[str, Any]:
    lc = r.metrics()["limit_cycle"]
    return {
        "limit_cycle": bool(lc["detected"]),
        "limit_cycle_verdict": str(lc["verdict"]),
        "limit_cycle_period": float(lc["period"]),
    }


def _eval_margins(st: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    report = st.margins()
    for i, m in enumerate(report.per_subsystem):
        out[f"pm_deg_{i}"] = float(m.phase_margin)
        out[f"wc_{i}"] = float(m.gain_crossover)
    out["pm_min_deg"] = float(report.worst.phase_margin)
    return out


def _eval_quadratic(st: Any) -> dict[str, Any]:
    q = st.quadratic()
    if q.skipped is not None:
        raise ModelError(f"evaluate='quadratic': {q.skipped}")
    return {
        "max_phase_difference_deg": float(q.max_phase_difference_deg),
        "quadratically_stable": bool(q.stable),
    }


def _eval_specs(st: Any) -> dict[str, Any]:
    report = st.specs()
    out: dict[str, Any] = {f"spec{k}_{v.name}": bool(v.passed) for k, v in enumerate(report.values)}
    out["all_specs"] = report.all_pass
    return out


#: The evaluations of a scenario's frequency-domain study (:class:`frachybrid.scenario.study.Study`).
_STUDY_EVALUATIONS: dict[str, Callable[[Any], dict[str, Any]]] = {
    "margins": _eval_margins,
    "quadratic": _eval_quadratic,
    "specs": _eval_specs,
}


def _evaluate_case(spec: _Spec, index: int) -> dict[str, Any]:
    params = spec.case_parameters(index)
    if spec.base_fn is not None:
        from frachybrid.hybrid.simulate import simulate

        loop = spec.base_fn(**params)
        r = simulate(loop, **spec.sim)
        out: dict[str, Any] = {}
        for name in spec.evaluate:
            if name == "metrics":
                out.update(_eval_metrics(None, r))
            elif name == "limit_cycle":
                out.update(_eval_limit_cycle(None, r))
            else:
                raise ModelError(
                    f"evaluate={name!r} needs a scenario as the base (a function gives loops only)"
                )
        return {**params, **out}
    from frachybrid.scenario import parse

    data = spec.base
    for path, value in params.items():
        data = set_path(data, path, value)
    if spec.sim:
        data = {**data, "simulation": {**data.get("simulation", {}), **spec.sim}}
    s = parse(data, f"case {index}")
    from frachybrid.scenario.study import Study

    study = Study(s)
    out = {}
    result = None
    if callable(spec.evaluate_fn):
        out.update(spec.evaluate_fn(s))
    for name in spec.evaluate:
        if name in ("metrics", "limit_cycle"):
            if result is None:
                from frachybrid.scenario.run import simulate as run_scenario

                result, _ = run_scenario(s)
            out.update(_eval_metrics(s, result) if name == "metrics" else _eval_limit_cycle(s, result))
        else:
            out.update(_STUDY_EVALUATIONS[name](study))
    return {**params, **out}


def _case_row(spec: _Spec, index: int) -> dict[str, Any]:
    """One case as a row: its results with ``status = "ok"``, or its parameters and the error."""
    from frachybrid.errors import FrachybridError

    try:
        return {"case": index, **_evaluate_case(spec, index), "status": "ok", "message": ""}
    except FrachybridError as exc:
        status, message = "error", f"{type(exc).__name__}: {exc}"
    except Exception as exc:
        status, message = "internal-error", f"{type(exc).__name__}: {exc}"
    try:
        params: dict[str, Any] = spec.case_parameters(index)
    except Exception:
        params = {}
    return {"case": index, **params, "status": status, "message": message}


def run_chunk(spec: _Spec, indices: Sequence[int]) -> list[dict[str, Any]]:
    """Evaluate a chunk of cases (the unit of work of every executor; picklable).  A failing case
    becomes a row with its ``status`` and ``message`` (see the module's notes)."""
    return [_case_row(spec, int(i)) for i in indices]


def run_chunk_single_threaded(spec: _Spec, indices: Sequence[int]) -> list[dict[str, Any]]:
    """:func:`run_chunk` with the BLAS thread pools and the FFTs limited to one thread while it runs.

    Parallel workers are one per core: BLAS threads of their own would oversubscribe the cores
    (OpenBLAS threads spin while they wait; measured 3-5x slower cases on 2 cores), and so would
    the threads of long transforms (:func:`frachybrid.timesim.fft.threads`).  The limits are
    lifted when the chunk is done, so a worker of a user's cluster is left as it was.
    """
    from frachybrid.timesim import fft

    with fft.threadpool_controller().limit(limits=1, user_api="blas"), fft.use(threads=1):
        return run_chunk(spec, indices)


# ----------------------------------------------------------------------------- the specification
@dataclass(frozen=True)
class _Spec:
    base: dict[str, Any]
    grid: tuple[tuple[str, tuple[float, ...]], ...]
    samples: int | None
    dists: tuple[tuple[str, Distribution], ...]
    seed: int
    evaluate: tuple[str, ...]
    sim: dict[str, Any] = field(default_factory=dict)
    base_fn: Callable[..., Any] | None = None
    evaluate_fn: Callable[[Any], dict[str, Any]] | None = None

    @property
    def n_cases(self) -> int:
        if self.samples is not None:
            return self.samples
        return int(np.prod([len(v) for _, v in self.grid])) if self.grid else 1

    def case_parameters(self, index: int) -> dict[str, float]:
        if self.samples is not None:
            rng = np.random.default_rng([self.seed, index])
            return {path: d.draw(rng, self._base_value(path)) for path, d in self.dists}
        shape = [len(v) for _, v in self.grid]
        idx = np.unravel_index(index, shape) if shape else ()
        return {path: float(values[i]) for (path, values), i in zip(self.grid, idx, strict=True)}

    def _base_value(self, path: str) -> float:
        if self.base_fn is not None:
            return 1.0
        return get_path(self.base, path)

    def fingerprint(self) -> str:
        text = json.dumps(
            {
                "base": self.base,
                "grid": self.grid,
                "samples": self.samples,
                "dists": [(p, repr(d)) for p, d in self.dists],
                "seed": self.seed,
                "evaluate": self.evaluate,
                "sim": self.sim,
                "fn": getattr(self.base_fn, "__qualname__", None),
                "efn": getattr(self.evaluate_fn, "__qualname__", None),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- the result
@dataclass(frozen=True)
class SweepResult:
    """Result of :func:`sweep`.

    Attributes
    ----------
    data : xarray.Dataset or pandas.DataFrame
        A grid gives a ``Dataset`` with one dimension per grid parameter (named by its path);
        samples give a ``DataFrame`` with one row per case: the drawn parameters, then the
        evaluated quantities.
    kind : {"grid", "samples"}
    seed : int
    versions : dict
        frachybrid and the numerical packages.
    parameters : tuple of str
        The swept paths.
    elapsed : float
        Seconds.
    executor : str
    flags : tuple of str
        The boolean columns (``bool``, or float 1/0/NaN when cases failed).

    Every row has ``status`` (``"ok"``, ``"error"``, ``"internal-error"``) and ``message``;
    :attr:`errors` lists the failed cases.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.sweep("vehicle-fpi", grid={"controller.kp": [0.1, 0.2]}, executor="serial", progress=False)
    >>> r.kind, r.data["ise"].shape, len(r.errors)  # one value per grid point, no failed case
    ('grid', (2,), 0)
    """

    data: Any
    kind: str
    seed: int
    versions: dict[str, Any]
    parameters: tuple[str, ...]
    elapsed: float = 0.0
    executor: str = "serial"
    flags: tuple[str, ...] = ()

    def to_pandas(self) -> Any:
        """One row per case (a grid's dimensions become columns, after its ``case`` index)."""
        if self.kind == "samples":
            return self.data
        df = self.data.to_dataframe().reset_index()  # C order over the dimensions: the case index
        df.insert(0, "case", np.arange(len(df)))
        return df

    @property
    def errors(self) -> Any:
        """The failed cases: a DataFrame of ``case``, their parameters, ``status`` and ``message``
        (empty when every case ran)."""
        df = self.to_pandas()
        if "status" not in df:
            return df.iloc[:0]
        bad = df[df["status"] != "ok"]
        keep = [c for c in ("case", *self.parameters, "status", "message") if c in bad.columns]
        return bad[keep] if keep else bad

    def probability(self, column: str) -> float:
        """Fraction of the cases that ran (``status == "ok"``) where the boolean ``column`` holds
        (NaN when no case ran)."""
        df = self.to_pandas()
        if column not in df:
            raise ModelError(f"no column {column!r}; have {', '.join(map(str, df.columns))}")
        ran = df[df["status"] == "ok"] if "status" in df else df
        return float(np.mean(ran[column].astype(bool))) if len(ran) else float("nan")

    def plot(self, variable: str, **kwargs: Any) -> Any:
        """A heat map over two grid parameters, a line over one, or a histogram of samples."""
        from frachybrid.plotting.sweep import sweep_plot

        return sweep_plot(self, variable, **kwargs)


def _versions() -> dict[str, Any]:
    from frachybrid.report.provenance import package_versions

    return dict(package_versions())


def _normalised(df: Any) -> tuple[Any, tuple[str, ...]]:
    """Columns typed the same whatever failed or was read back from Parquet, and the flags.

    A flag (a column of booleans) stays ``bool`` when every case ran; with failed cases it becomes
    float ``1.0``/``0.0`` with NaN for the failures (never a made-up False).  Text columns get ``""``
    for the failures."""
    import pandas as pd

    flags = []
    for col in df.columns:
        if col in ("case", "status", "message"):
            continue
        known = df[col].dropna()
        if known.empty:
            continue
        if known.map(lambda v: isinstance(v, (bool, np.bool_))).all():
            flags.append(col)
            if len(known) == len(df):
                df[col] = df[col].astype(bool)
            else:
                df[col] = pd.array([np.nan if pd.isna(v) else float(v) for v in df[col]], float)
        elif known.map(lambda v: isinstance(v, str)).all():
            df[col] = df[col].fillna("").astype(str)
    for col in ("status", "message"):
        if col in df:
            df[col] = df[col].fillna("").astype(str)
    return df, tuple(flags)


def _assemble(spec: _Spec, rows: list[dict[str, Any]]) -> tuple[Any, tuple[str, ...]]:
    import pandas as pd

    df, flags = _normalised(pd.DataFrame(rows).sort_values("case").reset_index(drop=True))
    if spec.samples is not None:
        return df.set_index("case"), flags
    import xarray as xr

    dims = [p for p, _ in spec.grid]
    values = {p: list(v) for p, v in spec.grid}
    shape = [len(values[p]) for p in dims]
    data_vars = {}
    for col in df.columns:
        if col in dims or col == "case":
            continue
        data_vars[col] = (dims, df[col].to_numpy().reshape(shape))
    return xr.Dataset(data_vars, coords={p: values[p] for p in dims}), flags


# ----------------------------------------------------------------------------- executors
def _chunks(n: int, size: int) -> list[range]:
    """Strided chunks (chunk ``k`` holds cases ``k, k + m, k + 2m, ...``): neighbouring grid cases
    often cost alike (α = 1 is an exact LTI run, α < 1 a fractional one), so striding balances
    the chunks across workers."""
    m = math.ceil(n / size)
    return [range(k, n, m) for k in range(m)]


def default_chunk_size(n: int) -> int:
    """Cases per chunk for ``n`` cases: ``ceil(n/256)`` within ``[1, 64]``, from ``n`` alone, so that a
    stored sweep resumes with any number of workers (up to 256 chunks balance 32 workers)."""
    return max(1, min(64, math.ceil(n / 256)))


def _serial(spec: _Spec, todo: list[tuple[int, Sequence[int]]]) -> Iterator[tuple[int, list[dict[str, Any]]]]:
    for k, idx in todo:  # one thread, as in the workers: the same sums in the same order
        yield k, run_chunk_single_threaded(spec, idx)


def _processes(spec: _Spec, todo: list[tuple[int, Sequence[int]]], workers: int) -> Iterator[tuple[int, Any]]:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # fork where it exists (Linux): workers start with frachybrid and its compiled kernels loaded
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    with ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context(method),
        initializer=exit_with_parent,
        initargs=(os.getpid(),),
    ) as pool:
        futs = {pool.submit(run_chunk_single_threaded, spec, idx): k for k, idx in todo}
        for f in as_completed(futs):
            yield futs[f], f.result()


def _dask(
    spec: _Spec, todo: list[tuple[int, Sequence[int]]], workers: int, address: Any, processes: bool
) -> Iterator[tuple[int, Any]]:
    from distributed import Client, as_completed

    own = True
    if isinstance(address, Client):  # the caller's client: used as it is, left open
        client, own = address, False
    elif address is None:  # this process's shared LocalCluster, kept for later sweeps
        from frachybrid.sweeps.cluster import shared_cluster

        client, own = shared_cluster(workers, processes=processes), False
    else:
        client = Client(address)
    try:
        spec_f = spec  # small: sent with each task (scatter measured no faster)
        key = spec.fingerprint()
        futs = {
            client.submit(
                run_chunk_single_threaded, spec_f, idx, pure=False, key=f"frachybrid-chunk-{k}-{key}"
            ): k
            for k, idx in todo
        }
        for f in as_completed(list(futs), loop=client.loop):
            yield futs[f], f.result()
    finally:
        if own:
            client.close()


# ----------------------------------------------------------------------------- sweep
def sweep(
    base: Any,
    grid: Mapping[str, Iterable[float]] | None = None,
    samples: int | None = None,
    seed: int = 0,
    evaluate: str | Sequence[str] | Callable[[Any], dict[str, Any]] = "metrics",
    executor: str = "processes",
    *,
    workers: int | None = None,
    address: Any = None,
    vary: Mapping[str, Distribution | str] | None = None,
    chunk_size: int | None = None,
    out: str | Path | None = None,
    progress: bool | None = None,
    dask_processes: bool = True,
    **settings: Any,
) -> SweepResult:
    """Evaluate a scenario over a grid of parameters or over Monte Carlo draws.

    Parameters
    ----------
    base : Scenario, str or callable
        A scenario (object, file or shipped name), or ``callable(**params) -> Loop`` (then the
        simulation settings come from ``settings``).
    grid : dict, optional
        Parameter path -> values, e.g. ``{"controller.alpha": np.linspace(0.5, 1, 11)}`` (paths:
        :mod:`frachybrid.sweeps.params`).  The result is a ``Dataset`` with one dimension each.
    samples : int, optional
        Number of Monte Carlo draws of the ``vary`` distributions (a ``DataFrame`` results).
    seed : int
        Seed of the draws; case ``i`` draws from ``default_rng([seed, i])``.
    evaluate : str, sequence of str, or callable
        Any of ``"metrics"`` (the ``metrics()`` keys, resets, switches), ``"limit_cycle"``,
        ``"margins"`` (per subsystem and the worst), ``"quadratic"`` (max phase difference, flag),
        ``"specs"`` (pass/fail per spec and ``all_specs``), or ``callable(scenario) -> dict``.
    executor : {"serial", "processes", "dask"}
        ``"processes"`` uses ``workers`` local processes; ``"dask"`` joins ``address`` (a
        ``"tcp://host:port"`` string, or a ``distributed.Client`` that is used and left open) or runs
        on this process's shared ``distributed.LocalCluster`` with ``workers`` workers
        (``dask_processes=False``: threads in this process), started by the first such sweep and
        kept for the later ones (:func:`~frachybrid.sweeps.cluster.shared_cluster`; closed at exit
        or by :func:`~frachybrid.sweeps.cluster.close_shared_cluster`).  Several machines: see
        :mod:`frachybrid.sweeps.cluster`.
    vary : dict, optional
        Path -> :class:`~frachybrid.sweeps.params.Distribution` or text (``"±20%"``, ...).
    chunk_size : int, optional
        Cases per task (default :func:`default_chunk_size`: from the number of cases alone, so
        that a stored sweep resumes with any ``workers``).
    out : path, optional
        Stream chunks to ``out/chunks/*.parquet``; a rerun with the same specification resumes.
    progress : bool, optional
        A tqdm bar (cases, rate, time left); default: when stderr is a terminal.
    **settings
        Simulation settings (``t_final``, ``dt``, ``memory``, ...), overriding the scenario's.

    Examples
    --------
    >>> import numpy as np, frachybrid as fh
    >>> r = fh.sweep("servo-fpi", grid={"controller.lam": [0.7, 0.8]}, evaluate="margins", executor="serial")
    >>> list(r.data.dims)
    ['controller.lam']
    """
    t0 = time.perf_counter()
    if executor not in EXECUTORS:
        raise ModelError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if (grid is None) == (samples is None):
        raise ModelError("give exactly one of grid (a parameter grid) and samples (Monte Carlo draws)")
    names, evaluate_fn = _evaluations(evaluate)
    base_fn, base_data = _base(base, settings)
    grid_t, dists = _parameters(grid, samples, vary, base_fn, base_data)
    spec = _Spec(base_data, grid_t, samples, dists, int(seed), names, dict(settings), base_fn, evaluate_fn)
    n = spec.n_cases
    if n > MAX_CASES:
        raise ModelError(f"{n} cases: a sweep holds at most {MAX_CASES:.0e} cases; split it into several")
    w = max(1, int(workers if workers is not None else (os.cpu_count() or 1)))
    size = chunk_size or default_chunk_size(n)
    outdir = None if out is None else Path(out)
    rows = _resume(outdir, spec, n, size) if outdir is not None else {}
    todo: list[tuple[int, Sequence[int]]] = [
        (k, idx) for k, idx in enumerate(_chunks(n, size)) if k not in rows
    ]
    stream = _stream(executor, spec, todo, w, address, dask_processes)
    _collect(stream, rows, n, outdir, spec, sys.stderr.isatty() if progress is None else bool(progress))
    all_rows = [r for k in sorted(rows) for r in rows[k]]
    _report_failures(all_rows, n)
    data, flags = _assemble(spec, all_rows)
    kind = "samples" if samples is not None else "grid"
    varied = tuple(p for p, _ in grid_t) or tuple(p for p, _ in dists)
    result = SweepResult(
        data, kind, int(seed), _versions(), varied, time.perf_counter() - t0, executor, flags
    )
    if hasattr(data, "attrs"):
        data.attrs.update({"seed": int(seed), "frachybrid": result.versions["frachybrid"], "kind": kind})
    return result


def _evaluations(
    evaluate: str | Sequence[str] | Callable[[Any], dict[str, Any]],
) -> tuple[tuple[str, ...], Callable[[Any], dict[str, Any]] | None]:
    """The named evaluations (checked against :data:`EVALUATIONS`), or a user's callable."""
    if callable(evaluate):
        return (), evaluate
    names = (evaluate,) if isinstance(evaluate, str) else tuple(evaluate)
    for name in names:
        if name not in EVALUATIONS:
            raise ModelError(f"unknown evaluation {name!r}; valid: {', '.join(EVALUATIONS)}")
    return names, None


def _base(base: Any, settings: Mapping[str, Any]) -> tuple[Callable[..., Any] | None, dict[str, Any]]:
    """``(callable, {})`` for a function base (which needs ``t_final`` and ``dt``), else
    ``(None, scenario data)`` for a scenario object, file or shipped name."""
    if callable(base) and not hasattr(base, "model_dump"):
        if not settings.get("t_final") or not settings.get("dt"):
            raise ModelError(
                "a function base needs t_final and dt (simulation settings) as keyword arguments"
            )
        return base, {}
    from frachybrid.scenario import load
    from frachybrid.scenario.schema import Scenario

    s = base if isinstance(base, Scenario) else load(base)
    return None, s.model_dump(mode="json", exclude_none=True)


def _parameters(
    grid: Mapping[str, Iterable[float]] | None,
    samples: int | None,
    vary: Mapping[str, Distribution | str] | None,
    base_fn: Callable[..., Any] | None,
    base_data: dict[str, Any],
) -> tuple[tuple[tuple[str, tuple[float, ...]], ...], tuple[tuple[str, Distribution], ...]]:
    """The grid's values or the draws' distributions, each path checked against the base now (a
    clear error here, not in a worker)."""
    if grid is not None:
        if not grid:
            raise ModelError("grid is empty")
        grid_t = tuple((str(p), tuple(float(x) for x in v)) for p, v in grid.items())
        for p, v in grid_t:
            if not v:
                raise ModelError(f"grid[{p!r}] has no values")
            if base_fn is None:
                get_path(base_data, p)
        return grid_t, ()
    if not isinstance(samples, int) or samples < 1:
        raise ModelError(f"samples must be a positive integer, got {samples!r}")
    if not vary:
        raise ModelError("samples need vary={path: distribution}")
    dists = tuple(
        (str(p), d if isinstance(d, Distribution) else parse_distribution(d)) for p, d in vary.items()
    )
    if base_fn is None:
        for p, _ in dists:
            get_path(base_data, p)
    return (), dists


def _stream(
    executor: str,
    spec: _Spec,
    todo: list[tuple[int, Sequence[int]]],
    workers: int,
    address: Any,
    dask_processes: bool,
) -> Iterator[tuple[int, Any]]:
    """``(chunk index, rows)`` as the executor finishes them."""
    if executor == "serial":
        return _serial(spec, todo)
    if executor == "processes":
        return _processes(spec, todo, workers)
    return _dask(spec, todo, workers, address, dask_processes)


def _collect(
    stream: Iterator[tuple[int, Any]],
    rows: dict[int, list[dict[str, Any]]],
    n: int,
    outdir: Path | None,
    spec: _Spec,
    show: bool,
) -> None:
    """Take the chunks as they come into ``rows`` (streamed to ``outdir``), with a progress bar."""
    from tqdm import tqdm

    done = sum(len(v) for v in rows.values())
    bar = tqdm(total=n, initial=done, unit="case", disable=not show, file=sys.stderr)
    try:
        for k, chunk_rows in stream:
            rows[k] = chunk_rows
            if outdir is not None:
                _write_chunk(outdir, k, chunk_rows, spec.fingerprint())
            bar.update(len(chunk_rows))
    finally:
        bar.close()


def _report_failures(rows: list[dict[str, Any]], n: int) -> None:
    """Warn about the failed cases (a :class:`~frachybrid.SweepWarning`); raise when all failed."""
    import warnings

    from frachybrid.errors import SweepWarning

    failed = [r for r in rows if r.get("status", "ok") != "ok"]
    if not failed:
        return
    first = f"case {failed[0]['case']}: {failed[0]['message']}"
    if len(failed) == n:
        raise ScenarioError("sweep", [f"every one of the {n} cases failed; the first, {first}"])
    warnings.warn(
        f"{len(failed)} of {n} cases failed (see the status and message columns, SweepResult.errors); "
        f"the first, {first}",
        SweepWarning,
        stacklevel=3,
    )


#: Key of the sweep's fingerprint in each chunk file's Parquet metadata.
CHUNK_TAG = b"frachybrid.sweep"


def _write_atomic(path: Path, write: Callable[[Any], None]) -> None:
    """``write(file)`` into a temporary file beside ``path``, flushed to disk, then renamed onto it: the
    file at ``path`` is always complete (the old one or the new one)."""
    import uuid

    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        with open(tmp, "xb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _read_meta(mfile: Path) -> dict[str, Any] | None:
    """The stored sweep.json, or None (with a warning) when it is damaged."""
    import warnings

    from frachybrid.errors import SweepWarning

    try:
        old = json.loads(mfile.read_text())
        if isinstance(old, dict):
            return old
    except (ValueError, UnicodeDecodeError):
        pass
    warnings.warn(
        f"{mfile} is damaged (not the JSON of a sweep): rewritten; the chunks are checked one by one",
        SweepWarning,
        stacklevel=4,
    )
    return None


def _resume(outdir: Path, spec: _Spec, n: int, size: int) -> dict[int, list[dict[str, Any]]]:
    import warnings

    from frachybrid.errors import SweepWarning

    fingerprint = spec.fingerprint()
    meta: dict[str, Any] = {"fingerprint": fingerprint, "n_cases": n, "chunk_size": size, "seed": spec.seed}
    (outdir / "chunks").mkdir(parents=True, exist_ok=True)
    mfile = outdir / "sweep.json"
    old = _read_meta(mfile) if mfile.exists() else None
    if old is not None and old != meta:
        differ = ", ".join(f"{k} {old.get(k)!r} -> {v!r}" for k, v in meta.items() if old.get(k) != v)
        raise ScenarioError(
            str(outdir),
            [
                f"holds a different sweep (its sweep.json differs: {differ}): "
                "choose another --out or delete it"
            ],
        )
    _write_atomic(mfile, lambda fh: fh.write(json.dumps(meta, indent=2).encode()))
    done: dict[int, list[dict[str, Any]]] = {}
    for f in sorted((outdir / "chunks").glob("chunk-*.parquet")):
        k = int(f.stem.split("-")[1])
        rows = _read_chunk(f, fingerprint, outdir)
        if rows is None or not 0 <= k < math.ceil(n / size):
            warnings.warn(
                f"{f} is damaged or not one of this sweep's chunks: recomputed", SweepWarning, stacklevel=3
            )
            f.unlink()
            continue
        done[k] = rows
    return done


def _read_chunk(f: Path, fingerprint: str, outdir: Path) -> list[dict[str, Any]] | None:
    """A stored chunk's rows; None when the file is damaged (truncated, not Parquet)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(f)
    except (pa.ArrowException, OSError, ValueError):
        return None
    tag = (table.schema.metadata or {}).get(CHUNK_TAG)
    if tag is not None and tag.decode() != fingerprint:
        raise ScenarioError(str(outdir), [f"{f.name} is a chunk of a different sweep: choose another --out"])
    rows: list[dict[str, Any]] = table.to_pandas().to_dict("records")
    return rows


def _write_chunk(outdir: Path, k: int, rows: list[dict[str, Any]], fingerprint: str = "") -> None:
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), CHUNK_TAG: fingerprint.encode()})
    _write_atomic(outdir / "chunks" / f"chunk-{k:06d}.parquet", lambda fh: pq.write_table(table, fh))
