"""Chapter: what a reset of a fractional state means (the paper's open question, issue 30).

The diffusive representation (:mod:`frachybrid.hybrid.diffusive`) gives a fractional state its true,
infinite-dimensional state ``z(ξ)``; a reset is then a map on ``z``, and the four rules are four
different controllers.  This chapter shows the family (``z(ξ)`` before and after one reset under
each rule), the equivalences with the named memory policies (measured, not assumed), and, for the
paper's fractional claims, which rules reproduce each.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.hybrid.diffusive import RULES, DiffusiveCoordinates, diffusive_coordinates
from frachybrid.report.compare import claim, computed
from frachybrid.report.examples.common import Example, ExampleResult, Progress, _noop, scenario
from frachybrid.scenario import build_controller

TITLE = "What a reset of a fractional state means"
SERVO = str(scenario("servo-pi").plant.model)


def _max_difference(a: Any, b: Any) -> float:
    t = np.linspace(0.0, float(min(a.t[-1], b.t[-1])), 4001)
    ta, ia = np.unique(a.t, return_index=True)
    tb, ib = np.unique(b.t, return_index=True)
    return float(np.max(np.abs(np.interp(t, ta, a.y[ia]) - np.interp(t, tb, b.y[ib]))))


def _z_before_after(alpha: float, t_reset: float) -> dict[str, Any]:
    """``z(ξ)`` of a CI^α driven by ``sin t`` just before a reset at ``t_reset`` to half its value,
    and after it under each rule (the modes in closed form, ``z_k = ∫ e^{-ξ_k(t-s)} sin s ds``)."""
    coords = diffusive_coordinates(np.array([alpha]), 20.0, 1e-3, 1e-7, "erase")
    assert isinstance(coords, DiffusiveCoordinates)
    sl = coords.blocks[0][1]
    xi = coords.rates[0]
    z = np.zeros(coords.L.shape[1])
    # ∫_0^T e^{-ξ(T-s)} sin s ds in closed form
    T = t_reset
    with np.errstate(over="ignore", invalid="ignore"):
        zk = (xi * math.sin(T) - math.cos(T) + np.exp(-xi * T)) / (1.0 + xi**2)
    zk[xi == 0] = 1.0 - math.cos(T)
    z[sl] = zk
    x = float((coords.L @ z)[0])
    out: dict[str, Any] = {"xi": xi, "before": z[sl].copy(), "x": x}
    for rule in RULES:
        c = diffusive_coordinates(np.array([alpha]), 20.0, 1e-3, 1e-7, rule)
        after = c.state(z, np.array([0.5 * x]), np.array([True]))
        out[rule] = after[sl]
    return out


def run(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """The family, the equivalences, the paper's fractional claims under each rule."""
    t0 = time.perf_counter()
    out = ExampleResult("memory", TITLE)
    dt = 2e-3 if fast else 1e-3
    progress("equivalences")
    rows: list[dict[str, Any]] = []
    for name, C in (
        ("CI^0.5", fh.clegg(1.0, 0.5)),
        ("CI^0.75", fh.clegg(1.0, 0.75)),
        ("PI^0.6+CI^0.6", fh.pi_ci(1.0, 1.0, 0.6, 0.6)),
    ):
        loop = fh.Loop("1/(s+1)", C, reference=np.sin)
        runs = {rule: fh.simulate(loop, 20.0, dt, memory=fh.Diffusive(rule)) for rule in RULES}
        ref = {m: fh.simulate(loop, 20.0, dt, memory=m) for m in ("restart", "keep")}
        ref["oustaloup"] = fh.simulate(loop, 20.0, dt, memory=fh.OustaloupMemory((1e-3, 1e3), 9))
        rows.append(
            {
                "controller": name,
                "erase vs restart": _max_difference(runs["erase"], ref["restart"]),
                "dc-jump vs keep": _max_difference(runs["dc-jump"], ref["keep"]),
                "erase vs oustaloup": _max_difference(runs["erase"], ref["oustaloup"]),
                "scale vs keep": _max_difference(runs["scale"], ref["keep"]),
                "project vs keep": _max_difference(runs["project"], ref["keep"]),
                "resets": int(runs["erase"].reset_times.size),
            }
        )
    out.tables["equivalences: max |Δy| on [0, 20] s, 1/(s+1), r = sin t"] = {
        "columns": list(rows[0]),
        "rows": rows,
    }
    ci = rows[0]
    out.findings.append(
        claim(
            "memory.erase_is_restart",
            "erase ≡ restart for a pure CI^α",
            float(ci["erase vs restart"]) < 1e-5,
            True,
            f"max |Δy| = {ci['erase vs restart']:.2g} (CI^0.5), {rows[1]['erase vs restart']:.2g} (CI^0.75); for "
            f"PI^0.6+CI^0.6 {rows[2]['erase vs restart']:.2g}: restart also cuts the PI^α memory",
        )
    )
    out.findings.append(
        claim(
            "memory.dc_jump_is_keep",
            "dc-jump ≡ keep",
            max(float(r["dc-jump vs keep"]) for r in rows) < 1e-4,
            True,
            "max |Δy| "
            + ", ".join(f"{r['dc-jump vs keep']:.2g} ({r['controller']})" for r in rows)
            + f" at dt = {dt:g} s (the keep solver's step error: 6e-7 at dt = 1e-3 s)",
        )
    )
    progress("the paper's fractional claims under each rule")
    claims: list[dict[str, Any]] = []
    w = [2.0]  # one frequency: the evidence is the rule that matches, not the curve
    for rule in RULES:
        df = fh.describing_function(fh.clegg(1.0, 0.5), w, "numerical", 1, fh.Diffusive(rule), tol=1e-4)
        paper = fh.paper.paper_cialpha_df(w, 0.5)
        lc = {}
        for a in (0.75, 0.5):
            C = build_controller(scenario("servo-fpci").controller.model_copy(update={"alpha": a}))
            res = fh.simulate(fh.Loop(SERVO, C), 8.0, dt, memory=fh.Diffusive(rule))
            lc[a] = res.metrics()["limit_cycle"].verdict
        pc = fh.poincare_limit_cycle(
            fh.Loop(SERVO, build_controller(scenario("servo-fpci").controller)),
            t_final=8.0,
            dt=dt,
            memory=fh.Diffusive(rule),
        )
        claims.append(
            {
                "rule": rule,
                "CI^0.5 DF = the printed DF_FPICI (read as its reciprocal): max rel. diff.": float(
                    np.max(np.abs(df / paper - 1))
                ),
                "FPCI α = 0.75: limit cycle": lc[0.75],
                "FPCI α = 0.75: exact Poincaré cycle, period s": pc.period if pc.found else "none",
                "FPCI α = 0.5: limit cycle": lc[0.5],
            }
        )
    out.tables["the paper's fractional claims under each reset rule"] = {
        "columns": list(claims[0]),
        "rows": claims,
    }
    dc = next(r for r in claims if r["rule"] == "dc-jump")
    out.findings.append(
        computed(
            "memory.printed_df_rule",
            "rule whose CI^0.5 describing function is the printed DF_FPICI",
            ", ".join(r["rule"] for r in claims if r[list(r)[1]] < 1e-2) or "none",
            note=f"dc-jump (keep) differs by {dc[list(dc)[1]]:.2g}; erase (restart) is the Caputo-restart DF",
        )
    )
    no_cycle = [r["rule"] for r in claims if r["FPCI α = 0.75: limit cycle"] == "no"]
    out.findings.append(
        computed(
            "memory.fpci_075_rules",
            "rules under which the servo FPCI at α = 0.75 has no limit cycle (the paper's claim)",
            ", ".join(no_cycle) or "none",
            note="the paper's 'no limit cycle at α = 0.75' holds when the reset keeps the history (dc-jump, "
            "i.e. keep) or undoes itself (project); erase (restart) and scale give a limit cycle",
        )
    )
    out.figures["z_reset"] = _z_before_after(0.5, 2.5)
    out.notes.append(
        "The four rules are four controllers: erase forgets the past (a pure CI^α then restarts), dc-jump "
        "keeps it and puts the jump into the ξ = 0 mode (keep), scale rescales the whole history, project "
        "puts the smallest change (in ∫ μ|Δz|²/ξ) into the fastest modes, which undo it within 1/ξ_max."
    )
    out.settings = {"dt s": dt, "quadrature tol": 1e-7, "plant": "1/(s+1)", "servo plant": SERVO}
    out.elapsed = time.perf_counter() - t0
    return out


def figures(res: ExampleResult) -> dict[str, Any]:
    """``z(ξ)`` before and after one reset under each rule."""
    from frachybrid.plotting.frequency import _figure

    d = res.figures["z_reset"]
    fig, ax = _figure(1, figsize=(8, 4))
    xi = d["xi"]
    keep = xi > 0
    ax.semilogx(xi[keep], d["before"][keep], "k-", linewidth=2, label=f"before (x = {d['x']:.3g})")
    for rule in RULES:
        ax.semilogx(xi[keep], d[rule][keep], "--", label=f"after, {rule} (x⁺ = x/2)")
    ax.set_xlabel("ξ (1/s)")
    ax.set_ylabel("z(ξ)")
    ax.set_title("CI^0.5 driven by sin t, reset to half its value at t = 2.5 s (ξ = 0 mode not drawn)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return {"memory_z_reset": fig}


EXAMPLE = Example("memory", TITLE, ("servo-fpci",), run, figures)
