"""Diffusive reset states in discrete time (frachybrid.discrete.diffusive): the first-order sections
against closed forms, the sampled integral against exact product integration, each reset rule
against its closed form, the C against the Python, and the memory's bad inputs."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.special import gamma

import frachybrid as fh
from frachybrid.discrete.diffusive import DIFFUSIVE_MEMORY, diffusive_filter, rule_of
from frachybrid.errors import ModelError
from frachybrid.hybrid.diffusive import diffusive_modes
from tests.discrete.test_discrete import E, _lines, _run_c, needs_cc
from tests.timesim.reference import order_of

ORDERS = (0.3, 0.5, 0.7, 1.5)


def _run(f, v):
    s, x = f.initial_state(), np.empty(len(v))
    for k, vk in enumerate(v):
        x[k], s = f.step(float(vk), s)
    return x


def _product_integral(alpha, v, Ts):
    """``I^α`` at the samples of the piecewise-linear interpolant of ``v`` (from its first sample),
    exactly: the product-trapezoid weights (Diethelm, Ford and Freed 2002)."""
    n = np.arange(len(v), dtype=float)
    out = np.empty(len(v))
    out[0] = 0.0
    for m in range(1, len(v)):
        j = n[1:m]
        a = np.empty(m + 1)
        a[0] = (m - 1) ** (alpha + 1) - (m - alpha - 1) * m**alpha
        a[1:m] = (m - j + 1) ** (alpha + 1) - 2 * (m - j) ** (alpha + 1) + (m - j - 1) ** (alpha + 1)
        a[m] = 1.0
        out[m] = Ts**alpha / gamma(alpha + 2) * float(a @ v[: m + 1])
    return out


def test_each_mode_is_the_exact_first_order_hold_step():
    """Against the closed forms ``a = e^{-ξT}``, ``b1 = 1/ξ - (1 - a)/(ξ² T)``, ``b0 = (1 - a)/ξ - b1``
    where they are accurate (``ξT`` in [1e-2, 30])."""
    f = diffusive_filter(0.6, 1e-3, 50.0)
    xT = f.xi * f.Ts
    k = (xT > 1e-2) & (xT < 30)
    assert k.sum() > 10
    xi, T = f.xi[k], f.Ts
    a = np.exp(-xi * T)
    b1 = 1 / xi - (1 - a) / (xi**2 * T)
    np.testing.assert_allclose(f.a[k], a, rtol=1e-13)
    np.testing.assert_allclose(f.b1[k], b1, rtol=1e-10)
    np.testing.assert_allclose(f.b0[k], (1 - a) / xi - b1, rtol=1e-10)
    np.testing.assert_allclose(f.b0[0] + f.b1[0], T, rtol=1e-14)  # the ξ = 0 mode: the trapezoid


@pytest.mark.parametrize("alpha", ORDERS)
def test_a_ramp_is_integrated_to_the_quadrature_error(alpha):
    """A linear input is held exactly: what is left is the kernel's quadrature (tol = 1e-9)."""
    Ts = 1e-2
    t = np.arange(1001) * Ts
    x = _run(diffusive_filter(alpha, Ts, 20.0, 1e-9), t)
    exact = t ** (1 + alpha) / math.gamma(2 + alpha)
    assert np.max(np.abs(x - exact)) <= 1e-8 * np.max(exact)


@pytest.mark.parametrize("alpha", ORDERS)
def test_the_sampled_integral_is_second_order(alpha):
    """``I^α t² = 2 t^{2+α}/Γ(3+α)``: the hold's interpolation error, order 2 in Ts."""
    errs, steps = [], [2e-2, 1e-2, 5e-3]
    for Ts in steps:
        t = np.arange(round(10 / Ts) + 1) * Ts
        x = _run(diffusive_filter(alpha, Ts, 20.0, 1e-10), t**2)
        exact = 2 * t ** (2 + alpha) / math.gamma(3 + alpha)
        errs.append(np.max(np.abs(x - exact)) / np.max(exact))
    assert order_of(errs, steps) == pytest.approx(2.0, abs=0.05)


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.7])
@pytest.mark.parametrize("t_over_h", [1.0, 10.0, 100.0])
def test_beyond_the_horizon_the_kernel_error_grows_as_stated(alpha, t_over_h):
    """The module docstring: relative kernel error about ``tol (t/horizon)^{2-α}`` (at most)."""
    H, tol = 10.0, 1e-7
    xi, w = diffusive_modes(alpha, H, 1e-3, tol)
    t = t_over_h * H
    err = abs(np.sum(w * np.exp(-xi * t)) / (t ** (alpha - 1) / math.gamma(alpha)) - 1)
    assert err <= tol * t_over_h ** (2 - alpha)


