"""Figures of sweeps: heat maps over two parameters, lines over one, histograms and CDFs of samples."""

from __future__ import annotations

from typing import Any

import numpy as np

from frachybrid.errors import ModelError
from frachybrid.plotting.frequency import _figure
from frachybrid.plotting.text import literal

__all__ = ["probability_plot", "sweep_plot"]


def sweep_plot(
    result: Any, variable: str, *, x: str | None = None, y: str | None = None, cdf: bool = False
) -> Any:
    """``variable`` over the grid (heat map for two parameters, a line for one) or its histogram
    (``cdf=True``: the empirical CDF) over Monte Carlo samples."""
    if result.kind == "samples":
        df = result.data
        if variable not in df:
            raise ModelError(f"no column {variable!r}; have {', '.join(map(str, df.columns))}")
        v = np.asarray(df[variable], dtype=float)
        v = v[np.isfinite(v)]
        fig, ax = _figure(1, figsize=(5.5, 3.4))
        if cdf:
            s = np.sort(v)
            ax.step(s, np.arange(1, s.size + 1) / s.size, where="post")
            ax.set_ylabel("fraction of cases")
        else:
            ax.hist(v, bins=min(40, max(5, int(np.sqrt(v.size)))))
            ax.set_ylabel("cases")
        ax.set_xlabel(literal(variable))
        ax.set_title(f"{v.size} Monte Carlo cases (seed {result.seed})", fontsize=9)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        return fig
    ds = result.data
    if variable not in ds:
        raise ModelError(f"no variable {variable!r}; have {', '.join(map(str, ds.data_vars))}")
    dims = list(ds[variable].dims)
    da = ds[variable].astype(float)
    if len(dims) == 1:
        fig, ax = _figure(1, figsize=(5.5, 3.4))
        ax.plot(ds[dims[0]].values, da.values, "o-")
        ax.set_xlabel(literal(dims[0]))
        ax.set_ylabel(literal(variable))
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        return fig
    xd = x or dims[-1]
    yd = y or next(d for d in dims if d != xd)
    other = [d for d in dims if d not in (xd, yd)]
    if other:
        da = da.isel(dict.fromkeys(other, 0))
    da = da.transpose(yd, xd)
    fig, ax = _figure(1, figsize=(6, 4.2))
    xs, ys = ds[xd].values, ds[yd].values
    mesh = ax.pcolormesh(_edges(xs), _edges(ys), da.values, shading="flat")
    fig.colorbar(mesh, ax=ax, label=literal(variable))
    ax.set_xlabel(literal(xd))
    ax.set_ylabel(literal(yd))
    ax.set_title(
        literal(variable)
        + (f" ({', '.join(f'{literal(d)} = {ds[d].values[0]:g}' for d in other)})" if other else ""),
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def probability_plot(result: Any, columns: list[str]) -> Any:
    """The fraction of cases in which each boolean column holds (e.g. each spec)."""
    probs = [result.probability(c) for c in columns]
    fig, ax = _figure(1, figsize=(6, 0.5 + 0.45 * len(columns)))
    ax.barh([literal(c) for c in columns], probs)
    ax.set_xlim(0, 1)
    ax.set_xlabel("probability")
    for i, p in enumerate(probs):
        ax.text(min(p + 0.01, 0.93), i, f"{p:.2f}", va="center", fontsize=8)
    fig.tight_layout()
    return fig


def _edges(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
