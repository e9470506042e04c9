"""Example 2: reset strategies of Table II for the PZT micro-actuator."""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.report.compare import claim, compare
from frachybrid.report.examples.closed_loop import closed_loop_study
from frachybrid.report.examples.common import (
    DT_HALVING,
    PRINTED,
    Example,
    ExampleResult,
    Progress,
    _noop,
    discrete_comparison,
    grid_table,
    overshoot_shift_finding,
    scenario,
)
from frachybrid.scenario import build_controller

#: Table II's strategies and the shipped scenarios that define them (plant, parameters, reset logic).
STRATEGIES = {
    "PCI": "microactuator-pci",
    "PI": "microactuator-pi",
    "PCI+Feedforward": "microactuator-pci-feedforward",
    "General reset": "microactuator-general-reset",
    "Zheng et al.": "microactuator-zheng",
    "General reset (periodic)": "microactuator-general-periodic",
}
_GENERAL = scenario(STRATEGIES["General reset"])
_ZHENG = scenario(STRATEGIES["Zheng et al."])
PZT = str(_GENERAL.plant.model)
KP, TI = float(_GENERAL.controller.kp), float(_GENERAL.controller.ti)
K_FF = float(_GENERAL.controller.reset.gain)
ZHENG_E = tuple(_ZHENG.controller.reset.E)
ZHENG_G = float(_ZHENG.controller.reset.G)


def microactuator_controllers() -> dict[str, Any]:
    """The six strategies of Table II, built from their shipped scenarios."""
    return {name: build_controller(scenario(file).controller) for name, file in STRATEGIES.items()}


ZERO_CROSSING = ("PCI", "PI", "PCI+Feedforward", "General reset")
#: The orders of the general reset's α sweep (Fig. 6).
ALPHAS = (0.8, 0.9, 1.0, 1.1, 1.2)


def _late_reset_overshoot(name: str, dt: float) -> float:
    """Overshoot (%) when the zero crossing is only detected at the first sample of period ``dt`` after it."""
    cr = KP / TI
    reset_map: Any = fh.ToValue(K_FF, 1, cr) if name == "General reset" else fh.ToZero()
    ff = K_FF if name == "PCI+Feedforward" else 0.0
    C = fh.ResetController(
        0.0, 1.0, cr, KP, 1.0, fh.PredicateReset(lambda t, sig: sig["e"] <= 0), reset_map, feedforward=ff
    )
    return float(fh.simulate(fh.Loop(PZT, C), 0.02, dt).metrics()["overshoot_pct"])


@dataclass
class _Micro:
    """What the steps of :func:`run` share: the result being built and the settings."""

    out: ExampleResult
    fast: bool
    progress: Progress
    t_final: float = 0.02

    @property
    def dt(self) -> float:
        return 1e-6 if self.fast else 2e-7


@dataclass
class _TableII:
    """The six strategies' runs: results, table rows, printed/computed ratios, where max |u| falls."""

    sims: dict[str, Any] = field(default_factory=dict)
    rows: list[dict[str, Any]] = field(default_factory=list)
    ratios: dict[str, dict[str, float]] = field(default_factory=lambda: {"ISE": {}, "t_s": {}})
    max_u_info: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    metrics: dict[str, tuple[Any, Any]] = field(default_factory=dict)


def run(fast: bool = False, progress: Progress = _noop) -> ExampleResult:
    """Example 2: reset strategies for the PZT micro-actuator (Table II, Figs. 5-7).

    Every simulated metric is computed at ``dt`` and at ``2 dt``; the difference is the stated
    numerical uncertainty of the finding.
    """
    t0 = time.perf_counter()
    out = ExampleResult("microactuator", "Example 2 — reset control of a PZT micro-actuator")
    c = _Micro(out, fast, progress)
    _table_ii_findings(c, _table_ii_runs(c))
    for step in (_alpha_trend, _alpha_memory, _zheng, _pci_limit_cycle, _alpha_gain_grid, _sampled):
        step(c)
    pci = build_controller(scenario(STRATEGIES["PCI"]).controller)
    closed_loop_study(out, "microactuator", PZT, {"PCI": pci}, fast, progress)
    out.elapsed = time.perf_counter() - t0
    return out


