"""The diffusive representation of fractional states (frachybrid.hybrid.diffusive): the quadrature
against the exact kernel, the loop against Mittag-Leffler, and what each reset rule is."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymittagleffler import mittag_leffler

import frachybrid as fh
from frachybrid.errors import ModelError, SolverError
from frachybrid.hybrid.diffusive import MAX_MODES, RULES, diffusive_modes


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 0.7, 0.9])
@pytest.mark.parametrize("tol", [1e-5, 1e-7, 1e-9])
def test_quadrature_of_the_kernel_meets_its_tolerance(alpha: float, tol: float) -> None:
    t_final, dt = 100.0, 1e-2
    xi, w = diffusive_modes(alpha, t_final, dt, tol)
    t = np.logspace(math.log10(dt), math.log10(t_final), 400)
    approx = np.exp(-np.outer(t, xi)) @ w
    exact = t ** (alpha - 1) / math.gamma(alpha)
    assert np.max(np.abs(approx / exact - 1)) <= tol
    assert xi[0] == 0.0  # the lumped slow modes
    assert xi.size <= MAX_MODES


def test_more_modes_for_a_tighter_tolerance() -> None:
    sizes = [diffusive_modes(0.5, 100.0, 1e-2, tol)[0].size for tol in (1e-4, 1e-6, 1e-8, 1e-10)]
    assert sizes == sorted(sizes)
    assert sizes[-1] < 3 * sizes[0]  # exponential convergence: a few modes per decade of accuracy


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.7, 1.5])
def test_no_reset_loop_against_mittag_leffler_on_0_100(alpha: float) -> None:
    """``y`` of ``1/s^α`` in a unity loop is ``1 - E_α(-t^α)`` (1 < α < 2 through a first-order state)."""
    r = fh.simulate(fh.Loop(f"1/(s^{alpha})", fh.tf("1"), reference=1.0), 100.0, 1e-2, memory=fh.Diffusive())
    exact = 1 - np.real(mittag_leffler(-(r.t**alpha).astype(complex), alpha, 1.0))
    assert np.max(np.abs(r.y - exact)) <= 1e-6
    assert r.settings["memory"] == f"diffusive-{r.settings['rule']}"


def _max_difference(a: fh.SimulationResult, b: fh.SimulationResult) -> float:
    t = np.linspace(0.0, float(min(a.t[-1], b.t[-1])), 4001)
    ta, ia = np.unique(a.t, return_index=True)
    tb, ib = np.unique(b.t, return_index=True)
    return float(np.max(np.abs(np.interp(t, ta, a.y[ia]) - np.interp(t, tb, b.y[ib]))))


def _loop(C: fh.ResetController) -> fh.Loop:
    return fh.Loop("1/(s+1)", C, reference=np.sin)


@pytest.mark.parametrize("alpha", [0.5, 0.7])
def test_erase_is_restart_for_a_pure_cialpha(alpha: float) -> None:
    loop = _loop(fh.clegg(1.0, alpha))
    a = fh.simulate(loop, 20.0, 1e-3, memory=fh.Diffusive("erase"))
    b = fh.simulate(loop, 20.0, 1e-3, memory="restart")
    assert a.reset_times.size == b.reset_times.size >= 6
    assert _max_difference(a, b) <= 1e-6


@pytest.mark.parametrize(
    "C",
    [fh.clegg(1.0, 0.5), fh.clegg(2.0, 0.7), fh.pi_ci(1.0, 1.0, 0.6, 0.6)],
    ids=["CI^0.5", "CI^0.7", "PI^0.6+CI^0.6"],
)
def test_dc_jump_is_keep(C: fh.ResetController) -> None:
    loop = _loop(C)
    a = fh.simulate(loop, 20.0, 1e-3, memory=fh.Diffusive("dc-jump"))
    b = fh.simulate(loop, 20.0, 1e-3, memory="keep")
    assert a.reset_times.size == b.reset_times.size >= 6
    assert _max_difference(a, b) <= 2e-6


def test_erase_is_not_restart_when_a_fractional_state_is_not_reset() -> None:
    """Restart also cuts the PI^α state's memory at each reset; erase changes only the reset state."""
    loop = _loop(fh.pi_ci(1.0, 1.0, 0.6, 0.6))
    a = fh.simulate(loop, 20.0, 1e-3, memory=fh.Diffusive("erase"))
    b = fh.simulate(loop, 20.0, 1e-3, memory="restart")
    c = fh.simulate(loop, 20.0, 1e-3, memory="reset-restart")  # reset states restart, others keep
    assert _max_difference(a, b) > 1e-2
    assert _max_difference(a, c) < _max_difference(a, b)


@pytest.mark.parametrize("rule", ["scale", "project"])
def test_scale_and_project_are_other_controllers(rule: str) -> None:
    loop = _loop(fh.clegg(1.0, 0.5))
    a = fh.simulate(loop, 20.0, 1e-3, memory=fh.Diffusive(rule))
    keep = fh.simulate(loop, 20.0, 1e-3, memory="keep")
    assert _max_difference(a, keep) > 1e-2
    assert np.all(np.isfinite(a.y))


