"""Design specifications for controllers of switching systems (the paper's eqs. (SPe1)-(rL)).

Each spec is a small frozen object.  ``evaluate(K, plants)`` returns a
:class:`SpecValue`: the achieved value on the *worst* subsystem, the target,
and a residual that is ``>= 0`` when the spec holds (inequalities) or ``0``
(equalities).  Any spec can serve as the objective of a tuning problem: its
``objective`` is the squared residual normalised by ``scale`` (equality-like:
attain the target, as in Monje et al. 2008), or, for ``maximize=True`` specs,
the negative achieved value.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from frachybrid._checks import integer, real, show
from frachybrid.design.quadratic import max_phase_difference
from frachybrid.errors import TuningError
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
]

FTF = FractionalTransferFunction


@dataclass(frozen=True)
class SpecValue:
    """Achieved value of a spec: ``achieved`` and ``target`` (in ``unit``), ``residual``, ``subsystem``."""

    name: str
    achieved: float
    target: float
    residual: float
    kind: Literal["ineq", "eq"]
    unit: str
    subsystem: int | None

    @property
    def passed(self) -> bool:
        """Residual within ``1e-3`` (in the spec's unit): ``|r| <= 1e-3`` or ``r >= -1e-3``."""
        if self.kind == "eq":
            return abs(self.residual) <= 1e-3
        return self.residual >= -1e-3


@lru_cache(maxsize=4096)
def _response(G: FTF, omega: float) -> tuple[complex, float]:
    """``G(jω)`` and its continuous phase (rad) at ``ω``, unwrapped over 600 points from ``1e-6 ω``
    and anchored to the exact low-frequency asymptote (cached: a plant's is computed once)."""
    from frachybrid.frequency.response import unwrapped_phase

    w = np.geomspace(omega * 1e-6, omega, 600)
    return complex(G.freqresp(w[-1:])[0]), float(unwrapped_phase(G, w)[-1])


def _anchor(G: FTF) -> float:
    (cn, _), (cd, _) = G.num[-1], G.den[-1]
    return math.atan2(0.0, cn / cd)


def _loop(K: FTF, G: FTF, omega: float) -> tuple[complex, float]:
    """``L(jω) = K(jω) G(jω)`` and the continuous phase (rad) of ``L`` as :func:`unwrapped_phase`
    gives it on the 600-point sweep, from the phases of ``K`` and ``G`` (the plant's is cached).

    The phases add; the anchor of ``L`` (the sign of its lowest coefficients, in ``{0, π}``) may
    differ from the sum of the two anchors by ``2π``, which is corrected here.
    """
    vk, pk = _response(K, omega)
    vg, pg = _response(G, omega)
    (cnk, _), (cdk, _) = K.num[-1], K.den[-1]
    (cng, _), (cdg, _) = G.num[-1], G.den[-1]
    shift = math.atan2(0.0, (cnk * cng) / (cdk * cdg)) - _anchor(K) - _anchor(G)
    return vk * vg, pk + pg + 2 * math.pi * round(shift / (2 * math.pi))


def _phase_deg(K: FTF, G: FTF, omega: float) -> float:
    """Continuous phase (degrees) of ``K(jω) G(jω)``, unwrapped from the low-frequency asymptote."""
    return math.degrees(_loop(K, G, omega)[1])


@lru_cache(maxsize=1024)
def _plant_sweep(G: FTF, lo: float, hi: float, n: int) -> NDArray[np.complex128]:
    return np.asarray(G.freqresp(np.geomspace(lo, hi, n)))


def _worst(values: list[float], lower_is_worse: bool = True) -> tuple[float, int]:
    idx = int(np.argmin(values) if lower_is_worse else np.argmax(values))
    return values[idx], idx


def _peak_db(
    K: FTF, plants: list[FTF], band: tuple[float, float], closed: Callable[[np.ndarray], np.ndarray]
) -> tuple[float, int]:
    """Largest ``|closed(L(jω))|`` in dB over 200 log-spaced ``ω`` in ``band`` and the subsystems."""
    kv = K.freqresp(np.geomspace(band[0], band[1], 200))
    vals = [float(np.max(20 * np.log10(np.abs(closed(kv * _plant_sweep(g, *band, 200)))))) for g in plants]
    return _worst(vals, lower_is_worse=False)


@dataclass(frozen=True)
class Spec:
    """Base class.  Subclasses set ``name``, ``kind``, ``unit``, ``scale`` and ``evaluate``."""

    name: ClassVar[str] = "spec"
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

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Achieved value on the worst subsystem."""
        raise NotImplementedError

    def objective(self, value: SpecValue) -> float:
        """Scalar to minimise when this spec is the objective."""
        if self.maximize:
            return -value.achieved / self.scale
        return (value.residual / self.scale) ** 2


@dataclass(frozen=True)
class PhaseMargin(Spec):
    """``arg(K G_n(jω_cp)) + 180° >= phi_m`` on the worst subsystem (eq. (SPe1)); degrees, rad/s."""

    phi_m: float
    omega_cp: float
    name: ClassVar[str] = "phase_margin"
    unit: ClassVar[str] = "deg"
    scale: ClassVar[float] = 1.0

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Phase margin at ``omega_cp`` (not at the actual crossover; see :class:`GainCrossover`)."""
        pms = [180.0 + _phase_deg(K, g, self.omega_cp) for g in plants]
        pm, i = _worst(pms)
        return SpecValue(self.name, pm, self.phi_m, pm - self.phi_m, self.kind, self.unit, i)


@dataclass(frozen=True)
class GainCrossover(Spec):
    """``|K G_n(jω_cp)| = 0 dB`` on the worst-phase subsystem (eq. (SPe2)); rad/s."""

    omega_cp: float
    name: ClassVar[str] = "gain_crossover"
    kind: ClassVar[Literal["ineq", "eq"]] = "eq"
    unit: ClassVar[str] = "dB"
    scale: ClassVar[float] = 1.0

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Gain (dB) at ``omega_cp`` on the subsystem with the least phase there."""
        pms = [180.0 + _phase_deg(K, g, self.omega_cp) for g in plants]
        _, i = _worst(pms)
        mag = abs(_loop(K, plants[i], self.omega_cp)[0])
        db = 20 * math.log10(mag) if mag > 0 else -math.inf
        return SpecValue(self.name, db, 0.0, db, self.kind, self.unit, i)


@dataclass(frozen=True)
class SensitivityBound(Spec):
    """``|S(jω)| <= M`` dB for all ``ω <= ω_s`` on every subsystem (eq. (SPe3))."""

    m_db: float
    omega_s: float
    name: ClassVar[str] = "sensitivity"
    unit: ClassVar[str] = "dB"

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Largest ``|S|`` (dB) over ``[ω_s 1e-4, ω_s]`` and subsystems."""
        v, i = _peak_db(K, plants, (self.omega_s * 1e-4, self.omega_s), lambda L: 1 / (1 + L))
        return SpecValue(self.name, v, self.m_db, self.m_db - v, self.kind, self.unit, i)


@dataclass(frozen=True)
class NoiseRejection(Spec):
    """``|T(jω)| <= N`` dB for all ``ω >= ω_t`` on every subsystem."""

    n_db: float
    omega_t: float
    name: ClassVar[str] = "noise_rejection"
    unit: ClassVar[str] = "dB"

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Largest ``|T|`` (dB) over ``[ω_t, ω_t 1e4]`` and subsystems."""
        v, i = _peak_db(K, plants, (self.omega_t, self.omega_t * 1e4), lambda L: L / (1 + L))
        return SpecValue(self.name, v, self.n_db, self.n_db - v, self.kind, self.unit, i)


@dataclass(frozen=True)
class FlatPhase(Spec):
    """Robustness to gain variations: ``d arg(K G_n(jω))/dω = 0`` at ``ω_cp`` (deg per rad/s)."""

    omega_cp: float
    name: ClassVar[str] = "flat_phase"
    kind: ClassVar[Literal["ineq", "eq"]] = "eq"
    unit: ClassVar[str] = "deg/(rad/s)"

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Central difference of the exact phase (relative step 1e-5) on the worst-phase subsystem."""
        pms = [180.0 + _phase_deg(K, g, self.omega_cp) for g in plants]
        _, i = _worst(pms)
        h = self.omega_cp * 1e-5
        pair = np.array([self.omega_cp - h, self.omega_cp + h])
        v = K.freqresp(pair) * _plant_sweep(plants[i], pair[0], pair[1], 2)
        d = math.degrees(math.atan2((v[1] / v[0]).imag, (v[1] / v[0]).real)) / (2 * h)
        return SpecValue(self.name, d, 0.0, d, self.kind, self.unit, i)


@dataclass(frozen=True)
class SteadyStateError(Spec):
    """Unit-step steady-state error ``|1/(1 + L(0))| <= max_error`` on every subsystem."""

    max_error: float = 0.0
    name: ClassVar[str] = "steady_state_error"

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """``1/(1 + L(0))`` with an integrator (``L(0) = inf``) giving exactly 0."""
        errs = []
        for g in plants:
            dc = (K * g).dcgain()
            errs.append(0.0 if math.isinf(dc) else abs(1.0 / (1.0 + dc)))
        v, i = _worst(errs, lower_is_worse=False)
        return SpecValue(self.name, v, self.max_error, self.max_error - v, self.kind, "", i)


@dataclass(frozen=True)
class QuadraticStability(Spec):
    """Max phase difference of the characteristic polynomials ``<= 90° - margin_deg`` (eq. (rL))."""

    margin_deg: float = 0.0
    pairs: Literal["adjacent", "all"] = "adjacent"
    n_omega: int = 600
    name: ClassVar[str] = "quadratic_stability"
    unit: ClassVar[str] = "deg"

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Max phase difference (degrees); closed-loop stability is checked by :class:`ClosedLoopStable`."""
        worst = max_phase_difference(plants, K, self.pairs, n_omega=self.n_omega)
        bound = 90.0 - self.margin_deg
        return SpecValue(
            self.name,
            worst,
            bound,
            bound - worst,
            self.kind,
            self.unit,
            None,
        )


@dataclass(frozen=True)
class ClosedLoopStable(Spec):
    """Every closed loop ``K G_i`` stable (zeros of ``c_i``); achieved = count of loops not stable."""

    name: ClassVar[str] = "closed_loop_stable"

    def evaluate(self, K: FTF, plants: list[FTF]) -> SpecValue:
        """Count of loops whose verdict is not ``"stable"``."""
        from frachybrid.design.quadratic import characteristic_polynomial
        from frachybrid.frequency.stability import stability_of_terms

        bad = [
            i
            for i, g in enumerate(plants)
            if stability_of_terms(characteristic_polynomial(K, g)).verdict != "stable"
        ]
        return SpecValue(
            self.name, float(len(bad)), 0.0, -float(len(bad)), self.kind, "", bad[0] if bad else None
        )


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
