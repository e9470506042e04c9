"""Sampled-data loops: the sampler event of a discrete controller behind a zero-order hold.

A loop whose controller is a :class:`~frachybrid.discrete.DiscreteController` or a
:class:`~frachybrid.discrete.reset.DiscreteResetController` has one controller state, the held
output ``u``; the :class:`Sampler` fires at ``t_k = k Ts`` (``k = 0, 1, ...``), reads ``e(t_k)``
(and ``r``, the plant states), runs the discrete controller one sample and holds the new ``u``
until the next sample.  The plant flows in continuous time in between, with every continuous
event (switching, exogenous jumps) and memory policy of :func:`frachybrid.simulate`.  Samples are
not listed in ``result.events``, except those at which a sampled reset controller reset (recorded
as ``"reset"``); they do not count toward ``max_events`` and are not Zeno candidates.

When nothing else can interrupt the flow (one plant mode, a linear controller, no state events),
every sample interval is known in advance:

* an exact integer-order plant: :func:`compiled_run` makes the whole run in one compiled pass with
  the same grid, steps and records as the event loop (0.7–1.1 µs per sample against about 50);
* a fractional plant with its memory kept, samples on the grid: :func:`superposed_run` adds one
  step response per change of the held output to the free response (2.4 µs per sample against
  about 200 with a linear controller, 15 against 300 with a sampled reset controller; and 30-100x
  closer to a fine grid at one step per sample: the event loop's jumps inside the history
  converge at about 1 + α, the superposition at the scheme's order).

* an exact integer-order plant with a controller that runs in Python (a sampled reset controller,
  whose reset maps are Python): :func:`stepped_run` makes each sample interval one compiled call
  and runs the controller as the event loop does (about 4x faster per sample, same records and
  events).

``benchmarks/hybrid_loop.py`` measures them; ``simulate(..., sampled="event-loop")`` sends a sampled
loop through the event loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.hybrid.events import EventContext, EventSource, Outcome
from frachybrid.hybrid.flows import CQKeepFlow, LTIFlow, step_tolerance
from frachybrid.hybrid.sampled import LinearSampleRunner

kernels = lazy_module("frachybrid.timesim.kernels")

__all__ = ["Sampler"]


@dataclass(frozen=True, eq=False)
class Sampler(EventSource):
    """Sampling instants ``k Ts`` of a discrete controller (``runner`` holds its state for one run)."""

    Ts: float = 1.0
    runner: Any = field(default=None, repr=False)
    kind: ClassVar[str] = "sample"
    #: Also applied at ``t = 0``, before the flow starts (the first sample).
    fires_at_start: ClassVar[bool] = True

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, Any]]:
        """``k Ts`` for ``k >= 1`` inside the horizon."""
        n = math.ceil(t_final / self.Ts - 1e-9)
        return [(k * self.Ts, None) for k in range(1, n) if k * self.Ts < t_final * (1 - 1e-12)]

    def apply(self, ctx: EventContext, payload: Any) -> Outcome:
        """Run the controller one sample; the held output is the loop's controller state."""
        n_p = ctx.loop.n_plant
        u, reset = self.runner.update(
            ctx.t, float(ctx.signals["e"]), float(ctx.signals["r"]), np.asarray(ctx.state[:n_p])
        )
        out = ctx.state.copy()
        out[n_p] = u
        return Outcome(out, ctx.mode, "reset" if reset else "")


@dataclass(frozen=True, eq=False)
class SampledRun:
    """A sampled-data loop's run as :func:`frachybrid.simulate` has set it up: the loop, its modes
    in working coordinates (``systems``, ``coords``), the flow, the event sources with their watches
    and schedule (``(t, k, source, payload)``), the working state ``Z`` after the sample at
    ``t = 0``, the horizon, the step and the divergence bound."""

    loop: Any
    systems: list[Any]
    coords: Any
    flow: Any
    sources: list[EventSource]
    watches: list[Any]
    schedule: list[tuple[float, int, int, Any]]
    Z: NDArray[np.float64]
    t_final: float
    dt: float
    max_state: float


