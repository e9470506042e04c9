"""Results of hybrid simulations: typed event records and the simulation result."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from frachybrid.hybrid.growth import Growth
    from frachybrid.metrics import StepMetrics

__all__ = ["Event", "SimulationResult", "Zeno"]


@dataclass(frozen=True)
class Event:
    """A reset or a switch.

    Attributes
    ----------
    time : float
        Seconds.
    kind : {"reset", "switch"}
    state_before, state_after : ndarray
        Closed-loop state ``[x_p, x_c]`` just before and after.
    mode_before, mode_after : int
        Plant mode.

    Examples
    --------
    >>> import frachybrid as fh
    >>> ev = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 10.0, 1e-2).events[0]
    >>> ev.kind, round(ev.time, 6)  # the first reset, at 4π/(3√3) s
    ('reset', 2.418399)
    """

    time: float
    kind: Literal["reset", "switch"]
    state_before: NDArray[np.float64]
    state_after: NDArray[np.float64]
    mode_before: int
    mode_after: int


@dataclass(frozen=True)
class Zeno:
    """Events that accumulated (Zeno behaviour) or chattered, and what was done about it.

    Attributes
    ----------
    time : float
        When it was detected (s).
    count : int
        Events of that source up to then.
    kind : {"accumulating", "chattering"}
        Intervals shrinking geometrically towards ``limit``, or an event at (nearly) every step.
    action : {"regularize", "stop"}
        What followed (``"raise"`` raises :class:`~frachybrid.errors.ZenoError` instead).
    dwell : float
        Minimum time (s) between events of that source imposed from ``time`` on (``"regularize"``).
    limit : float
        The extrapolated accumulation time (s) of an accumulating sequence (``nan`` for chattering).
    source : str
        The kind of events (``"reset"``, ``"switch"``).

    Examples
    --------
    >>> import warnings
    >>> import frachybrid as fh
    >>> loop = fh.Loop("1/(s+1)", fh.clegg(1.0, condition=fh.FixedInstants(period=1e-4)))
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", fh.ZenoWarning)
    ...     r = fh.simulate(loop, 1.0, 1e-3)
    >>> r.zeno.kind, r.zeno.action
    ('chattering', 'regularize')
    """

    time: float
    count: int
    kind: Literal["accumulating", "chattering"]
    action: str
    dwell: float
    limit: float
    source: str


@dataclass(frozen=True)
class SimulationResult:
    """Time histories of a simulated loop.

    Attributes
    ----------
    t, r, y, u, e : ndarray
        Time (s), reference, output (with disturbance), control, error (on the noisy measurement).
        At an event the time appears twice: the values just before and just after.
    x_plant, x_controller : ndarray
        States, shape ``(len(t), n)``.
    mode : ndarray of int
        Active plant mode.
    events : tuple of Event
    suppressed_events : int
        Resets suppressed by ``min_dwell`` (time regularisation).
    events_truncated : bool
        True if ``max_events`` was reached (later events were not applied).
    settings : dict
        dt, horizon, method, memory semantics and options used, the solver's step counts
        (``solved_steps``, ``kept_steps``), and where events were handled: ``event_path``
        (``"compiled"`` when the compiled path committed instants, else ``"python: <why>"``, see
        :mod:`frachybrid.hybrid.compiled_events`) and
        ``compiled_instants`` (the event instants the compiled path committed).
    zeno : Zeno or None
        Set when events accumulated or chattered (a :class:`~frachybrid.errors.ZenoWarning` was issued).
    diverged : float or None
        The time (s) at which the run was stopped because a state became non-finite or exceeded
        the stated bound (a :class:`~frachybrid.errors.DivergenceWarning` was issued).
    growth : Growth or None
        Whether the output stayed bounded against the loop's own scale, with the closed-loop
        verdict of a linear time-invariant loop (:mod:`frachybrid.hybrid.growth`); a flagged growth
        also issued a :class:`~frachybrid.errors.DivergenceWarning`.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 10.0, 1e-2)
    >>> r.diverged is None, r.zeno is None, len(r.reset_times) > 0
    (True, True, True)
    """

    t: NDArray[np.float64]
    r: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    e: NDArray[np.float64]
    x_plant: NDArray[np.float64]
    x_controller: NDArray[np.float64]
    mode: NDArray[np.int64]
    events: tuple[Event, ...]
    suppressed_events: int = 0
    events_truncated: bool = False
    settings: dict[str, Any] = field(default_factory=dict)
    zeno: Zeno | None = None
    diverged: float | None = None
    growth: Growth | None = None

    @property
    def reset_times(self) -> NDArray[np.float64]:
        """Times of the resets (s)."""
        return np.array([ev.time for ev in self.events if ev.kind == "reset"])

    @property
    def switch_times(self) -> NDArray[np.float64]:
        """Times of the plant switches (s)."""
        return np.array([ev.time for ev in self.events if ev.kind == "switch"])

    def metrics(self, window: tuple[float, float] | None = None, **kwargs: Any) -> StepMetrics:
        """Performance metrics, a :class:`~frachybrid.metrics.StepMetrics` (see ``step_metrics``)."""
        from frachybrid.metrics import step_metrics

        resets = [ev for ev in self.events if ev.kind == "reset"]
        states = np.array([ev.state_after for ev in resets]) if resets else None
        kwargs.setdefault("dt", self.settings.get("dt"))
        return step_metrics(
            self.t,
            self.r,
            self.y,
            self.u,
            self.e,
            window=window,
            reset_times=self.reset_times,
            reset_states=states,
            **kwargs,
        )

    def plot(self, **kwargs: Any) -> Any:
        """Output, control and events; returns the figure."""
        from frachybrid.plotting.hybrid import simulation_plot

        return simulation_plot(self, **kwargs)

    def __repr__(self) -> str:
        """A one-line summary (the arrays stay in the attributes)."""
        st = self.settings
        return (
            f"SimulationResult(t = 0..{self.t[-1]:g} s, {self.t.size} samples, "
            f"memory {st.get('memory', '?')!r}, {self.reset_times.size} resets, "
            f"{self.switch_times.size} switches{', diverged' if self.diverged is not None else ''})"
        )

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html

        m = self.metrics()
        st = self.settings
        return summary_html(
            "SimulationResult",
            [
                ("t (s)", f"0 .. {self.t[-1]:g}, {self.t.size} samples"),
                ("memory / method", f"{st.get('memory', '?')} / {st.get('method', '?')}"),
                ("overshoot (%)", m["overshoot_pct"]),
                ("rise time (s)", m["rise_time"]),
                ("settling time (s)", m["settling_time"]),
                ("ISE (s)", m["ise"]),
                ("max |u|", m["max_u"]),
                ("limit cycle", bool(m["limit_cycle"]["detected"])),
                ("resets / switches", f"{self.reset_times.size} / {self.switch_times.size}"),
                ("events truncated", self.events_truncated),
                ("Zeno", "no" if self.zeno is None else f"{self.zeno.kind} at {self.zeno.time:g} s"),
                ("diverged at (s)", "no" if self.diverged is None else self.diverged),
                ("growth", "?" if self.growth is None else self.growth.verdict),
            ],
        )

    def to_pandas(self) -> Any:
        """A DataFrame indexed by ``t`` (s) with columns r, y, u, e, mode, ``after_event`` and the states.

        At an event the time appears twice, the values just before and just after; the second row
        has ``after_event`` True, so ``df[~df.after_event]`` has a unique ``t`` (the left limits)
        and ``df[df.after_event]`` lists the post-event values."""
        import pandas as pd

        after = np.zeros(self.t.size, dtype=bool)
        after[1:] = self.t[1:] == self.t[:-1]
        data: dict[str, Any] = {
            "r": self.r,
            "y": self.y,
            "u": self.u,
            "e": self.e,
            "mode": self.mode,
            "after_event": after,
        }
        for i in range(self.x_plant.shape[1]):
            data[f"xp{i}"] = self.x_plant[:, i]
        for i in range(self.x_controller.shape[1]):
            data[f"xc{i}"] = self.x_controller[:, i]
        return pd.DataFrame(data, index=pd.Index(self.t, name="t"))
