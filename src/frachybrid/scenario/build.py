"""From a validated :class:`~frachybrid.scenario.schema.Scenario` to frachybrid objects.

Pure functions: plants, the controller, signals, specs, the :class:`~frachybrid.Loop` and the
keyword arguments of :func:`~frachybrid.simulate` and :func:`~frachybrid.tune_switching`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frachybrid.errors import ModelError
from frachybrid.scenario import schema as sc

__all__ = [
    "build_controller",
    "build_discrete",
    "build_loop",
    "build_plants",
    "build_specs",
    "family_parameters",
    "simulate_kwargs",
]


def build_plants(p: sc.PlantSpec) -> list[Any]:
    """The subsystems as fractional transfer functions."""
    from frachybrid.models.transfer import tf

    if p.num is not None:  # polynomial coefficients, highest power first
        assert p.den is not None
        return [tf(_powers(p.num), _powers(p.den))]
    return [tf(m) for m in p.models]


def _powers(coefficients: list[float]) -> list[tuple[float, float]]:
    """``[c_n, ..., c_0]`` (highest power first) as the ``(coefficient, exponent)`` terms of ``tf``."""
    n = len(coefficients) - 1
    return [(float(c), float(n - i)) for i, c in enumerate(coefficients)]


def _rule(r: sc.ScheduleRule | sc.RandomRule | sc.SignalRuleSpec) -> Any:
    from frachybrid.hybrid.switching import RandomSwitching, Schedule, SignalRule

    if isinstance(r, sc.ScheduleRule):
        return Schedule(tuple(r.times), tuple(r.modes), r.initial_mode)
    if isinstance(r, sc.RandomRule):
        return RandomSwitching(r.mean_dwell, r.min_dwell, r.seed, r.initial_mode)
    lo, hi = r.threshold - r.hysteresis, r.threshold + r.hysteresis
    above, below, name = r.above_mode, r.below_mode, r.signal

    def decide(t: float, s: dict[str, float], mode: int) -> int:
        if mode == above:
            return below if s[name] < lo else above
        return above if s[name] > hi else below

    return SignalRule(decide, r.min_dwell, r.initial_mode)


def _condition(c: sc.ZeroCrossingSpec | sc.PeriodicSpec | sc.InstantsSpec) -> Any:
    from frachybrid.hybrid.reset_controllers import FixedInstants, ZeroCrossing

    if isinstance(c, sc.ZeroCrossingSpec):
        return ZeroCrossing(c.direction)
    if isinstance(c, sc.PeriodicSpec):
        return FixedInstants(c.period, c.offset)
    return FixedInstants(None, 0.0, tuple(c.times))


def _reset_map(m: Any, n_reset: int, c_r: float, D_r: float) -> Any:
    from frachybrid.hybrid.reset_controllers import StateFeedbackValue, ToValue, ToZero, VariableValue

    if isinstance(m, sc.ToZeroSpec):
        return ToZero()
    if c_r == 0:
        raise ModelError("controller.reset: a non-zero reset value needs a non-zero C_r on the reset states")
    if isinstance(m, sc.ToValueSpec):
        return ToValue(m.gain, n_reset, c_r)
    if isinstance(m, sc.VariableSpec):
        return VariableValue(m.gain, n_reset, c_r, D_r)
    return StateFeedbackValue(tuple(m.E), m.G)


def family_parameters(c: Any) -> dict[str, float]:
    """The parameters of a Table I family controller, in the family's order."""
    from frachybrid.design.tuning import FAMILIES

    return {name: float(getattr(c, name)) for name in FAMILIES[c.kind].parameters}


def build_controller(c: Any) -> Any:
    """The controller: a fractional transfer function or a :class:`~frachybrid.ResetController`
    (with its shaping filter when the file gives one)."""
    K = _build_controller(c)
    shaping = getattr(c, "shaping", None)
    return K if shaping is None else K.with_shaping(shaping)


def _build_controller(c: Any) -> Any:
    from frachybrid.hybrid import reset_controllers as rc
    from frachybrid.models import controllers as ctl
    from frachybrid.models.transfer import tf

    if c.kind in sc.FAMILY_KINDS:
        return getattr(ctl, c.kind)(*family_parameters(c).values())
    if isinstance(c, sc.ModelControllerSpec):
        return tf(c.model)
    if isinstance(c, sc.CleggSpec):
        return rc.clegg(c.ki, c.alpha, _condition(c.condition))
    if isinstance(c, sc.PICISpec):
        return rc.pi_ci(c.kp, c.ti, c.p_reset, c.alpha, _condition(c.condition))
    if isinstance(c, sc.ResetPISpec):
        # the schema checked ti > 0 or kp/ki > 0 (so ki != 0)
        ki = c.kp / c.ti if c.ti is not None else float(c.ki)  # type: ignore[arg-type]
        ti = c.ti if c.ti is not None else c.kp / ki
        return rc.reset_pi(
            c.kp,
            ti,
            c.alpha,
            _condition(c.condition),
            _reset_map(c.reset, 1, ki, c.kp),
            c.feedforward,
            c.name,
        )
    if isinstance(c, (sc.ForeSpec, sc.SoreSpec, sc.CgLpSpec, sc.PICgLpSpec)):
        from frachybrid.reset import elements

        return getattr(elements, c.kind)(**c.model_dump(exclude={"kind", "shaping"}))
    A = np.array(c.A_r, dtype=float)
    n = A.shape[0] if A.ndim == 2 else 0
    A_R = None if c.A_R is None else np.array(c.A_R, dtype=float)
    reset_rows = np.ones(n, bool) if A_R is None else np.any(np.eye(n) != A_R, axis=1)
    C = np.array(c.C_r, dtype=float)
    c_r = float(C[reset_rows][0]) if reset_rows.any() and C.size == n else 0.0
    rmap = _reset_map(c.reset, int(reset_rows.sum()), c_r, c.D_r)
    return rc.ResetController(
        A, c.B_r, c.C_r, c.D_r, c.alpha, _condition(c.condition), rmap, A_R, c.B_R, c.feedforward, c.name
    )


