"""What the commands do with a scenario: simulate, tune, analyse.  Each returns a result object
and a JSON-ready summary (numbers as floats, ``None`` for undefined values, never NaN)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from frachybrid.errors import ScenarioError
from frachybrid.scenario import build
from frachybrid.scenario import schema as sc
from frachybrid.scenario.study import Study

__all__ = ["analyze", "clean", "simulate", "tune", "tuned_scenario"]


def clean(v: Any) -> Any:
    """JSON-ready: NaN → None, ±inf → ±1e308 strings avoided (as None with the sign kept in text),
    numpy scalars → Python numbers, |x| < 1e-12 relative noise kept as is."""
    import numpy as np

    if isinstance(v, dict):
        return {str(k): clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [clean(x) for x in v]
    if isinstance(v, np.ndarray):
        return [clean(x) for x in v.tolist()]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    if v is None or isinstance(v, str):
        return v
    if hasattr(v, "keys"):
        return {str(k): clean(v[k]) for k in v}
    return str(v)


def _need_sim(s: sc.Scenario) -> sc.SimulationSpec:
    if s.simulation is None:
        raise ScenarioError(s.name, ["simulation: missing (required to simulate: t_final and dt)"])
    return s.simulation


def simulate(s: sc.Scenario, sampled: bool = False) -> tuple[Any, dict[str, Any]]:
    """Run :func:`frachybrid.simulate` on the scenario's loop (``sampled``: with the controller's
    discrete implementation behind a zero-order hold, from the ``[discrete]`` section)."""
    from frachybrid.hybrid.simulate import simulate as run

    sim = _need_sim(s)
    kw = build.simulate_kwargs(sim)
    r = run(build.build_loop(s, build.build_discrete(s) if sampled else None), **kw)
    m = r.metrics()
    metrics = {k: m[k] for k in m if k != "limit_cycle"}
    metrics["limit_cycle"] = dict(m["limit_cycle"])
    settings: dict[str, Any] = dict(kw)
    settings.update({k: r.settings[k] for k in ("memory", "method") if k in r.settings})
    settings.update({"derivative_filter": sim.derivative_filter, "steps": round(sim.t_final / sim.dt)})
    if sampled and s.discrete is not None:
        settings["sampled"] = s.discrete.model_dump()
    summary = {
        "scenario": s.name,
        "metrics": metrics,
        "reset_times": r.reset_times,
        "switch_times": r.switch_times,
        "events_truncated": r.events_truncated,
        "zeno": None
        if r.zeno is None
        else {"time": r.zeno.time, "kind": r.zeno.kind, "action": r.zeno.action, "count": r.zeno.count},
        "diverged": r.diverged,
        "growth": None
        if r.growth is None
        else {
            "verdict": r.growth.verdict,
            "ratio": r.growth.ratio,
            "scale": r.growth.scale,
            "closed_loop": r.growth.closed_loop,
            "reason": r.growth.reason,
        },
        "settings": settings,
    }
    return r, clean(summary)


#: The controller kind a tuned family is written back as.
_CONTROLLER_KIND = {"pi": "pid"}


def _reset_pi_family(c: sc.ResetPISpec) -> str:
    """A reset PI's base linear controller ``k_p + k_i/s^α`` is a PI (``α = 1``) or an FPI."""
    return "pi" if c.alpha == 1.0 else "fpi"


def _family(s: sc.Scenario) -> str:
    c = s.controller
    given = s.tuning.family if s.tuning is not None else None
    if isinstance(c, sc.ResetPISpec):
        base = _reset_pi_family(c)
        if given is not None and given != base and not (given == "fpi" and base == "pi"):
            raise ScenarioError(
                s.name,
                [
                    f"tuning.family: {given!r} cannot describe the base of this reset PI "
                    f"(k_p + k_i/s^alpha with alpha = {c.alpha:g}); use {base!r}"
                ],
            )
        return given or base
    fam = given if given is not None else c.kind
    if fam not in sc.TUNING_FAMILIES:
        raise ScenarioError(
            s.name,
            [
                f"tuning.family: the controller kind {c.kind!r} is not tunable; "
                "give tuning.family "
                f"(one of {', '.join(sc.TUNING_FAMILIES)})"
            ],
        )
    return fam


