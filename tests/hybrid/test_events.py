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


# --------------------------------------------------------------------------- the detection state (issue 26)
def test_a_crossing_of_a_function_and_its_level():
    seen: list[float] = []

    def f(t: float, s: dict[str, float]) -> float:
        seen.append(t)
        return s["y"] + t

    c = Crossing(fn=f, level=2)
    assert (c.signal, c.is_linear, c.level) == (None, False, 2.0)
    assert type(c.level) is float
    w = Watch(fh.ZeroCrossing())
    w.arm(c, 0.0)
    t = np.array([0.0, 0.5, 1.0, 1.5])
    assert w.scan(t, _sig([0.0, 0.5, 1.5, 2.0]), 0, t.size) == 2  # y + t crosses 2 between 1.0 and 2.5
    assert seen == [0.0, 0.5, 1.0, 1.5]  # called with the time of each sample
    with pytest.raises(fh.ModelError, match="non-finite"):
        Watch(fh.ZeroCrossing(), Crossing(fn=lambda t, s: math.nan)).scan(t, _sig([0.0] * 4), 0, 4)


@pytest.mark.parametrize("level", [True, np.bool_(True), "0.5", None, math.inf])
def test_a_crossing_level_must_be_a_finite_number(level):
    with pytest.raises(fh.ModelError, match=r"Crossing\.level must be a finite number"):
        Crossing("e", level=level)


@pytest.mark.parametrize("level", [np.float32(0.25), np.int64(3), 7])
def test_numpy_and_integer_levels_are_floats(level):
    c = Crossing("y", level=level)
    assert type(c.level) is float
    assert c.level == float(level)


def test_a_level_offsets_a_linear_signal_and_its_zero_band():
    """``signal - level``, zero within 1e-12 of ``scale + |level|``: y held at the level does not fire."""
    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("y", level=5.0), 0.0)
    t = np.arange(5.0)
    y = [6.0, 5.0 + 1e-12, 5.0 - 1e-12, 5.0 + 2e-12, 4.0]
    assert w.scan(t, _sig(y), 0, t.size, {"y": np.zeros(5)}) == 4  # the band is 1e-12 * 5
    w2 = Watch(fh.ZeroCrossing())
    w2.arm(Crossing("y", level=5.0), 0.0)
    assert w2.scan(t, _sig(y), 0, t.size) == 2  # without scales nothing is round-off


def test_a_crossing_fires_at_the_first_sample_of_a_new_window():
    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("e"), 0.0)
    assert w.scan(np.array([0.0, 1.0]), _sig([1.0, 1.0]), 0, 2) is None  # the sign is now +
    assert w.scan(np.array([1.0, 2.0]), _sig([-1.0, -1.0]), 0, 2) == 0


def test_arm_keeps_the_dwell_from_the_last_event():
    w = Watch(fh.ZeroCrossing())
    w.fired(1.0)
    w.arm(Crossing("e"), 0.25)
    assert w.state[1] == 0.0  # direction "either"
    assert (w.in_dwell(1.2), w.in_dwell(1.25), w.in_dwell(1.3)) == (True, False, False)
    t = np.array([1.0, 1.1, 1.2, 1.3, 1.4])
    assert w.scan(t, _sig([1.0, -1.0, 1.0, -1.0, 1.0]), 0, 5) == 3  # 1.1 and 1.2 suppressed
    assert w.suppressed == 2
    w.fired(1.3)
    assert (w.in_dwell(1.5), w.in_dwell(1.55), w.in_dwell(1.6)) == (True, False, False)
    falling = Watch(fh.ZeroCrossing())
    falling.arm(Crossing("e", direction="falling"), 0.0)
    assert (falling.state[0], falling.state[1]) == (1.0, -1.0)
    edge = Watch(fh.ZeroCrossing())
    edge.arm(BecomesTrue(lambda t, s: True), 0.0)
    assert edge.state[0] == 0.0  # only crossings are scanned in compiled code


