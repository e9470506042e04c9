"""How a hybrid loop flows between events: one class per kind of segment.

A :class:`Flow` advances the closed loop (in the working coordinates of its memory policy) in
chunks of samples and owns the two operations that depend on how it integrates: locating a state
event inside its last step at its own order, and continuing after an event.

:class:`LTIFlow`
    Integer-order loops (and Oustaloup-expanded ones): exact first-order-hold matrix exponential
    (:mod:`frachybrid.timesim.lti`) on steps of ``dt`` (the last one before a scheduled instant is
    shortened to end on it).  Crossings of linear signals are located by bisection on the exact
    flow inside the step, at dyadic points (:class:`~frachybrid.timesim.lti.DyadicFOH`, to 1e-15 s
    relative).
:class:`CQRestartFlow`
    Fractional loops under :class:`~frachybrid.hybrid.memory.Restart`: each segment between events
    is a fresh convolution-quadrature solve (lower terminal at the event) on a uniform grid ending
    on the next scheduled instant, with starting weights (order 2).  Crossings are located by
    quadratic interpolation of the indicator through the last three samples (order 2).
:class:`CQKeepFlow`
    Fractional loops under :class:`~frachybrid.hybrid.memory.Keep`: one global grid and one
    convolution history from ``t = 0``; events inside a step enter through the sub-step correction
    of :meth:`frachybrid.timesim.history.CQStepper.apply_events`.

Extension contract (what :func:`frachybrid.simulate` calls):
``start(t, Z, mode)``, ``advance(t_stop, hint) -> Chunk``, ``state_at_stop(chunk, t_stop)``,
``locate(chunk, k, watch) -> (tau, Z_minus)``, ``event(tau, Z_minus, Z_plus, mode)``, and the
counter ``solved`` (steps computed, for the solved/kept diagnostic).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.errors import SolverError
from frachybrid.hybrid.events import Crossing, Watch
from frachybrid.hybrid.loop import LoopMatrices
from frachybrid.timesim import indicator as layout
from frachybrid.timesim.history import NEAR, CQStepper, EventPiece, bank_for
from frachybrid.timesim.lti import DyadicFOH, FOHStep, foh_step
from frachybrid.timesim.methods import Method

kernels = lazy_module("frachybrid.timesim.kernels")
__all__ = ["CQKeepFlow", "CQRestartFlow", "Chunk", "Flow", "LTIFlow", "step_tolerance"]

Exogenous = Callable[..., NDArray[np.float64]]


@dataclass
class Chunk:
    """Samples of one advance: ``t`` (s), states ``Z``, exogenous ``W``; sample 0 is the previous point.

    ``complete`` is True when the flow reached the ``t_stop`` it was given.
    """

    t: NDArray[np.float64]
    Z: NDArray[np.float64]
    W: NDArray[np.float64]
    mode: int
    complete: bool


def _hint(
    system: LoopMatrices, watch: Watch | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Kernel indicator: ``(row on Z, row on w, level)``; an inactive row when there is no linear watch."""
    if watch is None or not isinstance(watch.indicator, Crossing) or not watch.indicator.is_linear:
        return np.zeros(system.A.shape[0]), np.zeros(3), math.nan
    row, roww = system.signal(str(watch.indicator.signal))
    return np.ascontiguousarray(row, dtype=float), roww, watch.indicator.level