def _family_values(c: Any, fam: str) -> list[float] | None:
    """The family's parameters read off the scenario's controller, when its (base) linear controller
    is a member of the family (a ``pid`` with ``kd = 0`` is a ``pi``; a reset PI's base is a PI or
    an FPI with ``lam = alpha``)."""
    from frachybrid.design.tuning import FAMILIES

    names = FAMILIES[fam].parameters
    if isinstance(c, sc.ResetPISpec):
        ki = c.kp / c.ti if c.ti is not None else float(c.ki)  # type: ignore[arg-type]
        values = {"kp": float(c.kp), "ki": ki, "lam": float(c.alpha)}
        base = FAMILIES[_reset_pi_family(c)].build(
            *[values[n] for n in FAMILIES[_reset_pi_family(c)].parameters]
        )
    elif c.kind in sc.FAMILY_KINDS:
        values = {n: float(getattr(c, n)) for n in names if hasattr(c, n)}
        base = build.build_controller(c)
    else:
        return None
    if not all(n in values for n in names):
        return None
    x0 = [values[n] for n in names]
    return x0 if FAMILIES[fam].build(*x0) == base else None


def _start_point(s: sc.Scenario, fam: str, bounds: list[tuple[float, float]]) -> list[float] | None:
    """The scenario's controller as a starting point when it belongs to the family, each parameter
    checked against its tuning bound."""
    from frachybrid.design.tuning import FAMILIES

    x0 = _family_values(s.controller, fam)
    if x0 is None:
        return None
    for n, v, (lo, hi) in zip(FAMILIES[fam].parameters, x0, bounds, strict=True):
        if not lo <= v <= hi:
            field = "alpha" if n == "lam" and isinstance(s.controller, sc.ResetPISpec) else n
            raise ScenarioError(
                s.name,
                [
                    f"controller.{field}: {v:g} is outside the tuning bound [{lo:g}, {hi:g}] of {n} "
                    f"(the {'given' if s.tuning and s.tuning.bounds and n in s.tuning.bounds else 'default'} "
                    f"bound for {fam}); set [tuning] bounds = {{ {n} = [low, high] }} to include it"
                ],
            )
    return x0


def tune(s: sc.Scenario, progress: Any = None) -> tuple[Any, dict[str, Any]]:
    """Run :func:`frachybrid.tune_switching` with the scenario's specs and tuning settings."""
    from frachybrid.design.tuning import FAMILIES, tune_switching

    if not s.specs:
        raise ScenarioError(s.name, ["specs: missing (tuning needs at least one [[specs]] entry)"])
    fam = _family(s)
    t = s.tuning or sc.TuningSpec()
    names = FAMILIES[fam].parameters
    default = dict(zip(names, FAMILIES[fam].bounds, strict=True))
    if t.bounds is not None:
        unknown = sorted(set(t.bounds) - set(names))
        if unknown:
            raise ScenarioError(
                s.name, [f"tuning.bounds: {', '.join(unknown)} not a parameter of {fam} ({', '.join(names)})"]
            )
    given = t.bounds or {}
    bounds = [tuple(map(float, given.get(n, default[n]))) for n in names]
    for n, (lo, hi) in zip(names, bounds, strict=True):
        if not lo < hi:
            raise ScenarioError(s.name, [f"tuning.bounds.{n}: need low < high, got [{lo:g}, {hi:g}]"])
    r = tune_switching(
        build.build_plants(s.plant),
        fam,
        build.build_specs(s.specs),
        bounds=bounds,  # type: ignore[arg-type]
        x0=_start_point(s, fam, bounds),  # type: ignore[arg-type]
        objective=t.objective,
        seed=t.seed,
        n_starts=t.n_starts,
    )
    q = r.quadratic
    summary = {
        "scenario": s.name,
        "family": fam,
        "parameters": r.parameters,
        "controller": str(r.controller),
        "feasible": r.feasible,
        "unmet": list(r.unmet),
        "specs": [v.to_dict() for v in r.table],
        "max_phase_difference_deg": None if q is None else q.max_phase_difference,
        "quadratically_stable": None if q is None else q.is_quadratically_stable,
        "quadratic_note": "" if q is None else q.note,
        "function_evaluations": r.diagnostics.get("function_evaluations"),
        "elapsed_s": r.elapsed,
    }
    return r, clean(summary)


