"""Plots of design results; each returns the matplotlib figure."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from frachybrid.plotting.frequency import _figure
from frachybrid.plotting.text import literal

if TYPE_CHECKING:
    from frachybrid.design.quadratic import QuadraticStabilityReport


def phase_difference_plot(report: QuadraticStabilityReport, *, label: str | None = None) -> Any:
    """``|arg c_i - arg c_j|`` (degrees) against frequency (rad/s), with the 90° bound."""
    fig, ax = _figure(1, figsize=(6, 3.5))
    for p in report.pairs:
        name = f"{literal(label) + ': ' if label else ''}c{p.i + 1} vs c{p.j + 1} (max {p.max_deg:.2f}°)"
        ax.semilogx(p.omega, p.difference_deg, label=name)
    ax.axhline(90.0, color="r", linestyle="--", linewidth=1, label="90° bound")
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("phase difference (deg)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig
