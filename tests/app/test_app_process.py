"""The app's processes (issue 27, security 4): SIGTERM, SIGINT and SIGHUP stop the server *and* its
simulation worker, the port is free at once for a restart, the worker never holds the listening
socket and dies with the server; uploads are capped and never fail silently."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("panel")
psutil = pytest.importorskip("psutil")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(port: int) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "frachybrid.cli", "app", "servo-pi", "--no-browser", "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.time() + 90
    while time.time() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return proc
        except OSError:
            if proc.poll() is not None:
                raise AssertionError(f"the app exited with {proc.returncode}") from None
            time.sleep(0.2)
    raise AssertionError("the app did not start")


def _port_is_free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _listeners(pid: int, port: int) -> list[int]:
    out = []
    for p in [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]:
        try:
            conns = p.net_connections(kind="tcp")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        if any(c.laddr and c.laddr.port == port and c.status == psutil.CONN_LISTEN for c in conns):
            out.append(p.pid)
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process-tree checks use /proc")
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT", "SIGHUP"])
def test_a_stop_signal_ends_the_server_and_its_worker_and_frees_the_port(signame):
    """After SIGTERM the worker stayed alive and kept the port: a restart failed, address in use."""
    port = _free_port()
    proc = _start(port)
    try:
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert workers, "the simulation worker is started with the server"
        assert _listeners(proc.pid, port) == [proc.pid]  # the worker does not hold the socket
        os.kill(proc.pid, getattr(signal, signame))  # the server only, not its process group
        proc.wait(timeout=30)
        _gone, alive = psutil.wait_procs(workers, timeout=15)
        assert not alive, f"the worker outlived the server: {[p.pid for p in alive]}"
        assert _port_is_free(port)
        again = _start(port)  # a restart on the same port works
        os.kill(again.pid, signal.SIGTERM)
        again.wait(timeout=30)
    finally:
        for p in (proc,):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process-tree checks use /proc")
def test_the_worker_dies_with_a_killed_server():
    port = _free_port()
    proc = _start(port)
    try:
        workers = psutil.Process(proc.pid).children(recursive=True)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        _gone, alive = psutil.wait_procs(workers, timeout=15)
        assert not alive
        assert _port_is_free(port)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


class _Event:
    def __init__(self, new: bytes) -> None:
        self.new = new


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        (b"a = " + b"[" * 3000 + b"]" * 3000, "nested deeper than MAX_NESTING"),
        (b"x" * ((1 << 20) + 1), "more than MAX_FILE_BYTES"),
        (b"\xff\xfe not utf-8", "utf-8"),
        (b"name = 1\n[plant]\nmodel = 3", "plant"),
    ],
    ids=["deep", "large", "binary", "invalid"],
)
def test_an_upload_that_cannot_be_loaded_says_why(payload, message):
    """A RecursionError escaped the upload handler: the user saw nothing."""
    from frachybrid.app.design import DesignApp
    from frachybrid.scenario import load

    app = DesignApp(load("servo-pi"))
    shown: list[str] = []
    app._show_error = lambda exc: shown.append(str(exc))  # type: ignore[method-assign]
    app.upload.filename = "upload.toml"
    app._on_upload(_Event(payload))
    assert len(shown) == 1
    assert message in shown[0]


def test_undo_restores_the_parameters_before_each_change():
    from frachybrid.app.design import DesignApp
    from frachybrid.scenario import load

    app = DesignApp(load("vehicle-fpi"))
    kp, ki = app.sliders["kp"], app.sliders["ki"]
    assert app.undo_button.disabled
    kp.box.value = 0.2
    ki.box.value = 0.09
    assert (kp.value, ki.value) == (0.2, 0.09)
    app._on_undo(None)
    assert (kp.value, ki.value) == (0.2, 0.07)
    app._on_undo(None)
    assert (kp.value, ki.value) == (0.15, 0.07)
    assert app.undo_button.disabled
    assert "Phase margin" in app.pm_text.object  # the views follow
    assert float(app.pm_text.object.split(":")[1].split("°")[0].strip(" *")) == pytest.approx(
        80.688, abs=1e-3
    )


def test_the_memory_choice_reaches_the_simulation_and_the_discrete_controller():
    """A reset scenario offers every memory policy its file could name (Oustaloup only with a band;
    "diffusive" once, as "diffusive-erase"); the choice goes into the simulation and, where a sampled
    controller runs it, the discrete implementation; the run's note names it."""
    from frachybrid.app.design import DesignApp, _simulate
    from frachybrid.hybrid.memory import MEMORY
    from frachybrid.scenario import load

    app = DesignApp(load("servo-fpci"))
    assert app.memory.visible
    assert app.memory.value == "restart"
    assert set(app.memory.options) == set(MEMORY) - {"diffusive", "oustaloup", "reset-restart"}
    app.memory.value = "diffusive-dc-jump"
    s = app._with_widgets()
    assert (s.simulation.memory, s.discrete.memory) == ("diffusive-dc-jump", "diffusive-dc-jump")
    data, message, note = _simulate(s, False)
    assert data is not None
    assert data["run"]["t"].size
    assert message == ""
    assert "memory **diffusive-dc-jump**" in note
    app.memory.value = "keep"
    assert app._with_widgets().simulation.memory == "keep"
    assert not DesignApp(load("vehicle-fpi")).memory.visible  # a linear controller: no resets


