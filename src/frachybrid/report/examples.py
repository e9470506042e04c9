"""The paper's examples computed from their stated models (numerics only; figures are elsewhere).

Each ``run_*`` function returns an :class:`ExampleResult`: findings (a computed
value next to the paper's printed one, with a status and a reason), tables, the
data behind each figure, and every simulation setting used.  Nothing here is
tuned toward a printed number.
"""

from __future__ import annotations

import cmath
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import Finding, Printed, claim, compare, computed
from frachybrid.reset.analysis import describing_function_margins

__all__ = [
    "EXAMPLES",
    "PRINTED",
    "ExampleResult",
    "Finding",
    "run_microactuator",
    "run_servo",
    "run_vehicle",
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


# ============================================================================ printed values
#: The paper's printed values, as printed (digits kept), per example.
PRINTED: dict[str, dict[str, Printed]] = {
    "vehicle": {
        "spec.omega_cp": Printed("0.8", "rad/s", "Example 1 text: crossover 'around 0.8 rad/s' (spec)"),
        "spec.pm": Printed("80", "deg", "Example 1 text: phase margin 'around 80°' (spec)"),
        "FPI.kp": Printed("0.15", "", "Example 1, FPI parameters"),
        "FPI.ki": Printed("0.07", "", "Example 1, FPI parameters"),
        "PID.kp": Printed("0.1", "", "Example 1, PID parameters"),
        "FPI.max_phase_difference": Printed("27.35", "deg", "Example 1 text, Fig. 2"),
        "PID.max_phase_difference": Printed("10.57", "deg", "Example 1 text, Fig. 2"),
    },
    "microactuator": {
        **{
            f"{name}.{q}": Printed(text, unit, "Table II")
            for name, row in {
                "PCI": ("650.3390", "0.5315", "55.81", "0.284"),
                "PI": ("31.5634", "0.5305", "36.30", "0.284"),
                "PCI+Feedforward": ("4.8773", "0.6639", "24.56", "0.18"),
                "General reset": ("3.1660", "0.5325", "15.50", "0.284"),
                "Zheng et al.": ("0.0870", "0.7054", "0.42", "0.403"),
                "General reset (periodic)": ("0.1595", "0.5646", "3.2", "0.30"),
            }.items()
            for (q, unit), text in zip(
                (("ise", ""), ("max_u", ""), ("overshoot", "%"), ("ts", "ms")), row, strict=True
            )
        },
        "Zheng.u_limit": Printed("0.336", "", "Example 2 text: (k_p/τ_i)(E_1 + G) r = 0.336"),
    },
    "servo": {
        "spec.omega_cg": Printed("5.5", "rad/s", "Example 3 text: ω_cg ≃ 5.5 rad/s (spec)"),
        "spec.pm": Printed("45", "deg", "Example 3 text: φ_m ≃ 45° (spec)"),
    },
}

#: Numerical uncertainty of exact frequency-domain values (Brent to 1e-14 relative, evaluated exactly).
EXACT = 1e-9


def _grid_maximum(K: Any, plants: list[Any], lo: float, hi: float, n: int) -> float:
    """Largest sampled |arg c_1 - arg c_2| (deg) on ``logspace(lo, hi, n)`` rad/s (no refinement)."""
    from frachybrid.design.quadratic import characteristic_polynomial
    from frachybrid.models import quasipoly as qp

    w = np.logspace(lo, hi, n)
    c = [characteristic_polynomial(K, g) for g in plants]
    d = np.unwrap(np.angle(qp.evaluate_jw(c[0], w))) - np.unwrap(np.angle(qp.evaluate_jw(c[1], w)))
    return float(np.degrees(np.max(np.abs(d))))


def _forced_pi(plant: Any, w_c: float, pm: float, lam: float) -> tuple[float, float]:
    """``(K_p, K_i)`` of ``K_p + K_i/s^λ`` with ``|K P(jω_c)| = 1`` and phase margin ``pm`` exactly."""
    k_target = cmath.exp(1j * math.radians(pm - 180.0)) / complex(fh.tf(plant).freqresp(np.array([w_c]))[0])
    b = (1j * w_c) ** -lam
    ki = k_target.imag / b.imag
    return k_target.real - ki * b.real, ki


# ============================================================================ Example 1: vehicle
def run_vehicle(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """Example 1: robust FPI / PID for the vehicle (throttle G1, brake G2)."""
    t0 = time.perf_counter()
    out = ExampleResult("vehicle", "Example 1 — velocity control of a vehicle with switching dynamics")
    P = PRINTED["vehicle"]
    G = [fh.tf("4.39/(s+0.1746)"), fh.tf("4.45/(s+0.445)")]
    printed = {"FPI": fh.fpi(0.15, 0.07, 0.71), "PID": fh.pid(0.1, 0.11, 0.223)}
    w_cp, pm_spec = P["spec.omega_cp"].value, P["spec.pm"].value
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
        m1 = fh.margins(K * G[0])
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
                uncertainty=EXACT,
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
                uncertainty=EXACT,
                reason=why,
            )
        )
    out.tables["printed controllers"] = {"columns": list(rows[0]), "rows": rows}
    out.findings.append(
        compare(
            "vehicle.PID.kp_forced",
            "PID K_p forced by PM 80° and 0 dB at 0.8 rad/s on G1 (Re K(jω) = K_p)",
            k_target.real,
            P["PID.kp"],
            uncertainty=EXACT,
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
                uncertainty=EXACT,
                reason=f"the unique (K_p, K_i) for λ = 0.71 is ({kp_fpi:.4f}, {ki_fpi:.4f}), not a rounding of "
                "the printed pair",
            )
        )
    progress("quadratic stability")
    qs = {}

    def alternatives(name: str, K: Any) -> str:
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
                uncertainty=1e-6,
                close_rel=0.002,
                reason=f"the supremum over ω ≥ 0 is {q.max_phase_difference:.3f}° at "
                f"{q.pairs[0].omega_at_max:.3f} rad/s; {grid_note}"
                + (
                    ""
                    if consistent
                    else f"; 1 + K G_i gives {q_rd.max_phase_difference:.2f}°; {alternatives(name, K)}: no reading "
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
    progress("tuning FPI and PID")
    tuned = {}
    for fam in ("fpi", "pid"):
        tres = fh.tune_switching(G, fam, phase_margin=pm_spec, crossover=w_cp, n_starts=8 if fast else 16)
        tuned[fam.upper()] = tres
        out.findings.append(
            claim(
                f"vehicle.tuned_{fam}.feasible",
                f"tuned {fam.upper()} meets every spec",
                tres.feasible,
                True,
                ", ".join(f"{k}={v:.4g}" for k, v in tres.parameters.items())
                + "; "
                + ", ".join(f"{r.name} {r.achieved:.4g} {r.unit}" for r in tres.table),
            )
        )
        out.findings.append(
            computed(
                f"vehicle.tuned_{fam}.max_phase_difference",
                f"tuned {fam.upper()}: max phase difference",
                tres.quadratic.max_phase_difference,
                "deg",
            )
        )
    out.tables["tuned controllers"] = {
        "columns": ["controller", "parameters", "spec", "target", "achieved", "pass"],
        "rows": [
            {
                "controller": name,
                "parameters": ", ".join(f"{k}={v:.5g}" for k, v in tres.parameters.items()),
                "spec": s.name,
                "target": s.target,
                "achieved": s.achieved,
                "pass": s.passed,
            }
            for name, tres in tuned.items()
            for s in tres.table
        ],
    }
    progress("random-switching manoeuvre")
    dt = 1e-2 if fast else 1e-3
    t_final = 120.0
    v_ref = 20.0
    ref = ("steps", [0.0, 5.0, 65.0], [0.0, v_ref, 0.0])
    rule = fh.RandomSwitching(mean_dwell=8.0, min_dwell=3.0, seed=7)
    sims = {}
    nf = 10.0
    for name, K in printed.items():
        plant = fh.SwitchedPlant(G, rule)
        sims[name] = fh.simulate(
            fh.Loop(plant, K, reference=ref, derivative_filter=nf),
            t_final,
            dt,
            memory="oustaloup",
            oustaloup=(1e-4, 1e3, 8),
        )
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
    out.elapsed = time.perf_counter() - t0
    return out


# ============================================================================ Example 2: micro-actuator
PZT = "3e6/(s^2+1810*s+1e6)"
KP, TI = 0.08, 8 / 3 * 1e-4
K_FF = 1 / 3


def microactuator_controllers() -> dict[str, Any]:
    """The six strategies of Table II with the paper's parameters."""
    return {
        "PCI": fh.pi_ci(KP, TI, 1.0),
        "PI": fh.pid(KP, KP / TI),
        "PCI+Feedforward": fh.paper.reset_pi_feedforward(KP, TI, K_FF),
        "General reset": fh.paper.general_reset(KP, TI, K_FF),
        "Zheng et al.": fh.paper.zheng_reset(KP, TI, (-2.8e-4, -6.8e-7), 0.0014, 1e-3),
        "General reset (periodic)": fh.paper.general_periodic_reset(KP, TI, K_FF, 1e-3),
    }


ZERO_CROSSING = ("PCI", "PI", "PCI+Feedforward", "General reset")


def _late_reset_overshoot(name: str, dt: float) -> float:
    """Overshoot (%) when the zero crossing is only detected at the first sample of period ``dt`` after it."""
    cr = KP / TI
    reset_map: Any = fh.ToValue(K_FF, 1, cr) if name == "General reset" else fh.ToZero()
    ff = K_FF if name == "PCI+Feedforward" else 0.0
    C = fh.ResetController(
        0.0, 1.0, cr, KP, 1.0, fh.PredicateReset(lambda t, sig: sig["e"] <= 0), reset_map, feedforward=ff
    )
    return float(fh.simulate(fh.Loop(PZT, C), 0.02, dt).metrics()["overshoot_pct"])


def run_microactuator(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """Example 2: reset strategies for the PZT micro-actuator (Table II, Figs. 5-7).

    Every simulated metric is computed at ``dt`` and at ``2 dt``; the difference is the stated
    numerical uncertainty of the finding.
    """
    t0 = time.perf_counter()
    out = ExampleResult("microactuator", "Example 2 — reset control of a PZT micro-actuator")
    P = PRINTED["microactuator"]
    t_final = 0.02
    dt = 1e-6 if fast else 2e-7
    sims: dict[str, Any] = {}
    rows = []
    ratios: dict[str, dict[str, float]] = {"ISE": {}, "t_s": {}}
    max_u_info: dict[str, tuple[float, float, float]] = {}
    metrics: dict[str, tuple[Any, Any]] = {}
    for k, (name, C) in enumerate(microactuator_controllers().items()):
        progress(f"Table II strategy {k + 1}/6: {name}")
        r = fh.simulate(fh.Loop(PZT, C), t_final, dt)
        coarse = fh.simulate(fh.Loop(PZT, C), t_final, 2 * dt).metrics()
        sims[name] = r
        m = r.metrics()
        metrics[name] = (m, coarse)
        i_max = int(np.argmax(np.abs(r.u)))
        first_reset = float(r.reset_times[0]) if r.reset_times.size else math.inf
        max_u_info[name] = (m["max_u"], float(r.t[i_max]), first_reset)
        ts_ms = 1e3 * m["first_reach_time"]
        rows.append(
            {
                "strategy": name,
                "ISE": m["ise"],
                "ISE (paper)": P[f"{name}.ise"].text,
                "max(u)": m["max_u"],
                "max(u) (paper)": P[f"{name}.max_u"].text,
                "Mp %": m["overshoot_pct"],
                "max |y-r| % after reach": m["max_deviation_pct"],
                "Mp % (paper)": P[f"{name}.overshoot"].text,
                "t_s ms": ts_ms,
                "t_s ms (paper)": P[f"{name}.ts"].text,
                "resets": int(r.reset_times.size),
            }
        )
        ratios["ISE"][name] = P[f"{name}.ise"].value / m["ise"]
        ratios["t_s"][name] = P[f"{name}.ts"].value / ts_ms
    shared = [n for n in ZERO_CROSSING if max_u_info[n][1] < max_u_info[n][2]]
    for name in microactuator_controllers():
        m, coarse = metrics[name]
        u_max, t_umax, t_reset = max_u_info[name]
        if name in shared:
            why_u = (
                f"max |u| = {u_max:.6f} is reached at t = {1e3 * t_umax:.4f} ms, before the first reset at "
                f"{1e3 * t_reset:.4f} ms, so {', '.join(shared)} (same PI base) all have this value; the printed "
                + " / ".join(P[f"{n}.max_u"].text for n in shared)
                + " cannot all follow from the model"
            )
        else:
            why_u = (
                f"max |u| = {u_max:.6f} at t = {1e3 * t_umax:.4f} ms (the printed value is not reproduced)"
            )
        out.findings.append(
            compare(
                f"microactuator.{name}.max_u",
                f"{name}: max |u|",
                m["max_u"],
                P[f"{name}.max_u"],
                uncertainty=abs(m["max_u"] - coarse["max_u"]),
                reason=why_u,
            )
        )
        unc_mp = abs(m["overshoot_pct"] - coarse["overshoot_pct"])
        if name == "PCI":
            why_mp = (
                f"the overshoot is {m['overshoot_pct']:.2f} %; hypothesis: the printed 55.81 % is the largest "
                f"deviation max |y − r|/r after the first reach, {m['max_deviation_pct']:.2f} % here (the limit "
                "cycle's undershoot; see the next row)"
            )
        elif name in ZERO_CROSSING:
            late = {d: _late_reset_overshoot(name, d) for d in (1e-5, 2e-5, 5e-5)} if name != "PI" else {}
            why_mp = (
                f"{m['overshoot_pct']:.2f} % with the crossing located exactly; the overshoot is sensitive to the "
                "reset instant: detected at the first sample after the crossing it is "
                + ", ".join(f"{v:.2f} % (sampling {1e6 * d:g} µs)" for d, v in late.items())
                if late
                else f"{m['overshoot_pct']:.2f} % computed"
            )
        else:
            why_mp = (
                f"{m['overshoot_pct']:.2f} % with resets exactly every 1 ms from t = 0; the printed value is not "
                "reproduced"
            )
        out.findings.append(
            compare(
                f"microactuator.{name}.overshoot",
                f"{name}: overshoot M_p",
                m["overshoot_pct"],
                P[f"{name}.overshoot"],
                uncertainty=unc_mp,
                close_rel=0.02,
                reason=why_mp,
            )
        )
        if name == "PCI":
            out.findings.append(
                compare(
                    "microactuator.PCI.max_deviation",
                    "PCI: max |y − r|/r after the first reach (hypothesis for the printed M_p)",
                    m["max_deviation_pct"],
                    P["PCI.overshoot"],
                    uncertainty=abs(m["max_deviation_pct"] - coarse["max_deviation_pct"]),
                    close_rel=0.005,
                    reason=f"{m['max_deviation_pct']:.2f} % against the printed 55.81 % "
                    f"({abs(m['max_deviation_pct'] / 55.81 - 1):.2%} apart): a number that supports reading the "
                    "paper's M_p for the PCI as the largest deviation, not a definition the paper states",
                )
            )
        ratio = ratios["t_s"][name]
        slip = name in ZERO_CROSSING and all(0.095 <= ratios["t_s"][n] <= 0.105 for n in ZERO_CROSSING)
        ts_ms = 1e3 * m["first_reach_time"]
        out.findings.append(
            compare(
                f"microactuator.{name}.ts",
                f"{name}: t_s (first time y reaches r)",
                ts_ms,
                P[f"{name}.ts"],
                uncertainty=abs(ts_ms - 1e3 * coarse["first_reach_time"]),
                reason=f"printed/computed = {ratio:.3f}"
                + (
                    "; interpretation: for all four zero-crossing strategies the ratio is 0.100 ± 0.005, as if the "
                    "printed times were in units of 10 ms (a unit slip)"
                    if slip
                    else "; no common factor explains this row"
                ),
            )
        )
        out.findings.append(
            compare(
                f"microactuator.{name}.ise",
                f"{name}: ISE = ∫e² dt over 20 ms",
                m["ise"],
                P[f"{name}.ise"],
                uncertainty=abs(m["ise"] - coarse["ise"]),
                reason=f"printed/computed = {ratios['ISE'][name]:.4g}; over the six strategies the ratio ranges "
                f"{min(ratios['ISE'].values()):.3g}–{max(ratios['ISE'].values()):.3g}: no single unit maps ∫e²dt "
                "onto the printed column",
            )
        )
    out.tables["Table II"] = {"columns": list(rows[0]), "rows": rows}
    out.notes.append(
        "Uncertainty of every simulated metric: its change when the time step is doubled (shown as the tolerance "
        "minus the printed precision in results.json)."
    )
    out.figures["fig5_zero_crossing"] = {k: sims[k] for k in ZERO_CROSSING}
    out.figures["fig7_periodic"] = {k: sims[k] for k in ("PI", "Zheng et al.", "General reset (periodic)")}
    progress("general reset for several α")
    alphas = (0.8, 0.9, 1.0, 1.1, 1.2)
    gsims = {}
    arow = []
    for a in alphas:
        r = fh.simulate(fh.Loop(PZT, fh.paper.general_reset(KP, TI, K_FF, alpha=a)), t_final, dt)
        gsims[a] = r
        m = r.metrics()
        arow.append(
            {"alpha": a, "Mp %": m["overshoot_pct"], "t_s ms": 1e3 * m["first_reach_time"], "ISE": m["ise"]}
        )
    out.figures["fig6_alpha"] = gsims
    out.tables["general reset vs alpha"] = {"columns": list(arow[0]), "rows": arow}
    mps = [r["Mp %"] for r in arow]
    tss = [r["t_s ms"] for r in arow]
    trend = all(b < a for a, b in itertools.pairwise(mps)) and all(b > a for a, b in itertools.pairwise(tss))
    out.findings.append(
        claim(
            "microactuator.claim.alpha_trend",
            "paper: higher α → lower overshoot but slower response (general reset)",
            trend,
            True,
            "α = "
            + ", ".join(f"{a:g}" for a in alphas)
            + ": Mp "
            + ", ".join(f"{v:.2f}" for v in mps)
            + " %; t_s "
            + ", ".join(f"{v:.3f}" for v in tss)
            + " ms",
        )
    )
    progress("α sweep under each memory policy")
    sem = []
    for mem in ("restart", "keep", "oustaloup"):
        mp_m, ts_m = [], []
        for a in alphas:
            m = fh.simulate(
                fh.Loop(PZT, fh.paper.general_reset(KP, TI, K_FF, alpha=a)), t_final, dt, memory=mem
            ).metrics()
            mp_m.append(m["overshoot_pct"])
            ts_m.append(1e3 * m["first_reach_time"])
        ok = all(b < a_ for a_, b in itertools.pairwise(mp_m)) and all(
            b > a_ for a_, b in itertools.pairwise(ts_m)
        )
        sem.append(
            {
                "memory": mem,
                "higher α: less overshoot, slower": ok,
                "Mp % per α": ", ".join(f"{v:.2f}" for v in mp_m),
                "t_s ms per α": ", ".join(f"{v:.3f}" for v in ts_m),
            }
        )
    out.tables["general reset α sweep (α = 0.8 … 1.2) under each memory policy"] = {
        "columns": list(sem[0]),
        "rows": sem,
    }
    keep_sem = next(r for r in sem if r["memory"] == "keep")
    out.findings.append(
        claim(
            "microactuator.claim.alpha_trend_keep",
            "paper: higher α → lower overshoot, slower (general reset) — with the CI^α keeping its memory",
            bool(keep_sem["higher α: less overshoot, slower"]),
            True,
            f"Mp per α = 0.8 … 1.2: {keep_sem['Mp % per α']} %; t_s {keep_sem['t_s ms per α']} ms",
        )
    )
    progress("Zheng controller: periodic steady state")

    def zheng_steady(step: float) -> tuple[float, float, float, float]:
        """After 100 ms: u just after the last reset, u's range over the last period, and y at the end."""
        r = fh.simulate(fh.Loop(PZT, microactuator_controllers()["Zheng et al."]), 0.1, step)
        k = int(np.searchsorted(r.t, r.reset_times[-1], side="right"))
        last = r.t >= r.reset_times[-1]
        return float(r.u[k]), float(np.min(r.u[last])), float(np.max(r.u[last])), float(r.y[-1])

    u_after, u_lo, u_hi, y_inf = zheng_steady(dt)
    u_after_coarse = zheng_steady(2 * dt)[0]
    u_limit = KP / TI * (-2.8e-4 + 0.0014)
    out.findings.append(
        compare(
            "microactuator.zheng_u_limit",
            "Zheng controller: simulated u just after a reset in the periodic steady state (paper: u → 0.336)",
            u_after,
            P["Zheng.u_limit"],
            uncertainty=abs(u_after - u_after_coarse),
            reason=f"the loop settles with y → {y_inf:.5f} r, not r (a steady offset of {100 * (y_inf - 1):.2f} %, "
            f"which is the whole 'overshoot' of this strategy), so u jumps to {u_after:.5f} at each reset and drifts "
            f"to {u_lo:.5f} before the next ({u_lo:.4f}–{u_hi:.4f}); the paper's (k_p/τ_i)(E_1 + G) r = "
            f"{u_limit:.4f} assumes x_p → (r, 0)",
        )
    )
    progress("PCI limit cycle (Poincaré map)")
    lc = fh.poincare_limit_cycle(fh.Loop(PZT, fh.pi_ci(KP, TI, 1.0)), t_final=0.1, dt=1e-6)
    out.findings.append(
        claim(
            "microactuator.PCI.limit_cycle",
            "PCI: limit cycle (paper: yes)",
            lc.found,
            True,
            f"period {1e3 * lc.period:.4f} ms, {lc.resets_per_period} resets per period, amplitude "
            f"{lc.amplitude:.4f}, Floquet multipliers |μ| ≤ {np.max(np.abs(lc.multipliers)):.3g}"
            if lc.found
            else "no periodic orbit found",
        )
    )
    lsim = fh.simulate(fh.Loop(PZT, fh.pi_ci(KP, TI, 1.0)), 0.1, 1e-6)
    out.figures["pci_limit_cycle"] = lsim
    lm = lsim.metrics()
    lm2 = fh.simulate(fh.Loop(PZT, fh.pi_ci(KP, TI, 1.0)), 0.1, 2e-6).metrics()
    out.findings.append(
        compare(
            "microactuator.PCI.overshoot_100ms",
            "PCI: max overshoot over 100 ms (limit cycle)",
            lm["overshoot_pct"],
            P["PCI.overshoot"],
            uncertainty=abs(lm["overshoot_pct"] - lm2["overshoot_pct"]),
            reason=f"over 100 ms the overshoot stays {lm['overshoot_pct']:.2f} %: the limit cycle does not reach "
            f"55.81 % above r either (its largest deviation is {lm['max_deviation_pct']:.2f} %, below r)",
        )
    )
    out.settings = {
        "plant": PZT,
        "kp": KP,
        "tau_i s": TI,
        "K (feedforward)": K_FF,
        "t_final s": t_final,
        "dt s": dt,
        "uncertainty": "change of each metric when dt is doubled",
        "metrics window": "[0, 20 ms]",
        "t_s": "first time y reaches r",
        "memory": "restart",
        "fractional method": "product trapezoid with starting weights",
        "Zheng": "E1=-2.8e-4, E2=-6.8e-7, G=0.0014, period 1 ms; plant states y, y'",
        "periodic general reset": "period 1 ms",
    }
    out.elapsed = time.perf_counter() - t0
    return out


# ============================================================================ Example 3: servomotor
SERVO = "0.93/(0.61*s+1)"


def _retuning_boundary(alphas: tuple[float, float], w_c: float, pm: float) -> float:
    """The order α at which the exact FPI meeting both servo specs has K_p = 0 (K_p < 0 on one side)."""
    from scipy.optimize import brentq

    return float(brentq(lambda a: _forced_pi(SERVO, w_c, pm, a)[0], *alphas, xtol=1e-10))


def run_servo(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """Example 3: base and reset controllers for the servomotor; FPCI α sweep; DF claims."""
    t0 = time.perf_counter()
    out = ExampleResult("servo", "Example 3 — reset control of a velocity servomotor")
    Pr = PRINTED["servo"]
    w_spec, pm_spec = Pr["spec.omega_cg"].value, Pr["spec.pm"].value
    P = fh.tf(SERVO)
    base = {"PI": fh.pid(1.6, 18.5), "PID": fh.pid(1.528, 23.16, 0.152), "FPI": fh.fpi(0.067, 13.4, 0.75)}
    progress("base controllers")
    rows = []
    pms = {name: fh.margins(K * P).phase_margin for name, K in base.items()}
    pm_range = f"{min(pms.values()):.1f}–{max(pms.values()):.1f}°"
    kp_pi, ki_pi = _forced_pi(SERVO, w_spec, pm_spec, 1.0)
    kp_fpi, ki_fpi = _forced_pi(SERVO, w_spec, pm_spec, 0.75)
    exact = {
        "PI": f"K_p = {kp_pi:.4g}, K_i = {ki_pi:.4g} (printed 1.6, 18.5)",
        "PID": f"K_p = Re K(jω) = {kp_pi:.4g} (printed 1.528)",
        "FPI": f"K_p = {kp_fpi:.4g}, K_i = {ki_fpi:.4g} (printed 0.067, 13.4)",
    }
    for name, K in base.items():
        mg = fh.margins(K * P)
        rows.append(
            {
                "controller": name,
                "gain crossover rad/s": mg.gain_crossover,
                "phase margin deg": mg.phase_margin,
            }
        )
        out.findings.append(
            compare(
                f"servo.{name}.crossover",
                f"{name}: gain crossover against the ≃{Pr['spec.omega_cg'].text} rad/s spec",
                mg.gain_crossover,
                Pr["spec.omega_cg"],
                uncertainty=EXACT,
                reason=f"crosses at {mg.gain_crossover:.3f} rad/s",
            )
        )
        out.findings.append(
            compare(
                f"servo.{name}.pm",
                f"{name}: phase margin against the ≃{Pr['spec.pm'].text}° spec",
                mg.phase_margin,
                Pr["spec.pm"],
                uncertainty=EXACT,
                reason=f"the three printed base controllers give {pm_range}; meeting both specs exactly needs "
                f"{exact[name]}",
            )
        )
    out.tables["base controllers"] = {"columns": list(rows[0]), "rows": rows}
    t_final = 8.0
    dt = 1e-3 if fast else 2e-4
    nf = 500.0
    resets = {
        "PCI": fh.ResetController(0.0, 1.0, 18.5, 1.6, 1.0, name="PCI"),
        "FPCI": fh.ResetController(0.0, 1.0, 13.4, 0.067, 0.75, name="FPCI"),
    }
    progress("step responses")
    sims_base = {
        name: fh.simulate(fh.Loop(SERVO, K, derivative_filter=nf), t_final, dt) for name, K in base.items()
    }
    sims_reset = {name: fh.simulate(fh.Loop(SERVO, C), t_final, dt) for name, C in resets.items()}
    # PCID: PID whose integrator is a CI: reset state plus a filtered derivative in parallel
    pcid = fh.ResetController(
        np.diag([0.0, -nf]),
        [1.0, 1.0],
        [23.16, -0.152 * nf * nf],
        1.528 + 0.152 * nf,
        1.0,
        reset_map=fh.ToZero(),
        A_R=np.diag([0.0, 1.0]),
        B_R=[1.0, 0.0],
        name="PCID",
    )
    sims_reset["PCID"] = fh.simulate(fh.Loop(SERVO, pcid), t_final, dt)
    out.figures["servo_base"] = sims_base
    out.figures["servo_reset"] = sims_reset
    srows = []
    for name, r in {**sims_base, **sims_reset}.items():
        m = r.metrics()
        srows.append(
            {
                "controller": name,
                "Mp %": m["overshoot_pct"],
                "first reach s": m["first_reach_time"],
                "settling s": m["settling_time"],
                "limit cycle": m["limit_cycle"]["detected"],
                "resets": int(r.reset_times.size),
            }
        )
    out.tables["step responses"] = {"columns": list(srows[0]), "rows": srows}
    mp_base = {r["controller"]: r["Mp %"] for r in srows}
    reduced = all(mp_base[rn] < mp_base[bn] for rn, bn in (("PCI", "PI"), ("PCID", "PID"), ("FPCI", "FPI")))
    out.findings.append(
        claim(
            "servo.claim.overshoot_reduced",
            "paper: reset reduces the overshoot in every case",
            reduced,
            True,
            ", ".join(f"{k} {v:.1f} %" for k, v in mp_base.items()),
        )
    )
    for name in ("PCI", "PCID", "FPCI"):
        row = next(r for r in srows if r["controller"] == name)
        lc_m = {**sims_base, **sims_reset}[name].metrics()["limit_cycle"]
        expected = name != "FPCI"
        out.findings.append(
            claim(
                f"servo.{name}.limit_cycle",
                f"{name}: limit cycle (paper: {'yes' if expected else 'no'})",
                bool(row["limit cycle"]),
                expected,
                f"over [{t_final / 2:g}, {t_final:g}] s: "
                + (
                    f"period {lc_m['period']:.4f} s, amplitude {lc_m['amplitude']:.4f}, {row['resets']} resets"
                    if row["limit cycle"]
                    else f"no sustained oscillation ({row['resets']} resets)"
                ),
            )
        )
    progress("FPCI α sweep")
    sweep = []
    alphas = np.round(np.arange(0.5, 1.0001, 0.05), 2)
    for a in alphas:
        r = fh.simulate(fh.Loop(SERVO, fh.ResetController(0.0, 1.0, 13.4, 0.067, float(a))), t_final, dt)
        m = r.metrics()
        sweep.append(
            {
                "alpha": float(a),
                "first reach s": m["first_reach_time"],
                "rise s": m["rise_time"],
                "Mp %": m["overshoot_pct"],
                "limit cycle": m["limit_cycle"]["detected"],
                "resets": int(r.reset_times.size),
            }
        )
    out.tables["FPCI alpha sweep"] = {"columns": list(sweep[0]), "rows": sweep}
    out.figures["fpci_sweep"] = sweep
    boundary = _retuning_boundary((0.6, 0.75), w_spec, pm_spec)
    kp_lo = _forced_pi(SERVO, w_spec, pm_spec, 0.65)[0]
    kp_hi = _forced_pi(SERVO, w_spec, pm_spec, 0.70)[0]
    fr = [s["rise s"] for s in sweep]
    faster = all(b <= a + 1e-9 for a, b in itertools.pairwise(fr))
    out.findings.append(
        claim(
            "servo.claim.higher_alpha_faster",
            "paper: higher α → faster response (FPCI)",
            faster,
            True,
            "with Table III's K_p = 0.067, K_i = 13.4 fixed, the 10–90 % rise time per α is "
            + ", ".join(f"{x:.3f}" for x in fr)
            + f" s: lower α is faster. Retuning both specs exactly per α is possible only above α = {boundary:.3f} "
            f"(K_p = {kp_lo:.3f} at α = 0.65, {kp_hi:.3f} at α = 0.70)",
        )
    )
    out.findings.append(
        computed(
            "servo.retuning_boundary",
            "α below which an FPI meeting PM 45° at 5.5 rad/s exactly needs K_p < 0",
            boundary,
            "",
            "root of K_p(α) of the exact two-spec solution (Brent)",
        )
    )
    lcs = [s["limit cycle"] for s in sweep]
    monotone_lc = all((not b) or a for a, b in zip(lcs[1:], lcs[:-1], strict=True))
    out.findings.append(
        claim(
            "servo.claim.lower_alpha_fewer_cycles",
            "paper: lower α → less chance of limit cycles (FPCI)",
            monotone_lc,
            True,
            "limit cycle per α: "
            + ", ".join(f"{s['alpha']:.2f}:{'y' if s['limit cycle'] else 'n'}" for s in sweep),
        )
    )
    progress("describing-function analysis of PI^α + CI^α")
    kp, ti = 1.6, 1.6 / 18.5
    df_rows = []
    for p_reset in (0.25, 0.5, 0.75, 1.0):
        for a in (0.5, 0.75, 1.0):
            wc, pm = describing_function_margins(fh.pi_ci(kp, ti, p_reset, a), SERVO)
            df_rows.append(
                {"P_reset": p_reset, "alpha": a, "DF crossover rad/s": wc, "DF phase margin deg": pm}
            )
    out.tables["DF margins of PI^a+CI^a (servo, PI base)"] = {"columns": list(df_rows[0]), "rows": df_rows}

    def get(p: float, a: float) -> dict[str, Any]:
        return next(r for r in df_rows if r["P_reset"] == p and r["alpha"] == a)

    pm_col, wc_col = "DF phase margin deg", "DF crossover rad/s"
    claim1 = all(
        get(0.5, a)[pm_col] > get(0.5, 1.0)[pm_col] and get(0.5, a)[wc_col] > get(0.5, 1.0)[wc_col]
        for a in (0.5, 0.75)
    )
    out.findings.append(
        claim(
            "servo.claim.df_pialpha_beats_pici",
            "paper: with P_reset = 0.5, PI^α+CI^α has higher PM and crossover than PI+CI",
            claim1,
            True,
            "at P_reset = 0.5: "
            + "; ".join(
                f"α = {a:g}: PM {get(0.5, a)[pm_col]:.2f}°, ω_c {get(0.5, a)[wc_col]:.3f} rad/s"
                for a in (0.5, 0.75, 1.0)
            )
            + " (DF analysis on the servomotor with the PI base; the paper does not name its plant)",
        )
    )
    pairs = ((0.25, 0.5), (0.5, 0.75))
    pm_up = all(get(p1, a)[pm_col] > get(p2, a)[pm_col] for a in (0.5, 0.75, 1.0) for p1, p2 in pairs)
    wc_up = all(get(p1, a)[wc_col] > get(p2, a)[wc_col] for a in (0.5, 0.75, 1.0) for p1, p2 in pairs)
    out.findings.append(
        claim(
            "servo.claim.df_lower_preset_higher",
            "paper: lower P_reset → higher PM and higher crossover",
            pm_up and wc_up,
            True,
            f"lower P_reset raises the PM: {'yes' if pm_up else 'no'}; raises the crossover: "
            f"{'yes' if wc_up else 'no'}; at α = 0.75, P_reset 0.25/0.5/0.75: PM "
            + "/".join(f"{get(p, 0.75)[pm_col]:.2f}" for p in (0.25, 0.5, 0.75))
            + "°, ω_c "
            + "/".join(f"{get(p, 0.75)[wc_col]:.3f}" for p in (0.25, 0.5, 0.75))
            + " rad/s",
        )
    )
    progress("CI^α describing function under each memory policy")
    from frachybrid.reset.describing import cialpha_df, describing_function, paper_cialpha_df

    dfrows = []
    rel_keep: list[float] = []
    for a in (0.2, 0.5, 0.8, 1.0, 1.2, 1.5, 1.8):
        pap = complex(paper_cialpha_df([1.0], a)[0])
        df_row: dict[str, Any] = {"alpha": a}
        for mem in ("restart", "keep", "oustaloup"):
            num = complex(
                describing_function(
                    fh.clegg(1.0, a),
                    [1.0],
                    method="numerical",
                    memory=mem,
                    periods=8 if mem == "keep" else 3,
                    points_per_period=2000,
                )[0]
            )
            df_row[f"N numerical, {mem}"] = f"{abs(num):.4f} ∠ {math.degrees(cmath.phase(num)):.2f}°"
            if mem == "keep":
                rel_keep.append(abs(num / pap - 1))
        ex_r = complex(cialpha_df([1.0], a)[0])
        df_row["N exact, restart"] = f"{abs(ex_r):.4f} ∠ {math.degrees(cmath.phase(ex_r)):.2f}°"
        df_row["eq. (DF_FPICI) printed"] = f"{abs(1 / pap):.4f} ∠ {math.degrees(cmath.phase(1 / pap)):.2f}°"
        df_row["its reciprocal (= exact keep)"] = f"{abs(pap):.4f} ∠ {math.degrees(cmath.phase(pap)):.2f}°"
        df_row["|reciprocal - restart| / |restart|"] = abs(pap - ex_r) / abs(ex_r)
        dfrows.append(df_row)
    out.tables["CI^a describing function at ω = 1 rad/s, per memory policy"] = {
        "columns": list(dfrows[0]),
        "rows": dfrows,
    }
    worst_keep = max(rel_keep)
    out.findings.append(
        computed(
            "servo.df_semantics",
            "which memory semantics eq. (DF_FPICI) describes",
            "keep (as a reciprocal)",
            "",
            f"the reciprocal of the printed CI^α term is exactly the DF of a CI^α whose state keeps its whole "
            f"history (Weyl steady state ω^-α sin(ωt - απ/2) with jumps zeroing it at each crossing); the "
            f"simulated keep-memory DF agrees to {worst_keep:.1e} (relative) for α = 0.2 … 1.8; restart memory "
            f"and Oustaloup filters (which the reset clears) give a different DF for α ≠ 1",
        )
    )
    out.notes.append(
        "Eq. (DF_FPICI) as printed puts (4τ_i/(πω^α))(sin(απ/2) + (π/4)e^{-jαπ/2}) in a denominator, so the CI^α "
        "term grows like ω^α and is not the Clegg DF at α = 1. Its reciprocal is the exact describing function of "
        "the CI^α under memory keep (derived in frachybrid.reset.describing and reproduced by the simulator); under "
        "memory restart the exact DF is N(ω) = ω^{-α}(2j/π)∫_0^π τ^{α+1}E_{2,α+2}(-τ²)e^{-jτ}dτ. The DF-margin "
        "tables are given for both."
    )
    df_keep = []
    for p_reset in (0.25, 0.5, 0.75, 1.0):
        for a in (0.5, 0.75, 1.0):
            wc, pm = describing_function_margins(fh.pi_ci(kp, ti, p_reset, a), SERVO, memory="keep")
            df_keep.append(
                {"P_reset": p_reset, "alpha": a, "DF crossover rad/s": wc, "DF phase margin deg": pm}
            )
    out.tables["DF margins of PI^a+CI^a, memory keep"] = {"columns": list(df_keep[0]), "rows": df_keep}
    kget = {(r["P_reset"], r["alpha"]): r for r in df_keep}
    keep_lower = all(
        kget[(p1, a)][pm_col] > kget[(p2, a)][pm_col] and kget[(p1, a)][wc_col] > kget[(p2, a)][wc_col]
        for a in (0.5, 0.75, 1.0)
        for p1, p2 in pairs
    )
    keep_beats = all(
        kget[(0.5, a)][pm_col] > kget[(0.5, 1.0)][pm_col]
        and kget[(0.5, a)][wc_col] > kget[(0.5, 1.0)][wc_col]
        for a in (0.5, 0.75)
    )
    out.findings.append(
        claim(
            "servo.claim.df_lower_preset_higher_keep",
            "paper: lower P_reset → higher PM and crossover (with the keep-memory DF)",
            keep_lower,
            True,
            "at α = 0.75, P_reset 0.25/0.5/0.75: PM "
            + "/".join(f"{kget[(p, 0.75)][pm_col]:.2f}" for p in (0.25, 0.5, 0.75))
            + "°, ω_c "
            + "/".join(f"{kget[(p, 0.75)][wc_col]:.3f}" for p in (0.25, 0.5, 0.75))
            + " rad/s",
        )
    )
    out.findings.append(
        claim(
            "servo.claim.df_pialpha_beats_pici_keep",
            "paper: with P_reset = 0.5, PI^α+CI^α beats PI+CI (with the keep-memory DF)",
            keep_beats,
            True,
            "; ".join(
                f"α = {a:g}: PM {kget[(0.5, a)][pm_col]:.2f}°, ω_c {kget[(0.5, a)][wc_col]:.3f} rad/s"
                for a in (0.5, 0.75, 1.0)
            ),
        )
    )
    progress("fractional claims under each memory policy")
    sem_rows = []
    for mem in ("restart", "keep", "oustaloup"):
        sweep_m = []
        for a in alphas:
            C = fh.ResetController(0.0, 1.0, 13.4, 0.067, float(a))
            r = fh.simulate(fh.Loop(SERVO, C), t_final, dt, memory=mem)
            m = r.metrics()
            sweep_m.append((float(a), m["rise_time"], m["limit_cycle"]["detected"]))
        rises = [x[1] for x in sweep_m]
        no_lc = [a for a, _, lc in sweep_m if not lc]
        sem_rows.append(
            {
                "memory": mem,
                "FPCI: higher α faster": all(b <= a_ + 1e-9 for a_, b in itertools.pairwise(rises)),
                "FPCI rise s (α = 0.5 / 0.75 / 1)": f"{rises[0]:.3f} / {rises[5]:.3f} / {rises[-1]:.3f}",
                "FPCI α = 0.75: no limit cycle": 0.75 in no_lc,
                "α without limit cycle": ", ".join(f"{a:g}" for a in no_lc) or "none",
            }
        )
    out.tables["the paper's fractional claims under each memory policy"] = {
        "columns": list(sem_rows[0]),
        "rows": sem_rows,
    }
    keep_row = next(r for r in sem_rows if r["memory"] == "keep")
    out.findings.append(
        claim(
            "servo.FPCI.limit_cycle_keep",
            "FPCI (α = 0.75): no limit cycle (paper: no) — with the CI^α keeping its memory",
            bool(keep_row["FPCI α = 0.75: no limit cycle"]),
            True,
            f"under memory keep the α without a limit cycle are {keep_row['α without limit cycle']}; under "
            f"restart (and Oustaloup filters, which the reset clears) only "
            f"{next(r for r in sem_rows if r['memory'] == 'restart')['α without limit cycle']}",
        )
    )
    out.settings = {
        "plant": SERVO,
        "t_final s": t_final,
        "dt s": dt,
        "PID/PCID derivative": f"roll-off 1/(1+s/{nf:g})",
        "limit-cycle window": f"second half of [0, {t_final:g}] s",
        "FPCI sweep": f"K_p = 0.067, K_i = 13.4 fixed (Table III); an exact two-spec retuning per α needs K_p < 0 "
        f"below α = {boundary:.3f}",
        "memory": "restart (the semantics table repeats the FPCI sweep under keep and oustaloup)",
    }
    out.elapsed = time.perf_counter() - t0
    return out


EXAMPLES: dict[str, Callable[..., ExampleResult]] = {
    "vehicle": run_vehicle,
    "microactuator": run_microactuator,
    "servo": run_servo,
}