def one_pass(run: SampledRun) -> OnePass | None:
    """The whole run in one pass by the first path that qualifies (:func:`compiled_run`,
    :func:`superposed_run`, :func:`stepped_run`), or None: the event loop runs it."""
    return compiled_run(run) or superposed_run(run) or stepped_run(run)


def compiled_run(run: SampledRun) -> OnePass | None:
    """The whole run of a sampled-data loop in one compiled pass, or None when it does not qualify.

    It qualifies when the flow is the exact integer-order one (:class:`~frachybrid.hybrid.flows.LTIFlow`)
    in one mode, the controller is linear (a :class:`~frachybrid.discrete.DiscreteController`), and
    nothing but samples and the jumps of the exogenous signals interrupts the flow (no state
    events, no scheduled switching).  Then every interval is known in advance, and the run is
    :func:`~frachybrid.timesim.kernels.sampled_grid` and :func:`~frachybrid.timesim.kernels.sampled_lti`:
    the same grid, steps, samples and records as the event loop of :func:`frachybrid.simulate`
    (tested against it to rounding), about 40x faster per sample.  ``Z`` is the state after the
    sample at ``t = 0``.  Returns the recorded ``t, Z, W`` after the first point and the time of
    divergence (None: none).
    """
    found = _one_pass(run, LTIFlow)
    if found is None:
        return None
    loop, flow, Z, dt = run.loop, run.flow, run.Z, run.dt
    sampler, col, taus, sample_at = found
    plan = _LTIPlan.make(loop, flow, taus, run.t_final, dt)
    sys = run.systems[0]
    sections, taps_b, taps_a, cstate = sampler.runner.compiled()
    out_t, out_Z, out_W = plan.outputs(Z.size)
    n, t_bad, solved = kernels.sampled_lti(
        plan.offsets, plan.times, plan.W, plan.W_left, sample_at, plan.short, *plan.steps,
        np.ascontiguousarray(Z, dtype=float), np.ascontiguousarray(sys.E, dtype=float),
        np.ascontiguousarray(sys.Ew, dtype=float), col,
        sections, taps_b, taps_a, cstate, float(run.max_state), out_t, out_Z, out_W,
    )  # fmt: skip
    flow.solved += int(solved)
    return OnePass(out_t[:n], out_Z[:n], out_W[:n], None if math.isnan(t_bad) else float(t_bad))


#: Largest growth :func:`superposed_run` accepts: of the plant's step response, and of the run's
#: states over its initial state and exogenous signals (FFT sums spread the rounding of their largest
#: terms, about ``1e-16`` of them, to every output).
GROWTH = 1e8
#: Fewest samples per block of :func:`superposed_run`'s online sums (direct inside a block; what a
#: finished block owes the later samples is one FFT convolution).  Blocks grow as ``8 sqrt(K)`` for
#: ``K`` samples, which balances the two: ``K B / 2`` products against ``K / B`` convolutions of
#: up to ``K`` points.
SUPERPOSED_BLOCK = 1024