def _table_ii_runs(c: _Micro) -> _TableII:
    """Each strategy at dt and 2 dt."""
    progress, t_final, dt, P = c.progress, c.t_final, c.dt, PRINTED["microactuator"]
    T = _TableII()
    sims, rows, ratios, max_u_info, metrics = T.sims, T.rows, T.ratios, T.max_u_info, T.metrics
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
    return T


def _table_ii_findings(c: _Micro, T: _TableII) -> None:
    """Each strategy's rows (max |u|, overshoot, t_s, ISE), the table, Figs. 5 and 7."""
    out, sims = c.out, T.sims
    max_u_info = T.max_u_info
    before = [n for n in ZERO_CROSSING if max_u_info[n][1] < max_u_info[n][2]]
    # the strategies whose maximum comes before their first reset AND equals the PI's: the same value
    u_pi = max_u_info["PI"][0]
    shared = [n for n in before if abs(max_u_info[n][0] - u_pi) <= 1e-9 * abs(u_pi)]
    for name in microactuator_controllers():
        m, coarse = T.metrics[name]
        _max_u_row(out, name, m, coarse, T, before, shared)
        _overshoot_rows(out, name, m, coarse)
        _ts_ise_rows(out, name, m, coarse, T)
    out.tables["Table II"] = {"columns": list(T.rows[0]), "rows": T.rows}
    out.notes.append(
        "Uncertainty of every simulated metric: its change when the time step is doubled (shown as the tolerance "
        "minus the printed precision in results.json)."
    )
    out.figures["fig5_zero_crossing"] = {k: sims[k] for k in ZERO_CROSSING}
    out.figures["fig7_periodic"] = {k: sims[k] for k in ("PI", "Zheng et al.", "General reset (periodic)")}


def _max_u_row(
    out: ExampleResult, name: str, m: Any, coarse: Any, T: _TableII, before: list[str], shared: list[str]
) -> None:
    """max |u| against the printed value, and why it is (not) reproduced."""
    P = PRINTED["microactuator"]
    u_pi = T.max_u_info["PI"][0]
    u_max, t_umax, t_reset = T.max_u_info[name]
    if name in before and name not in shared:
        why_u = (
            f"max |u| = {u_max:.6f} is reached at t = {1e3 * t_umax:.4f} ms, before the first reset at "
            f"{1e3 * t_reset:.4f} ms, where the controller is still its linear base; it differs from the "
            f"PI's {u_pi:.6f} by the base's own terms (here the feedforward K r), and the printed "
            f"{P[f'{name}.max_u'].text} is not reproduced"
        )
    elif name in shared:
        why_u = (
            f"max |u| = {u_max:.6f} is reached at t = {1e3 * t_umax:.4f} ms, before the first reset at "
            f"{1e3 * t_reset:.4f} ms, so {', '.join(shared)} (same PI base) all have this value; the printed "
            + " / ".join(P[f"{n}.max_u"].text for n in shared)
            + " cannot all follow from the model"
        )
    else:
        why_u = f"max |u| = {u_max:.6f} at t = {1e3 * t_umax:.4f} ms (the printed value is not reproduced)"
    out.findings.append(
        compare(
            f"microactuator.{name}.max_u",
            f"{name}: max |u|",
            m["max_u"],
            P[f"{name}.max_u"],
            uncertainty=abs(m["max_u"] - coarse["max_u"]),
            uncertainty_from=DT_HALVING,
            reason=why_u,
        )
    )


