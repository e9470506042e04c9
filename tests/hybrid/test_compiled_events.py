"""The compiled event path against the Python driver: the same run, to rounding.

Every case runs twice, ``event_path="auto"`` (the kernel of :mod:`frachybrid.hybrid.event_kernels`
where the run qualifies) and ``event_path="python"``; the samples, the events, the counters and the
diagnostics must agree.  The cases cover each standard condition and map, piecewise-constant
references, fractional plants, the start-up block's stiff check, the segments handed back to the
Python path (a crossing inside the start-up block, a segment longer than a leaf, the event budget,
a divergence, Zeno handling), and the reasons a run takes the Python path.
"""

from __future__ import annotations

import warnings
from collections import Counter
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid.errors import SolverError
from frachybrid.hybrid import compiled_events, event_kernels

OSC = "1/(s^2+0.2*s+1)"


@pytest.fixture(autouse=True)
def _no_warm_up(monkeypatch: pytest.MonkeyPatch) -> None:
    """The kernel from the first event on, so that short runs exercise it too (the default warm-up
    is tested on its own below)."""
    monkeypatch.setattr(compiled_events, "WARM_UP", 0)


FAST = "400/(s^2+0.01*s+400)"


def _ci(alpha: float, cond: Any, rmap: Any = None, a: float = -1.0, d_r: float = 0.0) -> fh.ResetController:
    return fh.ResetController(a, 1.0, 1.0, d_r, alpha, cond, rmap if rmap is not None else fh.ToZero())


