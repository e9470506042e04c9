"""What the commands do with a scenario: simulate, tune, analyse.  Each returns a result object
and a JSON-ready summary (numbers as floats, ``None`` for undefined values, never NaN)."""

from __future__ import annotations

from typing import Any

from frachybrid.errors import ScenarioError
from frachybrid.scenario import build
from frachybrid.scenario import schema as sc
from frachybrid.scenario.analyses import Analysis
from frachybrid.scenario.study import Study, clean

__all__ = ["analysis_document", "analyze", "clean", "simulate", "tune", "tuned_scenario"]


def _need_sim(s: sc.Scenario) -> sc.SimulationSpec:
    if s.simulation is None:
        raise ScenarioError(s.name, ["simulation: missing (required to simulate: t_final and dt)"])
    return s.simulation


def simulate(s: sc.Scenario, sampled: bool = False) -> tuple[Any, dict[str, Any]]:
    """Run :func:`frachybrid.simulate` on the scenario's loop (``sampled``: with the controller's
    discrete implementation behind a zero-order hold, from the ``[discrete]`` section); the result
    and its JSON summary (:meth:`Study.simulate <frachybrid.scenario.study.Study.simulate>`)."""
    rep = Study(s).simulate(sampled)
    return rep.result, rep.summary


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


def analyze(s: sc.Scenario | Study) -> dict[str, Any]:
    """Margins per subsystem, stability, quadratic stability, DF margins, limit cycles predicted by
    harmonic balance and found by the exact Poincaré map (``s.analyses``, in that order), as the
    JSON document ``frachybrid analyze --json`` prints (:meth:`Study.analyze
    <frachybrid.scenario.study.Study.analyze>` gives them as
    :class:`~frachybrid.scenario.analyses.Analysis` objects)."""
    st = s if isinstance(s, Study) else Study(s)
    return analysis_document(st, st.analyze())


def analysis_document(st: Study, analyses: dict[str, Analysis]) -> dict[str, Any]:
    """The analyses with the scenario, controller and plants they are of, JSON-ready."""
    out: dict[str, Any] = {
        "scenario": st.name,
        "controller": str(getattr(st.controller, "name", st.controller)),
        "plants": [str(g) for g in st.plants],
    }
    out.update({k: a.to_dict() for k, a in analyses.items()})
    return clean(out)
