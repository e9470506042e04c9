"""Step-response metrics of simulated loops (all times in seconds).

Definitions
-----------
``ise``, ``iae``, ``itae``
    ``∫ e²``, ``∫ |e|``, ``∫ t|e|`` over the window (trapezoidal rule on the
    simulation's time points; duplicated event times contribute nothing).
``max_u``
    ``max |u|``.
``overshoot_pct``
    ``100 (max y - r_f)/|r_f|`` (clipped below at 0), ``r_f`` the final reference.
``max_deviation_pct``
    ``100 max |y - r_f|/|r_f|`` after the first reach (an undershoot of a limit
    cycle counts too; equals the overshoot for a response that stays above).
``rise_time``
    10 % → 90 % of ``r_f``.
``first_reach_time``
    First time (from the window's start, like ``settling_time``) ``y`` reaches ``r_f`` to within
    :data:`REACH_TOL` (relative): a response that
    arrives at ``r_f`` and stays there exactly would otherwise be "reached" wherever rounding
    first puts it a few ulps above.
``settling_time``
    From the window's start to the first sample after the last one where ``|y - r_f|`` exceeds 2 %
    of ``|r_f|`` (``0`` if never, ``nan`` if it is still outside at the end).
``steady_state_error``
    Mean of ``r - y`` over the last 5 % of the window.
``limit_cycle``
    A sustained oscillation, a :class:`LimitCycle` with ``verdict`` ``"yes"``, ``"no"`` or
    ``"undetermined"`` and the ``reason``.  A reset loop is judged from its reset map: the loop is
    on a periodic orbit with ``k`` resets per period (``k = 1..4``, the smallest) when the
    closed-loop states just after its last ``k`` resets equal those ``k`` resets earlier and so
    do the intervals between them, to a tolerance tied to ``dt`` (:func:`cycle_tolerance`), and
    the resets go on to the end of the run.  Resets that stop (the loop settles) give ``"no"``;
    too few resets to compare two periods, or states still moving at the end, give
    ``"undetermined"`` (the exact Poincaré map, :func:`frachybrid.poincare_limit_cycle`, decides
    integer-order loops).  A loop without resets is judged from the error's zero crossings in the
    second half of the window: a regular interval and an amplitude that does not decay.
    ``period`` (s), ``resets_per_period`` and ``amplitude`` (half the peak-to-peak output over the
    last period) describe a detected cycle.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import AnalysisError

__all__ = [
    "REACH_TOL",
    "LimitCycle",
    "StepMetrics",
    "cycle_tolerance",
    "detect_limit_cycle",
    "step_metrics",
]

#: Relative tolerance of "reaching" the reference in ``first_reach_time`` (far below any engineering
#: significance, far above rounding: measured, a servo FPCI response that settles at r_f exactly was
#: "first reached" at 0.32 s or 1.03 s depending on the FFT library's last bits).
REACH_TOL = 1e-9


class _Record(Mapping[str, Any]):
    """Mapping access to a frozen record's fields (``m["overshoot_pct"]`` and ``m.overshoot_pct``)."""

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def _keys(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self))  # type: ignore[arg-type]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    def _repr_html_(self) -> str:
        """A two-column table of the fields (a nested record as its verdict)."""
        from frachybrid._repr import summary_html

        def shown(v: Any) -> Any:
            if isinstance(v, _Record):
                return getattr(v, "verdict", type(v).__name__)
            if isinstance(v, tuple):
                return " .. ".join(f"{x:g}" for x in v)
            return v

        return summary_html(type(self).__name__, [(k, shown(getattr(self, k))) for k in self._keys()])


@dataclass(frozen=True)
class LimitCycle(_Record):
    """Whether the run ends on a sustained oscillation (see the module docstring).

    Attributes
    ----------
    detected : bool
        ``verdict == "yes"``.
    period : float
        Seconds (``nan`` when none is detected).
    amplitude : float
        Half the peak-to-peak output over the last period (output units).
    verdict : {"yes", "no", "undetermined"}
    resets_per_period : int
        Resets in one period of a detected cycle of a reset loop (0 otherwise).
    reason : str
        What decided the verdict.

    Examples
    --------
    >>> import frachybrid as fh
    >>> lc = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 20.0, 1e-2).metrics()["limit_cycle"]
    >>> lc.verdict, lc.resets_per_period  # periodic from its first reset
    ('yes', 1)
    """

    detected: bool
    period: float
    amplitude: float
    verdict: str = "no"
    resets_per_period: int = 0
    reason: str = ""


