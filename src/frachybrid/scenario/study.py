"""A scenario's (or a loop's) built models and the analyses every front end shows of them,
computed once.

The CLI, the scenario report, sweeps and the app all need the same things: the plants and the
controller, whether the controller resets, the margins of each subsystem, the spec table, the
quadratic-stability verdict, the limit cycles and the simulated response.  :class:`Study` builds
each once (on first use) and returns it as a typed result that carries its objects, the rows the
front ends print and ``to_dict()`` (what ``results.json`` and ``--json`` hold).

>>> from frachybrid import scenario
>>> st = Study(scenario.load("vehicle-fpi"))
>>> st.is_reset, len(st.plants), round(st.margins().worst.phase_margin, 2)
(False, 2, 80.69)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from frachybrid.errors import ModelError
from frachybrid.scenario import build
from frachybrid.scenario import schema as sc
from frachybrid.scenario.analyses import ANALYSES, SKIPS, Analysis, one_line

__all__ = [
    "LimitCycleReport",
    "MarginsReport",
    "QuadraticVerdict",
    "SimulationReport",
    "SpecReport",
    "Study",
    "margins_row",
    "spec_status",
]


def margins_row(m: Any) -> dict[str, float]:
    """A :class:`~frachybrid.Margins` as the row every front end prints.

    Parameters
    ----------
    m : Margins

    Examples
    --------
    >>> import frachybrid as fh
    >>> sorted(margins_row(fh.margins("2/(s+1)^2")))
    ['gain_crossover', 'gain_margin_db', 'phase_crossover', 'phase_margin_deg']
    """
    return {
        "gain_crossover": m.gain_crossover,
        "phase_margin_deg": m.phase_margin,
        "phase_crossover": m.phase_crossover,
        "gain_margin_db": m.gain_margin,
    }


def spec_status(v: Any) -> str:
    """``"pass"``, ``"FAIL"`` or ``"undefined"`` for a :class:`~frachybrid.design.specs.SpecValue`.

    Parameters
    ----------
    v : SpecValue

    Examples
    --------
    >>> import frachybrid as fh
    >>> (v,) = fh.spec_table([fh.PhaseMargin(45, 1.0)], fh.pid(1.6, 18.5), ["4.39/(s+0.1746)"])
    >>> spec_status(v)
    'FAIL'
    """
    return "pass" if v.passed else ("undefined" if not v.defined else "FAIL")


@dataclass(frozen=True)
class MarginsReport:
    """:func:`frachybrid.margins` of the open loop on each subsystem.

    Attributes
    ----------
    per_subsystem : tuple of Margins
        In the order of the plants.
    """

    per_subsystem: tuple[Any, ...]

    @property
    def worst(self) -> Any:
        """The subsystem margins with the smallest phase margin (degrees)."""
        return min(self.per_subsystem, key=lambda m: m.phase_margin)

    def rows(self) -> list[dict[str, Any]]:
        """One :func:`margins_row` per subsystem, with its index."""
        return [{"subsystem": i, **margins_row(m)} for i, m in enumerate(self.per_subsystem)]

    def to_dict(self) -> dict[str, Any]:
        """The rows, and the index of the worst subsystem."""
        return {"subsystems": self.rows(), "worst": self.per_subsystem.index(self.worst)}


@dataclass(frozen=True)
class SpecReport:
    """The specs evaluated on the controller over every subsystem.

    Attributes
    ----------
    values : tuple of SpecValue
        One per spec, in the scenario's order.
    """

    values: tuple[Any, ...]

    @property
    def all_pass(self) -> bool:
        """Whether every spec passes (True for no specs)."""
        return all(v.passed for v in self.values)

    def rows(self) -> list[dict[str, Any]]:
        """The spec table's rows: spec, target, achieved, unit, status, note."""
        return [
            {
                "spec": v.name,
                "target": v.target,
                "achieved": v.achieved,
                "unit": v.unit,
                "status": spec_status(v),
                "note": v.note,
            }
            for v in self.values
        ]

    def to_dict(self) -> dict[str, Any]:
        """Each spec's :meth:`~frachybrid.design.specs.SpecValue.to_dict`, and whether all pass."""
        return {"specs": [v.to_dict() for v in self.values], "all_pass": self.all_pass}


