"""Closed-loop stability of delayed loops, step by step (issue 26's mutation pass): the verdicts
decided by the leading terms, the band tracked along the axis, its grid, the argument
refinement, the counts, names in errors and the Nyquist sentence."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.frequency.peaks import peak_gain
from frachybrid.frequency.stability import (
    MAX_DELAY_POINTS,
    _axis_grid,
    _delay_type,
    _quasi,
    _refined_arg,
    _tracked_band,
)
from frachybrid.models.stability import root_scale


def _terms(model: str):
    g = fh.tf(model)
    return g.num, g.den


@pytest.mark.parametrize(
    ("model", "expected"),
    [
        ("(s^2+1)/(s+1)", (-1, "unstable")),  # advanced
        ("(2*s+1)/(s+1)", (-1, "unstable")),  # neutral, |L(j∞)| = 2 > 1
        ("(s+2)/(s+1)", (0, "marginal")),  # |L(j∞)| = 1
        ("(2*s+1)/(4*s+1)", None),  # |L(j∞)| = 1/2 (not 2 * 4): counted
        ("1/(s+1)", None),  # retarded: counted
    ],
)
def test_verdicts_from_the_leading_terms(model, expected):
    num, den = _terms(model)
    c_inf = abs(num[0][0] / den[0][0]) if num[0][1] == den[0][1] else 0.0
    got = _delay_type(num, den, c_inf)
    assert (got[:2] if got else None) == expected


@pytest.mark.parametrize(
    ("model", "verdict", "z", "p", "n"),
    [
        ("exp(-s)*(2*s+1)/(4*s+1)", "stable", 0, 0, 0),
        ("exp(-s)*(s+2)/(s+1)", "marginal", 0, 0, 0),  # neutral chain on the axis
        ("-exp(-s)/(s+1)", "marginal", 0, 0, 0),  # D(0) = 0
        ("exp(-s)*2*(s+1)/(s-1)", "unstable", -1, 1, -1),  # infinitely many: N reported as -1
        ("1/(s+1)", "stable", 0, 0, 0),  # no delay: the characteristic polynomial
        ("3/(s+1)", "stable", 0, 0, 0),
        ("-3*exp(-s)/(s+2)", "unstable", 1, 0, 1),
        ("2/(s-1)", "stable", 0, 1, -1),
    ],
)
def test_counts_and_encirclements(model, verdict, z, p, n):
    r = fh.closed_loop_stability(model)
    assert (r.verdict, r.closed_loop_unstable, r.open_loop_unstable, r.encirclements) == (verdict, z, p, n)
    assert r.method == ("argument" if "exp" in model else "characteristic")


def test_delays_of_controller_and_plant_add_up():
    """k e^{-s}/s is unstable for k > π/2; split between controller and plant, the delays add."""
    split = fh.closed_loop_stability(fh.tf("2*exp(-0.5*s)"), fh.tf("exp(-0.5*s)/s"))
    whole = fh.closed_loop_stability("2*exp(-s)/s")
    assert split == whole
    assert (split.verdict, split.closed_loop_unstable) == ("unstable", 2)
    assert fh.closed_loop_stability(fh.tf("exp(-0.3*s)"), fh.tf("1.2*exp(-0.2*s)/s")).is_stable


def test_models_are_named_in_errors():
    for call, name in (
        (lambda: fh.closed_loop_stability(object()), "L"),
        (lambda: fh.closed_loop_stability(object(), "1/s"), "controller"),
        (lambda: fh.closed_loop_stability("1", object()), "plant"),
    ):
        with pytest.raises(fh.ModelError, match=f"^{name}: "):
            call()


def test_explain_reads_each_verdict():
    assert fh.closed_loop_stability("1/(s+1)").explain() == (
        "0 closed-loop pole(s) in Re s > 0 (Z = N + P = 0 + 0): the Nyquist curve of L does not "
        "encircle -1, where a stable loop's does not encircle it"
    )
    marginal = fh.closed_loop_stability("exp(-s)*(s+2)/(s+1)")
    assert marginal.explain().startswith("a closed-loop pole lies on the imaginary axis (neutral type")
    infinite = fh.closed_loop_stability("exp(-s)*2*(s+1)/(s-1)")
    assert infinite.explain().startswith("infinitely many closed-loop poles in Re s > 0 (neutral type")
    cw = fh.closed_loop_stability("-3*exp(-s)/(s+2)").explain()
    assert "encircles -1 1 time(s) clockwise" in cw
    ccw = fh.closed_loop_stability("2/(s-1)").explain()
    assert "encircles -1 1 time(s) counter-clockwise" in ccw
    assert "a stable loop's encircles it 1 time(s) counter-clockwise" in ccw


@pytest.mark.parametrize(
    ("model", "rho"), [("3/(s+1)", 0.5), ("40*(s+0.01)/((s+1)*(s+2))", 0.5), ("0.6*(s+3)/(s+1)", 0.8)]
)
def test_the_tracked_band_ends_where_the_gain_stays_below_rho(model, rho):
    num, den = _terms(model)
    bottom, top = _tracked_band(num, den, rho)
    lo = min(root_scale(den)[0], root_scale(num)[0] if len(num) > 1 else math.inf)
    hi = max(root_scale(den)[1], root_scale(num)[1] if len(num) > 1 else 0.0)
    assert bottom == lo * 1e-6
    g = fh.tf(model)
    assert peak_gain(g, (top, math.inf)).gain_db < 20 * math.log10(rho)
    # the first point past the last with |L| >= rho, on the 60-per-decade grid (refined)
    from frachybrid.frequency.peaks import _refined

    grid, values = _refined(
        g.freqresp, np.geomspace(bottom, hi * 1e6, int(60 * math.log10(hi * 1e12 / lo)) + 1)
    )
    last = np.nonzero(np.abs(values) >= rho)[0][-1]
    assert top == grid[last + 1]


def test_a_gain_below_rho_everywhere_tracks_one_decade():
    num, den = _terms("0.1/(s+1)")
    bottom, top = _tracked_band(num, den, 0.5)
    assert top == bottom * 10


@pytest.mark.parametrize(("bottom", "top", "tau"), [(1e-6, 50.0, 1.0), (1e-3, 2.0, 0.05), (0.5, 400.0, 3.0)])
def test_the_axis_grid_is_geometric_and_linear(bottom, top, tau):
    w = _axis_grid(bottom, top, tau)
    geo = np.geomspace(bottom, top, max(8, int(60 * math.log10(top / bottom)) + 1))
    lin = np.linspace(bottom, top, math.ceil((top - bottom) * tau / 0.2) + 1)
    np.testing.assert_array_equal(w, np.union1d(geo, lin))
    assert np.diff(w).max() <= 0.2 / tau * (1 + 1e-12)


def test_the_axis_grid_has_a_budget():
    tau = 1.0
    top = 1e-6 + 0.2 * MAX_DELAY_POINTS / tau
    assert _axis_grid(1e-6, top * (1 - 1e-12), tau).size >= MAX_DELAY_POINTS  # at the budget: allowed
    with pytest.raises(fh.ModelError, match="MAX_DELAY_POINTS"):
        _axis_grid(1e-6, top * 1.001, tau)


def test_the_argument_is_refined_to_steps_of_0_2_rad():
    num, den = _terms("5/((s+1)*(s^2+0.01*s+1))")
    d_of = _quasi(num, den, 0.7)
    coarse = np.geomspace(0.01, 100.0, 40)
    w, v = _refined_arg(d_of, coarse)
    np.testing.assert_array_equal(v, d_of(w))
    assert np.all(np.diff(w) > 0)
    assert np.isin(coarse, w).all()
    assert np.abs(np.angle(v[1:] / v[:-1])).max() <= 0.2
    assert np.abs(np.angle(d_of(coarse)[1:] / d_of(coarse)[:-1])).max() > 0.2
    x = np.array([0.3, 2.0])
    expected = np.polyval([1, 0.01, 1], 1j * x) * (1j * x + 1) + 5 * np.exp(-0.7j * x)
    np.testing.assert_allclose(d_of(x), expected, rtol=1e-14)
