"""Every verdict of the limit-cycle detector, record by record, and the boundaries between them.

Coarse grids that do not start at 0, instants on exact binary fractions and values placed on the
edges of each window make every comparison of :mod:`frachybrid.metrics` observable: the tests
would fail if a ``<`` became ``<=``, an index moved by one or a field of a verdict changed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from frachybrid.metrics import LimitCycle, _reset_cycle, cycle_tolerance, detect_limit_cycle, step_metrics


def _record(lc: LimitCycle) -> tuple:
    period = "nan" if math.isnan(lc.period) else lc.period
    return (lc.detected, period, lc.amplitude, lc.verdict, lc.resets_per_period, lc.reason)


# ----------------------------------------------------------------------------- without states
T0, DT = 1000.0, 0.05
TC = T0 + DT * np.arange(801)  # [1000, 1040] s, second half from 1020 s
POSITIVE = 1.0 + 0.5 * np.sin(2 * math.pi * (TC - T0) / 4.0)  # oscillates, never crosses zero


def test_the_second_half_starts_at_the_middle_of_the_run_not_of_zero():
    """Four resets from 1020.01 s, 4 s apart: a cycle; one just before the middle (1019.99 s) is
    not counted, and one fewer after it is not enough (min_cycles = 3)."""
    times = np.array([1019.99, 1020.01, 1024.01, 1028.01, 1032.01])
    lc = detect_limit_cycle(TC, POSITIVE, POSITIVE, times)
    assert lc.verdict == "yes"
    assert lc.period == pytest.approx(4.0, rel=1e-12)
    assert lc.resets_per_period == 0
    assert lc.reason == "regular zero crossings that do not decay"
    assert lc.detected is True
    # the output's half peak-to-peak over the last period (to the end of the run)
    tail = TC[-1] - 4.0 <= TC
    assert lc.amplitude == 0.5 * float(np.ptp(POSITIVE[tail]))
    fewer = detect_limit_cycle(TC, POSITIVE, POSITIVE, times[[0, 2, 3, 4]])
    assert _record(fewer) == (False, "nan", 0.0, "no", 0, "no regular zero crossings in the second half")


def test_integer_reset_times_are_times_in_seconds():
    times = [1021, 1025, 1029, 1033]
    assert detect_limit_cycle(TC, POSITIVE, POSITIVE, times).period == 4.0


def test_the_tail_of_a_detected_cycle_is_the_last_period_inclusive():
    """The output peaks once, exactly one period before the end: the amplitude counts it."""
    y = np.zeros(TC.size)
    y[TC.size - 1 - 80] = 2.0  # 80 steps = 4 s before the end
    y[TC.size - 1 - 81] = 8.0  # one step earlier: outside
    times = np.array([1021.0, 1025.0, 1029.0, 1033.0])
    lc = detect_limit_cycle(TC, y, POSITIVE, times)
    assert lc.amplitude == 1.0


def test_rising_crossings_start_where_e_turns_positive():
    """``e`` negative, then positive at the sample after each crossing: the crossing instants are
    those samples (``e = 0`` exactly is neither side)."""
    t = np.arange(0.0, 40.0, 0.5)
    e = np.where(np.mod(t, 4.0) < 2.0, 1.0, -1.0)
    e[np.mod(t, 4.0) == 2.0] = 0.0  # a sample held at zero before each fall: not a rise
    lc = detect_limit_cycle(t, e, e)
    assert lc.period == 4.0
    assert lc.verdict == "yes"
    # the first rise of the second half at t = 20.0 (e(19.5) < 0 < e(20.0)); a rise through a
    # sample held at zero is not a strict rise
    e2 = e.copy()
    e2[np.mod(t, 4.0) == 0.0] = 0.0
    assert detect_limit_cycle(t, e2, e2).verdict == "no"


def test_a_rise_exactly_at_the_middle_counts():
    t = np.arange(0.0, 40.5, 0.5)  # middle at 20.0 s
    e = -np.ones(t.size)
    rises = [20.0, 24.0, 28.0, 32.0]
    for r in rises:
        k = round(r / 0.5)
        e[k : k + 4] = 1.0  # positive from the rise for 2 s
    lc = detect_limit_cycle(t, e, e)
    assert lc.verdict == "yes"
    assert lc.period == 4.0


def test_alternating_intervals_need_two_per_cycle_and_the_pair_sum_decides():
    """Resets alternately 1 s and 3 s apart: six intervals (2 x min_cycles) give the period 4 s;
    five are too few; pairs that wander beyond rel_tol are no cycle."""
    times = T0 + 20.5 + np.cumsum([0.0, 1.0, 3.0, 1.0, 3.0, 1.0, 3.0])
    lc = detect_limit_cycle(TC, POSITIVE, POSITIVE, times)
    assert lc.verdict == "yes"
    assert lc.period == 4.0
    short = detect_limit_cycle(TC, POSITIVE, POSITIVE, times[:-1])
    assert short.verdict == "no"
    wander = T0 + 20.5 + np.cumsum([0.0, 1.0, 3.0, 1.0, 3.6, 1.0, 3.0])
    assert detect_limit_cycle(TC, POSITIVE, POSITIVE, wander).verdict == "no"
    assert detect_limit_cycle(TC, POSITIVE, POSITIVE, wander, rel_tol=0.2).verdict == "yes"


def test_the_pair_period_is_every_second_pair():
    """Intervals 1, 3, 1, 3, 1, 3.3: pair sums 4, 4, 4, 4, 4.3; the period is the mean of the sums
    taken every second one (4, 4, 4.3), not of all of them."""
    times = T0 + 20.5 + np.cumsum([0.0, 1.0, 3.0, 1.0, 3.0, 1.0, 3.3])
    lc = detect_limit_cycle(TC, POSITIVE, POSITIVE, times, rel_tol=0.05)
    assert lc.period == pytest.approx((4.0 + 4.0 + 4.3) / 3, rel=1e-12)


@pytest.mark.parametrize(("last_ratio", "verdict"), [(0.5, "yes"), (0.499, "no")])
def test_the_amplitude_may_fall_to_half_and_no_further(last_ratio, verdict):
    """Peak-to-peak of e between the first two and the last two rises; the last may be half."""
    t = np.arange(0.0, 40.0 + 1e-9, 0.25)
    e = np.sin(2 * math.pi * t / 4.0)
    e[t >= 28.0] *= last_ratio  # the last two rises are at 28 and 32 s... and 36 s
    lc = detect_limit_cycle(t, e, e)
    assert lc.verdict == verdict
    if verdict == "no":
        assert _record(lc) == (False, "nan", 0.0, "no", 0, "the oscillation decays")


def test_the_first_and_last_windows_include_their_ends():
    """The peak-to-peak of ``e`` over ``[ev0, ev1]`` and ``[ev-2, ev-1]``, both ends included: a
    value only at a window's edge changes the verdict."""
    t = np.arange(0.0, 40.0 + 1e-9, 0.5)
    e = np.sin(2 * math.pi * t / 4.0) * 0.01
    times = np.array([22.0, 26.0, 30.0, 34.0])
    e_first = e.copy()
    e_first[t == 22.0] = 10.0  # a large value exactly at ev[0]: the first amplitude is large
    assert detect_limit_cycle(t, e_first, e_first, times).verdict == "no"
    e_first[t == 22.0] = 0.0
    e_first[t == 26.0] = 10.0  # at ev[1]
    assert detect_limit_cycle(t, e_first, e_first, times).verdict == "no"
    e_last = e.copy()
    e_last[t == 30.0] = 10.0  # at ev[-2]: the last amplitude is large, so it does not decay
    e_last[t == 22.0] = 9.0  # and the first as large
    assert detect_limit_cycle(t, e_last, e_last, times).verdict == "yes"
    e_last[t == 30.0] = 0.0
    e_last[t == 34.0] = 10.0  # at ev[-1]
    assert detect_limit_cycle(t, e_last, e_last, times).verdict == "yes"