def superposed_run(run: SampledRun) -> OnePass | None:
    """A sampled-data loop on a fractional plant with its memory kept, by superposition; or None
    when it does not qualify.

    The plant is linear and the held output piecewise constant, so the state is the free response
    plus one step response per change of the output: ``Z(t) = Z_free(t) + Σ_k S(t - t_k) Δu_k``
    (the memory kept exactly: this is what ``memory="keep"`` means).  ``Z_free`` (from the state
    after the sample at ``t = 0``, with the exogenous forcing) and ``S`` (from a unit held output)
    are two linear solves on the flow's global grid, each with its start-up corrections at
    ``t = 0``, where a step response starts; the samples then only sum ``S`` at their lags
    (:func:`~frachybrid.timesim.kernels.superposed_samples`, blocks of :data:`SUPERPOSED_BLOCK`),
    and the recorded states are one FFT convolution per state.  The event loop treats every sample
    as a jump inside the history instead (order about 1 + α after each), at about 200 µs per
    sample.

    It qualifies when the flow is :class:`~frachybrid.hybrid.flows.CQKeepFlow` in one mode,
    nothing but samples and exogenous jumps interrupts it, every such instant is a grid point
    (within 1e-9 of a step, as the event loop decides), the samples are every ``m`` steps, and the
    signals that jump do not enter the flow's forcing.  A linear controller runs compiled; one
    that runs in Python (a sampled reset controller, whose reset maps may read the plant's state)
    runs sample by sample on the state the superposition gives there (about 15 µs per sample
    against about 300 through the event loop), its resets recorded as events.
    """
    plan = _Superposition.make(run)
    if plan is None:
        return None
    responses = plan.responses(run)
    if responses is None:
        return None  # a step response that grows (an unstable plant): the event loop
    free, S = responses
    du, events = plan.sample_changes(run, free, S)
    jumps = np.zeros(plan.N + 1)  # the held output's changes on the grid
    jumps[plan.j] = du
    Zg = plan.grid_states(run, free, S, jumps)
    if Zg is None:
        return None
    run.flow.solved += 2 * plan.N
    out_t, out_Z, out_W = plan.records(run, Zg, jumps)
    return _until_bound(run, out_t, out_Z, out_W, plan.right, events)


