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
    kwargs = dict(kwargs)  # the parameter's dict is shared by every run of the test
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


def _result(two_resets: list[bool], magnitude: list[float]) -> fh.PseudoSensitivity:
    """A PseudoSensitivity with chosen flags and peaks (the views read nothing else)."""
    n = len(magnitude)
    S = np.array([[0.5 + 0.5j * i, 0.1 * (i + 1), -0.2j] for i in range(n)])
    return fh.PseudoSensitivity(
        omega=np.logspace(-1, 1, n),
        magnitude=np.array(magnitude),
        harmonics=(1, 3, 5),
        S=S,
        T=1 - S,
        linear=np.full(n, 0.8 + 0.1j),
        reset_phase=np.zeros(n),
        resets_per_period=np.where(two_resets, 2, 4),
        two_resets=np.array(two_resets),
        harmonics_used=np.full(n, 21),
        error_estimate=np.full(n, np.nan),
    )


@pytest.mark.parametrize(
    ("two_resets", "magnitude", "index"),
    [
        ([False, False, False], [1.0, 2.0, 3.0], -1),
        ([True, True, False], [1.0, 2.0, 3.0], 1),  # the largest where two resets hold
        ([True, False, True], [3.0, 9.0, 1.0], 0),
        ([False, True, True], [9.0, 1.0, 2.0], 2),
    ],
)
def test_valid_peak_index(two_resets, magnitude, index) -> None:
    assert _result(two_resets, magnitude).valid_peak_index() == index


def _summary_rows(html_text: str) -> dict[str, str]:
    import html
    import re

    rows = re.findall(r"<tr><th[^>]*>(.*?)</th><td[^>]*>(.*?)</td></tr>", html_text)
    return {html.unescape(k): html.unescape(v) for k, v in rows}


def test_result_views_read_the_fields() -> None:
    ps = _result([True, False, True], [3.0, 9.0, 1.0])
    df = ps.to_pandas()
    for i, n in enumerate(ps.harmonics):
        assert np.array_equal(df[f"abs_S{n}"].to_numpy(), np.abs(ps.S[:, i]))
    assert _summary_rows(ps._repr_html_()) == {
        "frequencies": "3",
        "harmonics": "1..5 (odd)",
        "peak |S∞| where two resets hold": "3",
        "at ω (rad/s)": "0.1",
        "peak linear |S|": f"{abs(0.8 + 0.1j):.6g}",
        "two resets per period": "no",
    }
    nowhere = _summary_rows(_result([False, False], [1.0, 2.0])._repr_html_())
    assert nowhere["peak |S∞| where two resets hold"] == "nowhere"
    assert nowhere["at ω (rad/s)"] == "—"
    assert _summary_rows(_result([True], [1.0])._repr_html_())["two resets per period"] == "yes"
    from frachybrid.plotting.frequency import detached_figures

    with detached_figures():
        fig = ps.plot(label="mine")
    assert fig.axes[0].get_legend_handles_labels()[1][0] == "mine"


# ------------------------------------------------- paths the agreement cases above do not take
def _simulated_e_and_y(plant: str, C: fh.ResetController, w: float, periods: int = 40, ppp: int = 8000):
    """Harmonics 1, 3, 5 of e and y over the last simulated period (r = sin ωt)."""
    T = 2 * math.pi / w
    res = fh.simulate(
        fh.Loop(plant, C, reference=lambda t: np.sin(w * t)), periods * T, T / ppp, memory="keep"
    )
    sel = res.t >= (periods - 1) * T - 1e-9 * T
    t = res.t[sel]

    def harm(v):
        return np.array(
            [
                2
                / T
                * complex(np.trapezoid(v * np.sin(n * w * t), t), np.trapezoid(v * np.cos(n * w * t), t))
                for n in (1, 3, 5)
            ]
        )

    return float(np.max(np.abs(res.e[sel]))), harm(res.e[sel]), harm(res.y[sel])


@pytest.mark.parametrize("w", [1.0, 3.0])
def test_feedforward_enters_both_closed_loop_maps(w: float) -> None:
    """u = R[e] + K r: e = (1 - P K) r - P u_R and y = P K r + P u_R, against the simulator."""
    C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), feedforward=0.5)
    ps = fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", C), [w])
    peak, he, hy = _simulated_e_and_y("1/(s*(s+1))", C, w)
    assert ps.two_resets[0]
    assert ps.magnitude[0] == pytest.approx(peak, rel=1e-4)
    assert np.allclose(ps.S[0, :3], he, atol=1e-4 * abs(he[0]), rtol=0)
    assert np.allclose(ps.T[0, :3], hy, atol=1e-4 * abs(hy[0]), rtol=0)


