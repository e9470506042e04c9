"""The scenario file format: one loop and what to do with it, validated by pydantic v2.

A scenario is a TOML (or JSON) document with the sections ``plant``, ``controller``, ``signals``,
``simulation``, ``specs``, ``tuning`` and ``analyses`` (see ``docs/scenarios.md`` for one complete
example per section).  Every model here forbids unknown fields; :func:`frachybrid.scenario.load`
turns pydantic's errors into one line each, ``controller.alpha: 2.5 is outside (0, 2]``.

Names follow the library: ``omega`` in rad/s, ``alpha`` for orders, ``t_final`` and ``dt`` in
seconds, ``kp``/``ki``/``kd``/``lam``/``mu`` as in :func:`frachybrid.fpid`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

from frachybrid.discrete.methods import DISCRETIZATION_METHODS
from frachybrid.discrete.reset import DISCRETE_MEMORY
from frachybrid.hybrid.memory import MEMORY
from frachybrid.hybrid.zeno import ON_ZENO
from frachybrid.timesim.methods import METHODS

# The names a file may give are read from the registries where each kind is defined, so that a new
# memory policy, solver, Zeno rule or discretization method is registered once (issue 28); the
# type checker sees plain strings.
if TYPE_CHECKING:
    MemoryName = str
    MethodName = str
    OnZenoName = str
    DiscretizationName = str
    DiscreteMemoryName = str
else:
    MemoryName = Literal[tuple(MEMORY)]
    MethodName = Literal[tuple(METHODS)]
    OnZenoName = Literal[tuple(ON_ZENO)]
    DiscretizationName = Literal[tuple(DISCRETIZATION_METHODS)]
    DiscreteMemoryName = Literal[tuple(DISCRETE_MEMORY)]

__all__ = [
    "ANALYSES",
    "Analysis",
    "ControllerSpec",
    "PlantSpec",
    "Scenario",
    "SignalsSpec",
    "SimulationSpec",
    "SpecItem",
    "TuningSpec",
]


# ----------------------------------------------------------------------------- value checks
def _bad(message: str) -> PydanticCustomError:
    """A validation error whose message is the whole explanation (``value what was expected``)."""
    return PydanticCustomError("frachybrid", message)


def _show(v: Any) -> str:
    return repr(v) if isinstance(v, str) else f"{v:g}" if isinstance(v, float) else str(v)


def _finite(v: float) -> float:
    if not math.isfinite(v):
        raise _bad(f"{_show(v)} is not finite")
    return v


def _positive(v: float) -> float:
    _finite(v)
    if v <= 0:
        raise _bad(f"{_show(v)} is not positive (expected > 0)")
    return v


def _nonnegative(v: float) -> float:
    _finite(v)
    if v < 0:
        raise _bad(f"{_show(v)} is negative (expected >= 0)")
    return v


def _order(v: float) -> float:
    from frachybrid._checks import ORDER_RESOLUTION

    _finite(v)
    if not 0 < v <= 2:
        raise _bad(f"{_show(v)} is outside (0, 2]")
    if v < ORDER_RESOLUTION:
        raise _bad(
            f"{_show(v)} is below the exponent resolution {ORDER_RESOLUTION:g} (it would be rounded to 0)"
        )
    return v


def _fraction(v: float) -> float:
    _finite(v)
    if not 0 <= v <= 1:
        raise _bad(f"{_show(v)} is outside [0, 1]")
    return v


def _gamma(v: float) -> float:
    _finite(v)
    if not -1 < v <= 1:
        raise _bad(f"{_show(v)} is outside (-1, 1] (the partial reset x⁺ = γ x)")
    return v


def _model(v: str) -> str:
    from frachybrid.errors import FrachybridError
    from frachybrid.models.transfer import tf

    try:
        tf(v)
    except FrachybridError as exc:
        raise _bad(f"{_show(v)} is not a valid model: {str(exc).splitlines()[0]}") from None
    return v


Real = Annotated[float, AfterValidator(_finite)]
Positive = Annotated[float, AfterValidator(_positive)]
NonNegative = Annotated[float, AfterValidator(_nonnegative)]
Order = Annotated[float, AfterValidator(_order)]
Fraction = Annotated[float, AfterValidator(_fraction)]
ModelString = Annotated[str, AfterValidator(_model)]
Gamma = Annotated[float, AfterValidator(_gamma)]
Mode = Annotated[int, Field(ge=0)]


class _Base(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# ----------------------------------------------------------------------------- plant
class ScheduleRule(_Base):
    """Switch to ``modes[k]`` at ``times[k]`` (s)."""

    kind: Literal["schedule"]
    times: list[Real]
    modes: list[Mode]
    initial_mode: Mode = 0

    @model_validator(mode="after")
    def _same_length(self) -> ScheduleRule:
        if len(self.times) != len(self.modes):
            raise _bad(f"times and modes need the same length, got {len(self.times)} and {len(self.modes)}")
        return self


class RandomRule(_Base):
    """Seeded random switching: dwell ``min_dwell + Exponential(mean_dwell)`` seconds."""

    kind: Literal["random"]
    mean_dwell: Positive
    min_dwell: NonNegative = 0.0
    seed: Annotated[int, Field(ge=0)] = 0
    initial_mode: Mode = 0


class SignalRuleSpec(_Base):
    """Two modes chosen by a loop signal with hysteresis.

    In ``above_mode`` the loop goes to ``below_mode`` when ``signal < threshold - hysteresis``;
    in ``below_mode`` it goes back when ``signal > threshold + hysteresis`` (the vehicle's
    throttle/brake logic with ``signal = "u"``).
    """

    kind: Literal["signal"]
    signal: Literal["u", "e", "y", "r"] = "u"
    threshold: Real = 0.0
    hysteresis: NonNegative = 0.0
    above_mode: Mode = 0
    below_mode: Mode = 1
    min_dwell: NonNegative = 0.0
    initial_mode: Mode = 0


Rule = Annotated[ScheduleRule | RandomRule | SignalRuleSpec, Field(discriminator="kind")]


class PlantSpec(_Base):
    """A model string, integer-order polynomial coefficients, or switched subsystems with a rule."""

    model: ModelString | None = None
    num: Annotated[list[Real], Field(min_length=1)] | None = None
    den: Annotated[list[Real], Field(min_length=1)] | None = None
    subsystems: list[ModelString] | None = None
    rule: Rule | None = None

    @model_validator(mode="after")
    def _one_form(self) -> PlantSpec:
        forms = [
            self.model is not None,
            self.num is not None or self.den is not None,
            self.subsystems is not None,
        ]
        if sum(forms) != 1:
            raise _bad("give exactly one of: model, num and den, subsystems")
        if (self.num is None) != (self.den is None):
            raise _bad("num and den go together")
        if self.subsystems is not None:
            if len(self.subsystems) < 1:
                raise _bad("subsystems: at least one model")
            if self.rule is None and len(self.subsystems) > 1:
                raise _bad("switched subsystems need a rule (schedule, random or signal)")
        elif self.rule is not None:
            raise _bad("rule is only for switched subsystems")
        return self

    @property
    def models(self) -> list[str]:
        """The subsystems as strings (one for an unswitched plant)."""
        if self.subsystems is not None:
            return list(self.subsystems)
        if self.model is not None:
            return [self.model]
        from frachybrid.models.transfer import tf

        return [str(tf(self.num, self.den))]


# ----------------------------------------------------------------------------- controller
class ZeroCrossingSpec(_Base):
    """Reset when the error crosses zero."""

    kind: Literal["zero_crossing"]
    direction: Literal["either", "rising", "falling"] = "either"


class PeriodicSpec(_Base):
    """Reset every ``period`` seconds (first at ``offset + period``)."""

    kind: Literal["periodic"]
    period: Positive
    offset: Real = 0.0


class InstantsSpec(_Base):
    """Reset at the given instants (s)."""

    kind: Literal["instants"]
    times: list[Real] = Field(min_length=1)


Condition = Annotated[ZeroCrossingSpec | PeriodicSpec | InstantsSpec, Field(discriminator="kind")]


class ToZeroSpec(_Base):
    """Reset the reset states to zero."""

    kind: Literal["zero"]


class ToValueSpec(_Base):
    """Reset so that the reset part of ``u`` equals ``gain · r`` (eq. (resetnonzero))."""

    kind: Literal["value"]
    gain: Real


class VariableSpec(_Base):
    """Reset so that ``u = gain · r`` right after the reset (eq. (fracresetnonzero))."""

    kind: Literal["variable"]
    gain: Real


class StateFeedbackSpec(_Base):
    """Zheng et al.: ``x⁺ = E · x_p + G r`` with ``x_p`` in output coordinates (eq. (rcimp))."""

    kind: Literal["state_feedback"]
    E: list[Real] = Field(min_length=1)
    G: Real


ResetMapSpec = Annotated[
    ToZeroSpec | ToValueSpec | VariableSpec | StateFeedbackSpec, Field(discriminator="kind")
]

_ZERO_CROSSING = ZeroCrossingSpec(kind="zero_crossing")
_TO_ZERO = ToZeroSpec(kind="zero")


class PIDSpec(_Base):
    """``K_p + K_i/s + K_d s``."""

    kind: Literal["pid"]
    kp: Real
    ki: Real = 0.0
    kd: Real = 0.0


class FPISpec(_Base):
    """``K_p + K_i/s^λ``."""

    kind: Literal["fpi"]
    kp: Real
    ki: Real
    lam: Order


class FPDSpec(_Base):
    """``K_p + K_d s^μ``."""

    kind: Literal["fpd"]
    kp: Real
    kd: Real
    mu: Order


class NPIDSpec(_Base):
    """PID with derivative filter ``n``."""

    kind: Literal["npid"]
    kp: Real
    ki: Real
    kd: Real
    n: Positive


class FPIDSpec(_Base):
    """``K_p + K_i/s^λ + K_d s^μ``."""

    kind: Literal["fpid"]
    kp: Real
    ki: Real
    kd: Real
    lam: Order
    mu: Order


class ModelControllerSpec(_Base):
    """Any linear fractional controller as a model string."""

    kind: Literal["model"]
    model: ModelString


class _Shaped(_Base):
    """``shaping``: a proper filter ``C_s`` in the reset trigger (reset at zero crossings of
    ``C_s e``, :meth:`frachybrid.ResetController.with_shaping`)."""

    shaping: ModelString | None = None

    @model_validator(mode="after")
    def _shaped_zero_crossing(self) -> _Shaped:
        cond = getattr(self, "condition", None)
        if self.shaping is not None and cond is not None and cond.kind != "zero_crossing":
            raise _bad(f"shaping needs a zero_crossing condition (it shapes that trigger), got {cond.kind!r}")
        if self.shaping is not None:
            from frachybrid.errors import ModelError
            from frachybrid.hybrid.reset_controllers import shaping_filter

            try:
                shaping_filter(self.shaping)
            except ModelError as exc:
                raise _bad(f"{_show(self.shaping)}: {exc}") from None
        return self


class CleggSpec(_Shaped):
    """Clegg integrator CI (alpha = 1) or CI^α, ``u = ki x``, reset to zero."""

    kind: Literal["clegg"]
    ki: Real = 1.0
    alpha: Order = 1.0
    condition: Condition = _ZERO_CROSSING


class PICISpec(_Shaped):
    """PI^α + CI^α with ``P_reset`` (the paper's eq. (controlFPICI)); ``p_reset = 1`` is the PCI^α."""

    kind: Literal["pi_ci"]
    kp: Real
    ti: Positive
    p_reset: Fraction
    alpha: Order = 1.0
    condition: Condition = _ZERO_CROSSING


class ResetPISpec(_Shaped):
    """Reset PI ``u = k_p e + k_i x`` (``k_i = k_p/τ_i``), ``D^α x = e``, with any condition and map.

    Give ``ti`` (s) or ``ki``.  ``feedforward`` adds ``K r`` to ``u`` at all times.
    """

    kind: Literal["reset_pi"]
    kp: Real
    ti: Positive | None = None
    ki: Real | None = None
    alpha: Order = 1.0
    condition: Condition = _ZERO_CROSSING
    reset: ResetMapSpec = _TO_ZERO
    feedforward: Real = 0.0
    name: str = "reset PI"

    @model_validator(mode="after")
    def _ti_or_ki(self) -> ResetPISpec:
        if (self.ti is None) == (self.ki is None):
            raise _bad("give exactly one of ti (s) and ki")
        if self.ki is not None and self.kp == 0:
            raise _bad("ki with kp = 0: give the integral gain through a 'reset' controller")
        if self.ki is not None and (self.ki == 0 or not self.kp / self.ki > 0):
            raise _bad(
                f"ki = {_show(self.ki)} with kp = {_show(self.kp)}: the integral time kp/ki is not > 0"
            )
        return self


class ResetSpec(_Shaped):
    """A general reset controller in state space: ``D^α x = A_r x + B_r e``, ``u = C_r x + D_r e``."""

    kind: Literal["reset"]
    A_r: list[list[Real]]
    B_r: list[Real]
    C_r: list[Real]
    D_r: Real = 0.0
    alpha: Order | list[Order] = 1.0
    A_R: list[list[Real]] | None = None
    B_R: list[Real] | None = None
    condition: Condition = _ZERO_CROSSING
    reset: ResetMapSpec = _TO_ZERO
    feedforward: Real = 0.0
    name: str = "reset controller"

    @model_validator(mode="after")
    def _shapes(self) -> ResetSpec:
        n = len(self.A_r)
        for field, rows in (("A_r", self.A_r), ("A_R", self.A_R)):
            if rows is not None and (len(rows) != n or any(len(r) != n for r in rows)):
                shape = f"{len(rows)} rows of lengths {[len(r) for r in rows]}"
                raise _bad(f"{field} must be {n} x {n} (A_r has {n} rows), got {shape}")
        for field, vec in (("B_r", self.B_r), ("C_r", self.C_r), ("B_R", self.B_R)):
            if vec is not None and len(vec) != n:
                raise _bad(f"{field} needs {n} entries (A_r is {n} x {n}), got {len(vec)}")
        if isinstance(self.alpha, list) and len(self.alpha) != n:
            raise _bad(f"alpha needs {n} orders (one per state of A_r), got {len(self.alpha)}")
        return self


class ForeSpec(_Shaped):
    """First-order reset element (:func:`frachybrid.fore`): base ``k/((s/ω_r)^α + 1)``, ``x⁺ = γ x``."""

    kind: Literal["fore"]
    omega_r: Positive
    gamma: Gamma = 0.0
    k: Real = 1.0
    alpha: Order = 1.0


class SoreSpec(_Shaped):
    """Second-order reset element (:func:`frachybrid.sore`): base ``k/(s²/ω_r² + 2ζ s/ω_r + 1)``."""

    kind: Literal["sore"]
    omega_r: Positive
    zeta: Positive
    gamma: Gamma = 0.0
    k: Real = 1.0


class CgLpSpec(_Shaped):
    """CgLp (:func:`frachybrid.cglp`): a GFORE at ``ω_r`` and the lead ``(s/ω_r + 1)/(s/ω_f + 1)``."""

    kind: Literal["cglp"]
    omega_r: Positive
    omega_f: Positive
    gamma: Gamma
    k: Real = 1.0
    alpha: Order = 1.0

    @model_validator(mode="after")
    def _corners(self) -> CgLpSpec:
        if self.omega_f <= self.omega_r:
            raise _bad(f"omega_f = {_show(self.omega_f)} must exceed omega_r = {_show(self.omega_r)}")
        return self


class PICgLpSpec(_Shaped):
    """PI+CgLp (:func:`frachybrid.pi_cglp`): the CgLp followed by ``k_p (1 + ω_i/s)``."""

    kind: Literal["pi_cglp"]
    kp: Real
    omega_i: Positive
    omega_r: Positive
    omega_f: Positive
    gamma: Gamma
    alpha: Order = 1.0

    @model_validator(mode="after")
    def _corners(self) -> PICgLpSpec:
        if self.omega_f <= self.omega_r:
            raise _bad(f"omega_f = {_show(self.omega_f)} must exceed omega_r = {_show(self.omega_r)}")
        return self


ControllerSpec = Annotated[
    PIDSpec
    | FPISpec
    | FPDSpec
    | NPIDSpec
    | FPIDSpec
    | ModelControllerSpec
    | CleggSpec
    | PICISpec
    | ResetPISpec
    | ResetSpec
    | ForeSpec
    | SoreSpec
    | CgLpSpec
    | PICgLpSpec,
    Field(discriminator="kind"),
]

FAMILY_KINDS = ("pid", "fpi", "fpd", "npid", "fpid")
#: Families ``[tuning] family`` may name: the controller families and the PI (tuned as a ``pid``
#: controller with ``kd = 0``).
TUNING_FAMILIES = ("pi", *FAMILY_KINDS)
RESET_KINDS = ("clegg", "pi_ci", "reset_pi", "reset", "fore", "sore", "cglp", "pi_cglp")


# ----------------------------------------------------------------------------- signals
class StepsSpec(_Base):
    """Piecewise constant: ``values[k]`` from ``times[k]`` (s) on."""

    times: list[Real] = Field(min_length=1)
    values: list[Real] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> StepsSpec:
        if len(self.times) != len(self.values):
            raise _bad(f"times and values need the same length, got {len(self.times)} and {len(self.values)}")
        if any(b <= a for a, b in zip(self.times[:-1], self.times[1:], strict=True)):
            raise _bad(f"times must increase, got {self.times}")
        return self


class NoiseSpec(_Base):
    """Gaussian white noise of standard deviation ``std``, held over ``sample_time`` (s), seeded."""

    std: NonNegative
    sample_time: Positive
    seed: Annotated[int, Field(ge=0)] = 0


class SignalsSpec(_Base):
    """Reference ``r`` (default a unit step), output disturbance ``d`` and measurement noise ``n``."""

    reference: Real | StepsSpec = 1.0
    disturbance: Real | StepsSpec = 0.0
    noise: Real | NoiseSpec = 0.0


# ----------------------------------------------------------------------------- simulation
class OustaloupSpec(_Base):
    """Band (rad/s) and order of the Oustaloup filters of ``memory = "oustaloup"``."""

    band: tuple[Positive, Positive]
    n: Annotated[int, Field(ge=1, le=40)] = 7

    @model_validator(mode="after")
    def _band(self) -> OustaloupSpec:
        if self.band[0] >= self.band[1]:
            raise _bad(f"band must be (low, high) with low < high, got {self.band}")
        return self


class SimulationSpec(_Base):
    """Settings of :func:`frachybrid.simulate` (seconds)."""

    t_final: Positive
    dt: Positive
    method: MethodName = "trapezoidal"
    memory: MemoryName | None = None
    oustaloup: OustaloupSpec | None = None
    min_dwell: NonNegative = 0.0
    max_events: Annotated[int, Field(ge=0)] = 10_000
    on_zeno: OnZenoName = "regularize"
    derivative_filter: Positive | None = None

    @model_validator(mode="after")
    def _grid(self) -> SimulationSpec:
        if self.dt > self.t_final:
            raise _bad(f"dt = {self.dt:g} s exceeds t_final = {self.t_final:g} s")
        if self.t_final / self.dt > 5e7:
            raise _bad(f"t_final/dt = {self.t_final / self.dt:.3g} steps exceeds 5e7")
        if self.memory == "oustaloup" and self.oustaloup is None:
            raise _bad('memory = "oustaloup" needs an [simulation.oustaloup] band')
        if self.oustaloup is not None and self.memory not in ("oustaloup", "reset-restart"):
            raise _bad(
                '[simulation.oustaloup] applies to memory = "oustaloup" or "reset-restart", '
                f"not {self.memory!r}"
            )
        return self


# ----------------------------------------------------------------------------- specs
class PhaseMarginItem(_Base):
    """Phase margin ``target`` (deg) at the crossover ``omega`` (rad/s), worst subsystem."""

    kind: Literal["phase_margin"]
    target: Real
    omega: Positive


class CrossoverItem(_Base):
    """Gain crossover at ``omega`` (rad/s): ``|K G(jω)| = 0 dB`` on the worst-phase subsystem."""

    kind: Literal["crossover"]
    omega: Positive


class SensitivityItem(_Base):
    """``|S(jω)| <= max_db`` for ``ω <= omega`` on every subsystem."""

    kind: Literal["sensitivity"]
    max_db: Real
    omega: Positive


class NoiseItem(_Base):
    """``|T(jω)| <= max_db`` for ``ω >= omega`` on every subsystem."""

    kind: Literal["noise"]
    max_db: Real
    omega: Positive


class FlatPhaseItem(_Base):
    """``d arg(K G)/dω = 0`` at ``omega`` (robustness to gain changes)."""

    kind: Literal["flat_phase"]
    omega: Positive


class SteadyStateItem(_Base):
    """Steady-state error at most ``max`` (an integral action gives 0)."""

    kind: Literal["steady_state_error"]
    max: NonNegative = 0.0


class QuadraticItem(_Base):
    """Quadratic stability: max phase difference below ``90 - margin_deg`` degrees."""

    kind: Literal["quadratic_stability"]
    margin_deg: NonNegative = 0.0


SpecItem = Annotated[
    PhaseMarginItem
    | CrossoverItem
    | SensitivityItem
    | NoiseItem
    | FlatPhaseItem
    | SteadyStateItem
    | QuadraticItem,
    Field(discriminator="kind"),
]


class TuningSpec(_Base):
    """Settings of :func:`frachybrid.tune_switching`; ``family`` defaults to the controller's kind."""

    family: Literal["pi", "pid", "fpi", "fpd", "npid", "fpid"] | None = None
    bounds: dict[str, tuple[Real, Real]] | None = None
    n_starts: Annotated[int, Field(ge=1, le=4096)] = 16
    seed: Annotated[int, Field(ge=0)] = 0
    objective: Annotated[int, Field(ge=0)] = 0


class DiscreteSpec(_Base):
    """A discrete-time implementation of the controller (``frachybrid export``, ``simulate --sampled``)."""

    #: within :data:`frachybrid.discrete.controller.TS_RANGE` (a test keeps the two equal)
    Ts: Annotated[Positive, Field(ge=1e-15, le=1e12)]
    method: DiscretizationName = "oustaloup-tustin"
    order: Annotated[int, Field(ge=1, le=100000)] | None = None
    memory: DiscreteMemoryName = "restart"
    #: ``(omega_low, omega_high)`` rad/s the discrete controller must follow ``K(jω)`` over.
    band: tuple[Positive, Positive] | None = None
    #: A diffusive memory's horizon (s) and quadrature tolerance (see frachybrid.discrete.diffusive).
    horizon: Positive | None = None
    tol: Annotated[float, Field(gt=0.0, le=0.1)] | None = None

    @model_validator(mode="after")
    def _diffusive(self) -> DiscreteSpec:
        if not self.memory.startswith("diffusive"):
            for key in ("horizon", "tol"):
                if getattr(self, key) is not None:
                    raise _bad(f"{key} applies to a diffusive memory, not memory = {self.memory!r}")
        if self.horizon is not None and self.horizon <= self.Ts:
            raise _bad(f"horizon = {self.horizon:g} s must exceed Ts = {self.Ts:g} s")
        return self


class UnitsSpec(_Base):
    """Units of the loop signals, for tables and axis labels (text only; nothing is converted)."""

    output: str = ""
    control: str = ""


Analysis = Literal[
    "margins", "stability", "quadratic_stability", "df_margins", "limit_cycle", "poincare", "closed_loop"
]
DEFAULT_ANALYSES: tuple[Analysis, ...] = ("margins", "stability", "quadratic_stability")
ANALYSES: tuple[str, ...] = (
    "margins",
    "stability",
    "quadratic_stability",
    "df_margins",
    "limit_cycle",
    "poincare",
)


class Scenario(_Base):
    """One loop and what to do with it.

    Examples
    --------
    >>> s = Scenario.model_validate({
    ...     "plant": {"model": "1/(s+1)"},
    ...     "controller": {"kind": "fpi", "kp": 1, "ki": 1, "lam": 0.5},
    ...     "simulation": {"t_final": 5, "dt": 0.01},
    ... })
    >>> s.controller.lam
    0.5
    """

    name: str = "scenario"
    description: str = ""
    units: UnitsSpec = UnitsSpec()
    plant: PlantSpec
    controller: ControllerSpec
    signals: SignalsSpec = SignalsSpec()
    simulation: SimulationSpec | None = None
    discrete: DiscreteSpec | None = None
    specs: list[SpecItem] = Field(default_factory=list)
    tuning: TuningSpec | None = None
    analyses: list[Analysis] = Field(default_factory=lambda: list(DEFAULT_ANALYSES))
