"""margins() against python-control's own margin tests, including the ω = 0 crossings."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from tests.frequency.margin_reference import (
    _EX21_DEN,
    _EX21_NUM,
    EXAMPLE21_ALL_GM,
    EXAMPLE21_ALL_PM,
    EXAMPLE21_ALL_WGC,
    EXAMPLE21_ALL_WPC,
    REFERENCES,
    MarginRef,
)


def _close(a: float, b: float, atol: float) -> bool:
    if math.isnan(b):
        return math.isnan(a)
    if math.isinf(b):
        return a == b
    return abs(a - b) <= atol


def _model(ref: MarginRef) -> fh.FractionalTransferFunction:
    n, d = len(ref.num) - 1, len(ref.den) - 1
    num = [(float(c), float(n - i)) for i, c in enumerate(ref.num)]
    den = [(float(c), float(d - i)) for i, c in enumerate(ref.den)]
    return fh.FractionalTransferFunction(num, den)


@pytest.mark.parametrize("ref", REFERENCES, ids=[r.name for r in REFERENCES])
def test_critical_margins_match_python_control_tests(ref: MarginRef):
    m = fh.margins(_model(ref))
    gm_ratio = 10 ** (m.gain_margin / 20) if math.isfinite(m.gain_margin) else m.gain_margin
    assert _close(gm_ratio, ref.gm_ratio, ref.atol), (gm_ratio, ref.gm_ratio)
    assert _close(m.phase_margin, ref.pm_deg, ref.atol), (m.phase_margin, ref.pm_deg)
    assert _close(m.phase_crossover, ref.w_pc, ref.atol), (m.phase_crossover, ref.w_pc)
    assert _close(m.gain_crossover, ref.w_gc, ref.atol), (m.gain_crossover, ref.w_gc)


def test_example21_all_crossings():
    m = fh.margins(_model(REFERENCES[12]))
    w_pc = np.array([w for w, _ in m.phase_crossovers])
    gm = np.array([10 ** (g / 20) for _, g in m.phase_crossovers])
    np.testing.assert_allclose(w_pc, EXAMPLE21_ALL_WPC, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(gm, EXAMPLE21_ALL_GM, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose([p for _, p in m.gain_crossovers], EXAMPLE21_ALL_PM, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose([w for w, _ in m.gain_crossovers], EXAMPLE21_ALL_WGC, rtol=1e-3, atol=1e-3)


def test_unstable_first_order_zero_frequency_gain_margin():
    m = fh.margins("2/(s-1)")
    assert m.phase_crossover == 0.0
    assert m.gain_margin == pytest.approx(-20 * math.log10(2.0))
    assert m.phase_margin == pytest.approx(60.0, abs=1e-9)
    assert m.gain_crossover == pytest.approx(math.sqrt(3.0), rel=1e-12)
    assert m.phase_crossovers[0] == (0.0, m.gain_margin)


@pytest.mark.parametrize(
    ("model", "at_zero"),
    [
        ("2/(s+1)", False),  # L(0) > 0
        ("s/(s+1)", False),  # L(0) = 0
        ("1/(s*(s+1))", False),  # L(0) infinite (integrator)
        ("-3/(s^0.5+1)", True),  # fractional, L(0) = -3
        ("-0.5*(s+2)/(s^1.5+1)", True),
    ],
)
def test_zero_frequency_crossing_only_for_finite_negative_dc_gain(model, at_zero):
    m = fh.margins(model)
    zero = [g for w, g in m.phase_crossovers if w == 0.0]
    assert bool(zero) == at_zero
    if at_zero:
        assert zero[0] == pytest.approx(-20 * math.log10(abs(fh.tf(model).dcgain())))


def test_all_pass_loop_has_no_gain_crossover():
    # |L| = 1 at every frequency: python-control's polynomial |num|^2 - |den|^2 vanishes identically
    for model in ("(1-s)/(1+s)", "exp(-0.5*s)", "-1"):
        m = fh.margins(model)
        assert m.gain_crossovers == ()
        assert m.phase_margin == math.inf


def test_example21_polynomials_are_the_published_ones():
    # guard against a typo in the records: L(0) = -100 and the degree are those of example21
    L = fh.FractionalTransferFunction(
        [(c, float(len(_EX21_NUM) - 1 - i)) for i, c in enumerate(_EX21_NUM)],
        [(c, float(len(_EX21_DEN) - 1 - i)) for i, c in enumerate(_EX21_DEN)],
    )
    assert L.dcgain() == pytest.approx(-100.0)
    assert L.relative_degree == 3.0