#: Most noise samples a scenario's measurement noise may draw (a stated budget; checked first).
MAX_NOISE_SAMPLES = 10_000_000


def _signal(v: Any, t_final: float | None) -> Any:
    if isinstance(v, sc.StepsSpec):
        return ("steps", v.times, v.values)
    if isinstance(v, sc.NoiseSpec):
        if t_final is None:
            raise ModelError("signals.noise: noise needs a [simulation] section (its t_final)")
        from frachybrid.hybrid.signals import PiecewiseConstant

        count = t_final / v.sample_time + 1.0
        if not count <= MAX_NOISE_SAMPLES:
            raise ModelError(
                f"signals.noise.sample_time: {v.sample_time:g} s over t_final = {t_final:g} s is "
                f"{count:.3g} noise samples, more than MAX_NOISE_SAMPLES = {MAX_NOISE_SAMPLES:.0e}"
            )
        n = int(np.ceil(t_final / v.sample_time)) + 1
        values = np.random.default_rng(v.seed).normal(0.0, v.std, n)
        return PiecewiseConstant(tuple((np.arange(n) * v.sample_time).tolist()), tuple(values.tolist()))
    return float(v)


def build_loop(s: sc.Scenario, controller: Any | None = None) -> Any:
    """The closed loop of the scenario (optionally with another controller)."""
    from frachybrid.hybrid.loop import Loop
    from frachybrid.hybrid.switching import SwitchedPlant

    plants = build_plants(s.plant)
    for i, g in enumerate(plants):
        if getattr(g, "delay", 0.0):
            field = "plant.model" if s.plant.model is not None else f"plant.subsystems[{i}]"
            raise ModelError(
                f"{field}: {g} has a delay of {g.delay:g} s, which the time-domain simulator cannot "
                "realise (a fractional state space holds no delay); give a Padé or Oustaloup "
                "approximation of it in the model (frachybrid.approximate(G, delay_order=n) gives one)"
            )
    plant = SwitchedPlant(plants, _rule(s.plant.rule)) if s.plant.rule is not None else plants[0]
    t_final = s.simulation.t_final if s.simulation is not None else None
    K = build_controller(s.controller) if controller is None else controller
    return Loop(
        plant,
        K,
        reference=_signal(s.signals.reference, t_final),
        disturbance=_signal(s.signals.disturbance, t_final),
        noise=_signal(s.signals.noise, t_final),
        derivative_filter=s.simulation.derivative_filter if s.simulation is not None else None,
    )


def build_discrete(s: sc.Scenario) -> Any:
    """The scenario's controller discretised as its ``[discrete]`` section says."""
    from frachybrid.discrete.controller import discretize
    from frachybrid.errors import ScenarioError

    d = s.discrete
    if d is None:
        raise ScenarioError(s.name, ["discrete: missing (a [discrete] section with Ts, the sampling period)"])
    K = build_controller(s.controller)
    band = None if d.band is None else (float(d.band[0]), float(d.band[1]))
    try:
        if s.controller.kind in sc.RESET_KINDS:
            extra = {k: getattr(d, k) for k in ("horizon", "tol") if getattr(d, k) is not None}
            return discretize(K, d.Ts, d.method, d.order, band=band, memory=d.memory, **extra)
        return discretize(K, d.Ts, d.method, d.order, band=band)
    except ModelError as exc:
        raise ScenarioError(s.name, [f"discrete: {exc}"]) from None


def simulate_kwargs(sim: sc.SimulationSpec) -> dict[str, Any]:
    """Keyword arguments of :func:`frachybrid.simulate`."""
    kw: dict[str, Any] = {
        "t_final": sim.t_final,
        "dt": sim.dt,
        "method": sim.method,
        "memory": sim.memory,
        "min_dwell": sim.min_dwell,
        "max_events": sim.max_events,
        "on_zeno": sim.on_zeno,
    }
    if sim.oustaloup is not None:
        kw["oustaloup"] = (sim.oustaloup.band[0], sim.oustaloup.band[1], sim.oustaloup.n)
    return kw


def build_specs(items: list[Any]) -> list[Any]:
    """The :mod:`frachybrid.design.specs` objects of the ``specs`` section, plus closed-loop stability."""
    from frachybrid.design import specs as ds

    out: list[Any] = []
    for it in items:
        if isinstance(it, sc.PhaseMarginItem):
            out.append(ds.PhaseMargin(it.target, it.omega))
        elif isinstance(it, sc.CrossoverItem):
            out.append(ds.GainCrossover(it.omega))
        elif isinstance(it, sc.SensitivityItem):
            out.append(ds.SensitivityBound(it.max_db, it.omega))
        elif isinstance(it, sc.NoiseItem):
            out.append(ds.NoiseRejection(it.max_db, it.omega))
        elif isinstance(it, sc.FlatPhaseItem):
            out.append(ds.FlatPhase(it.omega))
        elif isinstance(it, sc.SteadyStateItem):
            out.append(ds.SteadyStateError(it.max))
        else:
            out.append(ds.QuadraticStability(it.margin_deg))
    return out
