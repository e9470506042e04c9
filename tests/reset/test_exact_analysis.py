"""H_β, the Poincaré map, harmonic balance and DF margins against closed forms computed here.

Each reference is derived in its test's docstring from the transfer functions, never from the
code under test: ``H_β`` from ``(β N + D)/(s D + N)`` (a Clegg integrator on ``P = N/D``, the
reset state's input as the injection), the Clegg orbit from the second-order flow between resets,
the harmonic balance of the Clegg DF ``(1 + 4j/π)/(jω)`` in closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.reset.analysis import describing_function_margins
from frachybrid.reset.describing import describing_function
from frachybrid.reset.hbeta import hbeta_condition
from frachybrid.reset.limitcycle import harmonic_balance, poincare_limit_cycle

CLEGG_PHASE = -math.pi / 2 + math.atan(4 / math.pi)  # arg of the Clegg DF, every ω
CLEGG_GAIN = math.hypot(1.0, 4 / math.pi)  # |N(ω)| ω


# ----------------------------------------------------------------------------- H_β
def _h_clegg(beta, num, den, w):
    """``H_β(jω) = (β N + D)/(s D + N)`` for a Clegg integrator on ``P = N/D``."""
    s = 1j * w
    n, d = np.polyval(num, s), np.polyval(den, s)
    return (beta * n + d) / (s * d + n)


def _objective(H, w, sigma):
    weight = 1.0 + (w / sigma) ** 2
    return float(np.min(H.real * weight) / np.max(np.abs(H) * np.sqrt(weight)))


def test_hbeta_first_order_clegg_certificate_is_the_best_beta_of_an_independent_scan():
    """``P = 1/(s+1)``: ``H = (β + s + 1)/(s² + s + 1)``, ``Re H ∝ (1 + β) - β ω²``, so ``H`` is SPR for
    ``-1 < β < 0`` and ``ω² Re H → -β``.  The reported β maximises the normalised worst real part;
    an independent scan of β on the transfer function agrees on the optimum value."""
    res = hbeta_condition(fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0))
    assert res.satisfied
    assert res.base_stable
    assert -1.0 < res.beta < 0.0
    assert res.rho == 1.0
    assert res.high_frequency == pytest.approx(-res.beta, rel=1e-12)
    w = np.geomspace(1e-5, 1e5, 3000)  # |eig| = 1: the default grid
    got = _objective(_h_clegg(res.beta, [1.0], [1.0, 1.0], w), w, 1.0)
    assert res.min_real_part == pytest.approx(got, rel=1e-9)
    betas = np.linspace(-0.999, -0.001, 4001)
    best = max(_objective(_h_clegg(b, [1.0], [1.0, 1.0], w), w, 1.0) for b in betas)
    assert got == pytest.approx(best, rel=1e-4)
    assert got >= best * (1 - 1e-6)
    assert f"beta = {res.beta:.6g}" in res.reason


@pytest.mark.parametrize(
    "plant", [("1/(s+1)^2", [1.0], [1.0, 2.0, 1.0]), ("0.5/(s+1)^3", [0.5], [1.0, 3.0, 3.0, 1.0])]
)
def test_hbeta_verdict_on_higher_order_plants_agrees_with_a_scan_of_the_transfer_function(plant):
    """``P = 1/(s+1)²`` and ``0.5/(s+1)³`` (relative degree 2 and 3, so ``ω² Re H → 0``: not satisfied).
    Satisfied exactly when some β makes ``(β N + D)/(sD + N)``
    positive on the grid with a positive high-frequency limit, as an independent β scan finds."""
    P, num, den = plant
    res = hbeta_condition(fh.Loop(P, fh.clegg(1.0), reference=0.0))
    sigma = float(np.max(np.abs(np.roots(np.polyadd(np.polymul([1.0, 0.0], den), num)))))
    w = np.geomspace(sigma * 1e-5, sigma * 1e5, 3000)
    got = _objective(_h_clegg(res.beta, num, den, w), w, sigma)
    assert res.min_real_part == pytest.approx(got, rel=1e-9, abs=1e-12)
    betas = np.concatenate([-np.geomspace(1e-4, 1e4, 400), np.geomspace(1e-4, 1e4, 400)])
    weight = 1.0 + (w / sigma) ** 2
    if max(np.min(_h_clegg(b, num, den, w).real) for b in betas) > 0:
        # some β is positive on the grid: the reported one is the best normalised value there
        scan = max(_objective(_h_clegg(b, num, den, w), w, sigma) for b in betas)
        assert res.min_real_part >= scan - 1e-6
    else:  # none: the reported β maximises the weighted worst real part (concave in β)
        scan = max(np.min(_h_clegg(b, num, den, w).real * weight) for b in betas)
        at = float(np.min(_h_clegg(res.beta, num, den, w).real * weight))
        assert at >= scan - 1e-9 * abs(scan)
    # the high-frequency limit of ω² Re H: H ~ (βn0 + d0 s^k ...) — computed from the series directly
    big = np.array([1e7 * sigma])
    assert res.high_frequency == pytest.approx(
        float((big**2 * _h_clegg(res.beta, num, den, big).real)[0]), rel=1e-5, abs=1e-9
    )
    assert res.satisfied == (res.min_real_part > 1e-9 and res.high_frequency > 0)
    assert not res.satisfied
    assert res.base_stable


def test_hbeta_custom_grid_is_used():
    """On a grid that stops below the band where ``Re H`` turns negative, any β passes the grid test;
    the verdict then rests on the high-frequency limit and the reported worst value is on that grid."""
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0)
    w = np.geomspace(1e-2, 1e-1, 50)
    res = hbeta_condition(loop, omega=w)
    assert res.min_real_part == pytest.approx(_objective(_h_clegg(res.beta, [1.0], [1.0, 1.0], w), w, 1.0))
    assert res.min_real_part != pytest.approx(hbeta_condition(loop).min_real_part, rel=1e-3)


def test_hbeta_unstable_base_reports_without_a_certificate():
    res = hbeta_condition(fh.Loop("1/(s-1)", fh.clegg(0.1), reference=0.0))
    assert (res.satisfied, res.base_stable, res.rho) == (False, False, 1.0)
    assert math.isnan(res.beta)
    assert math.isnan(res.min_real_part)
    assert math.isnan(res.high_frequency)
    assert "not stable" in res.reason


def test_hbeta_partial_reset_within_the_unit_disc_uses_the_same_certificate():
    """``x_r⁺ = γ x_r`` changes ``V`` by ``ρ(γ² - 1) x_r² ≤ 0`` on ``e = 0``: the flow certificate of the
    full reset carries over unchanged for ``|γ| ≤ 1``."""
    full = hbeta_condition(fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0))
    part = hbeta_condition(
        fh.Loop("1/(s+1)", fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=-0.5))
    )
    assert part.satisfied
    assert part.beta == full.beta


@pytest.mark.parametrize(
    ("controller", "match"),
    [
        (fh.clegg(1.0, 0.5), "integer-order"),
        (fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=1.5), "gamma"),
        (fh.ResetController(np.zeros((2, 2)), [1, 1], [1, 1], 0.0, 1.0, fh.ZeroCrossing()), "exactly one"),
        (fh.clegg(1.0, condition=fh.FixedInstants(period=1.0)), "ZeroCrossing"),
        (
            fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), fh.ToValue(1.0, 1, 1.0)),
            "resets to zero",
        ),
        (
            fh.ResetController(
                np.zeros((2, 2)), [1, 1], [1, 1], 0.0, 1.0, fh.ZeroCrossing(), A_R=[[1, 0], [0.5, 0]]
            ),
            "gamma",
        ),
    ],
)
def test_hbeta_refuses_what_the_certificate_does_not_cover(controller, match):
    with pytest.raises(fh.ModelError, match=match):
        hbeta_condition(fh.Loop("1/(s+1)", controller, reference=0.0))


def test_hbeta_refuses_loops_without_reset_and_switched_plants():
    with pytest.raises(fh.ModelError, match="no reset controller"):
        hbeta_condition(fh.Loop("1/(s+1)", fh.pid(1.0, 1.0, 0.0)))
    plant = fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], fh.Schedule((1.0,), (1,)))
    with pytest.raises(fh.ModelError, match="switched"):
        hbeta_condition(fh.Loop(plant, fh.clegg(1.0), reference=0.0))


# ----------------------------------------------------------------------------- Poincaré map
def test_clegg_orbit_is_the_closed_form():
    """``P = 1/(s+1)``, CI, ``r = 1``: after a reset ``x = [1, 0]`` (``y = r``); with ``z = x_p - 1``,
    ``w = x_r - 1``: ``z' = -z + w``, ``w' = -z`` gives ``z = -(2/√3) e^{-t/2} sin(√3 t/2)``, back to 0 at
    ``T = 2π/√3`` with its minimum ``-e^{-π/(3√3)}``: amplitude ``e^{-π/(3√3)}/2``.  Every orbit starts
    at ``[1, 0]``, so the map is constant: multipliers 0."""
    c = poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), t_final=30.0, dt=1e-2)
    assert c.found
    assert c.resets_per_period == 1
    assert c.period == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-12)
    np.testing.assert_allclose(c.post_reset_state, [1.0, 0.0], atol=1e-10)
    assert c.amplitude == pytest.approx(0.5 * math.exp(-math.pi / (3 * math.sqrt(3))), rel=1e-4)
    assert c.multipliers.shape == (2,)
    assert np.max(np.abs(c.multipliers)) < 1e-5
    assert c.residual < 1e-9


def test_clegg_orbit_from_a_guess_and_with_a_gain():
    """``u = k x_r``: ``z' = -z + k w``, ``w' = -z``: eigenvalues ``-1/2 ± j√(k - 1/4)``, period
    ``π/√(k - 1/4)``; the guess path needs no simulation."""
    k = 4.0
    loop = fh.Loop("1/(s+1)", fh.clegg(k))
    c = poincare_limit_cycle(loop, t_guess=1.5, x_guess=np.array([1.0, 0.05]))
    assert c.found
    assert c.resets_per_period == 1
    assert c.period == pytest.approx(math.pi / math.sqrt(k - 0.25), rel=1e-12)
    np.testing.assert_allclose(c.post_reset_state, [1.0, 0.0], atol=1e-10)


def test_no_cycle_without_resets():
    """``r = 0`` from rest: no zero crossing, no orbit; the result says so."""
    c = poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0), t_final=5.0, dt=1e-2)
    assert not c.found
    assert math.isnan(c.period)
    assert c.resets_per_period == 0
    assert c.residual == math.inf
    np.testing.assert_array_equal(c.post_reset_state, [0.0, 0.0])
    assert c.amplitude == 0.0
    assert c.multipliers.size == 0


@pytest.mark.parametrize(
    ("loop", "kwargs", "match"),
    [
        (fh.Loop("1/(s+1)", fh.pid(1.0, 1.0, 0.0)), {"t_final": 1.0, "dt": 0.1}, "zero-crossing"),
        (
            fh.Loop("1/(s+1)", fh.clegg(1.0, condition=fh.FixedInstants(period=1.0))),
            {"t_final": 1.0, "dt": 0.1},
            "zero-crossing",
        ),
        (fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), {"t_final": 1.0, "dt": 0.1}, "integer-order"),
        (
            fh.Loop(fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], fh.Schedule((1.0,), (1,))), fh.clegg(1.0)),
            {"t_final": 1.0, "dt": 0.1},
            "switched",
        ),
        (
            fh.Loop("1/(s+1)", fh.clegg(1.0), reference=("steps", [0.0, 1.0], [1.0, 2.0])),
            {"t_final": 1.0, "dt": 0.1},
            "constant reference",
        ),
        (fh.Loop("1/(s+1)", fh.clegg(1.0)), {"t_guess": 1.0}, "give t_guess and x_guess"),
    ],
)
def test_poincare_refuses_loops_it_does_not_cover(loop, kwargs, match):
    with pytest.raises(fh.ModelError, match=match):
        poincare_limit_cycle(loop, **kwargs)


# ----------------------------------------------------------------------------- harmonic balance
def test_harmonic_balance_of_clegg_on_a_double_lag_is_the_closed_form():
    """``arg N = -π/2 + atan(4/π)`` at every ω, ``arg P = -2 atan ω``: ``-π`` at
    ``ω = tan(π/4 + atan(4/π)/2)``; gain ``|1 + 4j/π| / (ω (1 + ω²))``."""
    hb = harmonic_balance(fh.clegg(1.0), "1/((s+1)^2)")
    wp = math.tan(math.pi / 4 + math.atan(4 / math.pi) / 2)
    assert hb["omega_pi"] == pytest.approx(wp, rel=1e-10)
    assert hb["gain_db"] == pytest.approx(20 * math.log10(CLEGG_GAIN / (wp * (1 + wp**2))), abs=1e-9)
    assert hb["predicted"] == (abs(hb["gain_db"]) < 1.0)


@pytest.mark.parametrize(
    ("offset_db", "predicted"), [(0.0, True), (0.9, True), (-0.9, True), (1.2, False), (-1.2, False)]
)
def test_harmonic_balance_predicts_a_cycle_within_one_db(offset_db, predicted):
    """Scale the plant so that the gain at the phase crossover is ``offset_db``: a cycle is suggested
    within 1 dB of 0 dB."""
    wp = math.tan(math.pi / 4 + math.atan(4 / math.pi) / 2)
    k = 10 ** (offset_db / 20) * wp * (1 + wp**2) / CLEGG_GAIN
    hb = harmonic_balance(fh.clegg(1.0), f"{k!r}/((s+1)^2)")
    assert hb["gain_db"] == pytest.approx(offset_db, abs=1e-9)
    assert hb["predicted"] is predicted or hb["predicted"] == predicted


def test_harmonic_balance_takes_the_first_phase_crossing():
    """``P = 1/(s+1)⁴``: the phase ``arg N - 4 atan ω`` passes ``-180°`` at ``atan ω = (π + arg N)/4``
    and ``-360°`` later; the first is reported."""
    hb = harmonic_balance(fh.clegg(1.0), "1/((s+1)^4)")
    wp = math.tan((math.pi + CLEGG_PHASE) / 4)
    assert hb["omega_pi"] == pytest.approx(wp, rel=1e-10)
    assert hb["gain_db"] == pytest.approx(20 * math.log10(CLEGG_GAIN / (wp * (1 + wp**2) ** 2)), abs=1e-9)


def test_harmonic_balance_without_a_phase_crossing():
    """``P = 1/(s+1)``: the phase stays above ``arg N - 90° > -180°``."""
    hb = harmonic_balance(fh.clegg(1.0), "1/(s+1)")
    assert math.isnan(hb["omega_pi"])
    assert hb["gain_db"] == -math.inf
    assert hb["predicted"] is False


def test_harmonic_balance_on_a_custom_grid():
    """The crossing is bracketed on the given grid only: a grid above it finds nothing."""
    wp = math.tan(math.pi / 4 + math.atan(4 / math.pi) / 2)
    inside = harmonic_balance(fh.clegg(1.0), "1/((s+1)^2)", omega=np.geomspace(wp / 3, wp * 3, 20))
    assert inside["omega_pi"] == pytest.approx(wp, rel=1e-10)
    above = harmonic_balance(fh.clegg(1.0), "1/((s+1)^2)", omega=np.geomspace(wp * 2, wp * 20, 20))
    assert math.isnan(above["omega_pi"])


# ----------------------------------------------------------------------------- DF margins
@pytest.mark.parametrize("k", [0.3, 3.0])
def test_df_margins_of_clegg_on_a_static_gain(k):
    """``N k = k (1 + 4j/π)/(jω)``: ``ω_c = k |1 + 4j/π|``, PM ``= 180° + arg N = 90° + atan(4/π)``."""
    wc, pm = describing_function_margins(fh.clegg(1.0), f"{k!r}")
    assert wc == pytest.approx(k * CLEGG_GAIN, rel=1e-10)
    assert pm == pytest.approx(180.0 + math.degrees(CLEGG_PHASE), abs=1e-9)


def test_df_margins_past_the_phase_crossover_are_negative():
    """``P = k/(s+1)³`` with the crossover beyond ``-180°``: PM ``= 180° + (arg N - 3 atan ω_c) < 0``,
    ``ω_c`` from ``k |1 + 4j/π| = ω (1 + ω²)^{3/2}``."""
    from scipy.optimize import brentq

    k = 20.0
    wc_ref = brentq(lambda w: k * CLEGG_GAIN - w * (1 + w * w) ** 1.5, 1e-3, 1e3, xtol=1e-15)
    wc, pm = describing_function_margins(fh.clegg(1.0), f"{k!r}/((s+1)^3)")
    assert wc == pytest.approx(wc_ref, rel=1e-10)
    pm_ref = 180.0 + math.degrees(CLEGG_PHASE - 3 * math.atan(wc_ref))
    assert pm_ref < 0
    assert pm == pytest.approx(pm_ref, abs=1e-8)


def test_df_margins_without_a_crossover_and_on_a_custom_grid():
    assert describing_function_margins(fh.clegg(1.0), "1e-9/(s+1)") == (
        pytest.approx(math.nan, nan_ok=True),
        math.inf,
    )
    k = 3.0
    wc, _ = describing_function_margins(fh.clegg(1.0), f"{k!r}", omega=np.geomspace(1.0, 10.0, 5))
    assert wc == pytest.approx(k * CLEGG_GAIN, rel=1e-10)
    assert math.isnan(describing_function_margins(fh.clegg(1.0), "3", omega=np.geomspace(10, 100, 5))[0])


@pytest.mark.parametrize("memory", ["restart", "keep"])
def test_df_margins_follow_the_memory_policy(memory):
    """CI^α with ``α = 0.6`` on ``1/s``: the crossover of ``N_memory(ω)/(jω)`` found independently."""
    from scipy.optimize import brentq

    C = fh.clegg(1.0, 0.6)

    def L(w):
        return complex(describing_function(C, [w], memory=memory)[0] / (1j * w))

    wc_ref = brentq(lambda w: abs(L(w)) - 1.0, 1e-2, 1e2, xtol=1e-15)
    wc, pm = describing_function_margins(C, "1/s", memory=memory)
    assert wc == pytest.approx(wc_ref, rel=1e-10)
    assert pm == pytest.approx(180.0 + math.degrees(np.angle(L(wc_ref))), abs=1e-8)
    other = describing_function_margins(C, "1/s", memory="keep" if memory == "restart" else "restart")
    assert other[0] != pytest.approx(wc, rel=1e-3)


@pytest.mark.parametrize("w", [1e-3, 0.7, 2.0, 1e4])
def test_clegg_df_is_its_closed_form(w):
    """``N(ω) = 4/(πω) - j/ω``: magnitude ``|1 + 4j/π|/ω``, phase ``-90° + atan(4/π) = -38.15°``."""
    from frachybrid.reset.describing import clegg_df

    n = complex(clegg_df([w])[0])
    assert n.real == pytest.approx(4 / (math.pi * w), rel=1e-15)
    assert n.imag == pytest.approx(-1 / w, rel=1e-15)
    assert math.degrees(np.angle(n)) == pytest.approx(-90 + math.degrees(math.atan(4 / math.pi)), abs=1e-12)


def test_hbeta_of_a_first_order_reset_element_against_its_transfer_function():
    """FORE ``x_r' = -a x_r + e``, ``u = x_r`` on ``P = 1/(s+1)``, injection in ``x_r'``:
    ``(s + a) x_r = v - y``, ``y = P x_r`` → ``x_r = v/(s + a + P)``; ``H = β y + x_r``.  The
    reset state's own pole makes ``ω² Re H`` depend on both weights (``A_rr = -a``)."""
    a = 2.0
    C = fh.ResetController(-a, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing())
    res = hbeta_condition(fh.Loop("1/(s+1)", C, reference=0.0))
    w = np.geomspace(1e-5 * 2.0, 1e5 * 2.0, 3000)

    def H(beta, w):
        s = 1j * w
        P = 1 / (s + 1)
        xr = 1 / (s + a + P)
        return beta * P * xr + xr

    A = fh.Loop("1/(s+1)", C).matrices(0)["A"]
    sigma = float(np.max(np.abs(np.linalg.eigvals(A))))
    w = np.geomspace(sigma * 1e-5, sigma * 1e5, 3000)
    assert res.min_real_part == pytest.approx(_objective(H(res.beta, w), w, sigma), rel=1e-9)
    big = np.array([1e7 * sigma])
    assert res.high_frequency == pytest.approx(float((big**2 * H(res.beta, big).real)[0]), rel=1e-5)
    assert res.satisfied == (res.min_real_part > 1e-9 and res.high_frequency > 0)


