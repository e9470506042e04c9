"""Tuning one controller for a switching plant: objective + constraints, multi-start, optional global stage.

As in the paper one spec is the objective and the others are constraints
(SLSQP, like MATLAB's ``fmincon``).  Unlike the paper the result does not
depend on a hand-picked initial guess: a deterministic scrambled Sobol
multi-start (``n_starts`` points, seeded) runs SLSQP from each point, and an
optional differential-evolution stage on a penalty function adds one more
start.  The best *feasible* candidate (all constraints within tolerance and
every closed loop stable) with the smallest objective is returned; if none is
feasible, the candidate with the smallest total violation is returned and
``TuningResult.unmet`` names the specs that fail.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid._checks import boolean, integer, models, real, real_array, show
from frachybrid.design.quadratic import QuadraticStabilityReport, quadratic_stability
from frachybrid.design.specs import (
    ClosedLoopStable,
    FlatPhase,
    GainCrossover,
    NoiseRejection,
    PhaseMargin,
    QuadraticStability,
    SensitivityBound,
    Spec,
    SpecValue,
    SteadyStateError,
    check_specs,
    spec_table,
)
from frachybrid.errors import FrachybridError, TuningError
from frachybrid.frequency.response import as_ftf
from frachybrid.models import controllers as ctl
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["FAMILIES", "Family", "TuningResult", "tune_switching"]


@dataclass(frozen=True)
class Family:
    """A parameterised controller: names, default bounds and a builder ``params -> controller``."""

    name: str
    parameters: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    build: Callable[..., FractionalTransferFunction]


_GAIN = (1e-3, 10.0)
_ORDER = (0.05, 1.95)
FAMILIES: dict[str, Family] = {
    "pi": Family("pi", ("kp", "ki"), (_GAIN, _GAIN), ctl.pid),
    "pid": Family("pid", ("kp", "ki", "kd"), (_GAIN, _GAIN, _GAIN), ctl.pid),
    "fpi": Family("fpi", ("kp", "ki", "lam"), (_GAIN, _GAIN, _ORDER), ctl.fpi),
    "fpd": Family("fpd", ("kp", "kd", "mu"), (_GAIN, _GAIN, _ORDER), ctl.fpd),
    "npid": Family("npid", ("kp", "ki", "kd", "n"), (_GAIN, _GAIN, _GAIN, (0.1, 1e3)), ctl.npid),
    "fpid": Family("fpid", ("kp", "ki", "kd", "lam", "mu"), (_GAIN, _GAIN, _GAIN, _ORDER, _ORDER), ctl.fpid),
}


@dataclass(frozen=True)
class TuningResult:
    """Result of :func:`tune_switching`.

    Attributes
    ----------
    controller : FractionalTransferFunction
    parameters : dict
        Parameter name -> value.
    table : tuple of SpecValue
        Every spec (objective first) evaluated exactly (:func:`~frachybrid.spec_table`), with
        target, achieved value and pass/fail, then ``closed_loop_stable``.
    quadratic : QuadraticStabilityReport or None
        Full (refined) quadratic-stability report of the returned controller; with one subsystem
        its ``note`` says the condition holds trivially.  ``None`` for delayed plants, whose
        characteristic quasi-polynomials have no phase-difference test here.
    feasible : bool
        Every spec met and every closed loop stable.
    unmet : tuple of str
        Names of the specs that are not met.
    diagnostics : dict
        Starts, successful local solves, function evaluations, messages.
    elapsed : float
        Seconds.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.tune_switching(["4.39/(s+0.1746)"], "fpi", phase_margin=60, crossover=1.0)
    >>> r.feasible, sorted(r.parameters)
    (True, ['ki', 'kp', 'lam'])
    """

    controller: FractionalTransferFunction
    parameters: dict[str, float]
    table: tuple[SpecValue, ...]
    quadratic: QuadraticStabilityReport | None
    feasible: bool
    unmet: tuple[str, ...]
    diagnostics: dict[str, Any] = field(default_factory=dict)
    elapsed: float = 0.0

    def to_pandas(self) -> Any:
        """The spec table as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(
            [
                {
                    "spec": r.name,
                    "target": r.target,
                    "achieved": r.achieved,
                    "unit": r.unit,
                    "passed": r.passed,
                }
                for r in self.table
            ]
        )

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html, table_html

        specs = table_html(
            ["spec", "target", "achieved", "unit", "result"],
            [(r.name, r.target, r.achieved, r.unit, "pass" if r.passed else "FAIL") for r in self.table],
        )
        return summary_html(
            "TuningResult: " + ("feasible" if self.feasible else "unmet: " + ", ".join(self.unmet)),
            [("controller", str(self.controller)), *self.parameters.items(), ("elapsed (s)", self.elapsed)],
            specs,
        )

    def __str__(self) -> str:
        lines = [
            f"controller: {self.controller}",
            "parameters: " + ", ".join(f"{k}={v:.6g}" for k, v in self.parameters.items()),
        ]
        for r in self.table:
            lines.append(
                f"  {r.name:<20} target {r.target:>10.4g}  achieved {r.achieved:>10.4g} {r.unit:<6}"
                f" {'pass' if r.passed else 'FAIL'}" + (f"  ({r.note})" if r.note else "")
            )
        lines.append(
            f"feasible: {self.feasible}" + (f" (unmet: {', '.join(self.unmet)})" if self.unmet else "")
        )
        return "\n".join(lines)


