"""The untyped errors of the issue-27 fuzz campaign: each is now a typed error naming the field and
the value, or a correct answer (the extremes are legitimate inputs)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import frachybrid as fh
from frachybrid import scenario

G = fh.tf("3e6/(s^2+1810*s+1e6)")


@pytest.mark.parametrize(
    "make",
    [
        pytest.param((fh.fpid(3, 0.0034, 0, 0.01, 0.5) * G).is_stable, id="fpid-ki0-is_stable"),
        pytest.param(lambda: fh.margins(fh.fpi(1e-300, 13.4, 0.75) * G), id="margins-kp1e-300"),
        pytest.param(lambda: fh.bode(fh.npid(1e30, 1e-320, 238, 530) * G), id="bode-npid-extreme"),
    ],
)
def test_extreme_but_valid_models_give_answers(make):
    """Default grids come from logarithms of the coefficients: 1e30/1e-320 overflowed, a corner of
    1e-320 rad/s made a grid starting at 0."""
    make()


def test_the_default_grid_of_an_extreme_model_is_finite_and_covers_its_corners():
    from frachybrid.frequency.response import OMEGA_DECADES, default_omega

    w = default_omega(fh.npid(1e30, 1e-320, 238, 530) * G)
    assert np.all(np.isfinite(w))
    assert w[0] > 0
    assert w[0] >= 10.0**-OMEGA_DECADES
    plain = default_omega(fh.tf("1/(s+10)"))
    assert plain[0] == pytest.approx(1e-2)
    assert plain[-1] == pytest.approx(1e4)


def test_margins_with_a_negligible_term_are_those_without_it():
    """``kp = 1e-300`` overflowed the default grid; the margins are those of ``13.4/s^0.75 · G``."""
    m = fh.margins(fh.fpi(1e-300, 13.4, 0.75) * G)
    ref = fh.margins(fh.tf("13.4/s^0.75") * G)
    assert m.phase_margin == pytest.approx(ref.phase_margin, rel=1e-12)
    assert m.gain_margin == pytest.approx(ref.gain_margin, rel=1e-12)


@pytest.mark.parametrize(
    ("Ts", "method", "message"),
    [
        (1e-300, "tustin-cfe", r"Ts \(s\) must be >= 1e-15, got 1e-300"),
        (1e308, "oustaloup-tustin", r"Ts \(s\) must be <= 1e\+12, got 1e\+308"),
        (0.0, "gl", r"Ts \(s\) must be >= 1e-15"),
    ],
)
def test_sampling_periods_outside_the_range_are_refused(Ts, method, message):
    with pytest.raises(fh.ModelError, match=message):
        fh.discretize(fh.fpi(1, 1, 0.5), Ts, method)


def test_the_schemas_ts_range_is_the_librarys():
    from frachybrid.discrete.controller import TS_RANGE
    from frachybrid.scenario.schema import DiscreteSpec

    props = DiscreteSpec.model_json_schema()["properties"]["Ts"]
    assert (props.get("minimum", props.get("ge")), props.get("maximum", props.get("le"))) == TS_RANGE


@pytest.mark.parametrize(
    ("band", "message"),
    [
        ((5e-324, 1e308), r"band\[0\] \(rad/s\) must be >= 1e-100, got 5e-324"),
        ((1e-3, 1e308), r"band\[1\] \(rad/s\) must be <= 1e\+100"),
    ],
)
def test_oustaloup_bands_beyond_float_range_are_refused(band, message):
    from frachybrid.discrete.methods import OustaloupTustin

    with pytest.raises(fh.ModelError, match=message):
        OustaloupTustin(6, band)
    with pytest.raises(fh.ModelError, match=r"wb \(rad/s\) must be >= 1e-100"):
        fh.oustaloup(0.5, 5e-324, 1.0)


def test_a_requested_band_far_below_nyquist_is_refused():
    with pytest.raises(fh.ModelError, match=r"omega_low = 4.94066e-324 rad/s is more than 12 decades below"):
        fh.discretize(fh.fpi(1, 1, 0.5), 1e-3, band=(5e-324, 1e3))


BASE = {
    "plant": {"model": "1/(s+1)"},
    "simulation": {"t_final": 1.0, "dt": 0.01},
}
RESET = {"kind": "reset", "A_r": [[0.0, 0.0], [0.0, -1.0]], "B_r": [1.0, 1.0], "C_r": [1.0, 1.0]}


@pytest.mark.parametrize(
    ("controller", "message"),
    [
        (
            {"kind": "reset_pi", "kp": 1.0, "ki": 0.0},
            r"ki = 0 with kp = 1: the integral time kp/ki is not > 0",
        ),
        ({"kind": "reset_pi", "kp": 1.0, "ki": -5.0}, r"ki = -5 with kp = 1"),
        (
            {**RESET, "A_r": [[0.0, 1.0], [0.0]]},
            r"A_r must be 2 x 2 \(A_r has 2 rows\), got 2 rows of lengths \[2, 1\]",
        ),
        ({**RESET, "A_R": [[1.0]]}, r"A_R must be 2 x 2 .* got 1 rows of lengths \[1\]"),
        ({**RESET, "B_r": [1.0]}, r"B_r needs 2 entries \(A_r is 2 x 2\), got 1"),
        ({**RESET, "C_r": [1.0, 1.0, 1.0]}, r"C_r needs 2 entries"),
        ({**RESET, "B_R": [1.0]}, r"B_R needs 2 entries"),
        ({**RESET, "alpha": [0.5]}, r"alpha needs 2 orders"),
    ],
)
def test_controller_shapes_and_gains_are_checked_by_the_schema(controller, message):
    """A ragged A_r gave ValueError, a wrong-sized A_R IndexError, ki = 0 ZeroDivisionError."""
    data = {**json.loads(json.dumps(BASE)), "controller": controller}
    with pytest.raises(fh.ScenarioError, match=message):
        scenario.parse(data)


def test_a_valid_general_reset_builds_and_runs():
    data = {**json.loads(json.dumps(BASE)), "controller": RESET}
    s = scenario.parse(data)
    from frachybrid.scenario import run

    r, _ = run.simulate(s)
    assert np.all(np.isfinite(r.y))


def test_the_polynomial_plant_form_is_the_model_string():
    """``num``/``den`` (highest power first) passed plain lists to ``tf``, which takes terms."""
    from frachybrid.scenario.build import build_plants

    s = scenario.parse(
        {**BASE, "plant": {"num": [3e6], "den": [1, 1810, 1e6]}, "controller": {"kind": "pid", "kp": 1.0}}
    )
    (g,) = build_plants(s.plant)
    w = np.logspace(-1, 5, 50)
    assert np.allclose(g.freqresp(w), G.freqresp(w), rtol=1e-14)
    with pytest.raises(fh.ScenarioError, match=r"plant\.den"):
        scenario.parse({**BASE, "plant": {"num": [1.0], "den": []}, "controller": {"kind": "pid", "kp": 1.0}})


def test_an_oustaloup_band_without_the_oustaloup_memory_is_refused():
    data = {
        **BASE,
        "controller": {"kind": "fpi", "kp": 1.0, "ki": 1.0, "lam": 0.5},
        "simulation": {"t_final": 1.0, "dt": 0.01, "memory": "keep", "oustaloup": {"band": [1e-3, 1e3]}},
    }
    with pytest.raises(
        fh.ScenarioError, match=r"applies to memory = \"oustaloup\" or \"reset-restart\", not 'keep'"
    ):
        scenario.parse(data)


def test_a_power_whose_coefficients_overflow_is_a_typed_error_without_a_warning():
    """Found by the parser's hypothesis test: ``(((s)+(40))^3)^64`` overflowed in the vectorised
    product with a RuntimeWarning before the typed error."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises((fh.ModelError, fh.ParseError), match="overflows"):
            fh.tf("(((s)+(40))^3)^64")