def _pi_fore(kp=1.0, k1=0.8, k2=1.2):
    """A PI state ``x_1' = e`` (kept) and a reset state ``x_2' = -x_2 + e``:
    ``u = kp e + k1 x_1 + k2 x_2``."""
    return fh.ResetController(
        np.diag([0.0, -1.0]), [1.0, 1.0], [k1, k2], kp, 1.0, fh.ZeroCrossing(), A_R=np.diag([1.0, 0.0])
    )


def test_hbeta_of_pi_plus_fore_certificate_is_the_transfer_functions():
    """With ``v`` injected in ``x_2'``: ``y = P k2 v/(s+1) / (1 + P (kp + k1/s + k2/(s+1)))``,
    ``x_2 = (v - y)/(s + 1)``, ``H = β y + x_2``.  The reset state is the second controller state:
    its row must be the one injected and weighted.  (A PI + CI with equal inputs has a base pole at
    0, ``x_1 - x_2``, which the H_β test reports as not stable.)"""
    kp, k1, k2 = 1.0, 0.8, 1.2
    res = hbeta_condition(fh.Loop("1/(s+1)", _pi_fore(kp, k1, k2), reference=0.0))
    assert res.base_stable
    A = fh.Loop("1/(s+1)", _pi_fore(kp, k1, k2)).matrices(0)["A"]
    sigma = float(np.max(np.abs(np.linalg.eigvals(A))))
    w = np.geomspace(sigma * 1e-5, sigma * 1e5, 3000)
    s = 1j * w
    P = 1 / (s + 1)
    y = P * k2 / (s + 1) / (1 + P * (kp + k1 / s + k2 / (s + 1)))
    H = res.beta * y + (1.0 - y) / (s + 1)
    assert res.min_real_part == pytest.approx(_objective(H, w, sigma), rel=1e-9)
    big = np.array([1e7 * sigma])
    sb = 1j * big
    Pb = 1 / (sb + 1)
    yb = Pb * k2 / (sb + 1) / (1 + Pb * (kp + k1 / sb + k2 / (sb + 1)))
    Hb = res.beta * yb + (1.0 - yb) / (sb + 1)
    assert res.high_frequency == pytest.approx(float((big**2 * Hb.real)[0]), rel=1e-5)
    assert not hbeta_condition(fh.Loop("1/(s+1)", fh.pi_ci(1.0, 0.5, 0.6), reference=0.0)).base_stable


