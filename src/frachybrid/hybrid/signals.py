"""Exogenous signals of a loop: reference, output disturbance, measurement noise.

A signal is evaluated on time arrays; piecewise-constant signals also report
their breakpoints, which the simulator turns into segment boundaries so that a
jump is never smeared across a time step.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError

__all__ = ["Constant", "FunctionSignal", "PiecewiseConstant", "Sampled", "Signal", "Sine", "as_signal"]


class Signal:
    """Base class: ``__call__(t)`` (right-continuous), ``left(t)`` and ``breakpoints``."""

    breakpoints: tuple[float, ...] = ()

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        raise NotImplementedError

    def left(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Left limit (equal to the value except at breakpoints)."""
        return self(t)

    def into(self, t: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        """Write the values at ``t`` into ``out`` (a column of the simulator's exogenous samples)."""
        out[:] = self(t)

    def at(self, t: float, left: bool = False) -> float:
        """The value at one time ``t`` (s), or its left limit: what the simulator asks at each event
        (the same number as the array methods give)."""
        tt = np.array([t])
        return float((self.left(tt) if left else self(tt))[0])


@dataclass(frozen=True)
class Constant(Signal):
    """A constant (a step from ``t = 0``)."""

    value: float

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.full(np.shape(t), self.value, dtype=float)

    def into(self, t: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        """Fill ``out`` with the value (no array per call: the simulator asks at every event)."""
        out[:] = self.value

    def at(self, t: float, left: bool = False) -> float:
        """The value (at any time)."""
        return float(self.value)


@dataclass(frozen=True)
class PiecewiseConstant(Signal):
    """``values[k]`` on ``[times[k], times[k+1])``; ``times[0]`` must be 0 (seconds).

    The arrays and the breakpoints are formed once (the simulator asks at every segment: forming
    them per call made 1 kHz noise over 8 s quadratic, 40 s against 5.6 s without noise)."""

    times: tuple[float, ...]
    values: tuple[float, ...]
    _t: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _v: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    _breaks: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _tl: list[float] = field(init=False, repr=False, compare=False)  # the same, as Python floats
    _vl: list[float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.times) != len(self.values) or not self.times:
            raise ModelError("times and values must have the same non-zero length")
        t = np.asarray(self.times, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ModelError(f"times must start at 0 and increase, got {_checks.show(self.times)}")
        if not np.all(np.isfinite(v)):
            raise ModelError("values must be finite")
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_v", v)
        object.__setattr__(self, "_breaks", tuple(self.times[1:]))
        object.__setattr__(self, "_tl", [float(x) for x in t])
        object.__setattr__(self, "_vl", [float(x) for x in v])

    @property
    def breakpoints(self) -> tuple[float, ...]:  # type: ignore[override]
        """The switching times after 0."""
        return self._breaks

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        idx = np.searchsorted(self._t, t, side="right") - 1
        return self._v[np.maximum(idx, 0)]

    def into(self, t: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        """Write the values at ``t`` into ``out`` (no array of the whole signal per call)."""
        idx = np.searchsorted(self._t, t, side="right") - 1
        out[:] = self._v[np.maximum(idx, 0)]

    def left(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Value just before ``t``."""
        idx = np.searchsorted(self._t, t, side="left") - 1
        return self._v[np.maximum(idx, 0)]

    def at(self, t: float, left: bool = False) -> float:
        """The value at ``t`` (or its left limit) by bisection on the times (no arrays)."""
        i = (bisect.bisect_left if left else bisect.bisect_right)(self._tl, t) - 1
        return self._vl[max(i, 0)]


@dataclass(frozen=True)
class Sine(Signal):
    """``offset + amplitude · sin(omega t + phase)`` (t in s, ``omega`` in rad/s, ``phase`` in rad).

    A named signal rather than a function of ``t``: the compiled event path
    (:mod:`frachybrid.hybrid.compiled_events`) evaluates it in its kernel, so a describing function
    simulated on a reset element runs its resets there.

    Examples
    --------
    >>> import numpy as np
    >>> from frachybrid.hybrid.signals import Sine
    >>> Sine(2.0, np.pi)(np.array([0.0, 0.5])).round(12).tolist()  # 2 sin(π t)
    [0.0, 2.0]
    """

    amplitude: float
    omega: float
    phase: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _checks.real(self.amplitude, "amplitude"))
        object.__setattr__(self, "omega", _checks.real(self.omega, "omega (rad/s)"))
        object.__setattr__(self, "phase", _checks.real(self.phase, "phase (rad)"))
        object.__setattr__(self, "offset", _checks.real(self.offset, "offset"))

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(
            self.offset + self.amplitude * np.sin(self.omega * np.asarray(t, dtype=float) + self.phase)
        )

    def at(self, t: float, left: bool = False) -> float:
        """The value at ``t`` (s): continuous, so the left limit is the value."""
        return float(self.offset + self.amplitude * math.sin(self.omega * t + self.phase))


@dataclass(frozen=True)
class Sampled(Signal):
    """Samples ``values`` at ``times``, linearly interpolated (held constant outside)."""

    times: NDArray[np.float64]
    values: NDArray[np.float64]

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.interp(t, self.times, self.values)


@dataclass(frozen=True)
class FunctionSignal(Signal):
    """A user function of the time array."""

    fn: Callable[[NDArray[np.float64]], ArrayLike]

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        tt = np.asarray(t, dtype=float)
        raw = _checks.real_array(self.fn(tt), "signal function value", finite=False)
        try:
            out = np.broadcast_to(raw, tt.shape).copy()
        except ValueError:
            raise ModelError(
                f"signal function returned shape {raw.shape} for a time array of shape {tt.shape}"
            ) from None
        if not np.all(np.isfinite(out)):
            bad = float(tt[np.argmax(~np.isfinite(out))]) if out.ndim else 0.0
            raise ModelError(f"signal function returned non-finite values (first at t = {bad:g} s)")
        return out


def as_signal(value: Any, name: str) -> Signal:
    """Coerce a number, ``(times, values)`` profile, sampled array pair or callable to a :class:`Signal`.

    * a number: :class:`Constant`;
    * ``Signal``: itself;
    * a callable: :class:`FunctionSignal`;
    * ``("steps", times, values)`` or a dict ``{"times": ..., "values": ...}``: :class:`PiecewiseConstant`;
    * ``("sine", amplitude, omega)`` or ``("sine", amplitude, omega, phase)``: :class:`Sine`
      (``omega`` in rad/s, ``phase`` in rad);
    * ``(times, values)`` arrays: :class:`Sampled`.
    """
    if value is None:
        return Constant(0.0)
    if isinstance(value, Signal):
        return value
    if _checks.is_number(value):
        return Constant(_checks.real(value, name))
    if callable(value):
        return FunctionSignal(value)
    if isinstance(value, dict):
        if set(value) != {"times", "values"}:
            raise ModelError(
                f"{name}: a step profile is a dict with keys 'times' and 'values', got {sorted(value)}"
            )
        return _steps(value["times"], value["values"], name)
    if isinstance(value, tuple) and len(value) == 3 and isinstance(value[0], str) and value[0] == "steps":
        return _steps(value[1], value[2], name)
    if isinstance(value, tuple) and value and isinstance(value[0], str) and value[0] == "sine":
        if len(value) not in (3, 4):
            raise ModelError(
                f"{name}: a sine is ('sine', amplitude, omega[, phase]), got {_checks.show(value)}"
            )
        return Sine(*value[1:])
    if isinstance(value, tuple) and len(value) == 2:
        t = _checks.real_array(value[0], f"{name} times", ndim=1)
        v = _checks.real_array(value[1], f"{name} values", ndim=1)
        if t.shape != v.shape or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ModelError(
                f"{name}: a sampled signal needs at least two increasing times and as many values, "
                f"got {t.size} times and {v.size} values"
            )
        return Sampled(t, v)
    raise ModelError(f"{name}: cannot interpret {type(value).__name__} {_checks.show(value)} as a signal")


def _steps(times: Any, values: Any, name: str) -> PiecewiseConstant:
    t = _checks.real_array(times, f"{name} times", ndim=1)
    v = _checks.real_array(values, f"{name} values", ndim=1)
    return PiecewiseConstant(tuple(t.tolist()), tuple(v.tolist()))
