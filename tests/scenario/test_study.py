"""The Study: one object per scenario or loop whose typed results every front end reads.

Each result is checked against the analysis function it restates, computed here independently,
on a loop (one plant, a switched pair, a reset controller) as well as on a scenario.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid import scenario
from frachybrid.errors import ModelError
from frachybrid.scenario.analyses import Analysis
from frachybrid.scenario.study import Study, clean

PLANTS = ("4.39/(s+0.1746)", "4.45/(s+0.6)")
K = fh.fpi(0.15, 0.07, 0.71)


def _switched_loop():
    return fh.Loop(fh.SwitchedPlant(list(PLANTS), fh.Schedule((10.0,), (1,))), K)


def test_margins_of_a_switched_loop_are_fh_margins_per_subsystem():
    rep = Study(loop=_switched_loop()).margins()
    want = [fh.margins(K * fh.tf(g)) for g in PLANTS]
    assert [m.phase_margin for m in rep.per_subsystem] == [m.phase_margin for m in want]
    assert rep.worst.phase_margin == min(m.phase_margin for m in want)
    assert rep.to_dict()["worst"] == int(np.argmin([m.phase_margin for m in want]))
    assert [r["gain_crossover"] for r in rep.rows()] == [m.gain_crossover for m in want]


def test_quadratic_of_a_switched_loop_is_quadratic_stability():
    q = Study(loop=_switched_loop()).quadratic()
    ref = fh.quadratic_stability([fh.tf(g) for g in PLANTS], K)
    assert q.stable == ref.is_quadratically_stable
    assert q.max_phase_difference_deg == ref.max_phase_difference
    assert q.pair == (0, 1)
    assert q.report is not None
    assert q.to_dict()["bound_deg"] == 90.0


def test_one_plant_quadratic_verdict_is_its_closed_loop_stability():
    """One subsystem: no pair to compare, the condition holds trivially; the verdict is the loop's
    closed-loop stability (a stable loop, then an unstable one)."""
    stable = Study(loop=fh.Loop(PLANTS[0], K)).quadratic()
    assert (stable.stable, stable.max_phase_difference_deg, stable.pair) == (True, 0.0, ())
    assert "trivially" in stable.note
    unstable = Study(loop=fh.Loop("1/(s-1)", fh.pid(0.1, 0.0))).quadratic()
    assert unstable.stable is fh.closed_loop_stability(fh.pid(0.1, 0.0), "1/(s-1)").is_stable is False


def test_specs_of_a_loop_are_the_spec_table():
    specs = [fh.PhaseMargin(60, 0.8), fh.GainCrossover(0.8)]
    rep = Study(loop=_switched_loop(), specs=specs).specs()
    ref = fh.spec_table(specs, K, [fh.tf(g) for g in PLANTS])
    assert [v.achieved for v in rep.values] == [v.achieved for v in ref]
    assert rep.all_pass == all(v.passed for v in ref)
    assert [r["status"] for r in rep.rows()] == ["pass" if v.passed else "FAIL" for v in ref]


def test_reset_loop_limit_cycle_is_harmonic_balance_and_linear_results_are_refused():
    C = fh.clegg(1.0)
    st = Study(loop=fh.Loop("1/(s+1)^2", C))
    assert st.is_reset
    (row,) = st.limit_cycle().harmonic_balance
    ref = fh.harmonic_balance(C, "1/(s+1)^2")
    assert {k: row[k] for k in ref} == ref
    assert "skipped" in st.limit_cycle().poincare  # a loop has no [simulation] to start from
    for method in (st.margins, st.specs, st.quadratic):
        with pytest.raises(ModelError):
            method()
    with pytest.raises(ModelError, match="reset"):
        Study(loop=_switched_loop()).limit_cycle()


def test_analyze_of_a_loop_runs_the_analyses_of_its_controller_kind():
    linear = Study(loop=_switched_loop()).analyze()
    assert list(linear) == ["margins", "stability", "quadratic_stability"]
    assert all(isinstance(a, Analysis) and a.skipped is None for a in linear.values())
    reset = Study(loop=fh.Loop("1/(s+1)^2", fh.clegg(1.0))).analyze()
    assert list(reset) == ["df_margins", "limit_cycle", "closed_loop"]
    json.dumps(clean({k: a.to_dict() for k, a in reset.items()}), allow_nan=False)


def test_loop_study_simulates_as_fh_simulate():
    loop = fh.Loop(PLANTS[0], K)
    rep = Study(loop=loop).simulate(t_final=5.0, dt=0.01)
    ref = fh.simulate(loop, 5.0, 0.01)
    np.testing.assert_array_equal(rep.result.y, ref.y)
    assert rep.summary["settings"]["memory"] == ref.settings["memory"]
    with pytest.raises(ModelError, match="sampled=True"):
        Study(loop=loop).simulate(sampled=True, t_final=5.0, dt=0.01)
    assert rep.to_dict()["metrics"]["overshoot_pct"] == clean(ref.metrics()["overshoot_pct"])


def test_scenario_study_results_and_simulation_once():
    s = scenario.load("servo-pci")
    st = Study(s)
    first = st.simulate()
    assert st.simulate() is first  # run once
    assert first.summary["scenario"] == "servo-pci"
    json.dumps(first.to_dict(), allow_nan=False)
    with pytest.raises(ModelError, match="simulation settings"):
        st.simulate(t_final=1.0)
    vehicle = Study(scenario.load("vehicle-fpi"))
    assert vehicle.specs().values == tuple(vehicle.specs().values)
    json.dumps(clean(vehicle.margins().to_dict()), allow_nan=False)
    json.dumps(clean(vehicle.specs().to_dict()), allow_nan=False)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, "exactly one"),
        ({"scenario": "x", "loop": "y"}, "exactly one"),
    ],
)
def test_study_needs_one_source(kwargs, match):
    with pytest.raises(ModelError, match=match):
        Study(**kwargs)


def test_study_refuses_specs_for_a_scenario_and_a_sampled_loop():
    with pytest.raises(ModelError, match="specs="):
        Study(scenario.load("vehicle-fpi"), specs=[fh.PhaseMargin(60, 0.8)])
    Kd = fh.discretize(K, 0.01)
    with pytest.raises(ModelError, match="sampled"):
        Study(loop=fh.Loop(PLANTS[0], Kd))


def test_analysis_table_flattens_nested_records_and_marks_missing_values():
    a = Analysis("df_margins", ({"subsystem": 0, "keep": {"phase_margin_deg": 40.0}}, {"subsystem": 1}))
    t = a.table()
    assert t["columns"] == ["subsystem", "keep phase_margin_deg"]
    assert t["rows"][1]["keep phase_margin_deg"] == "—"
    assert Analysis.skip("x", "a  reason\n here").to_dict() == {"skipped": "a reason here"}
    assert Analysis.skip("x", "why").table() is None
    assert clean({"v": math.nan, "w": np.float64(2.0)}) == {"v": None, "w": 2.0}