@pytest.mark.parametrize(("tol", "verdict"), [(1.0, "yes"), (1.0 + 1e-12, "no")])
def test_the_amplitude_tolerance_is_a_strict_bound(tol, verdict):
    t = np.arange(0.0, 40.0 + 1e-9, 0.5)
    e = np.where(np.mod(t, 4.0) < 2.0, 0.5, -0.5)  # peak-to-peak exactly 1
    assert detect_limit_cycle(t, e, e, amplitude_tol=tol).verdict == verdict


# ----------------------------------------------------------------------------- from the reset map
H = 2.0**-10  # dt: every instant below is a multiple of it, exact in binary


def _t(end: float) -> np.ndarray:
    return np.arange(0.0, end + H / 2, H)


def _states(n: int, dim: int = 2) -> np.ndarray:
    return np.tile(np.arange(1.0, dim + 1.0) / dim, (n, 1))  # largest |state| 1


def test_no_resets_record():
    t = _t(1.0)
    assert _record(_reset_cycle(t, t, np.zeros(0), np.zeros((0, 1)), H)) == (
        False,
        "nan",
        0.0,
        "no",
        0,
        "no resets",
    )


def test_resets_that_stop_record():
    """Intervals 1 s, the last reset at 4 s and the run to 8 s: stopped (more than three intervals)."""
    times = np.array([1.0, 2.0, 3.0, 4.0])
    states = np.array([[0.1], [0.2], [0.3], [0.4]])
    rec = _record(_reset_cycle(_t(8.0), np.zeros(_t(8.0).size), times, states, H))
    assert rec == (False, "nan", 0.0, "no", 0, "the resets stop: the last at t = 4 s, none after")


