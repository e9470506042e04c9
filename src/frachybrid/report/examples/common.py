"""Shared pieces of the paper's examples: the result record, the printed values, exact helpers."""

from __future__ import annotations

import cmath
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import Finding, Printed

__all__ = [
    "PRINTED",
    "Example",
    "ExampleResult",
    "Progress",
    "closed_form_uncertainty",
    "forced_pi",
    "grid_maximum",
    "margins_uncertainty",
    "phase_difference_uncertainty",
    "printed",
    "scenario",
]

Progress = Callable[[str], None]


@dataclass
class ExampleResult:
    """Findings, tables, figure data and settings of one example."""

    name: str
    title: str
    findings: list[Finding] = field(default_factory=list)
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    elapsed: float = 0.0


def _noop(_: str) -> None:
    return None


@dataclass(frozen=True)
class Example:
    """One example of the paper: its name, title, scenarios, computation and figures.

    ``run(fast, progress)`` returns an :class:`ExampleResult`; ``figures(result)`` returns the
    matplotlib figures by file stem (plotting only).  ``scenarios`` are the shipped scenario files
    whose plants and controllers the example uses.
    """

    name: str
    title: str
    scenarios: tuple[str, ...]
    run: Callable[..., ExampleResult]
    figures: Callable[[ExampleResult], dict[str, Any]]


def printed(example: str) -> dict[str, Printed]:
    """The paper's printed values of one example, from ``printed/<example>.toml`` (digits kept)."""
    text = (resources.files("frachybrid.report.examples") / "printed" / f"{example}.toml").read_text("utf-8")
    return {
        k: Printed(v["text"], v.get("unit", ""), v.get("where", "")) for k, v in tomllib.loads(text).items()
    }


#: The paper's printed values, as printed (digits kept), per example.
PRINTED: dict[str, dict[str, Printed]] = {
    name: printed(name) for name in ("vehicle", "microactuator", "servo")
}


def scenario(name: str) -> Any:
    """A shipped scenario (the example's loop as data)."""
    from frachybrid.scenario import load

    return load(name)


#: How the uncertainty of each kind of finding is derived (shown with every finding).
DENSER_GRID = "the change on a 4x denser frequency grid"
DT_HALVING = "the change when dt is doubled"
CLOSED_FORM = "a closed form in double precision: 16 ulp"


def closed_form_uncertainty(x: float) -> float:
    """A rounding bound for a value computed in closed form: 16 ulp of ``x``."""
    return 16.0 * math.ulp(abs(x)) if math.isfinite(x) else 0.0


def margins_uncertainty(L: Any) -> tuple[float, float]:
    """``(|Δω_c|, |ΔPM|)``: the change of the critical gain crossover (rad/s) and phase margin (deg)
    when ``fh.margins`` brackets on a grid four times denser than its default."""
    from frachybrid.frequency.margins import _grid

    g = fh.tf(L) if not isinstance(L, fh.FractionalTransferFunction) else L
    a = fh.margins(g)
    w = _grid(g, None)
    dense = np.geomspace(w[0], w[-1], 4 * w.size)
    b = fh.margins(g, omega=dense)
    return abs(a.gain_crossover - b.gain_crossover), abs(a.phase_margin - b.phase_margin)


def phase_difference_uncertainty(plants: list[Any], K: Any) -> float:
    """The change of ``fh.quadratic_stability``'s refined maximum (deg) on a 4x denser grid."""
    a = fh.quadratic_stability(plants, K).max_phase_difference
    b = fh.quadratic_stability(plants, K, n_omega=16_000).max_phase_difference
    return abs(a - b)


def grid_maximum(K: Any, plants: list[Any], lo: float, hi: float, n: int) -> float:
    """Largest sampled |arg c_1 - arg c_2| (deg) on ``logspace(lo, hi, n)`` rad/s (no refinement)."""
    from frachybrid.design.quadratic import characteristic_polynomial
    from frachybrid.models import quasipoly as qp

    w = np.logspace(lo, hi, n)
    c = [characteristic_polynomial(K, g) for g in plants]
    d = np.unwrap(np.angle(qp.evaluate_jw(c[0], w))) - np.unwrap(np.angle(qp.evaluate_jw(c[1], w)))
    return float(np.degrees(np.max(np.abs(d))))


def forced_pi(plant: Any, w_c: float, pm: float, lam: float) -> tuple[float, float]:
    """``(K_p, K_i)`` of ``K_p + K_i/s^λ`` with ``|K P(jω_c)| = 1`` and phase margin ``pm`` exactly."""
    k_target = cmath.exp(1j * math.radians(pm - 180.0)) / complex(fh.tf(plant).freqresp(np.array([w_c]))[0])
    b = (1j * w_c) ** -lam
    ki = k_target.imag / b.imag
    return k_target.real - ki * b.real, ki


def grid_table(result: Any, variables: list[str]) -> dict[str, Any]:
    """A sweep's grid as a table: one row per case, its parameters and ``variables``, the columns
    named with symbols and units (:data:`frachybrid.plotting.sweep.LABELS`)."""
    from frachybrid.plotting.sweep import LABELS

    df = result.to_pandas()
    cols = [*result.parameters, *variables]
    names = {c: LABELS.get(c, c) for c in cols}
    rows = [
        {names[c]: (bool(r[c]) if df[c].dtype.kind == "b" else float(r[c])) for c in cols}
        for _, r in df.iterrows()
    ]
    return {"columns": [names[c] for c in cols], "rows": rows}