def test_hbeta_of_a_marginal_base_is_not_stable():
    """``1/s`` with a Clegg integrator: base poles ``±j`` (real part 0) are not Hurwitz."""
    res = hbeta_condition(fh.Loop("1/s", fh.clegg(1.0), reference=0.0))
    assert res.base_stable is False
    assert res.reason == "base linear loop is not stable"


def test_hbeta_a_sign_flipping_reset_is_covered():
    """``x_r⁺ = -x_r`` (``|γ| = 1``) changes V by ``ρ(γ² - 1) x_r² = 0``: the certificate holds."""
    C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=-1.0)
    assert hbeta_condition(fh.Loop("1/(s+1)", C, reference=0.0)).satisfied


PZT_PLANT = "3e6/(s^2+1810*s+1e6)"


def test_a_fixed_point_with_a_crossing_inside_is_not_an_orbit():
    """The PZT PCI loop resets twice per period.  From the simulated orbit's period and state, the
    one-reset map has a fixed point whose error crosses zero mid-interval (the loop would have
    reset there): it was once reported as a one-reset cycle of another period.  It is rejected;
    the two-reset solve from equal halves does not converge here, so no cycle is claimed."""
    loop = fh.Loop(PZT_PLANT, fh.pi_ci(0.08, 8 / 3 * 1e-4, 1.0))
    sim = poincare_limit_cycle(loop, t_final=0.1, dt=1e-6)
    assert sim.resets_per_period == 2
    guess = poincare_limit_cycle(loop, t_guess=sim.period, x_guess=sim.post_reset_state)
    assert guess.resets_per_period != 1
    if guess.found:
        assert guess.period == pytest.approx(sim.period, rel=1e-9)