def test_three_intervals_is_the_edge_of_stopped():
    """A last gap of exactly three typical intervals is not yet stopped."""
    times = np.array([1.0, 2.0, 3.0, 4.0])
    states = np.array([[0.1], [0.2], [0.3], [0.4]])
    lc = _reset_cycle(_t(7.0), np.zeros(_t(7.0).size), times, states, H)
    assert lc.verdict == "undetermined"


def test_the_typical_interval_is_the_largest_of_the_last_three():
    """Intervals 10, 1, 1, 1 and a last gap of 5: typical 1 (not 10), so the resets stopped."""
    times = np.array([1.0, 11.0, 12.0, 13.0, 14.0])
    states = np.array([[0.1], [0.2], [0.3], [0.4], [0.5]])
    lc = _reset_cycle(_t(19.0), np.zeros(_t(19.0).size), times, states, H)
    assert lc.verdict == "no"


def test_too_few_resets_record():
    times = np.array([1.0, 2.0])
    states = np.array([[0.1], [0.2]])
    rec = _record(_reset_cycle(_t(2.5), np.zeros(_t(2.5).size), times, states, H))
    assert rec == (False, "nan", 0.0, "undetermined", 0, "too few resets (2) to compare two periods")


def test_undetermined_record_states_the_last_differences():
    """States 0.2, 0.6, 1.0 and 0.5 (distinct), intervals 1, 1, 1.25: the last two states differ by
    0.5 on the scale max(|states|, |y|) = 4, the last two intervals by 0.25/1.25 = 0.2."""
    times = np.array([1.0, 2.0, 3.0, 4.25])
    states = np.array([[0.2], [0.6], [1.0], [0.5]])
    t = _t(5.0)
    y = np.zeros(t.size)
    y[3] = -4.0
    lc = _reset_cycle(t, y, times, states, H)
    assert (lc.detected, math.isnan(lc.period), lc.amplitude, lc.verdict, lc.resets_per_period) == (
        False, True, 0.0, "undetermined", 0,
    )  # fmt: skip
    assert "(4 resets; the last two post-reset states differ by 0.12 and the last two intervals by 0.2 " in (
        lc.reason
    )


def test_three_resets_are_enough_for_a_period_one_orbit():
    times = np.array([1.0, 2.0, 3.0])
    lc = _reset_cycle(_t(3.5), np.zeros(_t(3.5).size), times, _states(3), H)
    assert lc.verdict == "yes"
    assert lc.resets_per_period == 1


def test_five_resets_are_enough_for_a_period_two_orbit():
    times = np.array([1.0, 1.5, 2.5, 3.0, 4.0])  # intervals 0.5, 1, 0.5, 1
    states = np.array([[0.5], [1.0], [0.5], [1.0], [0.5]])
    lc = _reset_cycle(_t(4.5), np.zeros(_t(4.5).size), times, states, H)
    assert (lc.verdict, lc.resets_per_period, lc.period) == ("yes", 2, 1.5)