def discrete_comparison(
    loop: Callable[[Any], Any],
    controllers: dict[str, Any],
    Ts: float,
    t_final: float,
    dt: float,
    method: Any = "tustin-cfe",
    window: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Continuous design vs its sampled implementation (zero-order hold, period ``Ts``) side by side:
    overshoot, max |u| and reset instants; ``loop(controller)`` builds the closed loop."""
    rows = []
    for name, C in controllers.items():
        cont = fh.simulate(loop(C), t_final, dt)
        samp = fh.simulate(loop(fh.discretize(C, Ts, method)), t_final, min(dt, Ts))
        mc, ms = cont.metrics(window), samp.metrics(window)
        rc, rs = cont.reset_times, samp.reset_times
        rows.append(
            {
                "controller": name,
                "overshoot % (continuous)": mc["overshoot_pct"],
                f"overshoot % (Ts = {Ts:g} s)": ms["overshoot_pct"],
                "max |u| (continuous)": mc["max_u"],
                f"max |u| (Ts = {Ts:g} s)": ms["max_u"],
                "resets": f"{rc.size} / {rs.size}",
                "first reset s (continuous / sampled)": "—"
                if rc.size == 0
                else f"{rc[0]:.6g} / {rs[0]:.6g}"
                if rs.size
                else f"{rc[0]:.6g} / none",
            }
        )
    return {"columns": list(rows[0]), "rows": rows}


def overshoot_shift_ts(
    loop: Callable[[Any], Any],
    C: Any,
    t_final: float,
    dt: float,
    ts_grid: Any,
    method: Any = "tustin-cfe",
    shift: float = 1.0,
) -> tuple[float, float, list[tuple[float, float]]]:
    """The sampling period at which the overshoot moves by ``shift`` points, the observed rate of
    the change as ``Ts → 0`` (log-log slope of the two smallest ``Ts``), and the scan."""
    base = float(fh.simulate(loop(C), t_final, dt).metrics()["overshoot_pct"])
    scan = []
    for Ts in ts_grid:
        os_ = float(
            fh.simulate(loop(fh.discretize(C, Ts, method)), t_final, min(dt, Ts)).metrics()["overshoot_pct"]
        )
        scan.append((float(Ts), abs(os_ - base)))
    ts = np.array([s[0] for s in scan])
    d = np.array([s[1] for s in scan])
    order = np.argsort(ts)
    ts, d = ts[order], d[order]
    rate = float(np.log(d[1] / d[0]) / np.log(ts[1] / ts[0])) if d[0] > 0 and d[1] > 0 else math.nan
    above = np.nonzero(d >= shift)[0]
    if above.size == 0:
        at = math.inf
    elif above[0] == 0:
        at = float(ts[0])
    else:
        i = int(above[0])  # log-log interpolation between the last Ts below and the first above
        f = (math.log(shift) - math.log(d[i - 1])) / (math.log(d[i]) - math.log(d[i - 1]))
        at = float(math.exp(math.log(ts[i - 1]) + f * (math.log(ts[i]) - math.log(ts[i - 1]))))
    return at, rate, scan


def overshoot_shift_finding(
    key: str,
    quantity: str,
    loop: Callable[[Any], Any],
    C: Any,
    t_final: float,
    dt: float,
    ts_grid: Any,
    method: Any,
    unit: str,
) -> Finding:
    """:func:`overshoot_shift_ts` as a computed finding, ``Ts`` shown in ``unit`` ("ms" or "µs")."""
    from frachybrid.report.compare import computed

    scale = {"ms": 1e3, "µs": 1e6}[unit]
    at, rate, scan = overshoot_shift_ts(loop, C, t_final, dt, ts_grid, method)
    value: float | str = (
        at * scale if math.isfinite(at) else f"not reached up to Ts = {scan[-1][0] * scale:g}"
    )
    return computed(
        key,
        quantity,
        value,
        unit,
        f"overshoot change {', '.join(f'{d:.3g}' for _, d in scan)} points at Ts = "
        f"{', '.join(f'{t * scale:g}' for t, _ in scan)} {unit}; rate as Ts → 0: {rate:.2f}",
    )


#: Symbols of the controller parameters in the report's text.
PARAMETER_SYMBOLS = {"kp": "K_p", "ki": "K_i", "kd": "K_d", "lam": "λ", "mu": "μ", "n": "N", "ti": "τ_i"}

#: Spec names in words (the tuning and spec tables).
SPEC_WORDS = {
    "phase_margin": "phase margin",
    "gain_crossover": "gain at the crossover frequency",
    "quadratic_stability": "max phase difference of the characteristic polynomials",
    "closed_loop_stable": "closed loop stable",
    "sensitivity": "sensitivity peak",
    "noise": "noise rejection",
    "flat_phase": "phase slope at the crossover",
    "steady_state_error": "steady-state error",
}


def parameters_text(parameters: dict[str, float]) -> str:
    """``K_p = 0.037, K_i = 0.1428, λ = 0.3065``."""
    return ", ".join(f"{PARAMETER_SYMBOLS.get(k, k)} = {v:.4g}" for k, v in parameters.items())


def spec_text(r: Any) -> str:
    """One spec result in words: ``phase margin 80° (≥ 80°, met)``; stability as yes/no."""
    if r.name == "closed_loop_stable":
        return "closed loop stable" if r.passed else "closed loop NOT stable"
    unit = {"deg": "°"}.get(r.unit, f" {r.unit}" if r.unit else "")
    relation = "≤" if r.name == "quadratic_stability" else "=" if r.kind == "eq" else "≥"
    verdict = "met" if r.passed else "NOT met"
    return f"{SPEC_WORDS.get(r.name, r.name.replace('_', ' '))} {r.achieved:.4g}{unit} ({relation} {r.target:.4g}{unit}, {verdict})"
