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


def serve(scenario: Any = "vehicle-fpi", port: int = 5006, show: bool = True, threaded: bool = False) -> Any:
    """Serve the design page for a scenario (file, shipped name or Scenario) on ``localhost:port``.

    ``threaded=True`` returns at once with a server thread (``.stop()`` ends it); otherwise this
    call blocks until interrupted.
    """
    import panel as pn

    from frachybrid.app.design import build_app, shutdown
    from frachybrid.scenario import load
    from frachybrid.scenario.schema import Scenario

    s = scenario if isinstance(scenario, Scenario) else load(scenario)
    server = pn.serve(
        {"/": lambda: build_app(s)},
        port=port,
        address="127.0.0.1",
        show=show,
        threaded=threaded,
        title=f"frachybrid — {s.name}",
        websocket_origin=[f"localhost:{port}", f"127.0.0.1:{port}"],
        start=True,
    )
    if not threaded:
        shutdown()
        return server
    return _Stoppable(server)


class _Stoppable:
    """The threaded server: ``stop()`` ends it and its simulation worker."""

    def __init__(self, server: Any) -> None:
        self.server = server

    def stop(self) -> None:
        """Stop serving and end the simulation worker process."""
        shutdown()
        self.server.stop()
