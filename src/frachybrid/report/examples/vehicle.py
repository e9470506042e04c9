"""Example 1: velocity control of a vehicle with switching throttle/brake dynamics."""

from __future__ import annotations

import cmath
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import claim, compare, computed
from frachybrid.report.examples.common import (
    CLOSED_FORM,
    DENSER_GRID,
    PRINTED,
    SPEC_WORDS,
    Example,
    ExampleResult,
    Progress,
    _noop,
    closed_form_uncertainty,
    discrete_comparison,
    margins_uncertainty,
    overshoot_shift_finding,
    parameters_text,
    phase_difference_uncertainty,
    scenario,
    spec_text,
)
from frachybrid.report.examples.common import forced_pi as _forced_pi
from frachybrid.report.examples.common import grid_maximum as _grid_maximum
from frachybrid.scenario import build_controller, build_loop, build_plants, simulate_kwargs


@dataclass
class _Vehicle:
    """What the steps of :func:`run` share: the result being built, the settings, the plants and the
    printed controllers."""

    out: ExampleResult
    fast: bool
    progress: Progress
    scen: dict[str, Any]
    G: list[Any]
    printed: dict[str, Any]
    dt: float = math.nan  # the manoeuvre's step and length (set by its step)
    t_final: float = math.nan

    @property
    def nf(self) -> float:
        """The PID's derivative roll-off (rad/s), from its scenario."""
        sim = self.scen["FPI"].simulation
        assert sim is not None
        return float(sim.derivative_filter)


