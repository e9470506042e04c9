"""The event-source protocol: indicators, the once-only rule, dwell, and new event kinds as one class."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.hybrid.events import BecomesTrue, Crossing, IsTrue, Watch, Watcher


def _sig(values):
    v = np.asarray(values, dtype=float)
    return {"e": v, "y": v, "u": v, "r": v, "d": v, "n": v}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"signal": "x"}, "signal"),
        ({"direction": "up"}, "direction"),
        ({"level": math.nan}, "level"),
        ({"fn": 3}, "callable"),
    ],
)
def test_crossing_validation(kwargs, match):
    with pytest.raises(fh.ModelError, match=match):
        Crossing(**kwargs)


def test_crossing_fires_once_and_ignores_values_held_at_zero():
    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("e"), 0.0)
    t = np.arange(8.0)
    vals = [1.0, 0.5, 0.0, 0.0, -0.5, -1.0, 0.0, 0.0]
    assert w.scan(t, _sig(vals), 0, t.size) == 4  # + ... 0 0 ... -: one crossing, at the first negative
    w.fired(4.0)
    assert w.scan(t, _sig(vals), 5, t.size) is None  # the sign is re-established by what follows


def test_round_off_around_zero_does_not_fire():
    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("e"), 0.0)
    t = np.arange(6.0)
    vals = [1.0, 1e-17, -1e-17, 2e-17, -3e-17, 1e-17]
    scales = {"e": np.ones(6)}
    assert w.scan(t, _sig(vals), 0, t.size, scales) is None


@pytest.mark.parametrize(("direction", "index"), [("either", 2), ("rising", 4), ("falling", 2)])
def test_crossing_directions(direction, index):
    w = Watch(fh.ZeroCrossing(direction))
    w.arm(Crossing("e", direction=direction), 0.0)
    t = np.arange(6.0)
    assert w.scan(t, _sig([1.0, 0.5, -0.5, -1.0, 1.0, 2.0]), 0, t.size) == index


def test_dwell_suppresses_and_consumes_edges_but_levels_wait():
    t = np.arange(10.0)
    vals = [0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    edge = Watch(fh.ZeroCrossing())
    edge.arm(BecomesTrue(lambda tt, s: s["e"] > 0.5), 5.0)
    edge.last_event = 0.0
    assert edge.scan(t, _sig(vals), 0, t.size) is None  # the rises at t = 1 and 3 came within the dwell
    assert edge.suppressed == 2
    level = Watch(fh.ZeroCrossing())
    level.arm(IsTrue(lambda tt, s: s["e"] > 0.5), 5.0)
    level.last_event = 0.0
    assert level.scan(t, _sig(vals), 0, t.size) == 5  # the request waits out the dwell


def test_watcher_takes_the_earliest_and_syncs_the_others():
    a, b = fh.ZeroCrossing(), fh.PredicateReset(lambda t, s: s["y"] > 0.5)
    watcher = Watcher([a, b], [0.0, 0.0])
    watcher.arm(0)
    t = np.arange(6.0)
    sig = _sig([1.0, 0.8, 0.6, -0.2, -0.4, 0.7])
    k, w = watcher.scan(t, sig, 0)
    assert (k, w.source) == (0, b)  # y > 0.5 from the first sample
    k, w = watcher.scan(t, sig, 1)
    assert (k, w.source) == (3, a)


# --------------------------------------------------------------------------- extension by one class
@dataclass(frozen=True)
class OutputAbove(fh.ResetCondition):
    """A new reset condition: reset when the output rises through ``level``."""

    level: float = 0.8

    def indicator(self, mode: int) -> Crossing:
        return Crossing("y", level=self.level, direction="rising")


def test_a_new_reset_condition_is_one_class():
    C = fh.ResetController(0.0, 1.0, 1.0, 0.5, 1.0, OutputAbove(0.8))
    r = fh.simulate(fh.Loop("1/(s+1)", C), 10.0, 1e-2)
    assert r.reset_times.size >= 1
    k = np.nonzero(r.t == r.reset_times[0])[0]
    assert r.y[k[0]] == pytest.approx(0.8, abs=1e-9)  # located on the exact flow, not to the step


@dataclass(frozen=True)
class Hysteresis(fh.SwitchingRule):
    """A new switching rule: mode 1 above ``hi``, back to 0 below ``lo`` (two crossings of y)."""

    lo: float = 0.4
    hi: float = 0.6

    def indicator(self, mode: int) -> Crossing:
        return (
            Crossing("y", level=self.hi, direction="rising")
            if mode == 0
            else Crossing("y", level=self.lo, direction="falling")
        )

    def apply(self, ctx: fh.EventContext, payload: Any) -> fh.Outcome:
        return fh.Outcome(ctx.state, 1 - ctx.mode)


def test_a_new_switching_rule_is_one_class():
    plant = fh.SwitchedPlant(["2/(s+1)", "-2/(s+1)"], Hysteresis())
    r = fh.simulate(fh.Loop(plant, fh.pid(1.0, 0.0)), 20.0, 1e-2)
    assert r.switch_times.size >= 4
    for ev in r.events:
        k = np.nonzero(r.t == ev.time)[0][0]
        assert r.y[k] == pytest.approx(0.6 if ev.mode_before == 0 else 0.4, abs=1e-9)


class _Reschedule(fh.EventSource):
    kind: ClassVar[str] = "reset"


def test_event_source_defaults():
    s = _Reschedule()
    assert s.scheduled(1.0, 1) == []
    assert s.indicator(0) is None


# --------------------------------------------------------------------------- the watch's bookkeeping
@pytest.mark.parametrize(
    ("times", "t_final", "expected"),
    [
        ((0.0, 0.5, 1.0, 2.0), 1.0, [0.5]),
        ((0.25, 0.75), 0.75, [0.25]),
        ((1e-300,), 1.0, [1e-300]),
        ((), 1.0, []),
    ],
)
def test_breakpoints_inside_the_open_horizon_only(times, t_final, expected):
    """A jump at t = 0 is the initial value and one at t_final is past the run: neither is an event."""
    got = fh.hybrid.events.Breakpoints(times).scheduled(t_final, 1)
    assert got == [(t, None) for t in expected]


def test_suppress_counts_and_keeps_the_new_sign_of_a_crossing():
    """A suppressed crossing is consumed: its sign becomes the memory, so it cannot fire later."""
    from frachybrid.timesim import indicator as layout

    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("e"), 0.0)
    w.suppress(-1.0)
    w.suppress(1.0)
    assert w.suppressed == 2
    assert w.state[layout.IND_LAST_SIGN] == 1.0
    assert w.pred_state is False


def test_suppress_of_a_predicate_waits_for_it_to_turn_false():
    from frachybrid.timesim import indicator as layout

    w = Watch(fh.ZeroCrossing())
    w.arm(BecomesTrue(lambda tt, s: s["e"] > 0.0), 0.0)
    w.suppress(1.0)
    assert w.suppressed == 1
    assert w.pred_state is True
    assert w.state[layout.IND_LAST_SIGN] == 0.0  # a predicate has no sign memory
    t = np.arange(3.0)
    assert w.scan(t, _sig([1.0, 1.0, 1.0]), 0, 3) is None  # still true: no new rise
    assert w.scan(t, _sig([-1.0, -1.0, 1.0]), 0, 3) == 2


def test_suppress_of_a_level_counts_only():
    w = Watch(fh.ZeroCrossing())
    w.arm(IsTrue(lambda tt, s: True), 0.0)
    w.suppress(1.0)
    assert (w.suppressed, w.pred_state) == (1, False)


def test_set_dwell_extends_from_the_last_event():
    """The dwell window is measured from the last event, not from now."""
    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("e"), 0.0)
    w.fired(2.0)
    assert not w.in_dwell(2.0)
    w.set_dwell(0.5)
    assert w.dwell == 0.5
    assert w.in_dwell(2.4999)
    assert not w.in_dwell(2.5)
    t = np.array([2.1, 2.2, 2.6, 2.7])
    assert w.scan(t, _sig([1.0, -1.0, 1.0, -1.0]), 0, 4) == 2  # the change at 2.2 is consumed, 2.6 fires
    assert w.suppressed == 1
