"""The report, computed once for the tests of this folder (fast settings)."""

from __future__ import annotations

import pytest

from frachybrid.report.build import reproduce


@pytest.fixture(scope="session")
def doc(tmp_path_factory):
    out = tmp_path_factory.mktemp("independent")
    return reproduce(out, formats=("json",), fast=True, progress=False)


def finding(doc, key):
    """One finding of the report by its key."""
    for ex in doc["examples"]:
        for f in ex["findings"]:
            if f["key"] == key:
                return f
    raise KeyError(key)
