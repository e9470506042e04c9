"""Chapter: what a reset of a fractional state means (the paper's open question, issue 30).

The diffusive representation (:mod:`frachybrid.hybrid.diffusive`) gives a fractional state its true,
infinite-dimensional state ``z(ξ)``; a reset is then a map on ``z``, and the four rules are four
different controllers.  This chapter shows the family (``z(ξ)`` before and after one reset under
each rule), the equivalences with the named memory policies (measured, not assumed), and, for the
paper's fractional claims, which rules reproduce each.
"""

from __future__ import annotations

import itertools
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


def _equivalences(out: ExampleResult, dt: float) -> None:
    """erase ≡ restart (pure CI^α) and dc-jump ≡ keep, measured on three loops."""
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


#: The HOSIDF table's elements: a pure CI^α, and a partial reset, where scale differs from erase.
HOSIDF_ELEMENTS = (("CI^0.5", fh.clegg(1.0, 0.5)), ("FORE γ = 0.5, α = 0.6", fh.fore(1.0, 0.5, alpha=0.6)))


def _hosidf(out: ExampleResult) -> None:
    """H_1 and H_3 under each rule, exactly in the modes; erase and dc-jump against the restart and
    keep steady states solved by their own methods."""
    from frachybrid.reset.describing import keep_hosidf, periodic_restart_hosidf

    rows: list[dict[str, Any]] = []
    gaps = {"erase": 0.0, "dc-jump": 0.0}
    for name, C in HOSIDF_ELEMENTS:
        H = {rule: fh.hosidf(C, [1.0], [1, 3], memory=fh.Diffusive(rule))[0] for rule in RULES}
        # the references by their own methods: the restart half-period solve (a whole single state
        # restarted: erase), the frequency-domain keep solve (pure CI^α reset states only)
        ref = {"erase": periodic_restart_hosidf(C, [1.0], [1, 3], tol=1e-9)[0]}
        if not np.any(np.diag(np.asarray(C.A_r))):
            ref["dc-jump"] = keep_hosidf(C, [1.0], [1, 3])[0]
        for rule, value in ref.items():
            gaps[rule] = max(gaps[rule], float(np.max(np.abs(H[rule] - value)) / abs(value[0])))
        for rule in RULES:
            h1, h3 = H[rule]
            rows.append(
                {
                    "element": name,
                    "rule": rule,
                    "|H1|": abs(h1),
                    "arg H1 deg": math.degrees(np.angle(h1)),
                    "|H3|": abs(h3),
                    "arg H3 deg": math.degrees(np.angle(h3)),
                }
            )
    out.tables["HOSIDF at ω = 1 rad/s under each rule (periodic steady state in the modes)"] = {
        "columns": list(rows[0]),
        "rows": rows,
    }
    out.findings.append(
        claim(
            "memory.hosidf_erase_is_restart",
            "HOSIDF: erase ≡ restart and dc-jump ≡ keep",
            max(gaps.values()) < 1e-6,
            True,
            f"relative to |H1|: erase vs the restart half-period solve {gaps['erase']:.1g} (CI^0.5 and the "
            f"FORE: a whole state restarted), dc-jump vs the frequency-domain keep solve {gaps['dc-jump']:.1g} "
            "(CI^0.5; that solve takes pure CI^α states only); H1 and H3 at ω = 1 rad/s",
        )
    )
    proj = next(r for r in rows if r["rule"] == "project")
    out.notes.append(
        "Under project the reset's jump lives in modes faster than the quadrature's ξ_max and is undone "
        f"within 1/ξ_max: the CI^0.5 HOSIDF is the base linear response (|H1| = {proj['|H1|']:.4f}, "
        f"arg {proj['arg H1 deg']:.2f}°, |H3| = {proj['|H3|']:.1g}), the reset does nothing."
    )


def _servo_claims(out: ExampleResult, dt: float, fast: bool) -> list[dict[str, Any]]:
    """Per rule: the printed DF_FPICI, the FPCI's limit cycles over α (the exact Poincaré cycle at
    α = 0.75), and "lower α: fewer limit cycles"."""
    alphas = (0.5, 0.75, 1.0) if fast else (0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0)
    base = scenario("servo-fpci").controller
    claims: list[dict[str, Any]] = []
    for rule in RULES:
        df = fh.describing_function(fh.clegg(1.0, 0.5), [2.0], "periodic", 1, fh.Diffusive(rule))
        paper = fh.paper.paper_cialpha_df([2.0], 0.5)
        lc = {}
        for a in alphas:
            C = build_controller(base.model_copy(update={"alpha": a}))
            lc[a] = (
                fh.simulate(fh.Loop(SERVO, C), 8.0, dt, memory=fh.Diffusive(rule))
                .metrics()["limit_cycle"]
                .verdict
            )
        pc = fh.poincare_limit_cycle(
            fh.Loop(SERVO, build_controller(base)), t_final=8.0, dt=dt, memory=fh.Diffusive(rule)
        )
        cycles = [lc[a] == "yes" for a in alphas]
        claims.append(
            {
                "rule": rule,
                "CI^0.5 DF = the printed DF_FPICI (read as its reciprocal): max rel. diff.": float(
                    np.max(np.abs(df / paper - 1))
                ),
                "FPCI α = 0.75: limit cycle": lc[0.75],
                "FPCI α = 0.75: exact Poincaré cycle, period s": pc.period if pc.found else "none",
                "FPCI limit cycle per α": ", ".join(f"{a:g}:{lc[a]}" for a in alphas),
                "lower α: fewer limit cycles": all(
                    (not b) or a_ for a_, b in zip(cycles[1:], cycles[:-1], strict=True)
                ),
            }
        )
    return claims