def test_crossings_inside_an_interval_follow_the_condition_direction():
    from frachybrid.reset.limitcycle import _crosses_inside

    down_up = np.array([0.0, -1.0, -0.5, 0.5, 1.0, 0.0])
    assert _crosses_inside(down_up, "either")
    assert _crosses_inside(down_up, "rising")
    assert not _crosses_inside(down_up, "falling")
    assert not _crosses_inside(np.array([0.0, 1.0, 2.0, 1e-12, 0.0]), "either")  # ends only
    assert not _crosses_inside(np.array([0.0, 1.0, 1e-15, 1.0, 0.0]), "either")  # a touch within round-off


def test_four_resets_are_enough_to_start_the_map():
    """The Clegg loop resets at 2.418 s and every 3.628 s: four resets by 15 s."""
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0))
    assert len(fh.simulate(loop, 15.0, 1e-2).reset_times) == 4
    c = poincare_limit_cycle(loop, t_final=15.0, dt=1e-2)
    assert c.found is True
    assert c.multipliers.dtype == np.complex128
    none = poincare_limit_cycle(loop, t_final=12.0, dt=1e-2)
    assert none.found is False
    assert none.multipliers.dtype == np.complex128


def test_df_margins_crossover_is_refined_to_round_off():
    wc, _ = describing_function_margins(fh.clegg(1.0), "3")
    assert wc == pytest.approx(3.0 * CLEGG_GAIN, rel=5e-14)


