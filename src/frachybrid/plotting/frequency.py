"""Bode and Nyquist plots; each returns the matplotlib figure."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TYPE_CHECKING, Any

from frachybrid.plotting.text import literal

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


def _inline_notebook() -> bool:
    """A Jupyter kernel with matplotlib's inline backend (read, never changed): there a figure known
    to pyplot is shown at the end of the cell *and* as the cell's returned value, twice."""
    import sys

    ipython = sys.modules.get("IPython")
    if ipython is None or "matplotlib" not in sys.modules:
        return False
    shell = ipython.get_ipython() if hasattr(ipython, "get_ipython") else None
    if shell is None or type(shell).__name__ != "ZMQInteractiveShell":
        return False
    import matplotlib

    return "inline" in str(matplotlib.get_backend()).lower()


def _figure(nrows: int = 1, **kwargs: Any) -> Any:
    """A new figure and its axes: a plain Figure unknown to pyplot inside :func:`detached_figures`
    and in an inline notebook (the cell shows the figure it returns, once), else from pyplot."""
    if _DETACHED.get() or _inline_notebook():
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
    x_bottom: Any = None,
) -> Any:
    """Draw ``top`` and ``bottom`` against ``x`` (``bottom`` against ``x_bottom`` when given) on a
    two-axis figure (new if ``fig`` is None)."""
    if fig is None:
        fig, axes = _figure(2, figsize=(6, 5))
    else:
        axes = fig.axes
    label = literal(label)
    getattr(axes[0], plot)(x, top, label=label)
    getattr(axes[1], plot)(x if x_bottom is None else x_bottom, bottom, label=label)
    axes[0].set_ylabel(labels[0])
    axes[1].set_ylabel(labels[1])
    axes[1].set_xlabel(labels[2])
    for ax in axes:  # decades clearly, the minor lines faint (a dense minor grid hid the curves)
        ax.grid(True, which="major", alpha=0.35)
        ax.grid(True, which="minor", alpha=0.08)
    if label:
        axes[0].legend()
    return fig


def bode_plot(data: BodeData, *, label: str | None = None, fig: Any = None, margins: Any = None) -> Any:
    """Magnitude (dB) and phase (degrees) against frequency (rad/s).

    Parameters
    ----------
    data : BodeData
    label : str, optional
        Legend label.
    fig : matplotlib Figure, optional
        Draw into an existing Bode figure (two axes) to overlay curves.
    margins : Margins, optional
        Mark the gain crossover and the phase margin (and the phase crossover with the gain margin).
    """
    import math

    fig = two_axes(
        fig,
        data.omega,
        data.magnitude_db,
        data.phase_deg,
        ("magnitude (dB)", "phase (deg)", "frequency (rad/s)"),
        label,
        "semilogx",
    )
    if margins is not None:
        mag_ax, ph_ax = fig.axes[0], fig.axes[1]
        wc, pm = margins.gain_crossover, margins.phase_margin
        if math.isfinite(wc) and math.isfinite(pm):
            mag_ax.axvline(wc, color="0.5", linewidth=0.7, linestyle=":")
            ph_ax.vlines(wc, -180.0, pm - 180.0, color="tab:red", linewidth=1.5)
            ph_ax.annotate(
                f"PM {pm:.1f}° at {wc:.3g} rad/s",
                (wc, pm - 180.0),
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
            )
        wp, gm = margins.phase_crossover, margins.gain_margin
        if math.isfinite(wp) and math.isfinite(gm):
            mag_ax.vlines(wp, -gm, 0.0, color="tab:green", linewidth=1.5)
            mag_ax.annotate(
                f"GM {gm:.1f} dB", (wp, -gm), fontsize=7, xytext=(4, -10), textcoords="offset points"
            )
        ph_ax.axhline(-180.0, color="0.6", linewidth=0.6)
    return fig


