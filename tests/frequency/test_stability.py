from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid import tf


@pytest.mark.parametrize(
    ("text", "verdict"),
    [
        ("1/(s^1.5+1)", "stable"),
        ("1/(s^2.5+1)", "unstable"),
        ("1/s", "marginal"),
        ("1/(s^0.71*(s+0.1746))", "marginal"),
        ("1/(s^2+1)", "marginal"),
        ("1/(s-1)", "unstable"),
        ("1/(s^0.5+1)", "stable"),
        ("1/(s^0.5-1)", "unstable"),
        ("1/(s^2+0.01*s+1)", "stable"),
        ("1/(s*(s-1))", "unstable"),
        ("5", "stable"),
    ],
)
@pytest.mark.parametrize("method", ["matignon", "argument"])
def test_verdicts(text, verdict, method):
    rep = tf(text).is_stable(method=method)
    assert rep.verdict == verdict, rep.reason
    assert bool(rep) == (verdict == "stable")


def test_non_commensurate_uses_argument_principle():
    rep = tf("1/(s^1.4142135623+2*s^0.5+1)").is_stable()
    assert rep.method == "argument"
    with pytest.raises(fh.ModelError):
        tf("1/(s^1.4142135623+1)").is_stable(method="matignon")


def test_unknown_method():
    with pytest.raises(fh.ModelError, match="method"):
        tf("1/(s+1)").is_stable(method="nope")


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.floats(-3, 3).filter(lambda c: abs(c) > 0.05), min_size=2, max_size=5),
    st.sampled_from([0.25, 0.5, 0.75, 1.0]),
)
def test_matignon_and_argument_principle_agree(coefs, q):
    terms = [(c, q * k) for k, c in enumerate(reversed(coefs))]
    g = fh.FractionalTransferFunction(((1.0, 0.0),), terms)
    a = g.is_stable(method="matignon")
    b = g.is_stable(method="argument")
    if a.verdict != "marginal" and b.verdict != "marginal":
        assert a.verdict == b.verdict
        assert a.unstable_count == b.unstable_count


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3, 3).filter(lambda c: abs(c) > 0.05), min_size=2, max_size=6))
def test_integer_order_matches_numpy_roots(coefs):
    g = fh.FractionalTransferFunction(((1.0, 0.0),), [(c, float(k)) for k, c in enumerate(reversed(coefs))])
    roots = np.roots(coefs)
    if np.min(np.abs(roots.real)) < 1e-6:
        return
    expected = "stable" if np.all(roots.real < 0) else "unstable"
    assert g.is_stable(method="argument").verdict == expected
    assert g.is_stable(method="matignon").verdict == expected


@pytest.mark.parametrize(
    ("K", "verdict"),
    [
        (fh.fpi(1.0, 1.0, 1e-4), "stable"),
        (fh.fpi(0.0, 1e-12, 1e-4), "stable"),
        # a gain of 1.8e19 puts the crossover at 7e12 rad/s, where the plant's phase is -180° + 2.6e-10
        # rad and the integrator's -1.6e-4 rad: two closed-loop poles in Re s > 0
        (fh.fpi(1.0, 2.0**64, 1e-4), "unstable"),
        (fh.fpi(1e290, 1e290, 1e-4), "unstable"),  # the same at a gain of 3e296 (coefficients 1..3e296)
        (fh.fpi(1e290, 1e290, 1.0), "stable"),  # a PI: the plant's -180° + 1810/ω is never crossed
    ],
)
def test_orders_of_1e_4_and_extreme_coefficients(K, verdict):
    """Orders differing by 1e-4 put the characteristic roots' bounds at moduli like 0.75^(1e4):
    they are formed from logarithms and clamped to float64's range (an FPI of order 1e-4 raised
    ZeroDivisionError); coefficients of 3e306 are normalised before tracking."""
    G = fh.tf("3e6/(s^2+1810*s+1e6)")
    assert fh.closed_loop_stability(K * G).verdict == verdict


def test_coefficients_beyond_float64_are_refused_with_the_reason():
    G = fh.tf("3e6/(s^2+1810*s+1e6)")
    with pytest.raises(fh.ModelError, match="span more than 300 decades"):
        fh.closed_loop_stability(fh.fpi(1e30, 1e-320, 1e-4) * G)


