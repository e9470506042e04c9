"""tools/mutation.py: the parts that need no mutmut run (names, patterns, merging, the survivor list)."""

from __future__ import annotations

import importlib.util
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location("mutation_tool", ROOT / "tools" / "mutation.py")
    assert spec is not None
    assert spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_module_of_a_function_and_a_method(tool):
    assert tool.module_of("frachybrid.reset.describing.x_clegg_df__mutmut_4") == "frachybrid.reset.describing"
    assert tool.module_of("frachybrid.reset.closedloop.xǁPseudoSensitivityǁplot__mutmut_3") == (
        "frachybrid.reset.closedloop"
    )


def test_module_patterns_select_every_mutant_of_a_module(tool):
    assert tool.mutant_patterns(["frachybrid.metrics", "frachybrid.reset.*"]) == [
        "frachybrid.metrics.*",
        "frachybrid.reset.*",
    ]


def test_a_recheck_merges_the_new_verdicts_into_the_last_run(tool):
    previous = {"m.x_f__mutmut_1": "survived", "m.x_f__mutmut_2": "killed", "m.x_g__mutmut_7": "survived"}
    fresh = {
        "m.x_f__mutmut_1": "killed",  # rechecked: killed by a new test
        "m.x_f__mutmut_2": "not checked",  # not rechecked: mutmut forgot it, the last run's verdict stays
        "m.x_g__mutmut_7": "not checked",  # asked for but not reached: the old verdict stays
    }
    merged = tool.merge(previous, fresh, ["m.x_f__mutmut_1", "m.x_g__mutmut_7"])
    assert merged == {"m.x_f__mutmut_1": "killed", "m.x_f__mutmut_2": "killed", "m.x_g__mutmut_7": "survived"}


def test_every_equivalent_survivor_gives_its_reason():
    data = tomllib.loads((ROOT / "tools" / "mutation_survivors.toml").read_text(encoding="utf-8"))
    entries = data["equivalent"]
    assert entries
    for name, entry in entries.items():
        assert name.startswith("frachybrid."), name
        assert "__mutmut_" in name, name
        reason = entry["reason"]
        other = re.match(r"as (mutmut_\d+)", reason)  # "as mutmut_11": the same reason as that one
        if other:
            assert name.rsplit("__", 1)[0] + "__" + other.group(1) in entries, name
        else:
            assert len(reason) >= 20, name
