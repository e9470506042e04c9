"""Example 3: base and reset controllers of the velocity servomotor."""

from __future__ import annotations

import cmath
import itertools
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import claim, compare, computed
from frachybrid.report.examples.closed_loop import closed_loop_study
from frachybrid.report.examples.common import (
    DENSER_GRID,
    PRINTED,
    Example,
    ExampleResult,
    Progress,
    _noop,
    discrete_comparison,
    grid_table,
    margins_uncertainty,
    overshoot_shift_finding,
    scenario,
)
from frachybrid.report.examples.common import forced_pi as _forced_pi
from frachybrid.reset.analysis import describing_function_margins
from frachybrid.scenario import build_controller

#: The servomotor's controllers and the shipped scenarios that define them.
BASE = {"PI": "servo-pi", "PID": "servo-pid", "FPI": "servo-fpi"}
RESETS = {"PCI": "servo-pci", "FPCI": "servo-fpci"}
_FPCI = scenario(RESETS["FPCI"]).controller
SERVO = str(scenario(BASE["PI"]).plant.model)
FPCI_KP, FPCI_KI = float(_FPCI.kp), float(_FPCI.ki)


def _retuning_boundary(alphas: tuple[float, float], w_c: float, pm: float) -> float:
    """The order α at which the exact FPI meeting both servo specs has K_p = 0 (K_p < 0 on one side)."""
    from scipy.optimize import brentq

    return float(brentq(lambda a: _forced_pi(SERVO, w_c, pm, a)[0], *alphas, xtol=1e-10))


@dataclass
class _Servo:
    """What the steps of :func:`run` share: the result being built, the settings, the controllers."""

    out: ExampleResult
    fast: bool
    progress: Progress
    base: dict[str, Any]
    resets: dict[str, Any]
    t_final: float = 8.0
    nf: float = 500.0  # the PID/PCID derivative roll-off (rad/s)
    alphas: Any = None  # the FPCI α sweep's orders (set by its step)
    boundary: float = math.nan  # α below which the exact two-spec FPI needs K_p < 0 (set likewise)

    @property
    def dt(self) -> float:
        return 1e-3 if self.fast else 2e-4


#: The PI base of the DF analysis (K_p, T_i), its table's columns and the P_reset pairs compared.
_DF_BASE = (1.6, 1.6 / 18.5)
_COLS = ("DF phase margin deg", "DF crossover rad/s")
_PAIRS = ((0.25, 0.5), (0.5, 0.75))


def run(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """Example 3: base and reset controllers for the servomotor; FPCI α sweep; DF claims."""
    t0 = time.perf_counter()
    out = ExampleResult("servo", "Example 3 — reset control of a velocity servomotor")
    base = {name: build_controller(scenario(file).controller) for name, file in BASE.items()}
    resets = {name: build_controller(scenario(file).controller) for name, file in RESETS.items()}
    c = _Servo(out, fast, progress, base, resets)
    _base_controllers(c)
    _response_findings(c, _step_responses(c))
    for step in (_fpci_sweep, _df_margins, _cialpha_df, _df_keep, _memory_claims, _alpha_preset_grid):
        step(c)
    _sampled(c)
    closed_loop_study(out, "servo", SERVO, resets, fast, progress)
    out.elapsed = time.perf_counter() - t0
    return out


def _base_controllers(c: _Servo) -> None:
    """The base controllers' margins against the specs."""
    out, progress, base = c.out, c.progress, c.base
    Pr = PRINTED["servo"]
    w_spec, pm_spec = Pr["spec.omega_cg"].value, Pr["spec.pm"].value
    P = fh.tf(SERVO)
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
        unc_wc, unc_pm = margins_uncertainty(K * P)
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
                uncertainty=unc_wc,
                uncertainty_from=DENSER_GRID,
                reason=f"crosses at {mg.gain_crossover:.3f} rad/s",
            )
        )
        out.findings.append(
            compare(
                f"servo.{name}.pm",
                f"{name}: phase margin against the ≃{Pr['spec.pm'].text}° spec",
                mg.phase_margin,
                Pr["spec.pm"],
                uncertainty=unc_pm,
                uncertainty_from=DENSER_GRID,
                reason=f"the three printed base controllers give {pm_range}; meeting both specs exactly needs "
                f"{exact[name]}",
            )
        )
    out.tables["base controllers"] = {"columns": list(rows[0]), "rows": rows}


