"""The pieces of :mod:`frachybrid.frequency.margins` that the margins rest on, each against an
independent statement of what it must do: the vectorised Illinois root finder (roots, iteration
count, never leaving a bracket), the frequency grid (its span, density, refinement and delay
steps, the user's grid), and the decade extension towards crossovers near 0 and infinity.
Found by mutation testing (issue 26): these held the margins right without a test of their own.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.frequency.margins import (
    MAX_DELAY_STEPS,
    _bracketed_roots,
    _grid,
    _reach_end_crossings,
    gain_crossovers,
    margins,
)
from frachybrid.frequency.response import default_omega, phase_steps

ROOTS = np.array([math.sqrt(2.0), 3.0, -0.7, 1e-3, 5.5])
A = np.array([0.0, 1.0, -2.0, -1.0, 4.0])
B = np.array([2.0, 10.0, 0.0, 1.0, 6.0])


def _recording(roots: np.ndarray):
    """``f(x, sel)``: a cubic for even brackets, an exponential for odd ones, each with its own
    root; the calls are recorded."""
    calls: list[tuple[np.ndarray, np.ndarray]] = []

    def f(x: np.ndarray, sel: np.ndarray) -> np.ndarray:
        calls.append((np.array(x, dtype=float), np.array(sel)))
        r = roots[sel]
        return np.where(sel % 2 == 0, x**3 - r**3, np.exp(x) - np.exp(r))

    return f, calls


def test_bracketed_roots_are_exact_superlinear_and_stay_in_their_brackets():
    f, calls = _recording(ROOTS)
    out = _bracketed_roots(f, A, B)
    assert np.all(np.abs(out - ROOTS) <= 2e-14 * (1 + np.abs(ROOTS)))
    per_bracket = np.zeros(ROOTS.size, dtype=int)
    lo, hi = np.minimum(A, B), np.maximum(A, B)
    for x, sel in calls:
        assert np.all((x >= lo[sel]) & (x <= hi[sel]))  # never leaves its bracket
        np.add.at(per_bracket, sel, 1)
    # Illinois is superlinear: at most 20 evaluations per bracket here, where bisection to the same
    # width needs 47-50 and plain regula falsi stalls on the convex cubic
    assert per_bracket.max() <= 20, per_bracket
    assert calls[0][1].tolist() == list(range(ROOTS.size))  # the ends first, all together


def test_bracketed_roots_on_integer_and_reversed_brackets():
    f, _ = _recording(ROOTS[:2])
    out = _bracketed_roots(f, np.array([2, 10]), np.array([0, 1]))  # ints, a > b
    np.testing.assert_allclose(out, ROOTS[:2], rtol=2e-14)
    assert out.dtype == float


@pytest.mark.parametrize(
    ("fa", "fb", "expected"),
    [
        (0.0, 1.0, "a"),  # an end on the level is the root
        (-1.0, 0.0, "b"),
        (0.0, 0.0, "a"),
        (5e-13, 1e-13, "b"),  # no sign change, an end on the level to round-off: the nearer end
        (1e-13, 1e-13, "a"),  # a tie goes to a
        (-3e-13, -5e-13, "a"),
        (0.5, 0.5, "none"),  # no sign change (product 0.25 < 1): no root
        (2.0, 3.0, "none"),
        (1e-6, 2e-6, "none"),  # near the level, but not to round-off
    ],
)
def test_bracket_ends_on_or_off_the_level(fa, fb, expected):
    a, b = np.array([1.0]), np.array([2.0])

    def f(x, sel):
        return np.where(x == 1.0, fa, np.where(x == 2.0, fb, np.nan))

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = _bracketed_roots(f, a, b)
    want = {"a": 1.0, "b": 2.0, "none": math.nan}[expected]
    np.testing.assert_array_equal(out, [want])


def test_bracketed_roots_of_no_bracket():
    assert _bracketed_roots(lambda x, s: x, np.array([]), np.array([])).shape == (0,)


def test_a_root_far_from_zero_converges_by_its_relative_width():
    """The stopping width is ``xtol (1 + |x|)``: a root at x = 300 ends in a few steps."""
    f, calls = _recording(np.array([300.0, 0.0]))
    out = _bracketed_roots(f, np.array([250.0]), np.array([400.0]))
    assert abs(out[0] - 300.0) <= 1e-14 * 301
    assert len(calls) <= 20


# ----------------------------------------------------------------------------- the grid
def _default(L: fh.FractionalTransferFunction) -> np.ndarray:
    base = default_omega(L, 16)
    n = int(200 * math.log10(base[-1] / base[0] * 1e4)) + 1
    return np.geomspace(base[0] * 1e-2, base[-1] * 1e2, n)


@pytest.mark.parametrize("model", ["2/(s+1)", "5/(s^0.5*(s+3))", "(s+10)/(s^1.5+2*s+1)"])
def test_default_grid_spans_the_corners_at_200_points_per_decade(model):
    L = fh.tf(model)
    w = _grid(L, None)
    np.testing.assert_array_equal(w, _default(L))  # smooth phase: nothing inserted
    assert default_omega(L, 16).size == 16


def test_grid_refines_a_sharp_resonance_to_phase_steps_of_0_2_rad():
    L = fh.tf("1/(s^2+2e-5*s+1)")  # zeta = 1e-5: the phase turns by pi within ~2e-5 rad/s
    w = _grid(L, None)
    coarse = _default(L)
    assert phase_steps(L.freqresp(coarse)).max() > 0.2
    assert phase_steps(L.freqresp(w)).max() <= 0.2
    assert set(coarse) <= set(w)  # only points inserted, each the geometric mean of two neighbours
    new = np.setdiff1d(w, coarse)
    assert new.size > 0


@pytest.mark.parametrize(("gain", "top_rule"), [(1e-3, "gain"), (50.0, "steps"), (1e-9, "none kept")])
def test_delay_grid_has_linear_steps_of_0_2_over_theta_up_to_its_top(gain, top_rule):
    theta = 2.0
    L = fh.tf(f"{gain}/(s+1)") * fh.tf(f"exp(-{theta}*s)")
    base = _default(L)
    mag = np.abs(L.freqresp(base))
    keep = np.nonzero(mag >= 1e-6)[0]
    top = base[min(keep[-1] + 1, base.size - 1)] if keep.size else base[-1]
    top = min(top, base[0] + MAX_DELAY_STEPS * 0.2 / theta)
    expected_rule = (
        "none kept" if not keep.size else ("steps" if top == base[0] + MAX_DELAY_STEPS * 0.1 else "gain")
    )
    assert expected_rule == top_rule
    w = _grid(L, None)
    lin = np.arange(base[0], top, 0.2 / theta)
    assert np.isin(lin, w).all()
    assert np.isin(base[base <= top], w).all()
    assert w[-1] == max(base[base <= top].max(), lin[-1])
    assert np.diff(w).max() <= 0.2 / theta * (1 + 1e-12)


def test_a_users_grid_is_used_as_given_and_checked():
    L = fh.tf("2/(s+1)")
    w = np.array([0.5, 3.0])
    np.testing.assert_array_equal(_grid(L, w), w)  # two points are a grid
    for bad in ([1.0], [1.0, 1.0, 2.0], [2.0, 1.0], [0.0, 1.0, 2.0], [-1.0, 1.0], [[1.0, 2.0], [3.0, 4.0]]):
        with pytest.raises(fh.ModelError, match="omega"):
            _grid(L, bad)
    with pytest.raises(fh.ModelError, match="omega"):
        _grid(L, [1.0, float("nan")])


def test_gain_crossovers_search_the_users_grid_only():
    L = fh.tf("2/(s+1)")  # crosses at sqrt(3)
    np.testing.assert_allclose(gain_crossovers(L), [math.sqrt(3.0)], rtol=1e-13)
    np.testing.assert_allclose(gain_crossovers(L, [0.1, 1.0, 10.0]), [math.sqrt(3.0)], rtol=1e-13)
    assert gain_crossovers(L, [10.0, 100.0]).size == 0
    m = margins(L, [10.0, 100.0])
    assert math.isnan(m.gain_crossover)
    assert m.phase_margin == math.inf


def test_a_loop_that_vanishes_on_the_grid_warns_nothing():
    """|L| = 0 at a grid point (a zero on the jω axis at 1 rad/s): log|L| = -inf, no warning."""
    L = fh.tf("10*(s^2+1)/(s+1)^3")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wc = gain_crossovers(L, [0.1, 1.0, 100.0])
    for x in wc:
        assert abs(abs(complex(L.freqresp(np.array([x]))[0])) - 1.0) < 1e-12


def test_crossings_in_the_last_interval_of_a_users_grid():
    """A gain and a phase crossover between the last two grid points (the phase-crossover target
    and bracket use the interval's own two ends)."""
    L = fh.tf("8/(s+1)^3")  # phase crossover at sqrt(3), gain crossover at sqrt(3)
    grid = [0.01, 0.1, 1.0, 10.0]
    m = margins(L, grid)
    ref = margins(L)
    assert m.phase_crossover == pytest.approx(math.sqrt(3.0), rel=1e-12)
    assert m.gain_margin == pytest.approx(ref.gain_margin, abs=1e-9)
    assert m.gain_crossover == pytest.approx(ref.gain_crossover, rel=1e-12)
    assert m.phase_margin == pytest.approx(ref.phase_margin, abs=1e-9)


def test_the_reported_phase_margin_is_the_smallest_in_magnitude():
    """Two gain crossovers: the reported one is the one with the smaller |PM|, not the first."""
    L2 = fh.tf("0.3/(s*(s^2+0.02*s+1))")  # crosses at 0.339 (PM 89.6), 0.787 (87.6), 1.125 (-85.2)
    m2 = margins(L2)
    assert len(m2.gain_crossovers) == 3
    best = min(m2.gain_crossovers, key=lambda t: abs(t[1]))
    assert (m2.gain_crossover, m2.phase_margin) == best
    assert best != m2.gain_crossovers[0]


# ----------------------------------------------------------------------------- decade extension
def _extended_below(L, w):
    """The decades a crossover near ω = 0 needs, built independently: whole decades below w[0]
    until |L| lies on the side of 1 of |L(0)|, 40 points per decade."""
    lo = abs(complex(L.freqresp(np.array([1e-300]))[0]))
    x, below = w[0], []
    while (abs(complex(L.freqresp(np.array([x]))[0])) > 1.0) != (lo > 1.0):
        x /= 10.0
        below.append(x)
    if not below:
        return w
    return np.concatenate([np.geomspace(below[-1], w[0], 40 * len(below) + 1)[:-1], w])


@pytest.mark.parametrize("eps", [2e-6, 3e-9, -1e-6])
def test_crossovers_near_zero_frequency_extend_the_grid_by_decades(eps):
    L = fh.tf(f"{1 + eps}/(s+1)^2")  # |L| = (1+eps)/(1+omega^2) = 1 at sqrt(eps) when eps > 0
    w = np.geomspace(0.1, 100.0, 31)
    got = _reach_end_crossings(L, w)
    np.testing.assert_array_equal(got, _extended_below(L, w))
    if eps > 0:
        assert got.size > w.size
        wc = math.sqrt(eps)
        assert got[0] < wc < got[40]
        np.testing.assert_allclose(gain_crossovers(L), [wc], rtol=1e-6)
    else:
        assert got.size == w.size  # |L| < 1 already, on the side of |L(0)| < 1


def test_a_limit_of_exactly_one_extends_nothing():
    w = np.geomspace(0.1, 100.0, 31)
    np.testing.assert_array_equal(_reach_end_crossings(fh.tf("1/(s+1)^2"), w), w)
    np.testing.assert_array_equal(
        _reach_end_crossings(fh.tf("(s+2)/(s+1)"), np.geomspace(10, 100, 5)), np.geomspace(10, 100, 5)
    )


def test_crossovers_near_infinity_extend_a_biproper_loop_upwards():
    k = 1 + 1e-8
    L = fh.tf(f"{k!r}*(s+0.5)/(s+1)")  # |L| -> k > 1 from below: crosses 1 near omega = 6e3
    w = np.geomspace(0.1, 100.0, 31)
    got = _reach_end_crossings(L, w)
    x, above = w[-1], []
    while abs(complex(L.freqresp(np.array([x]))[0])) <= 1.0:
        x *= 10.0
        above.append(x)
    expected = np.concatenate([w, np.geomspace(w[-1], above[-1], 40 * len(above) + 1)[1:]])
    np.testing.assert_array_equal(got, expected)
    (found,) = gain_crossovers(L)  # |L|² = k²(ω²+1/4)/(ω²+1) = 1
    assert found == pytest.approx(math.sqrt((1 - k**2 / 4) / (k**2 - 1)), rel=1e-6)
    assert found > w[-1]
    delayed = L * fh.tf("exp(-0.1*s)")  # a delay: no limit at infinity, nothing added above
    np.testing.assert_array_equal(_reach_end_crossings(delayed, w), w)


def test_the_loop_is_named_in_errors():
    for call in (lambda: margins(object()), lambda: gain_crossovers(object())):
        with pytest.raises(fh.ModelError, match=r"^L: expected"):
            call()


def test_an_end_exactly_at_the_round_off_level_is_not_on_it():
    """``|f| < 1e-12`` is on the level; an end at exactly 1e-12 (same sign, no change) is not."""

    def f(x, sel):
        return np.where(x == 1.0, 1e-12, 3e-12)

    assert np.isnan(_bracketed_roots(f, np.array([1.0]), np.array([2.0]))[0])
