"""The house's floors: no import circle between packages, function-local and lazy imports included.

Imports under ``if TYPE_CHECKING:`` are type annotations only and are not counted.  A package may use
a lower one; the lower one learns about the upper one only through a protocol it defines itself
(``frachybrid.hybrid.sampled`` for the discrete controllers).
"""

from __future__ import annotations

import ast
import itertools
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "src" / "frachybrid"
PACKAGES = sorted(p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").exists())


def _package(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in PACKAGES else None


def _imports(path: Path) -> list[tuple[str, int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    typing_only = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for n in ast.walk(node)
    }
    out = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.module, node.lineno))
        elif isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", "") == "lazy_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
        ):
            out.append((str(node.args[0].value), node.lineno))
    return out


def package_graph() -> dict[str, dict[str, list[str]]]:
    """``graph[a][b]``: where package ``a`` imports package ``b`` (``file:line``)."""
    graph: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            for module, line in _imports(f):
                target = _package(module) if module.startswith("frachybrid.") else None
                if target and target != pkg:
                    graph[pkg][target].append(f"{f.relative_to(ROOT.parent)}:{line}")
    return graph


def _cycle(graph: dict[str, dict[str, list[str]]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, {})):
            if state.get(w) == 1:
                return [*stack[stack.index(w) :], w]
            if w not in state and (found := visit(w)):
                return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def test_the_scan_sees_the_known_edges():
    g = package_graph()
    assert "models" in g["frequency"]
    assert "hybrid" in g["discrete"]  # discrete implements hybrid's sampled-controller protocol


def test_no_import_circle_between_packages():
    g = package_graph()
    cycle = _cycle(g)
    where = [f"{a} -> {b}: {g[a][b][:3]}" for a, b in itertools.pairwise(cycle)] if cycle else []
    assert cycle is None, "import circle " + " -> ".join(cycle or []) + "\n" + "\n".join(where)


@pytest.mark.parametrize(
    ("lower", "upper"), [("models", "frequency"), ("hybrid", "discrete"), ("models", "hybrid")]
)
def test_lower_floors_do_not_import_upper_ones(lower, upper):
    assert upper not in package_graph().get(lower, {}), package_graph()[lower][upper]


def test_a_circle_is_found_when_there_is_one():
    assert _cycle({"a": {"b": ["x"]}, "b": {"a": ["y"]}}) == ["a", "b", "a"]
