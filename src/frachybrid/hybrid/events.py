"""Events of a hybrid loop: one protocol for reset conditions and switching rules.

An :class:`EventSource` says *when* something happens and *what* happens:

``scheduled(t_final, n_modes)``
    Instants known in advance, each with a payload (a switching schedule's next mode,
    a periodic reset).
``indicator(mode)``
    A state event checked at every step: a :class:`Crossing` (a signed indicator that must change
    sign strictly, in a direction) or a :class:`BecomesTrue` (a boolean predicate that turns
    true).  A crossing of a *linear* loop signal (``"e"``, ``"y"``, ``"u"``) is detected inside
    the compiled kernels; any other indicator is evaluated step by step in Python.
``apply(ctx, payload)``
    The event itself: a reset map, a mode change.

The simulator knows nothing else about events: a new reset condition or switching rule is one
subclass (of :class:`~frachybrid.hybrid.reset_controllers.ResetCondition` or
:class:`~frachybrid.hybrid.switching.SwitchingRule`), and :func:`frachybrid.simulate` is not edited.

Events fire once: a crossing needs a strict sign change between non-zero values observed after the
previous event, so an indicator held exactly at zero by a reset, or one that returns to its former
sign (as the error after a Clegg reset), never re-fires.  A predicate must become false before it
can fire again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import ModelError
from frachybrid.timesim import indicator as layout

if TYPE_CHECKING:
    from frachybrid.hybrid.loop import Loop


kernels = lazy_module("frachybrid.timesim.kernels")
__all__ = [
    "LINEAR_SIGNALS",
    "BecomesTrue",
    "Breakpoints",
    "Crossing",
    "EventContext",
    "EventSource",
    "IsTrue",
    "Outcome",
]

#: Loop signals that are linear in the closed-loop state (their crossings are detected in compiled code).
LINEAR_SIGNALS = ("e", "y", "u", "e_s")
Direction = Literal["either", "rising", "falling"]
_DIRECTION_CODE = {"either": 0.0, "rising": 1.0, "falling": -1.0}


@dataclass(frozen=True)
class Crossing:
    """A signed indicator that fires when it crosses ``level`` (strictly, between non-zero values).

    Parameters
    ----------
    signal : {"e", "y", "u", "e_s"}, optional
        A linear loop signal (error, output, control, reset trigger ``e_s``: ``C_s e`` with a
        controller's shaping filter, else ``e``): detected in compiled code and located at
        the flow's order (bisection on the exact flow for integer-order loops, quadratic interpolation
        for the fractional solver).
    fn : callable, optional
        Instead of ``signal``: ``fn(t, signals) -> float`` of the time (s) and the loop signals
        ``r, y, u, e, d, n``, evaluated at every step and located by quadratic interpolation.
    level : float
        The crossing level (the indicator is ``signal - level``).
    direction : {"either", "rising", "falling"}
        Which sign changes count (``"rising"``: from below ``level`` to above).

    Examples
    --------
    >>> from frachybrid.hybrid.events import Crossing
    >>> c = Crossing("y", level=0.8, direction="rising")  # y rising through 0.8
    >>> c.is_linear, c.direction_code
    (True, 1.0)
    """

    signal: str | None = "e"
    fn: Callable[[float, Mapping[str, float]], float] | None = None
    level: float = 0.0
    direction: Direction = "either"

    def __post_init__(self) -> None:
        if self.fn is not None:
            if not callable(self.fn):
                raise ModelError(f"Crossing.fn must be callable, got {type(self.fn).__name__}")
            object.__setattr__(self, "signal", None)
        elif self.signal not in LINEAR_SIGNALS:
            raise ModelError(
                f"Crossing.signal must be one of {LINEAR_SIGNALS} (or give fn), got {self.signal!r}"
            )
        if not isinstance(self.direction, str) or self.direction not in _DIRECTION_CODE:
            raise ModelError(f"direction must be 'either', 'rising' or 'falling', got {self.direction!r}")
        number = isinstance(self.level, (int, float, np.integer, np.floating))
        lv = float(self.level) if number and not isinstance(self.level, (bool, np.bool_)) else math.nan
        if not math.isfinite(lv):
            raise ModelError(f"Crossing.level must be a finite number, got {self.level!r}")
        object.__setattr__(self, "level", lv)

    @property
    def direction_code(self) -> float:
        """0 (either), +1 (rising), -1 (falling), as the kernels encode it."""
        return _DIRECTION_CODE[self.direction]

    @property
    def is_linear(self) -> bool:
        """Detected in compiled code (a linear loop signal)."""
        return self.fn is None


@dataclass(frozen=True)
class BecomesTrue:
    """A boolean predicate ``fn(t, signals) -> bool`` that fires when it turns true (located to the step).

    An edge: one suppressed by the dwell is consumed, and the predicate must turn false again.

    Parameters
    ----------
    fn : callable
        ``fn(t, signals) -> bool`` with ``t`` in seconds and ``signals`` the loop signals at ``t``.

    Examples
    --------
    >>> from frachybrid.hybrid.events import BecomesTrue
    >>> b = BecomesTrue(lambda t, s: s["e"] > 0.5)  # fires when e > 0.5 turns true
    """

    fn: Callable[[float, Mapping[str, float]], bool]

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ModelError(f"BecomesTrue.fn must be callable, got {type(self.fn).__name__}")


@dataclass(frozen=True)
class IsTrue:
    """A boolean predicate that fires at the first step where it holds and the dwell has passed.

    A level: a request made during the dwell waits for its end (a switching rule asking for
    another mode keeps asking).
    """

    fn: Callable[[float, Mapping[str, float]], bool]

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ModelError(f"IsTrue.fn must be callable, got {type(self.fn).__name__}")


Indicator = Crossing | BecomesTrue | IsTrue


@dataclass(frozen=True)
class EventContext:
    """What an event may use: time (s), closed-loop state ``[x_p, x_c]``, mode, loop signals, the loop.

    Parameters
    ----------
    t : float
        Time of the event (s).
    state : ndarray
        Closed-loop state ``[x_p, x_c]`` just before the event.
    mode : int
        Plant mode.
    signals : mapping
        Loop signals ``r, y, u, e, d, n`` at ``t``.
    loop : Loop

    Examples
    --------
    >>> import numpy as np
    >>> import frachybrid as fh
    >>> from frachybrid.hybrid.events import EventContext
    >>> loop = fh.Loop("1/(s+1)", fh.clegg(1.0))
    >>> ctx = EventContext(1.0, np.zeros(2), 0, {"e": 0.0, "r": 1.0}, loop)
    >>> fh.ZeroCrossing().apply(ctx, None).state.tolist()  # the reset state set to 0
    [0.0, 0.0]
    """

    t: float
    state: NDArray[np.float64]
    mode: int
    signals: Mapping[str, float]
    loop: Loop


@dataclass(frozen=True)
class Outcome:
    """The closed-loop state and plant mode right after an event.

    Parameters
    ----------
    state : ndarray
        Closed-loop state ``[x_p, x_c]`` right after the event.
    mode : int
        Plant mode after the event.
    kind : str, optional
        What to record the event as (default the source's kind; ``""`` records nothing).

    Examples
    --------
    >>> import numpy as np
    >>> from frachybrid.hybrid.events import Outcome
    >>> o = Outcome(np.array([1.0, 0.0]), 1)  # the state and the plant mode after an event
    >>> o.mode
    1
    """

    state: NDArray[np.float64]
    mode: int
    #: What the event is recorded as, when not the source's ``kind`` (a sample at which a sampled
    #: reset controller reset is recorded as ``"reset"``); ``""`` records nothing.
    kind: str | None = None


class EventSource:
    """Base class of everything that can interrupt the flow of a hybrid loop.

    Extension contract: override any of :meth:`scheduled` and :meth:`indicator`, and :meth:`apply`.
    ``kind`` names the event in results (``"reset"``, ``"switch"``); ``min_dwell`` (s) suppresses
    events of this source closer than that to its previous one (counted in the result).

    Examples
    --------
    >>> import frachybrid as fh
    >>> [type(s).__name__ for s in fh.Loop("1/(s+1)", fh.clegg(1.0)).event_sources()]  # resets, switches
    ['ZeroCrossing', 'Schedule']
    """

    kind: ClassVar[str] = "event"
    min_dwell: float = 0.0

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, Any]]:
        """Instants ``(time in s, payload)`` in ``(0, t_final)`` known before the simulation."""
        return []

    def indicator(self, mode: int) -> Indicator | None:
        """The state event to watch while the plant is in ``mode`` (``None``: none)."""
        return None

    def apply(self, ctx: EventContext, payload: Any) -> Outcome:
        """What happens at the event; ``payload`` is the scheduled payload or ``None`` for a state event."""
        return Outcome(ctx.state, ctx.mode)


@dataclass(frozen=True)
class Breakpoints(EventSource):
    """Jumps of the exogenous signals (reference steps): segment boundaries, nothing is applied."""

    times: tuple[float, ...] = ()
    kind: ClassVar[str] = "break"

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, Any]]:
        """The jump instants inside the horizon."""
        return [(t, None) for t in self.times if 0 < t < t_final]


# ----------------------------------------------------------------------------- detection
@dataclass
class Watch:
    """The running detection state of one source: its indicator, dwell and once-only memory."""

    source: EventSource
    indicator: Indicator | None = None
    state: NDArray[np.float64] = field(default_factory=lambda: np.zeros(layout.IND_SIZE))
    pred_state: bool = False
    last_event: float = -math.inf
    dwell: float = 0.0

    def arm(self, indicator: Indicator | None, dwell: float) -> None:
        """Watch ``indicator`` from now on (sign memory cleared)."""
        self.indicator = indicator
        self.dwell = dwell
        suppressed = self.state[layout.IND_SUPPRESSED]
        self.state[:] = 0.0
        self.state[layout.IND_SUPPRESSED] = suppressed
        if isinstance(indicator, Crossing):
            self.state[layout.IND_ACTIVE] = 1.0
            self.state[layout.IND_DIRECTION] = indicator.direction_code
        self.state[layout.IND_DWELL_UNTIL] = self.last_event + dwell
        self.pred_state = False

    def fired(self, t: float) -> None:
        """An event of this source happened at ``t``: the sign is re-established by what follows."""
        self.last_event = t
        self.state[layout.IND_LAST_SIGN] = 0.0
        self.state[layout.IND_DWELL_UNTIL] = t + self.dwell

    def in_dwell(self, t: float) -> bool:
        """Whether ``t`` (s) falls inside the dwell after the last event (the compiled scans' test)."""
        return t < self.state[layout.IND_DWELL_UNTIL]

    def suppress(self, sign: float) -> None:
        """A firing sample whose located instant falls inside the dwell: count it and consume it
        (the crossing's new ``sign`` becomes the memory; a predicate must turn false again)."""
        self.state[layout.IND_SUPPRESSED] += 1.0
        if isinstance(self.indicator, Crossing):
            self.state[layout.IND_LAST_SIGN] = sign
        elif isinstance(self.indicator, BecomesTrue):
            self.pred_state = True

    def set_dwell(self, dwell: float) -> None:
        """Use a (longer) dwell from now on (Zeno regularisation)."""
        self.dwell = dwell
        self.state[layout.IND_DWELL_UNTIL] = self.last_event + dwell

    @property
    def suppressed(self) -> int:
        """Crossings suppressed by the dwell so far."""
        return int(self.state[layout.IND_SUPPRESSED])

    def _values(
        self, t: NDArray[np.float64], signals: Mapping[str, NDArray[np.float64]]
    ) -> NDArray[np.float64]:
        ind = self.indicator
        assert isinstance(ind, Crossing)
        if ind.fn is None:
            return np.ascontiguousarray(signals[str(ind.signal)] - ind.level, dtype=float)
        out = np.empty(t.size)
        for k in range(t.size):
            out[k] = (
                float(ind.fn(float(t[k]), {name: float(v[k]) for name, v in signals.items()})) - ind.level
            )
        if not np.all(np.isfinite(out)):
            raise ModelError("a Crossing indicator function returned a non-finite value")
        return out

    def scan(
        self,
        t: NDArray[np.float64],
        signals: Mapping[str, NDArray[np.float64]],
        first: int,
        last: int,
        scales: Mapping[str, NDArray[np.float64]] | None = None,
    ) -> int | None:
        """Index in ``[first, last)`` of the first firing sample (the state advances up to it), else None.

        ``scales`` gives the round-off scale of the linear signals (values within
        ``layout.ZERO_BAND`` of it count as zero)."""
        ind = self.indicator
        if ind is None or first >= last:
            return None
        if isinstance(ind, Crossing):
            vals = self._values(t, signals)
            if ind.fn is None and scales is not None:
                sc = np.ascontiguousarray(scales[str(ind.signal)] + abs(ind.level))
            else:
                sc = np.zeros(t.size)
            k = kernels.crossing_scan(vals, sc, np.ascontiguousarray(t), first, last, self.state)
            return None if k < 0 else int(k)
        if isinstance(ind, IsTrue):
            for k in range(first, last):
                if t[k] >= self.last_event + self.dwell and bool(
                    ind.fn(float(t[k]), {name: float(v[k]) for name, v in signals.items()})
                ):
                    return k
            return None
        st = self.pred_state
        for k in range(first, last):
            val = bool(ind.fn(float(t[k]), {name: float(v[k]) for name, v in signals.items()}))
            if val and not st:
                if t[k] < self.last_event + self.dwell:
                    self.state[layout.IND_SUPPRESSED] += 1.0
                else:
                    self.pred_state = True
                    return k
            st = val
        self.pred_state = st
        return None

    def snapshot(self) -> tuple[NDArray[np.float64], bool]:
        """The detection state, to rescan after a rollback."""
        return self.state.copy(), self.pred_state

    def restore(self, snap: tuple[NDArray[np.float64], bool]) -> None:
        """Back to a :meth:`snapshot`."""
        self.state[:] = snap[0]
        self.pred_state = snap[1]


class Watcher:
    """All sources of a loop, scanned together: the earliest firing sample wins.

    :attr:`primary` is the first source whose indicator is a crossing of a linear signal: the
    flows check it inside their compiled kernels to stop at once (a hint; detection is
    authoritative here).
    """

    def __init__(self, sources: list[EventSource], dwells: list[float]) -> None:
        self.watches = [Watch(s) for s in sources]
        self.dwells = dwells

    def arm(self, mode: int) -> None:
        """Watch the indicators of ``mode`` (at the start and after every switch)."""
        for w, dwell in zip(self.watches, self.dwells, strict=True):
            w.arm(w.source.indicator(mode), max(dwell, w.dwell))

    @property
    def primary(self) -> Watch | None:
        """The watch checked in compiled code, if any."""
        for w in self.watches:
            if isinstance(w.indicator, Crossing) and w.indicator.is_linear:
                return w
        return None

    @property
    def python_evaluated(self) -> bool:
        """True if an indicator is not the compiled primary one (scanned in Python after each chunk)."""
        primary = self.primary
        return any(w.indicator is not None and w is not primary for w in self.watches)

    @property
    def needed_signals(self) -> bool:
        """True if any watch has an indicator."""
        return any(w.indicator is not None for w in self.watches)

    def scan(
        self,
        t: NDArray[np.float64],
        signals: Mapping[str, NDArray[np.float64]],
        first: int,
        scales: Mapping[str, NDArray[np.float64]] | None = None,
    ) -> tuple[int, Watch] | None:
        """The first firing sample at index ``>= first`` and its watch (the others stop just before it)."""
        snaps = [w.snapshot() for w in self.watches]
        hits = [w.scan(t, signals, first, t.size, scales) for w in self.watches]
        found = [(k, i) for i, k in enumerate(hits) if k is not None]
        if not found:
            return None
        k_star, i_star = min(found)
        for i, w in enumerate(self.watches):
            if i != i_star:  # advance the others exactly to just before the event
                w.restore(snaps[i])
                w.scan(t, signals, first, k_star, scales)
        return k_star, self.watches[i_star]

    @property
    def suppressed(self) -> int:
        """Suppressed state events of all sources."""
        return sum(w.suppressed for w in self.watches)
