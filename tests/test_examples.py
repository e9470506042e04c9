"""Every script in examples/ runs and prints the numbers it is about (documentation never rots)."""

from __future__ import annotations

import re
import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))

#: What each example must print: regular expressions, checked against independently known values
#: (margins from python-control on the integer-order PID loop; the exact FPI numbers of the report).
EXPECTED = {
    "cglp_loop_shaping.py": [
        r"CgLp first harmonic at 3 rad/s: gain 1\.000000, lead 25\.0000 deg",
        r"\|N_1 P\| at 3 rad/s = 1\.000000",
        r"relative difference \d\.\de-0[5-9]",
    ],
    "vehicle_margins.py": [
        r"FPI on throttle G1: crossover 0\.8497 rad/s, phase margin 80\.69 deg, closed loop stable",
        r"PID on throttle G1: crossover 0\.5414 rad/s, phase margin 68\.38 deg, closed loop stable",
    ],
    "vehicle_design.py": [
        r"max phase difference 10\.58 deg \(paper prints 10\.57\)",
        r"max phase difference 7\.52 deg \(paper prints 27\.35\)",
        r"K_p = Re K\(jω_cp\) = 0\.1726",
        r"feasible: True",
    ],
}


def test_every_example_has_expectations():
    assert {p.name for p in EXAMPLES} <= set(EXPECTED)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_prints_its_numbers(path, capsys):
    runpy.run_path(str(path), run_name="__main__")
    out = capsys.readouterr().out
    for pattern in EXPECTED[path.name]:
        assert re.search(pattern, out), f"{path.name}: {pattern!r} not in output"


def test_pid_margins_expectation_is_independent():
    import control

    L = control.tf([0.223, 0.1, 0.11], [1, 0]) * control.tf([4.39], [1, 0.1746])
    _, pm, _, wc = control.margin(L)
    assert f"{wc:.4f}" == "0.5414"
    assert f"{pm:.2f}" == "68.38"
