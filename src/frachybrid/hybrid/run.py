"""One simulation run of a hybrid loop: the state :func:`frachybrid.simulate` drives step by step.

:class:`Run` keeps what changes during a run (the flow, the event watches, the schedule position,
the mode, the record) and offers the driver's steps:

``start``
    events that act at ``t = 0`` (a sampled-data loop's first sample), the initial signs, the
    Zeno screen of the schedule, and a one-pass run when the loop qualifies;
``advance``
    the flow towards the next scheduled instant (``None``: the run diverged);
``detect``
    the first state event among the new samples;
``locate``
    its instant inside its step, at the flow's order (``None``: suppressed by a dwell);
``scheduled``
    the scheduled instant a complete chunk ends on (``None``: nothing happens yet);
``apply``
    the events of the instant, recorded as two points, then the Zeno test;
``finish``
    the :class:`~frachybrid.hybrid.result.SimulationResult`.

Settings are one :class:`RunOptions`; Zeno handling is :class:`~frachybrid.hybrid.zeno.ZenoGuard`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import DivergenceWarning, ModelError, SolverError
from frachybrid.hybrid import compiled_events, sampling
from frachybrid.hybrid.events import Crossing, EventContext, EventSource, Watch, Watcher
from frachybrid.hybrid.flows import Chunk, CQKeepFlow, CQRestartFlow, Flow, LTIFlow
from frachybrid.hybrid.growth import growth
from frachybrid.hybrid.loop import Loop, LoopMatrices
from frachybrid.hybrid.memory import Coordinates, MemoryPolicy, Restart
from frachybrid.hybrid.result import Event, SimulationResult
from frachybrid.hybrid.zeno import ZenoGuard
from frachybrid.timesim import indicator as layout
from frachybrid.timesim.methods import Method

__all__ = ["SMALL_CHUNK", "Instant", "Run", "RunOptions"]

#: Steps per chunk right after an event when a source is evaluated in Python (growing by half up to the
#: flow's limit while no event comes): bounds the steps solved past an event.
SMALL_CHUNK = 8


@dataclass(frozen=True)
class RunOptions:
    """The checked settings of one run (see :func:`frachybrid.simulate` for each)."""

    t_final: float
    dt: float
    method: Method
    policy: MemoryPolicy
    min_dwell: float
    max_events: int
    on_zeno: str
    zeno_dwell: float
    max_state: float
    #: Try the one-pass paths of :mod:`frachybrid.hybrid.sampling` for a sampled-data loop.
    one_pass: bool = True
    #: Try the compiled event path of :mod:`frachybrid.hybrid.compiled_events`.
    compiled_events: bool = True


@dataclass
class _Problem:
    """The loop in the working coordinates of a memory policy."""

    loop: Loop
    coords: Coordinates
    systems: list[LoopMatrices]
    reset_rows: set[int]

    @classmethod
    def build(cls, loop: Loop, policy: MemoryPolicy, t_final: float, dt: float) -> _Problem:
        n_p = loop.n_plant
        ctrl = loop.controller.reset
        reset_rows = {n_p + i for i in np.nonzero(ctrl.reset_mask)[0].tolist()} if ctrl is not None else set()
        coords = policy.coordinates(loop.alpha, reset_rows, t_final, dt)
        systems = []
        for m in range(loop.plant.n_modes):
            mats = loop.matrices(m)
            A, B = coords.lift(mats.A, mats.B)
            L = coords.L
            E = mats.E @ L
            ES = E if mats.ES is mats.E else mats.ES @ L  # the trigger: e itself, or C_s e
            Y, U = mats.Y @ L, mats.U @ L
            systems.append(LoopMatrices(A, B, Y, mats.Yw, U, mats.Uw, E, mats.Ew, ES, mats.ESw))
        return cls(loop, coords, systems, reset_rows)

    @property
    def integer(self) -> bool:
        return bool(np.all(self.coords.alpha == 1.0))

    def flow(self, opts: RunOptions) -> Flow:
        """The flow of these coordinates: the LTI flow for integer orders, else convolution quadrature."""
        loop, dt, t_final = self.loop, opts.dt, opts.t_final
        if self.integer:
            return LTIFlow(self.systems, loop.exogenous, dt)
        if opts.policy.keeps_history:
            return CQKeepFlow(self.systems, loop.exogenous, dt, self.coords.alpha, opts.method, t_final)
        horizon = math.ceil(t_final / dt)
        return CQRestartFlow(self.systems, loop.exogenous, dt, self.coords.alpha, opts.method, horizon)


@dataclass
class _Recorder:
    """Samples and events of the run, in working coordinates until the end."""

    t: list[NDArray[np.float64]] = field(default_factory=list)
    Z: list[NDArray[np.float64]] = field(default_factory=list)
    W: list[NDArray[np.float64]] = field(default_factory=list)
    mode: list[NDArray[np.int64]] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    kept: int = 0

    def samples(self, chunk: Chunk, lo: int, hi: int) -> None:
        if hi > lo:
            self.block(chunk.t[lo:hi], chunk.Z[lo:hi], chunk.W[lo:hi], chunk.mode)

    def block(
        self, t: NDArray[np.float64], Z: NDArray[np.float64], W: NDArray[np.float64], mode: int
    ) -> None:
        self.t.append(t)
        self.Z.append(Z)
        self.W.append(W)
        self.mode.append(np.full(t.size, mode, dtype=np.int64))
        self.kept += t.size

    def point(self, t: float, Z: NDArray[np.float64], W: NDArray[np.float64], mode: int) -> None:
        self.block(np.array([t]), Z[None, :], W[None, :], mode)


@dataclass(frozen=True)
class Instant:
    """An event instant: ``tau`` (s), the state ``Zm`` just before it and the events to apply there
    (``(source index, payload)``)."""

    tau: float
    Zm: NDArray[np.float64]
    todo: list[tuple[int, Any]]


def _signals(system: LoopMatrices, Z: NDArray[np.float64], W: NDArray[np.float64]) -> dict[str, float]:
    sig = system.signals(Z[None, :], W[None, :])
    return {k: float(v[0]) for k, v in sig.items()}


def input_scale(loop: Loop, t_final: float) -> float:
    """Largest ``|r|``, ``|d|``, ``|n|`` on ``[0, t_final]`` (sampled on 4097 points and at every jump),
    1 when they are all zero."""
    t = np.union1d(np.linspace(0.0, t_final, 4097), [b for b in loop.breakpoints if 0 <= b <= t_final])
    w = np.abs(loop.exogenous(t))
    w = w[np.isfinite(w)]
    return float(w.max()) if w.size and w.max() > 0 else 1.0


def diverged_at(chunk: Chunk, bound: float) -> int | None:
    """The first sample whose state is non-finite or beyond ``bound`` in magnitude, or None."""
    top = np.max(np.abs(chunk.Z))  # NaN when any state is NaN
    if top <= bound:  # the common case: one reduction, no error-state context
        return None
    with np.errstate(invalid="ignore"):
        bad = ~np.all(np.abs(chunk.Z) <= bound, axis=1)
    return int(np.argmax(bad))


class Run:
    """The changing state of one simulation (see the module docstring for its steps)."""

    def __init__(self, loop: Loop, opts: RunOptions) -> None:
        self.loop, self.opts = loop, opts
        self.problem = _Problem.build(loop, opts.policy, opts.t_final, opts.dt)
        self.flow = self.problem.flow(opts)
        self.sources: list[EventSource] = loop.event_sources()
        dwells = [opts.min_dwell if s.kind == "reset" else float(s.min_dwell) for s in self.sources]
        self.watcher = Watcher(self.sources, dwells)
        self.schedule = sorted(
            (float(t), k, i, payload)
            for i, src in enumerate(self.sources)
            for k, (t, payload) in enumerate(src.scheduled(opts.t_final, loop.plant.n_modes))
            if 0 < t < opts.t_final
        )
        self.mode = int(loop.plant.rule.initial_mode)
        if not 0 <= self.mode < loop.plant.n_modes:
            raise ModelError(f"initial mode {self.mode} out of range for {loop.plant.n_modes} subsystems")
        self.rec = _Recorder()
        self.zeno = ZenoGuard(opts.dt, opts.t_final, opts.on_zeno, opts.zeno_dwell)
        self.si = 0  # the next schedule entry
        self.eps_t = 1e-12 * opts.t_final
        self.t_now = 0.0
        self.t_next = 0.0
        self.events_on = True
        self.truncated = False
        self.diverged: float | None = None
        self.stopped = False
        self.max_steps = SMALL_CHUNK
        self._compiled: compiled_events.RestartPlan | None = None
        self.event_path = "python"
        self.compiled_instants = 0  # instants committed by the compiled event path
        self._wait = 0  # instants the Python path takes after the kernel handed a segment back
        self._short = 0  # instants in a row whose segment fitted the kernel (NSEG steps)
        self._segment_t0 = 0.0

    # ------------------------------------------------------------------------------ start
    def start(self) -> None:
        """Events at ``t = 0``, the first signs, the Zeno screen, and a one-pass run if one applies."""
        loop, coords, mode = self.loop, self.problem.coords, self.mode
        Z = np.zeros(coords.L.shape[1])
        W0 = loop.exogenous(np.array([0.0]))
        system = self.problem.systems[mode]
        for src in self.sources:  # events that also act at t = 0 (the first sample of a sampled-data loop)
            if getattr(src, "fires_at_start", False):
                X0 = coords.L @ Z
                out0 = src.apply(EventContext(0.0, X0, mode, _signals(system, Z, W0[0]), loop), None)
                X1 = np.asarray(out0.state, dtype=float)
                Z = coords.state(Z, X1, X1 != X0)
        self.flow.start(0.0, Z, mode)
        self.watcher.arm(mode)
        sig0, sc0 = system.signals(Z[None, :], W0), system.scales(Z[None, :], W0)
        for w in self.watcher.watches:  # the sign at t = 0 is the first one known
            w.scan(np.array([0.0]), sig0, 0, 1, sc0)
        self.rec.point(0.0, Z, W0[0], mode)
        self.schedule = self.zeno.screen(self.schedule, self.sources)
        if loop.sampled and self.opts.one_pass:
            self._one_pass(Z)
        if not self.opts.compiled_events:
            self.event_path = "python: event_path='python'"
        else:
            p = compiled_events.plan(self)
            self._compiled = None if isinstance(p, str) else p
            self.event_path = "compiled" if self._compiled is not None else f"python: {p}"

    def _one_pass(self, Z: NDArray[np.float64]) -> None:
        o = self.opts
        whole = sampling.one_pass(
            sampling.SampledRun(
                self.loop, self.problem.systems, self.problem.coords, self.flow, self.sources,
                self.watcher.watches, self.schedule, Z, o.t_final, o.dt, o.max_state,
            )
        )  # fmt: skip
        if whole is not None:  # the whole run in one pass: the event loop has nothing left to do
            self.rec.block(whole.t, whole.Z, whole.W, self.mode)
            self.rec.events.extend(whole.events)
            self.diverged = whole.diverged
            self.t_now = o.t_final

    def done(self) -> bool:
        """Whether the run has reached its horizon or stopped."""
        return self.stopped or self.t_now >= self.opts.t_final - self.eps_t

    # ------------------------------------------------------------------------------ steps
    def compiled_step(self) -> bool:
        """Segments from the current event on in the compiled event path
        (:mod:`frachybrid.hybrid.compiled_events`); False when the Python path takes the next one."""
        p = self._compiled
        if (
            p is None
            or self._wait
            or self._short < compiled_events.WARM_UP
            or not self.events_on
            or getattr(self.flow, "st", None) is not None
        ):
            return False
        n, code = compiled_events.advance(self, p)
        self.compiled_instants += n
        self._segment_t0 = self.t_now
        if self.watcher.watches[p.i_src].dwell:  # a Zeno dwell: the Python path from here on
            self._compiled = None
        if code == compiled_events.kernels.BAIL_SEGMENT:  # a segment too long: wait for short ones
            self._short = 0
        elif code != compiled_events.kernels.BAIL_DONE:
            self._wait = 1
        return n > 0 or self.stopped

    def advance(self) -> Chunk | None:
        """Flow towards the next scheduled instant; None when the run diverged in the new samples."""
        sched, eps_t = self.schedule, self.eps_t
        while self.si < len(sched) and sched[self.si][0] <= self.t_now + eps_t:
            self.si += 1
        self.t_next = sched[self.si][0] if self.si < len(sched) else self.opts.t_final
        python_watch = self.events_on and self.watcher.python_evaluated
        chunk = self.flow.advance(
            self.t_next,
            self.watcher.primary if self.events_on else None,
            self.max_steps if python_watch else None,
        )
        self.max_steps = min(self.max_steps + self.max_steps // 2, 1 << 20)
        bad = diverged_at(chunk, self.opts.max_state)
        if bad is not None:
            self.rec.samples(chunk, 1, bad)
            self._diverge(float(chunk.t[bad]))
            return None
        return chunk

    def _diverge(self, t: float) -> None:
        self.diverged = t
        self.stopped = True

    def detect(self, chunk: Chunk) -> tuple[int, Watch] | None:
        """The first sample of ``chunk`` where a state event fires, with its watch."""
        if not (self.events_on and self.watcher.needed_signals and chunk.t.size > 1):
            return None
        system = self.problem.systems[chunk.mode]
        return self.watcher.scan(
            chunk.t, system.signals(chunk.Z, chunk.W), 1, system.scales(chunk.Z, chunk.W)
        )

    def locate(self, chunk: Chunk, hit: tuple[int, Watch]) -> Instant | None:
        """The instant of the state event at sample ``k``; None when a dwell suppresses it (the sample
        is consumed) or the flow cannot locate it (the run diverged)."""
        k, watch = hit
        try:
            tau, Zm = self.flow.locate(chunk, k, watch)
        except SolverError:
            self.rec.samples(chunk, 1, k)
            self._diverge(float(chunk.t[k]))
            return None
        if watch.in_dwell(tau):
            # located inside the dwell (the sample that fired lies after it): suppressed, consumed
            ind = watch.indicator
            value = 1.0
            if isinstance(ind, Crossing) and ind.is_linear:
                sig_k = self.problem.systems[chunk.mode].signals(chunk.Z[k : k + 1], chunk.W[k : k + 1])
                value = float(sig_k[str(ind.signal)][0] - ind.level)
            watch.suppress(math.copysign(1.0, value))
            self._keep(chunk)
            return None
        self.rec.samples(chunk, 1, k)
        return Instant(tau, Zm, [(self.watcher.watches.index(watch), None)])

    def _keep(self, chunk: Chunk) -> None:
        self.rec.samples(chunk, 1, chunk.t.size)
        self.t_now = float(chunk.t[-1])

    def scheduled(self, chunk: Chunk) -> Instant | None:
        """The scheduled instant a complete chunk stops on; None when the chunk is incomplete (kept,
        the flow goes on) or ends the run."""
        if not chunk.complete:
            self._keep(chunk)
            return None
        t_final, eps_t = self.opts.t_final, self.eps_t
        # the stop instant is recorded by apply as the event's two points (a chunk of a global grid
        # ends before it: all its samples are kept)
        at_stop = self.flow.ends_on_stop and self.t_next < t_final - eps_t
        self.rec.samples(chunk, 1, chunk.t.size - (1 if at_stop else 0))
        if self.t_next >= t_final - eps_t:
            self.stopped = True
            return None
        tau, todo = self.t_next, []
        while self.si < len(self.schedule) and abs(self.schedule[self.si][0] - tau) <= eps_t:
            todo.append((self.schedule[self.si][2], self.schedule[self.si][3]))
            self.si += 1
        return Instant(tau, self.flow.state_at_stop(chunk, tau), todo)

    def apply(self, chunk: Chunk, instant: Instant) -> None:
        """Apply the events of ``instant``, record its left and right points, then test for Zeno."""
        loop, tau, Zm = self.loop, instant.tau, instant.Zm
        w_plus = loop.exogenous_at(tau)
        # the left limit differs only where an exogenous signal jumps
        w_minus = loop.exogenous_at(tau, left_end=True) if loop.breakpoints else w_plus
        Z_new, applied = self._events(tau, Zm, w_plus, instant.todo)
        self.rec.point(tau, Zm, w_minus, chunk.mode)
        self.rec.point(tau, Z_new, w_plus, self.mode)
        for i_src, _ in applied:
            self.watcher.watches[i_src].fired(tau)
        if self.mode != chunk.mode:
            self.watcher.arm(self.mode)
        if self.truncated and self.events_on:
            self.events_on = False
        self.flow.event(tau, Zm, Z_new, self.mode)
        self.t_now = tau
        self.max_steps = SMALL_CHUNK
        if self._wait:
            self._wait -= 1
        short = tau - self._segment_t0 <= compiled_events.NSEG * self.opts.dt
        self._short = self._short + 1 if short else 0
        self._segment_t0 = tau
        self.zeno.observe(applied, tau, self.watcher)
        if self.zeno.stops(self.t_now):
            self.stopped = True

    def _events(
        self, tau: float, Zm: NDArray[np.float64], w_plus: NDArray[np.float64], todo: list[tuple[int, Any]]
    ) -> tuple[NDArray[np.float64], list[tuple[int, str]]]:
        """Each event of the instant in turn on the state the previous one left: the new state and
        ``(source index, kind)`` of those applied."""
        coords = self.problem.coords
        X_new, Z_new = coords.L @ Zm, Zm
        applied: list[tuple[int, str]] = []
        for i_src, payload in todo:
            src = self.sources[i_src]
            if src.kind == "break" or (not self.events_on and src.kind != "sample"):
                continue
            if src.kind != "sample" and len(self.rec.events) >= self.opts.max_events:
                self.truncated = True
                continue
            wch = self.watcher.watches[i_src]
            if wch.in_dwell(tau):  # a scheduled event too close to the previous one
                wch.state[layout.IND_SUPPRESSED] += 1.0
                continue
            signals = _signals(self.problem.systems[self.mode], Z_new, w_plus)
            out = src.apply(EventContext(tau, X_new, self.mode, signals, self.loop), payload)
            X_after = np.asarray(out.state, dtype=float)
            Z_new = coords.state(Z_new, X_after, X_after != X_new)
            X_prev, X_new = X_new, coords.L @ Z_new
            mode_prev, self.mode = self.mode, int(out.mode)
            applied.append((i_src, src.kind))
            kind = src.kind if out.kind is None else out.kind
            if kind and kind != "sample":
                self.rec.events.append(Event(tau, kind, X_prev, X_new.copy(), mode_prev, self.mode))  # type: ignore[arg-type]
        return Z_new, applied

    # ------------------------------------------------------------------------------ finish
    def finish(self) -> SimulationResult:
        """The result; a divergence or a flagged growth is warned about."""
        if self.diverged is not None:
            warnings.warn(
                f"the simulation diverged at t = {self.diverged:.6g} s (a state became non-finite or "
                f"exceeded {self.opts.max_state:g}): it stops there (see SimulationResult.diverged)",
                DivergenceWarning,
                stacklevel=_checks.external_stacklevel(),
            )
        result = self._result()
        if self.diverged is None and result.growth is not None and result.growth.flagged:
            warnings.warn(
                f"the loop's output grew: {result.growth.reason} (see SimulationResult.growth)",
                DivergenceWarning,
                stacklevel=_checks.external_stacklevel(),
            )
        return result

    def _settings(self) -> dict[str, Any]:
        o, problem, rec = self.opts, self.problem, self.rec
        settings: dict[str, Any] = {
            "t_final": o.t_final,
            "dt": o.dt,
            "method": "exact-lti" if problem.integer else type(o.method).__name__,
            **o.policy.settings(o.t_final, o.dt),
            "flow": type(self.flow).__name__,
            "min_dwell": o.min_dwell,
            "max_events": o.max_events,
            "on_zeno": o.on_zeno,
            "zeno_dwell": o.zeno_dwell,
            "solved_steps": int(self.flow.solved),
            "event_path": (
                compiled_events.UNUSED
                if self.event_path == "compiled" and not self.compiled_instants
                else self.event_path
            ),
            "compiled_instants": self.compiled_instants,
            "kept_steps": int(rec.kept),
        }
        if "oustaloup" not in settings:
            settings["oustaloup"] = None
        alpha = self.loop.alpha
        if isinstance(o.policy, Restart) and rec.events:
            kept = [i for i in range(alpha.size) if alpha[i] != 1.0 and i not in problem.reset_rows]
            if kept:
                settings["memory_note"] = (
                    f"memory='restart' also restarted the history of the non-reset fractional states {kept} "
                    f"at each of the {len(rec.events)} events; use memory='keep' (exact) or 'oustaloup' to "
                    "keep it"
                )
        return settings

    def _result(self) -> SimulationResult:
        loop, problem, rec = self.loop, self.problem, self.rec
        t = np.concatenate(rec.t)
        Z = np.vstack(rec.Z)
        W = np.vstack(rec.W)
        md = np.concatenate(rec.mode)
        X = Z @ problem.coords.L.T
        y, u, e = np.empty(t.size), np.empty(t.size), np.empty(t.size)
        for m, sys in enumerate(problem.systems):
            sel = md == m
            if np.any(sel):
                sig = sys.signals(Z[sel], W[sel])
                y[sel], u[sel], e[sel] = sig["y"], sig["u"], sig["e"]
        n_p = loop.n_plant
        return SimulationResult(
            t, W[:, 0], y, u, e, X[:, :n_p], X[:, n_p:], md, tuple(rec.events), self.watcher.suppressed,
            self.truncated, self._settings(), self.zeno.record, self.diverged,
            growth(t, y, W, Z[0], self.diverged, loop),
        )  # fmt: skip
