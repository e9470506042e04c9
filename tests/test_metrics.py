"""Limit-cycle detection from the reset map (issue 26, defect 6) and the metrics' integrals."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.metrics import cycle_tolerance, step_metrics


def test_clegg_on_a_first_order_plant_is_periodic_from_its_first_reset():
    """CI on 1/(s+1), unit step: the first reset at 4π/(3√3) s, then every 2π/√3 s with the same
    post-reset state (y = 1, x_c = 0): 5 resets in 20 s were reported "detected: false"."""
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), 20.0, 1e-3)
    assert r.reset_times.size == 5
    assert r.reset_times[0] == pytest.approx(4 * math.pi / (3 * math.sqrt(3)), abs=1e-9)
    lc = r.metrics()["limit_cycle"]
    assert lc.detected
    assert lc.verdict == "yes"
    assert lc.resets_per_period == 1
    assert lc.period == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-9)
    # y - 1 = -(2/√3) e^{-t/2} sin(√3 t/2) over the cycle: its extremes give the amplitude
    tt = np.linspace(0, 2 * math.pi / math.sqrt(3), 200_001)
    z = -(2 / math.sqrt(3)) * np.exp(-tt / 2) * np.sin(math.sqrt(3) * tt / 2)
    assert lc.amplitude == pytest.approx(0.5 * float(np.ptp(z)), rel=1e-5)


def test_too_few_resets_is_undetermined_not_no():
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), 7.0, 1e-3)
    lc = r.metrics()["limit_cycle"]
    assert r.reset_times.size == 2
    assert lc.verdict == "undetermined"
    assert not lc.detected
    assert "too few resets" in lc.reason


def test_resets_that_stop_are_no():
    """The servo FPCI (α = 0.75) under keep memory resets once and settles."""
    loop = fh.Loop("0.93/(0.61*s+1)", fh.reset_pi(0.067, 0.067 / 13.4, 0.75))
    lc = fh.simulate(loop, 8.0, 1e-3, memory="keep").metrics()["limit_cycle"]
    assert lc.verdict == "no"
    assert "the resets stop" in lc.reason
    restart = fh.simulate(loop, 8.0, 1e-3, memory="restart").metrics()["limit_cycle"]
    assert restart.verdict == "yes"


def test_a_linear_loop_has_no_cycle():
    lc = fh.simulate(fh.Loop("1/(s+1)", fh.pid(1, 1)), 20.0, 1e-3).metrics()["limit_cycle"]
    assert lc.verdict == "no"


def test_the_detected_cycle_matches_the_exact_poincare_map():
    loop = fh.Loop("1/(s+1)", fh.reset_pi(5.0, 0.5))
    lc = fh.simulate(loop, 20.0, 1e-3).metrics()["limit_cycle"]
    pc = fh.poincare_limit_cycle(loop, t_final=20.0, dt=1e-3)
    assert lc.verdict == "yes"
    assert pc.found
    assert lc.resets_per_period == pc.resets_per_period
    assert lc.period == pytest.approx(pc.period, rel=1e-8)


def test_cycle_tolerance_is_tied_to_dt():
    assert cycle_tolerance(1e-3, 1.0) == pytest.approx(1e-4)
    assert cycle_tolerance(1e-6, 1.0) == 1e-8  # floor
    assert cycle_tolerance(0.5, 1.0) == 1e-2  # cap


@pytest.mark.subprocess
def test_the_cli_reports_the_cycle_and_the_poincare_analysis(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(
        'name = "c"\nanalyses = ["limit_cycle", "poincare"]\n[plant]\nmodel = "1/(s+1)"\n'
        '[controller]\nkind = "clegg"\n[simulation]\nt_final = 20.0\ndt = 1e-3\n',
        encoding="utf-8",
    )
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "simulate", str(f), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    lc = json.loads(p.stdout)["metrics"]["limit_cycle"]
    assert lc["detected"] is True
    assert lc["verdict"] == "yes"
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "analyze", str(f), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    doc = json.loads(p.stdout)
    assert doc["poincare"]["found"] is True
    assert doc["poincare"]["period_s"] == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-9)
    assert doc["limit_cycle"][0]["method"] == "harmonic balance (approximate)"


# ----------------------------------------------------------------------------- integrals
@pytest.mark.parametrize("n", [100, 200, 400, 800])
def test_ise_is_the_trapezoid_second_order_against_the_exact_integral(n):
    """∫_0^T e² dt for e = e^{-t} cos(3t): the trapezoid converges at order 2 (a right Riemann sum,
    off by about (h/2)(e(0)² - e(T)²) = h/2, would be order 1 and fail the bound)."""
    T = 5.0
    t = np.linspace(0, T, n + 1)
    e = np.exp(-t) * np.cos(3 * t)
    # exact: ∫ e^{-2t} cos²(3t) = ∫ e^{-2t}(1 + cos 6t)/2
    exact = 0.25 * (1 - math.exp(-2 * T)) + 0.5 * (
        (2 + math.exp(-2 * T) * (-2 * math.cos(6 * T) + 6 * math.sin(6 * T))) / (4 + 36)
    )
    m = step_metrics(t, np.ones_like(t), 1 - e, np.zeros_like(t), e)
    h = T / n
    assert abs(m["ise"] - exact) <= 1.5 * h**2  # the trapezoid's constant here is below 1
    assert m["iae"] > 0