def _resolve_family(
    family: str | Family | Callable[..., Any], bounds: Sequence[tuple[float, float]] | None
) -> Family:
    if isinstance(family, Family):
        fam = family
    elif isinstance(family, str):
        key = family.lower()
        if key not in FAMILIES:
            raise TuningError(f"unknown family {family!r}; valid names: {', '.join(sorted(FAMILIES))}")
        fam = FAMILIES[key]
    elif callable(family):
        if bounds is None:
            raise TuningError("a user-parameterised controller needs bounds for its parameters")
        bb = real_array(bounds, "bounds", TuningError, ndim=2)
        fam = Family(
            getattr(family, "__name__", "custom"),
            tuple(f"p{i}" for i in range(len(bb))),
            tuple((float(b[0]), float(b[1])) for b in bb),
            family,
        )
    else:
        raise TuningError(f"family must be a name, a Family or a callable, got {type(family).__name__}")
    if bounds is not None:
        b = tuple(
            (real(p[0], f"bounds[{k}] low", TuningError), real(p[1], f"bounds[{k}] high", TuningError))
            for k, p in enumerate(real_array(bounds, "bounds", TuningError, ndim=2))
        )
        if len(b) != len(fam.parameters):
            raise TuningError(f"bounds: need {len(fam.parameters)} pairs for {fam.parameters}, got {len(b)}")
        for (lo, hi), name in zip(b, fam.parameters, strict=True):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise TuningError(f"bounds for {name} must be finite with lower < upper, got ({lo}, {hi})")
        fam = Family(fam.name, fam.parameters, b, fam.build)
    return fam


def _start_point(x0: Sequence[float], fam: Family) -> NDArray[np.float64]:
    """``x0`` checked against the family's parameters and bounds (each parameter named)."""
    p0 = np.atleast_1d(real_array(x0, "x0", TuningError))
    if p0.ndim != 1 or p0.size != len(fam.parameters):
        raise TuningError(
            f"x0: need {len(fam.parameters)} values ({', '.join(fam.parameters)}) for {fam.name}, "
            f"got {p0.tolist()}"
        )
    for name, v, (lo, hi) in zip(fam.parameters, p0.tolist(), fam.bounds, strict=True):
        if not lo <= v <= hi:
            raise TuningError(
                f"x0: {name} = {v:g} is outside its bound [{lo:g}, {hi:g}]; widen it with "
                f"bounds= (a scenario's [tuning] bounds = {{ {name} = [low, high] }})"
            )
    return p0