@dataclass(frozen=True)
class StepMetrics(_Record):
    """Metrics of a step response (see the module docstring for each definition).

    Attributes
    ----------
    window : (float, float)
        Interval (s) the metrics cover.
    ise, iae, itae : float
        Integrals of ``e²`` (s), ``|e|`` (s) and ``t|e|`` (s²).
    max_u : float
        ``max |u|``.
    overshoot_pct, max_deviation_pct : float
        Percent of the final reference (``nan`` with a zero final reference).
    rise_time, first_reach_time, settling_time : float
        Seconds; ``nan`` when not reached (:meth:`text` prints "not reached").
    steady_state_error : float
        Mean ``r - y`` over the last 5 % of the window.
    limit_cycle : LimitCycle

    Examples
    --------
    >>> import frachybrid as fh
    >>> m = fh.simulate(fh.Loop("1/(s+1)", fh.pid(1.0, 1.0)), 20.0, 1e-2).metrics()
    >>> m.text("overshoot_pct"), m["limit_cycle"].verdict
    ('0', 'no')
    """

    window: tuple[float, float]
    ise: float
    iae: float
    itae: float
    max_u: float
    overshoot_pct: float
    rise_time: float
    first_reach_time: float
    max_deviation_pct: float
    settling_time: float
    steady_state_error: float
    limit_cycle: LimitCycle

    def text(self, key: str, digits: int = 4) -> str:
        """A value for display: ``nan`` times as "not reached", numerical noise below 1e-12 as 0."""
        v = self[key]
        if isinstance(v, float):
            if math.isnan(v):
                return "not reached" if key.endswith("_time") else "—"
            if abs(v) < 1e-12:
                v = 0.0
            return f"{v:.{digits}g}"
        return str(v)


def _trapz(y: NDArray[np.float64], t: NDArray[np.float64]) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def cycle_tolerance(dt: float, interval: float) -> float:
    """Relative tolerance of "equal" post-reset states and intervals: ``100 (dt/τ)²`` (the local
    error of a second-order scheme over an interval ``τ``, with room), within ``[1e-8, 1e-2]``."""
    if not (dt > 0 and interval > 0):
        return 1e-2
    return float(min(1e-2, max(1e-8, 100.0 * (dt / interval) ** 2)))


def _reset_cycle(
    t: NDArray[np.float64],
    y: NDArray[np.float64],
    times: NDArray[np.float64],
    states: NDArray[np.float64],
    dt: float,
) -> LimitCycle:
    """The verdict of a reset loop from its post-reset states (see the module docstring)."""
    n = times.size
    end = float(t[-1])
    if n == 0:
        return LimitCycle(False, math.nan, 0.0, "no", 0, "no resets")
    last_gap = end - float(times[-1])
    intervals = np.diff(times)
    scale = max(float(np.max(np.abs(states))), float(np.max(np.abs(y))), 1e-300)
    for k in range(1, 5):
        if n < 2 * k + 1:
            break
        period_intervals = intervals[-k:]
        period = float(np.sum(period_intervals))
        tol = cycle_tolerance(dt, float(np.min(period_intervals)))
        d_state = float(np.max(np.abs(states[-k:] - states[-2 * k : -k]))) / scale
        d_time = float(np.max(np.abs(intervals[-k:] - intervals[-2 * k : -k]))) / period
        if d_state <= tol and d_time <= tol and last_gap <= 1.5 * float(np.max(period_intervals)):
            tail = t >= end - period
            return LimitCycle(
                True,
                period,
                0.5 * float(np.ptp(y[tail])),
                "yes",
                k,
                f"the states after the last {k} reset(s) repeat those {k} earlier to "
                f"{max(d_state, d_time):.1g} relative (tolerance {tol:.1g}), and the resets go on to the end",
            )
    typical = float(np.max(intervals[-3:])) if intervals.size else float(times[-1])
    if last_gap > 3.0 * typical:
        return LimitCycle(
            False, math.nan, 0.0, "no", 0, f"the resets stop: the last at t = {times[-1]:.6g} s, none after"
        )
    if n < 3:
        return LimitCycle(
            False, math.nan, 0.0, "undetermined", 0, f"too few resets ({n}) to compare two periods"
        )
    d = float(np.max(np.abs(states[-1] - states[-2]))) / scale
    di = float(abs(intervals[-1] - intervals[-2]) / intervals[-1])
    return LimitCycle(
        False,
        math.nan,
        0.0,
        "undetermined",
        0,
        f"the resets go on but no period of 1-4 resets repeats yet ({n} resets; the last two post-reset "
        f"states differ by {d:.2g} and the last two intervals by {di:.2g} relative; a fractional state "
        "that keeps its memory carries a history the states do not show): a longer run, or "
        "frachybrid.poincare_limit_cycle for an integer-order loop, decides",
    )