def test_an_edge_exactly_at_the_end_of_the_dwell_fires():
    edge = Watch(fh.ZeroCrossing())
    edge.last_event = 1.0
    edge.arm(BecomesTrue(lambda t, s: s["e"] > 0.5), 0.5)
    t = np.array([1.25, 1.5])
    assert edge.scan(t, _sig([0.0, 1.0]), 0, 2) == 1
    assert edge.suppressed == 0


def test_windows_start_at_first_for_every_kind():
    t = np.arange(6.0)
    vals = _sig([1.0, 1.0, 0.0, 0.0, 1.0, 1.0])
    level = Watch(fh.ZeroCrossing())
    level.arm(IsTrue(lambda tt, s: s["e"] > 0.5), 0.0)
    assert level.scan(t, vals, 2, 6) == 4  # not the true samples before `first`
    edge = Watch(fh.ZeroCrossing())
    edge.arm(BecomesTrue(lambda tt, s: s["e"] > 0.5), 0.0)
    assert edge.scan(t, vals, 2, 6) == 4
    times: list[float] = []
    edge2 = Watch(fh.ZeroCrossing())
    edge2.arm(IsTrue(lambda tt, s: times.append(tt) or False), 0.0)
    edge2.scan(t, vals, 3, 6)
    assert times == [3.0, 4.0, 5.0]


def test_a_predicate_that_stays_true_across_windows_fires_once():
    edge = Watch(fh.ZeroCrossing())
    edge.arm(BecomesTrue(lambda tt, s: s["e"] > 0.5), 0.0)
    assert edge.scan(np.array([0.0, 1.0]), _sig([0.0, 1.0]), 0, 2) == 1
    assert edge.scan(np.array([1.0, 2.0]), _sig([1.0, 1.0]), 1, 2) is None  # still true: no new edge
    assert edge.scan(np.array([2.0, 3.0]), _sig([1.0, 1.0]), 0, 2) is None
    assert edge.scan(np.array([3.0, 4.0, 5.0]), _sig([1.0, 0.0, 1.0]), 0, 3) == 2  # false, then true


def test_snapshot_and_restore():
    w = Watch(fh.ZeroCrossing())
    w.arm(BecomesTrue(lambda tt, s: s["e"] > 0.5), 0.0)
    w.state[4] = 3.0
    w.pred_state = True
    snap = w.snapshot()
    w.state[:] = 9.0
    w.pred_state = False
    w.restore(snap)
    assert w.state.tolist() == [0.0, 0.0, 0.0, -math.inf, 3.0]  # no event yet: no dwell
    assert w.pred_state is True


def test_the_watcher_passes_the_zero_band_to_every_watch():
    """Two linear crossings: round-off around zero on e must not fire, in the scan of the winner
    or in the catch-up scan of the other."""
    a = fh.ZeroCrossing()
    watcher = Watcher([a, fh.ZeroCrossing("rising")], [0.0, 0.0])
    watcher.arm(0)
    t = np.arange(5.0)
    sig = _sig([1.0, 1e-15, -1e-15, 1e-15, -1.0])
    scales = {name: np.ones(5) for name in sig}
    k, w = watcher.scan(t, sig, 0, scales)
    assert k == 4
    assert w.source is a
    assert watcher.watches[1].state[2] == 1.0  # the other stopped before k with its sign +
    loose = Watcher([fh.ZeroCrossing()], [0.0])
    loose.arm(0)
    assert loose.scan(t, sig, 0)[0] == 2  # without scales the round-off fires


def test_an_edge_predicate_is_called_with_the_sample_time():
    edge = Watch(fh.ZeroCrossing())
    edge.arm(BecomesTrue(lambda t, s: t > 1.5), 0.0)
    assert edge.scan(np.arange(4.0), _sig([0.0] * 4), 0, 4) == 2


def test_a_value_just_below_the_level_within_its_band_is_no_sign():
    """``y - 5`` of -3e-12 is zero within 1e-12 · 5: no rise through the level, no fall after it."""
    w = Watch(fh.ZeroCrossing())
    w.arm(Crossing("y", level=5.0), 0.0)
    y = [4.0, 5.0 - 3e-12, 4.0]
    assert w.scan(np.arange(3.0), _sig(y), 0, 3, {"y": np.zeros(3)}) is None
