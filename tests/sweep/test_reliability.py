"""Sweeps lose no work and finish (issue 27): a bad case is a row of data, damaged files are
rewritten or recomputed, workers die with their parent, chunks do not depend on the worker count,
and every executor gives the same bits."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.sweeps.core import default_chunk_size

BAD_GRID = {"controller.lam": [0.7, 2.5, 0.8]}  # 2.5 is beyond the schema's orders


def _quiet_sweep(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.SweepWarning)
        return fh.sweep(*args, **kwargs)


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_one_bad_case_is_a_row_and_the_others_run(executor):
    """``lam = 2.5`` in a grid raised ScenarioError and stopped everything."""
    with pytest.warns(fh.SweepWarning, match=r"1 of 3 cases failed .* case 1: ScenarioError"):
        r = fh.sweep("servo-fpi", grid=BAD_GRID, evaluate=["margins"], executor=executor, workers=2)
    status = r.data["status"].values.tolist()
    assert status == ["ok", "error", "ok"]
    assert "lam" in str(r.data["message"].values[1])
    assert np.isnan(r.data["pm_min_deg"].values[1])
    assert np.all(np.isfinite(r.data["pm_min_deg"].values[[0, 2]]))
    errs = r.errors
    assert errs["case"].tolist() == [1]
    assert errs["controller.lam"].tolist() == [2.5]


def test_flags_of_failed_cases_are_nan_and_probabilities_count_the_cases_that_ran():
    r = _quiet_sweep("servo-fpi", grid=BAD_GRID, evaluate=["metrics", "limit_cycle"], executor="serial")
    assert "limit_cycle" in r.flags
    lc = r.data["limit_cycle"].values
    assert np.isnan(lc[1])  # never a made-up False
    assert set(lc[[0, 2]].tolist()) <= {0.0, 1.0}
    assert r.probability("limit_cycle") == float(np.mean(lc[[0, 2]]))
    ok = fh.sweep(
        "servo-fpi", grid={"controller.lam": [0.7, 0.8]}, evaluate=["limit_cycle"], executor="serial"
    )
    assert ok.data["limit_cycle"].dtype == bool
    assert ok.errors.empty


def test_a_sweep_whose_every_case_fails_raises():
    with pytest.raises(fh.ScenarioError, match="every one of the 2 cases failed"):
        fh.sweep("servo-fpi", grid={"controller.lam": [2.5, 3.0]}, executor="serial")


def test_an_internal_error_in_one_case_is_recorded_too():
    def evaluate(s):
        if s.controller.lam > 0.75:
            raise ZeroDivisionError("a bug")
        return {"lam_seen": s.controller.lam}

    r = _quiet_sweep("servo-fpi", grid={"controller.lam": [0.7, 0.8]}, evaluate=evaluate, executor="serial")
    assert r.data["status"].values.tolist() == ["ok", "internal-error"]
    assert r.data["message"].values[1] == "ZeroDivisionError: a bug"


def test_a_rerun_of_a_sweep_with_a_bad_case_finishes_from_its_chunks(tmp_path):
    kw = {"grid": BAD_GRID, "evaluate": ["margins"], "executor": "serial", "out": tmp_path}
    first = _quiet_sweep("servo-fpi", **kw)
    again = _quiet_sweep("servo-fpi", **kw)
    assert first.data.identical(again.data)


@pytest.mark.parametrize("damage", [b"", b'{"fingerprint": "ab', b"\xff\xfe"])
def test_a_damaged_sweep_json_is_rewritten_and_its_chunks_reused(tmp_path, damage):
    kw = {
        "grid": {"controller.lam": [0.7, 0.8]},
        "evaluate": ["margins"],
        "executor": "serial",
        "out": tmp_path,
    }
    first = fh.sweep("servo-fpi", **kw)
    chunks = sorted((tmp_path / "chunks").glob("chunk-*.parquet"))
    stamps = [c.stat().st_mtime_ns for c in chunks]
    (tmp_path / "sweep.json").write_bytes(damage)
    with pytest.warns(fh.SweepWarning, match="sweep.json is damaged"):
        again = fh.sweep("servo-fpi", **kw)
    assert [c.stat().st_mtime_ns for c in chunks] == stamps  # reused, not recomputed
    assert first.data.identical(again.data)
    assert json.loads((tmp_path / "sweep.json").read_text())["n_cases"] == 2


@pytest.mark.parametrize("damage", ["truncate", "empty", "garbage"])
def test_a_damaged_chunk_is_recomputed(tmp_path, damage):
    kw = {
        "grid": {"controller.lam": [0.7, 0.8]},
        "evaluate": ["margins"],
        "executor": "serial",
        "out": tmp_path,
    }
    first = fh.sweep("servo-fpi", chunk_size=1, **kw)
    victim = tmp_path / "chunks" / "chunk-000001.parquet"
    data = victim.read_bytes()
    victim.write_bytes(
        {"truncate": data[: len(data) // 2], "empty": b"", "garbage": b"PAR1 not parquet"}[damage]
    )
    with pytest.warns(fh.SweepWarning, match="chunk-000001.parquet is damaged"):
        again = fh.sweep("servo-fpi", chunk_size=1, **kw)
    assert first.data.identical(again.data)
    assert victim.read_bytes() == data  # recomputed: the same bits


def test_a_chunk_of_another_sweep_is_refused(tmp_path):
    a = {
        "grid": {"controller.lam": [0.7, 0.8]},
        "evaluate": ["margins"],
        "executor": "serial",
        "chunk_size": 1,
    }
    fh.sweep("servo-fpi", out=tmp_path / "a", **a)
    fh.sweep("servo-fpi", out=tmp_path / "b", **{**a, "grid": {"controller.lam": [0.6, 0.9]}})
    os.replace(
        tmp_path / "b" / "chunks" / "chunk-000000.parquet", tmp_path / "a" / "chunks" / "chunk-000000.parquet"
    )
    with pytest.raises(fh.ScenarioError, match="chunk of a different sweep"):
        fh.sweep("servo-fpi", out=tmp_path / "a", **a)


def test_no_temporary_files_are_left_behind(tmp_path):
    fh.sweep(
        "servo-fpi", grid={"controller.lam": [0.7, 0.8]}, evaluate="margins", executor="serial", out=tmp_path
    )
    leftovers = [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    assert leftovers == []


def test_chunks_do_not_depend_on_the_worker_count(tmp_path):
    """A resume with another --workers was refused: the chunk size came from the worker count."""
    assert [default_chunk_size(n) for n in (1, 100, 256, 257, 10_000, 10**7)] == [1, 1, 1, 2, 40, 64]
    kw = {"grid": {"controller.lam": [0.6, 0.7, 0.8]}, "evaluate": ["margins"], "out": tmp_path}
    first = fh.sweep("servo-fpi", executor="processes", workers=2, **kw)
    (tmp_path / "chunks" / "chunk-000001.parquet").unlink()
    again = fh.sweep("servo-fpi", executor="serial", workers=1, **kw)
    assert first.data.identical(again.data)


def test_executors_give_the_same_bits_on_metrics_that_sum():
    """Serial runs used every BLAS and FFT thread, the workers one: ise differed by 7.4e-16."""
    kw = {"grid": {"controller.lam": [0.7, 0.8]}, "evaluate": ["metrics"], "workers": 2, "chunk_size": 1}
    serial = fh.sweep("servo-fpi", executor="serial", **kw).data
    procs = fh.sweep("servo-fpi", executor="processes", **kw).data
    dask = fh.sweep("servo-fpi", executor="dask", dask_processes=False, **kw).data
    for name in ("ise", "iae", "itae", "rise_time", "first_reach_time"):
        assert serial[name].values.tobytes() == procs[name].values.tobytes(), name
        assert serial[name].values.tobytes() == dask[name].values.tobytes(), name


WORKER_SCRIPT = textwrap.dedent(
    """
    import frachybrid as fh
    fh.sweep("servo-fpi", grid={"controller.lam": [0.5 + 0.01 * k for k in range(40)]},
             evaluate="metrics", executor="processes", workers=2, chunk_size=1, t_final=400.0)
    """
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc for the process tree")
def test_workers_exit_when_the_sweep_is_killed(tmp_path):
    """After kill -9 of the sweep's process, its pool's workers lived on."""
    import psutil

    proc = subprocess.Popen([sys.executable, "-c", WORKER_SCRIPT], start_new_session=True)
    try:
        parent = psutil.Process(proc.pid)
        deadline = time.monotonic() + 120
        workers: list[psutil.Process] = []
        while time.monotonic() < deadline and len(workers) < 2:
            workers = parent.children(recursive=True)
            time.sleep(0.2)
        assert len(workers) >= 2, "the pool did not start"
        time.sleep(2.0)  # the workers are computing cases
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        _gone, alive = psutil.wait_procs(workers, timeout=20)
        assert not alive, f"orphaned workers: {[p.pid for p in alive]}"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
