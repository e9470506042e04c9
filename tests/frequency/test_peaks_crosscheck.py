"""Peak gains against a brute-force search written here: a dense logarithmic grid over 24
decades, then a dense linear grid around its best point (issue 26's mutation pass found that
``|T|`` peaks, gains below 0 dB, finite bands, the limits at the band's ends and the delayed
tail bound had no cross-check of their own)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.frequency.peaks import (
    MAX_PEAK_POINTS,
    _corners,
    _db,
    _end_gains,
    _grid,
    _refined,
    _tail_gain,
)


def _brute(values, lo: float, hi: float, n: int = 400_001) -> tuple[float, float]:
    """``max |values|`` on [lo, hi] (finite, lo > 0): a log grid, then two linear zooms."""
    w = np.geomspace(lo, hi, n)
    mag = np.abs(values(w))
    k = int(np.argmax(mag))
    for _ in range(2):
        a, b = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
        w = np.linspace(a, b, 20_001)
        mag = np.abs(values(w))
        k = int(np.argmax(mag))
    return float(mag[k]), float(w[k])


def _closed(L: fh.FractionalTransferFunction, which: str):
    def values(w):
        lv = L.freqresp(w)
        return lv / (1 + lv) if which == "T" else 1 / (1 + lv)

    return values


LOOPS = [
    "2/(s+1)^2",
    "0.5/(s*(s+1))",
    "3/(s^0.7*(s+2))",
    "1.2*(s+0.3)/(s^1.4*(s+1)^2)",
    "0.8*(s^2+0.1*s+4)/(s*(s^2+0.5*s+1))",
    "(0.4*s+1)/(s^0.5*(s+1))",
    "5/((s+1)*(s+4))",
]


@pytest.mark.parametrize("which", ["S", "T"])
@pytest.mark.parametrize("model", LOOPS)
def test_closed_loop_peaks_equal_a_dense_search(model, which):
    L = fh.tf(model)
    p = fh.closed_loop_peak(L, which, (0.0, math.inf))
    ref, where = _brute(_closed(L, which), 1e-8, 1e8)
    low, high = _end_gains(L)
    lim = {
        "S": lambda x: 0.0 if x == math.inf else abs(1 / (1 + x)),
        "T": lambda x: 1.0 if x == math.inf else abs(x / (1 + x)),
    }
    ends = max(lim[which](low), lim[which](high))
    ref = max(ref, ends)
    assert p.gain_db == pytest.approx(20 * math.log10(ref), abs=1e-8)
    if 0 < p.omega < math.inf and ref - ends > 1e-9:  # an inner peak, not a limit to rounding
        assert abs(_closed(L, which)(np.array([p.omega]))[0]) == pytest.approx(ref, rel=1e-10)
        assert p.omega == pytest.approx(where, rel=1e-3)


@pytest.mark.parametrize("which", ["S", "T"])
@pytest.mark.parametrize(
    ("model", "band"),
    [("2/(s+1)^2", (0.1, 1.0)), ("0.5/(s*(s+1))", (2.0, 30.0)), ("3/(s^0.7*(s+2))", (0.01, 0.2))],
)
def test_closed_loop_peaks_over_finite_bands(model, band, which):
    L = fh.tf(model)
    p = fh.closed_loop_peak(L, which, band)
    ref, _ = _brute(_closed(L, which), *band)
    assert p.gain_db == pytest.approx(20 * math.log10(ref), abs=1e-8)
    assert band[0] <= p.omega <= band[1]


@pytest.mark.parametrize(
    ("model", "band"),
    [
        ("0.5/(s+1)", (0.0, math.inf)),  # below 0 dB: -6.02 dB at omega = 0
        ("0.3*(s+2)/(s+1)", (0.0, math.inf)),  # 0.6 at 0, falling to 0.3
        ("0.3*(s+1)/(s+2)", (0.0, math.inf)),  # rising to 0.3 at infinity
        ("1/(s^2+0.1*s+1)", (0.0, math.inf)),
        ("1/(s^2+0.1*s+1)", (0.2, 0.5)),  # the band's end is the peak
        ("s^0.5/(s^2+0.4*s+1)", (0.0, math.inf)),
        ("(s+10)/(s^1.5+0.2*s+3)", (0.0, math.inf)),
    ],
)
def test_peak_gain_equals_a_dense_search(model, band):
    G = fh.tf(model)
    p = fh.peak_gain(G, band)
    lo = band[0] if band[0] > 0 else 1e-8
    hi = band[1] if math.isfinite(band[1]) else 1e8
    ref, _ = _brute(G.freqresp, lo, hi)
    low, high = _end_gains(G)
    if band[0] == 0:
        ref = max(ref, abs(low))
    if not math.isfinite(band[1]):
        ref = max(ref, abs(high))
    assert p.gain_db == pytest.approx(20 * math.log10(ref), abs=1e-8)


def test_peaks_at_the_limits_are_reported_at_zero_or_infinity():
    assert fh.peak_gain("0.5/(s+1)") == fh.Peak(20 * math.log10(0.5), 0.0)
    p = fh.peak_gain("0.3*(s+1)/(s+2)")
    assert (p.gain_db, p.omega) == (pytest.approx(20 * math.log10(0.3), abs=1e-12), math.inf)
    s = fh.closed_loop_peak("(s+3)/(s+1)", "S", (0.0, math.inf))  # |S| rises to 1/(1+1) at infinity
    assert s.omega == math.inf
    assert s.gain_db == pytest.approx(20 * math.log10(0.5), abs=1e-12)
    t = fh.closed_loop_peak("3/(s+1)", "T", (0.0, math.inf))  # |T| = 3/|s+4| largest at 0: 0.75
    assert t.omega == 0.0
    assert t.gain_db == pytest.approx(20 * math.log10(0.75), abs=1e-12)
    t = fh.closed_loop_peak("1/s", "T", (0.0, math.inf))  # integrator: T(0) = 1
    assert t == fh.Peak(0.0, 0.0)
    s = fh.closed_loop_peak("1/s", "S", (0.0, math.inf))  # |S| = ω/|1 + jω| -> 1 at infinity
    assert s == fh.Peak(0.0, math.inf)


def test_a_loop_through_minus_one_has_an_infinite_peak():
    p = fh.closed_loop_peak("-1", "S", (0.0, math.inf))
    assert p.gain_db == math.inf
    p = fh.closed_loop_peak("-1/(s+1)", "T", (0.0, math.inf))  # 1 + L = 0 at omega = 0
    assert p.gain_db == math.inf
    assert p.omega == 0.0


def test_zero_responses_and_db():
    assert fh.peak_gain("0", (0.5, 2.0)) == fh.Peak(-math.inf, 0.5)
    assert _db(0.0) == -math.inf
    assert _db(1.0) == 0.0
    assert _db(0.1) == pytest.approx(-20.0)


@pytest.mark.parametrize(
    ("band", "match"),
    [
        ((-1.0, 2.0), r"band\[0\]"),
        ((0.0, -1.0), r"band\[1\]"),
        ((2.0, 1.0), "omega_low < omega_high"),
        ((1.0,), "expected"),
    ],
)
def test_bands_are_checked_by_name(band, match):
    for call in (lambda: fh.peak_gain("1/(s+1)", band), lambda: fh.closed_loop_peak("1/(s+1)", "S", band)):
        with pytest.raises(fh.ModelError, match=match):
            call()


def test_a_band_below_one_rad_s_and_an_infinite_top_are_allowed():
    assert fh.peak_gain("1/(s+1)", (0.0, 0.5)).omega == 0.0
    assert math.isfinite(fh.peak_gain("1/(s+1)", (0.5, math.inf)).gain_db)


def test_models_and_which_are_checked_by_name():
    with pytest.raises(fh.ModelError, match="G"):
        fh.peak_gain(object())
    with pytest.raises(fh.ModelError, match="L"):
        fh.closed_loop_peak(object(), "S", (0, 1))
    for bad in ("s", "t", "ST", None):
        with pytest.raises(fh.ModelError, match="which must be 'S' or 'T'"):
            fh.closed_loop_peak("1/s", bad, (0, 1))


@pytest.mark.parametrize(
    ("model", "expected"),
    [
        ("(s+2)/(s^2+3*s+4)", (2.0, 2.0)),  # num: 2/1; den: (3/1)^1, (4/3)^1 -> scales 2, 3, 4/3
        ("1/(s^0.5+4)", (16.0, 16.0)),  # (4/1)^(1/0.5)
        ("1/s", (1.0, 1.0)),  # no corner
        ("exp(-0.25*s)/(s+8)", (4.0, 8.0)),  # the delay's 1/tau counts
    ],
)
def test_corners(model, expected):
    lo, hi = _corners(fh.tf(model))
    if model.startswith("(s+2)"):
        assert (lo, hi) == pytest.approx((4 / 3, 3.0))
    else:
        assert (lo, hi) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("model", "low", "high"),
    [
        ("2/(s+4)", 0.5, 0.0),
        ("s/(s+1)", 0.0, 1.0),
        ("(3*s^2+1)/(s^2+2)", 0.5, 3.0),
        ("1/s^0.5", math.inf, 0.0),
        ("s^1.5/(s+1)", 0.0, math.inf),
        ("-2", -2.0, -2.0),
    ],
)
def test_end_gains(model, low, high):
    assert _end_gains(fh.tf(model)) == (low, high)


def test_the_search_grid_and_its_refinement():
    w = _grid(0.1, 10.0, 0.0)
    np.testing.assert_array_equal(w, np.geomspace(0.1, 10.0, 201))  # 100 points per decade
    np.testing.assert_array_equal(_grid(1.0, 1.01, 0.0), np.geomspace(1.0, 1.01, 16))  # at least 16
    d = _grid(1.0, 5.0, 1.0)  # a delay adds a linear grid: the delay turns by at most 0.2 rad a step
    assert np.isin(np.linspace(1.0, 5.0, 21), d).all()
    assert np.diff(d).max() <= 0.2 * (1 + 1e-12)
    assert np.isin(np.geomspace(1.0, 5.0, 70), d).all()
    with pytest.raises(fh.ModelError, match="MAX_PEAK_POINTS"):
        _grid(1.0, 1.0 + 0.2 * (MAX_PEAK_POINTS + 1), 1.0)
    exact = _grid(1.0, 1.0 + 0.2 * MAX_PEAK_POINTS, 1.0)  # exactly at the budget: allowed
    assert exact.size >= MAX_PEAK_POINTS
    G = fh.tf("1/(s^2+1e-3*s+1)")
    w, v = _refined(G.freqresp, np.geomspace(0.5, 2.0, 16))
    np.testing.assert_array_equal(v, G.freqresp(w))
    steps = np.abs(np.diff(20 * np.log10(np.abs(v))))
    from frachybrid.frequency.response import phase_steps

    assert steps.max() <= 0.5
    assert phase_steps(v).max() <= 0.2


def test_refinement_ignores_the_undefined_steps_next_to_a_zero():
    G = fh.tf("(s^2+1)/(s+1)^2")  # |G| = 0 at 1 rad/s: -inf dB there
    w, _ = _refined(G.freqresp, np.array([0.5, 1.0, 2.0]))
    assert 1.0 in w
    assert w.size < 2000


def test_the_tail_gain_is_the_largest_gain_over_six_decades():
    g = fh.tf("(s^2+100)/(s^2+0.1*s+1)")  # falls from 100 to 1 beyond its resonance
    expected = np.max(np.abs(g.freqresp(np.geomspace(10.0, 1e7, 200))))
    assert _tail_gain(g, 10.0) == expected
    assert _tail_gain(fh.tf("(s+1)/(2*s+1)"), 10.0) == pytest.approx(
        abs(complex(fh.tf("(s+1)/(2*s+1)").freqresp(np.array([10.0]))[0]))
    )


@pytest.mark.parametrize("which", ["S", "T"])
@pytest.mark.parametrize(
    ("model", "tau"), [("0.5/(s+1)", 1.0), ("0.4*(s+2)/(s+1)", 0.5), ("0.3*(s+0.2)/(s+1)", 2.0)]
)
def test_delayed_closed_loop_peaks_equal_a_dense_linear_search(model, tau, which):
    L = fh.tf(model) * fh.tf(f"exp(-{tau}*s)")
    p = fh.closed_loop_peak(L, which, (0.0, math.inf))
    _, high = _end_gains(L)
    c = abs(high)
    values = _closed(L, which)
    top = 400.0 / tau
    w = np.linspace(1e-6, top, 2_000_001)
    mag = np.abs(values(w))
    k = int(np.argmax(mag))
    zoom = np.linspace(w[max(k - 1, 0)], w[min(k + 1, w.size - 1)], 20_001)
    ref = max(float(np.abs(values(zoom)).max()), abs(values(np.array([1e-9]))[0]))
    # beyond `top` |L| is within 1e-3 of c: the peak there is at most the bound for m = sup |L|
    m = float(np.abs(fh.tf(model).freqresp(np.geomspace(top, top * 1e6, 200))).max())
    tail = (m if which == "T" else 1.0) / (1 - m)
    if p.omega == math.inf:
        assert ref <= 10 ** (p.gain_db / 20) * (1 + 1e-9)  # the bound is an upper bound
        assert 10 ** (p.gain_db / 20) <= tail * (1 + 1e-6) or c > 0
    else:
        assert p.gain_db == pytest.approx(20 * math.log10(ref), abs=1e-7)
        assert 20 * math.log10(ref) >= 20 * math.log10(tail) - 1e-9 or c > 0


def test_a_delayed_loop_whose_gain_does_not_fall_below_one_has_an_infinite_peak():
    p = fh.closed_loop_peak(fh.tf("1.5*(s+2)/(s+1)") * fh.tf("exp(-s)"), "S", (0.0, math.inf))
    assert p == fh.Peak(math.inf, math.inf)
    p = fh.closed_loop_peak(fh.tf("(s+2)/(s+1)") * fh.tf("exp(-s)"), "T", (0.0, math.inf))  # c = 1
    assert p == fh.Peak(math.inf, math.inf)


def test_peak_functions_name_their_model_in_errors():
    with pytest.raises(fh.ModelError, match=r"^G: expected"):
        fh.peak_gain(object())
    with pytest.raises(fh.ModelError, match=r"^L: expected"):
        fh.closed_loop_peak(object(), "S", (0, 1))


def test_the_delay_grid_scales_with_the_delay():
    d = _grid(1.0, 5.0, 2.0)  # steps of 0.1 rad/s: the delay of 2 s turns by 0.2 rad a step
    assert np.isin(np.linspace(1.0, 5.0, 41), d).all()
    assert np.diff(d).max() <= 0.1 * (1 + 1e-12)


# --------------------------------------------- the search's ends, ties and refinement (issue 26)
from frachybrid.frequency import peaks as peaks_module  # noqa: E402
from frachybrid.frequency.peaks import band_peak  # noqa: E402


def test_a_resonance_far_below_the_highest_corner_is_found():
    """Corners at 1e-5 rad/s (a resonance, ζ = 0.1) and 1e5 rad/s (a zero): the grid of a band from
    0 starts six decades below the *lowest* corner, so the +14.02 dB resonance is found."""
    G = fh.tf("(s/1e5+1)/(s^2/1e-10 + 0.2*s/1e-5 + 1)")
    p = fh.peak_gain(G)
    ref, at = _brute(G.freqresp, 1e-7, 1e-3)
    assert p.gain_db == pytest.approx(20 * math.log10(ref), abs=1e-7)
    assert p.omega == pytest.approx(at, rel=1e-4)
    assert p.gain_db > 14.0


@pytest.mark.parametrize(
    ("model", "band", "omega"),
    [
        ("s/(s+1)", (0.0, 1e-7), 1e-7),  # rising, band far below the corner: the top end
        ("1/(s+1)", (1e8, math.inf), 1e8),  # falling, band far above the corner: the bottom end
        ("s/(s+1)", (1.0, 10.0), 10.0),  # rising over a finite band: the top end
        ("1/(s+1)", (1.0, 10.0), 1.0),  # falling: the bottom end
    ],
)
def test_a_monotone_response_peaks_at_the_band_end_it_rises_to(model, band, omega):
    G = fh.tf(model)
    p = fh.peak_gain(G, band)
    assert p.omega == pytest.approx(omega, rel=1e-9)
    assert p.gain_db == pytest.approx(
        20 * math.log10(abs(complex(G.freqresp(np.array([omega]))[0]))), abs=1e-9
    )


def test_a_rising_biproper_response_peaks_at_its_high_frequency_limit():
    """``(4s + 1)/(2s + 1)`` rises from 1 to ``G(∞) = 4/2 = 2`` (the ratio of the leading terms)."""
    assert _end_gains(fh.tf("(4*s+1)/(2*s+1)")) == (1.0, 2.0)
    p = fh.peak_gain("(4*s+1)/(2*s+1)")
    assert (p.gain_db, p.omega) == (pytest.approx(20 * math.log10(2.0), abs=1e-12), math.inf)


def test_a_single_non_finite_point_is_the_infinite_peak_where_it_is():
    """One grid point where the response is infinite (a pole on the axis hit exactly)."""
    w0 = 1e-6  # the first grid point of the band (0, inf) with corners (1, 1)

    def values(w):
        return np.where(w == w0, np.inf, 1.0 + 0j)

    assert band_peak(values, (0.0, math.inf), (1.0, 1.0), (1.0, 1.0)) == fh.Peak(math.inf, w0)


def test_exact_zeros_on_the_grid_are_not_refined_and_raise_no_warning():
    """Two neighbouring exact zeros give ``-inf - (-inf)``: undefined steps, neither refined nor
    warned about (warnings are errors for frachybrid's RuntimeWarnings in this suite); the step
    from a zero to a non-zero (an infinite dB jump) is not refined either."""
    w = np.geomspace(0.1, 10.0, 201)

    def values(x):
        return np.where(x < 1.0, 0.0, 1.0) + 0j

    got, v = _refined(values, w)
    np.testing.assert_array_equal(got, w)
    np.testing.assert_array_equal(v, values(w))


def test_one_step_in_magnitude_is_bisected_down_to_its_location():
    """A lone jump of 20 dB between two grid points: each round halves the one bad interval, and
    after the 40 rounds a point lies within ``(b/a)^(2^-40)`` of the step."""
    w = np.array([0.5, 2.0])

    def values(x):
        return np.where(x < 1.0, 1.0, 10.0) + 0j

    got, _ = _refined(values, w)
    assert got.size == 2 + 40
    assert np.min(np.abs(np.log(got) - math.log(1.0))) < 2 * math.log(4.0) / 2**40


def test_refinement_stops_at_the_point_budget(monkeypatch):
    """Past ``MAX_PEAK_POINTS`` no further round runs: a response that would be refined forever
    (a phase step everywhere) ends with at most the budget plus the last round's points."""
    monkeypatch.setattr(peaks_module, "MAX_PEAK_POINTS", 100)
    w = np.geomspace(1.0, 10.0, 60)

    def values(x):
        return np.exp(1j * 1e9 * x)  # turns by far more than 0.2 rad between any two points

    got, _ = _refined(values, w)
    assert 100 < got.size <= 2 * 100
    assert np.all(np.diff(got) > 0)


@pytest.mark.parametrize("which", ["S", "T"])
def test_a_delayed_loop_over_a_finite_band_is_searched_on_the_linear_grid(which):
    """``ωτ`` from 1000 to 2000 over the band: the logarithmic grid alone steps by 23 rad of delay
    phase; the search matches a dense linear search."""
    L = fh.tf("0.6/(s+1)") * fh.tf("exp(-10*s)")
    p = fh.closed_loop_peak(L, which, (100.0, 200.0))
    values = _closed(L, which)
    w = np.linspace(100.0, 200.0, 2_000_001)
    mag = np.abs(values(w))
    k = int(np.argmax(mag))
    zoom = np.linspace(w[max(k - 1, 0)], w[min(k + 1, w.size - 1)], 20_001)
    ref = float(np.abs(values(zoom)).max())
    assert p.gain_db == pytest.approx(20 * math.log10(ref), abs=1e-7)
