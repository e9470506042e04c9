from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import frachybrid as fh
from frachybrid import tf


@st.composite
def open_loop(draw):
    k = draw(st.floats(0.5, 20.0))
    poles = [-draw(st.floats(0.1, 10.0)) for _ in range(draw(st.integers(2, 4)))]
    return control.tf([k * float(np.prod(-np.array(poles)))], list(np.poly(poles)))


@settings(max_examples=40, deadline=None)
@given(open_loop())
def test_margins_match_python_control(L):
    from hypothesis import assume, note

    note(f"num={list(map(float, L.num[0][0]))} den={list(map(float, L.den[0][0]))}")
    # |L(0)| within 1e-6 of 1: the crossover sits near ω = 0 where log|L| departs from 0 by less than
    # its round-off over decades (1 + 1e-14 crosses at 1e-7 rad/s); frachybrid reports no crossing
    # that exists only in round-off, python-control solves |num|² = |den|² and does.  Between, the
    # root of log|L| = 0 carries the round-off of log|L| (~1e-16) over its slope: a relative error
    # of about 1e-16 / (2 log|L(0)|), 5e-8 at |L(0)| = 1 + 1e-9 (see
    # test_a_crossover_near_zero_frequency_is_round_off_limited); from 1e-6 it is below 1e-10
    assume(abs(abs(float(control.dcgain(L))) - 1.0) > 1e-6)
    gm, pm, wpc, wgc = control.margin(L)
    m = fh.margins(tf(L))
    if math.isfinite(pm) and not math.isnan(wgc):
        assert m.phase_margin == pytest.approx(pm, abs=1e-6)
        assert m.gain_crossover == pytest.approx(wgc, rel=1e-8)
    if math.isfinite(gm) and not math.isnan(wpc):
        assert m.gain_margin == pytest.approx(20 * math.log10(gm), abs=1e-6)
        assert m.phase_crossover == pytest.approx(wpc, rel=1e-8)


def test_vehicle_fpi_margins_independent():
    """Paper Example 1: G1 with the printed FPI. Reference computed here by hand."""
    kp, ki, lam = 0.15, 0.07, 0.71

    def L(w):
        s = 1j * w
        return (kp + ki / s**lam) * 4.39 / (s + 0.1746)

    wc = brentq(lambda w: abs(L(w)) - 1.0, 0.1, 10.0, xtol=1e-15)
    pm = 180.0 + math.degrees(np.angle(L(wc)))
    m = fh.margins(fh.fpi(kp, ki, lam) * tf("4.39/(s+0.1746)"))
    assert m.gain_crossover == pytest.approx(wc, rel=1e-10)
    assert m.phase_margin == pytest.approx(pm, abs=1e-8)
    assert math.isinf(m.gain_margin)


def test_margins_with_delay_and_fraction():
    L = tf("exp(-0.2*s)*2/(s^1.5+s)")
    m = fh.margins(L)
    val = L.freqresp([m.gain_crossover])[0]
    assert abs(val) == pytest.approx(1.0, rel=1e-10)
    for w, gm in m.phase_crossovers:
        v = L.freqresp([w])[0]
        assert abs(np.angle(v)) == pytest.approx(math.pi, abs=1e-9)
        assert gm == pytest.approx(-20 * math.log10(abs(v)))


def test_sensitivity_functions():
    L = tf("4.39/(s+0.1746)") * fh.fpi(0.15, 0.07, 0.71)
    w = np.geomspace(1e-2, 1e2, 20)
    S = fh.sensitivity(L).freqresp(w)
    T = fh.complementary_sensitivity(L).freqresp(w)
    np.testing.assert_allclose(S + T, 1.0, atol=1e-12)
    np.testing.assert_allclose(S, 1 / (1 + L.freqresp(w)), rtol=1e-12)


def test_bode_and_nyquist_data():
    b = fh.bode(tf("1/s^0.5"), [0.1, 1.0, 10.0])
    np.testing.assert_allclose(b.phase_deg, -45.0)
    np.testing.assert_allclose(b.magnitude_db, [10.0, 0.0, -10.0], atol=1e-12)
    df = b.to_pandas()
    assert df.index.name == "omega"
    assert list(df.columns) == ["magnitude_db", "phase_deg"]
    fig = b.plot(label="x")
    assert len(fig.axes) == 2
    n = fh.nyquist(tf("1/(s+1)"))
    assert n.plot() is not None


def test_nyquist_values_are_the_frequency_response():
    """``1/(jω + 1)`` at the given grid, and the default grid is :func:`default_omega`'s."""
    w = np.array([0.1, 1.0, 10.0])
    n = fh.nyquist(tf("1/(s+1)"), w)
    np.testing.assert_array_equal(n.omega, w)
    np.testing.assert_allclose(n.response, 1 / (1j * w + 1), rtol=1e-14)
    from frachybrid.frequency.response import default_omega

    d = fh.nyquist(tf("1/(s+1)"))
    np.testing.assert_array_equal(d.omega, default_omega(tf("1/(s+1)")))
    np.testing.assert_allclose(d.response, 1 / (1j * d.omega + 1), rtol=1e-13)