def test_a_period_five_orbit_is_beyond_the_search():
    """Periods of one to four resets are searched; a five-reset pattern stays undetermined."""
    pattern = [0.25, 0.5, 0.75, 1.0, 1.25]
    times = np.cumsum([1.0] + pattern * 3)
    states = np.array([[v] for v in ([0.2, 0.4, 0.6, 0.8, 1.0] * 4)[: times.size]])
    lc = _reset_cycle(_t(float(times[-1]) + 0.5), np.zeros(_t(float(times[-1]) + 0.5).size), times, states, H)
    assert lc.verdict == "undetermined"


def test_the_state_and_interval_tolerances_are_inclusive_and_the_gap_too():
    """dt = 2^-10 and intervals of 1 s: tolerance 100 dt² = 25·2^-18, exact.  A state, or an interval,
    off by exactly that is the orbit; the last gap may be exactly 1.5 intervals."""
    tol = cycle_tolerance(H, 1.0)
    assert tol == 25 * 2.0**-18
    times = np.array([1.0, 2.0, 3.0, 4.0])
    states = _states(4, 1)  # all 1.0
    states[-1, 0] = 1.0 - tol
    lc = _reset_cycle(_t(5.5), np.zeros(_t(5.5).size), times, states, H)
    assert (lc.verdict, lc.resets_per_period) == ("yes", 1)
    assert lc.reason.startswith("the states after the last 1 reset(s) repeat those 1 earlier")
    late = np.array([1.0, 2.0, 3.0 + tol, 4.0 + tol])  # intervals 1, 1 + tol, 1: off by exactly tol
    t_late = np.arange(0.0, 4.0 + tol + 1.5 + H / 2, H)
    assert _reset_cycle(t_late, np.zeros(t_late.size), late, _states(4, 1), H).verdict == "yes"
    assert _reset_cycle(_t(5.5 + H), np.zeros(_t(5.5 + H).size), times, _states(4, 1), H).verdict != "yes"


def test_the_interval_difference_is_relative_to_the_period():
    """Intervals of 64 s that differ by 2^-10 s: 1.5e-5 relative to the period, within
    100 (dt/τ)² = 9.5e-5; multiplied by the period it would be 0.06."""
    times = np.array([64.0, 128.0, 192.0, 256.0 + 2.0**-10])
    lc = _reset_cycle(_t(260.0)[::64], np.zeros(_t(260.0)[::64].size), times, _states(4, 1), 2.0**-4)
    assert lc.verdict == "yes"


def test_the_amplitude_of_a_reset_orbit_is_over_the_last_period_inclusive():
    times = np.array([1.0, 2.0, 3.0])
    t = _t(3.5)
    y = np.zeros(t.size)
    y[np.searchsorted(t, 2.5)] = 2.0  # exactly one period (1 s) before the end
    y[np.searchsorted(t, 2.5) - 1] = 8.0  # one step earlier: outside
    lc = _reset_cycle(t, y, times, _states(3), H)
    assert lc.amplitude == 1.0


def test_the_default_dt_is_the_smallest_step():
    """Without dt the tolerance comes from the smallest positive spacing of t (here 2^-10, with
    repeated event times), so a state off by 25·2^-18 is still the orbit, and 2x that is not."""
    t = np.sort(np.concatenate([_t(4.5), [1.0, 2.0, 3.0, 4.0]]))
    times = np.array([1.0, 2.0, 3.0, 4.0])
    tol = 25 * 2.0**-18
    for off, verdict in ((tol, "yes"), (2 * tol, "undetermined")):
        states = np.ones((4, 1))
        states[-1, 0] -= off
        lc = detect_limit_cycle(t, np.zeros(t.size), np.zeros(t.size), times, reset_states=states)
        assert lc.verdict == verdict
    flat = detect_limit_cycle(t, np.zeros(t.size), np.zeros(t.size), times, reset_states=np.ones(4))
    assert flat.verdict == "yes"  # one state per reset, given flat


# ----------------------------------------------------------------------------- step metrics
def _step(t, y, r=None, **kw):
    r = np.ones_like(t) if r is None else r
    return step_metrics(t, r, y, np.zeros_like(t), r - y, **kw)


