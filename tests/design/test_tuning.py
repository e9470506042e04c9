from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

import frachybrid as fh

VEHICLE = ["4.39/(s+0.1746)", "4.45/(s+0.445)"]


@pytest.mark.parametrize("family", ["fpi", "pid"])
def test_vehicle_tuning_meets_the_specs(family):
    r = fh.tune_switching(VEHICLE, family, phase_margin=80, crossover=0.8, n_starts=8)
    assert r.feasible, str(r)
    # independent check of the result on the worst subsystem G1 at 0.8 rad/s
    L = r.controller * fh.tf(VEHICLE[0])
    v = complex(L.freqresp(np.array([0.8]))[0])
    assert abs(v) == pytest.approx(1.0, abs=1e-3)
    assert 180 + math.degrees(cmath.phase(v)) == pytest.approx(80.0, abs=1e-2)
    assert r.quadratic.is_quadratically_stable
    assert list(r.to_pandas().columns) == ["spec", "target", "achieved", "unit", "passed"]


def test_pid_gain_is_forced_by_the_specs():
    """Re K(jω) = K_p for a PID: PM 80° and 0 dB at 0.8 rad/s on G1 force K_p."""
    g1 = complex(fh.tf(VEHICLE[0]).freqresp(np.array([0.8]))[0])
    kp = (cmath.exp(1j * math.radians(-100.0)) / g1).real
    r = fh.tune_switching(VEHICLE, "pid", phase_margin=80, crossover=0.8, n_starts=4)
    assert r.parameters["kp"] == pytest.approx(kp, rel=1e-4)


def test_deterministic():
    a = fh.tune_switching(VEHICLE, "fpi", phase_margin=80, crossover=0.8, n_starts=4, seed=3)
    b = fh.tune_switching(VEHICLE, "fpi", phase_margin=80, crossover=0.8, n_starts=4, seed=3)
    assert a.parameters == b.parameters


def test_infeasible_specs_are_reported():
    """An FPI adds at most ~0 deg of phase lead: PM 170 deg on G1 at 0.8 rad/s is unreachable."""
    r = fh.tune_switching(VEHICLE, "fpi", phase_margin=170, crossover=0.8, n_starts=4)
    assert not r.feasible
    assert "phase_margin" in r.unmet
    assert "FAIL" in str(r)


def test_explicit_specs_custom_family_and_global_stage():
    def pi_fixed_gain(ki):
        return fh.pid(0.1, ki)

    specs = [fh.PhaseMargin(60.0, 0.5), fh.SteadyStateError(0.0)]
    r = fh.tune_switching(
        VEHICLE,
        pi_fixed_gain,
        specs=specs,
        bounds=[(1e-3, 5.0)],
        n_starts=4,
        global_stage=True,
        objective="phase_margin",
    )
    ki = r.parameters["p0"]
    assert 1e-3 < ki < 5.0  # interior: the bounds are not what stops the search
    # independent check of the objective: on the worst plant (G1) the phase at 0.5 rad/s is -120°,
    # i.e. arg K(j0.5) = -(120° - atan(0.5/0.1746)) fixes K_i = 0.05 tan(...)
    expected_ki = 0.05 * np.tan(np.radians(120.0 - np.degrees(np.arctan(0.5 / 0.1746))))
    assert ki == pytest.approx(expected_ki, rel=1e-4)
    K = fh.pid(0.1, ki)
    pm = min(180 + np.degrees(np.angle((K * fh.tf(g)).freqresp(np.array([0.5]))[0])) for g in VEHICLE)
    assert pm == pytest.approx(60.0, abs=1e-3)
    assert r.table[0].achieved == pytest.approx(pm, abs=1e-9)


def test_more_specs_evaluate():
    K = fh.fpi(0.15, 0.07, 0.71)
    plants = [fh.tf(p) for p in VEHICLE]
    s = fh.SensitivityBound(-20.0, 0.01).evaluate(K, plants)
    # independent: |S| on G1 and G2 at the band edge 0.01 rad/s bounds the max from below
    assert (
        s.achieved
        >= max(20 * np.log10(abs(1 / (1 + (K * g).freqresp(np.array([0.01]))[0]))) for g in plants) - 1e-9
    )
    t = fh.NoiseRejection(-10.0, 10.0).evaluate(K, plants)
    assert t.achieved < 0
    f = fh.FlatPhase(0.8).evaluate(K, plants)
    assert math.isfinite(f.achieved)
    assert fh.SteadyStateError().evaluate(K, plants).achieved == 0.0
    assert fh.SteadyStateError().evaluate(fh.fpd(1.0, 0.1, 0.5), plants).achieved > 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"family": "lqr"}, "valid names"),
        ({"family": "fpi", "phase_margin": 80}, "crossover"),
        ({"family": "fpi", "crossover": 0.8, "bogus": 1}, "unknown keyword"),
        ({"family": "fpi", "crossover": 0.8, "bounds": [(1, 0), (0, 1), (0, 1)]}, "bounds"),
        ({"family": "fpi", "crossover": 0.8, "x0": [100.0, 1.0, 1.0]}, "x0"),
        ({"family": "fpi", "crossover": 0.8, "objective": "nope"}, "objective"),
        ({"family": lambda k: fh.pid(k, 1.0), "crossover": 0.8}, "bounds"),
        ({"family": "fpi", "crossover": -1.0}, "omega_cp"),
    ],
)
def test_errors(kwargs, match):
    kwargs = dict(kwargs)  # the parametrize dict is shared between runs: never mutate it
    fam = kwargs.pop("family")
    with pytest.raises(fh.TuningError, match=match):
        fh.tune_switching(VEHICLE, fam, n_starts=2, **kwargs)


@pytest.mark.parametrize("family", ["fpd", "npid", "fpid"])
def test_other_families_run(family):
    r = fh.tune_switching(
        ["1/(s*(s+1))", "1.2/(s*(s+1.5))"], family, phase_margin=50, crossover=1.0, n_starts=2
    )
    assert set(r.parameters) == set(fh.design.tuning.FAMILIES[family].parameters)
    assert r.feasible, str(r)
    # independent check of both specs on the worst subsystem: |L(j1)| = 1 and PM >= 50° there
    plants = [fh.tf("1/(s*(s+1))"), fh.tf("1.2/(s*(s+1.5))")]
    vals = [complex((r.controller * g).freqresp(np.array([1.0]))[0]) for g in plants]
    pms = [180 + np.degrees(np.angle(v)) for v in vals]
    worst = int(np.argmin(pms))
    assert abs(vals[worst]) == pytest.approx(1.0, abs=1e-3)
    assert min(pms) >= 50.0 - 1e-3