@given(st.lists(st.floats(-10, 10, allow_nan=False).filter(lambda x: abs(x) > 1e-3), min_size=2, max_size=9))
@settings(max_examples=300, deadline=None)
def test_routh_counts_equal_the_roots(coeffs):
    """Routh's exact count of the roots in Re s > 0 equals numpy's roots' wherever those are clear
    of the axis (Routh declines, None, only on a zero pivot)."""
    from frachybrid.frequency.stability import routh_unstable

    r = np.roots(coeffs)
    if np.any(np.abs(r.real) < 1e-6 * np.maximum(1.0, np.abs(r))):
        return
    got = routh_unstable(np.array(coeffs))
    assert got is None or got == int(np.sum(r.real > 0))


def test_delayed_loops_on_the_boundary_are_marginal():
    """``(s+1)/(s+2) e^{-s}``: ``|L(j∞)| = 1``, a chain of closed-loop zeros approaches the axis;
    ``-e^{-s}/(s+1)``: ``1 + L`` vanishes at ``s = 0``."""
    neutral = fh.closed_loop_stability(fh.tf("(s+1)/(s+2)*exp(-s)"))
    assert neutral.verdict == "marginal"
    assert neutral.reason == "neutral type with |L(j∞)| = 1: a chain of zeros approaches the imaginary axis"
    origin = fh.closed_loop_stability(fh.tf("-1/(s+1)*exp(-s)"))
    assert origin.verdict == "marginal"
    assert origin.reason == "a zero of den + num e^{-sτ} on or very near the imaginary axis"
    assert fh.closed_loop_stability(fh.tf("0.5/(s+1)*exp(-s)")).verdict == "stable"


def _integrator_delay_zeros(k):
    """``1 + k e^{-s}/s``: zeros cross the axis at ``s = ±jk`` when ``k = π/2 + 2πn``, one pair
    each: ``Z = 2 #{n >= 0 : π/2 + 2πn < k}``."""
    import math

    if k <= math.pi / 2:
        return 0
    return 2 * (math.floor((k - math.pi / 2) / (2 * math.pi)) + 1)


@pytest.mark.parametrize("k", [0.5, 1.5, 1.6, 3.0, 7.8, 7.9, 14.0, 14.2])
def test_delayed_integrator_loop_counts_its_right_half_plane_zeros(k):
    r = fh.closed_loop_stability(fh.tf(f"{k!r}/s*exp(-s)"))
    z = _integrator_delay_zeros(k)
    assert r.closed_loop_unstable == z
    assert r.verdict == ("stable" if z == 0 else "unstable")
    assert r.open_loop_unstable == 0
    assert r.method == "argument"


@pytest.mark.parametrize(("k", "z"), [(2.2, 0), (2.3, 2), (-0.9, 0), (-1.1, 1)])
def test_delayed_first_order_loop_on_either_side_of_its_critical_gains(k, z):
    """``k e^{-s}/(s+1)``: the phase reaches -π where ``ω + atan ω = π`` (ω = 2.0288), so the
    positive critical gain is ``√(1 + ω²)`` = 2.2618; a negative gain below -1 puts a real zero in
    the right half-plane (``1 + k = 0`` at ``s = 0``)."""
    r = fh.closed_loop_stability(fh.tf(f"({k!r})/(s+1)*exp(-s)"))
    assert r.closed_loop_unstable == z
    assert r.verdict == ("stable" if z == 0 else "unstable")


@pytest.mark.parametrize(
    ("c", "verdict", "z"), [(0.5, "stable", 0), (-0.5, "stable", 0), (2.0, "unstable", -1)]
)
def test_a_delayed_gain_loop_is_a_neutral_chain(c, verdict, z):
    """``1 + c e^{-s} = 0`` where ``e^{-s} = -1/c``: every zero has ``Re s = ln|c|``, all in the left
    half-plane for ``|c| < 1`` and infinitely many in the right for ``|c| > 1`` (reported Z = -1)."""
    r = fh.closed_loop_stability(fh.tf(f"({c!r})*exp(-s)"))
    assert r.verdict == verdict
    assert r.closed_loop_unstable == z
