"""Event-driven simulation of hybrid (switching / reset) fractional closed loops.

Between events the loop is linear, ``D^α X = A_m X + B_m w(t)`` with ``X = [x_p, x_c]`` and
``w = [r, d, n]``.  :func:`simulate` is one loop::

    advance  the flow (hybrid.flows) towards the next scheduled instant
    detect   the first state event in the new samples (hybrid.events.Watcher)
    locate   it inside its step, at the flow's order
    apply    the events of that instant (reset maps, mode changes: EventSource.apply)
    record   samples and events; watch for Zeno behaviour and divergence

What an event is lives in the event sources (reset conditions, switching rules), how a segment
flows lives in the flow, and what memory means lives in the memory policy (hybrid.memory).

Abnormal endings are reported, never silent:

* **Zeno behaviour** (event times accumulating geometrically, or an event at nearly every step for
  :data:`ZENO_WINDOW` events in a row) issues a :class:`~frachybrid.errors.ZenoWarning`, is recorded
  in ``result.zeno`` and, by ``on_zeno``: ``"regularize"`` (default) imposes a minimum dwell of
  ``zeno_dwell`` (default ``10 dt``) between that source's events from then on; ``"stop"`` ends
  the run there; ``"raise"`` raises :class:`~frachybrid.errors.ZenoError`.
* **max_events**: after that many events no more are applied; ``result.events_truncated``.
* **Divergence**: a non-finite state, or one beyond ``max_state`` in magnitude (by default
  :data:`DIVERGENCE_BOUND` times the loop's scale), stops the run; ``result.diverged`` holds the
  time and a :class:`~frachybrid.errors.DivergenceWarning` is issued.  Growth short of that is
  judged against the loop's own scale, with the closed-loop verdict of a linear loop
  (``result.growth``, :mod:`frachybrid.hybrid.growth`); a flagged growth warns too.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections import defaultdict, deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import DivergenceWarning, ModelError, SolverError, ZenoError, ZenoWarning
from frachybrid.hybrid import sampling
from frachybrid.hybrid.events import Crossing, EventContext, EventSource, Watcher
from frachybrid.hybrid.flows import Chunk, CQKeepFlow, CQRestartFlow, Flow, LTIFlow
from frachybrid.hybrid.growth import growth
from frachybrid.hybrid.loop import Loop, LoopMatrices
from frachybrid.hybrid.memory import MEMORY, Coordinates, MemoryPolicy, Restart, as_memory
from frachybrid.hybrid.result import Event, SimulationResult, Zeno
from frachybrid.timesim import fft
from frachybrid.timesim import indicator as layout
from frachybrid.timesim.methods import Method, get_method

__all__ = ["DIVERGENCE_BOUND", "MEMORY", "ZENO_WINDOW", "simulate"]

#: States beyond this magnitude count as diverged (the run stops before float overflow).
DIVERGENCE_BOUND = 1e100
#: Events in a row, on average within three steps of each other (none more than five apart),
#: that count as chattering; also the length of the sequence tested for geometric accumulation.
ZENO_WINDOW = 12
#: Steps per chunk right after an event when a source is evaluated in Python (growing by half up to the
#: flow's limit while no event comes): bounds the steps solved past an event.
SMALL_CHUNK = 8
ON_ZENO = ("regularize", "stop", "raise")
#: Run a qualifying sampled-data loop with a linear discrete controller and no state events in one
#: pass instead of sample by sample through the event loop: an exact integer-order plant compiled
#: (:func:`frachybrid.hybrid.sampling.compiled_run`), a fractional plant with its memory kept by
#: superposition of step responses (:func:`frachybrid.hybrid.sampling.superposed_run`).  False
#: forces the event loop (the tests compare them).
COMPILED_SAMPLING = True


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
            systems.append(LoopMatrices(A, B, mats.Y @ L, mats.Yw, mats.U @ L, mats.Uw, mats.E @ L, mats.Ew))
        return cls(loop, coords, systems, reset_rows)

    @property
    def integer(self) -> bool:
        return bool(np.all(self.coords.alpha == 1.0))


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


class _ZenoMonitor:
    """Accumulating or chattering events of one source (see the module docstring)."""

    def __init__(self, dt: float, t_final: float) -> None:
        self.dt, self.t_final = dt, t_final
        self.times: dict[int, deque[float]] = defaultdict(lambda: deque(maxlen=ZENO_WINDOW + 1))
        self.counts: dict[int, int] = defaultdict(int)
        self.flagged: set[int] = set()

    def observe(self, source: int, t: float) -> tuple[str, float] | None:
        q = self.times[source]
        q.append(t)
        self.counts[source] += 1
        if source in self.flagged or len(q) < ZENO_WINDOW + 1:
            return None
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


def _schedule_chatters(times: NDArray[np.float64], dt: float) -> int | None:
    """The index of the scheduled instant at which :class:`_ZenoMonitor` would call these instants
    chattering (the same test, on the schedule before the run), or None."""
    if times.size < ZENO_WINDOW + 1:
        return None
    d = np.lib.stride_tricks.sliding_window_view(np.diff(times), ZENO_WINDOW)
    bad = np.nonzero((d.mean(axis=1) <= 3.0 * dt) & (d.max(axis=1) <= 5.0 * dt))[0]
    return int(bad[0]) + ZENO_WINDOW if bad.size else None


def _thin(times: list[float], dwell: float) -> list[int]:
    """Indices of the instants kept when each must follow the last kept one by ``dwell``."""
    keep, last = [], -math.inf
    for i, t in enumerate(times):
        if t - last >= dwell * (1 - 1e-12):
            keep.append(i)
            last = t
    return keep


def _scheduled_zeno(
    schedule: list[tuple[float, int, int, Any]],
    sources: list[EventSource],
    dt: float,
    on_zeno: str,
    z_dwell: float,
) -> tuple[list[tuple[float, int, int, Any]], Zeno | None, float]:
    """Scheduled events closer than the step allows (periodic resets faster than ``dt``) are Zeno
    by construction: flagged before the run, as the run would flag them, and handled by ``on_zeno``
    at once (``"regularize"`` thins them to ``z_dwell`` from the flagged instant, ``"stop"`` ends
    the run there, ``"raise"`` raises) instead of stepping to each of them.  Returns the schedule,
    the Zeno record and the time the run stops (``inf`` to run to the end)."""
    for i_src, src in enumerate(sources):
        if src.kind in ("sample", "break"):
            continue
        mine = [e for e in schedule if e[2] == i_src]
        k = _schedule_chatters(np.array([e[0] for e in mine]), dt)
        if k is None:
            continue
        t_z = mine[k][0]
        msg = (
            f"scheduled {src.kind} events chattering near t = {t_z:.6g} s "
            f"({k + 1} so far, on average at most 3 dt apart)"
        )
        if on_zeno == "raise":
            raise ZenoError(msg + "; on_zeno='raise'")
        warnings.warn(
            msg
            + (
                f": a dwell of {z_dwell:.3g} s is imposed from here on"
                if on_zeno == "regularize"
                else ": stopped"
            ),
            ZenoWarning,
            stacklevel=_checks.external_stacklevel(),
        )
        zeno = Zeno(
            t_z, k + 1, "chattering", on_zeno, z_dwell if on_zeno == "regularize" else 0.0, math.nan, src.kind
        )
        if on_zeno == "stop":
            return [e for e in schedule if e[2] != i_src or e[0] <= t_z], zeno, t_z
        later = [e for e in mine if e[0] > t_z]
        kept_idx = _thin([t_z] + [e[0] for e in later], z_dwell)[1:]  # index 0 is t_z itself
        kept = {id(later[j - 1]) for j in kept_idx}
        out = [e for e in schedule if e[2] != i_src or e[0] <= t_z or id(e) in kept]
        return out, zeno, math.inf
    return schedule, None, math.inf


def _signals(system: LoopMatrices, Z: NDArray[np.float64], W: NDArray[np.float64]) -> dict[str, float]:
    sig = system.signals(Z[None, :], W[None, :])
    return {k: float(v[0]) for k, v in sig.items()}


def _flow(problem: _Problem, policy: MemoryPolicy, method: Method, dt: float, t_final: float) -> Flow:
    loop = problem.loop
    if problem.integer:
        return LTIFlow(problem.systems, loop.exogenous, dt)
    if policy.keeps_history:
        return CQKeepFlow(problem.systems, loop.exogenous, dt, problem.coords.alpha, method, t_final)
    horizon = math.ceil(t_final / dt)
    return CQRestartFlow(problem.systems, loop.exogenous, dt, problem.coords.alpha, method, horizon)


def _input_scale(loop: Loop, t_final: float) -> float:
    """Largest ``|r|``, ``|d|``, ``|n|`` on ``[0, t_final]`` (sampled on 4097 points and at every jump),
    1 when they are all zero."""
    t = np.union1d(np.linspace(0.0, t_final, 4097), [b for b in loop.breakpoints if 0 <= b <= t_final])
    w = np.abs(loop.exogenous(t))
    w = w[np.isfinite(w)]
    return float(w.max()) if w.size and w.max() > 0 else 1.0


def _diverged(chunk: Chunk, bound: float) -> int | None:
    """The first sample whose state is non-finite or beyond ``bound`` in magnitude, or None."""
    top = np.max(np.abs(chunk.Z))  # NaN when any state is NaN
    if top <= bound:  # the common case: one reduction, no error-state context
        return None
    with np.errstate(invalid="ignore"):
        bad = ~np.all(np.abs(chunk.Z) <= bound, axis=1)
    return int(np.argmax(bad))


def simulate(
    loop: Loop,
    t_final: float,
    dt: float,
    method: str | Method = "trapezoidal",
    memory: str | MemoryPolicy | None = None,
    *,
    min_dwell: float = 0.0,
    max_events: int = 10_000,
    on_zeno: str = "regularize",
    zeno_dwell: float | None = None,
    max_state: float | None = None,
    oustaloup: tuple[float, float, int] | None = None,
) -> SimulationResult:
    """Simulate a (hybrid) closed loop on ``[0, t_final]`` seconds with step ``dt``.

    Parameters
    ----------
    loop : Loop
    t_final, dt : float
        Horizon and nominal step (s).  Integer-order flows take steps of ``dt`` (shortened to end
        on scheduled instants); fractional segments use the largest uniform step ``<= dt`` that ends
        on the next scheduled instant (``"restart"``) or one global grid (``"keep"``).
    method : str or Method
        Fractional solver method (ignored for integer-order flows, which are exact).
    memory : str or MemoryPolicy, optional
        Default ``"restart"``, except for a sampled-data loop (a discrete controller) whose plant has
        fractional states: ``"keep"`` there, since samples are not events of the plant and must not
        cut its memory.
        :class:`~frachybrid.hybrid.memory.Restart` (``"restart"``), ``Keep`` (``"keep"``),
        ``OustaloupMemory`` (``"oustaloup"``) or ``ResetRestart`` (``"reset-restart"``); see
        :mod:`frachybrid.hybrid.memory`.
    min_dwell : float
        Minimum time (s) between resets; closer ones are suppressed and counted.
    max_events : int
        Apply at most this many events (then ``result.events_truncated``).
    on_zeno : {"regularize", "stop", "raise"}
        What to do when events accumulate or chatter (see the module docstring).
    zeno_dwell : float, optional
        The dwell (s) imposed by ``"regularize"`` (default ``max(10 dt, min_dwell)``).
    max_state : float, optional
        States beyond this magnitude stop the run as diverged (default
        :data:`DIVERGENCE_BOUND` times the loop's scale, the largest ``|r|``, ``|d|``, ``|n|`` over
        the run, at most 1e300).  Growth short of it is judged by ``result.growth``
        (:mod:`frachybrid.hybrid.growth`).
    oustaloup : (w_b, w_h, n), optional
        Band (rad/s) and order of the filters of the Oustaloup policies (shorthand for
        ``memory=OustaloupMemory((w_b, w_h), n)``).

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 10.0, 1e-2)
    >>> round(float(r.reset_times[0]), 6)  # 4π/(3√3)
    2.418399
    """
    if not isinstance(loop, Loop):
        raise ModelError(f"loop must be a frachybrid.Loop, got {type(loop).__name__}")
    t_final, dt, _ = _checks.time_grid(t_final, dt, 17 * loop.alpha.size + 12, what="simulate", whole=False)
    if memory is None:
        memory = "keep" if loop.sampled and np.any(loop.plant.alpha != 1.0) else "restart"
    policy = as_memory(memory, oustaloup)
    meth = get_method(method)
    min_dwell = _checks.real(min_dwell, "min_dwell (s)", SolverError, low=0.0)
    max_events = _checks.integer(max_events, "max_events", SolverError, low=0)
    if not isinstance(on_zeno, str) or on_zeno not in ON_ZENO:
        raise SolverError(f"on_zeno must be one of {ON_ZENO}, got {_checks.show(on_zeno)}")
    z_dwell = (
        max(10 * dt, min_dwell)
        if zeno_dwell is None
        else _checks.positive(zeno_dwell, "zeno_dwell (s)", SolverError)
    )
    if max_state is None:
        max_state = min(DIVERGENCE_BOUND * _input_scale(loop, t_final), 1e300)
    max_state = _checks.real(max_state, "max_state", SolverError, low=0.0, low_open=True)
    # long transforms keep one buffer for the run (see frachybrid.timesim.fft.scope)
    with fft.scope():
        problem = _Problem.build(loop, policy, t_final, dt)
        flow = _flow(problem, policy, meth, dt, t_final)
        sources: list[EventSource] = loop.event_sources()
        watcher = Watcher(sources, [min_dwell if s.kind == "reset" else float(s.min_dwell) for s in sources])
        schedule = sorted(
            (float(t), k, i, payload)
            for i, src in enumerate(sources)
            for k, (t, payload) in enumerate(src.scheduled(t_final, loop.plant.n_modes))
            if 0 < t < t_final
        )
        mode = int(loop.plant.rule.initial_mode)
        if not 0 <= mode < loop.plant.n_modes:
            raise ModelError(f"initial mode {mode} out of range for {loop.plant.n_modes} subsystems")
        coords = problem.coords
        jumps = bool(loop.breakpoints)
        Z = np.zeros(coords.L.shape[1])
        W0 = loop.exogenous(np.array([0.0]))
        for src in sources:  # events that also act at t = 0 (the first sample of a sampled-data loop)
            if getattr(src, "fires_at_start", False):
                X0 = coords.L @ Z
                out0 = src.apply(
                    EventContext(0.0, X0, mode, _signals(problem.systems[mode], Z, W0[0]), loop), None
                )
                X1 = np.asarray(out0.state, dtype=float)
                Z = coords.state(Z, X1, X1 != X0)
        flow.start(0.0, Z, mode)
        watcher.arm(mode)
        sig0 = problem.systems[mode].signals(Z[None, :], W0)
        sc0 = problem.systems[mode].scales(Z[None, :], W0)
        for w in watcher.watches:  # the sign at t = 0 is the first one known
            w.scan(np.array([0.0]), sig0, 0, 1, sc0)
        rec = _Recorder()
        rec.point(0.0, Z, W0[0], mode)
        zeno_mon = _ZenoMonitor(dt, t_final)
        schedule, zeno, stop_at = _scheduled_zeno(schedule, sources, dt, on_zeno, z_dwell)
        if zeno is not None:
            zeno_mon.flagged.update(i for i, s in enumerate(sources) if s.kind == zeno.source)
        diverged: float | None = None
        truncated = False
        si = 0
        eps_t = 1e-12 * t_final
        t_now = 0.0
        events_on = True
        max_steps = SMALL_CHUNK
        if loop.sampled and COMPILED_SAMPLING:
            whole = sampling.one_pass(
                sampling.SampledRun(
                    loop,
                    problem.systems,
                    coords,
                    flow,
                    sources,
                    watcher.watches,
                    schedule,
                    Z,
                    t_final,
                    dt,
                    max_state,
                )
            )
            if whole is not None:  # the whole run in one pass: the loop below has nothing left to do
                rec.block(whole.t, whole.Z, whole.W, mode)
                rec.events.extend(whole.events)
                diverged = whole.diverged
                t_now = t_final
        while t_now < t_final - eps_t:
            while si < len(schedule) and schedule[si][0] <= t_now + eps_t:
                si += 1
            t_next = schedule[si][0] if si < len(schedule) else t_final
            # ---------------------------------------------------------------- advance
            python_watch = events_on and watcher.python_evaluated
            chunk = flow.advance(
                t_next, watcher.primary if events_on else None, max_steps if python_watch else None
            )
            max_steps = min(max_steps + max_steps // 2, 1 << 20)
            bad = _diverged(chunk, max_state)
            if bad is not None:
                rec.samples(chunk, 1, bad)
                diverged = float(chunk.t[bad])
                break
            # ---------------------------------------------------------------- detect
            hit = None
            if events_on and watcher.needed_signals and chunk.t.size > 1:
                system = problem.systems[chunk.mode]
                hit = watcher.scan(
                    chunk.t, system.signals(chunk.Z, chunk.W), 1, system.scales(chunk.Z, chunk.W)
                )
            todo: list[tuple[int, Any]]
            if hit is not None:
                k, watch = hit
                # ------------------------------------------------------------ locate
                try:
                    tau, Zm = flow.locate(chunk, k, watch)
                except SolverError:
                    diverged = float(chunk.t[k])
                    rec.samples(chunk, 1, k)
                    break
                if watch.in_dwell(tau):
                    # located inside the dwell (the sample that fired lies after it): suppressed, consumed
                    sig_k = system.signals(chunk.Z[k : k + 1], chunk.W[k : k + 1])
                    ind = watch.indicator
                    value = (
                        float(sig_k[str(ind.signal)][0] - ind.level)
                        if isinstance(ind, Crossing) and ind.is_linear
                        else 1.0
                    )
                    watch.suppress(math.copysign(1.0, value))
                    rec.samples(chunk, 1, chunk.t.size)
                    t_now = float(chunk.t[-1])
                    continue
                rec.samples(chunk, 1, k)
                todo = [(watcher.watches.index(watch), None)]
            elif chunk.complete:
                # the stop instant is recorded below as the event's two points (a chunk of a global
                # grid ends before it: all its samples are kept)
                at_stop = flow.ends_on_stop and t_next < t_final - eps_t
                rec.samples(chunk, 1, chunk.t.size - (1 if at_stop else 0))
                if t_next >= t_final - eps_t:
                    break
                tau = t_next
                Zm = flow.state_at_stop(chunk, tau)
                todo = []
                while si < len(schedule) and abs(schedule[si][0] - tau) <= eps_t:
                    todo.append((schedule[si][2], schedule[si][3]))
                    si += 1
            else:
                rec.samples(chunk, 1, chunk.t.size)
                t_now = float(chunk.t[-1])
                continue
            # ---------------------------------------------------------------- apply
            w_plus = loop.exogenous(np.array([tau]))[0]
            # the left limit differs only where an exogenous signal jumps
            w_minus = loop.exogenous(np.array([tau]), left_end=True)[0] if jumps else w_plus
            X_new, Z_new = coords.L @ Zm, Zm
            applied: list[tuple[int, str]] = []
            for i_src, payload in todo:
                src = sources[i_src]
                if src.kind == "break" or (not events_on and src.kind != "sample"):
                    continue
                if src.kind != "sample" and len(rec.events) >= max_events:
                    truncated = True
                    continue
                wch = watcher.watches[i_src]
                if wch.in_dwell(tau):  # a scheduled event too close to the previous one
                    wch.state[layout.IND_SUPPRESSED] += 1.0
                    continue
                ctx = EventContext(tau, X_new, mode, _signals(problem.systems[mode], Z_new, w_plus), loop)
                out = src.apply(ctx, payload)
                X_after = np.asarray(out.state, dtype=float)
                Z_new = coords.state(Z_new, X_after, X_after != X_new)
                X_prev, X_new = X_new, coords.L @ Z_new
                mode_prev, mode = mode, int(out.mode)
                applied.append((i_src, src.kind))
                kind = src.kind if out.kind is None else out.kind
                if kind and kind != "sample":
                    rec.events.append(Event(tau, kind, X_prev, X_new.copy(), mode_prev, mode))  # type: ignore[arg-type]
            # ---------------------------------------------------------------- record
            rec.point(tau, Zm, w_minus, chunk.mode)
            rec.point(tau, Z_new, w_plus, mode)
            for i_src, _ in applied:
                watcher.watches[i_src].fired(tau)
            if mode != chunk.mode:
                watcher.arm(mode)
            if truncated and events_on:
                events_on = False
            flow.event(tau, Zm, Z_new, mode)
            t_now = tau
            max_steps = SMALL_CHUNK
            for i_src, kind in applied:
                if kind == "sample":  # regular by construction
                    continue
                found = zeno_mon.observe(i_src, tau)
                if found is None:
                    continue
                z_kind, limit = found
                zeno_mon.flagged.add(i_src)
                msg = (
                    f"{kind} events {z_kind} near t = {tau:.6g} s ({zeno_mon.counts[i_src]} so far"
                    + (f", accumulating at t = {limit:.6g} s" if math.isfinite(limit) else "")
                    + ")"
                )
                if on_zeno == "raise":
                    raise ZenoError(msg + "; on_zeno='raise'")
                zeno = Zeno(
                    tau,
                    zeno_mon.counts[i_src],
                    z_kind,  # type: ignore[arg-type]
                    on_zeno,
                    z_dwell if on_zeno == "regularize" else 0.0,
                    limit,
                    kind,
                )
                warnings.warn(
                    msg
                    + (
                        f": a dwell of {z_dwell:.3g} s is imposed from here on"
                        if on_zeno == "regularize"
                        else ": stopped"
                    ),
                    ZenoWarning,
                    stacklevel=_checks.external_stacklevel(),
                )
                if on_zeno == "regularize":
                    watcher.watches[i_src].set_dwell(max(z_dwell, watcher.watches[i_src].dwell))
                    watcher.dwells[i_src] = max(z_dwell, watcher.dwells[i_src])
            if zeno is not None and zeno.action == "stop" and t_now >= min(stop_at, zeno.time):
                break
        if diverged is not None:
            warnings.warn(
                f"the simulation diverged at t = {diverged:.6g} s (a state became non-finite or exceeded "
                f"{max_state:g}): it stops there (see SimulationResult.diverged)",
                DivergenceWarning,
                stacklevel=_checks.external_stacklevel(),
            )
        result = _assemble(
            problem,
            rec,
            policy,
            meth,
            flow,
            t_final,
            dt,
            min_dwell,
            max_events,
            on_zeno,
            z_dwell,
            watcher,
            truncated,
            zeno,
            diverged,
        )
        if diverged is None and result.growth is not None and result.growth.flagged:
            warnings.warn(
                f"the loop's output grew: {result.growth.reason} (see SimulationResult.growth)",
                DivergenceWarning,
                stacklevel=_checks.external_stacklevel(),
            )
        return result


def _assemble(
    problem: _Problem,
    rec: _Recorder,
    policy: MemoryPolicy,
    meth: Method,
    flow: Flow,
    t_final: float,
    dt: float,
    min_dwell: float,
    max_events: int,
    on_zeno: str,
    z_dwell: float,
    watcher: Watcher,
    truncated: bool,
    zeno: Zeno | None,
    diverged: float | None,
) -> SimulationResult:
    loop = problem.loop
    t = np.concatenate(rec.t)
    Z = np.vstack(rec.Z)
    W = np.vstack(rec.W)
    md = np.concatenate(rec.mode)
    X = Z @ problem.coords.L.T
    y = np.empty(t.size)
    u = np.empty(t.size)
    e = np.empty(t.size)
    for m, sys in enumerate(problem.systems):
        sel = md == m
        if np.any(sel):
            sig = sys.signals(Z[sel], W[sel])
            y[sel], u[sel], e[sel] = sig["y"], sig["u"], sig["e"]
    settings: dict[str, Any] = {
        "t_final": t_final,
        "dt": dt,
        "method": "exact-lti" if problem.integer else type(meth).__name__,
        **policy.settings(t_final, dt),
        "flow": type(flow).__name__,
        "min_dwell": min_dwell,
        "max_events": max_events,
        "on_zeno": on_zeno,
        "zeno_dwell": z_dwell,
        "solved_steps": int(flow.solved),
        "kept_steps": int(rec.kept),
    }
    if "oustaloup" not in settings:
        settings["oustaloup"] = None
    n_p = loop.n_plant
    alpha = loop.alpha
    if isinstance(policy, Restart) and rec.events:
        kept = [i for i in range(alpha.size) if alpha[i] != 1.0 and i not in problem.reset_rows]
        if kept:
            settings["memory_note"] = (
                f"memory='restart' also restarted the history of the non-reset fractional states {kept} at "
                f"each of the {len(rec.events)} events; use memory='keep' (exact) or 'oustaloup' to keep it"
            )
    return SimulationResult(
        t,
        W[:, 0],
        y,
        u,
        e,
        X[:, :n_p],
        X[:, n_p:],
        md,
        tuple(rec.events),
        watcher.suppressed,
        truncated,
        settings,
        zeno,
        diverged,
        growth(t, y, W, Z[0], diverged, loop),
    )
