"""The scenario commands through real subprocesses: every shipped scenario, every command's --json."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from frachybrid import scenario

ROOT = Path(__file__).resolve().parents[1]
USER = ROOT / "examples" / "scenarios" / "viscoelastic-fpi.toml"
SHIPPED = list(scenario.shipped())


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "frachybrid.cli", *args], capture_output=True, text=True, check=False, cwd=cwd
    )


@pytest.mark.parametrize("name", SHIPPED)
def test_simulate_json_for_every_shipped_scenario(name):
    p = run("simulate", name, "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert set(doc) >= {
        "metrics",
        "reset_times",
        "switch_times",
        "events_truncated",
        "zeno",
        "diverged",
        "settings",
    }
    assert set(doc["metrics"]) >= {
        "ise",
        "iae",
        "itae",
        "max_u",
        "overshoot_pct",
        "settling_time",
        "limit_cycle",
    }
    assert doc["diverged"] is None
    kind = scenario.load(name).controller.kind
    if kind in ("clegg", "pi_ci", "reset_pi", "reset"):
        assert doc["reset_times"], "a reset controller resets"
    assert p.stderr == ""  # no progress output when stderr is not a terminal


@pytest.mark.parametrize("name", SHIPPED)
def test_analyze_json_for_every_shipped_scenario(name):
    p = run("analyze", name, "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    for a in scenario.load(name).analyses:
        assert a in doc


def test_vehicle_analysis_values():
    doc = json.loads(run("analyze", "vehicle-fpi", "--json").stdout)
    assert doc["quadratic_stability"]["quadratically_stable"] is True
    assert doc["quadratic_stability"]["max_phase_difference_deg"] == pytest.approx(7.522, abs=1e-3)
    assert doc["margins"][0]["phase_margin_deg"] == pytest.approx(80.688, abs=1e-3)


def test_a_user_scenario_is_simulated_and_tuned_from_the_shell(tmp_path):
    p = run("tune", str(USER), "--write", str(tmp_path / "tuned.toml"), "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["feasible"] is True
    assert all(r["passed"] for r in doc["specs"])
    # one quantity, one number: the spec table's phase difference is the report's (it printed 26.774
    # in the table and 26.799 on the next line)
    (q,) = [r for r in doc["specs"] if r["spec"] == "quadratic_stability"]
    assert q["achieved"] == doc["max_phase_difference_deg"]
    tuned = tomllib.loads((tmp_path / "tuned.toml").read_text())
    assert tuned["controller"]["kp"] == pytest.approx(doc["parameters"]["kp"])
    p = run("simulate", str(tmp_path / "tuned.toml"), "--csv", "out.csv", "--plot", "out.svg", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "switches" in p.stdout
    header = (tmp_path / "out.csv").read_text().splitlines()[0]
    assert header.startswith("t,r,y,u,e,mode,after_event")
    assert "position (mm)" in (tmp_path / "out.svg").read_text()


def test_tune_exit_code_is_1_when_a_spec_is_unmet(tmp_path):
    data = tomllib.loads(USER.read_text())
    data["specs"] = [
        {"kind": "phase_margin", "target": 175.0, "omega": 1.0},
        {"kind": "crossover", "omega": 1.0},
    ]
    data["tuning"]["n_starts"] = 2
    path = tmp_path / "hard.json"
    path.write_text(json.dumps(data))
    p = run("tune", str(path), "--json")
    assert p.returncode == 1, p.stderr
    assert json.loads(p.stdout)["feasible"] is False


def test_scenarios_schema_version_and_info():
    p = run("scenarios", "--json")
    names = [d["name"] for d in json.loads(p.stdout)]
    assert names == SHIPPED
    p = run("scenarios", "servo-fpci")
    assert tomllib.loads(p.stdout)["controller"]["alpha"] == 0.75
    assert json.loads(run("scenarios", "servo-fpci", "--json").stdout)["name"] == "servo-fpci"
    sch = json.loads(run("schema").stdout)
    assert sch["title"] == "frachybrid scenario"
    assert run("--version").stdout.strip() == "frachybrid 0.1.0"
    assert json.loads(run("info", "--json").stdout)["version"] == "0.1.0"
    tfj = json.loads(run("tf", "1/(s^0.5+1)", "--margins", "--json").stdout)
    assert tfj["stability"]["verdict"] == "stable"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("simulate", "nosuch"), "no such file or shipped scenario"),
        (("simulate", "vehicle-fp"), "did you mean 'vehicle-fpi'"),
        (("simulate",), "required"),
        (("simulate", "vehicle-fpi", "--plot", "x.txt"), "use a .png, .svg or .pdf"),
    ],
)
def test_bad_input_is_one_line_on_stderr_with_exit_code_2(args, message, tmp_path):
    p = run(*args, cwd=tmp_path)
    assert p.returncode == 2
    assert p.stdout == ""
    assert p.stderr.count("\n") == 1
    assert message in p.stderr
    assert "Traceback" not in p.stderr


def test_schema_error_from_a_file_names_the_field(tmp_path):
    path = tmp_path / "S.toml"
    text = USER.read_text().replace("lam = 0.8", "lam = 2.5")
    path.write_text(text)
    p = run("simulate", str(path))
    assert p.returncode == 2
    assert f"{path}: controller.lam: 2.5 is outside (0, 2]" in p.stderr


def test_scenario_report_html_has_anchors_and_no_external_url(tmp_path):
    p = run("report", "vehicle-pid", "--out", str(tmp_path / "rep"), "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["provenance"]["packages"]["numpy"]
    page = (tmp_path / "rep" / "report.html").read_text()
    links = re.findall(r"href='#([^']+)'", page)
    ids = set(re.findall(r"id='([^']+)'", page))
    assert links
    assert all(a in ids for a in links)
    assert not re.search(r"(src|href)=['\"]https?://", page)
    assert "<figcaption>" in page
    assert (tmp_path / "rep" / "bode.svg").exists()
    assert "speed (km/h)" in (tmp_path / "rep" / "response.svg").read_text()


def test_export_c_from_a_scenario_compiles_and_runs(tmp_path):
    import shutil

    p = run("export", "microactuator-general-reset", "--c", str(tmp_path / "c"), "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["files"] == ["main.c", "microactuator_general_reset.c", "microactuator_general_reset.h"]
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path / "c" / "m"
    subprocess.run(
        [cc, "-std=c99", "-Wall", "-Werror", "-pedantic", "-o", str(exe),
         str(tmp_path / "c" / "main.c"), str(tmp_path / "c" / "microactuator_general_reset.c")],
        check=True,
    )  # fmt: skip
    out = subprocess.run([str(exe)], input="1 1\n0.5 1\n-0.1 1\n", capture_output=True, text=True, check=True)
    assert len(out.stdout.split()) == 3
    p = run("export", "servo-pi", "--c", str(tmp_path / "d"))
    assert p.returncode == 2
    assert "discrete: missing" in p.stderr


def test_simulate_sampled_uses_the_discrete_controller():
    doc = json.loads(run("simulate", "microactuator-general-reset", "--sampled", "--json").stdout)
    cont = json.loads(run("simulate", "microactuator-general-reset", "--json").stdout)
    assert doc["settings"]["sampled"]["Ts"] == 1e-5
    assert len(doc["reset_times"]) == len(cont["reset_times"])
    assert abs(doc["metrics"]["overshoot_pct"] - cont["metrics"]["overshoot_pct"]) < 0.5


@pytest.mark.parametrize(
    ("plant", "controller", "message"),
    [
        ('model = "exp(-0.1*s)/(s+1)"', 'kind = "pid"\nkp = 1\nki = 1', "plant.model: .* delay of 0.1 s"),
        (
            'model = "1/(s+1)"',
            'kind = "reset_pi"\nkp = 1\nki = -5',
            "controller: ki = -5 with kp = 1: the integral",
        ),
        (
            'model = "1/(s+1)"',
            'kind = "reset_pi"\nkp = 1\nki = 0',
            "controller: ki = 0 with kp = 1: the integral",
        ),
    ],
)
def test_errors_met_while_building_name_the_file_and_the_field(tmp_path, plant, controller, message):
    f = tmp_path / "s.toml"
    f.write_text(
        f'name = "s"\n[plant]\n{plant}\n[controller]\n{controller}\n[simulation]\nt_final = 1.0\ndt = 1e-3\n',
        encoding="utf-8",
    )
    p = run("simulate", str(f))
    assert p.returncode == 2
    assert re.match(rf"frachybrid: error: {re.escape(str(f))}: {message}", p.stderr), p.stderr
    assert p.stderr.count("\n") == 1
