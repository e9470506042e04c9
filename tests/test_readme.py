"""The README's Python snippets run and print the numbers their comments state (documentation never rots)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).parent.parent / "README.md"
NUMBER = re.compile(r"-?\d+\.?\d*(?:e-?\d+)?")


def _printed_claims(block: str) -> list[str]:
    """The comment of every ``print(...)`` line: what the README says that line prints."""
    return [
        line.split("#", 1)[1].strip()
        for line in block.splitlines()
        if line.startswith("print(") and "#" in line
    ]


def _agrees(claim: str, output: str) -> bool:
    """Each number in the comment equals the output's number at the comment's precision; words must appear."""
    expected = NUMBER.findall(claim.split("(", maxsplit=1)[0])
    got = NUMBER.findall(output)
    if len(got) < len(expected):
        return False
    for e, g in zip(expected, got, strict=False):
        decimals = len(e.split(".")[1]) if "." in e else 0
        if round(float(g), decimals) != float(e):
            return False
    words = [
        w.strip("'\"")
        for w in re.findall(r"'?[A-Za-z]+'?", claim.split("(", maxsplit=1)[0])
        if w.strip("'\"") in ("True", "False", "stable", "unstable", "marginal")
    ]
    return all(re.search(rf"\b{w}\b", output) for w in words)


def test_readme_snippets_print_what_their_comments_say():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks
    ns: dict[str, object] = {}
    checked = 0
    for block in blocks:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(block, ns)
        lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
        claims = _printed_claims(block)
        assert len(lines) == len(claims), (claims, lines)
        for claim, line in zip(claims, lines, strict=True):
            assert _agrees(claim, line), f"README says {claim!r}, the code prints {line!r}"
            checked += 1
    assert checked >= 3


def test_readme_first_lines_are_the_two_commands():
    lines = README.read_text().splitlines()
    code = lines[lines.index("```bash") + 1 : lines.index("```bash") + 3]
    assert code == ["pip install -e . && frachybrid reproduce", 'pip install -e ".[dev]" && pytest']


def test_claim_checker_rejects_a_wrong_number():
    assert _agrees("0.8497 rad/s, 80.69 deg", "0.8497143050 80.688073537")
    assert not _agrees("0.8497 rad/s, 80.70 deg", "0.8497143050 80.688073537")
    assert not _agrees("'stable'", "unstable")
