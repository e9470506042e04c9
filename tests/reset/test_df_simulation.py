"""Describing functions against the simulated periodic steady state (issue 26, defect 3 and its
cross-check): every closed form equals the element simulated with its own reset matrix, for partial
resets, several (coupled) states, feedthrough, fractional orders and every memory policy with a closed
form; where no closed form exists the closed-form method refuses, and a reset map other than "to
zero" is refused by both methods."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.reset.describing import linear_reset_hosidf


def _random_element(seed: int) -> fh.ResetController:
    """1-3 integer-order states, coupled stable or integrating A_r, a partial (possibly full-matrix)
    A_R with spectral radius below 1, random B_r, C_r, D_r."""
    rng = np.random.default_rng(seed)
    n = 1 + seed % 3
    A = rng.normal(0, 1, (n, n))
    A = A - (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.0, 1.5)) * np.eye(n)
    if seed % 5 == 0:
        A[0, :] = 0.0  # an integrator state
    R = rng.normal(0, 0.4, (n, n))
    R *= min(1.0, 0.9 / max(np.max(np.abs(np.linalg.eigvals(R))), 1e-9))
    return fh.ResetController(
        A, rng.normal(0, 1, n), rng.normal(0, 1, n), float(rng.normal(0, 0.5)), 1.0, fh.ZeroCrossing(), A_R=R
    )


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("omega", [0.4, 2.5])
def test_integer_order_closed_form_equals_simulation(seed, omega):
    el = _random_element(seed)
    closed = fh.describing_function(el, [omega], harmonics=5)
    sim = fh.describing_function(el, [omega], method="numerical", harmonics=5, points_per_period=4000)
    scale = max(np.max(np.abs(closed)), 1e-12)
    np.testing.assert_allclose(sim, closed, rtol=0, atol=2e-5 * scale)


def test_partial_reset_first_order_element_the_issue_case():
    """ResetController(-1, 1, 1, 0, 1, ZeroCrossing(), A_R=0.5): the numerical method returned the
    full-reset value; now both methods give the partial reset's own DF."""
    half = fh.ResetController(-1, 1, 1, 0, 1.0, fh.ZeroCrossing(), A_R=0.5)
    full = fh.ResetController(-1, 1, 1, 0, 1.0, fh.ZeroCrossing())
    w = [0.3, 1.0, 5.0]
    n_half = fh.describing_function(half, w)
    np.testing.assert_allclose(fh.describing_function(half, w, method="numerical"), n_half, rtol=1e-5)
    assert np.all(np.abs(n_half - fh.describing_function(full, w)) > 0.02 * np.abs(n_half))
    # A_R = 1 is no reset: the element's frequency response
    none = fh.ResetController(-1, 1, 1, 0, 1.0, fh.ZeroCrossing(), A_R=1.0)
    np.testing.assert_allclose(fh.describing_function(none, w), 1 / (1j * np.asarray(w) + 1), rtol=1e-12)


def test_clegg_and_first_order_reset_element_closed_forms():
    np.testing.assert_allclose(
        linear_reset_hosidf(fh.clegg(), [2.0])[0, 0], fh.clegg_df([2.0])[0], rtol=1e-14
    )
    # FORE (x' = -a x + e, full reset): the known closed form N = (1 + jΘ)/(jω + a) with
    # Θ = 2ω²(1 + e^{-aπ/ω}) / (π(ω² + a²)) (Guo, Wang and Xie, Automatica 2009)
    a, w = 2.0, 1.5
    fore = fh.ResetController(-a, 1, 1, 0, 1.0, fh.ZeroCrossing())
    theta = 2 * w**2 * (1 + np.exp(-a * np.pi / w)) / (np.pi * (w**2 + a**2))
    ref = (1 + 1j * theta) / (1j * w + a)
    assert fh.describing_function(fore, [w])[0] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("alpha", [0.5, 1.3])
@pytest.mark.parametrize("memory", ["restart", "keep"])
def test_fractional_pi_ci_closed_form_equals_simulation(alpha, memory):
    K = fh.pi_ci(1.0, 0.5, 0.4, alpha)
    closed = fh.describing_function(K, [1.0, 3.0], memory=memory)
    sim = fh.describing_function(K, [1.0, 3.0], method="numerical", memory=memory)
    np.testing.assert_allclose(sim, closed, rtol=2e-4)


def test_fractional_partial_reset_has_no_closed_form_but_simulates():
    el = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.6, fh.ZeroCrossing(), A_R=0.5)
    with pytest.raises(fh.ModelError, match=r"no closed form.*numerical"):
        fh.describing_function(el, [1.0])
    a = fh.describing_function(el, [1.0], method="numerical", points_per_period=2000)
    b = fh.describing_function(el, [1.0], method="numerical", points_per_period=4000)
    assert abs(a[0] - b[0]) < 1e-4 * abs(b[0])  # converged in the grid
    # it lies between no reset (the integrator) and the full reset
    none = 1 / (1j) ** 0.6
    full = fh.cialpha_df([1.0], 0.6)[0]
    assert min(abs(none), abs(full)) * 0.9 < abs(b[0]) < max(abs(none), abs(full)) * 1.1


@pytest.mark.parametrize(
    "reset_map",
    [fh.ToValue(1.0, 1, 1.0), fh.VariableValue(1.0, 1, 1.0, 0.5), fh.StateFeedbackValue((1.0,), 0.2)],
)
@pytest.mark.parametrize("method", ["closed_form", "numerical"])
def test_other_reset_maps_are_refused(reset_map, method):
    el = fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), reset_map)
    with pytest.raises(fh.ModelError, match="ToZero"):
        fh.describing_function(el, [1.0], method=method)


def test_feedforward_is_not_part_of_the_e_to_u_map():
    plain = fh.reset_pi(1.0, 0.5)
    ff = fh.reset_pi(1.0, 0.5, feedforward=0.7)
    np.testing.assert_allclose(
        fh.describing_function(ff, [1.0], method="numerical"), fh.describing_function(plain, [1.0]), rtol=1e-5
    )