#: name -> (loop, t_final, dt, simulate keywords)
CASES: dict[str, tuple[fh.Loop, float, float, dict[str, Any]]] = {
    "periodic CI^0.5": (fh.Loop("0", _ci(0.5, fh.FixedInstants(0.01)), reference=1.0), 2.0, 1e-4, {}),
    "periodic CI^0.9": (fh.Loop("0", _ci(0.9, fh.FixedInstants(0.003)), reference=1.0), 1.0, 1e-4, {}),
    "2^17 steps, 1310 resets": (
        fh.Loop("0", _ci(0.7, fh.FixedInstants(0.01)), reference=1.0),
        13.1072,
        1e-4,
        {},
    ),
    "a double-double start-up block (CI^0.1)": (
        fh.Loop("0", _ci(0.1, fh.FixedInstants(0.01)), reference=1.0),
        1.0,
        1e-4,
        {},
    ),
    "explicit instants": (
        fh.Loop("1/(s+1)", _ci(0.7, fh.FixedInstants(times=(0.3, 0.35, 1.0, 1.01)))),
        2.0,
        1e-3,
        {},
    ),
    "clegg^0.6, oscillating plant": (fh.Loop(OSC, fh.clegg(1.0, 0.6)), 100.0, 1e-2, {}),
    "rising crossings": (fh.Loop(OSC, fh.clegg(1.0, 0.6, fh.ZeroCrossing("rising"))), 100.0, 1e-2, {}),
    "falling crossings": (fh.Loop(OSC, fh.clegg(1.0, 0.6, fh.ZeroCrossing("falling"))), 100.0, 1e-2, {}),
    "PI+CI^0.5": (fh.Loop("1/(s^2+0.1*s+1)", fh.pi_ci(0.5, 2.0, 0.5, 0.5)), 100.0, 1e-2, {}),
    "fractional plant": (fh.Loop("1/(s^1.5+0.2*s+1)", fh.clegg(1.0, 0.6)), 100.0, 1e-2, {}),
    "ToValue": (
        fh.Loop(OSC, _ci(0.6, fh.ZeroCrossing(), fh.ToValue(0.5, 1, 1.0), 0.0, 0.5)),
        100.0,
        1e-2,
        {},
    ),
    "VariableValue at instants": (
        fh.Loop(OSC, _ci(0.6, fh.FixedInstants(0.7), fh.VariableValue(0.5, 1, 1.0, 0.5), 0.0, 0.5)),
        50.0,
        1e-2,
        {},
    ),
    "StateFeedbackValue": (
        fh.Loop(OSC, _ci(0.6, fh.ZeroCrossing(), fh.StateFeedbackValue((0.1, 0.2), 0.3), 0.0, 0.5)),
        100.0,
        1e-2,
        {},
    ),
    "reference steps": (
        fh.Loop(OSC, fh.clegg(1.0, 0.6), reference=("steps", [0.0, 30.0, 61.3], [1.0, -1.0, 0.5])),
        100.0,
        1e-2,
        {},
    ),
    "sine reference (a describing function's run)": (
        fh.Loop("0", fh.clegg(1.0, 0.5), reference=("sine", 1.0, 1.0)),
        40 * np.pi,
        np.pi / 128,
        {},
    ),
    "sine noise on a fractional plant": (
        fh.Loop("1/(s^0.5+1)", fh.pi_ci(1.0, 0.5, 0.5, 0.6), noise=("sine", 0.05, 7.0, 0.3)),
        30.0,
        1e-2,
        {},
    ),
    "sampled reference": (
        fh.Loop(
            OSC,
            fh.clegg(1.0, 0.6),
            reference=(np.array([0.0, 10.0, 20.0, 50.0]), np.array([0.0, 1.0, -0.5, 0.5])),
        ),
        60.0,
        1e-2,
        {},
    ),
    "disturbance steps": (
        fh.Loop(OSC, fh.clegg(1.0, 0.6), disturbance=("steps", [0.0, 20.0], [0.0, 0.3])),
        60.0,
        1e-2,
        {},
    ),
    "event budget": (fh.Loop(OSC, fh.clegg(1.0, 0.6)), 100.0, 1e-2, {"max_events": 20}),
    "stiff start": (
        fh.Loop("1/(s^0.5+1000)", _ci(0.5, fh.FixedInstants(0.05), a=-100.0)),
        5.0,
        1e-2,
        {},
    ),
    "crossings inside the start-up block": (fh.Loop(FAST, fh.pi_ci(0.2, 1.0, 0.5, 0.6)), 20.0, 0.02, {}),
    "segments longer than the kernel's 1024 steps": (fh.Loop(OSC, fh.clegg(1.0, 0.6)), 60.0, 2e-3, {}),
    "segments of two leaves (fixed instants)": (
        fh.Loop("0", _ci(0.7, fh.FixedInstants(0.09)), reference=1.0),
        2.0,
        1e-4,
        {},
    ),
    "segments of two leaves (zero crossings)": (fh.Loop(OSC, fh.clegg(1.0, 0.6)), 100.0, 4e-3, {}),
    "accumulating crossings on a fractional plant (alpha 1.2, sine)": (
        fh.Loop(
            "1/(s^0.5+1)",
            fh.ResetController(-1.0, 1.0, 1.0, 0.5, 1.2, fh.ZeroCrossing(), fh.ToValue(0.319, 1, 1.0)),
            reference=("sine", 1.0, 0.7555),
        ),
        20.0,
        2e-3,
        {},
    ),
    "divergence": (
        fh.Loop("1/(s^0.5-1)", _ci(0.6, fh.FixedInstants(0.05), fh.ToValue(1.0, 1, 1.0), a=1.0)),
        50.0,
        1e-2,
        {"max_state": 1e6},
    ),
    "accumulating resets (regularize)": (
        fh.Loop(
            "1/(s+1)", _ci(0.5, fh.FixedInstants(times=tuple(2 * (1 - 0.8**k) for k in range(1, 18))), a=0.0)
        ),
        3.0,
        1e-3,
        {},
    ),
    "accumulating resets (stop)": (
        fh.Loop(
            "1/(s+1)", _ci(0.5, fh.FixedInstants(times=tuple(2 * (1 - 0.8**k) for k in range(1, 18))), a=0.0)
        ),
        3.0,
        1e-3,
        {"on_zeno": "stop"},
    ),
    "chattering schedule (regularize)": (
        fh.Loop("1", _ci(0.5, fh.FixedInstants(0.002), a=0.0)),
        1.0,
        1e-3,
        {},
    ),
    "chattering schedule (stop)": (
        fh.Loop("1", _ci(0.5, fh.FixedInstants(0.002), a=0.0)),
        1.0,
        1e-3,
        {"on_zeno": "stop"},
    ),
}


def _both(name: str) -> tuple[fh.SimulationResult, fh.SimulationResult]:
    loop, t_final, dt, kw = CASES[name]
    kw = {"max_events": 10**6, **kw}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = fh.simulate(loop, t_final, dt, **kw)
        slow = fh.simulate(loop, t_final, dt, event_path="python", **kw)
    return fast, slow


