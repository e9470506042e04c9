"""Step metrics and limit-cycle verdicts on signals whose answers are known in closed form (the
mutation run of issue 26 found ``rise_time = 0.9-crossing + 0.1-crossing`` and a dozen other
changes passing every test: the metrics were only checked through the report)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.metrics import REACH_TOL, _reset_cycle, cycle_tolerance, detect_limit_cycle, step_metrics

T = np.linspace(0.0, 20.0, 200_001)  # dt = 1e-4


def _metrics(y, r=1.0, t=T, **kw):
    rr = np.full(t.size, r)
    return step_metrics(t, rr, y, 2.0 * y - 0.5, rr - y, **kw)


def test_first_order_step_metrics_are_the_closed_forms():
    """``y = 1 - e^{-t}``: rise 10→90 % is ln 9, 2 % settling ln 50, ``∫e² = 1/2``, ``∫|e| = 1``,
    ``∫ t|e| = 1`` (to the window's end, e^{-20} negligible); no overshoot."""
    y = 1.0 - np.exp(-T)
    m = _metrics(y)
    assert m["rise_time"] == pytest.approx(math.log(9.0), abs=1e-8)
    assert m["settling_time"] == pytest.approx(math.log(50.0), abs=1.1e-4)  # the first sample inside
    assert m["ise"] == pytest.approx(0.5, rel=1e-8)
    assert m["iae"] == pytest.approx(1.0, rel=1e-8)
    assert m["itae"] == pytest.approx(1.0, rel=1e-7)
    assert m["overshoot_pct"] == 0.0
    assert math.isnan(m["first_reach_time"])  # 1 - e^{-20} stays below 1 - 1e-9
    assert math.isnan(m["max_deviation_pct"])
    assert m["steady_state_error"] == pytest.approx(np.mean(np.exp(-T[T >= 19.0])), rel=1e-12)
    assert m["max_u"] == pytest.approx(1.5, rel=1e-8)  # max |2y - 0.5|
    assert m["window"] == (0.0, 20.0)


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7])
def test_second_order_overshoot_and_first_reach_are_the_closed_forms(zeta):
    """``y = 1 - e^{-ζt}(cos ω_d t + ζ/√(1-ζ²) sin ω_d t)``: overshoot ``100 e^{-ζπ/√(1-ζ²)}``;
    the first reach of 1 is where ``cos + ζ/√(1-ζ²) sin = 0``, i.e. ``ω_d t = π - atan(√(1-ζ²)/ζ)``;
    the largest deviation after it is the overshoot."""
    wd = math.sqrt(1 - zeta**2)
    y = 1.0 - np.exp(-zeta * T) * (np.cos(wd * T) + zeta / wd * np.sin(wd * T))
    m = _metrics(y)
    mp = 100.0 * math.exp(-zeta * math.pi / wd)
    assert m["overshoot_pct"] == pytest.approx(mp, rel=1e-7)
    t_reach = (math.pi - math.atan2(wd, zeta)) / wd
    assert m["first_reach_time"] == pytest.approx(t_reach, abs=1e-7)
    assert m["max_deviation_pct"] == pytest.approx(mp, rel=1e-7)


def test_negative_reference_and_an_undershoot_count_like_their_mirror_image():
    y = 1.0 - np.exp(-T) * (1.0 + 0.0 * T)
    y[T > 5.0] -= 0.3 * np.exp(-(T[T > 5.0] - 5.0))  # an undershoot after the first reach... none here
    pos = _metrics(y)
    neg = _metrics(-y, r=-1.0)
    for key in ("rise_time", "overshoot_pct", "settling_time", "ise", "iae"):
        assert neg[key] == pytest.approx(pos[key], rel=1e-12, nan_ok=True), key
    assert neg["steady_state_error"] == pytest.approx(-pos["steady_state_error"], rel=1e-12)


def test_a_limit_cycle_counts_its_undershoot_in_the_deviation():
    y = 1.0 + 0.3 * np.sin(T)  # reaches 1 at t = 0 and swings ±30 %
    m = _metrics(y)
    assert m["first_reach_time"] == 0.0
    assert m["max_deviation_pct"] == pytest.approx(30.0, rel=1e-6)
    assert math.isnan(m["settling_time"])  # still outside the band at the end