# ----------------------------------------------------------------------------- resets, open loop
TS = 1e-3
SINE = np.sin(2 * np.pi * 1.3 * np.arange(2400) * TS) + 0.2  # sign changes at irregular samples


@pytest.mark.parametrize("alpha", [0.4, 0.75])
@pytest.mark.parametrize("memory", ["diffusive-erase", "diffusive-dc-jump", "diffusive-scale"])
def test_a_sampled_clegg_resets_as_its_rule_says(alpha, memory):
    """A CI^α reset to zero at the samples where ``e`` changes sign: under erase (and scale, which
    at ``x⁺ = 0`` is erase) ``x = I^α_{t_k}[e]`` (the restart); under dc-jump
    ``x = I^α[e](t) - I^α[e](t_k)`` (keep): each to the quadrature's 1e-9, against exact product
    integration of the held input (which, from the zero state, rises from 0 one sample before the
    first: the filters' convention, as a trapezoid's first step ``Ts/2 · e_0``)."""
    Cd = fh.discretize(fh.clegg(1.0, alpha), TS, memory=memory, horizon=10.0, tol=1e-10)
    u, fired = Cd.simulate(SINE)
    assert fired.size >= 5
    edges = [0, *fired.tolist(), SINE.size]
    ref = np.empty_like(SINE)
    whole = _product_integral(alpha, np.concatenate([[0.0], SINE]), TS)[1:]
    for k0, k1 in itertools.pairwise(edges):
        if rule_of(memory) == "dc-jump" or k0 == 0:
            ref[k0:k1] = whole[k0:k1] - (whole[k0] if k0 else 0.0)
        else:
            ref[k0:k1] = _product_integral(alpha, SINE[k0:], TS)[: k1 - k0]
    assert np.max(np.abs(u - ref)) <= 1e-8 * np.max(np.abs(ref))


def test_project_puts_the_jump_into_the_fastest_modes_which_undo_it():
    """A reset to zero under project: at the sample ``x = 0``, and within a few samples ``x`` is back
    to the unreset integral (the jump lived in modes faster than the sampling)."""
    Cd = fh.discretize(fh.clegg(1.0, 0.5), TS, memory="diffusive-project", horizon=10.0)
    u, fired = Cd.simulate(SINE)
    k = int(fired[0])
    assert u[k] == pytest.approx(0.0, abs=1e-12)
    free = _product_integral(0.5, np.concatenate([[0.0], SINE]), TS)[1:]
    assert abs(u[k + 3] - free[k + 3]) <= 1e-3 * abs(free[k + 3])


def test_a_partial_reset_tells_the_rules_apart():
    """FORE γ = 0.5 at α = 0.6: scale halves the whole history, dc-jump only offsets it, erase
    forgets it; the three differ after the first reset and agree before it."""
    out = {m: fh.discretize(fh.fore(50.0, 0.5, alpha=0.6), TS, memory=m, horizon=10.0).simulate(SINE)
           for m in ("diffusive-erase", "diffusive-scale", "diffusive-dc-jump")}  # fmt: skip
    k = int(out["diffusive-erase"][1][0])
    us = [u for u, _ in out.values()]
    for a in us[1:]:
        np.testing.assert_allclose(a[:k], us[0][:k], rtol=0, atol=1e-15)
    for i in range(3):
        for j in range(i + 1, 3):
            assert np.max(np.abs(us[i][k + 1 :] - us[j][k + 1 :])) > 1e-3 * np.max(np.abs(us[0]))


