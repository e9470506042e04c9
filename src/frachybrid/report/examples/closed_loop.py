"""The frequency-domain view of an example's reset controllers: HOSIDFs, pseudo-sensitivity against
the base loop's |S|, and one simulated check per controller (issue 29's report section)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import computed
from frachybrid.report.examples.common import ExampleResult, Progress
from frachybrid.reset.closedloop import crossover_grid

#: Decades either side of the base loop's crossover, and frequencies (full, fast).
DECADES, POINTS, POINTS_FAST = 2.0, 200, 60
#: Simulated check: periods run, points per period (full, fast).
PERIODS, PER_PERIOD, PER_PERIOD_FAST = 40, 2000, 500


def _check_frequency(ps: Any) -> float:
    """The peak's frequency when two resets per period hold there, else the lowest frequency above
    every flagged one (where they hold)."""
    k = int(np.argmax(np.where(ps.two_resets, ps.magnitude, -np.inf)))
    if ps.two_resets[k]:
        return float(ps.omega[k])
    bad = np.nonzero(~ps.two_resets)[0]
    above = np.arange(bad[-1] + 1, ps.omega.size) if bad.size else np.arange(ps.omega.size)
    return float(ps.omega[above[0]]) if above.size else math.nan


def _simulated_peak(plant: Any, C: Any, w: float, per_period: int) -> tuple[float, int]:
    T = 2 * math.pi / w
    loop = fh.Loop(plant, C, reference=lambda t: np.sin(w * t))
    res = fh.simulate(loop, PERIODS * T, T / per_period, memory="keep")
    last = res.t >= (PERIODS - 1) * T
    resets = int(np.count_nonzero(res.reset_times >= (PERIODS - 1) * T))
    return float(np.max(np.abs(res.e[last]))), resets


def closed_loop_study(
    out: ExampleResult, key: str, plant: Any, controllers: dict[str, Any], fast: bool, progress: Progress
) -> None:
    """Add the table, findings and figure data of the frequency-domain analysis to ``out``."""
    progress("closed-loop frequency response (pseudo-sensitivity)")
    rows, curves, hosidfs = [], {}, {}
    for name, C in controllers.items():
        w = crossover_grid(C, plant, DECADES, POINTS_FAST if fast else POINTS)
        ps = fh.pseudo_sensitivity(fh.Loop(plant, C), w, memory="keep")
        curves[name] = ps
        hosidfs[name] = (w, fh.hosidf(C, w, n=[1, 3, 5], memory="keep"))
        wk = _check_frequency(ps)
        one = fh.pseudo_sensitivity(fh.Loop(plant, C), [wk], memory="keep")
        sim, resets = _simulated_peak(plant, C, wk, PER_PERIOD_FAST if fast else PER_PERIOD)
        rel = abs(float(one.magnitude[0]) - sim) / sim
        bad = w[~ps.two_resets]
        k, kl = ps.valid_peak_index(), int(np.argmax(np.abs(ps.linear)))
        rows.append(
            {
                "controller": name,
                "peak |S∞| dB (two resets)": 20 * math.log10(float(ps.magnitude[k])) if k >= 0 else math.nan,
                "at ω rad/s": float(w[k]) if k >= 0 else math.nan,
                "peak linear |S| dB": 20 * math.log10(float(abs(ps.linear[kl]))),
                "linear at ω rad/s": float(w[kl]),
                "more than 2 resets/period, ω rad/s": f"{bad.min():.4g}–{bad.max():.4g}"
                if bad.size
                else "none",
                "check ω rad/s": wk,
                "|S∞| at check": float(one.magnitude[0]),
                "simulated peak |e|": sim,
                "relative difference": rel,
                "simulated resets/period": resets,
            }
        )
        out.findings.append(
            computed(
                f"{key}.{name}.pseudo_sensitivity_check",
                f"{name}: pseudo-sensitivity against the simulated peak error at {wk:.4g} rad/s",
                rel,
                note=f"|S∞| = {float(one.magnitude[0]):.6g} from the HOSISFs, {sim:.6g} from a "
                f"{PERIODS}-period simulation (memory keep, {resets} resets in its last period)",
            )
        )
    out.tables["closed-loop frequency response (pseudo-sensitivity)"] = {
        "columns": list(rows[0]),
        "rows": rows,
    }
    out.figures[f"{key}_closed_loop"] = curves
    out.figures[f"{key}_hosidf"] = hosidfs
    out.notes.append(
        "Pseudo-sensitivity |S∞(ω)|: the peak error of the periodic steady state for r = sin ωt, from "
        "the closed-loop HOSISFs (fh.pseudo_sensitivity), valid where two resets per period hold; the "
        "flagged band is where the loop resets more often and the values are not its own."
    )