def tuned_scenario(s: sc.Scenario, result: Any, family: str) -> sc.Scenario:
    """The scenario with its controller replaced by the tuned one (a reset PI keeps its reset and
    takes the tuned base: ``kp``, ``ki`` and, for an FPI base, ``alpha = lam``)."""
    data = s.model_dump(mode="json", exclude_none=True)
    params = {k: float(v) for k, v in result.parameters.items()}
    if isinstance(s.controller, sc.ResetPISpec):
        c = {k: v for k, v in data["controller"].items() if k != "ti"}
        c.update(kp=params["kp"], ki=params["ki"], alpha=params.get("lam", 1.0))
        data["controller"] = c
    else:
        data["controller"] = {"kind": _CONTROLLER_KIND.get(family, family), **params}
    data["tuning"] = {**data.get("tuning", {}), "family": family}
    return sc.Scenario.model_validate(data)


def _poincare(s: sc.Scenario, is_reset: bool) -> dict[str, Any]:
    """The exact reset-to-reset map's periodic orbit (integer-order loops with a constant reference),
    from the scenario's own simulation as the guess; skipped, with the reason, where it does not apply."""
    from frachybrid.errors import FrachybridError
    from frachybrid.reset.limitcycle import poincare_limit_cycle

    if not is_reset:
        return {"skipped": "the Poincaré map is for reset controllers"}
    if s.simulation is None:
        return {"skipped": "needs a [simulation] section (its run gives the starting guess)"}
    try:
        pc = poincare_limit_cycle(build.build_loop(s), t_final=s.simulation.t_final, dt=s.simulation.dt)
    except FrachybridError as exc:
        return {"skipped": " ".join(str(exc).split())}
    if not pc.found:
        return {
            "found": False,
            "reason": "no fixed point of the one- or two-reset map near the run's last resets",
        }
    rho = float(max(abs(pc.multipliers))) if pc.multipliers.size else math.nan
    return {
        "found": True,
        "period_s": pc.period,
        "resets_per_period": pc.resets_per_period,
        "amplitude": pc.amplitude,
        "largest_multiplier": rho,
        "attracting": rho < 1.0,
        "residual": pc.residual,
    }


def analyze(s: sc.Scenario | Study) -> dict[str, Any]:
    """Margins per subsystem, stability, quadratic stability, DF margins, limit cycles predicted by
    harmonic balance and found by the exact Poincaré map (``s.analyses``, in that order)."""
    st = s if isinstance(s, Study) else Study(s)
    sc_ = st.scenario
    out: dict[str, Any] = {
        "scenario": sc_.name,
        "controller": str(getattr(st.controller, "name", st.controller)),
        "plants": [str(g) for g in st.plants],
    }
    for a in sc_.analyses:
        if a == "poincare":
            out[a] = _poincare(sc_, st.is_reset)
            continue
        linear_only, analysis = ANALYSES[a]
        skip = _SKIPS[a] if linear_only == st.is_reset else None
        out[a] = {"skipped": skip} if skip else analysis(st)
    return clean(out)


def _stability_rows(st: Study) -> list[dict[str, Any]]:
    from frachybrid.frequency.stability import closed_loop_stability

    rows = []
    for i, g in enumerate(st.plants):
        rep = closed_loop_stability(st.controller, g)
        rows.append(
            {
                "subsystem": i,
                "stable": rep.is_stable,
                "verdict": rep.verdict,
                "closed_loop_unstable": rep.closed_loop_unstable,
                "open_loop_unstable": rep.open_loop_unstable,
                "encirclements": rep.encirclements,
                "reason": rep.reason,
            }
        )
    return rows


def _quadratic(st: Study) -> dict[str, Any]:
    from frachybrid.frequency.stability import closed_loop_stability

    plants = st.plants
    if len(plants) < 2:
        one = closed_loop_stability(st.controller, plants[0])
        return {
            "note": "one subsystem: no pair to compare, so the condition holds trivially",
            "max_phase_difference_deg": 0.0,
            "bound_deg": 90.0,
            "quadratically_stable": one.is_stable,
        }
    if any(g.delay for g in plants):
        return {
            "skipped": "delayed subsystems: the phase-difference test is for quasi-polynomials "
            "(approximate the delays first)"
        }
    q = st.quadratic
    worst = max(q.pairs, key=lambda p: p.max_deg)
    return {
        "max_phase_difference_deg": q.max_phase_difference,
        "at_omega": worst.omega_at_max,
        "pair": [worst.i, worst.j],
        "bound_deg": 90.0,
        "quadratically_stable": q.is_quadratically_stable,
    }


