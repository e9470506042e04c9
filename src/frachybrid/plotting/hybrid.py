"""Plots of hybrid simulations; each returns the matplotlib figure."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from frachybrid.plotting.frequency import _figure
from frachybrid.plotting.lines import envelope
from frachybrid.plotting.text import literal

if TYPE_CHECKING:
    from frachybrid.hybrid.result import SimulationResult


def simulation_plot(
    res: SimulationResult,
    *,
    label: str | None = None,
    fig: Any = None,
    time_scale: float = 1.0,
    time_unit: str = "s",
    y_label: str = "output y",
    u_label: str = "control u",
) -> Any:
    """Output and reference (top), control (bottom); resets as dots, switches as vertical lines.

    ``y_label`` and ``u_label`` name the quantities with their units (e.g. ``"speed (km/h)"``).
    Every text is drawn as typed (``$`` is not mathtext, see :mod:`frachybrid.plotting.text`).
    """
    label, y_label, u_label, time_unit = (
        literal(label),
        literal(y_label),
        literal(u_label),
        literal(time_unit),
    )
    if fig is None:
        fig, axes = _figure(2, figsize=(7, 5))
    else:
        axes = fig.axes
    t = res.t * time_scale
    (line,) = axes[0].plot(*envelope(t, res.y), label=label or "output y")
    if label is None or not any(lbl.get_label() == "reference" for lbl in axes[0].lines):
        axes[0].plot(*envelope(t, res.r), "k--", linewidth=0.8, label="reference")
    axes[1].plot(*envelope(t, res.u), color=line.get_color(), label=label)
    rt = res.reset_times
    if rt.size:
        import numpy as np

        idx = np.searchsorted(res.t, rt)
        idx = np.clip(idx, 0, res.t.size - 1)
        axes[1].plot(rt * time_scale, res.u[idx], ".", color=line.get_color(), markersize=3, label="resets")
    for k, ts in enumerate(res.switch_times):
        for ax in axes:
            ax.axvline(
                ts * time_scale,
                color="0.7",
                linewidth=0.6,
                label="switches" if k == 0 and ax is axes[1] else None,
            )
    axes[0].set_ylabel(y_label)
    axes[1].set_ylabel(u_label)
    axes[1].set_xlabel(f"time ({time_unit})")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    if rt.size or res.switch_times.size:
        axes[1].legend(fontsize=8)
    return fig