@dataclass(frozen=True)
class QuadraticVerdict:
    """Quadratic stability of the switched loop (:func:`frachybrid.quadratic_stability`).

    With one subsystem there is no pair to compare: the condition holds trivially and the verdict
    is that subsystem's closed-loop stability.  Delayed subsystems are skipped (``skipped``).

    Attributes
    ----------
    stable : bool or None
        The verdict (None when skipped).
    max_phase_difference_deg : float
        The largest ``|arg c_i(jω) - arg c_j(jω)|`` over pairs and frequencies (degrees).
    at_omega : float
        Where it is largest (rad/s; NaN for one subsystem).
    pair : tuple of int
        The pair where it is largest (empty for one subsystem).
    note : str
        How the verdict was reached when not from a pair.
    skipped : str or None
        Why the test does not apply.
    report : QuadraticStabilityReport or None
        The full report (two or more subsystems).
    """

    stable: bool | None
    max_phase_difference_deg: float = math.nan
    at_omega: float = math.nan
    pair: tuple[int, ...] = ()
    note: str = ""
    skipped: str | None = None
    report: Any = field(default=None, repr=False)

    #: The bound on the phase difference (degrees).
    bound_deg = 90.0

    def to_dict(self) -> dict[str, Any]:
        """The verdict as ``results.json`` holds it."""
        if self.skipped is not None:
            return {"skipped": self.skipped}
        if not self.pair:
            return {
                "note": self.note,
                "max_phase_difference_deg": self.max_phase_difference_deg,
                "bound_deg": self.bound_deg,
                "quadratically_stable": self.stable,
            }
        return {
            "max_phase_difference_deg": self.max_phase_difference_deg,
            "at_omega": self.at_omega,
            "pair": list(self.pair),
            "bound_deg": self.bound_deg,
            "quadratically_stable": self.stable,
        }


@dataclass(frozen=True)
class LimitCycleReport:
    """Limit cycles of a reset loop: predicted by harmonic balance per subsystem (approximate) and
    found by the exact reset-to-reset (Poincaré) map from the simulation's last resets.

    Attributes
    ----------
    harmonic_balance : tuple of dict
        One record per subsystem (``skipped`` with the reason where the DF is not defined).
    poincare : dict
        The periodic orbit (``found``, ``period_s``, ``amplitude``, ...) or ``{"skipped": reason}``.
    """

    harmonic_balance: tuple[dict[str, Any], ...]
    poincare: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """Both analyses."""
        return {"harmonic_balance": [dict(r) for r in self.harmonic_balance], "poincare": dict(self.poincare)}