@dataclass(frozen=True, eq=False)
class _Superposition:
    """Where :func:`superposed_run`'s instants fall on the flow's grid ``h k`` (``k = 0 .. N``):
    ``idx`` per instant, ``j`` per sample (every ``m`` steps, ``K`` of them), the grid, the
    exogenous signals on it, which of them jump (``jumpy``: columns of ``W``) and the left and
    right rows of each instant in the records."""

    sampler: Sampler
    col: int
    taus: NDArray[np.float64]
    sample_at: NDArray[np.bool_]
    idx: NDArray[np.int64]
    j: NDArray[np.int64]
    m: int
    h: float
    N: int
    grid: NDArray[np.float64]
    W: NDArray[np.float64]
    jumpy: tuple[int, ...]
    rows: NDArray[np.int64]
    left: NDArray[np.int64]
    right: NDArray[np.int64]

    @property
    def K(self) -> int:
        """The number of samples after ``t = 0``."""
        return int(self.j.size)

    @classmethod
    def make(cls, run: SampledRun) -> _Superposition | None:
        """The plan, or None when the run does not qualify (see :func:`superposed_run`)."""
        found = _one_pass(run, CQKeepFlow, linear=False)
        if found is None:
            return None
        loop, flow, sys = run.loop, run.flow, run.systems[0]
        sampler, col, taus, sample_at = found
        signals = (loop.reference, loop.disturbance, loop.noise)
        jumpy = tuple(k for k, sig in enumerate(signals) if sig.breakpoints)
        if any(np.any(sys.B[:, k] != 0.0) for k in jumpy):
            return None  # a jump in the forcing: the event loop
        h, N = float(flow.h), int(flow.N)
        idx = np.rint(taus / h).astype(np.int64)
        if np.any(np.abs(taus - idx * h) > 1e-9 * h) or np.any(idx < 1) or np.any(idx >= N):
            return None  # an instant between grid points
        j = idx[sample_at]
        m = int(j[0]) if j.size else 1
        if j.size and not np.array_equal(j, m * np.arange(1, j.size + 1)):
            return None  # samples not every m steps
        grid: NDArray[np.float64] = h * np.arange(N + 1, dtype=np.float64)
        # what the event loop records: every grid point after t = 0, each instant as its left and
        # right point (at the instant's own time, with the exogenous signals' left and right limits)
        at = np.zeros(N + 1, dtype=bool)
        at[idx] = True
        rows = np.repeat(np.arange(1, N + 1), 1 + at[1:])
        pair = np.flatnonzero(at[rows])  # the two rows of each instant, in order
        return cls(sampler, col, taus, sample_at, idx, j, m, h, N, grid, loop.exogenous(grid), jumpy,
                   rows, pair[0::2], pair[1::2])  # fmt: skip

    def responses(self, run: SampledRun) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The free response and the unit held output's step response on the grid; None when
        either is not finite or the step response grows beyond :data:`GROWTH`."""
        from frachybrid.timesim.solver import solve_linear

        sys, Z, method = run.systems[0], run.Z, run.flow.method
        alpha = run.coords.alpha
        forcing = np.ascontiguousarray(self.W @ sys.B.T)
        free = solve_linear(sys.A, alpha, forcing, Z, self.h, self.N, method).x
        unit = np.zeros(Z.size)
        unit[self.col] = 1.0
        S = solve_linear(sys.A, alpha, np.zeros((self.N + 1, Z.size)), unit, self.h, self.N, method).x
        if not np.all(np.isfinite(S)) or np.max(np.abs(S)) > GROWTH or not np.all(np.isfinite(free)):
            return None
        return free, S

    def sample_changes(
        self, run: SampledRun, free: NDArray[np.float64], S: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], list[Any]]:
        """Each sample's change of the held output, and the resets a sampled reset controller made.

        The controller reads ``e(t_k)`` from the held output before the sample (the right limit of
        the exogenous signals)."""
        sys, K, m, j = run.systems[0], self.K, self.m, self.j
        w_plus = run.loop.exogenous(self.taus[self.sample_at]) if K else np.zeros((0, 3))
        base = free[j] @ sys.E + w_plus @ sys.Ew
        g = S[::m][: K + 1] @ sys.E if K else np.zeros(1)
        du = np.zeros(K)
        events: list[Any] = []
        held = float(run.Z[self.col])
        runner = self.sampler.runner
        if isinstance(runner, LinearSampleRunner):
            _linear_samples(runner, base, g, du, held)
        else:  # a controller in Python (a sampled reset controller): it reads the plant's state too
            _python_samples(run.loop, run.coords, runner, self.taus[self.sample_at], free[j], w_plus,
                            S[::m][: K + 1], sys.E, sys.Ew, du, held, events)  # fmt: skip
        return du, events

    def grid_states(
        self, run: SampledRun, free: NDArray[np.float64], S: NDArray[np.float64], jumps: NDArray[np.float64]
    ) -> NDArray[np.float64] | None:
        """The states on the grid: the free response plus every change of the held output
        (``jumps``, on the grid) times the step response from its sample on (one FFT convolution
        per state; the held output itself exactly).  None when the run grows beyond :data:`GROWTH`
        times its initial state and signals: FFT sums carry the rounding of their largest terms to
        every output, so such a run goes through the event loop (which also finds where it
        diverges)."""
        from scipy.signal import oaconvolve

        Z, col, N = run.Z, self.col, self.N
        Zg = free.copy()
        if self.K:
            for r in range(Z.size):
                if r != col:
                    Zg[:, r] += oaconvolve(jumps, S[:, r])[: N + 1]
            Zg[:, col] = Z[col] + np.cumsum(jumps)
        scale = max(1.0, float(np.max(np.abs(Z))), float(np.max(np.abs(self.W))))
        if not np.all(np.isfinite(Zg)) or np.max(np.abs(Zg)) > GROWTH * scale:
            return None
        return Zg

    def records(
        self, run: SampledRun, Zg: NDArray[np.float64], jumps: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """What the event loop records (``t, Z, W`` after the first point): the grid rows, each
        instant twice, the held output before each sample on its left row, and the exogenous
        signals' left limits before each instant and at ``t_final``."""
        loop, taus, left, right = run.loop, self.taus, self.left, self.right
        out_t = self.grid[self.rows]
        out_Z = Zg[self.rows]
        out_W = self.W[self.rows]
        out_t[left] = taus
        out_t[right] = taus
        if self.K:  # before each change: the grid's held output less that change
            out_Z[left, self.col] = Zg[self.idx, self.col] - jumps[self.idx]
        out_W[right] = loop.exogenous(taus) if taus.size else out_W[right]
        out_W[left] = out_W[right]
        last = out_W[-1:].copy()
        signals = (loop.reference, loop.disturbance, loop.noise)
        for k in self.jumpy:
            if taus.size:
                out_W[left, k] = signals[k].left(taus)
            last[0, k] = signals[k].left(self.grid[-1:])[0]
        out_W[-1] = last[0]
        return out_t, out_Z, out_W


