"""The compiled event path of a run: many resets per call instead of a Python loop per event.

A restarted fractional loop (``memory="restart"``) with a standard reset controller spends most
of its time between events in Python when events are dense: a new stepper, its start-up block,
the detection, the location and the reset map per event (270-450 µs, 500-1200 plain steps in
``benchmarks/hybrid_loop.py``; 2-9 µs, 8-19 plain steps, in the kernel).
:func:`plan` checks once per run whether the run qualifies and prepares the arrays of
:func:`frachybrid.hybrid.event_kernels.restart_events`; :func:`advance` calls it and writes what
it committed into the run's record, event list, detection state and Zeno watch, exactly as the
Python driver of :mod:`frachybrid.hybrid.run` would have.

The run qualifies when (otherwise ``plan`` returns the reason and the Python path runs):

* the flow is :class:`~frachybrid.hybrid.flows.CQRestartFlow` (fractional, ``memory="restart"``),
  of a plant with one mode, not a sampled-data loop;
* its one reset condition is a :class:`~frachybrid.ZeroCrossing` or :class:`~frachybrid.FixedInstants`
  with a standard reset map (:class:`~frachybrid.ToZero`, :class:`~frachybrid.ToValue`,
  :class:`~frachybrid.VariableValue`, :class:`~frachybrid.StateFeedbackValue`), no dwell;
* the reference, disturbance and noise are constant, piecewise constant, sines
  (:class:`~frachybrid.hybrid.signals.Sine`, ``("sine", amplitude, omega)``) or sampled profiles;
* the start-up blocks can be formed (in float64, or in double-double where their starting weights
  amplify rounding beyond :data:`frachybrid.timesim.startup.AMPLIFICATION_LIMIT`, as the Python
  path does).

The Python path takes the instants of a run until :data:`WARM_UP` segments in a row were short
(a run with few or sparse events does not compile the kernel).  Python reset maps and callables
keep the Python path.  Inside a qualifying run, a segment the kernel does not handle (see
:mod:`frachybrid.hybrid.event_kernels`) is handed back to the Python path, which takes that
segment; the next ones are tried in the kernel again.
Which path ran is ``result.settings["event_path"]``; the two agree to rounding
(``tests/hybrid/test_compiled_events.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.hybrid.events import Crossing
from frachybrid.hybrid.flows import CQRestartFlow
from frachybrid.hybrid.reset_controllers import (
    FixedInstants,
    StateFeedbackValue,
    ToValue,
    ToZero,
    VariableValue,
    ZeroCrossing,
)
from frachybrid.hybrid.result import Event
from frachybrid.hybrid.signals import Constant, PiecewiseConstant, Sampled, Sine
from frachybrid.timesim import startup
from frachybrid.timesim.history import LEAF, CQStepper, _exact_ratios

if TYPE_CHECKING:
    from frachybrid.hybrid.run import Run

kernels = lazy_module("frachybrid.hybrid.event_kernels")

__all__ = ["MAP_KINDS", "NSEG", "UNUSED", "WARM_UP", "RestartPlan", "advance", "plan"]

#: The reset maps the kernel applies, by its code.
MAP_KINDS: dict[type, int] = {ToZero: 0, ToValue: 1, VariableValue: 2, StateFeedbackValue: 3}
#: ``settings["event_path"]`` of a run that qualified but whose segments never were short enough.
UNUSED = "python: qualifies for the compiled path, but its segments were too long to use it"
#: Most steps of a segment in the kernel: two leaves, the second one's history from the first by
#: one FFT convolution of 1024 points (the kernel's own radix-2 FFT, measured 3x slower than
#: scipy's real FFT: longer segments, whose pushes are more and longer, gained nothing over the
#: Python path at 2048 and lost at 4096).  A longer one without an event goes back to Python.
NSEG = 1024
#: Samples and instants per kernel call (the call is repeated while the run goes on).
ROWS_PER_CALL = 1 << 17
INSTANTS_PER_CALL = 1 << 12
#: Instants in a row whose segments fitted the kernel (at most :data:`NSEG` steps) before the compiled
#: path is tried: a run with a few events, or with events far apart (where an event costs little
#: against its segment), never compiles the kernel (15-20 s, once per installation), one with many
#: close events pays it once and then runs its events at a few plain steps each.  After the kernel
#: hands back a longer segment, the count starts again.
WARM_UP = 32


@dataclass(frozen=True)
class RestartPlan:
    """The arrays of :func:`frachybrid.hybrid.event_kernels.restart_events` for one run."""

    i_src: int
    loop_args: tuple[Any, ...]
    method_args: tuple[Any, ...]
    map_args: tuple[Any, ...]
    sched_t: NDArray[np.float64]
    sched_kind: NDArray[np.int64]
    exo_args: tuple[Any, ...]


def _exo_table(loop: Any) -> tuple[Any, ...] | str:
    """The exogenous signals as the kernel evaluates them (``event_kernels._exogenous``): a kind per
    signal (0 piecewise constant, 1 sine, 2 sampled), tables of times and values, sine parameters."""
    sigs = (loop.reference, loop.disturbance, loop.noise)
    width = 1
    for s in sigs:
        if type(s) is PiecewiseConstant:
            width = max(width, len(s.times))
        elif type(s) is Sampled:
            width = max(width, s.times.size)
        elif type(s) not in (Constant, Sine):
            return f"an exogenous signal of type {type(s).__name__}"
    kind = np.zeros(3, dtype=np.int64)
    tt, vv = np.zeros((3, width)), np.zeros((3, width))
    cnt = np.ones(3, dtype=np.int64)
    par = np.zeros((3, 4))
    for k, s in enumerate(sigs):
        if type(s) is Constant:
            vv[k, 0] = float(s.value)
        elif type(s) is Sine:
            kind[k], par[k] = 1, (s.amplitude, s.omega, s.phase, s.offset)
        else:
            n = len(s.times)
            kind[k] = 2 if type(s) is Sampled else 0
            tt[k, :n], vv[k, :n], cnt[k] = s.times, s.values, n
    return kind, tt, vv, cnt, par, bool(loop.breakpoints)


def _method_args(flow: CQRestartFlow) -> tuple[Any, ...] | str:
    """Weights, reversed lead rows and the start-up block's data, as the steppers of the flow use them."""
    alpha, method, bank = flow.alpha, flow.method, flow.bank
    d = alpha.size
    # a stepper of two leaves, for what every segment's stepper sets up the same way: the distinct
    # orders, the lag-0 weights, the reversed lead rows, the starting exponents and their count
    probe = CQStepper(alpha, method, flow.dt, 2 * LEAF, np.zeros(d), bank=bank)
    if probe.start_fallback:
        return "starting weights that cannot be formed"
    orders, wrow, w0, wr = probe.orders, probe.wrow, probe.w0, probe.wr
    g, m = probe.gammas, probe.m
    order_rows = np.zeros((len(orders), d), dtype=np.int64)
    order_cnt = np.zeros(len(orders), dtype=np.int64)
    for o in range(len(orders)):
        rows = np.nonzero(wrow == o)[0]
        order_rows[o, : rows.size], order_cnt[o] = rows, rows.size
    n_w = NSEG + LEAF + 2 + kernels.PIECE  # the start-up terms of every row a segment can reach
    wts = np.stack([bank.weights(a, n_w)[0][: n_w + 1] for a in orders])
    fpc = np.stack([bank.weights(a, n_w)[1][: n_w + 1] for a in orders])
    if m:
        data = {a: bank.starting(a, g, m) for a in orders}
        blocks = {a: bank.block(a, g, m) for a in orders}
        refined = max(b.amplification for b in blocks.values()) > startup.AMPLIFICATION_LIMIT
        per = [blocks[float(a)] for a in alpha]
        Cb = np.ascontiguousarray(np.stack([b.C for b in per]))
        Lb = np.ascontiguousarray(np.stack([b.L for b in per]))
        Vb = np.ascontiguousarray(np.stack([b.V for b in per]))
        wsb = np.ascontiguousarray(np.stack([b.ws for b in per]))
        exps = np.array(data[float(alpha[0])].exponents, dtype=float)
        exact = np.array([_exact_ratios(float(a), tuple(exps.tolist())) for a in alpha]).reshape(d, exps.size)
        e_base = exps[None, :] + np.asarray(orders)[:, None]
        dd = _refined_args(flow, g, m) if refined else _refined_args(None, g, m)
    else:
        dd = _refined_args(None, g, 0)
        Cb = Lb = np.zeros((d, 1, 1))
        Vb = np.zeros((d, 1, 0))
        wsb = np.zeros((d, 1))
        exps, exact, e_base = np.zeros(0), np.zeros((d, 0)), np.zeros((len(orders), 0))
    stiff = bool(method.stiff_check and np.all(alpha < 1.0))
    return (
        w0, wr, wrow, wts, fpc, order_rows, order_cnt, m, Cb, Lb, Vb, wsb, exps, e_base, exact, stiff,
        startup.CHECK_FROM, startup.STIFF_DEPARTURE, LEAF, *_spectra(bank, orders), *dd,
    )  # fmt: skip


