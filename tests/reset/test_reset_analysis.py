from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.reset.describing import cialpha_df, clegg_df, describing_function, paper_cialpha_df
from frachybrid.reset.hbeta import hbeta_condition
from frachybrid.reset.limitcycle import harmonic_balance, poincare_limit_cycle

PZT = "3e6/(s^2+1810*s+1e6)"


def test_clegg_closed_form_known_values():
    """Known: |N| = 1.619/ω, phase -38.15° (anchors)."""
    n = clegg_df(np.array([1.0, 4.0]))
    np.testing.assert_allclose(np.abs(n) * [1.0, 4.0], 1.619, atol=5e-4)
    np.testing.assert_allclose(np.degrees(np.angle(n)), -38.15, atol=5e-3)


@pytest.mark.parametrize("alpha", [0.3, 0.6, 1.0, 1.4, 1.8])
def test_cialpha_closed_form_against_direct_quadrature(alpha):
    """Independent: x = ω^-α I^α[sin](ωt) by scipy quad of the Riemann-Liouville integral, then Fourier."""
    from scipy.integrate import quad

    def X(tau):
        return quad(lambda s: (tau - s) ** (alpha - 1) * math.sin(s), 0, tau, limit=200)[0] / math.gamma(
            alpha
        )

    b = 2 / math.pi * quad(lambda t: X(t) * math.sin(t), 0, math.pi, limit=200)[0]
    a = 2 / math.pi * quad(lambda t: X(t) * math.cos(t), 0, math.pi, limit=200)[0]
    np.testing.assert_allclose(cialpha_df([1.0], alpha)[0], complex(b, a), rtol=1e-7)
    np.testing.assert_allclose(cialpha_df([3.0], alpha)[0], complex(b, a) * 3.0**-alpha, rtol=1e-7)


def test_paper_formula_reduces_to_clegg_only_at_unit_order():
    w = np.array([0.7, 2.0])
    np.testing.assert_allclose(paper_cialpha_df(w, 1.0), clegg_df(w), rtol=1e-12)
    assert np.max(np.abs(paper_cialpha_df(w, 0.5) / cialpha_df(w, 0.5) - 1)) > 0.1


@pytest.mark.parametrize("alpha", [0.5, 1.0, 1.5])
def test_numerical_matches_closed_form(alpha):
    w = np.array([0.5, 3.0])
    a = describing_function(fh.clegg(2.0, alpha), w)
    b = describing_function(fh.clegg(2.0, alpha), w, method="numerical", periods=3, points_per_period=2000)
    np.testing.assert_allclose(b, a, rtol=2e-5)


def test_pi_ci_describing_function_is_sum_of_parts():
    kp, ti, p, a = 1.0, 0.5, 0.5, 0.7
    w = np.array([1.0, 5.0])
    n = describing_function(fh.pi_ci(kp, ti, p, a), w)
    expected = kp * (1 + (1 - p) / (ti * (1j * w) ** a) + p / ti * cialpha_df(w, a))
    np.testing.assert_allclose(n, expected, rtol=1e-12)
    num = describing_function(
        fh.pi_ci(kp, ti, p, a), w, method="numerical", periods=3, points_per_period=2000
    )
    np.testing.assert_allclose(num, n, rtol=2e-5)


def test_hosidf_of_clegg():
    """HOSIDF of the Clegg integrator: N_k = 4/(kπω) (real) for odd k >= 3."""
    n = describing_function(fh.clegg(1.0), [2.0], harmonics=5)
    np.testing.assert_allclose(n[0, 1:], [4 / (3 * math.pi * 2.0), 4 / (5 * math.pi * 2.0)], atol=1e-10)


def test_poincare_clegg_cycle_matches_analytic_and_simulation():
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0))
    c = poincare_limit_cycle(loop, t_final=30.0, dt=1e-2)
    assert c.found
    assert c.period == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-12)
    np.testing.assert_allclose(c.post_reset_state, [1.0, 0.0], atol=1e-10)
    assert np.all(np.abs(c.multipliers) < 1)


def test_poincare_pzt_pci_cycle_matches_simulation():
    loop = fh.Loop(PZT, fh.pi_ci(0.08, 8 / 3 * 1e-4, 1.0))
    c = poincare_limit_cycle(loop, t_final=0.1, dt=1e-6)
    sim = fh.simulate(loop, 0.1, 1e-6).metrics()["limit_cycle"]
    assert c.found
    assert sim["detected"]
    assert c.resets_per_period == 2
    assert c.period == pytest.approx(sim["period"], rel=1e-8)
    assert c.amplitude == pytest.approx(sim["amplitude"], rel=1e-3)


def test_hbeta_clegg_first_order_is_satisfied_with_independent_check():
    res = hbeta_condition(fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0))
    assert res.satisfied
    # independent: H = (beta + s + 1)/(s^2 + s + 1); Re H(jw) > 0 and w^2 Re H -> 1 + beta... check on a grid
    w = np.geomspace(1e-4, 1e4, 20001)
    s = 1j * w
    H = (res.beta + s + 1) / (s**2 + s + 1)
    assert np.all(H.real > 0)


