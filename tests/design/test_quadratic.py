from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid.design.quadratic import characteristic_polynomial, quadratic_stability

VEHICLE = ["4.39/(s+0.1746)", "4.45/(s+0.445)"]


def test_vehicle_paper_pid_matches_printed_value():
    """Paper Example 1, PID: printed max phase difference 10.57 deg; computed independently here."""
    kp, ki, kd = 0.1, 0.11, 0.223
    w = np.geomspace(1e-4, 1e4, 200001)
    s = 1j * w

    def c(k, p):  # s(s+p) + k (kd s^2 + kp s + ki)
        return s * (s + p) + k * (kd * s**2 + kp * s + ki)

    ref = np.max(
        np.abs(np.degrees(np.unwrap(np.angle(c(4.39, 0.1746))) - np.unwrap(np.angle(c(4.45, 0.445)))))
    )
    rep = quadratic_stability(VEHICLE, fh.pid(kp, ki, kd))
    assert rep.max_phase_difference == pytest.approx(ref, abs=1e-6)
    assert rep.max_phase_difference == pytest.approx(10.57, abs=0.02)
    assert rep.is_quadratically_stable


def test_vehicle_paper_fpi_exact_value():
    """Paper Example 1, FPI: computed 7.52 deg with the exact fractional c_i (paper prints 27.35)."""
    kp, ki, lam = 0.15, 0.07, 0.71
    w = np.geomspace(1e-5, 1e5, 400001)
    s = 1j * w

    def c(k, p):  # s^lam (s+p) + k (kp s^lam + ki), principal branch
        sl = w**lam * np.exp(1j * lam * np.pi / 2)
        return sl * (s + p) + k * (kp * sl + ki)

    ref = np.max(
        np.abs(np.degrees(np.unwrap(np.angle(c(4.39, 0.1746))) - np.unwrap(np.angle(c(4.45, 0.445)))))
    )
    rep = quadratic_stability(VEHICLE, fh.fpi(kp, ki, lam))
    assert rep.max_phase_difference == pytest.approx(ref, abs=1e-6)
    assert rep.is_quadratically_stable


def test_limits_are_analytic():
    rep = quadratic_stability(VEHICLE, fh.fpi(0.15, 0.07, 0.71))
    p = rep.pairs[0]
    assert p.limit_low_deg == 0.0  # both c_i -> positive constants
    assert p.limit_high_deg == 0.0  # both -> s^1.71


def _companion(c):
    c = np.asarray(c, float) / c[0]
    n = len(c) - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1] = -c[:0:-1]
    return A


def _shorten_narendra(A1, A2):
    """CQLF exists for stable 2x2 A1, A2 iff A1A2 and A1 A2^-1 have no negative real eigenvalue."""
    for M in (A1 @ A2, A1 @ np.linalg.inv(A2)):
        ev = np.linalg.eigvals(M)
        if np.any((np.abs(ev.imag) < 1e-12) & (ev.real < 0)):
            return False
    return True


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.1, 10),
    st.floats(0.01, 3),
    st.floats(0.1, 10),
    st.floats(0.01, 3),
    st.floats(0.01, 5),
    st.floats(0.01, 5),
)
def test_agrees_with_shorten_narendra_for_second_order_pairs(k1, p1, k2, p2, kp, ki):
    """PI on first-order plants: second-order companion closed loops, exact CQLF test."""
    K = fh.pid(kp, ki)
    G1, G2 = fh.tf(f"{k1}/(s+{p1})"), fh.tf(f"{k2}/(s+{p2})")
    rep = quadratic_stability([G1, G2], K)
    c1 = [1.0, p1 + k1 * kp, k1 * ki]
    c2 = [1.0, p2 + k2 * kp, k2 * ki]
    expected = _shorten_narendra(_companion(c1), _companion(c2))
    if abs(rep.max_phase_difference - 90.0) > 1e-3:
        assert rep.is_quadratically_stable == expected


def test_characteristic_polynomial_terms():
    c = characteristic_polynomial(fh.pid(0.1, 0.11, 0.223), "4.39/(s+0.1746)")
    assert {q: v for v, q in c} == pytest.approx(
        {2.0: 1 + 4.39 * 0.223, 1.0: 0.1746 + 0.439, 0.0: 4.39 * 0.11}
    )


def test_return_difference_form_differs():
    K = fh.fpi(0.15, 0.07, 0.71)
    a = quadratic_stability(VEHICLE, K)
    b = quadratic_stability(VEHICLE, K, form="return_difference")
    assert not math.isclose(a.max_phase_difference, b.max_phase_difference, abs_tol=1.0)


