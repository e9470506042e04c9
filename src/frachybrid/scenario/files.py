"""Reading, writing and listing scenario files; pydantic errors as one line each.

The shipped scenarios (the paper's loops) live in ``frachybrid/scenario/data/*.toml``; a shipped
scenario's name can be used wherever a file is expected.
"""

from __future__ import annotations

import json
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from frachybrid.errors import ScenarioError
from frachybrid.scenario.schema import Scenario

__all__ = ["dump", "format_errors", "json_schema", "load", "parse", "shipped", "shipped_text"]

#: Fields whose value is a tagged union: pydantic puts the tag in the error location after them.
_UNIONS = {"controller", "rule", "condition", "reset"}


def _path(loc: tuple[Any, ...]) -> str:
    out: list[str] = []
    prev: Any = None
    for part in loc:
        tagged = prev in _UNIONS or (isinstance(prev, int) and out and out[-1].startswith("specs"))
        if isinstance(part, str) and tagged and not part[:1].isupper() and part != "kind":
            prev = None  # the union's tag (e.g. "fpi"): not a field of the file
            continue
        if isinstance(part, int):
            out[-1] = f"{out[-1]}[{part}]" if out else f"[{part}]"
        elif "[" in part or "-" in part or part.startswith("function-"):
            prev = part
            continue
        else:
            out.append(part)
        prev = part
    return ".".join(out) or "(top level)"


def _show(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, dict):
        return "{" + ", ".join(sorted(map(str, v))) + "}"
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


_TYPES = {
    "float_parsing": "a number",
    "float_type": "a number",
    "finite_number": "a finite number",
    "int_parsing": "an integer",
    "int_type": "an integer",
    "int_from_float": "an integer",
    "string_type": "a string",
    "list_type": "a list",
    "tuple_type": "a list",
    "dict_type": "a table",
    "model_type": "a table",
    "model_attributes_type": "a table",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
}


def format_errors(exc: Any) -> list[str]:
    """One line per error of a pydantic ``ValidationError``: ``path: value what was expected``."""
    lines = []
    for e in exc.errors(include_url=False):
        path = _path(tuple(e["loc"]))
        kind, msg, value = e["type"], e["msg"], e.get("input")
        if kind == "missing":
            lines.append(f"{path}: missing (required)")
        elif kind == "extra_forbidden":
            lines.append(
                f"{path}: unknown field (value {_show(value)}); "
                "check the spelling against `frachybrid schema`"
            )
        elif kind == "union_tag_invalid":
            expected = e.get("ctx", {}).get("expected_tags", "")
            lines.append(f"{path}.kind: {_show(e.get('ctx', {}).get('tag'))} is not one of {expected}")
        elif kind == "union_tag_not_found":
            lines.append(f"{path}: missing 'kind' (which variant this table is)")
        elif kind == "frachybrid":
            lines.append(f"{path}: {msg}")
        elif kind == "value_error":
            lines.append(f"{path}: {msg.removeprefix('Value error, ')}")
        elif kind in _TYPES:
            lines.append(f"{path}: {_show(value)} is not {_TYPES[kind]}")
        elif kind == "literal_error":
            lines.append(
                f"{path}: {_show(value)} is not allowed; {msg.replace('Input should be', 'expected')}"
            )
        else:
            lines.append(f"{path}: {_show(value)}: {msg.replace('Input should be', 'expected')}")
    return lines


def parse(data: dict[str, Any], source: str = "scenario") -> Scenario:
    """Validate a scenario given as a dict (as read from TOML or JSON)."""
    from pydantic import ValidationError

    if _depth(data) > MAX_NESTING:
        raise ScenarioError(source, [f"nested deeper than MAX_NESTING = {MAX_NESTING} tables and arrays"])
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        lines = format_errors(exc)
        raise ScenarioError(source, lines) from None


def _shipped_dir() -> Any:
    return resources.files("frachybrid.scenario") / "data"


def shipped() -> dict[str, str]:
    """Names of the shipped scenarios and their one-line descriptions."""
    out = {}
    for f in sorted(_shipped_dir().iterdir(), key=lambda p: p.name):
        if f.name.endswith(".toml"):
            data = tomllib.loads(f.read_text(encoding="utf-8"))
            out[f.name[:-5]] = str(data.get("description", ""))
    return out


def shipped_text(name: str) -> str:
    """The TOML text of a shipped scenario (a name, never a path: letters, digits, ``-`` and ``_``)."""
    valid = isinstance(name, str) and re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}", name) is not None
    f = _shipped_dir() / f"{name}.toml"
    if not valid or not f.is_file():
        from difflib import get_close_matches

        names = list(shipped())
        near = get_close_matches(name, names, n=1)
        hint = f"did you mean {near[0]!r}? " if near else ""
        raise ScenarioError(
            name,
            [
                f"no such file or shipped scenario; {hint}"
                f"(`frachybrid scenarios` lists the {len(names)} shipped)"
            ],
        )
    return f.read_text(encoding="utf-8")


def load(source: str | Path) -> Scenario:
    """Load a scenario from a ``.toml``/``.json`` file or by a shipped scenario's name.

    Raises
    ------
    ScenarioError
        Bad syntax or a value the schema rejects; the message has one line per problem, each
        naming the field path (``controller.alpha: 2.5 is outside (0, 2]``).

    Examples
    --------
    >>> load("vehicle-fpi").controller.kind
    'fpi'
    """
    path = Path(source)
    if path.suffix.lower() in (".toml", ".json") or path.exists():
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ScenarioError(str(source), ["no such file"]) from None
        except UnicodeDecodeError:
            raise ScenarioError(str(source), ["not UTF-8 text"]) from None
        label = str(source)
    else:
        text = shipped_text(str(source))
        label = str(source)
    data = _read(text, path.suffix.lower() == ".json", label)
    return parse(data, label)


#: Deepest nesting of tables and arrays a scenario file may have (the schema needs 4).
MAX_NESTING = 32
#: Largest scenario file read, in bytes.
MAX_FILE_BYTES = 1 << 20


def _depth(data: Any) -> int:
    """Nesting depth of dicts and lists, counted without recursion."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            v = list(v.values())
        if isinstance(v, list):
            deepest = max(deepest, d)
            if d > MAX_NESTING:
                break
            stack.extend((x, d + 1) for x in v)
    return deepest


def _read(text: str, is_json: bool, label: str) -> dict[str, Any]:
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(label, [f"{len(text)} characters, more than MAX_FILE_BYTES = {MAX_FILE_BYTES}"])
    too_deep = f"nested deeper than MAX_NESTING = {MAX_NESTING} tables and arrays"
    try:
        data = json.loads(text) if is_json else tomllib.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(label, [f"line {exc.lineno}: invalid JSON: {exc.msg}"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(label, [f"invalid TOML: {exc}"]) from None
    except RecursionError:
        raise ScenarioError(label, [too_deep]) from None
    if not isinstance(data, dict):
        raise ScenarioError(label, [f"the top level must be an object, got {type(data).__name__}"])
    if _depth(data) > MAX_NESTING:
        raise ScenarioError(label, [too_deep])
    return data


def dump(s: Scenario, fmt: str = "toml") -> str:
    """The scenario as TOML (default) or JSON text (loading it back gives an equal scenario)."""
    data = s.model_dump(mode="json", exclude_none=True)
    if fmt == "json":
        return json.dumps(data, indent=2) + "\n"
    import tomli_w

    return tomli_w.dumps(data)


def json_schema() -> dict[str, Any]:
    """The JSON Schema of scenario files (for editors)."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "frachybrid scenario"
    return schema