def test_margins_errors():
    with pytest.raises(fh.ModelError):
        fh.margins(tf("0"))
    with pytest.raises(fh.ModelError):
        fh.margins(tf("1/s"), omega=[1.0, 0.5])


@pytest.mark.parametrize("k", [1.0000001, 1.0000000001, 0.99])
def test_a_crossover_close_to_zero_frequency_is_found(k):
    """|L(0)| just above 1: |L| = k/(1 + ω²) crosses 1 at ω = sqrt(k - 1), below the default grid."""
    m = fh.margins(tf(f"{k}/(s+1)^2"))
    if k < 1:
        assert math.isnan(m.gain_crossover)
        return
    assert m.gain_crossover == pytest.approx(math.sqrt(k - 1.0), rel=1e-5)
    assert m.phase_margin == pytest.approx(180 - 2 * math.degrees(math.atan(math.sqrt(k - 1.0))), abs=1e-6)


def test_a_crossover_close_to_infinite_frequency_is_found():
    """A biproper loop with |L(∞)| just above 1: (1.0000001 s + 1)/(s + 2) crosses at ≈ 3873 rad/s."""
    m = fh.margins(tf("(1.0000001*s+1)/(s+2)"))
    c = control.margin(control.tf([1.0000001, 1], [1, 2]))
    assert m.gain_crossover == pytest.approx(c[3], rel=1e-6)


def test_margins_of_an_underflowing_loop_return_at_once():
    """1e-300/(s+1) on the micro-actuator: its response underflows at high frequency, and the grid's
    refinement (which divided neighbouring values) kept inserting points for more than 45 s."""
    L = tf("1e-300/(s+1)") * tf("3e6/(s^2+1810*s+1e6)")
    m = fh.margins(L)
    assert math.isnan(m.gain_crossover)
    assert m.gain_margin > 6000  # |L| ~ 3e-303 at the phase crossover


def test_crossovers_beyond_the_default_grid_at_both_ends():
    """``k/(s+1)²`` with ``k - 1 = 1e-12`` crosses at ``√(k-1)`` ≈ 1e-6 rad/s, far below the default
    grid; ``(a s + 2)/(s+1)`` with ``a`` just below 1 crosses at ``√(3/(1-a²))`` ≈ 12247 rad/s,
    above it: the grid is extended by decades towards each finite end gain."""
    k = 1.000000000001
    m = fh.margins(f"{k!r}/(s+1)^2")
    assert m.gain_crossover == pytest.approx(math.sqrt(k - 1.0), rel=1e-4)
    a = 0.99999999
    m2 = fh.margins(f"({a!r}*s+2)/(s+1)")
    assert m2.gain_crossover == pytest.approx(math.sqrt(3.0 / (1.0 - a * a)), rel=1e-6)


def test_the_peak_of_zero_is_minus_infinity_decibels():
    p = fh.peak_gain("0")
    assert p.gain_db == -math.inf


@pytest.mark.parametrize("band", [(1.0, 2.0, 3.0), (1.0,), (1.0, 1.0), (2.0, 1.0), "1..2"])
def test_closed_loop_peak_refuses_a_band_that_is_not_an_interval(band):
    with pytest.raises(fh.ModelError, match=r"^band: "):
        fh.closed_loop_peak("1/s", "S", band)


def test_errors_name_the_argument():
    with pytest.raises(fh.ModelError, match=r"^L: "):
        fh.complementary_sensitivity(object())
    with pytest.raises(fh.ModelError, match=r"^L: "):
        fh.sensitivity(object())
    from frachybrid.reset.analysis import describing_function_margins

    with pytest.raises(fh.ModelError, match=r"^plant: "):
        describing_function_margins(fh.clegg(1.0), object())


def test_a_crossover_near_zero_frequency_is_round_off_limited():
    """``L = k/((s+1)(s+2))`` with ``k = 2(1 + 1e-9)``: ``|L|² = 1`` at
    ``ω² = 2(k² - 4)/(5 + √(25 + 4(k² - 4)))`` (the root of ``ω⁴ + 5ω² + 4 - k² = 0``, evaluated in
    50 digits for the double ``k``): 4.0000001658e-5 rad/s.  ``log|L|`` is within 1e-9 of 0 there, so
    its round-off (~1.1e-16) moves the root by 1.1e-16 / (2 log|L(0)|) = 5.5e-8 of itself; the crossover
    is that close, and no closer is claimed."""
    from mpmath import mp, mpf, sqrt

    k = 2.000000002
    with mp.workdps(50):
        d = mpf(k) ** 2 - 4
        exact = float(sqrt(2 * d / (5 + sqrt(25 + 4 * d))))
    m = fh.margins(tf(control.tf([k], [1.0, 3.0, 2.0])))
    bound = 1.1e-16 / (2 * math.log(k / 2))
    assert abs(m.gain_crossover - exact) <= 2 * bound * exact