def _overshoot_rows(out: ExampleResult, name: str, m: Any, coarse: Any) -> None:
    """The overshoot against the printed M_p (and, for the PCI, the largest deviation)."""
    P = PRINTED["microactuator"]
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
            uncertainty_from=DT_HALVING,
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
                uncertainty_from=DT_HALVING,
                close_rel=0.005,
                reason=f"{m['max_deviation_pct']:.2f} % against the printed 55.81 % "
                f"({abs(m['max_deviation_pct'] / 55.81 - 1):.2%} apart): a number that supports reading the "
                "paper's M_p for the PCI as the largest deviation, not a definition the paper states",
            )
        )


def _ts_ise_rows(out: ExampleResult, name: str, m: Any, coarse: Any, T: _TableII) -> None:
    """t_s and the ISE against the printed values, with the printed/computed ratios."""
    P, ratios = PRINTED["microactuator"], T.ratios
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
            uncertainty_from=DT_HALVING,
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
            uncertainty_from=DT_HALVING,
            reason=f"printed/computed = {ratios['ISE'][name]:.4g}; over the six strategies the ratio ranges "
            f"{min(ratios['ISE'].values()):.3g}–{max(ratios['ISE'].values()):.3g}: no single unit maps ∫e²dt "
            "onto the printed column",
        )
    )


def _alpha_trend(c: _Micro) -> None:
    """The general reset for several α (Fig. 6) and the paper's α trend."""
    out, progress = c.out, c.progress
    t_final, dt = c.t_final, c.dt
    progress("general reset for several α")
    alphas = ALPHAS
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


def _alpha_memory(c: _Micro) -> None:
    """The α trend under each memory policy."""
    out, progress = c.out, c.progress
    t_final, dt = c.t_final, c.dt
    progress("α sweep under each memory policy")
    alphas = ALPHAS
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


def _zheng(c: _Micro) -> None:
    """The Zheng controller's periodic steady state against the paper's u limit."""
    out, progress = c.out, c.progress
    dt, P = c.dt, PRINTED["microactuator"]
    progress("Zheng controller: periodic steady state")

    def zheng_steady(step: float) -> tuple[float, float, float, float]:
        """After 100 ms: u just after the last reset, u's range over the last period, and y at the end."""
        r = fh.simulate(fh.Loop(PZT, microactuator_controllers()["Zheng et al."]), 0.1, step)
        # the sample just after the last reset: the second of the two at its instant
        k = int(np.nonzero(r.t == r.reset_times[-1])[0][-1])
        last = r.t >= r.reset_times[-1]
        return float(r.u[k]), float(np.min(r.u[last])), float(np.max(r.u[last])), float(r.y[-1])

    u_after, u_lo, u_hi, y_inf = zheng_steady(dt)
    u_after_coarse = zheng_steady(2 * dt)[0]
    u_limit = KP / TI * (ZHENG_E[0] + ZHENG_G)
    out.findings.append(
        compare(
            "microactuator.zheng_u_limit",
            "Zheng controller: simulated u just after a reset in the periodic steady state (paper: u → 0.336)",
            u_after,
            P["Zheng.u_limit"],
            uncertainty=abs(u_after - u_after_coarse),
            uncertainty_from=DT_HALVING,
            reason=f"the loop settles with y → {y_inf:.5f} r, not r (a steady offset of {100 * (y_inf - 1):.2f} %, "
            f"which is the whole 'overshoot' of this strategy), so u jumps to {u_after:.5f} at each reset and drifts "
            f"to {u_lo:.5f} before the next ({u_lo:.4f}–{u_hi:.4f}); the paper's (k_p/τ_i)(E_1 + G) r = "
            f"{u_limit:.4f} assumes x_p → (r, 0)",
        )
    )


def _pci_limit_cycle(c: _Micro) -> None:
    """The PCI's limit cycle by the exact Poincaré map, and its overshoot over 100 ms."""
    out, progress, P = c.out, c.progress, PRINTED["microactuator"]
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
            uncertainty_from=DT_HALVING,
            reason=f"over 100 ms the overshoot stays {lm['overshoot_pct']:.2f} %: the limit cycle does not reach "
            f"55.81 % above r either (its largest deviation is {lm['max_deviation_pct']:.2f} %, below r)",
        )
    )