def _microactuator_claims(claims: list[dict[str, Any]], dt: float) -> None:
    """Per rule: the general reset's α trend (Fig. 6: higher α, lower overshoot, slower) and the
    Table II strategies (integer-order: every rule is one controller, checked on the PCI)."""
    from frachybrid.report.examples.microactuator import K_FF, KP, PZT, TI, microactuator_controllers

    alphas = (0.8, 0.9, 1.0, 1.1, 1.2)
    pci = microactuator_controllers()["PCI"]
    pci_mp = {
        rule: fh.simulate(fh.Loop(PZT, pci), 0.01, dt, memory=fh.Diffusive(rule)).metrics()["overshoot_pct"]
        for rule in RULES
    }
    for row in claims:
        rule = row["rule"]
        ms = [
            fh.simulate(
                fh.Loop(PZT, fh.paper.general_reset(KP, TI, K_FF, alpha=a)),
                0.01,
                dt,
                memory=fh.Diffusive(rule),
            ).metrics()
            for a in alphas
        ]
        mp, ts = [m["overshoot_pct"] for m in ms], [1e3 * m["first_reach_time"] for m in ms]
        row["micro-actuator general reset Mp % (α = 0.8 … 1.2)"] = ", ".join(f"{v:.2f}" for v in mp)
        row["higher α: lower overshoot, slower"] = all(b < a for a, b in itertools.pairwise(mp)) and all(
            b > a for a, b in itertools.pairwise(ts)
        )
        row["Table II PCI Mp % (integer order)"] = pci_mp[rule]


def run(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """The family, the equivalences, the HOSIDF and the paper's fractional claims under each rule."""
    t0 = time.perf_counter()
    out = ExampleResult("memory", TITLE)
    dt = 2e-3 if fast else 1e-3
    progress("equivalences")
    _equivalences(out, dt)
    progress("HOSIDF under each rule")
    _hosidf(out)
    progress("the paper's fractional claims under each rule")
    claims = _servo_claims(out, dt, fast)
    _microactuator_claims(claims, 1e-6 if fast else 5e-7)
    out.tables["the paper's fractional claims under each reset rule"] = {
        "columns": list(claims[0]),
        "rows": claims,
    }
    _claim_findings(out, claims)
    out.figures["z_reset"] = _z_before_after(0.5, 2.5)
    out.notes.append(
        "The four rules are four controllers: erase forgets the past (a pure CI^α then restarts), dc-jump "
        "keeps it and puts the jump into the ξ = 0 mode (keep), scale rescales the whole history, project "
        "puts the smallest change (in ∫ μ|Δz|²/ξ) into the fastest modes, which undo it within 1/ξ_max."
    )
    out.settings = {"dt s": dt, "quadrature tol": 1e-7, "plant": "1/(s+1)", "servo plant": SERVO}
    out.elapsed = time.perf_counter() - t0
    return out


def _claim_findings(out: ExampleResult, claims: list[dict[str, Any]]) -> None:
    """Which rules reproduce each of the paper's claims."""

    def rules(pred: Any) -> str:
        return ", ".join(r["rule"] for r in claims if pred(r)) or "none"

    df_col = next(k for k in claims[0] if k.startswith("CI^0.5 DF"))
    dc = next(r for r in claims if r["rule"] == "dc-jump")
    out.findings += [
        computed(
            "memory.printed_df_rule",
            "rule whose CI^0.5 describing function is the printed DF_FPICI",
            rules(lambda r: r[df_col] < 1e-2),
            note=f"dc-jump (keep) differs by {dc[df_col]:.2g}; erase (restart) is the Caputo-restart DF",
        ),
        computed(
            "memory.fpci_075_rules",
            "rules under which the servo FPCI at α = 0.75 has no limit cycle (the paper's claim)",
            rules(lambda r: r["FPCI α = 0.75: limit cycle"] == "no"),
            note="the paper's 'no limit cycle at α = 0.75' holds when the reset keeps the history (dc-jump, "
            "i.e. keep) or undoes itself (project); erase (restart) and scale give a limit cycle",
        ),
        computed(
            "memory.fewer_cycles_rules",
            "rules under which 'lower α: fewer limit cycles' (servo FPCI) holds",
            rules(lambda r: r["lower α: fewer limit cycles"]),
        ),
        computed(
            "memory.alpha_trend_rules",
            "rules under which the micro-actuator's 'higher α: lower overshoot, slower' holds",
            rules(lambda r: r["higher α: lower overshoot, slower"]),
        ),
        computed(
            "memory.answer",
            "rules under which every fractional claim of the paper holds at once (the answer)",
            rules(
                lambda r: (
                    r[df_col] < 1e-2
                    and r["FPCI α = 0.75: limit cycle"] == "no"
                    and r["lower α: fewer limit cycles"]
                    and r["higher α: lower overshoot, slower"]
                )
            ),
            note="the paper's fractional reset is the one that keeps the whole history and puts the jump "
            "into the never-decaying ξ = 0 mode (dc-jump, i.e. memory keep); its printed DF is that reset's "
            "exactly, and the other rules each fail at least one claim",
        ),
    ]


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