def test_settling_time_is_from_the_window_start_and_after_the_last_sample_outside():
    t = 100.0 + np.arange(0.0, 10.0 + 1e-9, 0.5)
    y = np.ones(t.size)
    y[:3] = 0.5
    y[6] = 1.5  # the last sample outside a 25 % band, at 103 s
    y[7] = 1.25  # exactly on the band: inside
    m = _step(t, y, settle_band=0.25)
    assert m["settling_time"] == 3.5  # the next sample, 103.5 s, from 100 s


def test_first_reach_is_the_first_sample_at_the_reference():
    t = 100.0 + np.arange(0.0, 10.0 + 1e-9, 0.5)
    y = np.minimum((t - 100.0) / 4.0, 1.0)  # reaches 1 exactly at 104 s
    y[-5] = 1.04  # an overshoot after the first reach counts in the deviation
    m = _step(t, y)
    assert m["first_reach_time"] == pytest.approx(4.0, abs=1e-8)  # from the window's start
    assert m["max_deviation_pct"] == pytest.approx(4.0, rel=1e-12)


def test_the_deviation_after_first_reach_includes_that_sample():
    t = np.arange(0.0, 10.0 + 1e-9, 0.5)
    y = np.minimum(t / 4.0, 1.0)
    y[8] = 1.0 + 1e-10  # the first reach itself (within REACH_TOL above r)... and then a dip
    y[9:] = 0.95
    m = _step(t, y)
    assert m["max_deviation_pct"] == pytest.approx(5.0, rel=1e-9)


@pytest.mark.parametrize("rf", [2.0, -2.0, 0.5])
def test_metrics_scale_with_the_final_reference(rf):
    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    y = rf * (1.0 - np.exp(-t) * np.cos(2.0 * t))
    r = np.full(t.size, rf)
    r[:2] = 7.0  # only the final reference counts
    r[-2] = 9.0
    m = _step(t, y, r)
    ref = _step(t, y / rf, r / rf)
    assert m["overshoot_pct"] == pytest.approx(ref["overshoot_pct"], rel=1e-12)
    assert m["rise_time"] == pytest.approx(ref["rise_time"], rel=1e-12)
    assert m["overshoot_pct"] > 1.0


def test_the_steady_state_window_is_the_last_five_percent_of_the_window():
    t = 100.0 + np.arange(0.0, 100.0 + 1e-9, 1.0)  # the last 5 %: t >= 195 s, six samples
    y = np.ones(t.size)
    y[-6:] = 0.4  # r - y = 0.6 there
    y[-6] = 0.1  # the first sample of the window, exactly at 195 s: r - y = 0.9
    y[-7] = -100.0  # just outside
    assert _step(t, y)["steady_state_error"] == pytest.approx((0.9 + 5 * 0.6) / 6, rel=1e-12)


def test_the_step_metrics_pass_dt_to_the_cycle_test():
    """dt sets the reset-map tolerance: a state off by 1e-3 relative is the orbit with dt = 1e-2 s
    (tolerance 1e-2 at 1 s intervals) and not with the default dt (the grid's 2^-10 s: 9.5e-5)."""
    t = _t(4.5)
    times = np.array([1.0, 2.0, 3.0, 4.0])
    states = np.ones((4, 1))
    states[-1, 0] -= 1e-3
    y = np.ones(t.size)
    coarse = _step(t, y, reset_times=times, reset_states=states, dt=1e-2)["limit_cycle"]
    fine = _step(t, y, reset_times=times, reset_states=states)["limit_cycle"]
    assert (coarse.verdict, fine.verdict) == ("yes", "undetermined")


def test_text_rounds_to_four_digits_by_default():
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    m = _step(t, 1.0 - np.exp(-t))
    assert m.text("rise_time") == f"{m['rise_time']:.4g}"
    assert m.text("rise_time", 6) == f"{m['rise_time']:.6g}"


# ----------------------------------------------------------------------------- second pass
def test_text_of_missing_values_and_of_round_off():
    t = np.arange(0.0, 10.0 + 1e-9, 0.5)
    never = _step(t, np.zeros(t.size))  # never reaches the reference
    assert never.text("rise_time") == "not reached"
    assert never.text("settling_time") == "not reached"
    zero_ref = _step(t, np.zeros(t.size), np.zeros(t.size))
    assert zero_ref.text("overshoot_pct") == "—"  # nan, not a time
    m = _step(t, np.ones(t.size))
    for v, shown in ((1e-13, "0"), (1e-12, "1e-12"), (5e-12, "5e-12"), (-1e-13, "0")):
        object.__setattr__(m, "ise", v)
        assert m.text("ise") == shown