def detect_limit_cycle(
    t: NDArray[np.float64],
    y: NDArray[np.float64],
    e: NDArray[np.float64],
    reset_times: NDArray[np.float64] | None = None,
    *,
    reset_states: NDArray[np.float64] | None = None,
    dt: float | None = None,
    rel_tol: float = 0.05,
    min_cycles: int = 3,
    amplitude_tol: float = 1e-6,
) -> LimitCycle:
    """Whether the run ends on a sustained oscillation (see the module docstring).

    Parameters
    ----------
    t, y, e : ndarray
        Time (s), output and error.
    reset_times : ndarray, optional
        Reset instants (s).
    reset_states : ndarray, optional
        Closed-loop states just after each reset (one row per reset): with them a reset loop is
        judged from its reset map.
    dt : float, optional
        The run's step (s), for the tolerance (:func:`cycle_tolerance`); default the smallest
        spacing of ``t``.
    rel_tol, min_cycles, amplitude_tol
        For a loop judged from its reset times (without states) or from the error's rising zero
        crossings: intervals that agree within ``rel_tol`` (or, for resets at both crossings of an
        asymmetric oscillation, pairs of intervals), at least ``min_cycles`` intervals in the
        second half, an amplitude that stays above ``amplitude_tol`` and half its first value.

    Examples
    --------
    >>> import numpy as np, frachybrid as fh
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), 20.0, 1e-3)
    >>> lc = r.metrics()["limit_cycle"]
    >>> lc.verdict, lc.resets_per_period, round(lc.period, 4)
    ('yes', 1, 3.6276)
    """
    if reset_states is not None and reset_times is not None:
        times = np.asarray(reset_times, dtype=float)
        states = np.asarray(reset_states, dtype=float).reshape(times.size, -1)
        if times.size:
            if dt is None:
                steps = np.diff(t)
                dt = float(np.min(steps[steps > 0])) if np.any(steps > 0) else 0.0
            return _reset_cycle(t, y, times, states, float(dt))
    half = t[0] + 0.5 * (t[-1] - t[0])
    ev = np.asarray(reset_times if reset_times is not None else [], dtype=float)
    ev = ev[ev >= half]
    if ev.size < min_cycles + 1:
        # rising zero crossings of the error: one per period (both directions gave half the period
        # of a symmetric oscillation)
        s = np.sign(e)
        idx = np.nonzero((s[:-1] < 0) & (s[1:] > 0) & (t[1:] >= half))[0]
        ev = t[idx + 1]
    none = LimitCycle(False, math.nan, 0.0, "no", 0, "no regular zero crossings in the second half")
    if ev.size < min_cycles + 1:
        return none
    d = np.diff(ev)
    if np.mean(d) <= 0 or np.std(d) > rel_tol * np.mean(d):
        # zero crossings of a sinusoid alternate; every second interval is the period
        if d.size >= 2 * min_cycles:
            d2 = d[:-1] + d[1:]
            if np.std(d2) > rel_tol * np.mean(d2):
                return none
            period = float(np.mean(d2[::2]))
        else:
            return none
    else:
        period = float(np.mean(d))
    first = (t >= ev[0]) & (t <= ev[1])
    last = (t >= ev[-2]) & (t <= ev[-1])
    a_first = float(np.ptp(e[first])) if np.any(first) else 0.0
    a_last = float(np.ptp(e[last])) if np.any(last) else 0.0
    if a_last < amplitude_tol or a_last < 0.5 * a_first:
        return LimitCycle(False, math.nan, 0.0, "no", 0, "the oscillation decays")
    tail = t >= t[-1] - period
    return LimitCycle(
        True, period, 0.5 * float(np.ptp(y[tail])), "yes", 0, "regular zero crossings that do not decay"
    )


