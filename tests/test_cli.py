from __future__ import annotations

import subprocess
import sys

import pytest

from frachybrid.cli import main


def test_info(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "frachybrid 0.1.0" in out
    assert "example:" in out


def test_tf_analysis(capsys, tmp_path):
    assert (
        main(
            [
                "tf",
                "0.15 + 0.07/s^0.71",
                "--times",
                "4.39/(s+0.1746)",
                "--margins",
                "--bode",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "phase margin" in out
    assert (tmp_path / "bode.png").stat().st_size > 1000


def test_parse_error_exit_code(capsys):
    assert main(["tf", "4.39/(s+"]) == 2
    assert "column" in capsys.readouterr().err


@pytest.mark.parametrize("module", ["frachybrid", "frachybrid.cli"])
def test_console_script_help(module):
    r = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True, check=False)
    assert r.returncode == 0
    assert "info" in r.stdout