def test_hbeta_with_plant_feedthrough_weights_the_reset_state_in_the_output():
    """``P = (0.5 s + 1)/(s + 1)`` passes ``u = x_r`` straight to ``y``: the output row has a
    ``D_p C_r`` entry on the reset state, so ``C0 = β C_y + e_r`` and ``ω² Re H`` depend on it.
    ``x_r = v/(s + a + P)``, ``y = P x_r``, ``H = β y + x_r``."""
    a = 2.0
    C = fh.ResetController(-a, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing())
    loop = fh.Loop("(0.5*s+1)/(s+1)", C, reference=0.0)
    res = hbeta_condition(loop)
    A = loop.matrices(0)["A"]
    sigma = float(np.max(np.abs(np.linalg.eigvals(A))))

    def H(beta, w):
        s = 1j * w
        P = (0.5 * s + 1) / (s + 1)
        xr = 1 / (s + a + P)
        return beta * P * xr + xr

    w = np.geomspace(sigma * 1e-5, sigma * 1e5, 3000)
    assert res.min_real_part == pytest.approx(_objective(H(res.beta, w), w, sigma), rel=1e-9)
    big = np.array([1e7 * sigma])
    # H = (β P(∞) + 1)/s + O(1/s²) has a constant real part... only its 1/s² term matters here
    h_inf = complex(H(res.beta, big)[0])
    assert res.high_frequency == pytest.approx(float((big[0] ** 2) * h_inf.real), rel=1e-4)


# ------------------------------------------------------------------ the map's own checks (issue 26)
def _steady_post_reset(loop, t_final=40.0, dt=1e-3):
    sim = fh.simulate(loop, t_final, dt)
    ev = [e for e in sim.events if e.kind == "reset"]
    return ev[-1].state_after, np.diff([e.time for e in ev])[-4:]


@pytest.mark.parametrize(
    "reset_map",
    [
        fh.StateFeedbackValue((0.3,), 0.2),  # v = 0.3 x_p + 0.2 r: reads the plant state and r
        fh.CallableValue(lambda ctx: 0.1 * ctx.r - 2.0 * ctx.e + 0.2 * float(ctx.x_p[0])),  # e = 0 there
    ],
)
def test_reset_maps_that_read_the_context_match_the_simulated_orbit(reset_map):
    loop = fh.Loop("1/(s+1)", fh.reset_pi(1.0, 0.1, reset_map=reset_map), reference=2.0)
    c = poincare_limit_cycle(loop, t_final=40.0, dt=1e-3)
    assert c.found
    x_sim, taus = _steady_post_reset(loop)
    np.testing.assert_allclose(c.post_reset_state, x_sim, rtol=0, atol=2e-3)
    assert c.period == pytest.approx(float(np.sum(taus[-c.resets_per_period :])), abs=3e-3)


def test_a_reset_map_that_reads_the_time_is_refused():
    timed = fh.CallableValue(lambda ctx: 0.01 * ctx.t)
    loop = fh.Loop("1/(s+1)", fh.reset_pi(1.0, 0.1, reset_map=timed), reference=2.0)
    with pytest.raises(fh.ModelError, match="may not read the time"):
        poincare_limit_cycle(loop, 1.0, np.array([2.0, 1.0]))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reference": lambda t: 1.0 + 0.0 * t}, "constant reference"),  # a function: not known constant
        ({"disturbance": 0.1}, "without disturbance"),
        ({"noise": lambda t: 0.01 * np.sin(t)}, "without noise"),
    ],
)
def test_inputs_the_map_does_not_model_are_refused(kwargs, match):
    with pytest.raises(fh.ModelError, match=match):
        poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0), **kwargs), t_final=5.0, dt=1e-2)


def test_a_simulation_needs_both_its_horizon_and_step():
    for kw in ({"t_final": 5.0}, {"dt": 0.01}):
        with pytest.raises(fh.ModelError, match="give t_guess and x_guess, or t_final and dt"):
            poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), **kw)
    with pytest.raises(fh.ModelError, match="x_guess must have the loop's 2 states"):
        poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), 3.6, np.zeros(3))


