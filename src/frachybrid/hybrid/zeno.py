"""Zeno behaviour of a hybrid run: accumulating or chattering events, found and handled.

Two tests, one rule (see :mod:`frachybrid.hybrid.simulate`):

* **chattering**: :data:`ZENO_WINDOW` events of one source in a row, on average within three steps
  of each other and none more than five apart;
* **accumulating**: the last eight intervals shrinking geometrically (each ratio below 0.9) towards a
  limit inside the horizon.

Scheduled instants (periodic resets) are screened before the run with the chattering test, so a
period far below ``dt`` is handled at once instead of stepped through.  What follows a finding is
``on_zeno``: ``"regularize"`` imposes a dwell on that source from then on, ``"stop"`` ends the run,
``"raise"`` raises :class:`~frachybrid.errors.ZenoError`.  Either way a
:class:`~frachybrid.errors.ZenoWarning` is issued and the finding is the run's
:class:`~frachybrid.hybrid.result.Zeno` record.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections import defaultdict, deque
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import ZenoError, ZenoWarning
from frachybrid.hybrid.events import EventSource, Watcher
from frachybrid.hybrid.result import Zeno

__all__ = ["ON_ZENO", "ZENO_WINDOW", "ZenoGuard"]

#: Events in a row, on average within three steps of each other (none more than five apart),
#: that count as chattering; also the length of the sequence tested for geometric accumulation.
ZENO_WINDOW = 12
ON_ZENO = ("regularize", "stop", "raise")

Schedule = list[tuple[float, int, int, Any]]


class _Monitor:
    """The last :data:`ZENO_WINDOW` + 1 event times of each source, and the tests on them."""

    def __init__(self, dt: float, t_final: float) -> None:
        self.dt, self.t_final = dt, t_final
        self.times: dict[int, deque[float]] = defaultdict(lambda: deque(maxlen=ZENO_WINDOW + 1))
        self.counts: dict[int, int] = defaultdict(int)
        self.flagged: set[int] = set()

    def observe(self, source: int, t: float) -> tuple[str, float] | None:
        """Record an event of ``source`` at ``t``: ``(kind, limit)`` when it makes a finding."""
        q = self.times[source]
        q.append(t)
        self.counts[source] += 1
        if source in self.flagged or len(q) < ZENO_WINDOW + 1:
            return None
        return self._finding(q, t)

    def _finding(self, q: deque[float], t: float) -> tuple[str, float] | None:
        """The tests on the last :data:`ZENO_WINDOW` + 1 times ``q`` (the latest ``t``)."""
        # a dozen numbers per event: plain Python is several times faster than numpy here
        d = [b - a for a, b in itertools.pairwise(q)]
        if math.fsum(d) / len(d) <= 3.0 * self.dt and max(d) <= 5.0 * self.dt:
            return "chattering", math.nan
        tail = d[-8:]
        ratios = [b / max(a, 1e-300) for a, b in itertools.pairwise(tail)]
        if len(tail) == 8 and all(r < 0.9 for r in ratios) and all(x > 0 for x in tail):
            r = math.exp(math.fsum(math.log(x) for x in ratios) / len(ratios))
            limit = t + tail[-1] * r / (1 - r)
            if limit <= self.t_final:
                return "accumulating", float(limit)
        return None

    def record_until_finding(self, source: int, times: NDArray[np.float64]) -> int | None:
        """Record events of ``source`` at ``times`` (s, in order) as :meth:`observe` would, up to the
        first one that would make a finding, which is left unrecorded: its index, or None.

        A batch of the compiled event path: numpy screens every window at once with a margin of
        1e-9 on the thresholds, and only a window it cannot clear is tested exactly, so the
        findings are :meth:`observe`'s."""
        q = self.times[source]
        start, n = 0, times.size
        while start < n:
            c = None if source in self.flagged else self._candidate(q, times[start:])
            stop = n if c is None else start + c
            q.extend(times[start:stop].tolist())
            self.counts[source] += stop - start
            if c is None:
                return None
            trial = deque(q, maxlen=ZENO_WINDOW + 1)
            trial.append(float(times[stop]))
            if self._finding(trial, float(times[stop])) is not None:
                return stop
            q.append(float(times[stop]))
            self.counts[source] += 1
            start = stop + 1
        return None

    def _candidate(self, q: deque[float], times: NDArray[np.float64]) -> int | None:
        """The first index of ``times`` whose window (after the recorded ``q``) the tests might flag."""
        allt = np.concatenate([np.asarray(q, dtype=float), times])
        if allt.size < ZENO_WINDOW + 1:
            return None
        d = np.lib.stride_tricks.sliding_window_view(np.diff(allt), ZENO_WINDOW)  # row r: event r + 12
        slack = 1.0 + 1e-9
        chat = (d.mean(axis=1) <= 3.0 * self.dt * slack) & (d.max(axis=1) <= 5.0 * self.dt * slack)
        tail = d[:, -8:]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = tail[:, 1:] / np.maximum(tail[:, :-1], 1e-300)
        acc = np.all(ratios < 0.9 * slack, axis=1) & np.all(tail > 0, axis=1)
        hit = np.nonzero(chat | acc)[0] + ZENO_WINDOW - len(q)  # as indices of times
        hit = hit[hit >= 0]
        return int(hit[0]) if hit.size else None


