"""Claims as tests: every "holds", "equals", "exact" or "exactly" in a docstring of the package or in the
README is registered in ``tests/claims.py`` with the test that fails if it stops being true (or with
the reason the word is not a claim), and every registered test exists."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.claims import CLAIMS, TERM

ROOT = Path(__file__).resolve().parents[1]
WORDS = re.compile(r"\b(holds|equals|exact|exactly)\b", re.IGNORECASE)


def _claim_lines() -> dict[str, list[str]]:
    """The lines with one of the words: in every docstring of ``src/frachybrid`` and in the README."""
    out: dict[str, list[str]] = {}
    for path in sorted((ROOT / "src" / "frachybrid").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node)
                for line in (doc or "").splitlines():
                    if WORDS.search(line):
                        out.setdefault(str(path.relative_to(ROOT)), []).append(line.strip())
    for line in (ROOT / "README.md").read_text(encoding="utf-8").splitlines():
        if WORDS.search(line):
            out.setdefault("README.md", []).append(line.strip())
    return out


LINES = _claim_lines()


def test_every_claim_line_is_registered():
    missing = []
    for where, lines in LINES.items():
        fragments = [f for f, _ in CLAIMS.get(where, [])]
        missing += [f"{where}: {line}" for line in lines if not any(f in line for f in fragments)]
    assert not missing, "register these in tests/claims.py with their test:\n" + "\n".join(missing)


def test_every_registered_fragment_still_matches_a_line():
    stale = [
        f"{where}: {fragment}"
        for where, entries in CLAIMS.items()
        for fragment, _ in entries
        if not any(fragment in line for line in LINES.get(where, []))
    ]
    assert not stale, "fragments that match no claim line (the text changed): " + "; ".join(stale)


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name.startswith("test")}


@pytest.mark.parametrize("where", sorted(CLAIMS))
def test_every_registered_test_exists(where):
    for fragment, evidence in CLAIMS[where]:
        if isinstance(evidence, str):
            assert evidence.startswith(TERM), (where, fragment)
            assert len(evidence) > len(TERM) + 5, (where, fragment)
            continue
        assert evidence, (where, fragment)
        for test_id in evidence:
            file, _, name = test_id.partition("::")
            path = ROOT / file
            assert path.exists(), test_id
            assert name in _test_names(path), test_id
