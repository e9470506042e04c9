"""The design page's closed-loop response: the data a run sends to the page, and its Bokeh view.

:func:`response_data` (pure, in the simulation worker) turns a :class:`~frachybrid.SimulationResult`
into what the page draws: the output, reference and control decimated to at most ``max_points``
samples by keeping each bucket's extremes (a peak is never smoothed away), the reset and switch
instants, and the step-metric markers at the times their definitions give
(:mod:`frachybrid.metrics`): the peak (overshoot), the 10 % and 90 % crossings of the rise time,
the first reach and the settling time.

:class:`ResponseView` draws the current run, the previous design's output (grey, dashed) and, when
the discrete implementation is simulated, the continuous output beside the sampled one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_POINTS", "ResponseView", "decimate", "response_data"]

#: Samples per curve sent to the page (numpy arrays: Bokeh sends them binary, not as JSON lists).
MAX_POINTS = 1000


def decimate(t: NDArray[np.float64], *ys: NDArray[np.float64], n: int = MAX_POINTS) -> NDArray[np.int64]:
    """Indices of at most about ``n`` samples keeping, in each of ``n/2`` buckets, the first and last
    sample and each curve's minimum and maximum (sorted, unique)."""
    size = t.size
    if size <= n:
        return np.arange(size)
    buckets = max(1, n // (2 + 2 * len(ys)))
    edges = np.linspace(0, size, buckets + 1).astype(np.int64)
    keep = [edges[:-1], edges[1:] - 1]
    for y in ys:
        for reduce in (np.minimum, np.maximum):
            arg = reduce.reduceat(y, edges[:-1])
            # the first index in each bucket where the extreme is reached
            hit = np.flatnonzero(y == np.repeat(arg, np.diff(edges)))
            owner = np.searchsorted(edges, hit, side="right") - 1
            first = np.unique(owner, return_index=True)[1]
            keep.append(hit[first])
    return np.unique(np.concatenate(keep))


def _markers(r: Any, m: Any) -> dict[str, list[Any]]:
    """The step-metric markers (time, value, label) of a run and its metrics."""
    t, y = r.t, r.y
    lo, hi = m.window
    inside = (t >= lo) & (t <= hi)
    rf = float(r.r[inside][-1]) if np.any(inside) else math.nan
    out: dict[str, list[Any]] = {"t": [], "y": [], "text": []}

    def add(time: float, value: float, text: str) -> None:
        if math.isfinite(time) and math.isfinite(value):
            out["t"].append(float(time))
            out["y"].append(float(value))
            out["text"].append(text)

    if math.isfinite(rf) and rf != 0.0 and np.any(inside):
        ti, yi = t[inside], y[inside]
        if m.overshoot_pct > 1e-9:
            k = int(np.argmax(yi) if rf > 0 else np.argmin(yi))
            add(ti[k], yi[k], f"Mp {m.overshoot_pct:.3g} %")
        above = np.flatnonzero((yi - 0.1 * rf) * np.sign(rf) >= 0)
        if above.size and math.isfinite(m.rise_time):
            t10 = float(ti[above[0]])
            add(t10, 0.1 * rf, "10 %")
            add(t10 + m.rise_time, 0.9 * rf, f"90 % (rise {m.rise_time:.3g} s)")
        add(lo + m.first_reach_time, rf, f"first reach {m.first_reach_time:.3g} s")
        if math.isfinite(m.settling_time) and m.settling_time > 0:
            k = min(int(np.searchsorted(ti, lo + m.settling_time)), ti.size - 1)
            add(lo + m.settling_time, yi[k], f"settled (2 %) {m.settling_time:.3g} s")
    return out


def response_data(r: Any, max_points: int = MAX_POINTS) -> dict[str, Any]:
    """What the page draws of a run (see the module docstring): the curves as float arrays (sent
    to the browser in binary), the markers as lists."""
    idx = decimate(r.t, r.y, r.u, n=max_points)
    m = r.metrics()
    resets = np.asarray(r.reset_times, dtype=float)
    y_at_resets = np.interp(resets, r.t, r.y) if resets.size else resets
    return {
        "t": np.ascontiguousarray(r.t[idx]),
        "y": np.ascontiguousarray(r.y[idx]),
        "u": np.ascontiguousarray(r.u[idx]),
        "r": np.ascontiguousarray(r.r[idx]),
        "resets": {"t": resets.tolist(), "y": y_at_resets.tolist()},
        "switches": np.asarray(r.switch_times, dtype=float).tolist(),
        "markers": _markers(r, m),
        "limit_cycle": m["limit_cycle"].verdict,
    }


class ResponseView:
    """Output (with the reference) over control, sharing the time axis; the previous design's
    output and the continuous output under a sampled run overlaid; markers labelled."""

    def __init__(self, y_label: str = "output y", u_label: str = "control u") -> None:
        from bokeh.layouts import column
        from bokeh.models import ColumnDataSource
        from bokeh.plotting import figure

        self.fig_y = figure(height=260, sizing_mode="stretch_width", y_axis_label=y_label)
        self.fig_u = figure(
            height=170, sizing_mode="stretch_width", x_range=self.fig_y.x_range,
            x_axis_label="time (s)", y_axis_label=u_label,
        )  # fmt: skip
        self.current = ColumnDataSource({"t": [], "y": [], "u": [], "r": []})
        self.previous = ColumnDataSource({"t": [], "y": []})
        self.continuous = ColumnDataSource({"t": [], "y": []})
        self.marks = ColumnDataSource({"t": [], "y": [], "text": []})
        self.resets = ColumnDataSource({"t": [], "y": []})
        self.switches = ColumnDataSource({"t": [], "y0": [], "y1": []})
        fy = self.fig_y
        fy.line(
            "t", "y", source=self.previous, color="gray", line_dash="dashed", legend_label="previous design"
        )
        fy.line("t", "y", source=self.continuous, color="#2ca02c", legend_label="continuous (beside sampled)")
        fy.line("t", "r", source=self.current, color="black", line_dash="dotted", legend_label="reference")
        fy.line("t", "y", source=self.current, color="#1f77b4", line_width=2, legend_label="output")
        fy.scatter(
            "t", "y", source=self.resets, marker="triangle", size=6, color="#d62728", legend_label="resets"
        )
        fy.segment("t", "y0", "t", "y1", source=self.switches, color="#9467bd", line_dash="dashed",
                   legend_label="switches")  # fmt: skip
        fy.scatter("t", "y", source=self.marks, size=8, color="#ff7f0e", legend_label="step metrics")
        fy.text("t", "y", text="text", source=self.marks, text_font_size="8pt", x_offset=5, y_offset=-4)
        self.fig_u.line("t", "u", source=self.current, color="#1f77b4")
        fy.legend.location = "bottom_right"
        fy.legend.click_policy = "hide"
        self.layout = column(self.fig_y, self.fig_u, sizing_mode="stretch_width")
        self._last: dict[str, Any] | None = None

    def update(self, data: dict[str, Any], continuous: dict[str, Any] | None = None) -> None:
        """Draw a run (and, for a sampled one, the continuous run beside it); the run drawn before
        becomes the previous design."""
        if self._last is not None:
            self.previous.data = {"t": self._last["t"], "y": self._last["y"]}
        self._last = data
        self.current.data = {k: data[k] for k in ("t", "y", "u", "r")}
        self.continuous.data = (
            {"t": continuous["t"], "y": continuous["y"]} if continuous is not None else {"t": [], "y": []}
        )
        self.marks.data = data["markers"]
        self.resets.data = data["resets"]
        ys = np.concatenate([np.asarray(data["y"], dtype=float), np.asarray(data["r"], dtype=float)])
        ys = ys[np.isfinite(ys)]
        lo, hi = (float(ys.min()), float(ys.max())) if ys.size else (0.0, 1.0)
        sw = data["switches"]
        self.switches.data = {"t": sw, "y0": [lo] * len(sw), "y1": [hi] * len(sw)}