def _df_margins_rows(st: Study) -> list[dict[str, Any]]:
    from frachybrid.reset.analysis import describing_function_margins

    rows = []
    for i, g in enumerate(st.plants):
        row: dict[str, Any] = {"subsystem": i}
        for mem in ("restart", "keep"):
            try:
                wc, pm = describing_function_margins(st.controller, g, memory=mem)
                row[mem] = {"gain_crossover": wc, "phase_margin_deg": pm}
            except Exception as exc:  # not defined for this controller: say why
                row[mem] = {"skipped": " ".join(str(exc).split())}
        rows.append(row)
    return rows


def _limit_cycle_rows(st: Study) -> list[dict[str, Any]]:
    from frachybrid.reset.limitcycle import harmonic_balance

    rows = []
    for i, g in enumerate(st.plants):
        try:
            hb = harmonic_balance(st.controller, g)
            rows.append({"subsystem": i, "method": "harmonic balance (approximate)", **hb})
        except Exception as exc:
            rows.append({"subsystem": i, "skipped": " ".join(str(exc).split())})
    return rows


#: Frequencies of the closed-loop (pseudo-sensitivity) analysis: decades either side of the base
#: loop's crossover, and points per decade.
CLOSED_LOOP_DECADES, CLOSED_LOOP_POINTS = 2.0, 50


def _closed_loop_rows(st: Study) -> list[dict[str, Any]]:
    """Pseudo-sensitivity of each subsystem's reset loop (:func:`frachybrid.pseudo_sensitivity`)."""
    import numpy as np

    from frachybrid.hybrid.loop import Loop
    from frachybrid.reset.closedloop import crossover_grid, pseudo_sensitivity

    rows = []
    for i, g in enumerate(st.plants):
        n = int(2 * CLOSED_LOOP_DECADES * CLOSED_LOOP_POINTS) + 1
        w = crossover_grid(st.controller, g, CLOSED_LOOP_DECADES, n)
        try:
            ps = pseudo_sensitivity(Loop(g, st.controller), w)
        except Exception as exc:  # the analysis does not describe this loop: say why
            rows.append({"subsystem": i, "skipped": " ".join(str(exc).split())})
            continue
        k, kl = ps.valid_peak_index(), int(np.argmax(np.abs(ps.linear)))
        bad = ps.omega[~ps.two_resets]
        rows.append(
            {
                "subsystem": i,
                # over the frequencies where two resets per period hold (elsewhere not the loop's)
                "peak_pseudo_sensitivity_db": 20 * math.log10(float(ps.magnitude[k])) if k >= 0 else None,
                "at_omega": float(ps.omega[k]) if k >= 0 else None,
                "peak_linear_sensitivity_db": 20 * math.log10(float(abs(ps.linear[kl]))),
                "linear_at_omega": float(ps.omega[kl]),
                "two_resets_everywhere": bool(ps.two_resets.all()),
                "more_resets_between": [float(bad.min()), float(bad.max())] if bad.size else None,
                "omega_range": [float(w[0]), float(w[-1])],
                "max_harmonics_used": int(ps.harmonics_used.max()),
            }
        )
    return rows


#: Analysis name -> (for linear controllers only?, function of the study).
ANALYSES: dict[str, tuple[bool, Callable[[Study], Any]]] = {
    "margins": (True, Study.margins_rows),
    "stability": (True, _stability_rows),
    "quadratic_stability": (True, _quadratic),
    "df_margins": (False, _df_margins_rows),
    "limit_cycle": (False, _limit_cycle_rows),
    "closed_loop": (False, _closed_loop_rows),
}
#: Why an analysis is skipped for the other kind of controller.
_SKIPS = {
    "margins": "a reset controller has no transfer function; see df_margins",
    "stability": "closed-loop stability of a reset loop: see limit_cycle and H_beta",
    "quadratic_stability": "defined for linear controllers",
    "df_margins": "describing functions are for reset controllers",
    "limit_cycle": "limit-cycle prediction is for reset controllers",
    "closed_loop": "the pseudo-sensitivity is for reset controllers; see margins and |S|",
}