def _interpolate_crossing(
    t: NDArray[np.float64], v: NDArray[np.float64], Z: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    """Root in ``(t[-2], t[-1]]`` of the polynomial through the samples (2 or 3) and the state there."""
    lo, hi = float(t[-2]), float(t[-1])
    h = hi - lo
    if t.size >= 3 and h > 0:
        # the quadratic through the three samples in x = (t - lo)/h, values scaled to O(1): no conditioning
        # trouble at any time scale (Newton divided differences, then the roots in [0, 1])
        x = (np.asarray(t[-3:], dtype=float) - lo) / h
        scale = float(np.max(np.abs(v[-3:]))) or 1.0
        y = np.asarray(v[-3:], dtype=float) / scale
        d01 = (y[1] - y[0]) / (x[1] - x[0])
        d12 = (y[2] - y[1]) / (x[2] - x[1])
        a = (d12 - d01) / (x[2] - x[0])
        b = d01 - a * (x[0] + x[1])
        c = y[0] - d01 * x[0] + a * x[0] * x[1]
        roots = np.roots([a, b, c]) if abs(a) > 1e-14 * (abs(b) + abs(c)) else np.roots([b, c])
        cands = [float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) <= 1e-9]
        cands = [r for r in cands if -1e-12 <= r <= 1 + 1e-12]
        frac = min(max(min(cands), 0.0), 1.0) if cands else float(v[-2] / (v[-2] - v[-1]))
        tau = lo + h * frac
    else:
        tau = lo + h * v[-2] / (v[-2] - v[-1]) if v[-2] != v[-1] else hi
    tau = min(max(tau, lo), hi)
    weights = np.ones(t.size)
    for j in range(t.size):
        for m in range(t.size):
            if m != j:
                weights[j] *= (tau - t[m]) / (t[j] - t[m])
    return tau, np.asarray(weights @ Z)


class Flow:
    """Base class of flows (see the module docstring for the contract)."""

    solved: int = 0
    #: A complete chunk's last sample is the stop instant itself (recorded as the event's left
    #: point, so not as a sample); False for a global grid, whose chunks end on the last grid point
    #: before the stop (a sample like any other).
    ends_on_stop: ClassVar[bool] = True

    def __init__(self, systems: list[LoopMatrices], exogenous: Exogenous, dt: float) -> None:
        self.systems, self.exogenous, self.dt = systems, exogenous, float(dt)
        self.mode = 0

    def start(self, t: float, Z: NDArray[np.float64], mode: int) -> None:
        """The state ``Z`` at ``t`` (s) in ``mode``."""
        raise NotImplementedError

    def advance(self, t_stop: float, hint: Watch | None, max_steps: int | None = None) -> Chunk:
        """New samples towards ``t_stop`` (s); stops early at the hint's crossing, after ``max_steps``
        steps, or at the flow's own chunk limit."""
        raise NotImplementedError

    def state_at_stop(self, chunk: Chunk, t_stop: float) -> NDArray[np.float64]:
        """The state just before ``t_stop`` when ``chunk.complete``."""
        return np.asarray(chunk.Z[-1])

    def locate(self, chunk: Chunk, k: int, watch: Watch) -> tuple[float, NDArray[np.float64]]:
        """Instant (s) and state just before a state event between samples ``k - 1`` and ``k``."""
        raise NotImplementedError

    def event(self, tau: float, Z_minus: NDArray[np.float64], Z_plus: NDArray[np.float64], mode: int) -> None:
        """Continue after an event at ``tau`` that took the state from ``Z_minus`` to ``Z_plus``."""
        self.start(tau, Z_plus, mode)

    def _indicator_values(self, chunk: Chunk, idx: list[int], watch: Watch) -> NDArray[np.float64]:
        sys = self.systems[chunk.mode]
        sig = sys.signals(chunk.Z[idx], chunk.W[idx])
        ind = watch.indicator
        assert isinstance(ind, Crossing)
        if ind.fn is None:
            return np.asarray(sig[str(ind.signal)] - ind.level)
        return np.array(
            [
                float(ind.fn(float(chunk.t[j]), {n: float(v[i]) for n, v in sig.items()})) - ind.level
                for i, j in enumerate(idx)
            ]
        )


def step_tolerance(h: Any, t_stop: Any) -> Any:
    """How far a step ending on ``t_stop`` may differ from ``h`` seconds and still be that step: the
    rounding of the times (the sample instants ``k Ts`` and the grid ``t + j dt`` carry up to an
    ulp of ``t`` each) plus ``1e-12 h``; scalars or arrays."""
    return 1e-12 * np.asarray(h) + 4.0 * np.spacing(np.abs(np.asarray(t_stop, dtype=float)))


