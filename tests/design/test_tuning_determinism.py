"""Issue 32, item 6: a tuning's result for one seed is the same in every run, and what it promises
(the specs met) holds when recomputed independently, whichever member of a family of solutions
the optimiser reaches (two equality-like specs on three parameters leave a one-parameter family)."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh

KS, POLES = np.linspace(4.39, 4.45, 12), np.linspace(0.1746, 0.445, 12)
PLANTS = [fh.tf(f"{k}/(s+{a})") for k, a in zip(KS, POLES, strict=True)]


@pytest.fixture(scope="module")
def runs():
    return [
        fh.tune_switching(PLANTS, "fpi", phase_margin=80, crossover=0.8, n_starts=8, seed=3) for _ in range(2)
    ]


def test_one_seed_gives_one_result(runs):
    a, b = runs
    assert a.parameters == b.parameters
    assert a.diagnostics["function_evaluations"] == b.diagnostics["function_evaluations"]
    assert [row.achieved for row in a.table] == [row.achieved for row in b.table]


def test_the_specs_it_reports_hold_on_every_plant(runs):
    r = runs[0]
    assert r.feasible
    pms = [fh.margins(r.controller * G) for G in PLANTS]
    worst = min(pms, key=lambda m: m.phase_margin)
    assert worst.phase_margin == pytest.approx(80.0, abs=1e-3)  # the worst plant's PM is the target
    assert worst.gain_crossover == pytest.approx(0.8, rel=1e-6)  # at the crossover asked for
    assert all(m.phase_margin >= 80.0 - 1e-3 for m in pms)
    assert r.quadratic is not None
    assert r.quadratic.max_phase_difference < 90.0
