"""Switched plants and switching rules.

State carried across a switch (documented choice)
-------------------------------------------------
Every subsystem is realised with the same number of states and orders; the
state vector is carried unchanged.  Subsystems whose numerator is a constant
(``b/D(s)``, e.g. the vehicle's ``4.39/(s+0.1746)``) are realised in *output
coordinates*: ``x_1 = y``, ``D^{q_1} x_1 = x_2``, … with the gain in ``B``, so the
output (the velocity) and its fractional derivatives are continuous across a
switch.  Other numerators use :func:`~frachybrid.models.statespace.realize`
and the output may jump at a switch; the result records every switch.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError
from frachybrid.frequency.response import as_ftf
from frachybrid.hybrid.events import EventContext, EventSource, IsTrue, Outcome
from frachybrid.models.statespace import FractionalStateSpace, realize

__all__ = [
    "RandomSwitching",
    "Schedule",
    "SignalRule",
    "SwitchedPlant",
    "SwitchingRule",
    "output_realization",
]


def output_realization(G: Any) -> FractionalStateSpace:
    """Realisation with ``y = x_1`` for constant-numerator plants; :func:`realize` otherwise.

    A :class:`FractionalStateSpace` is returned unchanged; a python-control
    ``StateSpace`` is converted to a transfer function first.
    """
    if isinstance(G, FractionalStateSpace):
        return G
    g = as_ftf(G, "plant")
    sys = realize(g)
    if len(g.num) == 1 and g.num[0][1] == 0.0 and sys.nstates > 0:
        # realize gives y = c x_1 with B = e_n / lead: move the gain c into B
        c = float(sys.C[0, 0])
        if np.allclose(sys.C[0, 1:], 0.0) and c != 0.0:
            C = np.zeros(sys.nstates)
            C[0] = 1.0
            return FractionalStateSpace(sys.A, sys.B[:, 0] * c, C, sys.D, sys.alpha)
    return sys


class SwitchingRule(EventSource):
    """Base class of switching rules (an :class:`~frachybrid.hybrid.events.EventSource`).

    Extension contract: give switches known in advance by :meth:`scheduled` (``(time, mode)``
    pairs), and/or a state-dependent rule by overriding :meth:`decide` and setting
    ``is_state_dependent``; its indicator is "``decide`` asks for another mode", evaluated at every
    step and located to the step.  :meth:`apply` changes the plant's mode (the state is carried
    unchanged, see the module docstring).

    Examples
    --------
    >>> import frachybrid as fh
    >>> isinstance(fh.Schedule((1.0,), (1,)), fh.SwitchingRule)
    True
    """

    kind: ClassVar[str] = "switch"
    initial_mode: int = 0
    min_dwell: float = 0.0

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, Any]]:
        """Switches known in advance on ``[0, t_final]``: ``(time, new mode)``."""
        return []

    def decide(self, t: float, signals: dict[str, float], mode: int) -> int:
        """Mode at ``t`` given the loop signals ``r, y, u, e`` (state-dependent rules)."""
        return mode

    @property
    def is_state_dependent(self) -> bool:
        """True if :meth:`decide` must be evaluated during the simulation."""
        return False

    def indicator(self, mode: int) -> IsTrue | None:
        """For state-dependent rules: ``decide(t, signals, mode) != mode`` (a request waits out the dwell)."""
        if not self.is_state_dependent:
            return None
        return IsTrue(lambda t, sig: self.decide(t, dict(sig), mode) != mode)

    def apply(self, ctx: EventContext, payload: Any) -> Outcome:
        """Switch to the scheduled mode, or to the one :meth:`decide` asks for."""
        new = int(payload) if payload is not None else self.decide(ctx.t, dict(ctx.signals), ctx.mode)
        n_modes = ctx.loop.plant.n_modes
        if not 0 <= new < n_modes:
            raise ModelError(
                f"switching rule asked for mode {new} at t = {ctx.t:g} s; the plant has {n_modes}"
            )
        return Outcome(ctx.state, new)


@dataclass(frozen=True)
class Schedule(SwitchingRule):
    """Explicit schedule: switch to ``modes[k]`` at ``times[k]`` seconds (``initial_mode`` before).

    Parameters
    ----------
    times : tuple of float
        Switching instants (s), increasing.
    modes : tuple of int
        Mode from each instant on.
    initial_mode : int
        Mode before the first instant.

    Examples
    --------
    >>> import frachybrid as fh
    >>> rule = fh.Schedule((1.0, 2.5), (1, 0))  # mode 1 from t = 1 s, mode 0 from 2.5 s
    """

    times: tuple[float, ...]
    modes: tuple[int, ...]
    initial_mode: int = 0

    def __post_init__(self) -> None:
        times = _checks.real_array(self.times, "times (s)", ndim=1)
        object.__setattr__(self, "times", tuple(times.tolist()))
        if isinstance(self.modes, (str, bytes)) or not hasattr(self.modes, "__iter__"):
            raise ModelError(f"modes: expected a sequence of integers, got {_checks.show(self.modes)}")
        object.__setattr__(
            self, "modes", tuple(_checks.integer(m, f"modes[{k}]", low=0) for k, m in enumerate(self.modes))
        )
        object.__setattr__(self, "initial_mode", _checks.integer(self.initial_mode, "initial_mode", low=0))
        if len(self.times) != len(self.modes):
            raise ModelError(
                f"times and modes must have the same length, got {len(self.times)} and {len(self.modes)}"
            )
        if any(b <= a for a, b in zip(self.times[:-1], self.times[1:], strict=True)):
            raise ModelError(f"switching times must increase, got {self.times}")

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, int]]:
        """The given switches inside the horizon."""
        for m in (*self.modes, self.initial_mode):
            if not 0 <= m < n_modes:
                raise ModelError(f"mode {m} out of range for {n_modes} subsystems")
        return [(t, m) for t, m in zip(self.times, self.modes, strict=True) if 0 < t < t_final]


@dataclass(frozen=True)
class RandomSwitching(SwitchingRule):
    """Random switching: dwell ``min_dwell + Exponential(mean_dwell)``, next mode uniform among the others.

    Deterministic for a given ``seed`` (numpy ``default_rng``).

    Parameters
    ----------
    mean_dwell : float
        Mean of the exponential part of the dwell (s).
    min_dwell : float
        Smallest dwell (s).
    seed : int
        Seed of numpy's ``default_rng``.
    initial_mode : int
        Mode at ``t = 0``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> P = fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], fh.RandomSwitching(mean_dwell=2.0, seed=1))
    >>> r = fh.simulate(fh.Loop(P, fh.pid(1.0, 1.0)), 20.0, 1e-2)
    >>> sorted(set(r.mode.tolist())) == [0, 1]
    True
    """

    mean_dwell: float
    min_dwell: float = 0.0
    seed: int = 0
    initial_mode: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean_dwell", _checks.positive(self.mean_dwell, "mean_dwell (s)"))
        object.__setattr__(self, "min_dwell", _checks.real(self.min_dwell, "min_dwell (s)", low=0.0))
        object.__setattr__(self, "seed", _checks.integer(self.seed, "seed", low=0))
        object.__setattr__(self, "initial_mode", _checks.integer(self.initial_mode, "initial_mode", low=0))

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, int]]:
        """Draw the switching times and modes."""
        rng = np.random.default_rng(self.seed)
        out: list[tuple[float, int]] = []
        t = 0.0
        mode = self.initial_mode
        while True:
            t += self.min_dwell + rng.exponential(self.mean_dwell)
            if t >= t_final or n_modes < 2:
                return out
            choices = [m for m in range(n_modes) if m != mode]
            mode = int(choices[int(rng.integers(len(choices)))])
            out.append((t, mode))


@dataclass(frozen=True)
class SignalRule(SwitchingRule):
    """A state-dependent rule ``fn(t, signals, mode) -> mode`` with a minimum dwell time.

    ``signals`` holds the current ``r``, ``y``, ``u``, ``e``.  The rule is evaluated at
    every time step; a switch is located to the step (no interpolation) and is
    suppressed until ``min_dwell`` seconds have passed since the previous switch.

    Parameters
    ----------
    fn : callable
        ``fn(t, signals, mode) -> mode``.
    min_dwell : float
        Smallest time (s) between switches.
    initial_mode : int
        Mode at ``t = 0``.

    Examples
    --------
    The vehicle: throttle (mode 0) while the controller asks to accelerate,
    brake (mode 1) while it asks to decelerate, with hysteresis ``h``:

    >>> h = 0.01
    >>> rule = SignalRule(lambda t, s, m: (1 if s["u"] < -h else 0) if m == 0 else (0 if s["u"] > h else 1))
    """

    fn: Callable[[float, dict[str, float], int], int]
    min_dwell: float = 0.0
    initial_mode: int = 0

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ModelError(f"SignalRule.fn must be callable, got {type(self.fn).__name__}")
        object.__setattr__(self, "min_dwell", _checks.real(self.min_dwell, "min_dwell (s)", low=0.0))
        object.__setattr__(self, "initial_mode", _checks.integer(self.initial_mode, "initial_mode", low=0))

    def decide(self, t: float, signals: dict[str, float], mode: int) -> int:
        """Evaluate the user function (it must return an integer mode)."""
        return _checks.integer(self.fn(t, signals, mode), "mode returned by SignalRule.fn", low=0)

    @property
    def is_state_dependent(self) -> bool:
        """Always True."""
        return True


@dataclass(frozen=True, eq=False)
class SwitchedPlant:
    """A plant that switches among subsystems ``G_1..G_L`` under ``rule``.

    Parameters
    ----------
    subsystems : sequence of models
        Transfer functions, strings, fractional state space or python-control models.
    rule : SwitchingRule

    Examples
    --------
    >>> import frachybrid as fh
    >>> P = fh.SwitchedPlant(["4.39/(s+0.1746)", "-2.6/(s+0.1746)"], fh.Schedule((10.0,), (1,)))
    >>> P.n_modes
    2
    """

    subsystems: tuple[FractionalStateSpace, ...]
    rule: SwitchingRule
    models: tuple[Any, ...]

    def __init__(self, subsystems: Sequence[Any], rule: SwitchingRule) -> None:
        if isinstance(subsystems, (str, bytes)) or not isinstance(subsystems, Sequence):
            raise ModelError(f"subsystems must be a sequence of models, got {type(subsystems).__name__}")
        if len(subsystems) < 1:
            raise ModelError("a switched plant needs at least one subsystem")
        if not isinstance(rule, SwitchingRule):
            raise ModelError(f"rule must be a SwitchingRule, got {type(rule).__name__}")
        sys = tuple(output_realization(g) for g in subsystems)
        n = sys[0].nstates
        for k, s in enumerate(sys):
            if s.nstates != n or not np.array_equal(s.alpha, sys[0].alpha):
                raise ModelError(
                    f"subsystem {k} has states/orders {s.nstates}/{s.alpha.tolist()}, expected "
                    f"{n}/{sys[0].alpha.tolist()}: all subsystems need the same state structure"
                )
        object.__setattr__(self, "subsystems", sys)
        object.__setattr__(self, "rule", rule)
        object.__setattr__(self, "models", tuple(subsystems))

    @property
    def n_modes(self) -> int:
        """Number of subsystems."""
        return len(self.subsystems)

    @property
    def alpha(self) -> NDArray[np.float64]:
        """Orders of the plant states."""
        return np.asarray(self.subsystems[0].alpha)