class LTIFlow(Flow):
    """Exact integer-order flow (see the module docstring)."""

    CHUNK = 2048
    #: Shortened last steps kept per mode (a sampling period that is not a multiple of ``dt`` ends
    #: every sample interval on the same short step).
    SHORT_STEPS = 8

    def __init__(self, systems: list[LoopMatrices], exogenous: Exogenous, dt: float) -> None:
        super().__init__(systems, exogenous, dt)
        self._steps: dict[int, FOHStep] = {}
        self._short: dict[int, list[FOHStep]] = {}
        self.t = 0.0
        self.Z = np.zeros(systems[0].A.shape[0])

    def _step(self, mode: int) -> FOHStep:
        st = self._steps.get(mode)
        if st is None:
            st = self._steps[mode] = foh_step(self.systems[mode].A, self.systems[mode].B, self.dt)
        return st

    def _last_step(self, mode: int, h: float, t_stop: float) -> FOHStep:
        """The step of ``h`` seconds that ends a chunk on ``t_stop``: ``dt``'s or a kept shortened one
        when ``h`` differs from its length by no more than the rounding of the times (the sample
        instants ``k Ts`` and the grid ``t + j dt`` carry up to an ulp of ``t`` each: at ``t = 60 s``
        and ``dt = 2.5 ms`` that is 3e-12 of the step, which made one matrix exponential per sample
        interval); else a new one, kept."""
        tol = float(step_tolerance(h, t_stop))
        st = self._step(mode)
        if abs(h - st.h) <= tol:
            return st
        kept = self._short.setdefault(mode, [])
        for short in kept:
            if abs(h - short.h) <= tol:
                return short
        sys = self.systems[mode]
        short = foh_step(sys.A, sys.B, h)
        kept.append(short)
        if len(kept) > self.SHORT_STEPS:
            kept.pop(0)
        return short

    def start(self, t: float, Z: NDArray[np.float64], mode: int) -> None:
        """The state ``Z`` at ``t`` (s) in ``mode``."""
        self.t, self.Z, self.mode = float(t), np.asarray(Z, dtype=float).copy(), int(mode)

    def advance(self, t_stop: float, hint: Watch | None, max_steps: int | None = None) -> Chunk:
        """Up to :attr:`CHUNK` steps of ``dt``; the last step before ``t_stop`` is shortened to end on it."""
        span = t_stop - self.t
        n_need = max(1, math.ceil(span / self.dt - 1e-9))
        limit = self.CHUNK if max_steps is None else max(1, min(self.CHUNK, max_steps))
        complete = n_need <= limit
        n = n_need if complete else limit
        n_uniform = n - 1 if complete else n  # the last step of a complete chunk may be shorter
        times = self.t + self.dt * np.arange(n + 1, dtype=float)
        if complete:
            times[-1] = t_stop
        W = self.exogenous(times, left_end=complete)
        sys = self.systems[self.mode]
        Z = np.empty((n + 1, self.Z.size))
        Z[0] = self.Z
        row, roww, level = _hint(sys, hint)
        state = hint.state.copy() if hint is not None and math.isfinite(level) else _INACTIVE
        off = np.ascontiguousarray(W @ roww - (level if math.isfinite(level) else 0.0))
        st = self._step(self.mode)
        k = n_uniform
        if n_uniform:
            k = int(
                kernels.lti_scan(
                    st.Ad,
                    st.G0,
                    st.G1,
                    np.ascontiguousarray(W[: n_uniform + 1]),
                    Z,
                    self.t,
                    self.dt,
                    row,
                    off,
                    state,
                )
            )
        if k == n_uniform and complete:
            last = self._last_step(self.mode, float(times[-1] - times[-2]), t_stop)
            Z[n] = last.Ad @ Z[n - 1] + last.G0 @ W[n - 1] + last.G1 @ W[n]
            k = n
        self.solved += k
        self.t, self.Z = float(times[k]), Z[k].copy()
        return Chunk(times[: k + 1], Z[: k + 1], W[: k + 1], self.mode, complete and k == n)

    def locate(self, chunk: Chunk, k: int, watch: Watch) -> tuple[float, NDArray[np.float64]]:
        """Bisection on the exact flow for linear crossings (to 1e-15 relative in time); interpolation
        for functions; predicates: the step."""
        ind = watch.indicator
        if not isinstance(ind, Crossing):  # predicates are located to the step
            return float(chunk.t[k]), np.asarray(chunk.Z[k])
        if not ind.is_linear:
            lo = max(0, k - 2)
            idx = list(range(lo, k + 1))
            return _interpolate_crossing(
                chunk.t[idx], self._indicator_values(chunk, idx, watch), chunk.Z[idx]
            )
        sys = self.systems[chunk.mode]
        row, roww = sys.signal(str(ind.signal))
        h = float(chunk.t[k] - chunk.t[k - 1])
        d, p = sys.A.shape[0], sys.B.shape[1]
        xtol = 1e-15 * max(1.0, abs(float(chunk.t[k])))
        flow = DyadicFOH(sys.A, sys.B, h, math.ceil(math.log2(max(h / xtol, 2.0))))

        def value(v: NDArray[np.float64]) -> float:
            return float(row @ v[:d] + roww @ v[d : d + p] - ind.level)

        v0 = flow.start(chunk.Z[k - 1], chunk.W[k - 1], chunk.W[k])
        if not flow.finite:  # an unstable mode of huge |λ h|: its increments overflow
            raise SolverError(f"the flow of the step before t = {chunk.t[k]:g} s is beyond float64")
        v1 = flow.advance(v0, 0)
        fa, fb = value(v0), value(v1)
        if not (math.isfinite(fa) and math.isfinite(fb)):
            raise SolverError(f"non-finite indicator near t = {chunk.t[k]:g} s")
        if fa * fb > 0:
            # the sign changed across samples held in the zero band: the crossing is where the
            # indicator is closest to zero
            tau, z = (0.0, v0[:d]) if abs(fa) <= abs(fb) else (h, v1[:d])
        elif fa == 0.0:
            tau, z = 0.0, v0[:d]
        elif fb == 0.0:
            tau, z = h, v1[:d]
        else:
            tau, z = flow.bisect(value, v0)
        return float(chunk.t[k - 1] + tau), np.asarray(z)