def _spectra(bank: Any, orders: list[float]) -> tuple[Any, ...]:
    """The weights' spectra of every block length the kernel pushes (``2B`` points for blocks of
    ``B = LEAF 2^l <= NSEG / 2``), side by side per order, and the FFT's twiddles."""
    sizes = []
    B = LEAF
    while 2 * B <= NSEG:
        sizes.append(2 * B)
        B *= 2
    off = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    spec = np.zeros((len(orders), int(sum(sizes))), dtype=np.complex128)
    for o, a in enumerate(orders):
        w = bank.lags(a, NSEG)
        for k, n in enumerate(sizes):
            spec[o, off[k] : off[k] + n] = np.fft.fft(w[:n])
    tw = np.exp(-2j * np.pi * np.arange(NSEG // 2) / NSEG)
    return NSEG, spec, off, tw


def _refined_args(flow: CQRestartFlow | None, gammas: tuple[float, ...], m: int) -> tuple[Any, ...]:
    """The double-double starting weights of a start-up block beyond float64
    (:func:`frachybrid.timesim.startup.refined_solve`), or empty arrays of the same ranks."""
    if flow is None:
        return (False, np.zeros((1, 1)), np.zeros((1, 1)), *(np.zeros((1, 1, 1)),) * 4, startup.MAX_SWEEPS)
    alpha, bank = flow.alpha, flow.bank
    w = np.stack([bank.weights(float(a), m)[0][: m + 1] for a in alpha])
    s = np.stack([bank.weights(float(a), m)[1][: m + 1] for a in alpha])
    ext = [bank.extended(float(a), gammas, m) for a in alpha]
    return True, w, s, *startup.refined_arrays(ext, m), startup.MAX_SWEEPS


def _structure(run: Run) -> int | str:
    """The index of the run's one reset source when the loop's structure qualifies, else why not."""
    flow, loop = run.flow, run.loop
    if loop.sampled:
        return "a sampled-data loop"
    if type(flow) is not CQRestartFlow:
        return f"the {type(flow).__name__} flow"
    if loop.plant.n_modes != 1:
        return "a switched plant"
    L = run.problem.coords.L
    if L.shape[0] != L.shape[1] or not np.array_equal(L, np.eye(L.shape[1])):
        return "expanded coordinates"
    resets = [i for i, s in enumerate(run.sources) if s.kind == "reset"]
    if len(resets) != 1 or type(run.sources[resets[0]]) not in (ZeroCrossing, FixedInstants):
        return "a reset condition other than ZeroCrossing or FixedInstants"
    i_src = resets[0]
    for i, s in enumerate(run.sources):
        if i != i_src and s.kind != "break" and s.indicator(0) is not None:
            return f"a {type(s).__name__} event source"
    for _t, _k, i, _payload in run.schedule:
        if i != i_src and run.sources[i].kind != "break":
            return f"scheduled {run.sources[i].kind} events"
    if any(dw != 0.0 for dw in run.watcher.dwells) or any(w.dwell != 0.0 for w in run.watcher.watches):
        return "a dwell"
    ind = run.watcher.watches[i_src].indicator
    if isinstance(ind, Crossing) and not ind.is_linear:
        return "a crossing of a function"
    return i_src


def _map_args(run: Run) -> tuple[Any, ...] | str:
    """``x_r⁺ = A_R x_r + B_R v``: the controller's matrices and the map's code and parameters."""
    ctrl = run.loop.controller.reset
    assert ctrl is not None
    rm = ctrl.reset_map
    map_kind = MAP_KINDS.get(type(rm))
    if map_kind is None:
        return f"the reset map {type(rm).__name__}"
    n_p = run.loop.n_plant
    mpar = np.zeros(5)
    Emap = np.zeros(max(n_p, 1))
    if isinstance(rm, (ToValue, VariableValue)):
        mpar[:3] = rm.K, rm.n_reset, rm.c_r
    if isinstance(rm, VariableValue):
        mpar[3] = rm.D_r
    if isinstance(rm, StateFeedbackValue):
        if len(rm.E) != n_p:
            return "a state-feedback map of the wrong size"  # the Python path names the error
        Emap[:n_p], mpar[4] = rm.E, rm.G
    system = run.problem.systems[0]
    return (
        n_p, np.ascontiguousarray(ctrl.A_R, dtype=float), np.ascontiguousarray(ctrl.B_R, dtype=float),
        map_kind, mpar, Emap, np.ascontiguousarray(system.E, dtype=float),
        np.ascontiguousarray(system.Ew, dtype=float),
    )  # fmt: skip


def _loop_args(run: Run, i_src: int) -> tuple[Any, ...]:
    """The loop's matrices and the watched signal's rows (none for reset instants alone)."""
    system = run.problem.systems[0]
    d = system.A.shape[0]
    ind = run.watcher.watches[i_src].indicator
    if isinstance(ind, Crossing):
        row, roww = system.signal(str(ind.signal))
        row, roww = np.ascontiguousarray(row, dtype=float), np.ascontiguousarray(roww, dtype=float)
        sig: tuple[Any, ...] = (row, roww, float(ind.level), True)
    else:
        sig = (np.zeros(d), np.zeros(3), 0.0, False)
    flow = run.flow
    assert isinstance(flow, CQRestartFlow)
    return (
        np.ascontiguousarray(system.A, dtype=float), np.ascontiguousarray(system.B, dtype=float),
        np.ascontiguousarray(flow.alpha, dtype=float), *sig,
    )  # fmt: skip


def plan(run: Run) -> RestartPlan | str:
    """The kernel's arrays for ``run``, or why it takes the Python path (module docstring)."""
    i_src = _structure(run)
    if isinstance(i_src, str):
        return i_src
    map_args = _map_args(run)
    if isinstance(map_args, str):
        return map_args
    exo = _exo_table(run.loop)
    if isinstance(exo, str):
        return exo
    assert isinstance(run.flow, CQRestartFlow)
    meth = _method_args(run.flow)
    if isinstance(meth, str):
        return meth
    kinds = np.array([1 if e[2] == i_src else 0 for e in run.schedule], dtype=np.int64)
    times = np.array([e[0] for e in run.schedule], dtype=float)
    return RestartPlan(i_src, _loop_args(run, i_src), meth, map_args, times, kinds, exo)


def advance(run: Run, p: RestartPlan) -> tuple[int, int]:
    """Run segments in the kernel from the run's current event on: ``(instants committed, why it
    stopped)`` (a ``BAIL_*`` code of :mod:`frachybrid.hybrid.event_kernels`).

    The run's record, events, watch state, Zeno watch, flow and schedule position end where the
    Python driver would have them after the same instants."""
    total = 0
    while True:
        code, n = _call(run, p)
        total += n
        if code != kernels.BAIL_ROWS or run.stopped or n == 0 or run.watcher.watches[p.i_src].dwell:
            return total, code


@dataclass
class _Out:
    """What one kernel call wrote: samples, then one row per instant (see ``restart_events``)."""

    t: NDArray[np.float64]
    Z: NDArray[np.float64]
    W: NDArray[np.float64]
    tau: NDArray[np.float64]
    Zm: NDArray[np.float64]
    Zp: NDArray[np.float64]
    applied: NDArray[np.bool_]
    rows: NDArray[np.int64]
    si: NDArray[np.int64]
    solved: NDArray[np.int64]
    state: NDArray[np.float64]
    counts: NDArray[np.int64]

    @classmethod
    def empty(cls, d: int, n_state: int) -> _Out:
        r, n = ROWS_PER_CALL, INSTANTS_PER_CALL
        return cls(
            np.empty(r), np.empty((r, d)), np.empty((r, 3)), np.empty(n), np.empty((n, d)), np.empty((n, d)),
            np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64),
            np.zeros(n, dtype=np.int64), np.empty((n, n_state)), np.zeros(3, dtype=np.int64),
        )  # fmt: skip


def _call(run: Run, p: RestartPlan) -> tuple[int, int]:
    """One kernel call from the run's current event, committed: ``(why it stopped, instants kept)``."""
    watch = run.watcher.watches[p.i_src]
    state = watch.state.copy()
    out = _Out.empty(p.loop_args[0].shape[0], state.size)
    code = _kernel(run, p, state, out)
    return code, _commit(run, p, code, state, out)


def _kernel(run: Run, p: RestartPlan, state: NDArray[np.float64], out: _Out) -> int:
    o, flow = run.opts, run.flow
    assert isinstance(flow, CQRestartFlow)
    budget = o.max_events - len(run.rec.events)
    ekind, tt, vv, cnt, par, has_breaks = p.exo_args
    return int(
        kernels.restart_events(
            *p.loop_args, *p.method_args, *p.map_args, p.sched_t, p.sched_kind, run.si, has_breaks,
            ekind, tt, vv, cnt, par, flow.t0, flow.Z0, state, o.t_final, o.dt, run.eps_t, o.max_state,
            budget, out.t, out.Z, out.W, out.tau, out.Zm, out.Zp, out.applied, out.rows, out.si,
            out.solved, out.state, out.counts,
        )
    )  # fmt: skip


def _cut(run: Run, p: RestartPlan, out: _Out, n_ins: int) -> tuple[int, int | None, NDArray[np.int64], bool]:
    """How many instants to keep (a Zeno stop or finding ends the batch there), the index of the
    finding among the resets, the resets kept, and whether the batch ends before the run's end
    (the final segment after a cut is not kept); the Zeno watch has seen them."""
    zeno, watch = run.zeno, run.watcher.watches[p.i_src]
    cut, early = n_ins, False
    z = zeno.record
    if z is not None and z.action == "stop":  # a stop found before the run: at the first instant past it
        late = np.flatnonzero(out.tau[:n_ins] >= min(zeno.stop_at, z.time))
        if late.size:
            cut, early = int(late[0]) + 1, True
    applied = np.flatnonzero(out.applied[:cut])
    found = zeno.observe_resets(p.i_src, out.tau[applied]) if applied.size else None
    if found is not None:  # the Zeno watch acts at that reset: the instants after it are not kept
        j = int(applied[found])
        watch.last_event = float(out.tau[j])
        watch.state[:] = out.state[j]
        zeno.observe([(p.i_src, "reset")], float(out.tau[j]), run.watcher)
        cut, early = j + 1, True
        applied = applied[: found + 1]
    return cut, found, applied, early


def _commit(run: Run, p: RestartPlan, code: int, state: NDArray[np.float64], out: _Out) -> int:
    """Write the kept instants into the run (record, events, watch, flow, schedule position)."""
    n_ins, n_rows, solved = (int(c) for c in out.counts)
    cut, found, applied, early = _cut(run, p, out, n_ins)
    done = code == kernels.BAIL_DONE and not early
    watch = run.watcher.watches[p.i_src]
    Zm, Zp = out.Zm[applied], out.Zp[applied]
    run.rec.events.extend(
        Event(float(tau), "reset", Zm[k], Zp[k], 0, 0) for k, tau in enumerate(out.tau[applied].tolist())
    )
    if applied.size:
        watch.last_event = float(out.tau[applied[-1]])
    if not done:
        n_rows = int(out.rows[cut - 1]) if cut else 0
        solved = int(out.solved[cut - 1]) if cut else 0
    if n_rows:
        run.rec.block(out.t[:n_rows].copy(), out.Z[:n_rows].copy(), out.W[:n_rows].copy(), run.mode)
    run.flow.solved += solved
    if done:
        watch.state[:] = state
        run.stopped = True
        run.t_now = run.opts.t_final
        return n_ins
    if cut:
        j = cut - 1
        tau = float(out.tau[j])
        if found is None:  # (a Zeno finding set the state at its event, its dwell included)
            watch.state[:] = out.state[j]
        run.si = int(out.si[j])
        run.flow.start(tau, out.Zp[j], run.mode)
        run.t_now = tau
        if run.zeno.stops(tau):
            run.stopped = True
    return cut
