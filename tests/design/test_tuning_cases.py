"""Tuning on 1, 2 and 5 plants for every family, from the Python API and from the command line, and
every shipped scenario with specs tunes as shipped (issue 26, defect 1)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import frachybrid as fh
from frachybrid import scenario
from frachybrid.design.tuning import FAMILIES

VEHICLE = ["4.39/(s+0.1746)", "4.45/(s+0.445)"]
FIVE = [*VEHICLE, "4.4/(s+0.3)", "4.2/(s+0.25)", "4.6/(s+0.2)"]
PLANT_SETS = {1: VEHICLE[:1], 2: VEHICLE, 5: FIVE}


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("n_plants", [1, 2, 5])
def test_tune_every_family_on_1_2_and_5_plants(family, n_plants):
    plants = PLANT_SETS[n_plants]
    r = fh.tune_switching(plants, family, phase_margin=60, crossover=0.8, n_starts=4)
    names = [v.name for v in r.table]
    assert names == ["phase_margin", "gain_crossover", "quadratic_stability", "closed_loop_stable"]
    q = next(v for v in r.table if v.name == "quadratic_stability")
    assert r.quadratic is not None
    if n_plants == 1:
        assert q.achieved == 0.0
        assert "trivially" in q.note
        assert "trivially" in r.quadratic.note
        assert r.quadratic.pairs == ()
    else:
        assert q.achieved == pytest.approx(r.quadratic.max_phase_difference, abs=1e-12)
        assert len(r.quadratic.pairs) == n_plants - 1
    assert r.feasible == all(v.passed for v in r.table)
    # an independent check of the table: fh.margins on every subsystem at the tuned controller
    pm = next(v for v in r.table if v.name == "phase_margin")
    if r.feasible:
        # at the crossover of the worst subsystem the phase margin is fh.margins' number
        g = fh.tf(plants[pm.subsystem])
        m = fh.margins(r.controller * g)
        # 0.8 rad/s is one of its crossovers (an FPD may have another, which margins may call critical)
        w, pm_there = min(m.gain_crossovers, key=lambda c: abs(c[0] - 0.8))
        assert w == pytest.approx(0.8, rel=1e-3)
        assert pm_there == pytest.approx(pm.achieved, abs=0.05)
        assert "trivially" in str(r) or n_plants > 1


def test_the_issue_call_tunes_one_plant():
    r = fh.tune_switching(["4.39/(s+0.1746)"], "fpi", phase_margin=60, crossover=1.0)
    assert r.feasible
    assert "quadratic stability holds trivially" in str(r)


def test_x0_outside_the_bounds_names_the_parameter_and_the_bound():
    with pytest.raises(fh.TuningError, match=r"x0: ki = 18.5 is outside its bound \[0.001, 10\]; widen it"):
        fh.tune_switching(VEHICLE[:1], "pid", phase_margin=45, crossover=5.5, x0=[1.6, 18.5, 0.5])
    with pytest.raises(fh.TuningError, match=r"need 3 values \(kp, ki, kd\)"):
        fh.tune_switching(VEHICLE[:1], "pid", phase_margin=45, crossover=5.5, x0=[1.6, 1.5])


SPECS_SHIPPED = [n for n in scenario.shipped() if scenario.load(n).specs]


@pytest.mark.parametrize("name", SPECS_SHIPPED)
@pytest.mark.subprocess
def test_every_shipped_scenario_with_specs_tunes_as_shipped(name, tmp_path):
    """Through the command line, with --json and --write; the written scenario loads and keeps its kind."""
    out = tmp_path / f"{name}.toml"
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "tune", name, "--json", "--write", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode in (0, 1), p.stderr
    doc = json.loads(p.stdout)
    assert doc["feasible"] is (p.returncode == 0)
    assert doc["specs"]
    assert all("note" in r for r in doc["specs"])
    if len(scenario.load(name).plant.models) == 1:
        assert "trivially" in doc["quadratic_note"]
    tuned = scenario.load(str(out))
    assert tuned.controller.kind == scenario.load(name).controller.kind


@pytest.mark.parametrize("family", ["pi", "pid", "fpi", "fpd", "npid", "fpid"])
@pytest.mark.subprocess
def test_tune_one_plant_scenario_from_the_shell(family, tmp_path):
    """`frachybrid tune FILE` on a one-model [plant]: it used to fail on r.quadratic (None)."""
    f = tmp_path / "one.toml"
    params = {
        "pi": "kp = 0.1\nki = 0.1",
        "pid": "kp = 0.1\nki = 0.1\nkd = 0.01",
        "fpi": "kp = 0.1\nki = 0.1\nlam = 0.8",
        "fpd": "kp = 0.1\nkd = 0.1\nmu = 0.5",
        "npid": "kp = 0.1\nki = 0.1\nkd = 0.01\nn = 10",
        "fpid": "kp = 0.1\nki = 0.1\nkd = 0.01\nlam = 0.8\nmu = 0.5",
    }[family]
    kind = "pid" if family == "pi" else family
    f.write_text(
        f'name = "one"\n[plant]\nmodel = "4.39/(s+0.1746)"\n[controller]\nkind = "{kind}"\n{params}\n'
        f'[tuning]\nfamily = "{family}"\nn_starts = 4\n'
        '[[specs]]\nkind = "phase_margin"\ntarget = 60.0\nomega = 0.8\n'
        '[[specs]]\nkind = "crossover"\nomega = 0.8\n',
        encoding="utf-8",
    )
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "tune", str(f)], capture_output=True, text=True, check=False
    )
    assert p.returncode in (0, 1), p.stderr
    assert "internal error" not in p.stderr
    assert "quadratic stability: one subsystem" in p.stdout
