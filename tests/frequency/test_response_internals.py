"""The frequency grid, phase steps and unwrapped phase of :mod:`frachybrid.frequency.response`,
each against an independent statement (issue 26's mutation pass: the Bode phase's branch, the
grid's corners and clipping and the wrapped phase steps had no test of their own)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.frequency.response import OMEGA_DECADES, default_omega, phase_steps, unwrapped_phase


@pytest.mark.parametrize(
    ("model", "lo", "hi"),
    [
        # corners 10^((log c2 - log c1)/(q1 - q2)) of neighbouring terms, numerator and denominator
        ("(s^0.5+10)/(s^2+3*s+100)", math.log10(3.0), 2.0),
        ("1/(s+1)", 0.0, 0.0),
        ("1/s^0.5", 0.0, 0.0),  # no corner: 3 decades either side of 1 rad/s
        ("(2*s+1)/(s^1.5+4)", -math.log10(2.0), math.log10(4.0) / 1.5),
        ("1/(1e-200*s+1)", 200.0, 200.0),  # far, but inside 10^±(290 - 3) for first order
        ("1/(1e-300*s^10+1)", 27.0, 27.0),  # clipped: s^10 overflows beyond 10^30
        ("1/(1e-40*s^2+1)", 20.0, 20.0),
        ("1/(1e40*s^2+1)", -20.0, -20.0),
        ("1/(1e-300*s^2+1)", 147.0, 147.0),  # corner at 10^150 clipped to 300/2 - 3
    ],
)
def test_default_grid_covers_the_corners_by_three_decades(model, lo, hi):
    G = fh.tf(model)
    w = default_omega(G, 7)
    np.testing.assert_allclose(np.log10(w), np.linspace(lo - 3, hi + 3, 7), rtol=0, atol=1e-12)
    assert default_omega(G).size == 1000
    np.testing.assert_array_equal(fh.bode(G).omega, default_omega(G))  # bode's default grid


def test_the_grid_edge_depends_on_the_highest_order():
    q_max, edge = 1.0, min(OMEGA_DECADES, 300.0) - 3
    assert edge == 287
    w = default_omega(fh.tf("1/(1e-295*s+1)"), 3)  # corner 10^295: clipped to 10^287
    np.testing.assert_allclose(np.log10(w), [edge - 3, edge, edge + 3], atol=1e-12)
    assert q_max == 1.0


def test_phase_steps_wrap_to_zero_pi_and_skip_undefined_points():
    a = np.array([0.0, 3.0, -3.0, -2.9, 0.5])
    v = 2.0 * np.exp(1j * a)
    expected = [3.0, 2 * math.pi - 6.0, 0.1, 2 * math.pi - 3.4]
    np.testing.assert_allclose(phase_steps(v), expected, rtol=0, atol=1e-12)
    bad = np.array([1.0, 0.0, 1j, np.inf, -1.0, np.nan, 1j, -1.0 + 0j], dtype=complex)
    steps = phase_steps(bad)
    assert steps.dtype == float
    np.testing.assert_array_equal(steps, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2])
    np.testing.assert_array_equal(phase_steps(np.array([-1.0, -1.0j])), [math.pi / 2])


@pytest.mark.parametrize(
    ("model", "omega", "phase"),
    [
        ("1/(s+1)", [0.5, 1.0, 4.0], lambda w: -np.arctan(w)),
        ("-2/(s+1)", [0.5, 1.0, 4.0], lambda w: math.pi - np.arctan(w)),
        ("1/s^0.5", [0.1, 10.0], lambda w: -np.pi / 4 + 0 * w),
        ("s^1.5/(s+3)", [0.2, 2.0, 20.0], lambda w: 0.75 * np.pi - np.arctan(w / 3)),
        ("1/s^3", [1.0, 2.0], lambda w: -1.5 * np.pi + 0 * w),  # -270°, not +90°
        ("-1/s^2", [1.0, 2.0], lambda w: 0.0 * w),  # 180° - 180°
        ("(s+1)^4/s^2", [0.01, 0.1], lambda w: -np.pi + 4 * np.arctan(w)),
    ],
)
def test_unwrapped_phase_follows_the_low_frequency_asymptote(model, omega, phase):
    G = fh.tf(model)
    w = np.asarray(omega)
    np.testing.assert_allclose(unwrapped_phase(G, w), phase(w), rtol=0, atol=1e-12)
    np.testing.assert_allclose(fh.bode(G, w).phase_deg, np.degrees(phase(w)), rtol=0, atol=1e-10)


def test_a_delays_phase_is_anchored_at_the_first_grid_point():
    """exp(-2s)/(s+1) from 5 rad/s on: -atan(ω) - 2ω, about -11.4 rad at the first point."""
    G = fh.tf("exp(-2*s)/(s+1)")
    w = np.array([5.0, 5.05, 5.1])
    np.testing.assert_allclose(unwrapped_phase(G, w), -np.arctan(w) - 2 * w, rtol=0, atol=1e-12)


def test_bode_of_a_response_that_vanishes_on_the_grid_warns_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b = fh.bode("s^2+1", [0.5, 1.0, 2.0])
    assert b.magnitude_db[1] == -math.inf


def test_plot_passes_its_options_on():
    pytest.importorskip("matplotlib")
    b = fh.bode("1/(s+1)", [0.1, 1.0, 10.0])
    fig = b.plot(label="first order")
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["first order"]
    n = fh.nyquist("1/(s+1)", [0.1, 1.0, 10.0])
    fig = n.plot(label="lag", unit_circle=False, markers=False)
    assert "lag" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
