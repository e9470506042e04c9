"""Sampled-data loops: the sampler event of a discrete controller behind a zero-order hold.

A loop whose controller is a :class:`~frachybrid.discrete.DiscreteController` or a
:class:`~frachybrid.discrete.reset.DiscreteResetController` has one controller state, the held
output ``u``; the :class:`Sampler` fires at ``t_k = k Ts`` (``k = 0, 1, ...``), reads ``e(t_k)``
(and ``r``, the plant states), runs the discrete controller one sample and holds the new ``u``
until the next sample.  The plant flows in continuous time in between, with every continuous
event (switching, exogenous jumps) and memory policy of :func:`frachybrid.simulate`.  Samples are
not listed in ``result.events``, except those at which a sampled reset controller reset (recorded
as ``"reset"``); they do not count toward ``max_events`` and are not Zeno candidates.

When nothing else can interrupt the flow (an exact integer-order plant in one mode, a linear
controller, no state events), every sample interval is known in advance and
:func:`compiled_run` makes the whole run in one compiled pass with the same grid, steps and
records (0.7 µs per sample against about 50 through the event loop; ``benchmarks/hybrid_loop.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid._lazy import lazy_module
from frachybrid.hybrid.events import EventContext, EventSource, Outcome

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


def compiled_run(
    loop: Any,
    systems: list[Any],
    coords: Any,
    flow: Any,
    sources: list[EventSource],
    watches: list[Any],
    schedule: list[tuple[float, int, int, Any]],
    Z: NDArray[np.float64],
    t_final: float,
    dt: float,
    max_state: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float | None] | None:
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
    from frachybrid.discrete.controller import _LinearRunner
    from frachybrid.hybrid.flows import LTIFlow

    sampler = sources[0] if sources else None
    if not (
        isinstance(sampler, Sampler)
        and isinstance(sampler.runner, _LinearRunner)
        and isinstance(flow, LTIFlow)
        and len(systems) == 1
        and all(w.indicator is None for w in watches)
        and all(sources[i].kind in ("sample", "break") for _, _, i, _ in schedule)
    ):
        return None
    sos = sampler.runner.ctrl.sos
    if sos is not None and sos.shape[0] == 0:  # no sections: the kernel would read it as taps
        return None
    expanded, column = coords._targets
    n_p = loop.n_plant
    if n_p in expanded:
        return None
    eps_t = 1e-12 * t_final
    ts = np.array([e[0] for e in schedule])
    is_sample = np.array([sources[e[2]] is sampler for e in schedule], dtype=bool)
    if ts.size:
        # the event loop's instants: the first entry past the last instant (+ eps_t), with every entry
        # within eps_t of it; coincident entries (a sample on a reference step) are one instant
        start = np.r_[True, np.diff(ts) > eps_t]
        first = np.flatnonzero(start)
        ends = np.r_[first[1:], ts.size] - 1
        if np.any(ts[ends] - ts[first] > eps_t) or ts[0] <= eps_t or ts[-1] >= t_final - eps_t:
            return None  # chains of near-coincident entries, or instants at the ends: the event loop
        taus = ts[first]
        sample_at = np.logical_or.reduceat(is_sample, first)
    else:
        taus, sample_at = ts, is_sample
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
    other = np.flatnonzero(np.abs(h_last - dt) > 1e-12 * h_last + 4.0 * np.spacing(np.abs(times[last])))
    steps: list[Any] = []
    if other.size:
        lengths, seen, which = np.unique(h_last[other], return_index=True, return_inverse=True)
        for q in np.argsort(seen).tolist():  # in the order of the run, as the event loop meets them
            h = float(lengths[q])
            made = flow._last_step(0, h, float(np.max(times[last[other[which == q]]])))
            k = next((i for i, s in enumerate(steps) if s is made), len(steps))
            if k == len(steps):
                steps.append(made)
            short[other[which == q]] = k
    st = flow._step(0)
    d, nw = st.Ad.shape[0], st.G0.shape[1]
    As = np.array([s.Ad for s in steps]) if steps else np.zeros((0, d, d))
    G0s = np.array([s.G0 for s in steps]) if steps else np.zeros((0, d, nw))
    G1s = np.array([s.G1 for s in steps]) if steps else np.zeros((0, d, nw))
    sys = systems[0]
    sections, taps_b, taps_a, cstate = sampler.runner.compiled()
    n_out = int(offsets[-1]) - 1  # every grid point after the first, one more per inner boundary
    out_t = np.empty(n_out)
    out_Z = np.empty((n_out, d))
    out_W = np.empty((n_out, nw))
    n, t_bad, solved = kernels.sampled_lti(
        offsets, times, W, W_left, sample_at, short,
        st.Ad, st.G0, st.G1, As, G0s, G1s,
        np.ascontiguousarray(Z, dtype=float), np.ascontiguousarray(sys.E, dtype=float),
        np.ascontiguousarray(sys.Ew, dtype=float), int(column[n_p]),
        sections, taps_b, taps_a, cstate, float(max_state), out_t, out_Z, out_W,
    )  # fmt: skip
    flow.solved += int(solved)
    return out_t[:n], out_Z[:n], out_W[:n], None if math.isnan(t_bad) else float(t_bad)
