"""Scenario files with the reset element families (fore, sore, cglp, pi_cglp) and the closed-loop
analysis (``analyses = ["closed_loop"]``, ``frachybrid analyze --closed-loop``)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.scenario import run
from frachybrid.scenario.build import build_controller
from frachybrid.scenario.files import load, parse

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "examples" / "scenarios" / "motor-pi-cglp.toml"


def scenario(controller: dict, analyses: list[str] | None = None) -> dict:
    return {
        "name": "t",
        "plant": {"model": "1/(s*(0.1*s+1))"},
        "controller": controller,
        "analyses": analyses or ["df_margins"],
    }


@pytest.mark.parametrize(
    ("spec", "made"),
    [
        ({"kind": "fore", "omega_r": 2.0, "gamma": 0.3, "k": 1.5, "alpha": 0.7}, fh.fore(2.0, 0.3, 1.5, 0.7)),
        ({"kind": "sore", "omega_r": 3.0, "zeta": 0.4, "gamma": -0.2}, fh.sore(3.0, 0.4, -0.2)),
        (
            {"kind": "cglp", "omega_r": 1.0, "omega_f": 30.0, "gamma": 0.2, "k": 2.0},
            fh.cglp(1.0, 30.0, 0.2, 2.0),
        ),
        (
            {"kind": "pi_cglp", "kp": 2.0, "omega_i": 0.3, "omega_r": 0.3, "omega_f": 30.0, "gamma": 0.3},
            fh.pi_cglp(2.0, 0.3, 0.3, 30.0, 0.3),
        ),
    ],
    ids=["fore", "sore", "cglp", "pi_cglp"],
)
def test_each_family_builds_its_factory(spec: dict, made: fh.ResetController) -> None:
    built = build_controller(parse(scenario(spec)).controller)
    for field in ("A_r", "B_r", "C_r", "A_R", "alpha"):
        assert np.array_equal(getattr(built, field), getattr(made, field)), field
    assert built.D_r == made.D_r


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"kind": "fore", "omega_r": 1.0, "gamma": 1.5}, "outside \\(-1, 1\\]"),
        ({"kind": "fore", "omega_r": -1.0}, "not positive"),
        ({"kind": "cglp", "omega_r": 10.0, "omega_f": 5.0, "gamma": 0.0}, "must exceed omega_r"),
        ({"kind": "sore", "omega_r": 1.0}, "zeta"),
    ],
)
def test_bad_family_parameters_name_the_field(spec: dict, match: str) -> None:
    with pytest.raises(fh.ScenarioError, match=match):
        parse(scenario(spec))


def test_closed_loop_analysis_rows() -> None:
    out = run.analyze(load(MOTOR))
    row = out["closed_loop"][0]
    ps = fh.pseudo_sensitivity(
        fh.Loop("1/(s*(0.1*s+1))", build_controller(load(MOTOR).controller)), [row["at_omega"]]
    )
    assert row["peak_pseudo_sensitivity_db"] == pytest.approx(20 * np.log10(ps.magnitude[0]), abs=1e-9)
    assert row["two_resets_everywhere"] is False
    assert row["more_resets_between"][1] < 3.0 < row["at_omega"]


def test_closed_loop_is_skipped_for_a_linear_controller() -> None:
    out = run.analyze(parse(scenario({"kind": "pid", "kp": 1.0, "ki": 0.1, "kd": 0.0}, ["closed_loop"])))
    assert "reset controllers" in out["closed_loop"]["skipped"]


def test_closed_loop_says_why_it_does_not_apply() -> None:
    spec = {"kind": "reset_pi", "kp": 1.0, "ti": 1.0, "condition": {"kind": "periodic", "period": 0.5}}
    out = run.analyze(parse(scenario(spec, ["closed_loop"])))
    assert "zero crossing" in out["closed_loop"][0]["skipped"]


def test_cli_closed_loop_json() -> None:
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid.cli", "analyze", "servo-fpci", "--closed-loop", "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode == 0, p.stderr
    row = json.loads(p.stdout)["closed_loop"][0]
    assert row["two_resets_everywhere"] is False  # the paper's FPCI resets more often below ~5.8 rad/s
    assert row["peak_linear_sensitivity_db"] > row["peak_pseudo_sensitivity_db"]
