"""Event-driven simulation of hybrid (switching / reset) fractional closed loops.

Between events the loop is linear, ``D^α X = A_m X + B_m w(t)`` with ``X = [x_p, x_c]`` and
``w = [r, d, n]``.  :func:`simulate` checks its arguments into one
:class:`~frachybrid.hybrid.run.RunOptions` and drives a :class:`~frachybrid.hybrid.run.Run`::

    start      events at t = 0, the first signs, the Zeno screen of the schedule, a one-pass run
    advance    the flow (hybrid.flows) towards the next scheduled instant
    detect     the first state event in the new samples (hybrid.events.Watcher)
    locate     it inside its step, at the flow's order (or: the scheduled instant a chunk ends on)
    apply      the events of that instant (EventSource.apply), recorded; the Zeno test (hybrid.zeno)
    finish     the SimulationResult, with divergence and growth warned about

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

from frachybrid import _checks
from frachybrid.errors import ModelError, SolverError
from frachybrid.hybrid.loop import Loop
from frachybrid.hybrid.memory import MEMORY, MemoryPolicy, as_memory
from frachybrid.hybrid.result import SimulationResult
from frachybrid.hybrid.run import Run, RunOptions, input_scale
from frachybrid.hybrid.zeno import ON_ZENO, ZENO_WINDOW
from frachybrid.timesim import fft
from frachybrid.timesim.methods import Method, get_method

__all__ = ["DIVERGENCE_BOUND", "EVENT_PATHS", "MEMORY", "SAMPLED", "ZENO_WINDOW", "simulate"]

#: States beyond this magnitude count as diverged (the run stops before float overflow).
DIVERGENCE_BOUND = 1e100
#: How a sampled-data loop runs: ``"auto"`` tries the one-pass paths of
#: :mod:`frachybrid.hybrid.sampling` (an exact integer-order plant compiled, a fractional plant with
#: its memory kept by superposed step responses) and falls back to the event loop; ``"event-loop"``
#: runs it sample by sample (the tests compare them).
SAMPLED = ("auto", "event-loop")
#: How events are handled: ``"auto"`` runs the segments of a qualifying restarted loop in the
#: compiled event path (:mod:`frachybrid.hybrid.compiled_events`; the same numbers to rounding),
#: ``"python"`` takes the Python driver for every event.
EVENT_PATHS = ("auto", "python")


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
    sampled: str = "auto",
    event_path: str = "auto",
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
    sampled : {"auto", "event-loop"}
        How a sampled-data loop runs (see :data:`SAMPLED`); ignored for other loops.
    event_path : {"auto", "python"}
        Where events are handled (see :data:`EVENT_PATHS`); ``result.settings["event_path"]`` says
        which path ran and, for the Python one, why.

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
    opts = _options(loop, t_final, dt, method, memory, min_dwell, max_events, on_zeno, zeno_dwell,
                    max_state, oustaloup, sampled, event_path)  # fmt: skip
    with fft.scope():  # long transforms keep one buffer for the run (see frachybrid.timesim.fft.scope)
        run = Run(loop, opts)
        run.start()
        while not run.done():
            if run.compiled_step():
                continue  # segments run in the compiled event path
            chunk = run.advance()
            if chunk is None:
                continue  # diverged: the run has stopped
            hit = run.detect(chunk)
            instant = run.locate(chunk, hit) if hit is not None else run.scheduled(chunk)
            if instant is not None:
                run.apply(chunk, instant)
        return run.finish()


def _options(
    loop: Loop,
    t_final: float,
    dt: float,
    method: str | Method,
    memory: str | MemoryPolicy | None,
    min_dwell: float,
    max_events: int,
    on_zeno: str,
    zeno_dwell: float | None,
    max_state: float | None,
    oustaloup: tuple[float, float, int] | None,
    sampled: str,
    event_path: str = "auto",
) -> RunOptions:
    """Every argument of :func:`simulate` checked, with its defaults filled in."""
    if not isinstance(loop, Loop):
        raise ModelError(f"loop must be a frachybrid.Loop, got {type(loop).__name__}")
    t_final, dt, _ = _checks.time_grid(t_final, dt, 17 * loop.alpha.size + 12, what="simulate", whole=False)
    if memory is None:
        memory = "keep" if loop.sampled and bool((loop.plant.alpha != 1.0).any()) else "restart"
    policy = as_memory(memory, oustaloup)
    meth = get_method(method)
    min_dwell = _checks.real(min_dwell, "min_dwell (s)", SolverError, low=0.0)
    max_events = _checks.integer(max_events, "max_events", SolverError, low=0)
    if not isinstance(on_zeno, str) or on_zeno not in ON_ZENO:
        raise SolverError(f"on_zeno must be one of {ON_ZENO}, got {_checks.show(on_zeno)}")
    if not isinstance(sampled, str) or sampled not in SAMPLED:
        raise SolverError(f"sampled must be one of {SAMPLED}, got {_checks.show(sampled)}")
    if not isinstance(event_path, str) or event_path not in EVENT_PATHS:
        raise SolverError(f"event_path must be one of {EVENT_PATHS}, got {_checks.show(event_path)}")
    z_dwell = (
        max(10 * dt, min_dwell)
        if zeno_dwell is None
        else _checks.positive(zeno_dwell, "zeno_dwell (s)", SolverError)
    )
    if max_state is None:
        max_state = min(DIVERGENCE_BOUND * input_scale(loop, t_final), 1e300)
    max_state = _checks.real(max_state, "max_state", SolverError, low=0.0, low_open=True)
    return RunOptions(
        t_final,
        dt,
        meth,
        policy,
        min_dwell,
        max_events,
        on_zeno,
        z_dwell,
        max_state,
        sampled == "auto",
        event_path == "auto",
    )