def _step_responses(c: _Servo) -> dict[str, Any]:
    """Step responses of the base and reset controllers (and the PCID)."""
    out, progress, base, resets = c.out, c.progress, c.base, c.resets
    t_final, dt, nf = c.t_final, c.dt, c.nf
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
    return {**sims_base, **sims_reset}


def _response_findings(c: _Servo, sims: dict[str, Any]) -> None:
    """The step-response table; reset reduces the overshoot; the limit cycles."""
    out, t_final = c.out, c.t_final
    srows = []
    metrics_of = {name: r.metrics() for name, r in sims.items()}
    for name, r in sims.items():
        m = metrics_of[name]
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
        lc_m = metrics_of[name]["limit_cycle"]
        expected = name != "FPCI"
        out.findings.append(
            claim(
                f"servo.{name}.limit_cycle",
                f"{name}: limit cycle (paper: {'yes' if expected else 'no'})",
                bool(row["limit cycle"]),
                expected,
                f"over [0, {t_final:g}] s, {row['resets']} resets: "
                + (
                    f"period {lc_m['period']:.4f} s ({lc_m['resets_per_period']} reset(s) per period), "
                    f"amplitude {lc_m['amplitude']:.4f}; {lc_m['reason']}"
                    if row["limit cycle"]
                    else f"{lc_m['verdict']}: {lc_m['reason']}"
                ),
            )
        )


def _fpci_sweep(c: _Servo) -> None:
    """The FPCI over α with Table III's gains: rise time and limit cycles."""
    out, progress = c.out, c.progress
    t_final, dt = c.t_final, c.dt
    progress("FPCI α sweep")
    sweep = []
    alphas = np.round(np.arange(0.5, 1.0001, 0.05), 2)
    for a in alphas:
        r = fh.simulate(
            fh.Loop(SERVO, fh.reset_pi(FPCI_KP, FPCI_KP / FPCI_KI, float(a), name="FPCI")), t_final, dt
        )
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
    c.alphas = alphas
    _fpci_findings(c, sweep)


def _fpci_findings(c: _Servo, sweep: list[dict[str, Any]]) -> None:
    """The FPCI sweep's claims (higher α faster, lower α fewer limit cycles) and the α below which
    an exact two-spec retuning needs K_p < 0."""
    out, Pr = c.out, PRINTED["servo"]
    w_spec, pm_spec = Pr["spec.omega_cg"].value, Pr["spec.pm"].value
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
    c.boundary = boundary


def _df_margins(c: _Servo) -> None:
    """DF margins of PI^α + CI^α (restart) and the paper's two DF claims."""
    out, progress = c.out, c.progress
    progress("describing-function analysis of PI^α + CI^α")
    kp, ti = _DF_BASE
    df_rows = []
    for p_reset in (0.25, 0.5, 0.75, 1.0):
        for a in (0.5, 0.75, 1.0):
            wc, pm = describing_function_margins(fh.pi_ci(kp, ti, p_reset, a), SERVO)
            df_rows.append(
                {"P_reset": p_reset, "alpha": a, "DF crossover rad/s": wc, "DF phase margin deg": pm}
            )
    out.tables["DF margins of PI^α + CI^α (servo, PI base)"] = {"columns": list(df_rows[0]), "rows": df_rows}

    def get(p: float, a: float) -> dict[str, Any]:
        return next(r for r in df_rows if r["P_reset"] == p and r["alpha"] == a)

    pm_col, wc_col = _COLS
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
    pairs = _PAIRS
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


