"""Closed-loop stability with its Nyquist count, and band peaks of |G|, |S|, |T| (independent references)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.optimize import brentq

import frachybrid as fh


def _critical_gain(tau: float, a: float) -> float:
    """k e^{-sτ}/(s+a): the phase reaches -180° where ωτ + atan(ω/a) = π; k = |jω + a| there."""
    w = brentq(lambda x: x * tau + math.atan(x / a) - math.pi, 1e-9, math.pi / tau)
    return math.hypot(w, a)


@pytest.mark.parametrize(("tau", "a"), [(1.0, 1.0), (0.2, 3.0), (2.5, 0.4)])
def test_delayed_loop_stable_exactly_below_its_critical_gain(tau, a):
    k_c = _critical_gain(tau, a)
    below = fh.closed_loop_stability(fh.tf(f"{0.999 * k_c}*exp(-{tau}*s)/(s+{a})"))
    above = fh.closed_loop_stability(fh.tf(f"{1.001 * k_c}*exp(-{tau}*s)/(s+{a})"))
    assert below.verdict == "stable"
    assert below.method == "argument"
    assert above.verdict == "unstable"
    assert above.closed_loop_unstable == 2
    assert above.encirclements == 2


@pytest.mark.parametrize("k", [0.3, 1.5, 4.0, 12.0])
def test_delayed_unstable_plant_against_pade(k):
    """e^{-0.1 s}/(s-1): compare the count with python-control's poles of a 14th-order Padé loop."""
    L = fh.tf(f"{k}*exp(-0.1*s)/(s-1)")
    r = fh.closed_loop_stability(L)
    num, den = control.pade(0.1, 14)
    cl = control.feedback(control.tf([k], [1, -1]) * control.tf(num, den), 1)
    z_ref = int(np.sum(control.poles(cl).real > 0))
    assert r.closed_loop_unstable == z_ref
    assert r.open_loop_unstable == 1
    assert r.encirclements == z_ref - 1


def test_hidden_origin_mode_is_marginal_when_no_factor_is_cancelled():
    """K = 1 + 1/s against G = s/(s+1): K*G cancels s; with K and G apart the mode at 0 is kept."""
    K, G = fh.pid(1, 1), fh.tf("s/(s+1)")
    assert fh.closed_loop_stability(K, G).verdict == "marginal"


def test_neutral_and_advanced_delayed_loops():
    # |L(j∞)| = 0.5 < 1: counted; the loop is the delayed gain 0.5 e^{-s} (stable for |k| < 1)
    assert fh.closed_loop_stability(fh.tf("0.5*exp(-1*s)*(s+1)/(s+2)")).verdict == "stable"
    r = fh.closed_loop_stability(fh.tf("3*exp(-1*s)*(s+1)/(s+2)"))
    assert r.verdict == "unstable"
    assert r.closed_loop_unstable == -1
    assert "infinitely many" in r.explain()
    assert fh.closed_loop_stability(fh.tf("exp(-1*s)*s^2/(s+2)")).closed_loop_unstable == -1


def test_explain_names_z_n_and_p():
    r = fh.closed_loop_stability(fh.tf("0.5/(s-1)"))
    assert r.explain().startswith("1 closed-loop pole(s) in Re s > 0 (Z = N + P = 0 + 1)")
    assert "does not encircle -1" in r.explain()


@pytest.mark.parametrize("zeta", [0.5, 0.05, 0.002])
def test_peak_gain_of_a_resonance_is_the_closed_form(zeta):
    p = fh.peak_gain(f"1/(s^2 + {2 * zeta}*s + 1)")
    exact = -20 * math.log10(2 * zeta * math.sqrt(1 - zeta**2))
    assert p.gain_db == pytest.approx(exact, abs=1e-9)
    assert p.omega == pytest.approx(math.sqrt(1 - 2 * zeta**2), rel=1e-7)


def test_peak_gain_limits_and_bands():
    assert fh.peak_gain("(s+10)/(s+1)").gain_db == pytest.approx(20.0, abs=1e-12)
    assert fh.peak_gain("(s+10)/(s+1)").omega == 0.0
    assert fh.peak_gain("10*(s+1)/(s+10)").omega == math.inf
    band = fh.peak_gain("(s+10)/(s+1)", (1.0, 3.0))
    assert band.omega == 1.0
    assert band.gain_db == pytest.approx(20 * math.log10(abs((1j + 10) / (1j + 1))), abs=1e-12)
    with pytest.raises(fh.ModelError, match="omega_low < omega_high"):
        fh.peak_gain("1/(s+1)", (3.0, 1.0))


def test_closed_loop_peak_of_a_delayed_loop_is_a_dense_maximum():
    L = fh.tf("2*exp(-0.3*s)/(s+1)")
    w = np.linspace(1e-6, 60.0, 2_000_000)
    lv = L.freqresp(w)
    s_ref = 20 * math.log10(float(np.max(np.abs(1 / (1 + lv)))))
    assert fh.closed_loop_peak(L, "S", (0.0, math.inf)).gain_db == pytest.approx(s_ref, abs=1e-6)