def _shortcut_specs(kwargs: dict[str, Any]) -> list[Spec]:
    pm = kwargs.pop("phase_margin", None)
    wc = kwargs.pop("crossover", None)
    sens = kwargs.pop("sensitivity", None)
    noise = kwargs.pop("noise", None)
    flat = kwargs.pop("flat_phase", False)
    sse = kwargs.pop("steady_state_error", None)
    qmargin = kwargs.pop("quadratic_margin", 0.0)
    if kwargs:
        raise TuningError(f"unknown keyword argument(s): {', '.join(sorted(kwargs))}")
    specs: list[Spec] = []
    if pm is not None:
        if wc is None:
            raise TuningError("phase_margin needs crossover (rad/s): the margin is imposed at ω_cp")
        specs.append(PhaseMargin(pm, wc))
    if wc is not None:
        specs.append(GainCrossover(wc))
    if sens is not None:
        m_db, w_s = real_array(sens, "sensitivity (M_dB, omega_s)", TuningError, shape=(2,))
        specs.append(SensitivityBound(m_db, w_s))
    if noise is not None:
        n_db, w_t = real_array(noise, "noise (N_dB, omega_t)", TuningError, shape=(2,))
        specs.append(NoiseRejection(n_db, w_t))
    if boolean(flat, "flat_phase", TuningError):
        if wc is None:
            raise TuningError("flat_phase needs crossover (rad/s)")
        specs.append(FlatPhase(wc))
    if sse is not None:
        specs.append(SteadyStateError(sse))
    specs.append(QuadraticStability(qmargin))
    return specs


def tune_switching(
    plants: Sequence[Any],
    family: str | Family | Callable[..., Any],
    specs: Sequence[Spec] | None = None,
    bounds: Sequence[tuple[float, float]] | None = None,
    x0: Sequence[float] | None = None,
    objective: int | str = 0,
    seed: int = 0,
    *,
    n_starts: int = 16,
    global_stage: bool = False,
    tol: float = 1e-3,
    **shortcuts: Any,
) -> TuningResult:
    """Tune one controller for all subsystems of a switching plant.

    Parameters
    ----------
    plants : sequence of models
        Subsystems ``G_1..G_L``.
    family : {"pi", "pid", "fpi", "fpd", "npid", "fpid"}, Family or callable
        Controller family (the paper's Table I, and the PI ``K_p + K_i/s``) or
        ``callable(*params) -> controller`` (then ``bounds`` is required).
    specs : sequence of Spec, optional
        Specifications; if omitted they are built from the shortcuts.  The
        quadratic-stability condition is part of the shortcut set; with explicit
        ``specs`` add :class:`~frachybrid.design.specs.QuadraticStability` yourself.
    bounds : sequence of (low, high), optional
        Parameter bounds (defaults per family: gains in [1e-3, 10], orders in [0.05, 1.95]).
    x0 : sequence of float, optional
        An extra starting point (added to the Sobol starts).
    objective : int or str
        Index or name of the spec used as the objective (default: the first).
    seed : int
        Seed of the scrambled Sobol sequence (results are deterministic).
    n_starts : int
        Number of Sobol starting points.
    global_stage : bool
        Also run differential evolution on a penalty function and polish its result.
    tol : float
        Feasibility tolerance on the normalised constraint residuals.
    **shortcuts
        ``phase_margin`` (deg), ``crossover`` (rad/s), ``sensitivity=(M_dB, ω_s)``,
        ``noise=(N_dB, ω_t)``, ``flat_phase=True``, ``steady_state_error``,
        ``quadratic_margin`` (deg).

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.tune_switching(["4.39/(s+0.1746)", "4.45/(s+0.445)"], "fpi",
    ...                       phase_margin=80, crossover=0.8, n_starts=4)
    >>> r.feasible
    True
    """
    from scipy.stats import qmc

    t_start = time.perf_counter()
    gs = [as_ftf(g, f"plants[{i}]") for i, g in enumerate(models(plants, "plants", TuningError))]
    fam = _resolve_family(family, bounds)
    spec_list = _spec_list(specs, shortcuts)
    obj_idx = _objective_index(objective, spec_list)
    n_starts = integer(n_starts, "n_starts", TuningError, low=1)
    seed = integer(seed, "seed", TuningError, low=0)
    tol = real(tol, "tol", TuningError, low=0.0, low_open=True)
    global_stage = boolean(global_stage, "global_stage", TuningError)
    problem = _Problem(fam, gs, spec_list[obj_idx], [s for k, s in enumerate(spec_list) if k != obj_idx])
    starts = list(qmc.Sobol(len(problem.box.lo), scramble=True, seed=seed).random(n_starts))
    if x0 is not None:
        starts.insert(0, problem.box.to_unit(_start_point(x0, fam)))
    messages: list[str] = []
    candidates = [problem.local(u0, messages) for u0 in starts]
    successes = problem.successes
    if global_stage:
        candidates.append(problem.global_then_local(seed, messages))
    ranked = sorted(candidates, key=lambda u: problem.rank(u, tol))
    params = problem.box.to_params(ranked[0])
    K = fam.build(*params)
    table = spec_table([problem.obj_spec, *problem.cons, problem.stable_spec], K, gs)
    unmet = tuple(r.name for r in table if not r.passed)
    q = None if any(g.delay for g in gs) else quadratic_stability(gs, K)
    return TuningResult(
        controller=K,
        parameters=dict(zip(fam.parameters, (float(p) for p in params), strict=True)),
        table=table,
        quadratic=q,
        feasible=not unmet,
        unmet=unmet,
        diagnostics={
            "starts": len(starts),
            "local_successes": successes,
            "function_evaluations": problem.nfev,
            "messages": messages,
            "feasible_candidates": sum(problem.rank(c, tol)[0] == 0 for c in candidates),
        },
        elapsed=time.perf_counter() - t_start,
    )