def test_an_equilibrium_is_not_an_orbit():
    """r = 0 from rest: any period closes the map at x = 0, but the error never leaves zero: there is
    no crossing, hence no orbit (it was reported as one, with the guessed period)."""
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0), reference=0.0)
    c = poincare_limit_cycle(loop, 2.0, np.zeros(2))
    assert c.found is False
    assert math.isnan(c.period)
    assert c.resets_per_period == 0
    assert c.amplitude == 0.0
    assert c.residual == math.inf
    assert c.multipliers.dtype == complex
    assert c.multipliers.size == 0
    assert c.post_reset_state.dtype == float
    assert c.post_reset_state.tolist() == [0.0, 0.0]


def test_the_clegg_period_is_exact_to_round_off():
    """1/(s+1) with a Clegg integrator: period 2π/√3 (the closed form) to 1e-13."""
    c = poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), t_final=30.0, dt=1e-2)
    assert abs(c.period - 2 * math.pi / math.sqrt(3)) < 1e-13 * c.period
    assert c.residual < 1e-12


@pytest.mark.parametrize(
    ("es", "direction", "crosses"),
    [
        ([0.0, 1.0, -1.0, 0.0], "either", True),
        ([0.0, 1.0, -1.0, 0.0], "rising", False),
        ([0.0, 1.0, -1.0, 0.0], "falling", True),
        ([0.0, -1.0, 1.0, 0.0], "rising", True),
        ([0.0, -1.0, 1.0, 0.0], "falling", False),
        ([5.0, 1.0, 2.0, -5.0], "either", False),  # the ends are the resets: not inside
        ([0.0, 1.0, 1e-10, 1.0, 0.0], "either", False),  # within 1e-9 of the largest: no sign
        ([0.0, 1.0, -2e-9, 1.0, 0.0], "either", True),
        ([0.0, 1.0, 0.0], "either", False),  # one inner sample: no change
        ([0.0, 1.0, -1.0], "either", False),  # the last sample is the reset itself
        ([-1.0, 1.0, 1.0, 1.0], "either", False),  # nor is the first
        ([0.0, 1e-5, -1e-10, 1e-5, 0.0], "either", True),  # the round-off scale is the data's
        ([0.0, 1e-5, -1e-15, 1e-5, 0.0], "either", False),
        ([0.0, -1.0, 1e-12, -1.0, 0.0], "either", False),  # a value within round-off is no sign
        ([0.0, 1.0, 2.0, 0.0], "rising", False),  # no change of sign at all
        ([0.0, -1.0, -2.0, 0.0], "falling", False),
    ],
)
def test_crossings_strictly_inside_a_flow_interval(es, direction, crosses):
    from frachybrid.reset.limitcycle import _crosses_inside

    assert _crosses_inside(np.array(es), direction) is crosses


def test_harmonic_balance_where_the_phase_rises_through_180_degrees():
    """A lead plant (s+1)^3 with the Clegg DF (phase -90° + atan(4/π)): arg rises through +180°
    at tan((π - arg N)/3); the first crossing is found with its own branch of the phase."""
    arg_n = -math.pi / 2 + math.atan(4 / math.pi)
    hb = harmonic_balance(fh.clegg(1.0), "(s+1)^3")
    assert hb["omega_pi"] == pytest.approx(math.tan((math.pi - arg_n) / 3), rel=1e-10)


def test_harmonic_balance_finds_a_crossing_up_to_1e4_rad_s_and_in_a_grids_last_interval():
    arg_n = -math.pi / 2 + math.atan(4 / math.pi)
    w_pi = 5000 * math.tan((math.pi + arg_n) / 3)  # about 5.4e3 rad/s
    hb = harmonic_balance(fh.clegg(1.0), "1/(s/5000+1)^3")
    assert hb["omega_pi"] == pytest.approx(w_pi, rel=1e-10)
    last = harmonic_balance(fh.clegg(1.0), "1/(s/5000+1)^3", np.array([10.0, 100.0, 1000.0, 9000.0]))
    assert last["omega_pi"] == pytest.approx(w_pi, rel=1e-10)
    with pytest.raises(fh.ModelError, match=r"^plant: "):
        harmonic_balance(fh.clegg(1.0), object())


def test_df_margins_find_a_crossover_up_to_1e5_rad_s_to_round_off():
    """Clegg on a static gain k: |N| k = k |1 + 4j/π| / ω = 1 at ω = k |1 + 4j/π| (5011 rad/s for
    k = 3100: above 3000, on the default grid's last decades, and in a custom grid's last interval)."""
    k = 3100.0
    wc_exact = k * abs(1 + 4j / math.pi)
    wc, pm = describing_function_margins(fh.clegg(1.0), f"{k}")
    assert abs(wc - wc_exact) <= 4e-15 * wc_exact
    assert pm == pytest.approx(math.degrees(math.atan(4 / math.pi)) + 90.0, abs=1e-9)
    wc2, _ = describing_function_margins(fh.clegg(1.0), f"{k}", omega=np.array([1.0, 10.0, 100.0, 1e4]))
    assert abs(wc2 - wc_exact) <= 4e-15 * wc_exact


def test_an_orbits_error_leaves_zero_beyond_the_states_round_off():
    from frachybrid.reset.limitcycle import _leaves_zero

    one = np.array([0.5])
    assert _leaves_zero(np.array([0.0, 2e-12, 0.0]), one) is True
    assert _leaves_zero(np.array([0.0, 5e-13, 0.0]), one) is False
    assert _leaves_zero(np.array([0.0, 1e-12, 0.0]), one) is False  # exactly at the level: not beyond
    big = np.array([100.0, -3.0])
    assert _leaves_zero(np.array([0.0, 5e-11, 0.0]), big) is False  # 1e-12 of the state's 100
    assert _leaves_zero(np.array([0.0, 2e-10, 0.0]), big) is True
    assert _leaves_zero(np.array([5.0, 0.0, 0.0, -5.0]), one) is False  # the ends are the resets


# ------------------------------------------------------------- H_β: the interval of β, exactly
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from frachybrid.reset.hbeta import feasible_betas  # noqa: E402