_INACTIVE = np.zeros(layout.IND_SIZE)


class _CQFlow(Flow):
    """Shared machinery of the convolution-quadrature flows."""

    def __init__(
        self,
        systems: list[LoopMatrices],
        exogenous: Exogenous,
        dt: float,
        alpha: NDArray[np.float64],
        method: Method,
        horizon: int = 0,
    ) -> None:
        super().__init__(systems, exogenous, dt)
        self.alpha = np.asarray(alpha, dtype=float)
        self.method = method
        self.bank = bank_for(method, horizon)
        self.st: CQStepper | None = None
        self.W = np.zeros((1, 3))
        self._row = np.zeros(self.alpha.size)
        self._roww = np.zeros(3)
        self._level = 0.0
        self._left_end_index = -1

    def _fill(self, st: CQStepper, a: int, b: int) -> None:
        if self.W.shape[0] < b:  # the exogenous samples grow with the stepper
            W = np.zeros((max(b, st.capacity + 1), 3))
            W[: self.W.shape[0]] = self.W
            self.W = W
        times = st.time(np.arange(a, b))
        left = b - 1 == self._left_end_index
        self.W[a:b] = self.exogenous(np.asarray(times, dtype=float), left_end=left)
        sys = self.systems[self.mode]
        st.bu[a:b] = self.W[a:b] @ sys.B.T
        if st.indicating:
            st.ind_off[a:b] = self.W[a:b] @ self._roww - self._level

    def _arm(self, hint: Watch | None) -> None:
        assert self.st is not None
        row, roww, level = _hint(self.systems[self.mode], hint)
        if math.isfinite(level) and hint is not None:
            self._row, self._roww, self._level = row, roww, level
            self.st.set_indicator(row, hint.state.copy())
        else:
            self._roww, self._level = np.zeros(3), 0.0
            self.st.set_indicator(None)

    def _interp(
        self, chunk: Chunk, k: int, watch: Watch, first_valid: int = 0
    ) -> tuple[float, NDArray[np.float64]]:
        ind = watch.indicator
        if not isinstance(ind, Crossing):  # predicates are located to the step
            return float(chunk.t[k]), np.asarray(chunk.Z[k])
        lo = max(first_valid, k - 2)
        idx = list(range(lo, k + 1))
        return _interpolate_crossing(chunk.t[idx], self._indicator_values(chunk, idx, watch), chunk.Z[idx])