@pytest.mark.parametrize("name", list(CASES))
def test_the_compiled_path_gives_the_python_paths_run(name: str) -> None:
    fast, slow = _both(name)
    used = fast.settings["compiled_instants"] > 0
    assert fast.settings["event_path"] == ("compiled" if used else compiled_events.UNUSED)
    assert slow.settings["event_path"] == "python: event_path='python'"
    assert fast.t.size == slow.t.size
    np.testing.assert_allclose(fast.t, slow.t, rtol=0, atol=1e-12 * fast.t[-1])
    scale = max(1.0, float(np.max(np.abs(slow.x_controller))), float(np.max(np.abs(slow.y))))
    for a, b in (
        (fast.y, slow.y),
        (fast.u, slow.u),
        (fast.x_controller, slow.x_controller),
        (fast.x_plant, slow.x_plant),
    ):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * scale)
    assert [e.kind for e in fast.events] == [e.kind for e in slow.events]
    np.testing.assert_allclose(fast.reset_times, slow.reset_times, rtol=0, atol=1e-12 * fast.t[-1])
    for ea, eb in zip(fast.events, slow.events, strict=True):
        np.testing.assert_allclose(ea.state_after, eb.state_after, rtol=0, atol=1e-9 * scale)
    assert fast.suppressed_events == slow.suppressed_events
    assert fast.events_truncated == slow.events_truncated
    assert fast.diverged == slow.diverged
    _same_zeno(fast.zeno, slow.zeno, float(fast.t[-1]))
    assert fast.settings["solved_steps"] == slow.settings["solved_steps"]
    assert fast.settings["kept_steps"] == slow.settings["kept_steps"]


@pytest.mark.parametrize(
    "name",
    [
        "periodic CI^0.5",
        "a double-double start-up block (CI^0.1)",
        "clegg^0.6, oscillating plant",
        "PI+CI^0.5",
        "reference steps",
        "sine reference (a describing function's run)",
        "segments of two leaves (fixed instants)",
        "segments of two leaves (zero crossings)",
        "divergence",
    ],
)
def test_the_kernel_commits_the_events(name: str) -> None:
    fast, _ = _both(name)
    assert fast.settings["compiled_instants"] >= 0.9 * len(fast.events) > 0


def _codes(name: str, monkeypatch: pytest.MonkeyPatch) -> Counter[int]:
    seen: Counter[int] = Counter()
    call = compiled_events._call

    def counted(run: Any, p: Any) -> tuple[int, int]:
        code, n = call(run, p)
        seen[code] += 1
        return code, n

    monkeypatch.setattr(compiled_events, "_call", counted)
    _both(name)
    return seen


@pytest.mark.parametrize(
    ("name", "code"),
    [
        ("crossings inside the start-up block", event_kernels.BAIL_OTHER),
        ("segments longer than the kernel's 1024 steps", event_kernels.BAIL_SEGMENT),
        ("event budget", event_kernels.BAIL_BUDGET),
        ("divergence", event_kernels.BAIL_OTHER),
        ("periodic CI^0.5", event_kernels.BAIL_DONE),
    ],
)
def test_segments_are_handed_back_where_the_kernel_stops(
    name: str, code: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The hand-back cases of the comparison above do reach the kernel's exits."""
    assert _codes(name, monkeypatch)[code] >= 1


def test_many_instants_take_several_calls(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled_events, "INSTANTS_PER_CALL", 16)
    fast, slow = _both("periodic CI^0.9")
    assert fast.settings["compiled_instants"] == len(slow.events) > 16
    np.testing.assert_allclose(fast.y, slow.y, rtol=0, atol=1e-12)


#: loops that take the Python path, and the reason given
PYTHON_PATH: dict[str, tuple[fh.Loop, dict[str, Any], str]] = {
    "memory kept": (fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), {"memory": "keep"}, "CQKeepFlow"),
    "integer orders": (fh.Loop("1/(s+1)", fh.clegg(1.0)), {}, "LTIFlow"),
    "a Python reset map": (
        fh.Loop("1/(s+1)", _ci(0.5, fh.ZeroCrossing(), fh.CallableValue(lambda ctx: 0.0))),
        {},
        "CallableValue",
    ),
    "a predicate": (
        fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5, fh.PredicateReset(lambda t, s: s["y"] > 0.5))),
        {},
        "ZeroCrossing",
    ),
    "a dwell": (fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), {"min_dwell": 0.1}, "dwell"),
    "a switched plant": (
        fh.Loop(
            fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], fh.RandomSwitching(1.0, 0.5, seed=1)), fh.clegg(1.0, 0.5)
        ),
        {},
        "switched",
    ),
    "a function reference": (
        fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5), reference=np.sin),
        {},
        "FunctionSignal",
    ),
}


