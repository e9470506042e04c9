"""Time-response plots; each returns the matplotlib figure."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from frachybrid.plotting.frequency import two_axes
from frachybrid.plotting.lines import envelope

if TYPE_CHECKING:
    from frachybrid.timesim.api import TimeResponse


def time_response_plot(resp: TimeResponse, *, label: str | None = None, fig: Any = None) -> Any:
    """Output (top) and input (bottom) against time in seconds."""
    ty, y = envelope(resp.t, resp.y)  # thinned to the figure's resolution (see plotting.lines)
    tu, u = envelope(resp.t, resp.u)
    return two_axes(fig, ty, y, u, ("y", "u", "time (s)"), label, x_bottom=tu)