@dataclass(frozen=True)
class SimulationReport:
    """A simulated closed-loop response and its JSON summary.

    Attributes
    ----------
    result : HybridResult
        The run (``.plot()``, ``.to_pandas()``, ``.metrics()``).
    summary : dict
        Metrics, reset and switch times, Zeno, divergence, growth and the settings used.
    """

    result: Any = field(repr=False)
    summary: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The summary (numbers as floats, None for undefined values)."""
        return dict(self.summary)


@dataclass(frozen=True, init=False)
class Study:
    """A scenario, or a loop, with its models built and its analyses computed on first use.

    Parameters
    ----------
    scenario : Scenario, optional
        A validated scenario (plants, controller, specs, simulation, analyses).
    loop : Loop, optional
        A :class:`~frachybrid.Loop` instead (its plant's subsystems and controller; ``specs`` as
        design objects; no simulation settings, so :meth:`simulate` takes ``t_final`` and ``dt``).
    specs : sequence of Spec
        With ``loop``: the specs to evaluate.

    Examples
    --------
    >>> import frachybrid as fh
    >>> st = Study(loop=fh.Loop("4.39/(s+0.1746)", fh.pid(0.3, 0.2)), specs=[fh.PhaseMargin(60, 0.5)])
    >>> round(st.margins().worst.phase_margin, 3), st.quadratic().stable
    (72.078, True)
    """

    scenario: sc.Scenario | None
    loop: Any
    specs_given: tuple[Any, ...]
    _simulations: dict[bool, SimulationReport]

    def __init__(
        self, scenario: sc.Scenario | None = None, loop: Any = None, *, specs: Sequence[Any] = ()
    ) -> None:
        if (scenario is None) == (loop is None):
            raise ModelError("Study needs exactly one of scenario= and loop=")
        if scenario is not None and specs:
            raise ModelError("specs= is for a loop; a scenario's specs are its [[specs]] entries")
        if loop is not None and loop.sampled:
            raise ModelError(
                "Study of a sampled loop: give the continuous controller (the frequency analyses "
                "are of K(s)); simulate the sampled loop with frachybrid.simulate"
            )
        object.__setattr__(self, "scenario", scenario)
        object.__setattr__(self, "loop", loop)
        object.__setattr__(self, "specs_given", tuple(specs))
        object.__setattr__(self, "_simulations", {})

    @property
    def name(self) -> str:
        """The scenario's name (``"loop"`` for a loop)."""
        return self.scenario.name if self.scenario is not None else "loop"

    @cached_property
    def plants(self) -> list[Any]:
        """The subsystems, as fractional transfer functions."""
        if self.scenario is None:
            from frachybrid.models.transfer import as_ftf

            return [as_ftf(g, f"plant subsystem {k}") for k, g in enumerate(self.loop.plant.models)]
        return build.build_plants(self.scenario.plant)

    @cached_property
    def controller(self) -> Any:
        """The controller (linear or reset)."""
        if self.scenario is None:
            return self.loop.controller.model
        return build.build_controller(self.scenario.controller)

    @property
    def is_reset(self) -> bool:
        """Whether the controller resets (then it has no transfer function)."""
        if self.scenario is None:
            return bool(self.loop.controller.reset is not None)
        return self.scenario.controller.kind in sc.RESET_KINDS

    @cached_property
    def _margins(self) -> MarginsReport:
        from frachybrid.frequency.margins import margins

        return MarginsReport(tuple(margins(self.controller * g) for g in self.plants))

    def margins(self) -> MarginsReport:
        """:func:`frachybrid.margins` of the open loop on each subsystem (linear controllers)."""
        if self.is_reset:
            raise ModelError(f"{self.name}: {SKIPS['margins']}")
        return self._margins

    @cached_property
    def _specs(self) -> SpecReport:
        from frachybrid.design.specs import spec_table

        given = build.build_specs(self.scenario.specs) if self.scenario is not None else self.specs_given
        return SpecReport(tuple(spec_table(list(given), self.controller, self.plants)) if given else ())

    def specs(self) -> SpecReport:
        """The specs evaluated on the controller over every subsystem (linear controllers)."""
        if self.is_reset:
            raise ModelError(f"{self.name}: specs are evaluated on linear controllers")
        return self._specs

    @cached_property
    def _quadratic(self) -> QuadraticVerdict:
        from frachybrid.design.quadratic import quadratic_stability
        from frachybrid.frequency.stability import closed_loop_stability

        plants = self.plants
        if len(plants) < 2:
            one = closed_loop_stability(self.controller, plants[0])
            return QuadraticVerdict(
                one.is_stable, 0.0, note="one subsystem: no pair to compare, so the condition holds trivially"
            )
        if any(g.delay for g in plants):
            return QuadraticVerdict(
                None,
                skipped="delayed subsystems: the phase-difference test is for "
                "quasi-polynomials (approximate the delays first)",
            )
        q = quadratic_stability(plants, self.controller)
        worst = max(q.pairs, key=lambda p: p.max_deg)
        return QuadraticVerdict(
            q.is_quadratically_stable,
            q.max_phase_difference,
            worst.omega_at_max,
            (worst.i, worst.j),
            report=q,
        )

    def quadratic(self) -> QuadraticVerdict:
        """Quadratic stability of the switched loop (linear controllers)."""
        if self.is_reset:
            raise ModelError(f"{self.name}: quadratic stability is {SKIPS['quadratic_stability']}")
        return self._quadratic

    @cached_property
    def _harmonic_balance(self) -> tuple[dict[str, Any], ...]:
        from frachybrid.reset.limitcycle import harmonic_balance

        rows: list[dict[str, Any]] = []
        for i, g in enumerate(self.plants):
            try:
                hb = harmonic_balance(self.controller, g)
                rows.append({"subsystem": i, "method": "harmonic balance (approximate)", **hb})
            except Exception as exc:
                rows.append({"subsystem": i, "skipped": one_line(exc)})
        return tuple(rows)

    def harmonic_balance(self) -> tuple[dict[str, Any], ...]:
        """Limit cycles predicted by harmonic balance, one record per subsystem (reset controllers)."""
        if not self.is_reset:
            raise ModelError(f"{self.name}: {SKIPS['limit_cycle']}")
        return self._harmonic_balance

    def poincare(self) -> dict[str, Any]:
        """The exact Poincaré map's periodic orbit, or ``{"skipped": reason}`` (reset controllers)."""
        if not self.is_reset:
            raise ModelError(f"{self.name}: the Poincaré map is for reset controllers")
        return self._poincare

    def limit_cycle(self) -> LimitCycleReport:
        """Limit cycles by harmonic balance and by the exact Poincaré map (reset controllers)."""
        return LimitCycleReport(self.harmonic_balance(), self.poincare())

    @cached_property
    def _poincare(self) -> dict[str, Any]:
        """The exact reset-to-reset map's periodic orbit (integer-order loops with a constant
        reference), from the scenario's own simulation as the guess; skipped, with the reason,
        where it does not apply."""
        from frachybrid.errors import FrachybridError
        from frachybrid.reset.limitcycle import poincare_limit_cycle

        s = self.scenario
        if s is None or s.simulation is None:
            return {"skipped": "needs a [simulation] section (its run gives the starting guess)"}
        try:
            pc = poincare_limit_cycle(build.build_loop(s), t_final=s.simulation.t_final, dt=s.simulation.dt)
        except FrachybridError as exc:
            return {"skipped": one_line(exc)}
        if not pc.found:
            reason = "no fixed point of the one- or two-reset map near the run's last resets"
            return {"found": False, "reason": reason}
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

    def simulate(self, sampled: bool = False, **settings: Any) -> SimulationReport:
        """The closed-loop response (``sampled``: the controller's discrete implementation behind a
        zero-order hold, from the ``[discrete]`` section); each kind run once.  A loop's study
        takes :func:`frachybrid.simulate`'s ``t_final``, ``dt`` and options as ``settings``."""
        if self.scenario is None:
            from frachybrid.hybrid.simulate import simulate

            if sampled:
                raise ModelError(
                    "sampled=True is for a scenario's [discrete] section; a loop's study simulates "
                    "the loop as given (a Loop with a discrete controller is the sampled run)"
                )
            r = simulate(self.loop, **settings)
            return SimulationReport(r, clean(_summary(self.name, r, _run_settings(r, settings))))
        if settings:
            raise ModelError(f"{self.name}: a scenario's simulation settings are its [simulation] section")
        if sampled not in self._simulations:
            self._simulations[sampled] = _simulate_scenario(self.scenario, sampled)
        return self._simulations[sampled]

    def analyze(self) -> dict[str, Analysis]:
        """The scenario's ``analyses`` (a loop's study: margins, stability and quadratic stability,
        or for a reset controller df_margins, limit_cycle and closed_loop), in order."""
        if self.scenario is not None:
            names: Sequence[str] = self.scenario.analyses
        else:
            names = (
                ("df_margins", "limit_cycle", "closed_loop")
                if self.is_reset
                else ("margins", "stability", "quadratic_stability")
            )
        out: dict[str, Analysis] = {}
        for a in names:
            linear_only, analysis = ANALYSES[a]
            skip = SKIPS.get(a) if linear_only is not None and linear_only == self.is_reset else None
            out[a] = Analysis.skip(a, skip) if skip else analysis(self)
        return out