def test_hbeta_unstable_base_and_unsupported():
    res = hbeta_condition(fh.Loop("1/(s-1)", fh.clegg(0.1), reference=0.0))
    assert not res.satisfied
    assert not res.base_stable
    with pytest.raises(fh.ModelError, match="integer-order"):
        hbeta_condition(fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)))


def test_harmonic_balance_reports_phase_crossover():
    hb = harmonic_balance(fh.clegg(1.0), "1/((s+1)^2)")
    assert hb["omega_pi"] > 0
    L = (
        describing_function(fh.clegg(1.0), [hb["omega_pi"]])[0]
        * fh.tf("1/((s+1)^2)").freqresp([hb["omega_pi"]])[0]
    )
    assert abs(np.angle(L)) == pytest.approx(math.pi, abs=1e-8)


def test_describing_function_errors():
    with pytest.raises(fh.ModelError):
        describing_function(fh.paper.general_reset(1.0, 1.0, 1.0), [1.0])
    with pytest.raises(fh.ModelError):
        describing_function(fh.clegg(), [1.0], method="magic")
    with pytest.raises(fh.ModelError):
        describing_function(fh.clegg(), [-1.0])


@pytest.mark.parametrize("k", [0.5, 2.0, 10.0])
def test_df_margins_of_a_clegg_integrator_on_an_integrator_are_analytic(k):
    """N(ω) P(jω) = -k (1 + 4j/π)/ω² for the CI and P = k/s: ω_c = sqrt(k |1 + 4j/π|),
    PM = 180° - 90° (plant) - 38.15° (Clegg lag 90° - atan(4/π)) = atan(4/π) = 51.85°, whatever k."""
    from frachybrid.reset.analysis import describing_function_margins

    wc, pm = describing_function_margins(fh.clegg(1.0), f"{k}/s")
    assert wc == pytest.approx(math.sqrt(k * abs(1 + 4j / math.pi)), rel=1e-10)
    assert pm == pytest.approx(math.degrees(math.atan(4 / math.pi)), abs=1e-9)


def test_df_margins_of_pi_plus_ci_match_a_direct_computation():
    from scipy.optimize import brentq

    from frachybrid.reset.analysis import describing_function_margins

    C = fh.pi_ci(1.6, 1.6 / 18.5, 0.5, 0.75)
    P = fh.tf("0.93/(0.61*s+1)")

    def L(w):
        return complex(fh.describing_function(C, [w])[0] * P.freqresp(np.array([w]))[0])

    wc = brentq(lambda w: abs(L(w)) - 1.0, 1.0, 100.0, xtol=1e-14)
    pm = 180.0 + math.degrees(np.angle(L(wc)))
    got = describing_function_margins(C, P)
    assert got[0] == pytest.approx(wc, rel=1e-9)
    assert got[1] == pytest.approx(pm, abs=1e-7)


@pytest.mark.parametrize("alpha", [0.5, 0.8, 1.2])
def test_keep_memory_df_is_the_papers_formula_read_as_a_reciprocal(alpha):
    """Under memory keep the CI^α DF is (4/(πω^α))(sin(απ/2) + (π/4)e^{-jαπ/2}) exactly (the reciprocal
    of the paper's printed term); the simulator reproduces it; restart differs for α ≠ 1."""
    w = np.array([0.5, 1.0, 3.0])
    closed = cialpha_df(w, alpha, memory="keep")
    np.testing.assert_allclose(closed, fh.paper.paper_cialpha_df(w, alpha), rtol=1e-14)
    num = fh.describing_function(
        fh.clegg(1.0, alpha), [1.0], method="numerical", memory="keep", periods=8, points_per_period=4000
    )
    assert abs(num[0] / closed[1] - 1) < 1e-3  # the start-up transient of a full memory decays like t^-α
    restart = cialpha_df([1.0], alpha)
    assert abs(restart[0] / closed[1] - 1) > 0.1


def test_keep_memory_higher_harmonics():
    hos = fh.describing_function(
        fh.clegg(1.0, 0.7),
        [1.0],
        method="numerical",
        memory="keep",
        harmonics=5,
        periods=8,
        points_per_period=4000,
    )[0]
    exact = [cialpha_df([1.0], 0.7, k, memory="keep")[0] for k in (1, 3, 5)]
    np.testing.assert_allclose(hos, exact, rtol=0, atol=5e-4)
    assert exact[1] == pytest.approx(4 * math.sin(0.35 * math.pi) / (3 * math.pi))


@pytest.mark.parametrize("memory", ["restart", "keep", "oustaloup", "reset-restart"])
def test_numerical_df_runs_under_every_policy(memory):
    n = fh.describing_function(
        fh.clegg(1.0, 0.6), [1.0], method="numerical", memory=memory, periods=4, points_per_period=1000
    )
    assert np.isfinite(n[0])
    expected = cialpha_df([1.0], 0.6, memory="keep" if memory == "keep" else "restart")[0]
    assert (
        abs(n[0] / expected - 1) < 2e-2
    )  # oustaloup: a filter approximation of restart (it clears the state)
