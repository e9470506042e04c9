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
    from hypothesis import note

    note(f"num={list(map(float, L.num[0][0]))} den={list(map(float, L.den[0][0]))}")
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


def test_margins_errors():
    with pytest.raises(fh.ModelError):
        fh.margins(tf("0"))
    with pytest.raises(fh.ModelError):
        fh.margins(tf("1/s"), omega=[1.0, 0.5])