_floats = st.one_of(st.just(0.0), st.floats(1e-3, 1e3), st.floats(-1e3, -1e-3))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_floats, _floats), min_size=1, max_size=12))
def test_feasible_betas_is_exactly_the_set_meeting_every_constraint(rows):
    """Every β inside the interval meets ``β a + b > 0`` for every row; just outside an end, the
    row that sets it fails."""
    a, b = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
    lo, hi = feasible_betas(a, b)
    if lo < hi:
        inside = [lo + (hi - lo) * f for f in (0.25, 0.5, 0.75)] if math.isfinite(hi - lo) else []
        inside += [lo + 1.0] if math.isfinite(lo) and not math.isfinite(hi) else []
        inside += [hi - 1.0] if math.isfinite(hi) and not math.isfinite(lo) else []
        inside += [0.0] if not (math.isfinite(lo) or math.isfinite(hi)) else []
        for x in inside:
            assert np.all(x * a + b > 0)
    for end, side in ((lo, -1.0), (hi, 1.0)):
        if math.isfinite(end):
            x = end + side * 1e-6 * max(1.0, abs(end))
            assert np.any(x * a + b <= 0)
    if np.any((a == 0) & (b <= 0)):
        assert not lo < hi
    # complete: any β that meets every constraint lies inside (candidates: between sorted roots)
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.sort((-b / a)[a != 0])
    candidates = [0.0, 1e6, -1e6]
    candidates += [float(x) for x in (roots[:-1] + roots[1:]) / 2] if roots.size > 1 else []
    candidates += [float(r) + 1.0 for r in roots] + [float(r) - 1.0 for r in roots]
    for x in candidates:
        if np.all(x * a + b > 1e-9 * (np.abs(x * a) + np.abs(b))):  # inside, past rounding
            assert lo < x < hi


def _clegg_constraints(num, den, w, sigma):
    """``Re H_β = β Re(N/(sD + N)) + Re(D/(sD + N))`` for a Clegg integrator on ``N/D``: the slopes and
    offsets of the grid conditions, weighted by ``1 + ω²/σ²``."""
    s = 1j * w
    n, d, q = (
        np.polyval(num, s),
        np.polyval(den, s),
        np.polyval(np.polyadd(np.polymul([1.0, 0.0], den), num), s),
    )
    weight = 1.0 + (w / sigma) ** 2
    return (n / q).real * weight, (d / q).real * weight


@pytest.mark.parametrize(
    ("P", "num", "den"),
    [
        ("1/(s+1)", [1.0], [1.0, 1.0]),
        ("(s+3)/(s^2+2*s+2)", [1.0, 3.0], [1.0, 2.0, 2.0]),
        ("(2*s+1)/(s^2+0.5*s+4)", [2.0, 1.0], [1.0, 0.5, 4.0]),
        ("(0.2*s+5)/(s^2+s+6)", [0.2, 5.0], [1.0, 1.0, 6.0]),
    ],
)
def test_hbeta_beta_lies_in_the_interval_computed_from_the_transfer_function(P, num, den):
    """The verdict is satisfied exactly when the β interval of the grid and high-frequency
    conditions, computed here from ``(β N + D)/(s D + N)``, is not empty, and the reported β lies in
    it and maximises the normalised worst real part there (a fine scan inside the interval)."""
    res = hbeta_condition(fh.Loop(P, fh.clegg(1.0), reference=0.0))
    sigma = float(np.max(np.abs(np.roots(np.polyadd(np.polymul([1.0, 0.0], den), num)))))
    w = np.geomspace(sigma * 1e-5, sigma * 1e5, 3000)
    a, b = _clegg_constraints(num, den, w, sigma)
    # the high-frequency condition: ω² Re H at ω = 1e7 σ (its limit to about 1e-7)
    big = np.array([1e7 * sigma])
    ca, cb = (v * big**2 / (1.0 + (big / sigma) ** 2) for v in _clegg_constraints(num, den, big, sigma))
    lo, hi = feasible_betas(np.append(a, ca), np.append(b, cb))
    assert res.satisfied == (lo < hi)
    if res.satisfied:
        assert lo < res.beta < hi
        inner = np.linspace(lo, hi, 2003)[1:-1] if math.isfinite(hi - lo) else None
        if inner is not None:
            scan = max(_objective(_h_clegg(x, num, den, w), w, sigma) for x in inner)
            assert res.min_real_part >= scan - 1e-8


def test_hbeta_fails_on_the_grid_with_a_positive_high_frequency_limit():
    """A FORE ``x_r' = -a x_r + e`` (``a = 0.0997``) on ``P = N/D`` with a lightly damped zero pair:
    ``H = (β N + D)/((s + a) D + N)``, computed here.  ``ω² Re H → a > 0`` for every β, but no β makes
    ``Re H`` positive on the whole grid (the interval of the grid conditions is empty), so the test
    fails although the high-frequency condition holds."""
    a = 0.299 / 3
    num = [1.09, 1.09 * 0.299, 1.09 * 5.96]
    den = np.polymul(np.polymul([1.0, 7.83], [1.0, 1.0, 1.0]), [1.0, 1.0])
    P = "1.09*(s^2+0.299*s+5.96)/((s+7.83)*(s^2+s+1)*(s+1))"
    C = fh.ResetController(-a, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing())
    res = hbeta_condition(fh.Loop(P, C, reference=0.0))
    A = fh.Loop(P, C).matrices(0)["A"]
    sigma = float(np.max(np.abs(np.linalg.eigvals(A))))
    w = np.geomspace(sigma * 1e-5, sigma * 1e5, 3000)
    s = 1j * w
    n, d = np.polyval(num, s), np.polyval(den, s)
    q = (s + a) * d + n
    weight = 1.0 + (w / sigma) ** 2
    lo, hi = feasible_betas((n / q).real * weight, (d / q).real * weight)
    assert not lo < hi  # no β meets the grid conditions
    assert res.high_frequency == pytest.approx(a, rel=1e-9)  # ω² Re H → a: the leading terms
    assert res.base_stable
    assert not res.satisfied
    assert res.min_real_part < 0


def test_hbeta_with_a_zero_high_frequency_limit_is_not_satisfied_even_where_the_grid_passes():
    """On a grid that stops before ``Re H`` turns negative, some β passes the grid condition; a Clegg
    integrator on a relative-degree-2 plant has ``ω² Re H → 0`` for every β, so the strict condition
    fails and the verdict is not satisfied."""
    loop = fh.Loop("1/(s+1)^2", fh.clegg(1.0), reference=0.0)
    res = hbeta_condition(loop, omega=np.geomspace(1e-3, 1e-1, 200))
    assert res.min_real_part > 1e-3
    assert res.high_frequency == 0.0
    assert not res.satisfied