def schedule_chatters(times: NDArray[np.float64], dt: float) -> int | None:
    """The index of the scheduled instant at which the run would call these instants chattering
    (the same test, on the schedule before the run), or None."""
    if times.size < ZENO_WINDOW + 1:
        return None
    d = np.lib.stride_tricks.sliding_window_view(np.diff(times), ZENO_WINDOW)
    bad = np.nonzero((d.mean(axis=1) <= 3.0 * dt) & (d.max(axis=1) <= 5.0 * dt))[0]
    return int(bad[0]) + ZENO_WINDOW if bad.size else None


def thin(times: list[float], dwell: float) -> list[int]:
    """Indices of the instants kept when each must follow the last kept one by ``dwell``."""
    keep, last = [], -math.inf
    for i, t in enumerate(times):
        if t - last >= dwell * (1 - 1e-12):
            keep.append(i)
            last = t
    return keep


class ZenoGuard:
    """The run's Zeno watch: the pre-run screen of the schedule and the test after every event.

    Parameters
    ----------
    dt, t_final : float
        The run's step and horizon (s).
    on_zeno : {"regularize", "stop", "raise"}
    dwell : float
        The dwell (s) that ``"regularize"`` imposes.
    """

    def __init__(self, dt: float, t_final: float, on_zeno: str, dwell: float) -> None:
        self.monitor = _Monitor(dt, t_final)
        self.dt, self.on_zeno, self.dwell = dt, on_zeno, dwell
        self.record: Zeno | None = None
        self.stop_at = math.inf

    def _announce(self, msg: str) -> None:
        if self.on_zeno == "raise":
            raise ZenoError(msg + "; on_zeno='raise'")
        tail = (
            f": a dwell of {self.dwell:.3g} s is imposed from here on"
            if self.on_zeno == "regularize"
            else ": stopped"
        )
        warnings.warn(msg + tail, ZenoWarning, stacklevel=_checks.external_stacklevel())

    @property
    def _imposed(self) -> float:
        return self.dwell if self.on_zeno == "regularize" else 0.0

    def screen(self, schedule: Schedule, sources: list[EventSource]) -> Schedule:
        """Scheduled events closer than the step allows are Zeno by construction: flagged before the
        run, as the run would flag them, and handled at once (``"regularize"`` thins them to the dwell
        from the flagged instant, ``"stop"`` ends the run there).  Returns the schedule to run."""
        for i_src, src in enumerate(sources):
            if src.kind in ("sample", "break"):
                continue
            mine = [e for e in schedule if e[2] == i_src]
            k = schedule_chatters(np.array([e[0] for e in mine]), self.dt)
            if k is None:
                continue
            t_z = mine[k][0]
            self._announce(
                f"scheduled {src.kind} events chattering near t = {t_z:.6g} s "
                f"({k + 1} so far, on average at most 3 dt apart)"
            )
            self.record = Zeno(t_z, k + 1, "chattering", self.on_zeno, self._imposed, math.nan, src.kind)
            self.monitor.flagged.update(i for i, s in enumerate(sources) if s.kind == src.kind)
            if self.on_zeno == "stop":
                self.stop_at = t_z
                return [e for e in schedule if e[2] != i_src or e[0] <= t_z]
            later = [e for e in mine if e[0] > t_z]
            kept_idx = thin([t_z] + [e[0] for e in later], self.dwell)[1:]  # index 0 is t_z itself
            kept = {id(later[j - 1]) for j in kept_idx}
            return [e for e in schedule if e[2] != i_src or e[0] <= t_z or id(e) in kept]
        return schedule

    def observe(self, applied: list[tuple[int, str]], tau: float, watcher: Watcher) -> None:
        """Test the events applied at ``tau`` (``(source index, kind)``); handle a finding."""
        for i_src, kind in applied:
            if kind == "sample":  # regular by construction
                continue
            found = self.monitor.observe(i_src, tau)
            if found is None:
                continue
            z_kind, limit = found
            self.monitor.flagged.add(i_src)
            count = self.monitor.counts[i_src]
            accumulating = f", accumulating at t = {limit:.6g} s" if math.isfinite(limit) else ""
            msg = f"{kind} events {z_kind} near t = {tau:.6g} s ({count} so far{accumulating})"
            if self.on_zeno == "raise":
                self._announce(msg)
            self.record = Zeno(tau, count, z_kind, self.on_zeno, self._imposed, limit, kind)  # type: ignore[arg-type]
            self._announce(msg)
            if self.on_zeno == "regularize":
                watcher.watches[i_src].set_dwell(max(self.dwell, watcher.watches[i_src].dwell))
                watcher.dwells[i_src] = max(self.dwell, watcher.dwells[i_src])

    def observe_resets(self, source: int, times: NDArray[np.float64]) -> int | None:
        """Record reset events of ``source`` at ``times`` (s) up to the first that makes a finding
        (:meth:`_Monitor.record_until_finding`): its index, which the caller then passes to
        :meth:`observe` itself (after setting the watch's state at that event), or None."""
        return self.monitor.record_until_finding(source, times)

    def stops(self, t: float) -> bool:
        """Whether a ``"stop"`` finding ends the run at ``t`` (s)."""
        z = self.record
        return z is not None and z.action == "stop" and t >= min(self.stop_at, z.time)
