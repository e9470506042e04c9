"""Matplotlib plots. Numerics never import this package; results call into it."""

from frachybrid.plotting.frequency import bode_plot, detached_figures, nyquist_plot

__all__ = ["bode_plot", "detached_figures", "nyquist_plot"]