class CQRestartFlow(_CQFlow):
    """Fractional flow restarted at every event (see the module docstring)."""

    def start(self, t: float, Z: NDArray[np.float64], mode: int) -> None:
        """A new segment starts at ``t`` (s) from ``Z``: the lower terminal moves here."""
        self.t0, self.Z0, self.mode = float(t), np.asarray(Z, dtype=float).copy(), int(mode)
        self.st = None
        self.done = 0
        self.t_stop = math.nan

    def _segment(self, t_stop: float, starting: bool = True) -> CQStepper:
        n = max(1, math.ceil((t_stop - self.t0) / self.dt - 1e-9))
        h = (t_stop - self.t0) / n
        if not h > 0:
            raise SolverError(f"empty segment at t = {self.t0!r} s")
        st = CQStepper(self.alpha, self.method, h, n, self.Z0, t0=self.t0, bank=self.bank, starting=starting)
        st.set_dynamics(self.systems[self.mode].A)
        self.W = np.zeros((st.capacity + 1, 3))
        self._left_end_index = n
        self.t_stop = t_stop
        return st

    def advance(self, t_stop: float, hint: Watch | None, max_steps: int | None = None) -> Chunk:
        """One leaf of the current segment (a new segment when the last one ended at an event)."""
        if self.st is None or t_stop != self.t_stop:
            self.st = self._segment(t_stop)
            self.done = 0
        st = self.st
        self._arm(hint)
        before = st.solved
        stop = st.n_max if max_steps is None else min(st.n_max, st.n + max(1, max_steps))
        k = st.advance(stop, self._fill)
        self.solved += st.solved - before
        a = self.done
        self.done = k
        idx = np.arange(a, k + 1)
        t = np.asarray(st.time(idx), dtype=float)
        if k == st.n_max:
            t[-1] = t_stop
        return Chunk(t, st.x[a : k + 1].copy(), self.W[a : k + 1].copy(), self.mode, k == st.n_max)

    def locate(self, chunk: Chunk, k: int, watch: Watch) -> tuple[float, NDArray[np.float64]]:
        """Quadratic interpolation; inside the start-up block the segment is first re-solved without
        starting weights (they couple the first steps to later ones, which the event changes)."""
        assert self.st is not None
        idx_k = self.done - (chunk.t.size - 1 - k)
        if self.st.m and idx_k <= self.st.m:
            st = self._segment(self.t_stop, starting=False)
            self._arm(watch)
            st.set_indicator(None)
            while st.n < idx_k:
                st.advance(idx_k, self._fill)
            self.solved += st.solved
            lo = max(0, idx_k - 2)
            tt = np.asarray(st.time(np.arange(lo, idx_k + 1)), dtype=float)
            sub = Chunk(tt, st.x[lo : idx_k + 1].copy(), self.W[lo : idx_k + 1].copy(), self.mode, False)
            return self._interp(sub, sub.t.size - 1, watch)
        return self._interp(chunk, k, watch)


