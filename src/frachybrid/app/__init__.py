"""``frachybrid app``: interactive design in the browser (Panel), served from this machine.

>>> from frachybrid.app import serve          # doctest: +SKIP
>>> server = serve("vehicle-fpi", port=5006, show=False, threaded=True)   # doctest: +SKIP
>>> server.stop()                             # doctest: +SKIP

Every asset is served by the local server (no CDN): matplotlib figures are rendered on the
server, and Panel/Bokeh JavaScript comes from the installed packages.
"""

from __future__ import annotations

from typing import Any

from frachybrid.app.design import shutdown

__all__ = ["serve", "shutdown"]


#: Largest websocket message the server accepts (bytes): an upload travels base64-encoded, so this
#: is a little over 4/3 of :data:`frachybrid.scenario.files.MAX_FILE_BYTES`, with room for the page.
MAX_MESSAGE_BYTES = 2 << 20
#: The signals that stop a blocking :func:`serve` and its simulation worker.
STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


def serve(scenario: Any = "vehicle-fpi", port: int = 5006, show: bool = True, threaded: bool = False) -> Any:
    """Serve the design page for a scenario (file, shipped name or Scenario) on ``localhost:port``.

    ``threaded=True`` returns at once with a server thread (``.stop()`` ends it); otherwise this
    call blocks until SIGINT, SIGTERM or SIGHUP, which stop the server and its simulation worker
    (the previous handlers are restored on return).  The worker is started before the port is
    bound, so it never holds the listening socket, and it exits when the server's process dies.
    Uploads beyond :data:`~frachybrid.scenario.files.MAX_FILE_BYTES` are refused with a message;
    the websocket itself refuses messages beyond :data:`MAX_MESSAGE_BYTES`.
    """
    import panel as pn

    from frachybrid.app.design import build_app, shutdown, start_worker
    from frachybrid.scenario import load
    from frachybrid.scenario.schema import Scenario

    s = scenario if isinstance(scenario, Scenario) else load(scenario)
    start_worker()
    warm_up(s)
    options: dict[str, Any] = {
        "port": port,
        "address": "127.0.0.1",
        "show": show,
        "title": f"frachybrid — {s.name}",
        "websocket_origin": [f"localhost:{port}", f"127.0.0.1:{port}"],
        "websocket_max_message_size": MAX_MESSAGE_BYTES,
    }
    if threaded:
        return _Stoppable(pn.serve({"/": lambda: build_app(s)}, threaded=True, start=True, **options))
    server = pn.serve({"/": lambda: build_app(s)}, threaded=False, start=False, **options)
    previous = _on_stop_signals(server)
    try:
        server.start()
        server.io_loop.start()
    finally:
        _restore(server, previous)
        shutdown()
        server.stop()
    return server


def warm_up(s: Any) -> None:
    """Warm the first page while the server starts and the browser loads its scripts: in a thread,
    the imports and the frequency views of the scenario; in the worker, a short simulation (and a
    sampled one) so that its kernels are compiled before the first request."""
    import threading

    from frachybrid.app.design import _simulator, _warm_worker

    def views() -> None:
        from frachybrid.errors import FrachybridError
        from frachybrid.scenario.study import Study

        try:
            st = Study(s)
            if not st.is_reset:
                st.margins()
                if len(st.plants) > 1:
                    st.quadratic()
        except FrachybridError:  # the page shows the same error with its reason
            return

    threading.Thread(target=views, daemon=True).start()
    _simulator().submit(_warm_worker, s)


def _on_stop_signals(server: Any) -> dict[int, Any]:
    """Handlers on the server's event loop that stop it (and the worker) on :data:`STOP_SIGNALS`;
    returns the previous Python handlers, for :func:`_restore`."""
    import signal

    from frachybrid.app.design import shutdown

    loop = server.io_loop.asyncio_loop

    def stop() -> None:
        shutdown()
        server.io_loop.stop()

    previous = {}
    for name in STOP_SIGNALS:
        sig = getattr(signal, name, None)
        if sig is not None:
            previous[sig] = signal.getsignal(sig)
            loop.add_signal_handler(sig, stop)
    return previous


def _restore(server: Any, previous: dict[int, Any]) -> None:
    import signal

    for sig, handler in previous.items():
        server.io_loop.asyncio_loop.remove_signal_handler(sig)
        signal.signal(sig, handler)


class _Stoppable:
    """The threaded server: ``stop()`` ends it and its simulation worker."""

    def __init__(self, server: Any) -> None:
        self.server = server

    def stop(self) -> None:
        """Stop serving and end the simulation worker process."""
        shutdown()
        self.server.stop()