def test_a_diffusive_policy_instance_and_its_name_give_the_same_controller():
    a = fh.discretize(fh.clegg(1.0, 0.5), TS, memory=fh.Diffusive("scale", tol=1e-6), horizon=5.0)
    b = fh.discretize(fh.clegg(1.0, 0.5), TS, memory="diffusive-scale", horizon=5.0, tol=1e-6)
    assert a.memory == b.memory == "diffusive-scale"
    assert a.rule == "scale"
    np.testing.assert_array_equal(a.simulate(SINE)[0], b.simulate(SINE)[0])
    assert fh.discretize(fh.clegg(1.0, 0.5), TS, memory="diffusive").rule == "erase"


def test_the_default_horizon_is_a_million_samples():
    from frachybrid.discrete.reset import HORIZON_SAMPLES

    Cd = fh.discretize(fh.clegg(1.0, 0.5), TS, memory="diffusive-erase")
    assert Cd.horizon == pytest.approx(TS * HORIZON_SAMPLES)


@pytest.mark.parametrize("rule", ["erase", "dc-jump"])
def test_the_sampled_loop_converges_to_the_continuous_diffusive_loop(rule):
    """With the plant between samples (zero-order hold), the sampled diffusive controller's loop
    approaches the continuous one as Ts falls (first order: the hold and the reset's timing)."""
    C = fh.clegg(1.0, 0.5)
    ref = fh.simulate(fh.Loop("1/(s+1)", C, reference=np.sin), 6.0, 1e-4, memory=fh.Diffusive(rule))
    errs = []
    for Ts in (2e-3, 1e-3, 5e-4):
        Kd = fh.discretize(C, Ts, memory=f"diffusive-{rule}", horizon=50.0)
        r = fh.simulate(fh.Loop("1/(s+1)", Kd, reference=np.sin), 6.0, 1e-4)
        errs.append(float(np.max(np.abs(r.y - np.interp(r.t, ref.t, ref.y)))))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 2e-3


# ----------------------------------------------------------------------------- C
C_CASES = {
    "CI^0.5": lambda: fh.clegg(1.0, 0.5),
    "CI^1.5": lambda: fh.clegg(1.0, 1.5),
    "Clegg": lambda: fh.clegg(1.0, 1.0),
    "PI^0.7+CI^0.7": lambda: fh.pi_ci(0.08, 8 / 3 * 1e-4, 0.5, alpha=0.7),
    "FORE partial α=0.6": lambda: fh.fore(500.0, 0.5, alpha=0.6),
    "fractional CgLp (coupled)": lambda: fh.cglp(300.0, 3e4, 0.2, alpha=0.6),
}


@needs_cc
@pytest.mark.parametrize("dtype", ["double", "float"])
@pytest.mark.parametrize("memory", DIFFUSIVE_MEMORY[1:])
@pytest.mark.parametrize("name", list(C_CASES))
def test_generated_c_runs_each_diffusive_rule_as_python_does(tmp_path, dtype, memory, name):
    Cd = fh.discretize(C_CASES[name](), 1e-5, memory=memory, horizon=1.0)
    r = np.ones_like(E)
    uc = _run_c(Cd, dtype, tmp_path, _lines(E, r))
    u, fired = Cd.simulate(E, r, dtype=np.float32 if dtype == "float" else np.float64)
    assert fired.size >= 4
    tol = 1e-12 if dtype == "double" else 1e-5
    assert np.max(np.abs(uc - u)) <= tol * np.max(np.abs(u))


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"memory": "diffusive-forget"}, "diffusive-forget"),
        ({"memory": "keep", "horizon": 10.0}, "horizon applies to a diffusive memory"),
        ({"memory": "restart", "tol": 1e-6}, "tol applies to a diffusive memory"),
        ({"memory": "diffusive", "horizon": 1e-4}, "horizon"),
        ({"memory": "diffusive", "tol": 0.0}, "tol"),
        ({"memory": fh.Diffusive("scale"), "tol": 1e-6}, "give the tolerance once"),
    ],
)
def test_bad_diffusive_settings_are_refused_by_name(kwargs, match):
    with pytest.raises(ModelError, match=match):
        fh.discretize(fh.clegg(1.0, 0.5), TS, **kwargs)


def test_an_order_outside_the_open_interval_is_refused():
    with pytest.raises(ModelError, match="alpha"):
        diffusive_filter(2.0, TS, 10.0)
