"""The README's Python snippets run (documentation never rots)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).parent.parent / "README.md"


def test_readme_snippets_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks
    ns: dict[str, object] = {}
    for block in blocks:
        exec(block, ns)
    assert "stable" in capsys.readouterr().out


def test_readme_first_lines_are_the_two_commands():
    lines = README.read_text().splitlines()
    code = lines[lines.index("```bash") + 1 : lines.index("```bash") + 3]
    assert code == ["pip install -e . && frachybrid reproduce", 'pip install -e ".[dev]" && pytest']