@pytest.mark.parametrize("name", list(PYTHON_PATH))
def test_runs_that_do_not_qualify_say_why(name: str) -> None:
    loop, kw, reason = PYTHON_PATH[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = fh.simulate(loop, 1.0, 1e-2, **kw)
    assert r.settings["event_path"].startswith("python: ")
    assert reason in r.settings["event_path"]
    assert r.settings["compiled_instants"] == 0


@pytest.mark.parametrize(("events", "compiled"), [(5, 0), (31, 0), (200, 200 - 32)])
def test_the_first_instants_take_the_python_path(
    monkeypatch: pytest.MonkeyPatch, events: int, compiled: int
) -> None:
    """By default the kernel starts after ``WARM_UP`` instants: a run with a few events never compiles
    it; the run is the same either way."""
    monkeypatch.setattr(compiled_events, "WARM_UP", 32)
    loop = fh.Loop("0", _ci(0.7, fh.FixedInstants(1.0 / (events + 1))), reference=1.0)
    fast = fh.simulate(loop, 1.0, 1e-4)
    slow = fh.simulate(loop, 1.0, 1e-4, event_path="python")
    assert len(fast.events) == events
    assert fast.settings["compiled_instants"] == compiled
    assert fast.settings["event_path"] == ("compiled" if compiled else compiled_events.UNUSED)
    np.testing.assert_allclose(fast.y, slow.y, rtol=0, atol=1e-12)


def test_a_bad_event_path_is_named() -> None:
    with pytest.raises(SolverError, match="event_path must be one of"):
        fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), 1.0, 1e-2, event_path="numba")


@given(
    st.lists(st.floats(0.1, 5.0), min_size=1, max_size=60),
    st.sampled_from([1e-3, 0.05, 0.5]),
    st.integers(0, 30),
)
def test_batch_zeno_screening_finds_what_each_event_finds(gaps: list[float], dt: float, split: int) -> None:
    """``record_until_finding`` on a batch (after ``split`` events observed one by one) stops at the
    event where ``observe`` would first make a finding, and leaves the monitor as ``observe`` would."""
    from frachybrid.hybrid.zeno import _Monitor

    times = np.cumsum(np.array(gaps) * dt)
    # geometric runs (accumulating) and runs of close events (chattering) inside the sequence
    times = np.concatenate(
        [times, times[-1] + 2.0 * (1 - 0.8 ** np.arange(1, 16)), times[-1] + 3 + dt * np.arange(14)]
    )
    one, batch = _Monitor(dt, float(times[-1]) + 10.0), _Monitor(dt, float(times[-1]) + 10.0)
    first = next((k for k, t in enumerate(times) if one.observe(0, float(t)) is not None), None)
    split = min(split, times.size)
    pre = next((k for k in range(split) if batch.observe(0, float(times[k])) is not None), None)
    if pre is not None:
        assert pre == first
        return
    found = batch.record_until_finding(0, times[split:])
    assert (None if found is None else split + found) == first
    if first is not None:  # the finding's event, then the same record as one by one
        assert batch.observe(0, float(times[first])) is not None
        one2 = _Monitor(dt, float(times[-1]) + 10.0)
        for t in times[: first + 1]:
            one2.observe(0, float(t))
        assert list(batch.times[0]) == list(one2.times[0])
        assert batch.counts[0] == one2.counts[0]