def run(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """Example 1: robust FPI / PID for the vehicle (throttle G1, brake G2)."""
    t0 = time.perf_counter()
    out = ExampleResult("vehicle", "Example 1 — velocity control of a vehicle with switching dynamics")
    scen = {name: scenario(f"vehicle-{name.lower()}") for name in ("FPI", "PID")}
    G = build_plants(scen["FPI"].plant)
    printed = {name: build_controller(sc.controller) for name, sc in scen.items()}
    c = _Vehicle(out, fast, progress, scen, G, printed)
    for step in (_printed_margins, _quadratic, _tuning, _manoeuvre, _robustness, _sampled):
        step(c)
    out.elapsed = time.perf_counter() - t0
    return out


def _specs() -> tuple[Any, float, float]:
    """The printed values, ω_cp (rad/s) and the PM spec (deg)."""
    P = PRINTED["vehicle"]
    return P, P["spec.omega_cp"].value, P["spec.pm"].value


def _printed_margins(c: _Vehicle) -> None:
    """The printed controllers' margins per subsystem; the parameters both specs force."""
    out, progress, G, printed = c.out, c.progress, c.G, c.printed
    P, w_cp, pm_spec = _specs()
    progress("margins of the printed controllers")
    rows = []
    kp_fpi, ki_fpi = _forced_pi(G[0], w_cp, pm_spec, 0.71)
    k_target = cmath.exp(1j * math.radians(pm_spec - 180.0)) / complex(G[0].freqresp(np.array([w_cp]))[0])
    for name, K in printed.items():
        for i, g in enumerate(G):
            m = fh.margins(K * g)
            v = complex((K * g).freqresp(np.array([w_cp]))[0])
            rows.append(
                {
                    "controller": f"{name} (paper)",
                    "subsystem": f"G{i + 1}",
                    "gain crossover (rad/s)": m.gain_crossover,
                    "phase margin (deg)": m.phase_margin,
                    "|L(j0.8)| (dB)": 20 * math.log10(abs(v)),
                    "180+arg L(j0.8) (deg)": 180 + math.degrees(cmath.phase(v)),
                }
            )
        _g1_findings(c, name, K, (kp_fpi, ki_fpi), k_target)
    out.tables["printed controllers"] = {"columns": list(rows[0]), "rows": rows}
    out.findings.append(
        compare(
            "vehicle.PID.kp_forced",
            "PID K_p forced by PM 80° and 0 dB at 0.8 rad/s on G1 (Re K(jω) = K_p)",
            k_target.real,
            P["PID.kp"],
            uncertainty=closed_form_uncertainty(k_target.real),
            uncertainty_from=CLOSED_FORM,
            reason=f"Re K(jω_cp) = K_p must be {k_target.real:.4f}: no K_i, K_d meet both specs with K_p = 0.1",
        )
    )
    for param, val in (("kp", kp_fpi), ("ki", ki_fpi)):
        out.findings.append(
            compare(
                f"vehicle.FPI.{param}_forced",
                f"FPI {'K_p' if param == 'kp' else 'K_i'} for λ = 0.71 meeting both specs exactly",
                val,
                P[f"FPI.{param}"],
                uncertainty=closed_form_uncertainty(val),
                uncertainty_from=CLOSED_FORM,
                reason=f"the unique (K_p, K_i) for λ = 0.71 is ({kp_fpi:.4f}, {ki_fpi:.4f}), not a rounding of "
                "the printed pair",
            )
        )


def _g1_findings(c: _Vehicle, name: str, K: Any, fpi_exact: tuple[float, float], k_target: complex) -> None:
    """A printed controller's crossover and phase margin on G1 against the specs, with why."""
    out, G = c.out, c.G
    P, w_cp, pm_spec = _specs()
    kp_fpi, ki_fpi = fpi_exact
    m1 = fh.margins(K * G[0])
    unc_wc, unc_pm = margins_uncertainty(K * G[0])
    v1 = complex((K * G[0]).freqresp(np.array([w_cp]))[0])
    at_spec = (
        f"at the specified {w_cp:g} rad/s, |L| = {20 * math.log10(abs(v1)):.2f} dB and "
        f"180° + arg L = {180 + math.degrees(cmath.phase(v1)):.2f}°"
    )
    out.findings.append(
        compare(
            f"vehicle.{name}.crossover_G1",
            f"{name} (paper): gain crossover on G1 against the {w_cp:g} rad/s spec",
            m1.gain_crossover,
            P["spec.omega_cp"],
            uncertainty=unc_wc,
            uncertainty_from=DENSER_GRID,
            reason=f"the printed parameters cross at {m1.gain_crossover:.3f} rad/s; {at_spec}",
        )
    )
    if name == "PID":
        why = (
            f"it crosses at {m1.gain_crossover:.3f} rad/s with {m1.phase_margin:.2f}°; both specs at once "
            f"force K_p = Re K(jω_cp) = {k_target.real:.4f} (printed {P['PID.kp'].text})"
        )
    else:
        why = (
            f"it crosses at {m1.gain_crossover:.3f} rad/s with {m1.phase_margin:.2f}°; {at_spec}; the exact "
            f"λ = 0.71 solution is K_p = {kp_fpi:.4f}, K_i = {ki_fpi:.4f}"
        )
    out.findings.append(
        compare(
            f"vehicle.{name}.pm_G1",
            f"{name} (paper): phase margin on G1 against the {pm_spec:g}° spec",
            m1.phase_margin,
            P["spec.pm"],
            uncertainty=unc_pm,
            uncertainty_from=DENSER_GRID,
            reason=why,
        )
    )


def _alternatives(G: list[Any], name: str, K: Any) -> str:
    """Other readings of the printed number, each computed (km/h vs m/s gain, other orders)."""
    parts = []
    for sc in (3.6, 1 / 3.6):
        q_sc = fh.quadratic_stability([g * sc for g in G], K).max_phase_difference
        parts.append(f"plant gains x{sc:.4g}: {q_sc:.2f}°")
    if name == "FPI":
        lams = (0.6, 0.8, 1.0)
        vals = [fh.quadratic_stability(G, fh.fpi(0.15, 0.07, lam)).max_phase_difference for lam in lams]
        parts.append("λ = " + ", ".join(f"{lam:g}: {v:.2f}°" for lam, v in zip(lams, vals, strict=True)))
    return "; ".join(parts)


def _quadratic(c: _Vehicle) -> None:
    """Quadratic stability of the printed controllers (Fig. 2) against the printed maxima."""
    out, progress, G, printed = c.out, c.progress, c.G, c.printed
    P = PRINTED["vehicle"]
    progress("quadratic stability")
    qs = {}

    for name, K in printed.items():
        q = fh.quadratic_stability(G, K)
        q_rd = fh.quadratic_stability(G, K, form="return_difference")
        qs[name] = q
        pr = P[f"{name}.max_phase_difference"]
        sampled = _grid_maximum(K, G, -2, 2, 100)
        consistent = f"{sampled:.{len(pr.text.split('.')[1])}f}" == pr.text
        grid_note = (
            f"on the 100-point grid logspace(-2, 2, 100) rad/s the sampled maximum is {sampled:.3f}°"
            + (
                ", which prints as the paper's value: consistent with a maximum read off that grid"
                if consistent
                else ""
            )
        )
        out.findings.append(
            compare(
                f"vehicle.{name}.max_phase_difference",
                f"{name} (paper): max |arg c1 - arg c2|",
                q.max_phase_difference,
                pr,
                uncertainty=phase_difference_uncertainty(G, K),
                uncertainty_from=DENSER_GRID,
                close_rel=0.002,
                reason=f"the supremum over ω ≥ 0 is {q.max_phase_difference:.3f}° at "
                f"{q.pairs[0].omega_at_max:.3f} rad/s; {grid_note}"
                + (
                    ""
                    if consistent
                    else f"; 1 + K G_i gives {q_rd.max_phase_difference:.2f}°; {_alternatives(G, name, K)}: no reading "
                    "tried reproduces the printed value"
                ),
                reason_match="exact characteristic polynomials c_i = den K den G_i + num K num G_i",
            )
        )
        out.findings.append(
            claim(
                f"vehicle.{name}.quadratically_stable",
                f"{name} (paper): quadratically stable",
                q.is_quadratically_stable,
                True,
                f"max phase difference {q.max_phase_difference:.2f}° < 90°; closed loops "
                + ", ".join(r.verdict for r in q.loop_stability),
            )
        )
    out.figures["fig2_phase_difference"] = qs


def _tuning(c: _Vehicle) -> None:
    """frachybrid's own tuning of the FPI and the PID for both subsystems."""
    out, progress, fast, G = c.out, c.progress, c.fast, c.G
    _, w_cp, pm_spec = _specs()
    progress("tuning FPI and PID")
    tuned = {}
    for fam in ("fpi", "pid"):
        tres = fh.tune_switching(G, fam, phase_margin=pm_spec, crossover=w_cp, n_starts=8 if fast else 16)
        tuned[fam.upper()] = tres
        out.findings.append(
            computed(
                f"vehicle.tuned_{fam}.feasible",
                f"tuned {fam.upper()} meets every spec (frachybrid's own tuning: no printed counterpart)",
                tres.feasible,
                "",
                parameters_text(tres.parameters) + "; " + "; ".join(spec_text(r) for r in tres.table),
            )
        )
        out.findings.append(
            computed(
                f"vehicle.tuned_{fam}.max_phase_difference",
                f"tuned {fam.upper()}: max phase difference",
                next(r.achieved for r in tres.table if r.name == "quadratic_stability"),
                "deg",
            )
        )
    out.tables["tuned controllers"] = {
        "columns": ["controller", "parameters", "spec", "target", "achieved", "pass"],
        "rows": [
            {
                "controller": name,
                "parameters": parameters_text(tres.parameters),
                "spec": SPEC_WORDS.get(s.name, s.name.replace("_", " ")),
                "target": s.target,
                "achieved": s.achieved,
                "pass": s.passed,
            }
            for name, tres in tuned.items()
            for s in tres.table
        ],
    }


def _manoeuvre(c: _Vehicle) -> None:
    """The random-switching manoeuvre (Fig. 3), throttle only beside it, and the overshoot claim."""
    out, progress, fast, scen, G, printed, nf = c.out, c.progress, c.fast, c.scen, c.G, c.printed, c.nf
    progress("random-switching manoeuvre")
    sim_spec = scen["FPI"].simulation
    assert sim_spec is not None
    dt = 1e-2 if fast else sim_spec.dt
    t_final = sim_spec.t_final
    ref_spec = scen["FPI"].signals.reference
    v_ref = max(ref_spec.values) if hasattr(ref_spec, "values") else float(ref_spec)
    ref = ("steps", ref_spec.times, ref_spec.values) if hasattr(ref_spec, "times") else float(ref_spec)
    sims = {}
    for name, sc in scen.items():
        kw = simulate_kwargs(sc.simulation)
        kw["dt"] = dt
        sims[name] = fh.simulate(build_loop(sc), **kw)
    out.figures["fig3_manoeuvre"] = sims
    up_window = (5.0, 65.0 - 1e-9)
    no_switch = {
        name: fh.simulate(fh.Loop(G[0], K, reference=ref, derivative_filter=nf), t_final, dt)
        for name, K in printed.items()
    }
    for name, r in no_switch.items():
        out.findings.append(
            computed(
                f"vehicle.throttle_only.{name}.overshoot",
                f"{name}: overshoot to 20 km/h, throttle dynamics only (no switching)",
                r.metrics(window=up_window)["overshoot_pct"],
                "%",
            )
        )
    for name, r in sims.items():
        up = r.metrics(window=up_window)
        out.findings.append(
            computed(
                f"vehicle.manoeuvre.{name}.overshoot_up",
                f"{name}: overshoot accelerating to 20 km/h",
                up["overshoot_pct"],
                "%",
            )
        )
        out.findings.append(
            computed(
                f"vehicle.manoeuvre.{name}.undershoot_down",
                f"{name}: undershoot below 0 km/h when stopping",
                max(0.0, -float(np.min(r.y[r.t >= 65.0]))),
                "km/h",
            )
        )
        out.findings.append(
            computed(
                f"vehicle.manoeuvre.{name}.first_reach",
                f"{name}: time to first reach 20 km/h",
                up["first_reach_time"],
                "s",
            )
        )
    c.dt, c.t_final = dt, t_final
    _overshoot_claim(c, sims, no_switch, up_window, v_ref)


def _overshoot_claim(
    c: _Vehicle, sims: dict[str, Any], no_switch: dict[str, Any], up_window: tuple[float, float], v_ref: float
) -> None:
    """The paper's "the PID has a considerably higher overshoot", with and without switching."""
    out, G = c.out, c.G
    pid_os = sims["PID"].metrics(window=up_window)["overshoot_pct"]
    fpi_os = sims["FPI"].metrics(window=up_window)["overshoot_pct"]
    pid_ns = no_switch["PID"].metrics(window=up_window)["overshoot_pct"]
    fpi_ns = no_switch["FPI"].metrics(window=up_window)["overshoot_pct"]
    u_ss = [v_ref / g.dcgain() for g in G]
    switches_at_speed = [
        ev.time for ev in sims["FPI"].events if ev.kind == "switch" and up_window[0] < ev.time < up_window[1]
    ]
    out.findings.append(
        claim(
            "vehicle.claim.pid_more_overshoot",
            "paper: the PID has a considerably higher overshoot than the FPI",
            bool(pid_ns > fpi_ns + 5.0 and pid_os > fpi_os),
            True,
            f"throttle only: FPI {fpi_ns:.2f} %, PID {pid_ns:.2f} %; with random switching: FPI {fpi_os:.2f} %, "
            f"PID {pid_os:.2f} %. Holding {v_ref:g} km/h needs the steady-state input {u_ss[0]:.3f} on G1 and "
            f"{u_ss[1]:.3f} on G2, so each of the {len(switches_at_speed)} switches at constant speed "
            "(at " + ", ".join(f"{t:.1f}" for t in switches_at_speed) + " s) starts a transient of its own",
        )
    )


def _robustness(c: _Vehicle) -> None:
    """Monte Carlo over ±20 % plant gains and poles: quadratic stability and margins."""
    out, progress, fast, scen, G, printed = c.out, c.progress, c.fast, c.scen, c.G, c.printed
    progress("robustness: ±20 % gains and poles (Monte Carlo)")
    n_mc = 60 if fast else 400
    vary = {f"plant.subsystems[{i}]@{j}": "±20%" for i in (0, 1) for j in (0, 1)}
    rob: dict[str, Any] = {}
    rows_r: list[dict[str, Any]] = []
    for name, sc in scen.items():
        mc = fh.sweep(
            sc,
            samples=n_mc,
            vary=vary,
            seed=2024,
            evaluate=["quadratic", "margins"],
            executor="serial",
            progress=False,
        )
        df = mc.data
        ok = df["quadratically_stable"].astype(bool) & (df["pm_min_deg"] >= 75.0)
        ok60 = df["quadratically_stable"].astype(bool) & (df["pm_min_deg"] >= 60.0)
        rob[name] = mc
        rows_r.append(
            {
                "controller": name,
                "cases": n_mc,
                "nominal PM min (deg)": min(fh.margins(printed[name] * g).phase_margin for g in G),
                "P(quadratically stable)": float(df["quadratically_stable"].mean()),
                "P(PM ≥ 75° on both)": float((df["pm_min_deg"] >= 75.0).mean()),
                "P(both)": float(ok.mean()),
                "P(QS and PM ≥ 60°)": float(ok60.mean()),
                "PM min over cases (deg)": float(df["pm_min_deg"].min()),
                "max phase difference over cases (deg)": float(df["max_phase_difference_deg"].max()),
            }
        )
    out.figures["robustness"] = rob
    out.tables["robustness under ±20 % plant gains and poles (uniform, seed 2024)"] = {
        "columns": list(rows_r[0]),
        "rows": rows_r,
    }
    _robustness_claim(out, rows_r, n_mc)


def _robustness_claim(out: ExampleResult, rows_r: list[dict[str, Any]], n_mc: int) -> None:
    """FPI against PID under the draws, and whether the nominal plants already decide it."""
    p_fpi, p_pid = float(rows_r[0]["P(both)"]), float(rows_r[1]["P(both)"])
    q_fpi, q_pid = float(rows_r[0]["P(QS and PM ≥ 60°)"]), float(rows_r[1]["P(QS and PM ≥ 60°)"])
    nom_fpi, nom_pid = float(rows_r[0]["nominal PM min (deg)"]), float(rows_r[1]["nominal PM min (deg)"])
    decided = (nom_fpi >= 75.0) != (nom_pid >= 75.0)
    out.findings.append(
        claim(
            "vehicle.robustness.fpi_vs_pid",
            "FPI more robust than PID to plant gain/pole changes (P(QS and PM ≥ 75°) under ±20 %)",
            p_fpi > p_pid,
            True,
            f"P = {p_fpi:.3f} (FPI) vs {p_pid:.3f} (PID) over {n_mc} draws each of the four gains and poles, "
            f"uniform ±20 %. The nominal worst PM is {nom_fpi:.1f}° (FPI) and {nom_pid:.1f}° (PID)"
            + (
                ": one controller fails the 75° criterion on the nominal plants, so this comparison is "
                "decided before any draw; with a criterion both meet nominally (QS and PM ≥ 60°) "
                f"P = {q_fpi:.3f} (FPI) vs {q_pid:.3f} (PID)"
                if decided
                else ""
            ),
        )
    )


def _sampled(c: _Vehicle) -> None:
    """Continuous against sampled implementations on the throttle subsystem; the run's settings."""
    out, progress, G, printed, nf = c.out, c.progress, c.G, c.printed, c.nf
    t_final, dt = c.t_final, c.dt
    progress("continuous vs sampled implementations")
    filtered = {
        "FPI": printed["FPI"],
        "PID (derivative filtered)": printed["PID"] * fh.tf(f"1/(s/{nf:g}+1)"),
    }

    def throttle(C: Any) -> Any:
        return fh.Loop(G[0], C, reference=20.0)

    out.tables[
        "continuous vs sampled at Ts = 10 ms (throttle subsystem, oustaloup-tustin, zero-order hold)"
    ] = discrete_comparison(throttle, filtered, 1e-2, 60.0, 1e-2, "oustaloup-tustin")
    out.findings.append(
        overshoot_shift_finding(
            "vehicle.sampled.ts_1pt",
            "FPI sampled (oustaloup-tustin), throttle subsystem: Ts at which the overshoot moves by 1 point",
            throttle,
        filtered["FPI"],
        60.0,
        1e-2,
        [2.5e-3, 5e-3, 1e-2, 2e-2, 4e-2, 8e-2, 0.16],
        "oustaloup-tustin",
            "ms",
        )
    )  # fmt: skip
    out.settings = {
        "subsystems": ["4.39/(s+0.1746)", "4.45/(s+0.445)"],
        "specs": "PM 80° at ω_cp = 0.8 rad/s on the worst subsystem",
        "quadratic stability": "exact c_i, 4000-point grid + refinement, analytic limits",
        "manoeuvre": {
            "reference km/h": "0 until 5 s, 20 until 65 s, then 0",
            "t_final s": t_final,
            "dt s": dt,
            "switching": "RandomSwitching(mean_dwell=8 s, min_dwell=3 s, seed=7)",
            "PID derivative": f"roll-off 1/(1+s/{nf:g}) (an ideal derivative has no state space)",
            "memory": "oustaloup (the FPI's s^-0.71 as an Oustaloup filter on [1e-4, 1e3] rad/s, N = 8, whose "
            "states flow through the switches: the controller keeps its memory)",
        },
    }
    out.notes.append(
        "The paper's Fig. 3 uses random switching without giving the schedule or the reference; the manoeuvre "
        "here is our choice (stated above) and reproduces the qualitative comparison only."
    )


def _robustness_figure(rob: dict[str, Any]) -> Any:
    from frachybrid.plotting.frequency import _figure

    fig, ax = _figure(1, figsize=(6, 3.4))
    for name, mc in rob.items():
        v = np.sort(mc.data["pm_min_deg"].to_numpy())
        ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=name)
    ax.axvline(75.0, color="r", linestyle="--", linewidth=0.8)
    ax.set_xlabel("worst phase margin over G1, G2 (deg)")
    ax.set_ylabel("fraction of cases")
    ax.set_title("±20 % gains and poles: CDF of the worst phase margin", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def figures(res: ExampleResult) -> dict[str, Any]:
    """Fig. 2 (phase differences) and Fig. 3 (the manoeuvre)."""
    from frachybrid.report.figures import phase_difference_figure, responses_figure

    f = res.figures
    return {
        "vehicle_fig2_phase_difference": phase_difference_figure(f["fig2_phase_difference"]),
        "vehicle_robustness_pm": _robustness_figure(f["robustness"]),
        "vehicle_fig3_manoeuvre": responses_figure(
            f["fig3_manoeuvre"],
            "Fig. 3 — random switching manoeuvre",
            show_mode=True,
            y_label="speed (km/h)",
            u_label="throttle/brake command",
        ),
    }


EXAMPLE = Example(
    "vehicle",
    "Example 1 — velocity control of a vehicle with switching dynamics",
    ("vehicle-fpi", "vehicle-pid"),
    run,
    figures,
)