def _until_bound(
    run: SampledRun,
    out_t: NDArray[np.float64],
    out_Z: NDArray[np.float64],
    out_W: NDArray[np.float64],
    right: NDArray[np.int64],
    events: list[Any],
) -> OnePass:
    """The records up to the first state beyond ``max_state`` (or not finite), where the run ends
    as in the event loop (an instant's right point is recorded), and the events made by then."""
    with np.errstate(invalid="ignore"):
        bad = ~np.all(np.abs(out_Z) <= run.max_state, axis=1)
    if not np.any(bad):
        return OnePass(out_t, out_Z, out_W, None, tuple(events))
    b = int(np.argmax(bad))
    end = b + 1 if np.any(right == b) else b
    kept = tuple(ev for ev in events if ev.time <= out_t[b])
    return OnePass(out_t[:end], out_Z[:end], out_W[:end], float(out_t[b]), kept)


def _one_pass(
    run: SampledRun, flow_type: type, linear: bool = True
) -> tuple[Sampler, int, NDArray[np.float64], NDArray[np.bool_]] | None:
    """What the one-pass runs share: ``(sampler, held output's working column, instants, which are
    samples)`` when the flow is a ``flow_type`` in one mode, the controller linear (with sections
    or taps; ``linear=False``: any sampled controller), and only samples and exogenous jumps
    interrupt it; else None.

    The instants are the event loop's: the first schedule entry past the last instant (+ ``1e-12
    t_final``) with every entry within that of it (a sample on a reference step is one instant);
    chains of near-coincident entries, or entries within it of either end, are left to the event
    loop."""
    loop, sources, schedule, t_final = run.loop, run.sources, run.schedule, run.t_final
    sampler = sources[0] if sources else None
    if not (
        isinstance(sampler, Sampler)
        and (isinstance(sampler.runner, LinearSampleRunner) or not linear)
        and isinstance(run.flow, flow_type)
        and len(run.systems) == 1
        and all(w.indicator is None for w in run.watches)
        and all(sources[i].kind in ("sample", "break") for _, _, i, _ in schedule)
    ):
        return None
    if linear and sampler.runner.n_sections == 0:  # no sections: the kernels would read it as taps
        return None
    expanded, column = run.coords._targets
    if loop.n_plant in expanded:
        return None
    eps_t = 1e-12 * t_final
    ts = np.array([e[0] for e in schedule], dtype=float)
    is_sample = np.array([sources[e[2]] is sampler for e in schedule], dtype=bool)
    if not ts.size:
        return sampler, int(column[loop.n_plant]), ts, is_sample
    first = np.flatnonzero(np.r_[True, np.diff(ts) > eps_t])
    ends = np.r_[first[1:], ts.size] - 1
    if np.any(ts[ends] - ts[first] > eps_t) or ts[0] <= eps_t or ts[-1] >= t_final - eps_t:
        return None
    return sampler, int(column[loop.n_plant]), ts[first], np.logical_or.reduceat(is_sample, first)


@dataclass(frozen=True, eq=False)
class OnePass:
    """What a one-pass run records after its first point (``t``, working states ``Z``, exogenous
    ``W``), the time it diverged (None: it did not) and the events it made (sampled resets)."""

    t: NDArray[np.float64]
    Z: NDArray[np.float64]
    W: NDArray[np.float64]
    diverged: float | None
    events: tuple[Any, ...] = ()