def nyquist_plot(
    data: NyquistData,
    *,
    label: str | None = None,
    zoom: float | str | None = "auto",
    unit_circle: bool = True,
    markers: bool = True,
) -> Any:
    """Nyquist diagram: positive frequencies solid, mirror dashed, the critical point −1 marked.

    Parameters
    ----------
    data : NyquistData
    label : str, optional
        Legend label.
    zoom : float, "auto" or None
        Half-width of the view around the origin: ``"auto"`` (default) shows ``|L| <= 3`` when the
        curve goes farther (the region that decides stability margins), a number sets it, ``None``
        autoscales to the whole curve.
    unit_circle : bool
        Draw ``|L| = 1``.
    markers : bool
        Mark the gain crossovers (``|L| = 1``, with the phase margin) and the phase crossovers on
        the negative real axis (with the gain margin), located on the data's frequency grid.
    """
    import numpy as np

    fig, ax = _figure(1, figsize=(5, 5))
    L = data.response
    (line,) = ax.plot(L.real, L.imag, label=literal(label))
    ax.plot(L.real, -L.imag, "--", alpha=0.5, color=line.get_color())
    ax.plot([-1], [0], "r+", markersize=12, label="−1")
    if unit_circle:
        th = np.linspace(0, 2 * np.pi, 361)
        ax.plot(np.cos(th), np.sin(th), color="0.6", linewidth=0.7)
    if markers and L.size > 1:
        mag = np.log(np.abs(L) + 1e-300)
        for k in np.nonzero(np.sign(mag[1:]) != np.sign(mag[:-1]))[0]:
            f = mag[k] / (mag[k] - mag[k + 1])
            z = L[k] + f * (L[k + 1] - L[k])
            pm = float(np.degrees(np.angle(z)) % 360.0 - 180.0)
            ax.plot(z.real, z.imag, "o", color="tab:red", markersize=5)
            ax.annotate(
                f"PM {pm:.1f}°", (z.real, z.imag), fontsize=7, xytext=(5, 5), textcoords="offset points"
            )
        im = L.imag
        for k in np.nonzero((np.sign(im[1:]) != np.sign(im[:-1])) & (L.real[:-1] < 0))[0]:
            f = im[k] / (im[k] - im[k + 1])
            x = float(L[k].real + f * (L[k + 1].real - L[k].real))
            if x < 0:
                ax.plot(x, 0.0, "s", color="tab:green", markersize=5)
                ax.annotate(
                    f"GM {-20 * np.log10(-x):.1f} dB",
                    (x, 0.0),
                    fontsize=7,
                    xytext=(5, -12),
                    textcoords="offset points",
                )
    half = None
    if zoom == "auto":
        half = 3.0 if np.max(np.abs(L)) > 3.0 else None
    elif zoom is not None:
        half = float(zoom)
    if half is not None:
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_title(f"view |Re|, |Im| <= {half:g} (zoom=None for the whole curve)", fontsize=8)
    ax.set_aspect("equal", adjustable="datalim" if half is None else "box")
    ax.set_xlabel("Re L(jω)")
    ax.set_ylabel("Im L(jω)")
    ax.grid(True, alpha=0.3)
    if label:
        ax.legend(fontsize=8)
    return fig


def pseudo_sensitivity_plot(ps: Any, *, label: str | None = None, fig: Any = None) -> Any:
    """Pseudo-sensitivity ``|S_∞|`` against the base loop's ``|S|`` and the first HOSISFs (dB).

    Frequencies where the two-resets-per-period assumption fails are marked with crosses (the
    values there are not the loop's).
    """
    import numpy as np

    if fig is None:
        fig, ax = _figure(1, figsize=(6, 4))
    else:
        ax = fig.axes[0]
    db = 20 * np.log10(np.maximum(ps.magnitude, 1e-300))
    ax.semilogx(ps.omega, db, label=literal(label or "pseudo-sensitivity |S∞|"))
    ax.semilogx(ps.omega, 20 * np.log10(np.abs(ps.linear)), "--", label="linear |S| (base)")
    for i, n in enumerate(ps.harmonics[:3]):
        ax.semilogx(ps.omega, 20 * np.log10(np.maximum(np.abs(ps.S[:, i]), 1e-300)), lw=0.8, label=f"|S_{n}|")
    bad = ~ps.two_resets
    if np.any(bad):
        ax.semilogx(ps.omega[bad], db[bad], "x", color="k", label="more than two resets per period")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("magnitude (dB)")
    ax.grid(True, which="major", alpha=0.4)
    ax.legend(fontsize="small")
    return fig


def hosidf_plot(omega: Any, H: Any, n: Any, *, title: str | None = None, fig: Any = None) -> Any:
    """Bode plot of HOSIDFs: ``H`` of shape ``(len(omega), len(n))`` from :func:`frachybrid.hosidf`."""
    import numpy as np

    H = np.asarray(H).reshape(len(omega), -1)
    mags = 20 * np.log10(np.maximum(np.abs(H), 1e-300))
    phases = np.degrees(np.unwrap(np.angle(H), axis=0))
    fig = two_axes(fig, omega, mags, phases, ("magnitude (dB)", "phase (°)", "ω (rad/s)"), None, "semilogx")
    for ax in fig.axes:
        ax.legend([f"H_{k}" for k in np.atleast_1d(n)], fontsize="small")
    if title:
        fig.axes[0].set_title(literal(title))
    return fig