def clean(v: Any) -> Any:
    """JSON-ready: numpy scalars and arrays as Python numbers and lists, NaN and infinities as None,
    tuples as lists, anything else as its text.

    Parameters
    ----------
    v : any

    Examples
    --------
    >>> import numpy as np
    >>> clean({"a": np.float64(1.5), "b": (np.nan, 2), "c": np.arange(2)})
    {'a': 1.5, 'b': [None, 2], 'c': [0, 1]}
    """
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


def _run_settings(r: Any, given: dict[str, Any]) -> dict[str, Any]:
    """The settings a run was given, with the memory policy and method it used."""
    return {**given, **{k: r.settings[k] for k in ("memory", "method") if k in r.settings}}


def _summary(name: str, r: Any, settings: dict[str, Any]) -> dict[str, Any]:
    """A run's JSON summary: metrics, reset and switch times, Zeno, divergence, growth, settings."""
    m = r.metrics()
    metrics = {k: m[k] for k in m if k != "limit_cycle"}
    metrics["limit_cycle"] = dict(m["limit_cycle"])
    z, g = r.zeno, r.growth
    return {
        "scenario": name,
        "metrics": metrics,
        "reset_times": r.reset_times,
        "switch_times": r.switch_times,
        "events_truncated": r.events_truncated,
        "zeno": None if z is None else {"time": z.time, "kind": z.kind, "action": z.action, "count": z.count},
        "diverged": r.diverged,
        "growth": None
        if g is None
        else {
            "verdict": g.verdict,
            "ratio": g.ratio,
            "scale": g.scale,
            "closed_loop": g.closed_loop,
            "reason": g.reason,
        },
        "settings": settings,
    }


def _simulate_scenario(s: sc.Scenario, sampled: bool) -> SimulationReport:
    """:func:`frachybrid.simulate` on the scenario's loop, with its ``[simulation]`` settings."""
    from frachybrid.errors import ScenarioError
    from frachybrid.hybrid.simulate import simulate

    sim = s.simulation
    if sim is None:
        raise ScenarioError(s.name, ["simulation: missing (required to simulate: t_final and dt)"])
    kw = build.simulate_kwargs(sim)
    r = simulate(build.build_loop(s, build.build_discrete(s) if sampled else None), **kw)
    settings = _run_settings(r, kw)
    settings.update({"derivative_filter": sim.derivative_filter, "steps": round(sim.t_final / sim.dt)})
    if sampled and s.discrete is not None:
        settings["sampled"] = s.discrete.model_dump()
    return SimulationReport(r, clean(_summary(s.name, r, settings)))