@pytest.mark.parametrize(("shaping", "w"), [("1/(s/2+1)", 1.0), ("(s+1)/(s/10+1)", 3.0)])
def test_a_shaped_reset_trigger_against_the_simulator(shaping: str, w: float) -> None:
    """Resets at the zero crossings of C_s e (a lag, then a lead): θ moves, and the harmonics follow."""
    C = fh.fore(1.0, 0.0, k=1.0).with_shaping(shaping)
    ps = fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", C), [w])
    peak, he, _ = _simulated_e_and_y("1/(s*(s+1))", C, w)
    assert ps.two_resets[0]
    assert ps.magnitude[0] == pytest.approx(peak, rel=1e-4)
    assert np.allclose(ps.S[0, :3], he, atol=1e-4 * abs(he[0]), rtol=0)


def test_the_result_records_its_settings_and_counts() -> None:
    loop = fh.Loop("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0))
    ps = fh.pseudo_sensitivity(loop, [0.5, 3.0], harmonics=9)
    assert ps.settings == {"harmonics": 9, "tol": 1e-4, "memory": "keep"}
    assert ps.harmonics == (1, 3, 5, 7, 9)
    assert ps.S.shape == (2, 5)
    assert ps.resets_per_period.tolist() == [2, 2]
    assert ps.harmonics_used.dtype == np.int64
    assert np.all(np.isfinite(ps.error_estimate))
    assert np.all(ps.error_estimate <= 1e-4)
    fixed = fh.pseudo_sensitivity(loop, [0.5], harmonics=9, tol=None)
    assert fixed.harmonics_used.tolist() == [9]
    assert np.isnan(fixed.error_estimate[0])
    assert fixed.settings["tol"] is None


@pytest.mark.parametrize(("index", "count"), [(0, 6), (1, 4)])
def test_where_more_resets_happen_the_count_is_the_crossings(index: int, count: int) -> None:
    """The two-reset solution's e crosses zero twice (the servo FPCI at 5.5 rad/s) or once (the
    CgLp at 0.3 rad/s) more in each half period: 2 + 2·2 = 6 and 2 + 2·1 = 4 zero crossings per
    period (the simulator, which resets at them, settles on its own count: the two-reset values
    are not the loop's).  Refinement stops once the flag is the same at two truncations (63 and
    189 harmonics), not at the tolerance, which values that are not the loop's need not meet."""
    case = FAIL[index]
    ps = fh.pseudo_sensitivity(fh.Loop(case.plant, case.controller), [case.omega])
    assert ps.resets_per_period.tolist() == [count]
    assert ps.harmonics_used.tolist() == [189]
    assert ps.error_estimate[0] > 1e-4


@pytest.mark.parametrize("harmonics", [0, -1])
def test_harmonics_below_one_are_refused_by_name(harmonics: int) -> None:
    with pytest.raises(ModelError, match=r"\bharmonics\b"):
        fh.pseudo_sensitivity(fh.Loop("1/(s+1)", fh.clegg()), [1.0], harmonics=harmonics)


def test_tol_is_refused_by_name() -> None:
    with pytest.raises(ModelError, match=r"\btol\b"):
        fh.pseudo_sensitivity(fh.Loop("1/(s+1)", fh.clegg()), [1.0], tol=-1.0)


def test_the_budgets_are_the_stated_ones(monkeypatch) -> None:
    from frachybrid.reset import closedloop

    loop = fh.Loop("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0))
    monkeypatch.setattr(closedloop, "MAX_FREQUENCIES", 3)
    assert fh.pseudo_sensitivity(loop, [0.5, 1.0, 2.0], tol=None).magnitude.size == 3
    with pytest.raises(ModelError, match="MAX_FREQUENCIES = 3"):
        fh.pseudo_sensitivity(loop, [0.5, 1.0, 2.0, 4.0], tol=None)
    monkeypatch.setattr(closedloop, "MAX_HARMONICS", 63)
    with pytest.raises(ModelError, match=r"\bharmonics\b"):
        fh.pseudo_sensitivity(loop, [1.0], harmonics=65)
    with pytest.raises(fh.AnalysisError, match="within 63 harmonics"):
        fh.pseudo_sensitivity(loop, [1.0], harmonics=21, tol=1e-15)


def test_the_tolerance_is_relative_to_the_peak() -> None:
    """Scaling the exogenous input by 1e-6 scales e and changes no truncation (a plant of relative
    degree 1, whose harmonics decay slowly: 1701 and 189 harmonics at 0.5 and 3 rad/s)."""
    C = fh.fore(1.0, 0.0, k=1.0)
    one = fh.pseudo_sensitivity(fh.LureLoop("1", "-1/(s+1)", "0", "1/(s+1)", C), [0.5, 3.0])
    small = fh.pseudo_sensitivity(fh.LureLoop("1e-6", "-1/(s+1)", "0", "1e-6/(s+1)", C), [0.5, 3.0])
    assert one.harmonics_used.tolist() == [1701, 189]
    assert np.array_equal(small.harmonics_used, one.harmonics_used)
    assert np.allclose(small.magnitude, 1e-6 * one.magnitude, rtol=1e-10, atol=0)


def test_the_crossover_grid_centres_on_the_base_loops_crossover() -> None:
    from frachybrid.reset.closedloop import crossover_grid

    C, plant = fh.fore(1.0, 0.0, k=1.0), "1/(s*(s+1))"
    wc = fh.margins(C.base() * fh.tf(plant)).gain_crossover
    w = crossover_grid(C, plant)
    assert w.size == 200
    assert w[0] == pytest.approx(wc / 100, rel=1e-12)
    assert w[-1] == pytest.approx(wc * 100, rel=1e-12)


@pytest.mark.parametrize(
    ("loop", "memory"),
    [
        (lambda: fh.Loop("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0)), "restart"),
        (lambda: fh.LureLoop("1", "-1/(s*(s+1))", "0", "1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0)), "restart"),
    ],
)
def test_integer_order_loops_take_any_memory(loop, memory) -> None:
    """At integer order the memory policies coincide: restart is accepted and equals keep."""
    a = fh.pseudo_sensitivity(loop(), [1.0], memory=memory)
    b = fh.pseudo_sensitivity(loop(), [1.0], memory="keep")
    assert np.array_equal(a.S, b.S)
    assert a.settings["memory"] == memory


@pytest.mark.parametrize(
    "loop",
    [
        lambda: fh.Loop("1/(s*(s+1))", fh.clegg(1.0, 0.5)),  # a fractional controller
        lambda: fh.Loop("1/(s^0.5*(s+1))", fh.fore(1.0, 0.0, k=1.0)),  # a fractional plant
        lambda: fh.LureLoop("1", "-1/(s^1.5+1)", "0", "1/(s^1.5+1)", fh.fore(1.0, 0.0, k=1.0)),
    ],
)
def test_fractional_loops_need_keep(loop) -> None:
    with pytest.raises(ModelError, match="memory='keep'"):
        fh.pseudo_sensitivity(loop(), [1.0], memory="restart")


def _two_state(A_r, A_R) -> fh.ResetController:
    """State 0 reset (A_R row 0), state 1 never reset."""
    return fh.ResetController(A_r, [1.0, 1.0], [1.0, 1.0], 0.0, 1.0, fh.ZeroCrossing(), A_R=A_R)


@pytest.mark.parametrize(
    ("A_r", "A_R"),
    [
        ([[-1.0, 0.5], [0.0, -2.0]], [[0.0, 0.0], [0.0, 1.0]]),  # the reset state driven by the other
        ([[-1.0, 0.0], [0.0, -2.0]], [[0.0, 0.5], [0.0, 1.0]]),  # the reset state reset from the other
    ],
)
def test_a_reset_state_coupled_to_a_non_reset_state_is_refused(A_r, A_R) -> None:
    with pytest.raises(ModelError, match="non-reset state"):
        fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", _two_state(A_r, A_R)), [1.0])


def test_a_non_reset_state_driven_by_the_reset_state_is_accepted() -> None:
    """The other direction (the linear part reads the reset state) is the model's own, and agrees
    with the simulator."""
    C = _two_state([[-1.0, 0.0], [0.5, -2.0]], [[0.0, 0.0], [0.0, 1.0]])
    ps = fh.pseudo_sensitivity(fh.Loop("1/(s*(s+1))", C), [2.0])
    _, he, _ = _simulated_e_and_y("1/(s*(s+1))", C, 2.0)
    assert ps.two_resets[0]
    assert np.allclose(ps.S[0, :3], he, atol=1e-4 * abs(he[0]), rtol=0)


@pytest.mark.parametrize("bad", ["G_wz", "G_uz", "G_wy", "G_uy"])
def test_each_lure_block_is_named_in_its_error(bad: str) -> None:
    blocks = {"G_wz": "1", "G_uz": "-1/(s+1)", "G_wy": "0", "G_uy": "1/(s+1)"}
    blocks[bad] = object()
    with pytest.raises(ModelError, match=f"^{bad}:"):
        fh.LureLoop(**blocks, controller=fh.clegg())


# ----------------------------------------------------------------- the peak and the crossings
def _dense(e1, theta, a, ns, points=2_000_001):
    phi = np.linspace(0.0, math.pi, points)
    e = np.imag(e1 * np.exp(1j * (phi + theta))) + 2 * np.real(a @ np.exp(1j * np.outer(ns, phi)))
    return float(np.max(np.abs(e)))


@pytest.mark.parametrize("seed", range(6))
def test_the_peak_is_the_waveforms_maximum(seed: int) -> None:
    """Random harmonic contents: the refined grid maximum equals a 2e6-point search to 5e-8 (the
    unrefined grid's largest value is off by up to ~2e-5)."""
    from frachybrid.reset.closedloop import _peak, _waveform

    rng = np.random.default_rng(seed)
    ns = np.arange(1, 12, 2)
    e1 = complex(*rng.normal(size=2))
    a = (rng.normal(size=ns.size) + 1j * rng.normal(size=ns.size)) / ns**2
    theta = float(rng.uniform(0, math.pi))
    E1, TH, Aa = np.array([e1]), np.array([theta]), a[None, :]
    got = _peak(_waveform(E1, TH, Aa, ns), E1, TH, Aa, ns)[0]
    assert got == pytest.approx(_dense(e1, theta, a, ns), rel=5e-8)


@pytest.mark.parametrize("theta", [0.0, math.pi / 2, 1e-9])
def test_the_peak_at_either_end_of_the_half_period(theta: float) -> None:
    """A pure sine: |e| is largest at φ = π/2 - θ, and at the ends when θ sits there."""
    from frachybrid.reset.closedloop import _peak, _waveform

    ns = np.array([1, 3])
    E1, TH, A = np.array([2.0 + 0j]), np.array([theta]), np.zeros((1, 2), complex)
    got = _peak(_waveform(E1, TH, A, ns), E1, TH, A, ns)[0]
    assert got == pytest.approx(2.0, rel=1e-12)


def test_peaks_of_several_rows_are_each_rows_own() -> None:
    from frachybrid.reset.closedloop import _peak, _waveform

    ns = np.array([1, 3])
    E1 = np.array([1.0 + 0j, 0.1 + 0.2j])
    TH = np.array([0.3, 2.0])
    A = np.array([[0.1 + 0.05j, 0.02j], [0.3, -0.1 + 0.1j]])
    got = _peak(_waveform(E1, TH, A, ns), E1, TH, A, ns)
    want = [_dense(E1[i], TH[i], A[i], ns) for i in range(2)]
    assert np.allclose(got, want, rtol=5e-8, atol=0)


def test_the_phase_grid_spans_the_half_period() -> None:
    from frachybrid.reset import closedloop

    phi = closedloop._phases()
    assert phi.size == closedloop.GRID + 1
    assert phi[0] == 0.0
    assert phi[-1] == math.pi


@pytest.mark.parametrize(
    ("row", "count"),
    [
        ([0.0, 1.0, 2.0, 1.0, 0.0], 0),  # zero only at the ends (the resets)
        ([0.0, 1.0, -1.0, 1.0, 0.0], 2),
        ([0.0, 1.0, -1.0, -2.0, 0.0], 1),
        ([0.0, 1.0, 1.0, -1.0, 0.0], 1),  # the next-to-last sample counts
        ([5.0, -1.0, 1.0, 1.0, 0.0], 1),  # the second counts, the first (a reset) does not
        ([0.0, 1.0, 2.0, 3.0, -5.0], 0),  # nor does the last
        ([0.0, 1.0, 1e-10, 1.0, 0.0], 0),  # a touch within 1e-9 of the peak is no crossing
        ([0.0, -1.0, 1e-10, -1.0, 0.0], 0),  # nor from below
        ([0.0, 1.0, -2e-9, 1.0, 0.0], 2),  # beyond it, it is
    ],
)
def test_crossings_count_sign_changes_inside_the_half_period(row, count) -> None:
    from frachybrid.reset.closedloop import _crossings

    got = _crossings(np.array([row]))
    assert got.dtype == np.int64
    assert got.tolist() == [count]


def test_crossings_are_scaled_per_row() -> None:
    """A row of size 1e-12 next to one of size 1: each is judged against its own peak."""
    from frachybrid.reset.closedloop import _crossings

    rows = np.array([[0.0, 1e-12, -1e-12, 1e-12, 0.0], [0.0, 1.0, 2.0, 1.0, 0.0]])
    assert _crossings(rows).tolist() == [2, 0]