def test_reaching_exactly_and_the_reach_tolerance():
    y = np.minimum(T, 1.0)  # a ramp that arrives at 1 at t = 1 and stays
    m = _metrics(y)
    assert m["first_reach_time"] == pytest.approx(1.0 - REACH_TOL, abs=1e-9)
    assert m["rise_time"] == pytest.approx(0.8, abs=1e-9)
    assert m["settling_time"] == pytest.approx(0.98, abs=1.1e-4)
    inside = np.full(T.size, 1.0)
    assert _metrics(inside)["settling_time"] == 0.0
    assert _metrics(inside)["first_reach_time"] == 0.0


def test_a_zero_reference_has_no_relative_metrics():
    m = _metrics(np.sin(T), r=0.0)
    for key in ("overshoot_pct", "rise_time", "first_reach_time", "settling_time", "max_deviation_pct"):
        assert math.isnan(m[key])
    assert m["ise"] == pytest.approx(10.0 - math.sin(40.0) / 4.0, rel=1e-8)


def test_the_window_selects_the_samples_and_resets():
    y = 1.0 - np.exp(-T)
    m = _metrics(y, window=(1.0, 3.0))
    assert m["window"] == (1.0, 3.0)
    assert m["iae"] == pytest.approx(math.exp(-1.0) - math.exp(-3.0), rel=1e-8)
    two = step_metrics(np.array([0.0, 1.0]), np.ones(2), np.zeros(2), np.zeros(2), np.ones(2))
    assert two["ise"] == 1.0
    with pytest.raises(fh.AnalysisError, match=r"the metrics window \(5.0, 5.0\) s holds 1 sample"):
        _metrics(y, window=(5.0, 5.0))


def _sine(period, amplitude=1.0, decay=0.0, t=T, phase=0.3):
    return amplitude * np.exp(-decay * t) * np.sin(2 * math.pi * t / period + phase)


def test_a_sustained_oscillation_is_detected_with_its_period_and_amplitude():
    e = _sine(2.5)
    lc = detect_limit_cycle(T, 1.0 - 0.4 * e, e)
    assert lc["verdict"] == "yes"
    assert lc["period"] == pytest.approx(2.5, rel=1e-4)
    assert lc["amplitude"] == pytest.approx(0.4, rel=1e-4)
    assert lc["resets_per_period"] == 0


@pytest.mark.parametrize(("decay", "verdict"), [(0.0, "yes"), (0.02, "yes"), (0.2, "no")])
def test_a_decaying_oscillation_is_no(decay, verdict):
    """Half the first amplitude is the line: e^{-0.02 x 7.5} = 0.86 stays above, e^{-0.2 x 7.5} not."""
    e = _sine(2.5, decay=decay)
    assert detect_limit_cycle(T, e, e)["verdict"] == verdict


def test_an_oscillation_below_the_amplitude_tolerance_is_no():
    e = _sine(2.5, amplitude=1e-7)
    assert detect_limit_cycle(T, e, e)["verdict"] == "no"
    assert detect_limit_cycle(T, e, e, amplitude_tol=1e-8)["verdict"] == "yes"


def test_min_cycles_counts_the_periods_of_the_second_half():
    """Three periods (four rising crossings) in the second half are the minimum."""
    t = np.linspace(0.0, 10.0, 100_001)
    e = _sine(1.2, t=t, phase=0.0)  # rising crossings every 1.2 s: in [5, 10] at 6.0, 7.2, 8.4, 9.6
    assert detect_limit_cycle(t, e, e)["verdict"] == "yes"
    assert detect_limit_cycle(t, e, e, min_cycles=4)["verdict"] == "no"


def test_irregular_crossings_are_not_a_cycle_and_rel_tol_decides():
    t = np.linspace(0.0, 40.0, 400_001)
    # the crossing intervals of sin(2π t/2 + 0.6 sin(2π t/17)) wander by about ±15 %
    e = np.sin(2 * math.pi * t / 2.0 + 3.0 * np.sin(2 * math.pi * t / 17.0))
    assert detect_limit_cycle(t, e, e)["verdict"] == "no"
    assert detect_limit_cycle(t, e, e, rel_tol=2.0)["verdict"] == "yes"


