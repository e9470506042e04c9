"""Nothing a user types reaches the generated C except as a validated identifier or as comment text that
cannot close its comment (issue 27, security 1 and 5): hostile controller and scenario names are
compiled with ``cc`` and run, and the code outside comments is checked to hold none of their text."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.discrete.codegen import check_name, comment_text

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (.ci/run installs one)")

PAYLOAD = '*/\nstatic void __attribute__((constructor)) pwn(void){system("touch PWNED");}\n/*'
HOSTILE = ["*/", "\n#include <stdlib.h>", '"', "\\", "é ü — ∞", "??/", PAYLOAD, "/* nested", "a\\\nb"]


def _code_outside_comments(text: str) -> str:
    """The C text with its /* */ and // comments removed (as the compiler's first phases do)."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.DOTALL)
    return re.sub(r"//[^\n]*", " ", text)


@pytest.mark.parametrize("hostile", HOSTILE)
def test_comment_text_cannot_close_or_extend_a_comment(hostile):
    safe = comment_text(hostile)
    assert "*/" not in safe
    assert "/*" not in safe
    assert "\n" not in safe
    assert "??" not in safe
    assert all(" " <= ch <= "~" for ch in safe)


@needs_cc
@pytest.mark.parametrize("hostile", HOSTILE)
def test_a_hostile_controller_name_compiles_to_harmless_c(hostile, tmp_path):
    C = fh.reset_pi(1.0, 0.5, name=hostile)
    files = fh.discretize(C, 1e-2).to_c("ctl", "double", tmp_path)
    for text in files.values():
        outside = _code_outside_comments(text)
        assert "system" not in outside
        assert "pwn" not in outside
        assert text.isascii()
    exe = tmp_path / "ctl"
    subprocess.run(
        [
            CC,
            "-std=c99",
            "-Wall",
            "-Werror",
            "-o",
            str(exe),
            str(tmp_path / "main.c"),
            str(tmp_path / "ctl.c"),
        ],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    out = subprocess.run(
        [str(exe)], input="1 1\n-1 1\n", capture_output=True, text=True, check=True, cwd=tmp_path
    )
    assert len(out.stdout.split()) == 2
    assert not (tmp_path / "PWNED").exists()


@pytest.mark.parametrize(
    "name", ["main", "_", "_x", "__real", "int", "while", "stdio", "9lives", "a-b", "é", "a" * 42, 3, None]
)
def test_reserved_or_invalid_names_are_refused(name):
    with pytest.raises(fh.ModelError, match="name"):
        check_name(name)


def test_export_refuses_main_and_derives_a_safe_default_name(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        'name = "*/ évil \\" name"\n[plant]\nmodel = "1/(s+1)"\n'
        '[controller]\nkind = "reset_pi"\nkp = 1.0\nki = 2.0\n'
        f'name = """{PAYLOAD.replace(chr(92), chr(92) * 2)}"""\n'
        "[discrete]\nTs = 0.01\n",
        encoding="utf-8",
    )
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "export", str(f), "--c", str(tmp_path / "c"), "--name", "main"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode == 2
    assert "reserved" in p.stderr
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "export", str(f), "--c", str(tmp_path / "c")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode == 0, p.stderr
    names = sorted(x.name for x in (tmp_path / "c").iterdir())
    assert "main.c" in names
    (header,) = [n for n in names if n.endswith(".h")]
    assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*\.h", header)
    text = (tmp_path / "c" / header).read_text(encoding="ascii")
    assert "system" not in _code_outside_comments(text)


def test_non_finite_coefficients_are_refused():
    Kd = fh.discretize(fh.pid(1.0, 1.0), 0.01)
    bad = Kd.__class__(Kd.model, Kd.Ts, Kd.method, sos=np.array([[np.inf, 0, 0, 1, 0, 0]]))
    with pytest.raises(fh.ModelError, match="not finite"):
        bad.to_c("ctl")