def test_states_at_zero_are_an_orbit_and_the_scale_is_the_states_own():
    """All states and outputs zero: the relative differences are 0/1e-300 (an orbit), not 0/0.
    States of 1e-6 that differ by 1e-9 differ by 1e-3 relative: not within 100 dt² = 1e-4."""
    times = np.array([1.0, 2.0, 3.0, 4.0])
    t = _t(4.5)
    zero = _reset_cycle(t, np.zeros(t.size), times, np.zeros((4, 1)), H)
    assert zero.verdict == "yes"
    small = np.full((4, 1), 1e-6)
    small[-1, 0] += 1e-9
    assert _reset_cycle(t, np.zeros(t.size), times, small, H).verdict == "undetermined"


def test_undetermined_record_with_five_resets_names_the_last_two():
    times = np.array([1.0, 1.5, 2.25, 3.25, 4.5])  # intervals 0.5, 0.75, 1, 1.25: all distinct
    states = np.array([[0.9], [0.1], [0.6], [1.0], [0.5]])
    t = _t(5.0)
    lc = _reset_cycle(t, np.zeros(t.size), times, states, H)
    assert lc.verdict == "undetermined"
    assert "(5 resets; the last two post-reset states differ by 0.5 and the last two intervals by 0.2 " in (
        lc.reason
    )


def test_a_run_without_a_positive_step():
    """Every sample at one instant (a run stopped at its start): no step to set the tolerance."""
    t = np.full(4, 2.0)
    lc = detect_limit_cycle(t, np.zeros(4), np.zeros(4), np.array([2.0]), reset_states=np.zeros((1, 1)))
    assert lc.verdict == "undetermined"


def test_a_reset_exactly_at_the_middle_counts():
    times = np.array([1020.0, 1024.0, 1028.0, 1032.0])  # the first at the middle of [1000, 1040]
    assert detect_limit_cycle(TC, POSITIVE, POSITIVE, times).verdict == "yes"


def test_rising_crossings_are_the_first_samples_above_zero_on_an_uneven_grid():
    """Crossing instants are the samples just after each rise; on an uneven grid the period is the
    mean interval between those samples."""
    steps = np.random.default_rng(3).uniform(0.01, 0.2, 1200)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    e = np.sin(2 * math.pi * t / 3.7)
    s = np.sign(e)
    rise = np.nonzero((s[:-1] < 0) & (s[1:] > 0) & (t[1:] >= t[-1] / 2))[0] + 1
    lc = detect_limit_cycle(t, e, e)
    assert lc.period == pytest.approx(float(np.mean(np.diff(t[rise]))), rel=1e-12)


def test_windows_without_samples_have_no_amplitude():
    """Resets 1 s apart on a 10 s grid: no sample between two resets, so no amplitude at all: the
    oscillation is not sustained (and nothing fails on an empty window)."""
    t = np.arange(0.0, 100.0 + 1e-9, 10.0)
    e = np.sin(t)
    lc = detect_limit_cycle(t, e, e, np.array([51.0, 52.0, 53.0, 54.0]))
    assert _record(lc) == (False, "nan", 0.0, "no", 0, "the oscillation decays")


def test_a_window_keeps_the_post_reset_states_of_its_resets():
    t = _t(6.0)
    times = np.array([0.5, 1.0, 2.0, 3.0, 4.0, 5.0])
    states = np.ones((6, 1))
    m = _step(t, np.ones(t.size), reset_times=times, reset_states=states, window=(0.75, 6.0))
    assert (m["limit_cycle"].verdict, m["limit_cycle"].resets_per_period) == ("yes", 1)


