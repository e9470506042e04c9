"""Bode and Nyquist plots; each returns the matplotlib figure."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from frachybrid.frequency.response import BodeData, NyquistData

_DETACHED: ContextVar[bool] = ContextVar("frachybrid_detached_figures", default=False)


@contextmanager
def detached_figures() -> Iterator[None]:
    """Inside this context, plots are plain ``matplotlib.figure.Figure`` objects unknown to pyplot.

    They need no backend and no ``plt.close``, and are safe in threads (the
    report writer, servers and workers use this).  Outside it, figures come from
    ``pyplot.subplots`` with whatever backend the user has chosen: frachybrid
    never changes the backend.
    """
    token = _DETACHED.set(True)
    try:
        yield
    finally:
        _DETACHED.reset(token)


def _figure(nrows: int = 1, **kwargs: Any) -> Any:
    if _DETACHED.get():
        from matplotlib.figure import Figure

        fig = Figure(figsize=kwargs.pop("figsize", None))
        return fig, fig.subplots(nrows, 1, sharex=nrows > 1, **kwargs)
    import matplotlib.pyplot as plt

    return plt.subplots(nrows, 1, sharex=nrows > 1, **kwargs)


def two_axes(
    fig: Any,
    x: Any,
    top: Any,
    bottom: Any,
    labels: tuple[str, str, str],
    label: str | None,
    plot: str = "plot",
) -> Any:
    """Draw ``top`` and ``bottom`` against ``x`` on a two-axis figure (new if ``fig`` is None)."""
    if fig is None:
        fig, axes = _figure(2, figsize=(6, 5))
    else:
        axes = fig.axes
    getattr(axes[0], plot)(x, top, label=label)
    getattr(axes[1], plot)(x, bottom, label=label)
    axes[0].set_ylabel(labels[0])
    axes[1].set_ylabel(labels[1])
    axes[1].set_xlabel(labels[2])
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    if label:
        axes[0].legend()
    return fig


def bode_plot(data: BodeData, *, label: str | None = None, fig: Any = None) -> Any:
    """Magnitude (dB) and phase (degrees) against frequency (rad/s).

    Parameters
    ----------
    data : BodeData
    label : str, optional
        Legend label.
    fig : matplotlib Figure, optional
        Draw into an existing Bode figure (two axes) to overlay curves.
    """
    return two_axes(
        fig,
        data.omega,
        data.magnitude_db,
        data.phase_deg,
        ("magnitude (dB)", "phase (deg)", "frequency (rad/s)"),
        label,
        "semilogx",
    )


def nyquist_plot(data: NyquistData, *, label: str | None = None) -> Any:
    """Nyquist diagram (positive frequencies solid, mirror dashed), critical point marked."""
    fig, ax = _figure(1, figsize=(5, 5))
    ax.plot(data.response.real, data.response.imag, label=label)
    ax.plot(data.response.real, -data.response.imag, "--", alpha=0.5)
    ax.plot([-1], [0], "r+", markersize=12)
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.grid(True, alpha=0.3)
    return fig
