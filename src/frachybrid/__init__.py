"""frachybrid: fractional-order hybrid control.

Fractional transfer functions with exact frequency response, stability,
margins, Oustaloup approximations and the controller families of
HosseinNia, Tejado and Vinagre, "Hybrid Systems and Control With Fractional
Dynamics (II): Control".
"""

from frachybrid import paper
from frachybrid.approximation.oustaloup import (
    ZPKApproximation,
    approximate,
    approximation_error,
    oustaloup,
)
from frachybrid.design.quadratic import QuadraticStabilityReport, quadratic_stability
from frachybrid.design.specs import (
    ClosedLoopStable,
    FlatPhase,
    GainCrossover,
    NoiseRejection,
    PhaseMargin,
    QuadraticStability,
    SensitivityBound,
    SteadyStateError,
    spec_table,
)
from frachybrid.design.tuning import TuningResult, tune_switching
from frachybrid.discrete.controller import DiscreteController, discretize
from frachybrid.discrete.reset import DiscreteResetController
from frachybrid.errors import (
    AnalysisError,
    DiscretizationWarning,
    DivergenceWarning,
    FrachybridError,
    FrachybridWarning,
    ModelError,
    ParseError,
    ReportError,
    ScenarioError,
    SolverError,
    SpecUndefinedError,
    SweepWarning,
    TuningError,
    ZenoError,
    ZenoWarning,
)
from frachybrid.frequency.margins import Margins, gain_crossovers, margins
from frachybrid.frequency.peaks import Peak, closed_loop_peak, peak_gain
from frachybrid.frequency.response import (
    BodeData,
    NyquistData,
    bode,
    complementary_sensitivity,
    nyquist,
    sensitivity,
)
from frachybrid.frequency.stability import (
    ClosedLoopStability,
    StabilityReport,
    closed_loop_stability,
    stability,
)
from frachybrid.hybrid.events import BecomesTrue, Crossing, EventContext, EventSource, Outcome
from frachybrid.hybrid.loop import Loop, LoopMatrices
from frachybrid.hybrid.memory import Keep, MemoryPolicy, OustaloupMemory, ResetRestart, Restart
from frachybrid.hybrid.reset_controllers import (
    CallableValue,
    FixedInstants,
    PredicateReset,
    ResetCondition,
    ResetContext,
    ResetController,
    ResetMap,
    StateFeedbackValue,
    ToValue,
    ToZero,
    VariableValue,
    ZeroCrossing,
    clegg,
    pi_ci,
    reset_pi,
)
from frachybrid.hybrid.result import Event, SimulationResult, Zeno
from frachybrid.hybrid.simulate import simulate
from frachybrid.hybrid.switching import RandomSwitching, Schedule, SignalRule, SwitchedPlant, SwitchingRule
from frachybrid.metrics import LimitCycle, StepMetrics, step_metrics
from frachybrid.models.controllers import fpd, fpi, fpid, npid, pid
from frachybrid.models.parser import parse
from frachybrid.models.statespace import FractionalStateSpace, realize
from frachybrid.models.transfer import FractionalTransferFunction, tf
from frachybrid.reset.describing import cialpha_df, clegg_df, describing_function
from frachybrid.reset.hbeta import HBetaResult, hbeta_condition
from frachybrid.reset.limitcycle import PoincareCycle, harmonic_balance, poincare_limit_cycle
from frachybrid.sweeps.core import SweepResult, sweep
from frachybrid.timesim.api import TimeResponse, impulse, lsim, solve_fde, step
from frachybrid.timesim.methods import GrunwaldLetnikov, ProductTrapezoidal

__version__ = "0.1.0"

__all__ = [
    "AnalysisError",
    "BecomesTrue",
    "BodeData",
    "CallableValue",
    "ClosedLoopStability",
    "ClosedLoopStable",
    "Crossing",
    "DiscreteController",
    "DiscreteResetController",
    "DiscretizationWarning",
    "DivergenceWarning",
    "Event",
    "EventContext",
    "EventSource",
    "FixedInstants",
    "FlatPhase",
    "FrachybridError",
    "FrachybridWarning",
    "FractionalStateSpace",
    "FractionalTransferFunction",
    "GainCrossover",
    "GrunwaldLetnikov",
    "HBetaResult",
    "Keep",
    "LimitCycle",
    "Loop",
    "LoopMatrices",
    "Margins",
    "MemoryPolicy",
    "ModelError",
    "NoiseRejection",
    "NyquistData",
    "OustaloupMemory",
    "Outcome",
    "ParseError",
    "Peak",
    "PhaseMargin",
    "PoincareCycle",
    "PredicateReset",
    "ProductTrapezoidal",
    "QuadraticStability",
    "QuadraticStabilityReport",
    "RandomSwitching",
    "ReportError",
    "ResetCondition",
    "ResetContext",
    "ResetController",
    "ResetMap",
    "ResetRestart",
    "Restart",
    "ScenarioError",
    "Schedule",
    "SensitivityBound",
    "SignalRule",
    "SimulationResult",
    "SolverError",
    "SpecUndefinedError",
    "StabilityReport",
    "StateFeedbackValue",
    "SteadyStateError",
    "StepMetrics",
    "SweepResult",
    "SweepWarning",
    "SwitchedPlant",
    "SwitchingRule",
    "TimeResponse",
    "ToValue",
    "ToZero",
    "TuningError",
    "TuningResult",
    "VariableValue",
    "ZPKApproximation",
    "Zeno",
    "ZenoError",
    "ZenoWarning",
    "ZeroCrossing",
    "__version__",
    "approximate",
    "approximation_error",
    "bode",
    "cialpha_df",
    "clegg",
    "clegg_df",
    "closed_loop_peak",
    "closed_loop_stability",
    "complementary_sensitivity",
    "describing_function",
    "discretize",
    "fpd",
    "fpi",
    "fpid",
    "gain_crossovers",
    "harmonic_balance",
    "hbeta_condition",
    "impulse",
    "lsim",
    "margins",
    "npid",
    "nyquist",
    "oustaloup",
    "paper",
    "parse",
    "peak_gain",
    "pi_ci",
    "pid",
    "poincare_limit_cycle",
    "quadratic_stability",
    "realize",
    "reset_pi",
    "sensitivity",
    "simulate",
    "solve_fde",
    "spec_table",
    "stability",
    "step",
    "step_metrics",
    "sweep",
    "tf",
    "tune_switching",
]
