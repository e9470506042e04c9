"""Figures of sweeps: heat maps over two parameters, lines over one, histograms and CDFs of samples."""

from __future__ import annotations

from typing import Any

import numpy as np

from frachybrid.errors import ModelError
from frachybrid.plotting.frequency import _figure
from frachybrid.plotting.text import literal

__all__ = ["LABELS", "label", "probability_plot", "sweep_plot"]

#: Axis labels of the usual sweep fields and metrics (symbols and units); others are shown as named.
LABELS = {
    "controller.alpha": "integrator order α",
    "controller.p_reset": "P_reset",
    "controller.reset.gain": "reset value gain K",
    "controller.kp": "K_p",
    "controller.ki": "K_i",
    "controller.kd": "K_d",
    "controller.lam": "λ",
    "controller.mu": "μ",
    "controller.ti": "τ_i (s)",
    "overshoot_pct": "overshoot (%)",
    "max_deviation_pct": "max deviation (%)",
    "rise_time": "rise time (s)",
    "settling_time": "settling time (s)",
    "first_reach_time": "first reach time (s)",
    "steady_state_error": "steady-state error",
    "max_u": "max |u|",
    "ise": "ISE (s)",
    "iae": "IAE (s)",
    "itae": "ITAE (s²)",
    "limit_cycle": "limit cycle",
    "phase_margin": "phase margin (°)",
    "gain_crossover": "gain crossover (rad/s)",
}


def label(name: str) -> str:
    """The axis label of a sweep field or metric (:data:`LABELS`), else the name as typed."""
    return literal(LABELS.get(name, name))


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
        ax.set_xlabel(label(variable))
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
        ax.set_xlabel(label(dims[0]))
        ax.set_ylabel(label(variable))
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
    values = da.values
    finite = values[np.isfinite(values)]
    if ds[variable].dtype == bool or (finite.size and np.all(np.isin(finite, (0.0, 1.0)))):
        # a yes/no map: two colours and a two-entry bar, not a continuous scale
        from matplotlib.colors import ListedColormap

        mesh = ax.pcolormesh(
            _edges(xs), _edges(ys), values, shading="flat", cmap=ListedColormap(["#d8e8f5", "#c0392b"]),
            vmin=-0.5, vmax=1.5,
        )  # fmt: skip
        bar = fig.colorbar(mesh, ax=ax, ticks=[0, 1])
        bar.ax.set_yticklabels(["no", "yes"])
        bar.set_label(label(variable))
    else:
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), values, shading="flat")
        fig.colorbar(mesh, ax=ax, label=label(variable))
    ax.set_xlabel(label(xd))
    ax.set_ylabel(label(yd))
    ax.set_title(
        label(variable)
        + (f" ({', '.join(f'{label(d)} = {ds[d].values[0]:g}' for d in other)})" if other else ""),
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def probability_plot(result: Any, columns: list[str]) -> Any:
    """The fraction of cases in which each boolean column holds (e.g. each spec)."""
    probs = [result.probability(c) for c in columns]
    fig, ax = _figure(1, figsize=(6, 0.5 + 0.45 * len(columns)))
    ax.barh([label(c) for c in columns], probs)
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