@pytest.mark.parametrize(("alpha", "order"), [(0.5, 1.9), (0.7, 1.95), (0.9, 1.6)])
def test_periodic_restarts_converge_to_mittag_leffler(alpha: float, order: float) -> None:
    """Each segment of ``D^α x = -x + 1`` restarted from 0 at t_k is ``1 - E_α(-(t - t_k)^α)``
    (pymittagleffler): the compiled path's error over every sample falls at order 2 (the product
    trapezoid with starting weights; 1.6-1.9 measured at α = 0.9 on these grids)."""
    from pymittagleffler import mittag_leffler

    C = _ci(alpha, fh.FixedInstants(0.1))
    errors = []
    for dt in (2e-3, 1e-3, 5e-4, 2.5e-4):
        r = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, dt)
        assert r.settings["compiled_instants"] == 9
        starts = np.concatenate([[0.0], r.reset_times])
        left = np.zeros(r.t.size, dtype=bool)
        left[:-1] = r.t[:-1] == r.t[1:]  # the left point of an event, and the last sample, end a segment
        left[-1] = True
        seg = np.where(left, np.searchsorted(starts, r.t, "left"), np.searchsorted(starts, r.t, "right")) - 1
        tp = r.t - starts[seg]
        exact = 1.0 - np.real(mittag_leffler(-(tp**alpha), alpha, 1.0))
        errors.append(float(np.max(np.abs(r.x_controller[:, 0] - exact))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > order), orders


def _random_loop(seed: int) -> tuple[fh.Loop, float, float]:
    """A loop drawn from the standard conditions, maps, references, orders (up to 1.6) and plants."""
    rng = np.random.default_rng(seed)
    plants = [
        "1/(s^2+0.2*s+1)",
        "1/(s^0.5+1)",
        "1/(s^1.5+0.3*s+1)",
        "100/(s^2+2*s+100)",
        "1/(s^0.7+0.5)",
        "0",
    ]
    alpha = float(rng.choice([0.2, 0.35, 0.5, 0.65, 0.8, 0.95, 1.2, 1.6]))
    if rng.integers(0, 2):
        cond: Any = fh.ZeroCrossing(str(rng.choice(["either", "rising", "falling"])))
    else:
        cond = fh.FixedInstants(float(rng.uniform(0.01, 0.5)))
    maps = [
        fh.ToZero(),
        fh.ToValue(float(rng.normal()), 1, 1.0),
        fh.VariableValue(float(rng.normal()), 1, 1.0, 0.3),
    ]
    C = fh.ResetController(
        float(-rng.uniform(0, 2)), 1.0, float(rng.uniform(0.2, 2)), float(rng.uniform(0, 1)), alpha, cond,
        maps[int(rng.integers(0, 3))],
    )  # fmt: skip
    refs: list[Any] = [1.0, ("steps", [0.0, 3.0], [1.0, -0.5]), ("sine", 1.0, float(rng.uniform(0.5, 5)))]
    loop = fh.Loop(str(rng.choice(plants)), C, reference=refs[int(rng.integers(0, 3))])
    return loop, float(rng.choice([5.0, 10.0])), float(rng.choice([2e-3, 5e-3, 1e-2]))


@pytest.mark.parametrize("seed", range(12))
def test_random_loops_run_the_same_on_both_paths(seed: int) -> None:
    """Drawn loops (240 of them agreed in a longer run of this generator): the same samples, events
    and counters, the signals to 1e-8 of their scale."""
    loop, t_final, dt = _random_loop(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = fh.simulate(loop, t_final, dt, max_events=5000)
        slow = fh.simulate(loop, t_final, dt, max_events=5000, event_path="python")
    assert fast.t.size == slow.t.size
    assert len(fast.events) == len(slow.events)
    scale = max(1.0, float(np.max(np.abs(slow.y))), float(np.max(np.abs(slow.x_controller))))
    np.testing.assert_allclose(fast.y, slow.y, rtol=0, atol=1e-8 * scale)
    assert (fast.diverged, fast.suppressed_events) == (slow.diverged, slow.suppressed_events)
    _same_zeno(fast.zeno, slow.zeno, t_final)
    assert fast.settings["solved_steps"] == slow.settings["solved_steps"]


def _same_zeno(a: Any, b: Any, t_final: float) -> None:
    """The same Zeno finding, its instants to rounding (a located crossing's time may differ by an
    ulp between the paths: a drawn loop's accumulating resets gave 3.9440923319907024 against
    3.944092331990703)."""
    assert (a is None) == (b is None)
    if a is None:
        return
    assert (a.count, a.kind, a.action, a.source) == (b.count, b.kind, b.action, b.source)
    np.testing.assert_allclose([a.time, a.dwell], [b.time, b.dwell], rtol=0, atol=1e-12 * t_final)
    assert np.isnan(a.limit) == np.isnan(b.limit)
    if not np.isnan(a.limit):
        np.testing.assert_allclose(a.limit, b.limit, rtol=1e-9)