def test_names_and_settings() -> None:
    r = fh.simulate(_loop(fh.clegg(1.0, 0.5)), 2.0, 1e-3, memory="diffusive")
    assert r.settings["memory"] == f"diffusive-{r.settings['rule']}"
    assert fh.Diffusive("scale", tol=1e-6).settings(1.0, 1e-3) == {
        "memory": "diffusive-scale",
        "rule": "scale",
        "tol": 1e-6,
    }


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: fh.Diffusive("forget"), ModelError, "rule must be one of"),
        (lambda: fh.Diffusive(tol=0.0), ModelError, "tol"),
        (lambda: diffusive_modes(1.2, 1.0, 1e-3), SolverError, "alpha"),
    ],
)
def test_bad_input(make, error, match) -> None:
    with pytest.raises(error, match=match):
        make()


def test_a_budget_it_cannot_meet_says_what_it_reaches(monkeypatch) -> None:
    import frachybrid.hybrid.diffusive as d

    monkeypatch.setattr(d, "MAX_MODES", 50)
    with pytest.raises(SolverError, match=r"more than MAX_MODES = 50; about tol = .* fits"):
        diffusive_modes(0.5, 100.0, 1e-3, 1e-9)


def test_oustaloup_memory_is_the_erase_rule_not_scale_or_project() -> None:
    """The Oustaloup policy sets a reset filter to the new value along its DC direction: the erase
    rule on a coarse quadrature (within the filter's approximation error), not scale or project,
    which a partial reset x⁺ = x/2 tells apart."""
    half = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, A_R=0.5, B_R=0.0)  # CI^0.5 keeping half
    loop = _loop(half)
    o = fh.simulate(loop, 20.0, 1e-3, memory=fh.OustaloupMemory((1e-3, 1e3), 9))
    d = {rule: _max_difference(fh.simulate(loop, 20.0, 1e-3, memory=fh.Diffusive(rule)), o) for rule in RULES}
    assert d["erase"] < 1e-3  # the Oustaloup filter's own error
    assert min(d["scale"], d["project"], d["dc-jump"]) > 30 * d["erase"]


@pytest.mark.parametrize("rule", RULES)
def test_every_rule_on_an_order_above_one(rule: str) -> None:
    """1 < α < 2: the modes of I^{α-1} drive an integrator; every rule resets it and the run stays finite."""
    C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.5, A_R=0.5, B_R=0.0)
    r = fh.simulate(fh.Loop("1/(s+1)", C, reference=np.sin), 10.0, 1e-3, memory=fh.Diffusive(rule))
    assert r.reset_times.size >= 3
    assert np.all(np.isfinite(r.y))
    after = [ev.state_after[-1] / ev.state_before[-1] for ev in r.events if ev.kind == "reset"]
    assert np.allclose(after, 0.5)  # x⁺ = x/2 at every reset, whatever the rule does to the memory


SERVO_FPCI = fh.reset_pi(0.067, 0.067 / 13.4, 0.75)  # the paper's FPCI (a pure CI^0.75 reset state)


def test_poincare_limit_cycle_of_a_fractional_loop_in_its_modes() -> None:
    """Erase (= restart for a pure CI^α): the exact fixed point of the reset map on the diffusive
    modes is the restart simulation's cycle; dc-jump (= keep) has none, as the keep simulation."""
    loop = fh.Loop("0.93/(0.61*s+1)", SERVO_FPCI)
    erase = fh.poincare_limit_cycle(loop, t_final=8.0, dt=1e-3, memory=fh.Diffusive("erase"))
    sim = fh.simulate(loop, 12.0, 2e-4, memory="restart")
    assert erase.found
    assert erase.resets_per_period == 1
    assert erase.period == pytest.approx(float(np.diff(sim.reset_times[-3:]).mean()), rel=1e-6)
    assert np.max(np.abs(erase.multipliers)) < 1  # attracting
    assert erase.post_reset_state.shape == (2,)  # the loop's own coordinates, not the modes
    keep = fh.poincare_limit_cycle(loop, t_final=8.0, dt=1e-3, memory=fh.Diffusive("dc-jump"))
    assert not keep.found


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, "Diffusive"),
        ({"memory": "keep"}, "takes a Diffusive"),
        ({"memory": fh.Diffusive()}, "t_final and dt"),
    ],
)
def test_poincare_refusals_for_fractional_loops(kwargs, match) -> None:
    loop = fh.Loop("0.93/(0.61*s+1)", SERVO_FPCI)
    with pytest.raises(ModelError, match=match):
        fh.poincare_limit_cycle(loop, t_guess=0.7, x_guess=np.zeros(2), **kwargs)


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.7])
@pytest.mark.parametrize("tol", [1e-7, 1e-8, 1e-9])
def test_the_stated_state_count(alpha: float, tol: float) -> None:
    """The cost the docs state (docs/tutorials/fractional_reset.rst): 70-105 modes per fractional
    state for tol 1e-7 ... 1e-9 on [0.01, 100] s; a step flows them once, an event maps them once."""
    assert 70 <= diffusive_modes(alpha, 100.0, 1e-2, tol)[0].size <= 105
