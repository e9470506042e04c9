"""Sampled reset controllers: :class:`DiscreteResetController`.

A continuous reset controller ``D^α x = A_r x + B_r e``, ``u = C_r x + D_r e + K_ff r`` (any
``A_r``: coupled states too) is sampled as its integrators: state ``i`` is the output of the
discrete filter ``F_i ≈ s^{-α_i}`` driven by ``v_i = (A_r x + B_r e)_i``, plus an output offset
``o_i`` (zero until the first reset), ``x_i = F_i(v_i) + o_i``; this is the continuous definition
``x = x(t_k) + I^α_{t_k}[A_r x + B_r e]`` of a restart at ``t_k`` and ``x = Σ J_k H(t - t_k) +
I^α[A_r x + B_r e]`` under keep, sample by sample.

At every sample ``k``:

1. ``e_k`` is read.  Each filter's output is ``d_i v_i + q_i``, its feedthrough ``d_i`` times the
   new input plus ``q_i``, what its state alone gives; so ``x = d ⊙ (A_r x + B_r e) + q + o`` is
   solved, ``x = (I - diag(d) A_r)^{-1} (d ⊙ B_r e + q + o)``, and every filter advances with
   ``v = A_r x + B_r e`` (a diagonal ``A_r = 0``, the Clegg and CI^α states, has ``x = d B_r e + q + o``);
2. the condition is evaluated at the sample: a zero crossing fires when the sign of ``e_k`` (or,
   with a shaping filter, of its sampled output ``e_s,k = C_s(e)_k``) differs from the last
   non-zero sign in the continuous condition's direction; fixed instants fire at the
   sample nearest each instant (``round(t/Ts)``);
3. on a reset the target ``x⁺ = A_R x + B_R v`` is formed with the continuous reset map (``v`` = 0,
   ``K r/c_r``, the variable value, or state feedback on the plant states passed in), and each
   reset state takes it under the memory policy:

   ``"restart"`` (default)
       the filter state is cleared and ``o_i = x⁺_i``: the fractional integral starts again from
       the reset, the discrete counterpart of ``memory="restart"``;
   ``"keep"``
       the filter state (its memory of past inputs) is kept and ``o_i`` absorbs the jump,
       ``o_i += x⁺_i - x_i``: the counterpart of ``memory="keep"``.

   ``"diffusive-erase"``, ``"-project"``, ``"-scale"``, ``"-dc-jump"`` (``"diffusive"`` is erase)
       every state's integrator is its diffusive representation in first-order sections
       (:mod:`frachybrid.discrete.diffusive`; ``method`` then samples only a shaping filter), and
       the reset is the continuous rule of :mod:`frachybrid.hybrid.diffusive` applied to the modes;
       the offset stays zero.

   For an integer-order state (``α = 1``) restart and keep give the same sequence under ``"gl"`` only (its
   integrator is a running sum of ``T v_k``).  The Tustin-based methods (``"tustin-cfe"``,
   ``"oustaloup-tustin"``) integrate by ``g (v_k + v_{k-1})`` (``g = T/2``, or ``tan(pT/2)/p``
   prewarped at ``p``): the filter state cleared by ``"restart"`` holds the pending ``g v_k``, so
   until the next reset the two differ by ``g·v_k``, ``k`` the last reset sample (the reset
   sample's half of the trapezoid);
4. ``u_k = C_r x + D_r e_k + K_ff r_k``.

A state with its own dynamics (``a_ii ≠ 0``, a FORE) keeps them after a reset: the offset is
integrated through ``A_r`` like any value of ``x``.  (Until 0.x the sampled state was the filter
``1/(s^α - a_ii)`` of ``e`` plus a constant offset, which froze a partial reset's value instead of
letting it decay: a FORE with ``γ = 0.5`` was off by a third of its amplitude.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid import _checks
from frachybrid.discrete.controller import DiscreteController, discretize
from frachybrid.discrete.diffusive import DIFFUSIVE_MEMORY, DiffusiveFilter, diffusive_filter, rule_of
from frachybrid.discrete.methods import DiscretizationMethod
from frachybrid.errors import ModelError
from frachybrid.hybrid.reset_controllers import FixedInstants, ResetContext, ZeroCrossing
from frachybrid.hybrid.sampled import SampledController, SampleRunner

__all__ = [
    "DISCRETE_MEMORY",
    "HORIZON_SAMPLES",
    "SAMPLED_CONDITIONS",
    "DiscreteResetController",
    "discretize_reset",
]

DISCRETE_MEMORY = ("restart", "keep", *DIFFUSIVE_MEMORY)
#: Default memory horizon of a diffusive discrete memory, in sampling periods.
HORIZON_SAMPLES = 1e6
#: Reset conditions a sampled reset controller fires at its samples (every one of
#: :data:`frachybrid.hybrid.reset_controllers.RESET_CONDITIONS`; a test keeps them equal).
SAMPLED_CONDITIONS = (ZeroCrossing, FixedInstants)


@dataclass(frozen=True, eq=False)
class DiscreteResetController(SampledController):
    """A sampled (fractional) reset controller; see the module docstring for the sample semantics.

    Attributes
    ----------
    model : ResetController
        The continuous controller.
    Ts : float
        Sampling period (s).
    filters : tuple of DiscreteController or DiffusiveFilter
        ``F_i ≈ s^{-α_i}``, one per state (the integrators; ``A_r`` is closed around them).
    memory : str
        One of :data:`DISCRETE_MEMORY`.
    trigger : DiscreteController or None
        The sampled shaping filter ``C_s`` of the reset trigger: a zero crossing is tested on its
        output ``e_s,k`` (on ``e_k`` without one).
    horizon : float or None
        Under a diffusive memory, the time (s) over which the filters' kernels are within their
        quadrature tolerance.

    Examples
    --------
    >>> import frachybrid as fh
    >>> Kd = fh.discretize(fh.clegg(1.0), 1e-3)  # a sampled Clegg integrator
    >>> type(Kd).__name__, Kd.Ts
    ('DiscreteResetController', 0.001)
    """

    model: Any
    Ts: float
    method: DiscretizationMethod
    filters: tuple[DiscreteController | DiffusiveFilter, ...]
    memory: str = "restart"
    trigger: DiscreteController | None = None
    horizon: float | None = None

    @property
    def rule(self) -> str | None:
        """The diffusive reset rule, or None under ``"restart"``/``"keep"``."""
        return rule_of(self.memory)

    @property
    def reset_mask(self) -> NDArray[np.bool_]:
        """The states a reset changes."""
        return np.asarray(self.model.reset_mask)

    @cached_property
    def feedthrough(self) -> NDArray[np.float64]:
        """``d_i``: each filter's output for a unit input from the zero state."""
        return np.array([f.step(1.0, f.initial_state())[0] for f in self.filters])

    @cached_property
    def loop_inverse(self) -> NDArray[np.float64]:
        """``(I - diag(d) A_r)^{-1}``, which solves the sample's ``x`` (see the module docstring)."""
        M = np.eye(len(self.filters)) - self.feedthrough[:, None] * np.asarray(self.model.A_r)
        return np.asarray(np.linalg.inv(M))

    def runner(self) -> _ResetRunner:
        """A fresh evaluator with ``update(t, e, r, xp) -> (u, reset fired)``."""
        return _ResetRunner(self)

    def simulate(
        self,
        e: ArrayLike,
        r: ArrayLike | None = None,
        xp: ArrayLike | None = None,
        dtype: Any = np.float64,
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """``u`` for the sequences ``e`` (and ``r``, plant states ``xp`` per sample when the reset map
        needs them) from the zero state; also the sample indices where a reset fired."""
        e = np.asarray(e, dtype=float)
        rr = np.zeros_like(e) if r is None else np.broadcast_to(np.asarray(r, dtype=float), e.shape)
        X = None if xp is None else np.asarray(xp, dtype=float)
        run = _ResetRunner(self, np.dtype(dtype))
        u = np.empty_like(e)
        fired = []
        for k in range(e.size):
            u[k], hit = run.update(k * self.Ts, float(e[k]), float(rr[k]), np.zeros(0) if X is None else X[k])
            if hit:
                fired.append(k)
        return u, np.array(fired, dtype=np.int64)

    def to_c(self, name: str, dtype: str = "double", directory: Any = None) -> dict[str, str]:
        """Portable C99 with the reset logic (see :mod:`frachybrid.discrete.codegen`)."""
        from frachybrid.discrete.codegen import generate

        return generate(self, name, dtype, directory)

    def __repr__(self) -> str:
        how = self.method.name
        if self.rule is not None:
            n = sum(f.n_modes for f in self.filters if isinstance(f, DiffusiveFilter))
            how = f"{n} diffusive sections over {self.horizon:g} s"
        return (
            f"DiscreteResetController({self.model.name}, Ts={self.Ts:g}, {how}, "
            f"memory={self.memory!r}, {len(self.filters)} states)"
        )


class _ResetRunner(SampleRunner):
    """The per-run state: filter states, offsets, the last non-zero error sign, the sample counter."""

    def __init__(self, ctrl: DiscreteResetController, dtype: np.dtype[Any] | None = None) -> None:
        self.c = ctrl
        self.dtype = np.dtype(np.float64) if dtype is None else dtype
        self.states = [f.initial_state(self.dtype) for f in ctrl.filters]
        self.offset = np.zeros(len(ctrl.filters))
        self.last_sign = 0.0
        self.k = 0
        self.trigger_state = None if ctrl.trigger is None else ctrl.trigger.initial_state(self.dtype)

    def _fires(self, e: float) -> bool:
        cond = self.c.model.condition
        k = self.k
        if isinstance(cond, ZeroCrossing):
            s = float(np.sign(e))
            hit = False
            if s != 0 and self.last_sign not in (0, s):
                hit = cond.direction == "either" or (cond.direction == "rising") == (s > 0)
            if s != 0:
                self.last_sign = s
            return hit
        if isinstance(cond, FixedInstants):
            # nearest sample, in sample units and with round-half-up (as the generated C does)
            Ts = self.c.Ts
            if cond.times and any(math.floor(ti / Ts + 0.5) == k for ti in cond.times if ti > 0):
                return True
            if cond.period is not None and k > 0:
                P, off = cond.period / Ts, cond.offset / Ts
                m = math.floor((k - off) / P + 0.5)
                return m >= 1 and math.floor(off + m * P + 0.5) == k
            return False
        raise ModelError(
            f"sampled resets support ZeroCrossing and FixedInstants conditions, got {type(cond).__name__}"
        )

    def update(self, t: float, e: float, r: float, xp: NDArray[np.float64]) -> tuple[float, bool]:
        K, c = self.c.model, self.c
        q = np.array(
            [f.step(0.0, self.states[i], self.dtype)[0] for i, f in enumerate(c.filters)], dtype=float
        )
        x = c.loop_inverse @ (c.feedthrough * K.B_r * e + q + self.offset)
        v = K.A_r @ x + K.B_r * e
        for i, f in enumerate(c.filters):
            _, self.states[i] = f.step(float(v[i]), self.states[i], self.dtype)
        es = e
        if c.trigger is not None:
            es, self.trigger_state = c.trigger.step(e, self.trigger_state, self.dtype)
        fired = self._fires(float(es))
        if fired:
            target = K.reset(ResetContext(t, r, e, x.copy(), np.asarray(xp, dtype=float)))
            rule = c.rule
            for i in np.nonzero(K.reset_mask)[0].tolist():
                f = c.filters[i]
                if rule is not None:
                    assert isinstance(f, DiffusiveFilter)
                    self.states[i] = f.reset(self.states[i], float(x[i]), float(target[i]), rule)
                elif self.c.memory == "restart":
                    self.states[i] = self.c.filters[i].initial_state(self.dtype)
                    self.offset[i] = target[i]
                else:
                    self.offset[i] += target[i] - x[i]
                x[i] = target[i]
        self.k += 1
        u = float(np.dot(K.C_r, x) + K.D_r * e + K.feedforward * r)
        return u, fired


def _memory(memory: Any, tol: float | None) -> tuple[str, float]:
    """A discrete memory name (and the diffusive tolerance) from a name or a ``Diffusive`` policy."""
    from frachybrid.hybrid.diffusive import Diffusive

    if isinstance(memory, Diffusive):
        if tol is not None:
            raise ModelError("give the tolerance once: in Diffusive(tol=...) or as tol=, not both")
        return f"diffusive-{memory.rule}", memory.tol
    if not isinstance(memory, str) or memory not in DISCRETE_MEMORY:
        raise ModelError(f"memory must be one of {DISCRETE_MEMORY} or a Diffusive policy, got {memory!r}")
    if tol is not None and rule_of(memory) is None:
        raise ModelError(f"tol applies to a diffusive memory, not memory = {memory!r}")
    return memory, 1e-7 if tol is None else float(tol)


def discretize_reset(
    C: Any,
    Ts: float,
    method: DiscretizationMethod,
    memory: Any = "restart",
    band: tuple[float, float] | None = None,
    horizon: float | None = None,
    tol: float | None = None,
) -> DiscreteResetController:
    """Sample a reset controller (see the module docstring); used by :func:`frachybrid.discretize`
    (``band``: each state's filter is checked over it, see :func:`frachybrid.discretize`).

    ``memory`` is a name of :data:`DISCRETE_MEMORY` or a :class:`~frachybrid.Diffusive` policy; a
    diffusive memory samples every state's integrator as its diffusive modes over ``horizon``
    seconds (default :data:`HORIZON_SAMPLES` periods) within ``tol`` (default 1e-7)."""
    from frachybrid.models.transfer import FractionalTransferFunction

    memory, tol_ = _memory(memory, tol)
    diffusive = rule_of(memory) is not None
    if horizon is not None and not diffusive:
        raise ModelError(f"horizon applies to a diffusive memory, not memory = {memory!r}")
    H = None
    if diffusive:
        H = Ts * HORIZON_SAMPLES if horizon is None else horizon
        H = _checks.real(H, "horizon (s)", ModelError, low=Ts, low_open=True)
    filters: list[DiscreteController | DiffusiveFilter] = []
    for i in range(C.nstates):
        a = float(C.alpha[i])
        if H is not None:
            filters.append(diffusive_filter(a, Ts, H, tol_))
            continue
        F = FractionalTransferFunction(((1.0, 0.0),), ((1.0, a),))
        filters.append(discretize(F, Ts, method, band=band))
    trigger = None if C.shaping is None else discretize(C.shaping, Ts, method, band=band)
    out = DiscreteResetController(C, Ts, method, tuple(filters), memory, trigger, H)
    M = np.eye(C.nstates) - out.feedthrough[:, None] * np.asarray(C.A_r)
    if np.linalg.cond(M) > 1e12:
        raise ModelError(
            f"Ts = {Ts:g} s: the sample's equation (I - diag(d) A_r) x = ... is singular (d, the "
            f"integrators' feedthrough, = {out.feedthrough.tolist()}); use a smaller Ts"
        )
    return out