def _alpha_gain_grid(c: _Micro) -> None:
    """The general reset over α × reset value (a sweep)."""
    out, progress, fast, t_final = c.out, c.progress, c.fast, c.t_final
    progress("general reset over α × reset value (sweep)")
    base_m = scenario(STRATEGIES["General reset"]).model_dump(mode="json", exclude_none=True)
    base_m["simulation"] = {"t_final": t_final, "dt": 1e-6}
    alphas_m = [0.8, 1.0, 1.2] if fast else [0.8, 0.9, 1.0, 1.1, 1.2]
    gains = [0.0, K_FF / 2, K_FF, 1.5 * K_FF] if not fast else [0.0, K_FF, 1.5 * K_FF]
    swm = fh.sweep(
        fh.scenario.parse(base_m),
        grid={"controller.alpha": alphas_m, "controller.reset.gain": gains},
        evaluate=["metrics"],
        executor="serial",
        progress=False,
    )
    out.figures["general_reset_alpha_gain"] = swm
    out.tables["general reset over α × reset value K (dt = 1 µs)"] = grid_table(
        swm, ["overshoot_pct", "settling_time", "ise", "max_u"]
    )


def _sampled(c: _Micro) -> None:
    """Continuous against sampled implementations; the run's settings."""
    out, progress = c.out, c.progress
    t_final, dt = c.t_final, c.dt
    progress("continuous vs sampled implementations")
    ts_d = 1e-5
    out.tables["continuous vs sampled at Ts = 10 µs (tustin-cfe, zero-order hold)"] = discrete_comparison(
        lambda C: fh.Loop(PZT, C), microactuator_controllers(), ts_d, t_final, 1e-6
    )
    out.findings.append(
        overshoot_shift_finding(
            "microactuator.sampled.ts_1pt",
            "General reset sampled (tustin-cfe): Ts at which the overshoot moves by 1 point",
            lambda C: fh.Loop(PZT, C), microactuator_controllers()["General reset"], t_final, 1e-6,
        [2.5e-6, 5e-6, 1e-5, 2e-5, 4e-5, 8e-5], "tustin-cfe",
            "µs",
        )
    )  # fmt: skip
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


def figures(res: ExampleResult) -> dict[str, Any]:
    """Figs. 5-7 and the PCI limit cycle."""
    from frachybrid.report.figures import PZT_UNITS, closed_loop_figure, hosidf_figure, responses_figure

    f = res.figures
    return {
        "microactuator_fig5_zero_crossing": responses_figure(
            f["fig5_zero_crossing"], "Fig. 5 — zero-crossing strategies", 1e3, "ms", **PZT_UNITS
        ),
        "microactuator_fig6_alpha": responses_figure(
            f["fig6_alpha"], "Fig. 6 — general reset for several α", 1e3, "ms", "α = {}", **PZT_UNITS
        ),
        "microactuator_fig7_periodic": responses_figure(
            f["fig7_periodic"], "Fig. 7 — periodic reset strategies", 1e3, "ms", **PZT_UNITS
        ),
        "microactuator_general_reset_alpha_gain": f["general_reset_alpha_gain"].plot("overshoot_pct"),
        "microactuator_pci_limit_cycle": responses_figure(
            {"PCI": f["pci_limit_cycle"]}, "PCI over 100 ms: limit cycle", 1e3, "ms", **PZT_UNITS
        ),
        "microactuator_closed_loop": closed_loop_figure(
            f["microactuator_closed_loop"], "Micro-actuator PCI — pseudo-sensitivity"
        ),
        "microactuator_hosidf": hosidf_figure(
            f["microactuator_hosidf"], "Micro-actuator — HOSIDFs of the PCI"
        ),
    }


EXAMPLE = Example(
    "microactuator",
    "Example 2 — reset control of a PZT micro-actuator",
    tuple(STRATEGIES.values()),
    run,
    figures,
)