@dataclass(frozen=True, eq=False)
class _LTIPlan:
    """The exact flow's grid between the instants (:func:`~frachybrid.timesim.kernels.sampled_grid`),
    the exogenous signals on it (left limits at the segments' ends), and the steps: ``dt``'s and the
    shortened last steps (``short[i]``: segment ``i``'s, -1 for ``dt``'s)."""

    times: NDArray[np.float64]
    offsets: NDArray[np.int64]
    W: NDArray[np.float64]
    W_left: NDArray[np.float64]
    short: NDArray[np.int64]
    steps: tuple[NDArray[np.float64], ...]  # Ad, G0, G1, then the shortened ones stacked

    @classmethod
    def make(cls, loop: Any, flow: Any, taus: NDArray[np.float64], t_final: float, dt: float) -> _LTIPlan:
        bounds = np.r_[0.0, taus, t_final]
        times, offsets = kernels.sampled_grid(bounds, float(dt), int(flow.CHUNK))
        W = loop.exogenous(times)
        last = offsets[1:] - 1
        W_left = W[last].copy()
        if loop.breakpoints:  # the left limits at the segments' ends
            for k, sig in enumerate((loop.reference, loop.disturbance, loop.noise)):
                if sig.breakpoints:
                    W_left[:, k] = sig.left(times[last])
        # the shortened last steps: dt's when they differ from it only by the rounding of the times,
        # else the flow's kept step of that length (LTIFlow._last_step, once per distinct length)
        h_last = times[last] - times[last - 1]
        short = np.full(h_last.size, -1, dtype=np.int64)
        other = np.flatnonzero(np.abs(h_last - dt) > step_tolerance(h_last, times[last]))
        kept: list[Any] = []
        if other.size:
            lengths, seen, which = np.unique(h_last[other], return_index=True, return_inverse=True)
            for q in np.argsort(seen).tolist():  # in the order of the run, as the event loop meets them
                h = float(lengths[q])
                made = flow._last_step(0, h, float(np.max(times[last[other[which == q]]])))
                k = next((i for i, s in enumerate(kept) if s is made), len(kept))
                if k == len(kept):
                    kept.append(made)
                short[other[which == q]] = k
        st = flow._step(0)
        d, nw = st.Ad.shape[0], st.G0.shape[1]
        As = np.array([s.Ad for s in kept]) if kept else np.zeros((0, d, d))
        G0s = np.array([s.G0 for s in kept]) if kept else np.zeros((0, d, nw))
        G1s = np.array([s.G1 for s in kept]) if kept else np.zeros((0, d, nw))
        return cls(times, offsets, W, W_left, short, (st.Ad, st.G0, st.G1, As, G0s, G1s))

    def outputs(self, d: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Empty records: every grid point after the first, one more per instant."""
        n_out = int(self.offsets[-1]) - 1
        return np.empty(n_out), np.empty((n_out, d)), np.empty((n_out, self.W.shape[1]))


def stepped_run(run: SampledRun) -> OnePass | None:
    """A sampled-data loop whose controller runs in Python (a sampled reset controller, whose reset
    maps are Python) on an exact integer-order plant, or None when it does not qualify.

    The plant between two instants is one compiled call (:func:`~frachybrid.timesim.kernels.lti_segment`
    on the grid of :func:`compiled_run`); at each sample the controller's ``update`` runs as in the
    event loop, and a sample at which it reset is recorded as a ``"reset"`` event.  About 4x fewer
    microseconds per sample than the event loop (``benchmarks/hybrid_loop.py``); the same grid,
    records and events (tested against it)."""
    from frachybrid.hybrid.result import Event

    found = _one_pass(run, LTIFlow, linear=False)
    if found is None:
        return None
    loop, coords, flow, max_state = run.loop, run.coords, run.flow, run.max_state
    sampler, _, taus, sample_at = found
    plan = _LTIPlan.make(loop, flow, taus, run.t_final, run.dt)
    sys = run.systems[0]
    runner, n_p, L = sampler.runner, loop.n_plant, coords.L
    z = np.array(run.Z, dtype=float)
    zn = np.empty(z.size)
    out_t, out_Z, out_W = plan.outputs(z.size)
    events: list[Any] = []
    pos, solved, n_seg = 0, 0, plan.offsets.size - 1
    for i in range(n_seg):
        pos, t_bad, taken = kernels.lti_segment(
            i, plan.offsets, plan.times, plan.W, plan.W_left, plan.short, *plan.steps,
            z, zn, float(max_state), out_t, out_Z, out_W, pos,
        )  # fmt: skip
        solved += taken
        if not math.isnan(t_bad):
            flow.solved += solved
            return OnePass(out_t[:pos], out_Z[:pos], out_W[:pos], float(t_bad), tuple(events))
        if i == n_seg - 1:
            break
        hi = int(plan.offsets[i + 1])
        tau = float(plan.times[hi - 1])
        w_plus = plan.W[hi]
        if sample_at[i]:
            X = L @ z
            e = float(z @ sys.E + w_plus @ sys.Ew)
            u, fired = runner.update(tau, e, float(w_plus[0]), np.asarray(X[:n_p]))
            X_after = X.copy()
            X_after[n_p] = u
            z = coords.state(z, X_after, X_after != X)
            if fired:
                events.append(Event(tau, "reset", X, L @ z, 0, 0))
        out_t[pos], out_Z[pos], out_W[pos] = tau, z, w_plus
        pos += 1
        if not np.max(np.abs(z)) <= max_state:
            flow.solved += solved
            return OnePass(out_t[:pos], out_Z[:pos], out_W[:pos], tau, tuple(events))
    flow.solved += solved
    return OnePass(out_t[:pos], out_Z[:pos], out_W[:pos], None, tuple(events))


def _blocks(K: int) -> list[tuple[int, int]]:
    """The online sums' blocks of :func:`superposed_run` (see :data:`SUPERPOSED_BLOCK`)."""
    block = max(SUPERPOSED_BLOCK, int(8 * math.sqrt(K)))
    return [(lo, min(K, lo + block)) for lo in range(0, K, block)]


def _linear_samples(
    runner: Any, base: NDArray[np.float64], g: NDArray[np.float64], du: NDArray[np.float64], u: float
) -> None:
    """The samples of a linear controller, compiled: ``du`` filled (see :func:`superposed_run`)."""
    from scipy.signal import oaconvolve

    K = du.size
    past = np.zeros(K)
    sections, taps_b, taps_a, cstate = runner.compiled()
    for lo, hi in _blocks(K):
        u = kernels.superposed_samples(base, g, past, lo, hi, du, u, sections, taps_b, taps_a, cstate)
        if hi < K:  # what this block owes the later samples
            past[hi:] += oaconvolve(du[lo:hi], g[: K - lo])[hi - lo : K - lo]


def _python_samples(
    loop: Any,
    coords: Any,
    runner: Any,
    times: NDArray[np.float64],
    free: NDArray[np.float64],
    w_plus: NDArray[np.float64],
    S: NDArray[np.float64],
    E: NDArray[np.float64],
    Ew: NDArray[np.float64],
    du: NDArray[np.float64],
    u: float,
    events: list[Any],
) -> None:
    """The samples of a controller that runs in Python (``update(t, e, r, x_p) -> (u, reset)``): the
    working state at each sample (``free`` there plus the step responses ``S`` at the samples'
    lags, in the blocks of the linear case) gives it the error and the plant's state; ``du``
    filled, a sample at which it reset recorded as a ``"reset"`` event (see :func:`superposed_run`)."""
    from scipy.signal import oaconvolve

    from frachybrid.hybrid.result import Event

    K, d = free.shape
    L, n_p = coords.L, loop.n_plant
    past = np.zeros((K, d))
    for lo, hi in _blocks(K):
        for k in range(lo, hi):
            z = free[k] + past[k]
            if k > lo:
                z = z + du[lo:k][::-1] @ S[1 : k - lo + 1]
            X = L @ z
            v, fired = runner.update(
                float(times[k]), float(z @ E + w_plus[k] @ Ew), float(w_plus[k, 0]), X[:n_p]
            )
            du[k] = v - u
            u = v
            if fired:
                X_after = X.copy()
                X_after[n_p] = v
                events.append(Event(float(times[k]), "reset", X, X_after, 0, 0))
        if hi < K:  # what this block owes the later samples
            for r in range(d):
                past[hi:, r] += oaconvolve(du[lo:hi], S[: K - lo, r])[hi - lo : K - lo]