def _spec_list(specs: Sequence[Spec] | None, shortcuts: dict[str, Any]) -> list[Spec]:
    """The specifications: given, or built from the shortcut keywords (not both), checked."""
    if specs is not None and (isinstance(specs, (str, bytes)) or not isinstance(specs, (list, tuple))):
        raise TuningError(f"specs: expected a list of Spec objects, got {type(specs).__name__} {show(specs)}")
    spec_list = list(specs) if specs is not None else _shortcut_specs(dict(shortcuts))
    if specs is not None and shortcuts:
        raise TuningError("give either specs or shortcut keywords, not both")
    if not spec_list:
        raise TuningError("no specifications given")
    check_specs(spec_list)
    return spec_list


def _objective_index(objective: int | str, spec_list: list[Spec]) -> int:
    """Index of the objective spec, by name or position."""
    if isinstance(objective, str):
        names = [s.name for s in spec_list]
        if objective not in names:
            raise TuningError(f"objective {objective!r} is not among the specs {names}")
        return names.index(objective)
    obj_idx = integer(objective, "objective", TuningError)
    if not 0 <= obj_idx < len(spec_list):
        raise TuningError(f"objective index {objective!r} out of range for {len(spec_list)} specs")
    return obj_idx


@dataclass(frozen=True)
class _UnitBox:
    """Normalised coordinates ``u`` in ``[0, 1]`` for the parameter bounds; logarithmic for positive
    ranges wider than 50x."""

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]

    @property
    def logs(self) -> NDArray[np.bool_]:
        return (self.lo > 0) & (self.hi / np.maximum(self.lo, 1e-300) > 50)

    def to_params(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        lo, hi, logs = self.lo, self.hi, self.logs
        u = np.clip(u, 0.0, 1.0)
        lin = lo + u * (hi - lo)
        lg = np.exp(
            np.log(np.where(logs, lo, 1.0))
            + u * (np.log(np.where(logs, hi, 1.0)) - np.log(np.where(logs, lo, 1.0)))
        )
        return np.where(logs, lg, lin)

    def to_unit(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        lo, hi, logs = self.lo, self.hi, self.logs
        lin = (p - lo) / (hi - lo)
        lg = (np.log(np.maximum(p, 1e-300)) - np.log(np.where(logs, lo, 1.0))) / (
            np.log(np.where(logs, hi, 1.0)) - np.log(np.where(logs, lo, 1.0)) + (~logs)
        )
        return np.where(logs, lg, lin)


class _Problem:
    """The constrained problem in unit coordinates: objective, constraint residuals (cached per
    point), local and global searches, and the ranking of their results."""

    def __init__(self, fam: Family, gs: list[FractionalTransferFunction], obj_spec: Spec, cons: list[Spec]):
        self.fam, self.gs, self.obj_spec, self.cons = fam, gs, obj_spec, cons
        self.box = _UnitBox(np.array([b[0] for b in fam.bounds]), np.array([b[1] for b in fam.bounds]))
        self.cache: dict[bytes, tuple[float, NDArray[np.float64], NDArray[np.float64]]] = {}
        self.nfev = 0
        self.successes = 0
        self.stable_spec = ClosedLoopStable()
        self.constraints: list[dict[str, Any]] = []
        if any(s.kind == "ineq" for s in cons):
            self.constraints.append({"type": "ineq", "fun": lambda u: self.evaluate(u)[1]})
        if any(s.kind == "eq" for s in cons):
            self.constraints.append({"type": "eq", "fun": lambda u: self.evaluate(u)[2]})

    def evaluate(self, u: NDArray[np.float64]) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        """``(objective, normalised inequality residuals, equality residuals)`` at ``u``."""
        key = np.asarray(u, dtype=float).tobytes()
        if key in self.cache:
            return self.cache[key]
        self.nfev += 1
        cons = self.cons
        try:
            K = self.fam.build(*self.box.to_params(np.asarray(u, dtype=float)))
            ov = self.obj_spec.measure(K, self.gs)
            vals = [s.measure(K, self.gs) for s in cons]
            f = self.obj_spec.objective(ov)
            ineq = np.array(
                [v.residual / s.scale for v, s in zip(vals, cons, strict=True) if s.kind == "ineq"]
            )
            eq = np.array([v.residual / s.scale for v, s in zip(vals, cons, strict=True) if s.kind == "eq"])
            finite = math.isfinite(f) and bool(np.all(np.isfinite(ineq)) and np.all(np.isfinite(eq)))
        except (FrachybridError, ValueError, ZeroDivisionError, FloatingPointError, OverflowError):
            # a parameter point where a spec is undefined (e.g. a controller out of its family's domain)
            finite = False
        if not finite:
            f, ineq, eq = (
                1e6,
                -1e3 * np.ones(sum(s.kind == "ineq" for s in cons)),
                1e3 * np.ones(sum(s.kind == "eq" for s in cons)),
            )
        out = (float(f), ineq, eq)
        self.cache[key] = out
        return out

    def violation(self, u: NDArray[np.float64]) -> float:
        _, ineq, eq = self.evaluate(u)
        return float(np.sum(np.maximum(0.0, -ineq)) + np.sum(np.abs(eq)))

    def _slsqp(self, u0: NDArray[np.float64]) -> Any:
        from scipy.optimize import minimize

        return minimize(
            lambda u: self.evaluate(u)[0],
            u0,
            method="SLSQP",
            bounds=[(0.0, 1.0)] * len(self.box.lo),
            constraints=self.constraints,
            options={"maxiter": 100, "ftol": 1e-10},
        )

    def local(self, u0: NDArray[np.float64], messages: list[str]) -> NDArray[np.float64]:
        """SLSQP from ``u0``; its end point (inside the box)."""
        res = self._slsqp(u0)
        self.successes += bool(res.success)
        messages.append(str(res.message))
        return np.clip(res.x, 0.0, 1.0)

    def global_then_local(self, seed: int, messages: list[str]) -> NDArray[np.float64]:
        """Differential evolution on a penalty function, polished by SLSQP."""
        from scipy.optimize import differential_evolution

        def penalty(u: NDArray[np.float64]) -> float:
            return self.evaluate(u)[0] + 1e3 * self.violation(u)

        de = differential_evolution(
            penalty, [(0.0, 1.0)] * len(self.box.lo), seed=seed, maxiter=60, tol=1e-8, polish=False
        )
        res = self._slsqp(de.x)
        messages.append("global: " + str(res.message))
        return np.clip(res.x, 0.0, 1.0)

    def rank(self, u: NDArray[np.float64], tol: float) -> tuple[int, float, float]:
        """Feasible first (within ``tol`` and closed-loop stable on every plant), then by objective;
        infeasible ones by their violation."""
        K = self.fam.build(*self.box.to_params(u))
        unstable = self.stable_spec.measure(K, self.gs).achieved
        v = self.violation(u)
        feasible = v <= tol and unstable == 0
        return (0 if feasible else 1, self.evaluate(u)[0] if feasible else v + unstable, v)
