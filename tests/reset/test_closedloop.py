"""Pseudo-sensitivity and HOSISFs (frachybrid.reset.closedloop) against the exact simulator."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.errors import ModelError


@dataclass(frozen=True)
class SimulatedSteadyState:
    """Peak and harmonics of ``e`` over the last simulated period (``r = sin ωt``)."""

    peak: float
    harmonics: np.ndarray  # b_n + j a_n for n = 1, 3, 5
    resets_per_period: int


def simulated(
    plant: str, C: fh.ResetController, w: float, periods: int = 40, ppp: int = 2000
) -> SimulatedSteadyState:
    T = 2 * math.pi / w
    loop = fh.Loop(plant, C, reference=lambda t: np.sin(w * t))
    res = fh.simulate(loop, periods * T, T / ppp, memory="keep")
    sel = res.t >= (periods - 1) * T - 1e-9 * T
    t, e = res.t[sel], res.e[sel]
    h = []
    for n in (1, 3, 5):
        b = 2 / T * np.trapezoid(e * np.sin(n * w * t), t)
        a = 2 / T * np.trapezoid(e * np.cos(n * w * t), t)
        h.append(complex(b, a))
    resets = sum(1 for ev in res.events if ev.kind == "reset" and ev.time >= t[0] and ev.time < t[-1])
    return SimulatedSteadyState(float(np.max(np.abs(e))), np.array(h), resets)


@dataclass(frozen=True)
class Case:
    """A loop and frequency where two resets per period hold (checked in the test)."""

    plant: str
    controller: fh.ResetController
    omega: float
    note: str


AGREE = [
    Case("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0), 0.3, "FORE, integrating plant"),
    Case("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0), 3.0, "FORE above crossover"),
    Case("1/(s^2+0.5*s+1)", fh.cglp(0.5, 50.0, 0.2, 2.0), 1.0, "CgLp on a resonant plant"),
    Case("1/(s^2+0.5*s+1)", fh.pi_cglp(1.0, 0.2, 0.5, 50.0, 0.2), 3.0, "PI+CgLp"),
    Case("1/(s^1.5+1.5*s^0.5+1)", fh.fore(1.0, 0.0, k=2.0), 2.0, "fractional plant"),
    Case("1/(s^1.5+1.5*s^0.5+1)", fh.pi_ci(1.0, 1.0, 0.5, 0.5), 5.5, "fractional plant, PI^0.5+CI^0.5"),
]


@pytest.mark.parametrize("case", AGREE, ids=[c.note for c in AGREE])
def test_agrees_with_the_simulator_where_two_resets_hold(case: Case) -> None:
    ps = fh.pseudo_sensitivity(fh.Loop(case.plant, case.controller), [case.omega])
    sim = simulated(case.plant, case.controller, case.omega)
    assert ps.two_resets[0]
    assert sim.resets_per_period == 2
    assert ps.magnitude[0] == pytest.approx(sim.peak, rel=2e-3)
    assert abs(ps.S[0, 0] - sim.harmonics[0]) <= 2e-3 * abs(sim.harmonics[0])
    assert np.max(np.abs(ps.S[0, 1:3] - sim.harmonics[1:])) <= 2e-3 * abs(sim.harmonics[0])


FAIL = [
    Case(
        "0.93/(0.61*s+1)", fh.reset_pi(0.067, 0.067 / 13.4, 0.75), 5.5, "the paper's servo FPCI at crossover"
    ),
    Case("1/(s^2+0.5*s+1)", fh.cglp(0.5, 50.0, 0.2, 2.0), 0.3, "CgLp at low frequency"),
]


@pytest.mark.parametrize("case", FAIL, ids=[c.note for c in FAIL])
def test_flags_where_the_assumption_fails_and_shows_the_disagreement(case: Case) -> None:
    ps = fh.pseudo_sensitivity(fh.Loop(case.plant, case.controller), [case.omega])
    sim = simulated(case.plant, case.controller, case.omega)
    assert not ps.two_resets[0]
    assert ps.resets_per_period[0] > 2
    assert sim.resets_per_period > 2  # the loop really resets more often
    assert abs(ps.magnitude[0] - sim.peak) > 2e-3 * sim.peak  # and the two-reset values are not its


def test_more_harmonics_converge() -> None:
    loop = fh.Loop("1/(s+1)", fh.fore(1.0, 0.0, k=2.0))  # relative degree 1: harmonics ~ n^-2
    mags = [fh.pseudo_sensitivity(loop, [1.0], harmonics=h, tol=None).magnitude[0] for h in (21, 201, 2001)]
    sim = simulated("1/(s+1)", fh.fore(1.0, 0.0, k=2.0), 1.0, ppp=4000)
    assert abs(mags[2] - sim.peak) < abs(mags[1] - sim.peak) < abs(mags[0] - sim.peak)
    assert mags[2] == pytest.approx(sim.peak, rel=1e-4)


def test_small_plant_gain_gives_the_open_loop_hosidf() -> None:
    """With a plant of gain ε, e ≈ r and u ≈ H[r]: S_n = -P(jnω) H_n(ω) + O(ε²) for n ≥ 3."""
    eps, w = 1e-4, 2.0
    C = fh.sore(3.0, 0.4, gamma=0.3)
    ps = fh.pseudo_sensitivity(fh.Loop(f"{eps}/(s+1)", C), [w], harmonics=21, tol=None)
    H = fh.hosidf(C, [w], n=list(ps.harmonics))[0]
    P = eps / (1j * w * np.array(ps.harmonics) + 1)
    assert np.allclose(ps.S[0, 1:], -P[1:] * H[1:], atol=1e-3 * eps, rtol=0)
    assert ps.S[0, 0] == pytest.approx(1 - P[0] * H[0], abs=1e-7)


def test_tolerance_raises_the_truncation_where_needed() -> None:
    loop = fh.Loop("1/(s^2+0.5*s+1)", fh.cglp(0.5, 50.0, 0.2, 2.0))  # the lead's pole at 50 rad/s
    ps = fh.pseudo_sensitivity(loop, [1.0, 3.0])
    fixed = fh.pseudo_sensitivity(loop, [1.0, 3.0], tol=None)
    assert ps.harmonics_used.tolist() == [567, 189]
    assert np.all(fixed.harmonics_used == 21)
    assert ps.S.shape == fixed.S.shape == (2, 11)
    finer = fh.pseudo_sensitivity(loop, [1.0, 3.0], harmonics=5103, tol=None)
    assert np.allclose(ps.magnitude, finer.magnitude, rtol=1e-4, atol=0)
    with pytest.raises(fh.AnalysisError, match="did not settle"):
        fh.pseudo_sensitivity(loop, [1.0], tol=1e-14)


def test_no_reset_is_the_linear_loop() -> None:
    loop = fh.Loop("1/(s*(s+1))", fh.fore(1.0, 1.0, k=1.0))  # γ = 1: never changed by a reset
    w = np.array([0.2, 0.5, 3.0])
    ps = fh.pseudo_sensitivity(loop, w)
    L = 1 / ((1j * w + 1) * 1j * w * (1j * w + 1))
    assert np.allclose(ps.linear, 1 / (1 + L), rtol=1e-12)
    assert np.allclose(ps.magnitude, np.abs(1 / (1 + L)), rtol=1e-6)
    assert np.all(ps.S[:, 1:] == 0)
    assert np.allclose(ps.T[:, 0], 1 - ps.S[:, 0])


def test_speed_scale_and_result_object() -> None:
    loop = fh.Loop("1/(s^2+0.5*s+1)", fh.pi_cglp(1.0, 0.2, 0.5, 50.0, 0.2))
    ps = fh.pseudo_sensitivity(loop, np.logspace(-1, 2, 50))
    df = ps.to_pandas()
    assert list(df.columns[:5]) == [
        "omega",
        "pseudo_sensitivity",
        "linear_abs_S",
        "resets_per_period",
        "two_resets",
    ]
    assert len(df) == 50
    assert "abs_S21" in df.columns
    assert "Pseudo-sensitivity" in ps._repr_html_()
    assert np.all((ps.reset_phase >= 0) & (ps.reset_phase < math.pi))
    from frachybrid.plotting.frequency import detached_figures

    with detached_figures():
        fig = ps.plot()
    assert fig.axes[0].get_ylabel() == "magnitude (dB)"


@pytest.mark.parametrize(
    ("loop", "kwargs", "match"),
    [
        (lambda: fh.Loop("1/(s+1)", fh.pid(1.0, 1.0)), {}, "no reset"),
        (lambda: fh.Loop("(s+1)/(s+2)", fh.clegg()), {}, "feedthrough"),
        (lambda: fh.Loop("1/(s+1)", fh.clegg(condition=fh.FixedInstants(1.0))), {}, "zero crossing"),
        (lambda: fh.Loop("1/(s+1)", fh.fore(1.0, alpha=0.5)), {}, "fractional reset state"),
        (lambda: fh.Loop("1/(s^0.5+1)", fh.clegg()), {"memory": "restart"}, "keep"),
        (lambda: fh.Loop("1/(s+1)", fh.clegg()), {"harmonics": 20}, "odd"),
        (lambda: fh.Loop("1/(s+1)", fh.clegg()), {"omega": [0.0]}, "> 0"),
        (lambda: fh.Loop("1/(s*(s+1))", fh.fore(1.0, 1.0, k=2.0)), {"omega": [1.0]}, "vanishes"),
        (lambda: fh.Loop("1/(s+1)", fh.clegg()), {"tol": 0.0}, "tol"),
        (lambda: fh.Loop("1/(s+1)", fh.clegg()), {"omega": np.logspace(-1, 1, 100_001)}, "MAX_FREQUENCIES"),
        (lambda: "1/(s+1)", {}, "Loop"),
    ],
)
def test_refusals(loop, kwargs, match) -> None:
    omega = kwargs.pop("omega", [1.0])
    with pytest.raises(ModelError, match=match):
        fh.pseudo_sensitivity(loop(), omega, **kwargs)


def test_switched_plant_refused() -> None:
    sp = fh.SwitchedPlant(["1/(s+1)", "2/(s+1)"], fh.Schedule((1.0,), (1,)))
    with pytest.raises(ModelError, match="one plant mode"):
        fh.pseudo_sensitivity(fh.Loop(sp, fh.clegg()), [1.0])


def test_a_unity_lure_loop_is_the_loop() -> None:
    C = fh.fore(1.0, 0.2, k=1.0)
    w = [0.5, 3.0]
    a = fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", C), w)
    b = fh.pseudo_sensitivity(fh.LureLoop("1", "-1/(s*(s+1))", "0", "1/(s*(s+1))", C), w)
    assert np.allclose(a.magnitude, b.magnitude, rtol=1e-12)
    assert np.allclose(a.S, b.S, rtol=0, atol=1e-12)
    assert np.allclose(a.T, b.T, rtol=0, atol=1e-12)
    assert np.allclose(a.T[:, 1:], -a.S[:, 1:], atol=1e-14)  # y = r - e
    assert np.allclose(a.T[:, 0], 1 - a.S[:, 0], atol=1e-14)


def test_lure_loop_disturbance_to_output_against_the_simulator() -> None:
    """Output disturbance w = d: z = e = -d - P u, y = d + P u; simulated with fh.Loop(disturbance=)."""
    C, w = fh.fore(1.0, 0.0, k=1.0), 2.0
    ps = fh.pseudo_sensitivity(fh.LureLoop("-1", "-1/(s*(s+1))", "1", "1/(s*(s+1))", C), [w])
    T = 2 * math.pi / w
    loop = fh.Loop("1/(s*(s+1))", C, reference=0.0, disturbance=lambda t: np.sin(w * t))
    res = fh.simulate(loop, 40 * T, T / 2000, memory="keep")
    sel = res.t >= 39 * T
    t, y = res.t[sel], res.y[sel]
    h = [
        2 / T * complex(np.trapezoid(y * np.sin(n * w * t), t), np.trapezoid(y * np.cos(n * w * t), t))
        for n in (1, 3, 5)
    ]
    assert ps.magnitude[0] == pytest.approx(float(np.max(np.abs(res.e[sel]))), rel=1e-5)
    assert np.allclose(ps.T[0, :3], h, atol=2e-5 * abs(h[0]), rtol=0)


@pytest.mark.parametrize(
    ("blocks", "match"),
    [
        (("1", "-(s+1)/(s+2)", "0", "1"), "G_uz"),
        (("s", "-1/(s+1)", "0", "1"), "proper"),
    ],
)
def test_lure_loop_refusals(blocks, match) -> None:
    with pytest.raises(ModelError, match=match):
        fh.LureLoop(*blocks, fh.clegg())
