"""Describing functions checked piece by piece (issue 26's mutation pass): the closed form of
integer-order elements against their simulated periodic steady state, the parameters each named
in its error, split elements' feedthrough and gains, the steady-state driver's convergence rules
and the Richardson extrapolation on sequences whose limit is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.reset import describing as dfm
from frachybrid.reset.describing import _richardson, cialpha_df, describing_function, linear_reset_hosidf

FORE_HALF = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=0.5)
FORE_FEED = fh.ResetController(-2.0, 1.5, 2.0, 0.3, 1.0, fh.ZeroCrossing(), A_R=0.2)
COUPLED = fh.ResetController(
    [[-1.0, 2.0], [-0.5, -3.0]],
    [1.0, 0.5],
    [1.0, -1.0],
    0.1,
    1.0,
    fh.ZeroCrossing(),
    A_R=[[0.3, 0.1], [0.0, 0.0]],
)


@pytest.mark.parametrize(
    "element", [FORE_HALF, FORE_FEED, COUPLED], ids=["fore-half", "fore-feed", "coupled"]
)
@pytest.mark.parametrize("omega", [0.7, 3.0])
def test_closed_form_hosidfs_equal_the_simulated_steady_state(element, omega):
    """H_1, H_3, H_5 of an integer-order element (partial reset, feedthrough, coupled states)."""
    closed = linear_reset_hosidf(element, [omega], 5)[0]
    numeric = describing_function(
        element, [omega], "numerical", harmonics=5, tol=1e-7, points_per_period=8000
    )[0]
    np.testing.assert_allclose(numeric, closed, rtol=0, atol=3e-5 * abs(closed[0]))
    assert abs(closed[0] - describing_function(element, [omega])[0]) == 0.0


def test_hosidf_columns_follow_the_highest_harmonic():
    assert linear_reset_hosidf(fh.clegg(), [1.0], 1).shape == (1, 1)
    assert linear_reset_hosidf(fh.clegg(), [1.0], 2).shape == (1, 1)  # up to 2: only the first
    assert linear_reset_hosidf(fh.clegg(), [1.0, 2.0], 5).shape == (2, 3)
    with pytest.raises(fh.ModelError, match="harmonics must be >= 1"):
        linear_reset_hosidf(fh.clegg(), [1.0], 0)


@pytest.mark.parametrize(
    ("element", "match"),
    [
        (
            fh.ResetController(
                [[0.0, 1.0], [-1.0, 0.0]], [0.0, 1.0], [1.0, 0.0], 0.0, 1.0, fh.ZeroCrossing()
            ),
            r"jωI - A_r at ω = 1 is singular",
        ),
        (
            fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=-1.0),
            r"I \+ A_R e\^\(A_r π/ω\) at ω = 1 is singular",
        ),
        (
            fh.ResetController(
                [[0.0, 3.0], [-3.0, 0.0]], [0.0, 1.0], [1.0, 0.0], 0.0, 1.0, fh.ZeroCrossing()
            ),
            r"jnωI - A_r is singular",
        ),
    ],
)
def test_no_periodic_steady_state_names_the_singular_matrix(element, match):
    with pytest.raises(fh.ModelError, match=match):
        linear_reset_hosidf(element, [1.0], 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"harmonics": 0}, "harmonics must be >= 1, got 0"),
        ({"harmonics": 2}, "harmonics must be an odd positive integer, got 2"),
        ({"harmonics": "3"}, "harmonics"),
        ({"periods": 1}, "periods must be >= 2, got 1"),
        ({"periods": 10_001}, "periods must be <= 10000, got 10001"),
        ({"points_per_period": 15}, "points_per_period must be >= 16, got 15"),
        ({"points_per_period": 10**7 + 1}, "points_per_period must be <= 10000000"),
        ({"tol": 0.0}, "tol must be > 0, got 0.0"),
        ({"tol": -1e-3}, "tol must be > 0"),
        ({"method": "exact"}, "method must be 'closed_form', 'periodic' or 'numerical'"),
    ],
)
def test_describing_function_arguments_are_named(kwargs, match):
    with pytest.raises(fh.ModelError, match=match):
        describing_function(fh.clegg(1.0), [1.0], **kwargs)


def test_the_smallest_allowed_runs_are_accepted():
    n = describing_function(fh.clegg(1.0), [1.0], "numerical", periods=2, points_per_period=16, tol=0.5)
    assert n.shape == (1,)
    assert describing_function(fh.clegg(1.0), [1.0], periods=10_000, points_per_period=10**7).shape == (1,)


@pytest.mark.parametrize(
    "condition", [fh.FixedInstants(period=1.0), fh.ZeroCrossing("rising"), fh.ZeroCrossing("falling")]
)
def test_only_resets_at_every_zero_crossing_have_a_describing_function(condition):
    with pytest.raises(fh.ModelError, match="every zero crossing"):
        describing_function(fh.clegg(1.0, condition=condition), [1.0])


def test_cialpha_arguments():
    with pytest.raises(fh.ModelError, match="harmonic must be an odd positive integer, got 2"):
        cialpha_df([1.0], 0.5, 2)
    with pytest.raises(fh.ModelError, match=r"^harmonic must be >= 1, got 0"):
        cialpha_df([1.0], 0.5, 0)
    with pytest.raises(fh.ModelError, match=r"^alpha"):
        cialpha_df([1.0], 3.5)
    with pytest.raises(fh.ModelError, match="memory"):
        cialpha_df([1.0], 0.5, 1, "forget")
    with pytest.raises(fh.ModelError, match=r"^alpha"):
        dfm.paper_cialpha_df([1.0], -1.0)
    n = cialpha_df([1.0, 2.0], 0.5)
    assert n.dtype == np.complex128
    assert fh.clegg_df([1.0]).dtype == np.complex128


def test_split_elements_add_feedthrough_and_each_states_gain():
    """Independent states: D + Σ C_i B_i N_i, a never-reset state by its frequency response."""
    w = np.array([0.5, 2.0])
    el = fh.ResetController(
        [[0.0, 0.0], [0.0, -2.0]],
        [2.0, 1.0],
        [3.0, 0.5],
        0.4,
        [0.5, 1.0],
        fh.ZeroCrossing(),
        A_R=[[0.0, 0.0], [0.0, 1.0]],
    )
    expected = 0.4 + 6.0 * cialpha_df(w, 0.5) + 0.5 / (1j * w + 2.0)
    np.testing.assert_allclose(describing_function(el, w), expected, rtol=1e-13)
    fore = fh.ResetController(
        [[-1.0, 0.0], [0.0, -3.0]],
        [1.0, 2.0],
        [1.0, 1.0],
        0.0,
        1.0,
        fh.ZeroCrossing(),
        A_R=[[0.0, 0.0], [0.0, 1.0]],
    )
    one = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing())
    expected = linear_reset_hosidf(one, w, 1)[:, 0] + 2.0 / (1j * w + 3.0)
    np.testing.assert_allclose(describing_function(fore, w), expected, rtol=1e-13)
    numeric = describing_function(fore, [2.0], "numerical", tol=1e-7)
    np.testing.assert_allclose(numeric, expected[1:], rtol=1e-4)


def test_the_feedforward_is_not_part_of_the_describing_function():
    plain = fh.reset_pi(1.0, 0.5)
    fed = fh.reset_pi(1.0, 0.5, feedforward=0.7)
    a = describing_function(plain, [1.5], "numerical", tol=1e-6)
    b = describing_function(fed, [1.5], "numerical", tol=1e-6)
    np.testing.assert_allclose(b, a, rtol=1e-9)


# ----------------------------------------------------------------------------- the steady-state driver
@pytest.mark.parametrize("p", [0.5, 1.0, 1.7])
def test_richardson_is_exact_for_an_algebraic_transient(p):
    m = np.arange(1, 17, dtype=float)
    limit = np.array([0.3 - 0.2j, 1.5 + 0.0j])
    h = limit[None, :] + np.outer(m**-p, [0.1 + 0.05j, -0.4j])
    for k in (1, 2, 4):
        np.testing.assert_allclose(_richardson(h, k), limit, rtol=0, atol=1e-14)


def test_richardson_keeps_the_last_value_when_nothing_decays():
    h = np.array([[1.0 + 0j], [2.0], [3.0], [4.0]])  # growing: no extrapolation
    assert _richardson(h, 1)[0] == 4.0
    flat = np.ones((4, 1), dtype=complex)  # no change: 0/0
    assert _richardson(flat, 1)[0] == 1.0


def test_richardson_keeps_the_last_value_where_the_ratio_is_infinite_or_one():
    """A transient that stops (the last difference 0: ratio infinite, no divide warning; warnings
    are errors here) and one that does not decay (equal differences: ratio 1, which would divide by
    zero) are both left at the last value."""
    stopped = np.array([[1.0 + 0j], [2.0], [2.0], [2.0]])
    assert _richardson(stopped, 1)[0] == 2.0
    steady = np.array([[0.0 + 0j], [1.0], [5.0], [2.0]])  # h1, h2, h4 = 0, 1, 2: |d1| = |d2|
    assert _richardson(steady, 1)[0] == 2.0


def _driver(monkeypatch, sequence, **kw):
    calls: list[int] = []

    def fake(element, omega, ks, memory, periods, points_per_period):
        calls.append(periods)
        return np.array([[sequence(m)] for m in range(1, periods + 1)], dtype=complex)

    monkeypatch.setattr(dfm, "_period_harmonics", fake)
    out = dfm._steady_harmonics(
        fh.clegg(), 1.0, [1], "restart", kw.get("periods", 6), 100, kw.get("tol", 1e-6)
    )
    return out, calls


def test_a_settled_run_returns_its_last_period(monkeypatch):
    out, calls = _driver(monkeypatch, lambda m: 2.0 + 1e-3 * 0.1**m)
    assert calls == [6]  # periods 3 and 6 agree to 1e-6: done
    assert out[0] == pytest.approx(2.0 + 1e-3 * 0.1**6, abs=0)


def test_a_slow_transient_doubles_the_run(monkeypatch):
    out, calls = _driver(monkeypatch, lambda m: 2.0 + 0.5**m)
    assert calls == [6, 12, 24, 48]  # 0.5^24 vs 0.5^48: within 1e-6 of 2 at 48
    assert out[0] == pytest.approx(2.0 + 0.5**48, rel=1e-15)


def test_an_algebraic_transient_is_extrapolated(monkeypatch):
    out, calls = _driver(monkeypatch, lambda m: 1.0 + 1.0 / m, periods=8)
    assert calls == [8]  # Richardson over 1, 2, 4 and 2, 4, 8 agree exactly
    assert out[0] == pytest.approx(1.0, abs=1e-12)


def test_a_transient_that_never_settles_is_an_analysis_error(monkeypatch):
    with pytest.raises(fh.AnalysisError, match="did not settle to tol = 1e-06 within 1536 periods"):
        _driver(monkeypatch, lambda m: 1.0 + 0.1 * math.sin(m), periods=6)
    monkeypatch.setattr(dfm, "MAX_PERIODS", 12)
    with pytest.raises(fh.AnalysisError, match="within 12 periods"):
        _driver(monkeypatch, lambda m: 1.0 + 0.1 * math.sin(m), periods=6)


def test_the_tolerance_is_relative_to_the_harmonic(monkeypatch):
    _, calls = _driver(monkeypatch, lambda m: 1e6 * (1.0 + 1e-7 * 0.9**m))
    assert calls == [6]  # a change of 1e-1 on 1e6 is below 1e-6 relative
    _, calls = _driver(monkeypatch, lambda m: 1e-6 * (1.0 + 0.5**m))
    assert calls[0] == 6
    assert len(calls) > 1  # 1e-6 * 0.5^6 is tiny, but not relative to 1e-6


def test_higher_harmonics_come_as_columns():
    assert describing_function(COUPLED, [1.0, 2.0], harmonics=3).shape == (2, 2)
    assert describing_function(COUPLED, [1.0], harmonics=1).shape == (1,)
    split = fh.clegg(1.0, 0.5)
    assert describing_function(split, [1.0, 2.0], harmonics=5).shape == (2, 3)
    assert describing_function(split, [1.0, 2.0]).shape == (2,)


# ------------------------------------------------- the restart steady state from one half period
SHAPED_FORE = "1/(s+1)"  # a lag of 45° at 1 rad/s: the resets come 45° after e's zero crossings


def test_the_half_period_solve_defaults_to_1e_8():
    """CI^0.5 under restart: the default tolerance gives the exact DF (``cialpha_df``) to ~1e-8."""
    H = dfm.periodic_restart_hosidf(fh.clegg(1.0, 0.5), [1.0], [1])
    exact = cialpha_df([1.0], 0.5)[0]
    assert abs(H[0, 0] - exact) < 1e-7 * abs(exact)


@pytest.mark.parametrize("tol", [0.0, -1e-3, math.nan])
def test_the_half_period_tolerance_is_checked(tol):
    with pytest.raises(fh.ModelError, match=r"\btol\b"):
        dfm.periodic_restart_hosidf(fh.clegg(1.0, 0.5), [1.0], [1], tol=tol)


def test_the_half_period_stops_at_the_first_doubling_that_agrees():
    """A loose tolerance is met by 256 against 512 steps: the result is the 512-step solve, rotated
    from the reset's time frame (θ = 45° here) back to e's."""
    C = fh.fore(1.0, alpha=0.5).with_shaping(SHAPED_FORE)
    theta = math.pi / 4
    assert dfm.reset_phase(C, [1.0])[0] == pytest.approx(theta, abs=1e-15)
    H = dfm.periodic_restart_hosidf(C, [1.0], [1, 3], tol=0.5)
    t, u = dfm._half_period(C, 1.0, 512, theta)
    expected = dfm._half_harmonics(t, u, 1.0, [1, 3]) * np.exp(-1j * np.array([1, 3]) * theta)
    assert np.array_equal(H[0], expected)


def test_the_half_period_tolerance_is_relative_to_the_harmonics():
    """Scaling the output by 1e-6 scales the result and changes no step count."""
    one = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing(), A_R=0.5)
    small = fh.ResetController(-1.0, 1.0, 1e-6, 0.0, 0.5, fh.ZeroCrossing(), A_R=0.5)
    h1 = dfm.periodic_restart_hosidf(one, [1.0], [1, 3], tol=1e-8)
    h2 = dfm.periodic_restart_hosidf(small, [1.0], [1, 3], tol=1e-8)
    assert np.allclose(h2 / 1e-6, h1, rtol=1e-12, atol=0)


def test_the_half_period_budget_is_the_stated_one(monkeypatch):
    monkeypatch.setattr(dfm, "MAX_HALF_STEPS", 1024)
    with pytest.raises(fh.AnalysisError, match="within 1024 steps per half period"):
        dfm.periodic_restart_hosidf(fh.clegg(1.0, 0.5), [1.0], [1], tol=1e-15)


def test_the_half_period_names_a_singular_reset():
    """A_r = 0 keeps the state through the half period (Φ = 1), and A_R = -1 makes I + A_R Φ zero."""
    C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing(), A_R=-1.0)
    with pytest.raises(fh.ModelError, match=r"I \+ A_R Φ\(π/ω\) is singular"):
        dfm.periodic_restart_hosidf(C, [1.0], [1])


# ------------------------------------------------------------- keep, in the frequency domain
def test_keep_hosidf_reaches_any_harmonic():
    """CI^0.5 under keep: harmonics up to 23 (beyond the pseudo-sensitivity's default 21) equal
    the closed forms."""
    ks = list(range(1, 24, 2))
    H = dfm.keep_hosidf(fh.clegg(1.0, 0.5), [1.0, 4.0], ks)
    closed = np.stack([cialpha_df([1.0, 4.0], 0.5, k, "keep") for k in ks], axis=1)
    assert np.allclose(H, closed, rtol=1e-12, atol=0)


def test_keep_without_a_closed_form_is_solved_in_the_frequency_domain():
    """A CI^0.5 that keeps half its value has no closed form; under keep the default method is the
    exact frequency-domain solution, not a simulation."""
    half = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing(), A_R=0.5)
    assert dfm._auto_method(half, "keep") == "periodic"
    H = fh.hosidf(half, [1.0, 3.0], n=[1, 3], memory="keep")
    assert np.array_equal(H, dfm.keep_hosidf(half, [1.0, 3.0], [1, 3]))


# ------------------------------------------------------------- which method answers, and why
_CI05 = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing())  # CI^0.5
_FORE05 = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing())  # fractional, own dynamics
_HALF05 = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing(), A_R=0.5)  # keeps half
_MIXED = fh.ResetController(  # an integer FORE state and a pure CI^0.5 state, both fully reset
    [[-1.0, 0.0], [0.0, 0.0]], [1.0, 1.0], [1.0, 1.0], 0.0, [1.0, 0.5], fh.ZeroCrossing()
)
_COUPLED05 = fh.ResetController(  # fractional states coupled through A_r
    [[0.0, 0.0], [1.0, -1.0]], [1.0, 0.0], [0.0, 1.0], 0.0, 0.5, fh.ZeroCrossing()
)


@pytest.mark.parametrize(
    ("make", "memory", "method"),
    [
        (fh.clegg, "restart", "closed_form"),
        (lambda: COUPLED, "keep", "closed_form"),  # integer order: any A_r, partial A_R
        (lambda: _CI05, "restart", "closed_form"),
        (lambda: _CI05, fh.Keep(), "closed_form"),  # a policy instance, not only its name
        (lambda: _CI05, fh.Restart(), "closed_form"),
        (lambda: _MIXED, "restart", "closed_form"),  # the integer state's own dynamics are allowed
        (lambda: _CI05, "oustaloup", "numerical"),
        (lambda: _CI05, fh.Diffusive("erase"), "periodic"),
        (lambda: _CI05, "diffusive-dc-jump", "periodic"),
        (lambda: _CI05.with_shaping("1/(s+1)"), "restart", "periodic"),
        (lambda: _FORE05, "restart", "periodic"),
        (lambda: _FORE05, "keep", "numerical"),  # a fractional reset state with its own dynamics
        (lambda: fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.5, fh.ZeroCrossing()), "restart", "numerical"),
        (lambda: _HALF05, "restart", "periodic"),
        (lambda: _HALF05, "keep", "periodic"),
        (lambda: _COUPLED05, "restart", "periodic"),
        (lambda: _COUPLED05, "keep", "numerical"),  # its second reset state has its own dynamics
    ],
)
def test_the_method_chosen_for_each_element_and_memory(make, memory, method) -> None:
    assert dfm._auto_method(make(), memory) == method


@pytest.mark.parametrize(
    ("memory", "name", "rule"),
    [
        ("restart", "restart", None),
        (fh.Restart(), "restart", None),
        (fh.Keep(), "keep", None),
        ("oustaloup", None, None),
        (fh.Diffusive("project"), None, "project"),
        ("diffusive-scale", None, "scale"),
        ("diffusive", None, "erase"),
        (None, None, None),
    ],
)
def test_memory_names_and_diffusive_rules(memory, name, rule) -> None:
    assert dfm._memory_name(memory) == name
    assert dfm._diffusive_rule(memory) == rule


@pytest.mark.parametrize(
    ("A_r", "A_R", "splits"),
    [
        ([[-1.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]], True),
        ([[-1.0, 0.5], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]], False),  # coupled dynamics
        ([[-1.0, 0.0], [0.0, 0.0]], [[0.0, 0.5], [0.0, 1.0]], False),  # a coupled reset
        ([[-1.0, 0.0], [0.0, 0.0]], [[0.5, 0.0], [0.0, 1.0]], False),  # a partial reset
    ],
)
def test_which_elements_split_into_single_states(A_r, A_R, splits) -> None:
    C = fh.ResetController(A_r, [1.0, 1.0], [1.0, 1.0], 0.0, 0.5, fh.ZeroCrossing(), A_R=A_R)
    assert dfm._splits_into_states(C) is splits


def test_a_diffusive_policy_brings_its_own_tolerance() -> None:
    """method='periodic' under Diffusive(tol=...): the modes' tolerance is the smaller of the
    policy's and the call's."""
    from frachybrid.reset.diffusive_hosidf import diffusive_hosidf

    got = fh.describing_function(_CI05, [1.0], "periodic", 1, fh.Diffusive("erase", tol=1e-3), tol=1.0)
    assert np.array_equal(got, diffusive_hosidf(_CI05, np.array([1.0]), [1], "erase", tol=1e-3)[:, 0])
    by_name = fh.describing_function(_CI05, [1.0], "periodic", 1, "diffusive-erase", tol=1e-2)
    assert np.array_equal(by_name, diffusive_hosidf(_CI05, np.array([1.0]), [1], "erase", tol=1e-7)[:, 0])


def test_hosidf_defaults_to_a_tolerance_of_1e_4() -> None:
    got = fh.hosidf(_FORE05, [1.0])
    assert np.array_equal(got, fh.describing_function(_FORE05, [1.0], "periodic", 1, "restart", tol=1e-4))


@pytest.mark.parametrize(("n", "match"), [(0, r"\bn\b"), ([1, True], r"\bn\b"), ([1, 0], r"\bn\b")])
def test_hosidf_harmonics_are_checked_by_name(n, match) -> None:
    with pytest.raises(fh.ModelError, match=match):
        fh.hosidf(fh.clegg(), [1.0], n=n)


def test_hosidf_names_its_methods() -> None:
    with pytest.raises(
        fh.ModelError, match="method must be 'auto', 'closed_form', 'periodic' or 'numerical'"
    ):
        fh.hosidf(fh.clegg(), [1.0], method="bogus")


def test_the_simulated_periodic_steady_state_is_accurate_to_its_resolution():
    """A FORE keeping half its state (no split into single states): the simulated steady state's
    harmonics 1 and 3 equal the closed form to 3e-7 at 4000 points per period (dropping one sample
    of the period, or one step of its length, costs ~2.5e-4)."""
    H = describing_function(FORE_HALF, [1.0, 3.0], "numerical", 3, tol=1e-6)
    ref = linear_reset_hosidf(FORE_HALF, [1.0, 3.0], 3)
    assert np.allclose(H, ref, rtol=0, atol=2e-6 * np.abs(ref).max())


def test_the_feedforward_is_not_part_of_a_simulated_describing_function():
    """The same FORE with a feedforward (u += 0.7 r): the simulated e -> u harmonics are unchanged."""
    fed = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=0.5, feedforward=0.7)
    a = describing_function(FORE_HALF, [1.0], "numerical", 3, tol=1e-6)
    b = describing_function(fed, [1.0], "numerical", 3, tol=1e-6)
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)


def test_the_half_period_solve_carries_the_feedthrough_in_the_resets_frame():
    """An integer FORE keeping half its state, with feedthrough D_r = 0.4 and a lag in its reset
    trigger: the half-period solve equals the closed form (the feedthrough's sine is shifted by θ
    with the states)."""
    C = fh.ResetController(-1.0, 1.0, 1.0, 0.4, 1.0, fh.ZeroCrossing(), A_R=0.5).with_shaping(SHAPED_FORE)
    w = [1.0, 2.5]
    half = dfm.periodic_restart_hosidf(C, w, [1, 3], tol=1e-8)
    closed = linear_reset_hosidf(C, w, 3)
    assert np.allclose(half, closed, rtol=0, atol=1e-6 * np.abs(closed).max())