def _cialpha_df(c: _Servo) -> None:
    """The CI^α describing function under each memory policy, and which one eq. (DF_FPICI) is."""
    out, progress = c.out, c.progress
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
    out.tables["CI^α describing function at ω = 1 rad/s, per memory policy"] = {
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


def _df_keep(c: _Servo) -> None:
    """DF margins with the keep-memory DF, and the paper's DF claims under it."""
    out = c.out
    kp, ti = _DF_BASE
    pm_col, wc_col = _COLS
    pairs = _PAIRS
    df_keep = []
    for p_reset in (0.25, 0.5, 0.75, 1.0):
        for a in (0.5, 0.75, 1.0):
            wc, pm = describing_function_margins(fh.pi_ci(kp, ti, p_reset, a), SERVO, memory="keep")
            df_keep.append(
                {"P_reset": p_reset, "alpha": a, "DF crossover rad/s": wc, "DF phase margin deg": pm}
            )
    out.tables["DF margins of PI^α + CI^α, memory keep"] = {"columns": list(df_keep[0]), "rows": df_keep}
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


def _memory_claims(c: _Servo) -> None:
    """The paper's fractional claims (FPCI sweep) under each memory policy."""
    out, progress, alphas = c.out, c.progress, c.alphas
    t_final, dt = c.t_final, c.dt
    progress("fractional claims under each memory policy")
    sem_rows = []
    for mem in ("restart", "keep", "oustaloup"):
        sweep_m = []
        for a in alphas:
            C = fh.reset_pi(FPCI_KP, FPCI_KP / FPCI_KI, float(a), name="FPCI")
            r = fh.simulate(fh.Loop(SERVO, C), t_final, dt, memory=mem)
            m = r.metrics()
            sweep_m.append((float(a), m["rise_time"], m["limit_cycle"]["verdict"]))
        rises = [x[1] for x in sweep_m]
        no_lc = [a for a, _, lc in sweep_m if lc == "no"]
        open_lc = [a for a, _, lc in sweep_m if lc == "undetermined"]
        sem_rows.append(
            {
                "memory": mem,
                "FPCI: higher α faster": all(b <= a_ + 1e-9 for a_, b in itertools.pairwise(rises)),
                "FPCI rise s (α = 0.5 / 0.75 / 1)": f"{rises[0]:.3f} / {rises[5]:.3f} / {rises[-1]:.3f}",
                "FPCI α = 0.75: no limit cycle": 0.75 in no_lc,
                "α without limit cycle": ", ".join(f"{a:g}" for a in no_lc) or "none",
                "α undetermined in the run": ", ".join(f"{a:g}" for a in open_lc) or "none",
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
            f"under memory keep the α without a limit cycle are {keep_row['α without limit cycle']} "
            f"(undetermined in {t_final:g} s, the resets going on at drifting intervals: "
            f"{keep_row['α undetermined in the run']}); under restart (and Oustaloup filters, which the "
            f"reset clears) only {next(r for r in sem_rows if r['memory'] == 'restart')['α without limit cycle']}",
        )
    )


def _alpha_preset_grid(c: _Servo) -> None:
    """The FPCI over α × P_reset (a sweep)."""
    out, progress, fast = c.out, c.progress, c.fast
    t_final, dt = c.t_final, c.dt
    progress("FPCI over α × P_reset (sweep)")
    base_s = scenario(RESETS["FPCI"]).model_dump(mode="json", exclude_none=True)
    base_s["controller"] = {
        "kind": "pi_ci", "kp": FPCI_KP, "ti": FPCI_KP / FPCI_KI, "p_reset": 1.0, "alpha": 0.75,
    }  # fmt: skip
    base_s["simulation"] = {"t_final": t_final, "dt": dt}
    alphas2 = [0.55, 0.7, 0.85, 1.0] if fast else [0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0]
    presets = [0.25, 0.5, 0.75, 1.0] if fast else [0.2, 0.4, 0.6, 0.8, 1.0]
    sw = fh.sweep(
        fh.scenario.parse(base_s),
        grid={"controller.alpha": alphas2, "controller.p_reset": presets},
        evaluate=["metrics", "limit_cycle"],
        executor="serial",
        progress=False,
    )
    out.figures["fpci_alpha_preset"] = sw
    out.tables["FPCI (PI^α + CI^α) over α × P_reset: overshoot, rise time, limit cycle"] = grid_table(
        sw, ["overshoot_pct", "rise_time", "limit_cycle"]
    )
    lc = sw.data["limit_cycle"].values
    out.findings.append(
        computed(
            "servo.sweep.limit_cycle_share",
            "PI^α + CI^α: share of the α × P_reset grid with a limit cycle",
            float(lc.mean()),
            "",
            f"{int(lc.sum())} of {lc.size} cases; limit cycles at α = "
            + ", ".join(f"{a:g}" for a, row in zip(alphas2, lc, strict=True) if row.any()),
        )
    )


def _sampled(c: _Servo) -> None:
    """Continuous against sampled implementations; the run's settings."""
    out, base, resets = c.out, c.base, c.resets
    t_final, dt, nf, boundary = c.t_final, c.dt, c.nf, c.boundary
    progress = c.progress
    progress("continuous vs sampled implementations")
    sampled = {"PI": base["PI"], "FPI": base["FPI"], **resets}
    out.tables["continuous vs sampled at Ts = 5 ms (oustaloup-tustin, zero-order hold)"] = (
        discrete_comparison(lambda C: fh.Loop(SERVO, C), sampled, 5e-3, t_final, 1e-3, "oustaloup-tustin")
    )
    out.findings.append(
        overshoot_shift_finding(
            "servo.sampled.ts_1pt",
            "FPI sampled (oustaloup-tustin): Ts at which the overshoot moves by 1 point",
            lambda C: fh.Loop(SERVO, C), base["FPI"], t_final, 1e-3, [1.25e-3, 2.5e-3, 5e-3, 1e-2, 2e-2, 4e-2],
        "oustaloup-tustin",
            "ms",
        )
    )  # fmt: skip
    out.settings = {
        "plant": SERVO,
        "t_final s": t_final,
        "dt s": dt,
        "PID/PCID derivative": f"roll-off 1/(1+s/{nf:g})",
        "limit-cycle test": f"the reset map over [0, {t_final:g}] s: post-reset states and intervals that repeat",
        "FPCI sweep": f"K_p = 0.067, K_i = 13.4 fixed (Table III); an exact two-spec retuning per α needs K_p < 0 "
        f"below α = {boundary:.3f}",
        "memory": "restart (the semantics table repeats the FPCI sweep under keep and oustaloup)",
    }


def figures(res: ExampleResult) -> dict[str, Any]:
    """Base and reset step responses; the FPCI α sweep."""
    from frachybrid.report.figures import (
        SERVO_UNITS,
        closed_loop_figure,
        hosidf_figure,
        responses_figure,
        sweep_figure,
    )

    f = res.figures
    return {
        "servo_base": responses_figure(f["servo_base"], "Servomotor — base controllers", **SERVO_UNITS),
        "servo_reset": responses_figure(f["servo_reset"], "Servomotor — reset controllers", **SERVO_UNITS),
        "servo_fpci_sweep": sweep_figure(f["fpci_sweep"]),
        "servo_fpci_alpha_preset_overshoot": f["fpci_alpha_preset"].plot("overshoot_pct"),
        "servo_fpci_alpha_preset_limit_cycle": f["fpci_alpha_preset"].plot("limit_cycle"),
        "servo_closed_loop": closed_loop_figure(f["servo_closed_loop"], "Servomotor — pseudo-sensitivity"),
        "servo_hosidf": hosidf_figure(
            f["servo_hosidf"], "Servomotor — HOSIDFs of the reset controllers (keep)"
        ),
    }


EXAMPLE = Example(
    "servo",
    "Example 3 — reset control of a velocity servomotor",
    (*BASE.values(), *RESETS.values()),
    run,
    figures,
)
