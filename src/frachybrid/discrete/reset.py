"""Sampled reset controllers: :class:`DiscreteResetController`.

A continuous reset controller ``D^α x = A_r x + B_r e``, ``u = C_r x + D_r e + K_ff r`` with diagonal
``A_r`` (independent states, as in every strategy of the paper) is sampled state by state: state
``i`` is the output of the discrete filter ``F_i ≈ 1/(s^α_i - a_ii)`` driven by ``B_r[i] e`` plus an
output offset ``o_i`` (zero until the first reset).

At every sample ``k``:

1. ``e_k`` is read; each filter advances with it, ``x_i = F_i(B_r[i] e)_k + o_i``;
2. the condition is evaluated at the sample: a zero crossing fires when the sign of ``e_k`` differs
   from the last non-zero sign in the continuous condition's direction; fixed instants fire at the
   sample nearest each instant (``round(t/Ts)``);
3. on a reset the target ``x⁺ = A_R x + B_R v`` is formed with the continuous reset map (``v`` = 0,
   ``K r/c_r``, the variable value, or state feedback on the plant states passed in), and each
   reset state takes it under the memory policy:

   ``"restart"`` (default)
       the filter state is cleared and ``o_i = x⁺_i``: the fractional integral starts again from
       the reset, the discrete counterpart of ``memory="restart"``;
   ``"keep"``
       the filter state (its memory of past errors) is kept and ``o_i`` absorbs the jump,
       ``o_i += x⁺_i - x_i``: the counterpart of ``memory="keep"``.

   For an integer-order state (``α = 1``) both give the same sequence under ``"gl"`` only (its
   integrator is a running sum of ``T e_k``).  The Tustin-based methods (``"tustin-cfe"``,
   ``"oustaloup-tustin"``) integrate by ``g (e_k + e_{k-1})`` (``g = T/2``, or ``tan(pT/2)/p``
   prewarped at ``p``): the filter state cleared by ``"restart"`` holds the pending ``g e_k``, so
   until the next reset the two differ by ``g·e_k``, ``k`` the last reset sample (the reset
   sample's half of the trapezoid);
4. ``u_k = C_r x + D_r e_k + K_ff r_k``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid.discrete.controller import DiscreteController, discretize
from frachybrid.discrete.methods import DiscretizationMethod
from frachybrid.errors import ModelError
from frachybrid.hybrid.reset_controllers import FixedInstants, ResetContext, ZeroCrossing
from frachybrid.hybrid.sampled import SampledController, SampleRunner

__all__ = ["DISCRETE_MEMORY", "SAMPLED_CONDITIONS", "DiscreteResetController", "discretize_reset"]

DISCRETE_MEMORY = ("restart", "keep")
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
    filters : tuple of DiscreteController
        ``F_i ≈ 1/(s^α_i - a_ii)``, one per state.
    memory : {"restart", "keep"}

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
    filters: tuple[DiscreteController, ...]
    memory: str = "restart"

    @property
    def reset_mask(self) -> NDArray[np.bool_]:
        """The states a reset changes."""
        return np.asarray(self.model.reset_mask)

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
        return (
            f"DiscreteResetController({self.model.name}, Ts={self.Ts:g}, {self.method.name}, "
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
        K = self.c.model
        x = np.empty(len(self.c.filters))
        for i, f in enumerate(self.c.filters):
            y, self.states[i] = f.step(K.B_r[i] * e, self.states[i], self.dtype)
            x[i] = y + self.offset[i]
        fired = self._fires(e)
        if fired:
            target = K.reset(ResetContext(t, r, e, x.copy(), np.asarray(xp, dtype=float)))
            for i in np.nonzero(K.reset_mask)[0].tolist():
                if self.c.memory == "restart":
                    self.states[i] = self.c.filters[i].initial_state(self.dtype)
                    self.offset[i] = target[i]
                else:
                    self.offset[i] += target[i] - x[i]
                x[i] = target[i]
        self.k += 1
        u = float(np.dot(K.C_r, x) + K.D_r * e + K.feedforward * r)
        return u, fired


def discretize_reset(
    C: Any,
    Ts: float,
    method: DiscretizationMethod,
    memory: str = "restart",
    band: tuple[float, float] | None = None,
) -> DiscreteResetController:
    """Sample a reset controller (see the module docstring); used by :func:`frachybrid.discretize`
    (``band``: each state's filter is checked over it, see :func:`frachybrid.discretize`)."""
    from frachybrid.models.transfer import FractionalTransferFunction

    if not isinstance(memory, str) or memory not in DISCRETE_MEMORY:
        raise ModelError(f"memory must be one of {DISCRETE_MEMORY}, got {memory!r}")
    A = np.asarray(C.A_r)
    if np.any(A - np.diag(np.diag(A))):
        raise ModelError("sampled reset controllers need a diagonal A_r (independent states)")
    filters = []
    for i in range(C.nstates):
        F = FractionalTransferFunction(((1.0, 0.0),), ((1.0, float(C.alpha[i])), (-float(A[i, i]), 0.0)))
        filters.append(discretize(F, Ts, method, band=band))
    return DiscreteResetController(C, Ts, method, tuple(filters), memory)
