"""Sweeps: paths, distributions, bit-identical executors (serial, processes, a real LocalCluster),
streaming writes and resume, the CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid import scenario
from frachybrid.sweeps import get_path, parse_distribution, parse_values, set_path
from frachybrid.sweeps.params import LogNormal, Normal, Uniform

GRID = {"controller.alpha": [0.6, 0.75, 0.9], "controller.kp": [0.05, 0.067]}


def test_paths_into_fields_and_model_strings():
    d = scenario.load("vehicle-fpi").model_dump(mode="json")
    assert get_path(d, "controller.lam") == 0.71
    assert get_path(d, "plant.subsystems[1]@1") == 0.445
    e = set_path(d, "plant.subsystems[1]@0", 5.0)
    assert e["plant"]["subsystems"][1] == "5.0/(s+0.445)"
    assert d["plant"]["subsystems"][1] == "4.45/(s+0.445)"  # a copy
    with pytest.raises(fh.ModelError, match="has 2 numbers"):
        get_path(d, "plant.subsystems[0]@7")
    with pytest.raises(fh.ModelError, match="not found"):
        get_path(d, "controller.nope")


@given(st.floats(1e-3, 1e3))
def test_set_then_get_round_trips(v):
    d = scenario.load("servo-pi").model_dump(mode="json")
    assert get_path(set_path(d, "plant.model@1", v), "plant.model@1") == pytest.approx(v, rel=1e-15)


def test_distributions_and_grid_values():
    assert isinstance(parse_distribution("±20%"), Uniform)
    assert parse_distribution("normal:±5%") == Normal(rel=0.05)
    assert parse_distribution("lognormal:0:0.2") == LogNormal(0.0, 0.2)
    assert parse_values("0.5:1.0:3") == [0.5, 0.75, 1.0]
    assert parse_values("1,2") == [1.0, 2.0]
    rng = np.random.default_rng(0)
    draws = [Uniform(rel=0.2).draw(rng, 10.0) for _ in range(500)]
    assert min(draws) >= 8.0
    assert max(draws) <= 12.0
    with pytest.raises(fh.ModelError, match="cannot read the distribution"):
        parse_distribution("gauss:1")


def test_grid_gives_a_dataset_and_cases_depend_only_on_seed_and_index():
    r = fh.sweep("servo-fpci", grid=GRID, evaluate=["metrics", "limit_cycle"], executor="serial")
    assert list(r.data.dims) == ["controller.alpha", "controller.kp"]
    assert r.data["overshoot_pct"].shape == (3, 2)
    assert r.data.attrs["seed"] == 0
    assert r.versions["numpy"]
    one = fh.simulate(fh.Loop("0.93/(0.61*s+1)", fh.reset_pi(0.05, 0.05 / 13.4, 0.75)), 8.0, 2e-4).metrics()[
        "overshoot_pct"
    ]
    assert float(r.data["overshoot_pct"].sel({"controller.alpha": 0.75, "controller.kp": 0.05})) == one
    s = fh.sweep(
        "vehicle-fpi",
        samples=6,
        vary={"plant.subsystems[0]@0": "±20%"},
        evaluate="quadratic",
        executor="serial",
    )
    s2 = fh.sweep(
        "vehicle-fpi",
        samples=9,
        vary={"plant.subsystems[0]@0": "±20%"},
        evaluate="quadratic",
        executor="serial",
    )
    assert s.data.equals(s2.data.iloc[:6])  # case i draws from default_rng([seed, i]) alone


def test_executors_are_bit_identical_on_a_real_local_cluster(tmp_path):
    kw = {"grid": GRID, "evaluate": ["metrics", "limit_cycle"], "workers": 2}
    serial = fh.sweep("servo-fpci", executor="serial", **kw).data
    procs = fh.sweep("servo-fpci", executor="processes", chunk_size=1, **kw).data
    dask = fh.sweep("servo-fpci", executor="dask", dask_processes=False, chunk_size=2, **kw).data
    assert serial.identical(procs)
    assert serial.identical(dask)


def test_streaming_writes_and_resume(tmp_path):
    out = tmp_path / "sweep"
    kw = {"samples": 12, "vary": {"plant.subsystems[1]@1": "±20%"}, "evaluate": ["margins"], "chunk_size": 4}
    first = fh.sweep("vehicle-pid", executor="serial", out=out, **kw)
    files = sorted((out / "chunks").glob("chunk-*.parquet"))
    assert [f.name for f in files] == ["chunk-000000.parquet", "chunk-000001.parquet", "chunk-000002.parquet"]
    files[1].unlink()  # as if interrupted before the second chunk was written
    mtime = files[0].stat().st_mtime_ns
    again = fh.sweep("vehicle-pid", executor="serial", out=out, **kw)
    assert files[0].stat().st_mtime_ns == mtime  # completed chunks are not recomputed
    assert (out / "chunks" / "chunk-000001.parquet").exists()
    assert first.data.equals(again.data)
    with pytest.raises(fh.ScenarioError, match="different sweep"):
        fh.sweep("vehicle-pid", executor="serial", out=out, **{**kw, "samples": 13})


def test_a_function_base_and_bad_requests():
    def loop(alpha):
        return fh.Loop("1/(s+1)", fh.clegg(1.0, alpha))

    r = fh.sweep(loop, grid={"alpha": [0.8, 1.0]}, executor="serial", t_final=5.0, dt=0.01)
    assert r.data["resets"].values.tolist()[1] >= 1
    with pytest.raises(fh.ModelError, match="exactly one of grid"):
        fh.sweep("servo-pi", executor="serial")
    with pytest.raises(fh.ModelError, match="unknown evaluation"):
        fh.sweep("servo-pi", grid={"controller.kp": [1]}, evaluate="speed", executor="serial")
    with pytest.raises(fh.ModelError, match="not found"):
        fh.sweep("servo-pi", grid={"controller.alpha": [1]}, executor="serial")


def test_sweep_cli_writes_dataset_and_figures(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid.cli", "sweep", "servo-fpci",
         "--param", "controller.alpha=0.6:0.9:2", "--param", "controller.kp=0.05,0.067",
         "--evaluate", "metrics,limit_cycle", "--executor", "serial", "--out", str(tmp_path), "--json"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["cases"] == 4
    assert "sweep.nc" in doc["files"]
    assert "limit_cycle_region.png" in doc["files"]
    import xarray as xr

    ds = xr.open_dataset(tmp_path / "sweep.nc", engine="scipy")
    assert ds["overshoot_pct"].shape == (2, 2)


def test_a_callers_dask_client_is_used_and_left_open():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        r = fh.sweep(
            "servo-pi",
            grid={"controller.kp": [1.0, 1.6]},
            evaluate="margins",
            executor="dask",
            address=client,
        )
        assert r.data["pm_min_deg"].shape == (2,)
        assert client.status == "running"


def test_a_bad_case_from_a_worker_process_keeps_its_typed_error_as_data():
    with pytest.warns(fh.SweepWarning, match="alpha: nan is not finite"):
        r = fh.sweep(
            "servo-fpci", grid={"controller.alpha": [0.8, float("nan")]}, executor="processes", workers=2
        )
    assert r.data["status"].values.tolist() == ["ok", "error"]
    assert r.data["message"].values[1].startswith("ScenarioError:")


def test_local_cluster_workers_keep_the_dynamic_mmap_threshold_and_the_callers_environ_is_untouched():
    import os

    from distributed import Client

    from frachybrid.sweeps import WORKER_ENV, local_cluster

    before = dict(os.environ)
    with local_cluster(1) as cluster, Client(cluster) as client:
        assert dict(os.environ) == before  # the nanny's variables did not leak into this process
        (env,) = client.run(lambda: dict(os.environ)).values()
        assert "MALLOC_TRIM_THRESHOLD_" not in env
        assert all(env[k] == v for k, v in WORKER_ENV.items())
        import dask

        (profiling,) = client.run(lambda: dask.config.get("distributed.worker.profile.enabled")).values()
        assert profiling is False
        r = fh.sweep(
            "servo-pi",
            grid={"controller.kp": [1.0, 1.6]},
            evaluate="margins",
            executor="dask",
            address=cluster.scheduler_address,
        )
        assert r.data["pm_min_deg"].shape == (2,)
    assert dict(os.environ) == before
    with pytest.raises(fh.ModelError, match="workers must be a positive integer, got 0"):
        local_cluster(0)


def test_sweeps_without_an_address_share_one_local_cluster():
    """Issue 32: starting a LocalCluster per sweep cost 1-3 s; one per process is kept and reused."""
    from frachybrid.sweeps import close_shared_cluster, shared_cluster

    kw = {"grid": {"controller.kp": [1.0, 1.6]}, "evaluate": "margins", "executor": "dask"}
    try:
        first = fh.sweep("servo-pi", workers=2, dask_processes=False, **kw)
        client = shared_cluster(2, processes=False)
        address = client.scheduler.address
        second = fh.sweep("servo-pi", workers=2, dask_processes=False, **kw)
        assert shared_cluster(2, processes=False) is client  # the same cluster, still running
        assert client.status == "running"
        assert client.scheduler.address == address
        assert first.data.identical(second.data)
        assert len(client.scheduler_info()["workers"]) == 2
    finally:
        close_shared_cluster()
    assert client.status == "closed"
    again = shared_cluster(1, processes=False)  # a later sweep starts anew
    try:
        assert again is not client
        assert again.status == "running"
    finally:
        close_shared_cluster()
    with pytest.raises(fh.ModelError, match="workers must be a positive integer, got 0"):
        shared_cluster(0)


def test_versions_are_read_once_per_process(monkeypatch):
    """Each sweep looked up 9 package versions (25-53 ms, 23 % of a one-case sweep)."""
    from frachybrid.report import provenance

    calls: list[str] = []
    monkeypatch.setattr(provenance, "_version", lambda pkg: calls.append(pkg) or "1.0")
    provenance._package_versions.cache_clear()
    try:
        one = provenance.package_versions()
        two = provenance.package_versions()
        assert one == two
        assert one["numpy"] == "1.0"
        assert calls == list(provenance.PACKAGES)  # once each, not once per call
        two["numpy"] = "changed"  # a copy: the cached versions cannot be edited
        assert provenance.package_versions()["numpy"] == "1.0"
    finally:
        provenance._package_versions.cache_clear()


def test_a_scheduler_and_two_workers_started_as_separate_processes(tmp_path):
    """The multi-machine path, on localhost: ``dask scheduler``, two ``dask worker`` processes,
    then ``address=`` (the commands of :mod:`frachybrid.sweeps.cluster`)."""
    import os
    import shutil
    import time

    dask_cli = shutil.which("dask", path=os.path.dirname(sys.executable)) or shutil.which("dask")
    if dask_cli is None:
        pytest.skip("the dask command is not installed")
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    procs = [
        subprocess.Popen(
            [dask_cli, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
    ]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [dask_cli, "worker", address, "--nthreads", "1", "--no-dashboard", "--no-nanny"],
                    env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                )
            )  # fmt: skip
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            workers = client.scheduler_info()["workers"]
            pids = set(client.run(os.getpid).values())
        assert len(workers) == len(pids) == 2
        assert os.getpid() not in pids
        r = fh.sweep(
            "servo-pi", grid={"controller.kp": [1.0, 1.3, 1.6]}, evaluate="margins", executor="dask",
            address=address,
        )  # fmt: skip
        serial = fh.sweep(
            "servo-pi", grid={"controller.kp": [1.0, 1.3, 1.6]}, evaluate="margins", executor="serial"
        )
        assert r.data.identical(serial.data)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:  # a worker still closing its connections: stop it
                p.kill()
                p.wait(timeout=10)
