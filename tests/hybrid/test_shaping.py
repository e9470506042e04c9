"""A shaping filter C_s in the reset-trigger path: resets at the zero crossings of C_s e, in the
simulator, the HOSIDFs, the pseudo-sensitivity, the Poincaré map, the sampler and scenario files."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.errors import ModelError
from frachybrid.reset.describing import linear_reset_hosidf, periodic_restart_hosidf, reset_phase
from frachybrid.scenario.build import build_controller
from frachybrid.scenario.files import parse

LEAD, LAG = "(s/0.5+1)/(s/50+1)", "1/(s/2+1)"


@pytest.mark.parametrize("shaping", [LEAD, LAG])
def test_resets_are_the_zero_crossings_of_the_shaped_error(shaping: str) -> None:
    C = fh.fore(1.0, 0.0).with_shaping(shaping)
    res = fh.simulate(fh.Loop("1/(s*(s+1))", C, reference=lambda t: np.sin(2 * t)), 20.0, 1e-3)
    t, first = np.unique(res.t, return_index=True)
    tt = np.arange(0.0, 20.0, 1e-4)
    es = fh.lsim(fh.tf(shaping), np.interp(tt, t, res.e[first]), tt).y  # C_s e, independently
    assert res.reset_times.size >= 10
    assert np.max(np.abs(np.interp(res.reset_times, tt, es))) <= 1e-4 * np.max(np.abs(es))
    unshaped = fh.simulate(
        fh.Loop("1/(s*(s+1))", fh.fore(1.0, 0.0), reference=lambda t: np.sin(2 * t)), 20.0, 1e-3
    )
    assert abs(unshaped.reset_times[-1] - res.reset_times[-1]) > 0.05  # the trigger really moved


def test_reset_phase_is_the_filters_phase() -> None:
    C = fh.fore(1.0).with_shaping("1/(s+1)")  # -45° at 1 rad/s, -atan(3) at 3
    assert np.allclose(reset_phase(C, [1.0, 3.0]), [math.pi / 4, math.atan(3.0)], rtol=1e-12)
    assert np.all(reset_phase(fh.fore(1.0), [1.0, 3.0]) == 0)


@pytest.mark.parametrize(
    "element",
    [
        fh.fore(1.0, 0.0).with_shaping(LEAD),
        fh.cglp(1.0, 30.0, 0.2).with_shaping(LAG),
        fh.sore(2.0, 0.5, 0.3).with_shaping(LEAD),
    ],
    ids=["FORE lead", "CgLp lag", "GSORE lead"],
)
def test_closed_form_hosidf_with_shaping_equals_the_half_period_solution(element: fh.ResetController) -> None:
    w = [0.7, 3.0]
    closed = linear_reset_hosidf(element, w, 5)
    half = periodic_restart_hosidf(element, w, [1, 3, 5], tol=1e-7)  # the FDE solver: independent
    assert np.allclose(closed, half, atol=1e-6 * np.max(np.abs(closed)), rtol=0)
    assert np.all(fh.hosidf(element, w, n=[2, 4]) == 0)


def test_shaped_hosidf_against_the_simulated_steady_state() -> None:
    C = fh.fore(1.0, 0.0).with_shaping(LEAD)
    closed = fh.hosidf(C, [0.7, 3.0], n=[1, 3, 5])
    sim = fh.describing_function(C, [0.7, 3.0], "numerical", 5, "restart", points_per_period=16000, tol=1e-5)
    assert np.allclose(closed, sim, atol=2e-4 * np.max(np.abs(closed)), rtol=0)
    frac = fh.fore(2.0, 0.3, alpha=0.6).with_shaping("(s+1)/(s+3)")  # fractional: the half period
    half = fh.hosidf(frac, [3.0], n=[1, 3], tol=1e-8)
    sim = fh.describing_function(frac, [3.0], "numerical", 3, "restart", points_per_period=4000, tol=1e-4)
    assert np.allclose(half, sim, atol=5e-4 * np.max(np.abs(half)), rtol=0)


@pytest.mark.parametrize(("shaping", "omega"), [(LEAD, 2.0), (LAG, 0.5), (LAG, 5.0)])
def test_pseudo_sensitivity_with_shaping_against_the_simulator(shaping: str, omega: float) -> None:
    C = fh.fore(1.0, 0.0).with_shaping(shaping)
    ps = fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", C), [omega])
    T = 2 * math.pi / omega
    res = fh.simulate(
        fh.Loop("1/(s*(s+1))", C, reference=lambda t: np.sin(omega * t)), 40 * T, T / 2000, memory="keep"
    )
    peak = float(np.max(np.abs(res.e[res.t >= 39 * T])))
    assert ps.two_resets[0]
    assert np.count_nonzero(res.reset_times >= 39 * T) == 2
    assert ps.magnitude[0] == pytest.approx(peak, rel=1e-4)


def test_pseudo_sensitivity_flags_more_resets_with_shaping() -> None:
    C = fh.fore(1.0, 0.0).with_shaping(LEAD)
    ps = fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", C), [0.5])
    T = 4 * math.pi
    res = fh.simulate(
        fh.Loop("1/(s*(s+1))", C, reference=lambda t: np.sin(0.5 * t)), 40 * T, T / 2000, memory="keep"
    )
    assert not ps.two_resets[0]
    assert ps.resets_per_period[0] == np.count_nonzero(res.reset_times >= 39 * T) == 6


def test_poincare_limit_cycle_with_a_shaped_trigger() -> None:
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0).with_shaping("1/(s/3+1)"), reference=1.0)
    pc = fh.poincare_limit_cycle(loop, t_final=40.0, dt=1e-3)
    res = fh.simulate(loop, 60.0, 1e-3)
    gaps = np.diff(res.reset_times[-7:])
    assert pc.found
    assert pc.resets_per_period == 2
    assert pc.period == pytest.approx(gaps[-1] + gaps[-2], rel=1e-6)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: fh.fore(1.0).with_shaping("s+1"), "improper"),
        (lambda: fh.fore(1.0).with_shaping("2"), "static gain"),
        (lambda: fh.fore(1.0).with_shaping("exp(-s)/(s+1)"), "delay"),
        (
            lambda: fh.ResetController(0, 1, 1, 0, condition=fh.FixedInstants(1.0), shaping="1/(s+1)"),
            "FixedInstants",
        ),
        (
            lambda: fh.hbeta_condition(fh.Loop("1/(s+1)", fh.clegg().with_shaping("1/(s+1)"))),
            "shaping filter",
        ),
    ],
)
def test_refusals(make, match) -> None:
    with pytest.raises(ModelError, match=match):
        make()


def test_scenario_files_take_a_shaping_filter() -> None:
    spec = {"name": "t", "plant": {"model": "1/(s+1)"}}
    s = parse(
        {
            **spec,
            "controller": {"kind": "cglp", "omega_r": 1.0, "omega_f": 30.0, "gamma": 0.2, "shaping": LAG},
        }
    )
    assert str(build_controller(s.controller).shaping) == str(fh.tf(LAG))
    bad = {"kind": "clegg", "shaping": LAG, "condition": {"kind": "periodic", "period": 1.0}}
    with pytest.raises(fh.ScenarioError, match="zero_crossing"):
        parse({**spec, "controller": bad})
    with pytest.raises(fh.ScenarioError, match="improper"):
        parse({**spec, "controller": {"kind": "clegg", "shaping": "s+1"}})