def test_best_beta_searches_past_a_finite_end_of_an_unbounded_interval():
    """Only ``β < -1e5`` is allowed and the objective peaks at ``β = -3e5``: the search runs from
    ``BETA_RANGE`` times the finite end below it up to that end, and finds the peak."""
    from frachybrid.reset.hbeta import _best_beta

    a, b = np.array([-1.0]), np.array([-1e5])

    def worst(x):
        return 1.0 / (1.0 + ((x + 3e5) / 3e5) ** 2)

    beta = _best_beta(a, b, -1.0, -1e5, worst)
    assert beta == pytest.approx(-3e5, rel=1e-6)
    # and from below: only β > 2 allowed, the peak at 50
    beta = _best_beta(
        np.array([1.0]), np.array([-2.0]), 1.0, -2.0, lambda x: 1.0 / (1.0 + ((x - 50) / 50) ** 2)
    )
    assert beta == pytest.approx(50.0, rel=1e-6)


# ------------------------------------------------------------- the Poincaré map's starting guesses
LAG2 = "1/(s^2+0.5*s+1)"  # second order: the post-reset velocity differs from reset to reset


def _simulated_resets(loop, t_final, dt, memory=None):
    return [e for e in fh.simulate(loop, t_final, dt, memory=memory).events if e.kind == "reset"]


def test_guesses_are_the_last_simulated_resets():
    """One and two resets per period start from the post-reset state one and two resets back and
    the intervals since, read from a simulation made here (its transient makes each reset differ)."""
    from frachybrid.reset.limitcycle import _guesses

    loop = fh.Loop(LAG2, fh.clegg(1.0))
    ev = _simulated_resets(loop, 20.0, 1e-3)
    times = np.array([e.time for e in ev])
    g = _guesses(loop, 3, None, None, 20.0, 1e-3)
    for k in (1, 2):
        assert np.array_equal(g[k][0], ev[-1 - k].state_after)
        assert np.allclose(g[k][1], np.diff(times[-1 - k :]), rtol=0, atol=1e-12)
    assert not np.allclose(ev[-2].state_after, ev[-3].state_after)  # the check can tell them apart


def test_guesses_from_a_given_period_split_it_in_two():
    from frachybrid.reset.limitcycle import _guesses

    x = np.array([1.0, -0.5, 0.0])
    g = _guesses(fh.Loop(LAG2, fh.clegg(1.0)), 3, 3.0, x, None, None)
    assert np.array_equal(g[1][1], [3.0])
    assert np.array_equal(g[2][1], [1.5, 1.5])
    assert np.array_equal(g[1][0], x)
    assert np.array_equal(g[2][0], x)


def test_diffusive_guesses_replay_the_simulated_resets_on_the_modes():
    """Under a diffusive memory the reset instants of the simulation (made here with that memory:
    dc-jump's instants differ from the default policy's) are replayed on the modes; back in the
    loop's coordinates the replayed post-reset states are the simulated ones."""
    from frachybrid.reset.limitcycle import _diffusive_guesses, _ResetToReset

    loop = fh.Loop(LAG2, fh.clegg(1.0, 0.75))
    memory = fh.Diffusive("dc-jump")
    ev = _simulated_resets(loop, 20.0, 1e-3, memory)
    times = np.array([e.time for e in ev])
    assert not np.allclose(times[:4], [e.time for e in _simulated_resets(loop, 20.0, 1e-3)][:4])
    rmap = _ResetToReset.of(loop, memory, 20.0, 1e-3)
    g = _diffusive_guesses(loop, rmap, memory, 20.0, 1e-3)
    for k in (1, 2):
        assert np.allclose(rmap.to_x(g[k][0]), ev[-1 - k].state_after, rtol=0, atol=1e-9)
        assert np.allclose(g[k][1], np.diff(times[-1 - k :]), rtol=0, atol=1e-12)
    assert not np.allclose(ev[-2].state_after, ev[-3].state_after)


@pytest.mark.parametrize(("t_final", "enough"), [(7.0, False), (9.0, True)])  # resets at 6.43, 7.79, 10.7
def test_diffusive_guesses_need_four_resets(t_final, enough):
    from frachybrid.reset.limitcycle import _diffusive_guesses, _ResetToReset

    loop = fh.Loop(LAG2, fh.clegg(1.0, 0.75))
    memory = fh.Diffusive("dc-jump")
    assert len(_simulated_resets(loop, t_final, 1e-3, memory)) == (4 if enough else 3)
    rmap = _ResetToReset.of(loop, memory, t_final, 1e-3)
    assert (_diffusive_guesses(loop, rmap, memory, t_final, 1e-3) is not None) == enough


def test_df_margins_find_a_crossover_on_a_narrow_resonance():
    """``P = k s ω0²/(s² + 2ζω0 s + ω0²)`` with a Clegg integrator: ``|N P| = 1.62 k`` far below the
    resonance, so ``|N P|`` crosses 1 only on the resonance peak (ζ = 0.01, ω0 = 100 rad/s, a band
    about 1 % wide), which the default grid must bracket.  The reference crossing is found here on a
    dense grid around ω0 from the closed-form DF."""
    from scipy.optimize import brentq

    k, z, w0 = 0.0148, 0.01, 100.0
    plant = f"{k * w0**2}*s/(s^2+{2 * z * w0}*s+{w0**2})"

    def gain(w):
        s = 1j * w
        return np.abs((1 + 4j / math.pi) / s * k * w0**2 * s / (s**2 + 2 * z * w0 * s + w0**2))

    w = np.linspace(90.0, 110.0, 200_001)
    above = gain(w) > 1
    assert above.any()
    assert gain(np.array([1e-3, 1.0, 1e4])).max() < 1
    i = int(np.argmax(above))
    wc_ref = brentq(lambda x: gain(np.array([x]))[0] - 1, w[i - 1], w[i], xtol=1e-13)
    wc, _ = describing_function_margins(fh.clegg(1.0), plant)
    assert wc == pytest.approx(wc_ref, rel=1e-12)