def test_the_response_data_keeps_peaks_and_places_the_markers_by_their_definitions():
    """The decimated curves keep each bucket's extremes; the markers sit where the metrics say."""
    import frachybrid as fh
    from frachybrid.app.response import decimate, response_data

    r = fh.simulate(fh.Loop("1/(s^2+0.8*s+1)", fh.pid(1.0, 0.5)), 40.0, 1e-3)
    m = r.metrics()
    d = response_data(r, max_points=600)
    assert len(d["t"]) <= 600
    assert max(d["y"]) == float(r.y.max())  # the peak is a kept sample
    mk = d["markers"]
    marks = dict(zip(mk["text"], zip(mk["t"], mk["y"], strict=True), strict=True))
    peak = next(v for k, v in marks.items() if k.startswith("Mp"))
    assert peak == (float(r.t[np.argmax(r.y)]), float(r.y.max()))
    rf = float(r.r[-1])
    rise = next(v for k, v in marks.items() if k.startswith("90 %"))
    assert rise[1] == pytest.approx(0.9 * rf)
    t10 = next(v for k, v in marks.items() if k == "10 %")[0]
    assert rise[0] - t10 == pytest.approx(m["rise_time"])
    settle = next(v for k, v in marks.items() if k.startswith("settled"))
    assert settle[0] == pytest.approx(m.window[0] + m["settling_time"])
    idx = decimate(r.t, r.y, n=100)
    assert (idx[0], idx[-1]) == (0, r.t.size - 1)
    assert np.all(np.diff(idx) > 0)


def test_a_sampled_run_draws_the_continuous_one_beside_it_and_the_last_run_becomes_previous():
    from frachybrid.app.design import DesignApp, _simulate
    from frachybrid.scenario import load

    app = DesignApp(load("servo-fpci"))
    s = app._with_widgets()
    cont, _, _ = _simulate(s, False)
    samp, _, note = _simulate(s, True)
    assert note.startswith("sampled run")
    np.testing.assert_array_equal(samp["continuous"]["y"], cont["run"]["y"])  # not simulated again
    app._show_response(cont, "", "")
    app._show_response(samp, "", "")
    view = app.response_view
    np.testing.assert_array_equal(view.previous.data["y"], cont["run"]["y"])
    np.testing.assert_array_equal(view.continuous.data["y"], cont["run"]["y"])
    np.testing.assert_array_equal(view.current.data["y"], samp["run"]["y"])
    assert len(view.resets.data["t"]) == len(samp["run"]["resets"]["t"]) > 0
