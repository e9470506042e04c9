"""The diffusive memory everywhere a memory policy is: scenario files (continuous and discrete),
the CLI (simulate, simulate --sampled, export to C) and sweeps."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.errors import ScenarioError
from frachybrid.scenario import run
from frachybrid.scenario.build import build_controller, build_discrete
from frachybrid.scenario.files import load, parse

ROOT = Path(__file__).resolve().parents[2]
SERVO = ROOT / "examples" / "scenarios" / "servo-fpci-diffusive.toml"


def test_the_example_file_simulates_its_rule_continuous_and_sampled():
    s = load(SERVO)
    r = run.simulate(s)[0]
    C = build_controller(s.controller)
    direct = fh.simulate(fh.Loop("0.93/(0.61*s+1)", C), 8.0, 1e-3, memory=fh.Diffusive("dc-jump"))
    assert r.settings["memory"] == "diffusive-dc-jump"
    np.testing.assert_allclose(r.y, direct.y, rtol=0, atol=1e-12)
    Kd = build_discrete(s)
    assert (Kd.memory, Kd.horizon) == ("diffusive-dc-jump", 100.0)
    rs = run.simulate(s, sampled=True)[0]
    assert np.max(np.abs(rs.y - np.interp(rs.t, r.t, r.y))) < 0.05  # Ts = 5 ms against continuous


def _file(discrete: dict) -> dict:
    return {
        "name": "t",
        "plant": {"model": "1/(s+1)"},
        "controller": {"kind": "clegg", "alpha": 0.5},
        "simulation": {"t_final": 1.0, "dt": 1e-3},
        "discrete": {"Ts": 1e-3, **discrete},
    }


@pytest.mark.parametrize(
    ("discrete", "match"),
    [
        ({"memory": "keep", "horizon": 10.0}, "horizon applies to a diffusive memory"),
        ({"memory": "restart", "tol": 1e-6}, "tol applies to a diffusive memory"),
        ({"memory": "diffusive-erase", "horizon": 1e-4}, "must exceed Ts"),
        ({"memory": "diffusive-forget"}, "diffusive-forget"),
    ],
)
def test_bad_discrete_diffusive_settings_are_refused_by_name(discrete, match):
    with pytest.raises(ScenarioError, match=match):
        parse(_file(discrete))


def test_the_discrete_section_passes_horizon_and_tol():
    Kd = build_discrete(parse(_file({"memory": "diffusive-scale", "horizon": 5.0, "tol": 1e-6})))
    ref = fh.discretize(fh.clegg(1.0, 0.5), 1e-3, memory="diffusive-scale", horizon=5.0, tol=1e-6)
    assert Kd.rule == "scale"
    np.testing.assert_array_equal(Kd.filters[0].w, ref.filters[0].w)


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (.ci/run installs one)")
def test_export_writes_c_that_compiles_and_runs_the_rule(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "frachybrid.cli", "export", str(SERVO), "--c", str(tmp_path), "--json"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    doc = json.loads(out.stdout)
    assert "diffusive-dc-jump" in doc["controller"]
    name = "servo_fpci_diffusive"
    exe = tmp_path / "ctl"
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off",
         "-o", str(exe), str(tmp_path / "main.c"), str(tmp_path / f"{name}.c")],
        check=True, capture_output=True,
    )  # fmt: skip
    e = np.sin(np.arange(400) / 30.0)
    res = subprocess.run([str(exe)], input="\n".join(f"{float(v)!r} 1" for v in e) + "\n",
                         capture_output=True, text=True, check=True)  # fmt: skip
    u, _ = build_discrete(load(SERVO)).simulate(e, np.ones_like(e))
    np.testing.assert_allclose(np.array(res.stdout.split(), dtype=float), u, rtol=1e-12, atol=1e-14)


def test_a_sweep_runs_under_a_diffusive_memory():
    """Each case equals the direct simulation under the same rule."""
    r = fh.sweep(
        "servo-fpci", grid={"controller.alpha": [0.5, 0.75]}, memory="diffusive-dc-jump",
        evaluate="metrics", executor="serial", t_final=4.0, dt=1e-3,
    )  # fmt: skip
    df = r.to_pandas()
    for alpha, ise in zip(df["controller.alpha"], df["ise"], strict=True):
        s = load("servo-fpci")
        C = build_controller(s.controller.model_copy(update={"alpha": float(alpha)}))
        direct = fh.simulate(fh.Loop("0.93/(0.61*s+1)", C), 4.0, 1e-3, memory="diffusive-dc-jump")
        assert ise == pytest.approx(direct.metrics()["ise"], rel=1e-9)