def step_metrics(
    t: NDArray[np.float64],
    r: NDArray[np.float64],
    y: NDArray[np.float64],
    u: NDArray[np.float64],
    e: NDArray[np.float64],
    *,
    window: tuple[float, float] | None = None,
    reset_times: NDArray[np.float64] | None = None,
    reset_states: NDArray[np.float64] | None = None,
    dt: float | None = None,
    settle_band: float = 0.02,
) -> StepMetrics:
    """Metrics of a (step) response; see the module docstring for the definitions.

    Parameters
    ----------
    t, r, y, u, e : ndarray
    window : (t_start, t_end), optional
        Interval (s) of the metrics (default the whole simulation).
    reset_times, reset_states : ndarray, optional
        Reset instants and the closed-loop states just after them, for limit-cycle detection.
    dt : float, optional
        The run's step (s), for the limit-cycle tolerance.
    settle_band : float
        Settling band as a fraction of the final reference (default 2 %).

    Examples
    --------
    >>> import numpy as np
    >>> from frachybrid import step_metrics
    >>> t = np.linspace(0.0, 10.0, 10001)
    >>> y = 1 - np.exp(-t)  # a first-order step response
    >>> m = step_metrics(t, np.ones_like(t), y, np.zeros_like(t), 1 - y)
    >>> round(m["rise_time"], 3)  # ln 9
    2.197
    """
    if window is not None:
        sel = (t >= window[0]) & (t <= window[1])
        t, r, y, u, e = t[sel], r[sel], y[sel], u[sel], e[sel]
        if reset_times is not None:
            keep = (np.asarray(reset_times) >= window[0]) & (np.asarray(reset_times) <= window[1])
            reset_times = np.asarray(reset_times)[keep]
            if reset_states is not None:
                reset_states = np.asarray(reset_states)[keep]
    if t.size < 2:
        where = "the run" if window is None else f"the metrics window {window} s"
        raise AnalysisError(
            f"{where} holds {t.size} sample(s), fewer than two (a run stopped at its start: see "
            "SimulationResult.diverged and .growth)"
        )
    rf = float(r[-1])
    with np.errstate(over="ignore"):  # an integral beyond float64 (|e| ~ 1e200) is inf, not a warning
        out: dict[str, Any] = {
            "window": (float(t[0]), float(t[-1])),
            "ise": _trapz(e**2, t),
            "iae": _trapz(np.abs(e), t),
            "itae": _trapz((t - t[0]) * np.abs(e), t),
            "max_u": float(np.max(np.abs(u))),
        }
    if rf != 0:
        out["overshoot_pct"] = max(0.0, 100.0 * (float(np.max(y * np.sign(rf))) - abs(rf)) / abs(rf))
        yn = y / rf

        def first_cross(level: float) -> float:
            idx = np.nonzero(yn >= level)[0]
            if idx.size == 0:
                return math.nan
            k = int(idx[0])
            if k == 0:
                return float(t[0])
            return float(t[k - 1] + (level - yn[k - 1]) * (t[k] - t[k - 1]) / (yn[k] - yn[k - 1]))

        out["rise_time"] = first_cross(0.9) - first_cross(0.1)
        reach = first_cross(1.0 - REACH_TOL)
        out["first_reach_time"] = reach - float(t[0])  # from the window's start, as settling_time
        after = t >= reach if math.isfinite(reach) else np.zeros(t.size, bool)
        out["max_deviation_pct"] = (
            100.0 * float(np.max(np.abs(yn[after] - 1.0))) if np.any(after) else math.nan
        )
        outside = np.nonzero(np.abs(yn - 1.0) > settle_band)[0]
        if outside.size == 0:
            out["settling_time"] = 0.0
        elif outside[-1] == t.size - 1:
            out["settling_time"] = math.nan
        else:
            out["settling_time"] = float(t[outside[-1] + 1] - t[0])
    else:
        out.update(
            overshoot_pct=math.nan,
            rise_time=math.nan,
            first_reach_time=math.nan,
            settling_time=math.nan,
            max_deviation_pct=math.nan,
        )
    tail = t >= t[-1] - 0.05 * (t[-1] - t[0])
    out["steady_state_error"] = float(np.mean((r - y)[tail]))
    out["limit_cycle"] = detect_limit_cycle(t, y, e, reset_times, reset_states=reset_states, dt=dt)
    return StepMetrics(**out)