def test_unstable_loop_is_not_quadratically_stable():
    rep = quadratic_stability(["1/(s-5)", "1/(s+1)"], fh.pid(1.0, 0.1))
    assert rep.loop_stability[0].verdict == "unstable"
    assert not rep.is_quadratically_stable


def test_all_pairs_and_plot():
    rep = quadratic_stability([*VEHICLE, "4.0/(s+0.3)"], fh.pid(0.1, 0.11, 0.223), pairs="all")
    assert [(p.i, p.j) for p in rep.pairs] == [(0, 1), (0, 2), (1, 2)]
    assert rep.plot() is not None


@pytest.mark.parametrize(
    ("args", "kwargs"),
    [(([], "1"), {}), ((VEHICLE, "1"), {"pairs": "some"}), ((VEHICLE, "1"), {"form": "x"})],
)
def test_errors(args, kwargs):
    with pytest.raises(fh.ModelError):
        quadratic_stability(*args, **kwargs)


@pytest.mark.parametrize(("plant", "stable"), [("1/(s+1)", True), ("1/(s-3)", False)])
def test_one_subsystem_holds_trivially(plant, stable):
    """One plant: no pair, maximum 0, a note saying so, and the verdict is the loop's own stability."""
    rep = quadratic_stability([plant], fh.pid(1.0, 1.0))
    assert rep.pairs == ()
    assert rep.max_phase_difference == 0.0
    assert "trivially" in rep.note
    assert rep.is_quadratically_stable is stable
    assert rep.loop_stability[0].is_stable is stable


def test_the_bound_is_90_degrees_exactly():
    """A pair whose supremum lies between 90° and 91° (found by a parameter scan, verified densely here)."""
    K = fh.pid(1.0, 1.0)
    plants = ["1/(s+1)", "1/(s^2+8*s+1)"]
    rep = fh.quadratic_stability(plants, K)
    # independent dense evaluation of c_1 = s(s+1) + (s+1), c_2 = s(s^2+8s+1) + (s+1)
    w = np.geomspace(1e-3, 1e3, 200_000)
    c1 = np.polyval([1, 2, 1], 1j * w)
    c2 = np.polyval([1, 8, 2, 1], 1j * w)
    dense = np.degrees(np.max(np.abs(np.unwrap(np.angle(c1)) - np.unwrap(np.angle(c2)))))
    assert 90.5 < dense < 91.0
    assert rep.max_phase_difference == pytest.approx(dense, abs=1e-4)
    assert all(s.verdict == "stable" for s in rep.loop_stability)
    assert not rep.is_quadratically_stable


def test_phase_is_continued_far_from_its_low_frequency_anchor():
    """The maximum sits where both phases are far from their ω → 0 values (a 2π branch error gave 252.5°)."""
    rep = fh.quadratic_stability(["1/(s+1)", "1/(s^2+s+1)"], fh.pid(1.0, 1.0))
    w = np.geomspace(1e-3, 1e3, 200_000)
    d = np.unwrap(np.angle(np.polyval([1, 2, 1], 1j * w))) - np.unwrap(
        np.angle(np.polyval([1, 1, 2, 1], 1j * w))
    )
    assert rep.max_phase_difference == pytest.approx(np.degrees(np.max(np.abs(d))), abs=1e-4)


@settings(max_examples=40, deadline=None)
@given(
    poles=st.lists(st.floats(-2.0, 5.0).map(lambda p: round(p, 3)), min_size=2, max_size=6),
    zeta=st.floats(0.01, 2.0),
    lam=st.floats(0.3, 1.7),
    pairs=st.sampled_from(["adjacent", "all"]),
)
def test_tuner_max_equals_the_per_pair_curves(poles, zeta, lam, pairs):
    """``max_phase_difference`` (all pairs at once, what a tuner calls) gives the same number as the
    largest per-pair supremum of the report without refinement, unstable loops included."""
    from frachybrid.design.quadratic import max_phase_difference

    K = fh.fpi(0.8, 0.5, lam)
    plants = [fh.tf(f"(s+1)/(s^2+{2 * zeta}*s+1)/(s+{p})") for p in poles]
    rep = quadratic_stability(plants, K, pairs, n_omega=600, refine=False)
    fast = max_phase_difference(plants, K, pairs, n_omega=600)
    assert fast == pytest.approx(max(p.max_deg for p in rep.pairs), rel=1e-12, abs=1e-10)