def test_an_overflowing_integral_is_inf_without_a_warning():
    import warnings

    t = np.arange(0.0, 1.0 + 1e-9, 0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = step_metrics(t, np.ones(3), np.zeros(3), np.zeros(3), np.full(3, 1e200))
    assert m["ise"] == math.inf


def test_reaching_at_the_first_sample_counts_that_sample_in_the_deviation():
    t = np.arange(0.0, 10.0 + 1e-9, 0.5)
    y = np.full(t.size, 1.01)
    y[0] = 1.05  # at the reference (and above) from the first sample
    m = _step(t, y)
    assert m["first_reach_time"] == 0.0
    assert m["max_deviation_pct"] == pytest.approx(5.0, rel=1e-9)


def test_a_run_too_short_for_metrics_names_what_it_is():
    from frachybrid.errors import AnalysisError

    with pytest.raises(AnalysisError, match=r"^the run holds 1 sample"):
        step_metrics(np.zeros(1), np.ones(1), np.ones(1), np.zeros(1), np.zeros(1))
    t = np.arange(0.0, 2.0, 0.5)
    with pytest.raises(AnalysisError, match=r"^the metrics window \(5.0, 6.0\) s holds 0 sample"):
        step_metrics(t, np.ones(4), np.ones(4), np.zeros(4), np.zeros(4), window=(5.0, 6.0))


def test_a_zero_interval_has_the_loosest_tolerance():
    assert cycle_tolerance(1e-3, 0.0) == 1e-2


def test_three_resets_without_a_period_are_undetermined_not_too_few():
    times = np.array([1.0, 2.0, 3.5])
    states = np.array([[0.1], [0.7], [0.3]])
    lc = _reset_cycle(_t(4.0), np.zeros(_t(4.0).size), times, states, H)
    assert lc.reason.startswith("the resets go on but no period of 1-4 resets repeats yet (3 resets;")


def test_resets_all_at_one_instant_are_no_regular_crossings():
    lc = detect_limit_cycle(TC, POSITIVE, POSITIVE, np.full(4, 1030.0))
    assert lc.reason == "no regular zero crossings in the second half"


def test_a_zero_relative_tolerance_accepts_exactly_regular_resets():
    times = T0 + 20.5 + np.arange(7.0) * 2.0
    regular = detect_limit_cycle(TC, POSITIVE, POSITIVE, times, rel_tol=0.0)
    assert (regular.verdict, regular.period) == ("yes", 2.0)  # not the pair sum, 4 s
    pairs = T0 + 20.5 + np.cumsum([0.0, 1.0, 3.0, 1.0, 3.0, 1.0, 3.0])
    assert detect_limit_cycle(TC, POSITIVE, POSITIVE, pairs, rel_tol=0.0).verdict == "yes"


def test_the_last_window_is_the_last_two_events_of_many():
    """Five resets: a large first amplitude and a small last one decay; a large value between the
    third and fourth reset is outside the last window [ev-2, ev-1]."""
    t = np.arange(0.0, 40.0 + 1e-9, 0.5)
    e = 0.01 * np.sin(2 * math.pi * t / 4.0)
    e[t == 24.0] = 10.0  # inside the first window [22, 26]
    e[t == 31.0] = 10.0  # between ev[2] = 30 and ev[3] = 34: not in the last window [34, 38]
    lc = detect_limit_cycle(t, e, e, np.array([22.0, 26.0, 30.0, 34.0, 38.0]))
    assert lc.reason == "the oscillation decays"


def test_an_empty_first_window_has_no_amplitude_to_decay_from():
    """A coarse grid early and a fine one late: no sample between the first two resets, samples in
    the last window: the last amplitude alone decides (0.3, sustained)."""
    t = np.concatenate([np.arange(0.0, 60.0, 10.0), np.arange(60.0, 100.0 + 1e-9, 0.01)])
    e = 0.15 * np.sin(2 * math.pi * t / 4.0)
    lc = detect_limit_cycle(t, e, e, np.array([51.0, 55.0, 59.0, 63.0]))
    assert lc.verdict == "yes"


@pytest.mark.parametrize("window", [(3.0, 4.0)])
def test_a_window_keeps_the_resets_on_its_ends_and_only_those(window):
    t = _t(6.0)
    times = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    states = np.array([[0.1], [0.2], [0.3], [0.4], [0.5]])
    m = _step(t, np.ones(t.size), reset_times=times, reset_states=states, window=window)
    assert m["limit_cycle"].reason == "too few resets (2) to compare two periods"