def test_an_asymmetric_oscillation_has_its_period():
    """``sin + 0.5`` crosses zero at unequal intervals; its rising crossings are a period apart, and
    resets at both crossings alternate between two intervals whose sum is the period."""
    e = _sine(2.0) + 0.5
    lc = detect_limit_cycle(T, e, e)
    assert lc["verdict"] == "yes"
    assert lc["period"] == pytest.approx(2.0, rel=1e-4)
    s = np.sign(e)
    both = T[1:][s[1:] * s[:-1] < 0]
    by_resets = detect_limit_cycle(T, e, e, both)
    assert by_resets["verdict"] == "yes"
    assert by_resets["period"] == pytest.approx(2.0, rel=1e-4)


def test_reset_times_without_states_stand_for_the_crossings():
    """Resets every 0.8 s at both crossings of a 1.6 s oscillation: the period between resets is
    what the reset times give; with too few of them the rising crossings decide (1.6 s)."""
    times = np.arange(0.8, 20.0, 0.8)
    e = _sine(1.6, phase=0.0)
    lc = detect_limit_cycle(T, e, e, times)
    assert lc["verdict"] == "yes"
    assert lc["period"] == pytest.approx(0.8, rel=1e-12)
    few = detect_limit_cycle(T, e, e, times[:15])  # 3 resets in the second half (t >= 10)
    assert few["verdict"] == "yes"
    assert few["period"] == pytest.approx(1.6, rel=1e-4)


def _cycle(times, states, t_end, dt=1e-3):
    t = np.arange(0.0, t_end + dt / 2, dt)
    y = np.sin(2 * math.pi * t / 1.7)
    return detect_limit_cycle(t, y, y, np.asarray(times), reset_states=np.asarray(states), dt=dt)


def test_a_period_one_reset_orbit_is_yes():
    times = 0.5 * np.arange(1, 11)
    lc = _cycle(times, np.tile([1.0, 2.0], (10, 1)), 5.2)
    assert lc["verdict"] == "yes"
    assert lc["resets_per_period"] == 1
    assert lc["period"] == pytest.approx(0.5, rel=1e-12)


def test_a_period_two_reset_orbit_is_found_with_two_resets_per_period():
    times = np.cumsum(np.tile([0.3, 0.5], 6))
    states = np.array([[1.0], [2.0]] * 6)
    lc = _cycle(times, states, float(times[-1]) + 0.2)
    assert lc["verdict"] == "yes"
    assert lc["resets_per_period"] == 2
    assert lc["period"] == pytest.approx(0.8, rel=1e-12)


@pytest.mark.parametrize(("gap", "verdict"), [(0.74, "yes"), (1.0, "undetermined"), (1.6, "no")])
def test_resets_must_go_on_to_the_end(gap, verdict):
    """A last gap up to 1.5 intervals is the orbit; beyond three it has stopped; between, undecided."""
    times = 0.5 * np.arange(1, 11)
    lc = _cycle(times, np.tile([1.0, 2.0], (10, 1)), 5.0 + gap)
    assert lc["verdict"] == verdict


def test_the_state_tolerance_is_cycle_tolerance():
    dt, tau = 1e-3, 0.5
    tol = cycle_tolerance(dt, tau)
    assert tol == pytest.approx(100 * (dt / tau) ** 2)
    times = tau * np.arange(1, 11)
    for factor, verdict in ((0.5, "yes"), (2.0, "undetermined")):
        states = np.tile([1.0, 2.0], (10, 1))
        states[-1, 0] += factor * tol * 2.0  # scale: the largest |state| is 2
        assert _cycle(times, states, 5.2, dt)["verdict"] == verdict


def test_intervals_must_repeat_too():
    times = 0.5 * np.arange(1, 11)
    times[-1] += 0.01
    assert _cycle(times, np.tile([1.0, 2.0], (10, 1)), 5.2)["verdict"] == "undetermined"


def test_too_few_resets_and_no_resets():
    lc = _cycle([0.5, 1.0], [[1.0], [1.0]], 1.2)
    assert lc["verdict"] == "undetermined"
    assert "too few resets (2)" in lc["reason"]
    t = np.linspace(0.0, 1.0, 11)
    none = _reset_cycle(t, t, np.zeros(0), np.zeros((0, 1)), 0.1)
    assert none["verdict"] == "no"
    assert none["reason"] == "no resets"


@pytest.mark.parametrize(
    ("dt", "interval", "expected"), [(1e-3, 0.5, 4e-4), (0.0, 1.0, 1e-2), (1e-9, 1.0, 1e-8), (1.0, 1.0, 1e-2)]
)
def test_cycle_tolerance_bounds(dt, interval, expected):
    assert cycle_tolerance(dt, interval) == pytest.approx(expected)
