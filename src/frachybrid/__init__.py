"""frachybrid: fractional-order hybrid control.

Fractional transfer functions with exact frequency response, stability,
margins, Oustaloup approximations and the controller families of
HosseinNia, Tejado and Vinagre, "Hybrid Systems and Control With Fractional
Dynamics (II): Control".

The public names are loaded on first use (PEP 562): ``import frachybrid`` reads a table of
names, and the first ``frachybrid.simulate`` (or ``from frachybrid import simulate``) imports
the module that defines it.  ``python benchmarks/import_time.py`` measures both against
``import numpy``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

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

if TYPE_CHECKING:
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
    from frachybrid.hybrid.diffusive import Diffusive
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
    from frachybrid.hybrid.switching import (
        RandomSwitching,
        Schedule,
        SignalRule,
        SwitchedPlant,
        SwitchingRule,
    )
    from frachybrid.metrics import LimitCycle, StepMetrics, step_metrics
    from frachybrid.models.controllers import fpd, fpi, fpid, npid, pid
    from frachybrid.models.parser import parse
    from frachybrid.models.statespace import FractionalStateSpace, realize
    from frachybrid.models.transfer import FractionalTransferFunction, tf
    from frachybrid.reset.closedloop import LureLoop, PseudoSensitivity, pseudo_sensitivity
    from frachybrid.reset.describing import cialpha_df, clegg_df, describing_function, hosidf
    from frachybrid.reset.elements import CgLpDesign, cglp, cglp_design, fore, pi_cglp, sore
    from frachybrid.reset.hbeta import HBetaResult, hbeta_condition
    from frachybrid.reset.limitcycle import PoincareCycle, harmonic_balance, poincare_limit_cycle
    from frachybrid.sweeps.core import SweepResult, sweep
    from frachybrid.timesim.api import TimeResponse, impulse, lsim, solve_fde, step
    from frachybrid.timesim.fft import set_threads
    from frachybrid.timesim.methods import GrunwaldLetnikov, ProductTrapezoidal

__version__ = "0.1.0"

#: Public name -> the module that defines it (imported when the name is first read).
_LAZY: dict[str, str] = {
    "paper": "frachybrid.paper",
    "ZPKApproximation": "frachybrid.approximation.oustaloup",
    "approximate": "frachybrid.approximation.oustaloup",
    "approximation_error": "frachybrid.approximation.oustaloup",
    "oustaloup": "frachybrid.approximation.oustaloup",
    "QuadraticStabilityReport": "frachybrid.design.quadratic",
    "quadratic_stability": "frachybrid.design.quadratic",
    "ClosedLoopStable": "frachybrid.design.specs",
    "FlatPhase": "frachybrid.design.specs",
    "GainCrossover": "frachybrid.design.specs",
    "NoiseRejection": "frachybrid.design.specs",
    "PhaseMargin": "frachybrid.design.specs",
    "QuadraticStability": "frachybrid.design.specs",
    "SensitivityBound": "frachybrid.design.specs",
    "SteadyStateError": "frachybrid.design.specs",
    "spec_table": "frachybrid.design.specs",
    "TuningResult": "frachybrid.design.tuning",
    "tune_switching": "frachybrid.design.tuning",
    "DiscreteController": "frachybrid.discrete.controller",
    "discretize": "frachybrid.discrete.controller",
    "DiscreteResetController": "frachybrid.discrete.reset",
    "Margins": "frachybrid.frequency.margins",
    "gain_crossovers": "frachybrid.frequency.margins",
    "margins": "frachybrid.frequency.margins",
    "Peak": "frachybrid.frequency.peaks",
    "closed_loop_peak": "frachybrid.frequency.peaks",
    "peak_gain": "frachybrid.frequency.peaks",
    "BodeData": "frachybrid.frequency.response",
    "NyquistData": "frachybrid.frequency.response",
    "bode": "frachybrid.frequency.response",
    "complementary_sensitivity": "frachybrid.frequency.response",
    "nyquist": "frachybrid.frequency.response",
    "sensitivity": "frachybrid.frequency.response",
    "ClosedLoopStability": "frachybrid.frequency.stability",
    "StabilityReport": "frachybrid.frequency.stability",
    "closed_loop_stability": "frachybrid.frequency.stability",
    "stability": "frachybrid.frequency.stability",
    "BecomesTrue": "frachybrid.hybrid.events",
    "Crossing": "frachybrid.hybrid.events",
    "EventContext": "frachybrid.hybrid.events",
    "EventSource": "frachybrid.hybrid.events",
    "Outcome": "frachybrid.hybrid.events",
    "Loop": "frachybrid.hybrid.loop",
    "LoopMatrices": "frachybrid.hybrid.loop",
    "Keep": "frachybrid.hybrid.memory",
    "MemoryPolicy": "frachybrid.hybrid.memory",
    "OustaloupMemory": "frachybrid.hybrid.memory",
    "ResetRestart": "frachybrid.hybrid.memory",
    "Restart": "frachybrid.hybrid.memory",
    "CallableValue": "frachybrid.hybrid.reset_controllers",
    "FixedInstants": "frachybrid.hybrid.reset_controllers",
    "PredicateReset": "frachybrid.hybrid.reset_controllers",
    "ResetCondition": "frachybrid.hybrid.reset_controllers",
    "ResetContext": "frachybrid.hybrid.reset_controllers",
    "ResetController": "frachybrid.hybrid.reset_controllers",
    "ResetMap": "frachybrid.hybrid.reset_controllers",
    "StateFeedbackValue": "frachybrid.hybrid.reset_controllers",
    "ToValue": "frachybrid.hybrid.reset_controllers",
    "ToZero": "frachybrid.hybrid.reset_controllers",
    "VariableValue": "frachybrid.hybrid.reset_controllers",
    "ZeroCrossing": "frachybrid.hybrid.reset_controllers",
    "clegg": "frachybrid.hybrid.reset_controllers",
    "pi_ci": "frachybrid.hybrid.reset_controllers",
    "reset_pi": "frachybrid.hybrid.reset_controllers",
    "Event": "frachybrid.hybrid.result",
    "SimulationResult": "frachybrid.hybrid.result",
    "Zeno": "frachybrid.hybrid.result",
    "simulate": "frachybrid.hybrid.simulate",
    "RandomSwitching": "frachybrid.hybrid.switching",
    "Schedule": "frachybrid.hybrid.switching",
    "SignalRule": "frachybrid.hybrid.switching",
    "SwitchedPlant": "frachybrid.hybrid.switching",
    "SwitchingRule": "frachybrid.hybrid.switching",
    "LimitCycle": "frachybrid.metrics",
    "StepMetrics": "frachybrid.metrics",
    "step_metrics": "frachybrid.metrics",
    "fpd": "frachybrid.models.controllers",
    "fpi": "frachybrid.models.controllers",
    "fpid": "frachybrid.models.controllers",
    "npid": "frachybrid.models.controllers",
    "pid": "frachybrid.models.controllers",
    "parse": "frachybrid.models.parser",
    "FractionalStateSpace": "frachybrid.models.statespace",
    "realize": "frachybrid.models.statespace",
    "FractionalTransferFunction": "frachybrid.models.transfer",
    "tf": "frachybrid.models.transfer",
    "cialpha_df": "frachybrid.reset.describing",
    "clegg_df": "frachybrid.reset.describing",
    "describing_function": "frachybrid.reset.describing",
    "hosidf": "frachybrid.reset.describing",
    "PseudoSensitivity": "frachybrid.reset.closedloop",
    "Diffusive": "frachybrid.hybrid.diffusive",
    "LureLoop": "frachybrid.reset.closedloop",
    "pseudo_sensitivity": "frachybrid.reset.closedloop",
    "CgLpDesign": "frachybrid.reset.elements",
    "cglp": "frachybrid.reset.elements",
    "cglp_design": "frachybrid.reset.elements",
    "fore": "frachybrid.reset.elements",
    "pi_cglp": "frachybrid.reset.elements",
    "sore": "frachybrid.reset.elements",
    "HBetaResult": "frachybrid.reset.hbeta",
    "hbeta_condition": "frachybrid.reset.hbeta",
    "PoincareCycle": "frachybrid.reset.limitcycle",
    "harmonic_balance": "frachybrid.reset.limitcycle",
    "poincare_limit_cycle": "frachybrid.reset.limitcycle",
    "SweepResult": "frachybrid.sweeps.core",
    "sweep": "frachybrid.sweeps.core",
    "TimeResponse": "frachybrid.timesim.api",
    "impulse": "frachybrid.timesim.api",
    "lsim": "frachybrid.timesim.api",
    "solve_fde": "frachybrid.timesim.api",
    "step": "frachybrid.timesim.api",
    "GrunwaldLetnikov": "frachybrid.timesim.methods",
    "ProductTrapezoidal": "frachybrid.timesim.methods",
    "set_threads": "frachybrid.timesim.fft",
}

__all__ = [
    "AnalysisError",
    "BecomesTrue",
    "BodeData",
    "CallableValue",
    "CgLpDesign",
    "ClosedLoopStability",
    "ClosedLoopStable",
    "Crossing",
    "Diffusive",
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
    "LureLoop",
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
    "PseudoSensitivity",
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
    "cglp",
    "cglp_design",
    "cialpha_df",
    "clegg",
    "clegg_df",
    "closed_loop_peak",
    "closed_loop_stability",
    "complementary_sensitivity",
    "describing_function",
    "discretize",
    "fore",
    "fpd",
    "fpi",
    "fpid",
    "gain_crossovers",
    "harmonic_balance",
    "hbeta_condition",
    "hosidf",
    "impulse",
    "lsim",
    "margins",
    "npid",
    "nyquist",
    "oustaloup",
    "paper",
    "parse",
    "peak_gain",
    "pi_cglp",
    "pi_ci",
    "pid",
    "poincare_limit_cycle",
    "pseudo_sensitivity",
    "quadratic_stability",
    "realize",
    "reset_pi",
    "sensitivity",
    "set_threads",
    "simulate",
    "solve_fde",
    "sore",
    "spec_table",
    "stability",
    "step",
    "step_metrics",
    "sweep",
    "tf",
    "tune_switching",
]


def __getattr__(name: str) -> Any:
    """Import the module that defines the public ``name`` on first use (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'frachybrid' has no attribute {name!r}")
    loaded = importlib.import_module(module)
    value = loaded if module == f"frachybrid.{name}" else getattr(loaded, name)
    globals()[name] = value  # later reads are plain attribute lookups
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
