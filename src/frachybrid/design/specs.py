"""Design specifications for controllers of switching systems (the paper's eqs. (SPe1)-(rL)).

Each spec is a small frozen object with two ways to be asked:

``evaluate(K, plants)``
    The exact value on the *worst* subsystem, as a :class:`SpecValue`: the achieved value, the
    target and a residual that is ``>= 0`` when the spec holds (inequalities) or ``0``
    (equalities).  Each value restates an analysis function and equals it wherever both are
    defined: the phase margin is ``fh.margins``' convention ``(arg L mod 360°) - 180°`` at the
    given frequency, the sensitivity and noise bounds are the exact peaks of ``|S|`` and ``|T|``
    (:func:`~frachybrid.frequency.peaks.closed_loop_peak`), the quadratic-stability value is
    :func:`~frachybrid.quadratic_stability`'s refined maximum.  Where a spec is not defined, it
    raises :class:`~frachybrid.SpecUndefinedError` saying why: a phase margin, a sensitivity or
    noise bound and a steady-state error are margins of a *stable* closed loop, so an unstable or
    marginal closed loop is refused with its Nyquist count.
``measure(K, plants)``
    The value a tuner iterates on: the same quantity, never refused (an optimiser needs a number
    on both sides of the stability boundary; the tuner checks stability itself) and, for the
    peak and quadratic specs, sampled on a fixed grid for speed.

:func:`spec_table` evaluates a list of specs for a report: a spec that is undefined becomes a row
with ``defined=False`` and the reason in ``note``.  Any spec can serve as the objective of a
tuning problem: its ``objective`` is the squared residual normalised by ``scale``
(equality-like: attain the target, as in Monje et al. 2008), or, for ``maximize=True`` specs, the
negative achieved value.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from frachybrid._checks import integer, real, show
from frachybrid.design.quadratic import max_phase_difference
from frachybrid.errors import FrachybridError, SpecUndefinedError, TuningError
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = [
    "ClosedLoopStable",
    "FlatPhase",
    "GainCrossover",
    "NoiseRejection",
    "PhaseMargin",
    "QuadraticStability",
    "SensitivityBound",
    "Spec",
    "SpecValue",
    "SteadyStateError",
    "spec_table",
]

FTF = FractionalTransferFunction


@dataclass(frozen=True)
class SpecValue:
    """Achieved value of a spec.

    Attributes
    ----------
    name : str
        The spec's name.
    achieved, target : float
        Achieved value and target, in ``unit``.
    residual : float
        ``>= 0`` when an inequality holds; ``0`` when an equality holds.
    kind : {"ineq", "eq"}
    unit : str
    subsystem : int or None
        The worst subsystem (0-based), where one decides the value.
    defined : bool
        ``False`` when the spec is not defined for this loop (``note`` says why); it then fails.
    note : str
        Why it is undefined, or a remark (one subsystem: quadratic stability holds trivially).
    """

    name: str
    achieved: float
    target: float
    residual: float
    kind: Literal["ineq", "eq"]
    unit: str
    subsystem: int | None
    defined: bool = True
    note: str = ""

    @property
    def passed(self) -> bool:
        """Defined, and the residual within ``1e-3`` (in the spec's unit): ``|r| <= 1e-3`` or
        ``r >= -1e-3``."""
        if not self.defined:
            return False
        if self.kind == "eq":
            return abs(self.residual) <= 1e-3
        return self.residual >= -1e-3

    def to_dict(self) -> dict[str, object]:
        """The row as plain Python values (``passed`` included)."""
        return {
            "spec": self.name,
            "target": self.target,
            "achieved": self.achieved,
            "unit": self.unit,
            "passed": self.passed,
            "subsystem": self.subsystem,
            "defined": self.defined,
            "note": self.note,
        }


@lru_cache(maxsize=4096)
def _plant_value(G: FTF, omega: float) -> complex:
    """``G(jω)`` (cached: a plant's is computed once per frequency)."""
    return complex(G.freqresp(np.array([omega]))[0])


def _loop_value(K: FTF, G: FTF, omega: float) -> complex:
    return complex(K.freqresp(np.array([omega]))[0]) * _plant_value(G, omega)


def _margin_deg(v: complex) -> float:
    """``fh.margins``' phase margin of a crossing with value ``v``: ``(arg v mod 360°) - 180°``."""
    return float(np.remainder(math.degrees(math.atan2(v.imag, v.real)), 360.0) - 180.0)


def _phase_margins(K: FTF, plants: list[FTF], omega: float) -> list[float]:
    return [_margin_deg(_loop_value(K, g, omega)) for g in plants]


@lru_cache(maxsize=1024)
def _plant_sweep(G: FTF, lo: float, hi: float, n: int) -> NDArray[np.complex128]:
    return np.asarray(G.freqresp(np.geomspace(lo, hi, n)))


def _worst(values: list[float], lower_is_worse: bool = True) -> tuple[float, int]:
    idx = int(np.argmin(values) if lower_is_worse else np.argmax(values))
    return values[idx], idx


def _sampled_peak_db(
    K: FTF, plants: list[FTF], band: tuple[float, float], closed: Callable[[np.ndarray], np.ndarray]
) -> tuple[float, int]:
    """Largest ``|closed(L(jω))|`` in dB over 200 log-spaced ``ω`` in ``band`` and the subsystems."""
    kv = K.freqresp(np.geomspace(band[0], band[1], 200))
    with np.errstate(divide="ignore"):
        vals = [
            float(np.max(20 * np.log10(np.abs(closed(kv * _plant_sweep(g, *band, 200)))))) for g in plants
        ]
    return _worst(vals, lower_is_worse=False)


def _coerce(K: Any, plants: Any) -> tuple[FTF, list[FTF]]:
    """The controller and the plants as transfer functions (typed errors naming them otherwise)."""
    from frachybrid._checks import models
    from frachybrid.frequency.response import as_ftf

    k = K if isinstance(K, FTF) else as_ftf(K, "K")
    gs = [
        g if isinstance(g, FTF) else as_ftf(g, f"plants[{i}]") for i, g in enumerate(models(plants, "plants"))
    ]
    return k, gs


def _require_stable(spec: Spec, K: FTF, plants: list[FTF]) -> None:
    """Raise :class:`SpecUndefinedError` when a closed loop ``K G_i`` is not stable."""
    from frachybrid.frequency.stability import closed_loop_stability

    for i, g in enumerate(plants):
        r = closed_loop_stability(K, g)
        if not r.is_stable:
            raise SpecUndefinedError(
                f"{spec.name}: undefined for subsystem {i}: its closed loop is {r.verdict}, so it has no "
                f"{spec.what}; {r.explain()}"
            )


@dataclass(frozen=True)
class Spec:
    """Base class of the design specifications.

    Extension contract: subclasses set the class variables and implement ``_measure(K, plants)``
    (``K`` and ``plants`` already transfer functions); ``_evaluate`` defaults to it.  Override
    ``_evaluate`` where the exact value differs from the optimiser's (a refined peak) or where the
    spec is undefined for some loops (raise :class:`SpecUndefinedError`).  The public
    :meth:`measure` and :meth:`evaluate` coerce their arguments first.
    """

    name: ClassVar[str] = "spec"
    #: What the spec measures, for messages ("phase margin").
    what: ClassVar[str] = "value"
    kind: ClassVar[Literal["ineq", "eq"]] = "ineq"
    unit: ClassVar[str] = ""
    #: Normalisation of the residual (in ``unit``) for constraints and objectives.
    scale: ClassVar[float] = 1.0
    #: As an objective: maximise the achieved value instead of attaining the target.
    maximize: ClassVar[bool] = False

    def __post_init__(self) -> None:
        # every field is a number (float or int) or one of a few names: check them once, here
        for f in fields(self):
            v = getattr(self, f.name)
            label = f"{type(self).__name__}.{f.name}"
            if f.type in ("float", float):
                v = real(v, label, TuningError)
                if f.name.startswith("omega") and v <= 0:
                    raise TuningError(f"{label} must be a positive frequency in rad/s, got {v!r}")
                object.__setattr__(self, f.name, v)
            elif f.type in ("int", int):
                object.__setattr__(self, f.name, integer(v, label, TuningError, low=2))
            elif isinstance(f.type, str) and f.type.startswith("Literal"):
                options = tuple(x.strip(" '\"") for x in f.type[8:-1].split(","))
                if not isinstance(v, str) or v not in options:
                    raise TuningError(f"{label} must be one of {options}, got {show(v)}")

    def measure(self, K: Any, plants: Sequence[Any]) -> SpecValue:
        """The value an optimiser iterates on (never refused for being undefined).

        Parameters
        ----------
        K : model
            The controller (a transfer function, a model string or a python-control model).
        plants : sequence of models
            The subsystems.
        """
        return self._measure(*_coerce(K, plants))

    def evaluate(self, K: Any, plants: Sequence[Any]) -> SpecValue:
        """Exact value on the worst subsystem; :class:`SpecUndefinedError` where it is not defined.

        Parameters
        ----------
        K : model
            The controller.
        plants : sequence of models
            The subsystems.
        """
        return self._evaluate(*_coerce(K, plants))

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        raise NotImplementedError

    def _evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        return self._measure(K, plants)

    def objective(self, value: SpecValue) -> float:
        """Scalar to minimise when this spec is the objective."""
        if self.maximize:
            return -value.achieved / self.scale
        return (value.residual / self.scale) ** 2


@dataclass(frozen=True)
class PhaseMargin(Spec):
    """``arg(K G_n(jω_cp)) + 180° >= phi_m`` on the worst subsystem (eq. (SPe1)); degrees, rad/s.

    The margin at ``ω_cp`` is ``(arg L(jω_cp) mod 360°) - 180°``, ``fh.margins``' convention: at a
    gain crossover it equals ``fh.margins(K*G).phase_margin``.  It is a margin of a stable closed
    loop only: :meth:`evaluate` refuses a loop that is not (Nyquist: ``N != -P``).

    Parameters
    ----------
    phi_m : float
        Wanted phase margin (degrees).
    omega_cp : float
        Frequency (rad/s) where it is measured (the wanted gain crossover).

    Examples
    --------
    >>> import frachybrid as fh
    >>> K, G = fh.pid(1.6, 18.5), fh.tf("1/(s-1)")
    >>> wc = fh.margins(K * G).gain_crossover
    >>> round(fh.PhaseMargin(45, wc).evaluate(K, [G]).achieved, 3)
    7.978
    """

    phi_m: float
    omega_cp: float
    name: ClassVar[str] = "phase_margin"
    what: ClassVar[str] = "phase margin"
    unit: ClassVar[str] = "deg"
    scale: ClassVar[float] = 1.0

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Phase margin at ``omega_cp`` (not at the actual crossover; see :class:`GainCrossover`)."""
        pm, i = _worst(_phase_margins(K, plants, self.omega_cp))
        return SpecValue(self.name, pm, self.phi_m, pm - self.phi_m, self.kind, self.unit, i)

    def _evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """As :meth:`measure`, refused for a closed loop that is not stable."""
        _require_stable(self, K, plants)
        return self._measure(K, plants)


@dataclass(frozen=True)
class GainCrossover(Spec):
    """``|K G_n(jω_cp)| = 0 dB`` on the worst-phase subsystem (eq. (SPe2)); rad/s.

    Parameters
    ----------
    omega_cp : float
        Wanted gain-crossover frequency (rad/s).

    Examples
    --------
    >>> import frachybrid as fh
    >>> v = fh.GainCrossover(0.8).evaluate(fh.fpi(0.15, 0.07, 0.71), ["4.39/(s+0.1746)"])
    >>> v.kind, v.unit  # |L(j 0.8)| = 0 dB as an equality
    ('eq', 'dB')
    """

    omega_cp: float
    name: ClassVar[str] = "gain_crossover"
    what: ClassVar[str] = "gain at the crossover"
    kind: ClassVar[Literal["ineq", "eq"]] = "eq"
    unit: ClassVar[str] = "dB"
    scale: ClassVar[float] = 1.0

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Gain (dB) at ``omega_cp`` on the subsystem with the least phase margin there."""
        _, i = _worst(_phase_margins(K, plants, self.omega_cp))
        mag = abs(_loop_value(K, plants[i], self.omega_cp))
        db = 20 * math.log10(mag) if mag > 0 else -math.inf
        return SpecValue(self.name, db, 0.0, db, self.kind, self.unit, i)


@dataclass(frozen=True)
class SensitivityBound(Spec):
    """``|S(jω)| <= M`` dB for all ``0 <= ω <= ω_s`` on every subsystem (eq. (SPe3)).

    :meth:`evaluate` gives the exact ``sup |S|`` over ``[0, ω_s]`` (the ``ω → 0`` limit
    included); :meth:`measure`, for the optimiser, samples 200 points of ``[1e-4 ω_s, ω_s]``.

    Parameters
    ----------
    m_db : float
        Bound ``M`` on ``|S|`` (dB).
    omega_s : float
        Frequency (rad/s) up to which the bound applies.

    Examples
    --------
    >>> import frachybrid as fh
    >>> v = fh.SensitivityBound(-20.0, 0.01).evaluate(fh.fpi(0.15, 0.07, 0.71), ["4.39/(s+0.1746)"])
    >>> v.unit, v.achieved < -20.0  # |S| in dB below 0.01 rad/s
    ('dB', True)
    """

    m_db: float
    omega_s: float
    name: ClassVar[str] = "sensitivity"
    what: ClassVar[str] = "sensitivity peak"
    unit: ClassVar[str] = "dB"

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Largest ``|S|`` (dB) over 200 points of ``[ω_s 1e-4, ω_s]`` and the subsystems."""
        v, i = _sampled_peak_db(K, plants, (self.omega_s * 1e-4, self.omega_s), lambda L: 1 / (1 + L))
        return SpecValue(self.name, v, self.m_db, self.m_db - v, self.kind, self.unit, i)

    def _evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Exact ``sup |S|`` (dB) over ``[0, ω_s]`` on the worst subsystem (stable loops only)."""
        from frachybrid.frequency.peaks import closed_loop_peak

        _require_stable(self, K, plants)
        v, i = _worst([closed_loop_peak(K * g, "S", (0.0, self.omega_s)).gain_db for g in plants], False)
        return SpecValue(self.name, v, self.m_db, self.m_db - v, self.kind, self.unit, i)


@dataclass(frozen=True)
class NoiseRejection(Spec):
    """``|T(jω)| <= N`` dB for all ``ω >= ω_t`` on every subsystem.

    :meth:`evaluate` gives the exact ``sup |T|`` over ``[ω_t, ∞)``; :meth:`measure` samples 200
    points of ``[ω_t, 1e4 ω_t]``.

    Parameters
    ----------
    n_db : float
        Bound ``N`` on ``|T|`` (dB).
    omega_t : float
        Frequency (rad/s) from which the bound applies.

    Examples
    --------
    >>> import frachybrid as fh
    >>> v = fh.NoiseRejection(-20.0, 100.0).evaluate(fh.fpi(0.15, 0.07, 0.71), ["4.39/(s+0.1746)"])
    >>> v.unit, v.achieved < -20.0  # |T| in dB above 100 rad/s
    ('dB', True)
    """

    n_db: float
    omega_t: float
    name: ClassVar[str] = "noise_rejection"
    what: ClassVar[str] = "complementary-sensitivity peak"
    unit: ClassVar[str] = "dB"

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Largest ``|T|`` (dB) over 200 points of ``[ω_t, ω_t 1e4]`` and the subsystems."""
        v, i = _sampled_peak_db(K, plants, (self.omega_t, self.omega_t * 1e4), lambda L: L / (1 + L))
        return SpecValue(self.name, v, self.n_db, self.n_db - v, self.kind, self.unit, i)

    def _evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Exact ``sup |T|`` (dB) over ``[ω_t, ∞)`` on the worst subsystem (stable loops only)."""
        from frachybrid.frequency.peaks import closed_loop_peak

        _require_stable(self, K, plants)
        v, i = _worst([closed_loop_peak(K * g, "T", (self.omega_t, math.inf)).gain_db for g in plants], False)
        return SpecValue(self.name, v, self.n_db, self.n_db - v, self.kind, self.unit, i)


@dataclass(frozen=True)
class FlatPhase(Spec):
    """Robustness to gain variations: ``d arg(K G_n(jω))/dω = 0`` at ``ω_cp`` (deg per rad/s).

    Parameters
    ----------
    omega_cp : float
        Frequency (rad/s) where the phase must be flat.

    Examples
    --------
    >>> import frachybrid as fh
    >>> v = fh.FlatPhase(0.8).evaluate(fh.fpi(0.15, 0.07, 0.71), ["4.39/(s+0.1746)"])
    >>> v.name, v.unit  # d arg L / dω at 0.8 rad/s (iso-damping)
    ('flat_phase', 'deg/(rad/s)')
    """

    omega_cp: float
    name: ClassVar[str] = "flat_phase"
    what: ClassVar[str] = "phase slope"
    kind: ClassVar[Literal["ineq", "eq"]] = "eq"
    unit: ClassVar[str] = "deg/(rad/s)"

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Central difference of the exact phase (relative step 1e-5) on the worst-phase subsystem."""
        _, i = _worst(_phase_margins(K, plants, self.omega_cp))
        h = self.omega_cp * 1e-5
        pair = np.array([self.omega_cp - h, self.omega_cp + h])
        v = K.freqresp(pair) * _plant_sweep(plants[i], pair[0], pair[1], 2)
        d = math.degrees(math.atan2((v[1] / v[0]).imag, (v[1] / v[0]).real)) / (2 * h)
        return SpecValue(self.name, d, 0.0, d, self.kind, self.unit, i)


@dataclass(frozen=True)
class SteadyStateError(Spec):
    """Unit-step steady-state error ``|1/(1 + L(0))| <= max_error`` on every subsystem (stable loops).

    Parameters
    ----------
    max_error : float
        Largest allowed unit-step steady-state error.

    Examples
    --------
    >>> import frachybrid as fh
    >>> v = fh.SteadyStateError().evaluate(fh.fpi(0.15, 0.07, 0.71), ["4.39/(s+0.1746)"])
    >>> v.achieved  # an integrator in the loop: no steady-state error to a step
    0.0
    """

    max_error: float = 0.0
    name: ClassVar[str] = "steady_state_error"
    what: ClassVar[str] = "steady state"

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """``1/(1 + L(0))`` with an integrator (``L(0) = inf``) giving exactly 0."""
        errs = []
        for g in plants:
            dc = (K * g).dcgain()
            errs.append(0.0 if math.isinf(dc) else (math.inf if dc == -1 else abs(1.0 / (1.0 + dc))))
        v, i = _worst(errs, lower_is_worse=False)
        return SpecValue(self.name, v, self.max_error, self.max_error - v, self.kind, "", i)

    def _evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """As :meth:`measure`, refused for a closed loop that is not stable (it has no steady state)."""
        _require_stable(self, K, plants)
        return self._measure(K, plants)


_ONE_SUBSYSTEM = "one subsystem: no pair to compare, so quadratic stability holds trivially"


@dataclass(frozen=True)
class QuadraticStability(Spec):
    """Max phase difference of the characteristic polynomials ``<= 90° - margin_deg`` (eq. (rL)).

    With one subsystem there is no pair: the value is ``0`` and the note says the condition holds
    trivially.  :meth:`evaluate` is :func:`~frachybrid.quadratic_stability`'s refined maximum;
    :meth:`measure` samples ``n_omega`` points without the refinement.

    Parameters
    ----------
    margin_deg : float
        Required distance (degrees) below 90° of the largest phase difference.
    pairs : {"adjacent", "all"}
        Which pairs of subsystems are compared.
    n_omega : int
        Grid points of the sampled :meth:`measure`.

    Examples
    --------
    >>> import frachybrid as fh
    >>> plants = ["4.39/(s+0.1746)", "4.45/(s+0.2)"]
    >>> v = fh.QuadraticStability().evaluate(fh.fpi(0.15, 0.07, 0.71), plants)
    >>> v.unit, v.achieved < 90.0  # max |arg c_i - arg c_j| in degrees
    ('deg', True)
    """

    margin_deg: float = 0.0
    pairs: Literal["adjacent", "all"] = "adjacent"
    n_omega: int = 600
    name: ClassVar[str] = "quadratic_stability"
    what: ClassVar[str] = "phase difference"
    unit: ClassVar[str] = "deg"

    def _value(self, worst: float, n_plants: int) -> SpecValue:
        bound = 90.0 - self.margin_deg
        note = _ONE_SUBSYSTEM if n_plants == 1 else ""
        return SpecValue(self.name, worst, bound, bound - worst, self.kind, self.unit, None, note=note)

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Max phase difference (degrees) on the ``n_omega`` grid; closed-loop stability is
        :class:`ClosedLoopStable`'s."""
        if len(plants) < 2:
            return self._value(0.0, len(plants))
        return self._value(max_phase_difference(plants, K, self.pairs, n_omega=self.n_omega), len(plants))

    def _evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """The refined supremum of :func:`~frachybrid.quadratic_stability` (degrees)."""
        from frachybrid.design.quadratic import quadratic_stability

        if len(plants) < 2:
            return self._value(0.0, len(plants))
        return self._value(quadratic_stability(plants, K, self.pairs).max_phase_difference, len(plants))


@dataclass(frozen=True)
class ClosedLoopStable(Spec):
    """Every closed loop ``K G_i`` stable; achieved = count of loops not stable.

    Each loop is :func:`~frachybrid.closed_loop_stability` of ``K`` and ``G_i`` (no common factor
    cancelled; a delayed loop by the argument principle).

    Examples
    --------
    >>> import frachybrid as fh
    >>> v = fh.ClosedLoopStable().evaluate(fh.pid(1.6, 18.5), ["1/(s-1)"])
    >>> v.achieved  # the number of closed loops that are not stable
    0.0
    """

    name: ClassVar[str] = "closed_loop_stable"
    what: ClassVar[str] = "stability"

    def _measure(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Count of loops whose verdict is not ``"stable"``."""
        from frachybrid.frequency.stability import closed_loop_stability

        bad = [i for i, g in enumerate(plants) if not closed_loop_stability(K, g).is_stable]
        return SpecValue(
            self.name, float(len(bad)), 0.0, -float(len(bad)), self.kind, "", bad[0] if bad else None
        )


def spec_table(specs: Sequence[Spec], K: Any, plants: Sequence[Any]) -> tuple[SpecValue, ...]:
    """Every spec evaluated exactly, for a report: an undefined spec becomes a failing row.

    Parameters
    ----------
    specs : sequence of Spec
    K : model
        The controller (a transfer function, a model string or a python-control model).
    plants : sequence of models
        The subsystems.

    Returns
    -------
    tuple of SpecValue
        One row per spec, in order; a spec that is undefined for this loop (or cannot be computed)
        has ``defined=False``, its :meth:`Spec.measure` value where one exists, and the reason in
        ``note``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> rows = fh.spec_table([fh.PhaseMargin(45, 1.0)], fh.tf("0.5"), [fh.tf("1/(s-1)")])
    >>> rows[0].defined, rows[0].passed
    (False, False)
    """
    if isinstance(specs, (str, bytes)) or not isinstance(specs, (list, tuple)):
        raise TuningError(f"specs: expected a list of Spec objects, got {type(specs).__name__}")
    check_specs(list(specs))
    k, gs = _coerce(K, plants)
    K = k
    out: list[SpecValue] = []
    for s in specs:
        try:
            out.append(s.evaluate(K, gs))
        except FrachybridError as exc:
            try:
                v = s.measure(K, gs)
            except FrachybridError:
                v = SpecValue(s.name, math.nan, math.nan, math.nan, s.kind, s.unit, None)
            out.append(replace(v, defined=False, note=str(exc)))
    return tuple(out)


def check_specs(specs: list[Spec]) -> None:
    """Validate spec parameters (finite, positive frequencies)."""
    for s in specs:
        if not isinstance(s, Spec):
            raise TuningError(f"specs must be Spec objects, got {type(s).__name__}")
        for field_name in ("omega_cp", "omega_s", "omega_t"):
            w = getattr(s, field_name, None)
            if w is not None and not (math.isfinite(w) and w > 0):
                raise TuningError(
                    f"{type(s).__name__}.{field_name} must be a positive frequency in rad/s, got {w!r}"
                )