class CQKeepFlow(_CQFlow):
    """Fractional flow with the whole history kept through events (see the module docstring)."""

    ends_on_stop: ClassVar[bool] = False

    def __init__(
        self,
        systems: list[LoopMatrices],
        exogenous: Exogenous,
        dt: float,
        alpha: NDArray[np.float64],
        method: Method,
        t_final: float,
    ) -> None:
        N = max(1, math.ceil(t_final / dt - 1e-9))
        super().__init__(systems, exogenous, dt, alpha, method, N)
        self.N = N
        self.h = t_final / self.N
        self.t_final = t_final
        self._pending: tuple[float, NDArray[np.float64], NDArray[np.float64]] | None = None
        self._recent: list[tuple[float, NDArray[np.float64]]] = []
        self._step_events: tuple[int, list[EventPiece], tuple[Any, ...]] | None = None

    def start(self, t: float, Z: NDArray[np.float64], mode: int, starting: bool = True) -> None:
        """The run starts at ``t = 0`` (the grid and the history are global)."""
        self.mode = int(mode)
        self.Z0 = np.asarray(Z, dtype=float).copy()
        self.st = CQStepper(
            self.alpha, self.method, self.h, self.N, self.Z0, bank=self.bank, starting=starting
        )
        self.st.set_dynamics(self.systems[self.mode].A)
        self.W = np.zeros((self.st.capacity + 1, 3))
        self.done = 0
        self._left_end_index = self.N
        self._pending = None
        self._recent = [(float(t), self.Z0.copy())]

    def _index_of(self, t: float) -> int:
        """The grid step ``(t_{j-1}, t_j]`` that contains ``t``."""
        return min(self.N, max(1, math.ceil(t / self.h - 1e-9)))

    def advance(self, t_stop: float, hint: Watch | None, max_steps: int | None = None) -> Chunk:
        """Grid points up to the last one before ``t_stop`` (the step containing it is left for the event)."""
        assert self.st is not None
        st = self.st
        n_stop = self.N if t_stop >= self.t_final * (1 - 1e-15) else self._index_of(t_stop) - 1
        self._arm(hint)
        if st.n < n_stop:
            before = st.solved
            st.advance(n_stop if max_steps is None else min(n_stop, st.n + max(1, max_steps)), self._fill)
            self.solved += st.solved - before
        a = self.done
        k = max(a, min(st.n, n_stop))  # a step solved ahead (after an in-step event) waits for its turn
        self.done = k
        times = np.asarray(st.time(np.arange(a, k + 1)), dtype=float)
        Z = st.x[a : k + 1].copy()
        W = self.W[a : k + 1].copy()
        if self._pending is not None:  # the event point replaces the previous sample as sample 0
            times[0], Z[0], W[0] = self._pending
            self._pending = None
        tail = max(1, times.size - 3)
        self._recent = ([*self._recent, *[(float(times[j]), Z[j]) for j in range(tail, times.size)]])[-3:]
        return Chunk(times, Z, W, self.mode, k >= n_stop)

    def state_at_stop(self, chunk: Chunk, t_stop: float) -> NDArray[np.float64]:
        """A scheduled instant between grid points: the step containing it is solved once without the
        event (then rolled back) and the state is interpolated through it and the last samples after
        the last event; the grid's own last point at ``t_final``."""
        st = self.st
        assert st is not None
        if t_stop >= self.t_final * (1 - 1e-15) or not self._recent:
            return np.asarray(chunk.Z[-1])
        k = self._index_of(t_stop)
        if st.m and k <= st.m:  # an instant inside the start-up block: the plain rule up to it
            self._plain_until(k - 1, None)
            st = self.st
            assert st is not None
            self._recent = [(float(st.time(j)), st.x[j].copy()) for j in range(max(0, k - 3), k)]
        pts = list(self._recent)
        if k <= st.n_max and st.n == k - 1 and not (st.m and k <= st.m):
            st.set_indicator(None)
            before = st.solved
            st.advance(k, self._fill)
            self.solved += st.solved - before
            pts = [*pts, (float(st.time(k)), st.x[k].copy())]
            st.rollback(k)
        pts = pts[-3:]
        ts = np.array([p[0] for p in pts])
        Zs = np.array([p[1] for p in pts])
        weights = np.ones(ts.size)
        for j in range(ts.size):
            for m in range(ts.size):
                if m != j:
                    weights[j] *= (t_stop - ts[m]) / (ts[j] - ts[m])
        return np.asarray(weights @ Zs)

    def locate(self, chunk: Chunk, k: int, watch: Watch) -> tuple[float, NDArray[np.float64]]:
        """Quadratic interpolation over samples after the last event (re-solved without starting
        weights when the event falls in the start-up block)."""
        assert self.st is not None
        step = self.done - (chunk.t.size - 1 - k)
        if self.st.m and step <= self.st.m:
            self._plain_until(step, watch)
            st = self.st
            assert st is not None
            lo = max(0, step - 2)
            tt = np.asarray(st.time(np.arange(lo, step + 1)), dtype=float)
            sub = Chunk(tt, st.x[lo : step + 1].copy(), self.W[lo : step + 1].copy(), self.mode, False)
            return self._interp(sub, sub.t.size - 1, watch)
        return self._interp(chunk, k, watch)

    def _plain_until(self, step: int, watch: Watch | None) -> None:
        """Solve the run again from ``t = 0`` up to grid point ``step`` without starting weights.

        The starting weights correct the first steps for the powers of ``t`` a smooth problem's
        solution starts with; an event inside those steps (a located crossing, a sample or a reset
        at a fixed instant before ``m dt``) breaks that expansion, and their steps are solved
        together, so the event could not be applied inside them.  The plain rule steps one at a
        time from ``x_0``."""
        self.start(0.0, self.Z0, self.mode, starting=False)
        st = self.st
        assert st is not None
        self._arm(watch)
        st.set_indicator(None)
        while st.n < step:
            st.advance(step, self._fill)
        self.solved += st.solved
        self.done = step

    def _chord(self, k: int, tau: float, second: bool) -> NDArray[np.float64] | None:
        """``f(τ-)`` on the scheme's own chord: the linear interpolant, at ``τ``, of ``f`` between the
        step's left end (``t_{k-1}``, or the previous event in the same step) and the ``f_k`` solved
        without this event.

        Taking ``f(τ-)`` from the chord rather than from the interpolated state keeps the piece before
        the event identical to the step the scheme would take without it, so only the jump of ``f``
        is new; with ``f(τ-) = A Z(τ-) + B w`` instead, stiff steps (``h |λ| >~ 10``) with events in
        consecutive steps amplified the error by a factor ~10 per event.
        """
        st = self.st
        assert st is not None
        if second:
            assert self._step_events is not None
            prev = self._step_events[1][-1]
            t_left, f_left = prev.tau, prev.f_plus
        else:
            t_left, f_left = float(st.time(k - 1)), st.physical_f(k - 1)
        t_k = float(st.time(k))
        if not t_k > t_left:
            return None
        theta = (tau - t_left) / (t_k - t_left)
        return np.asarray(f_left + theta * (st.physical_f(k) - f_left))

    def event(self, tau: float, Z_minus: NDArray[np.float64], Z_plus: NDArray[np.float64], mode: int) -> None:
        """Apply the event inside its grid step with the sub-step correction; the history continues."""
        st = self.st
        assert st is not None
        k = self._index_of(tau)
        if st.n > k and not st.can_roll_back(k) and abs(float(st.time(k)) - tau) <= 2e-9 * self.h:
            # on the grid point t_k (within _index_of's tolerance) whose leaf is already pushed: the
            # crossing was seen in the next step, and it is the same event as the left end of step
            # k + 1, which can still be solved again
            k += 1
        old = self.systems[self.mode]
        new = self.systems[mode]
        w_minus = self.exogenous(np.array([tau]), left_end=True)[0]
        w_plus = self.exogenous(np.array([tau]))[0]
        f_jump = new.rhs(Z_plus, w_plus) - old.rhs(Z_minus, w_minus)
        second = self._step_events is not None and self._step_events[0] == k
        f_minus = self._chord(k, tau, second) if st.n >= k else None
        if f_minus is None:
            f_minus = old.rhs(Z_minus, w_minus)
        piece = EventPiece(tau, f_minus, f_minus + f_jump, Z_plus - Z_minus)
        pieces = [piece]
        lo, hi = k, min(k + 2 * NEAR + 2, st.n_max + 1)
        st.reserve(hi - 1)
        if second:
            assert self._step_events is not None
            # a second event in the same step: undo the first one's changes and apply both together
            _, first, snap_now = self._step_events
            st.c0[:] = snap_now[0]
            if st.use_near:
                st.near[lo:hi], st.vsrc[lo:hi] = snap_now[1], snap_now[2]
            pieces = [*first, piece]
        else:
            zeros = np.zeros((hi - lo, st.d))
            snap_now = (
                st.c0.copy(),
                st.near[lo:hi].copy() if st.use_near else zeros,
                st.vsrc[lo:hi].copy() if st.use_near else zeros,
            )
        self._step_events = (k, pieces, snap_now)
        self.mode = int(mode)
        if old is not new:
            st.set_dynamics(new.A)
        if st.n >= k:
            st.rollback(k)
        st.apply_events(k, pieces, self._fill)
        self.solved += 1
        tk = float(st.time(k))
        if abs(tk - tau) <= 1e-9 * self.h:  # the event sits on the grid point: it is that sample
            self._pending = (tau, st.x[k].copy(), self.W[k].copy())
            self.done = k
            self._recent = [(tau, st.x[k].copy())]
        else:
            self._pending = (tau, np.asarray(Z_plus, dtype=float).copy(), w_plus)
            self.done = k - 1
            self._recent = [(tau, np.asarray(Z_plus, dtype=float).copy())]
