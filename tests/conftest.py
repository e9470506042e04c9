"""Shared fixtures: tests leave global state untouched."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import os

import numpy as np
import pytest
from hypothesis import settings

#: CI (``.ci/run`` sets ``CI``) draws the same property-test examples on every run, so that a
#: submission's verdict does not depend on the draw; elsewhere each run draws afresh and keeps
#: exploring (a failing draw is replayed from ``.hypothesis/`` until fixed).
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

#: Set by mutmut while it runs the tests against mutants (``tools/mutation.py``): its trampolines add
#: stack frames to every call, so a test of the recursion limits cannot run under it.
UNDER_MUTMUT = bool(os.environ.get("MUTANT_UNDER_TEST"))


@pytest.fixture(autouse=True)
def _no_global_state_leak():
    state = np.random.get_state()
    err = np.geterr()
    yield
    assert np.geterr() == err, "a test changed numpy's error state"
    np.random.set_state(state)
    import matplotlib.pyplot as plt

    plt.close("all")


def pytest_collection_modifyitems(config, items):
    """Skip the tests marked ``deep_recursion`` or ``subprocess`` under mutmut (see :data:`UNDER_MUTMUT`)."""
    if not UNDER_MUTMUT:
        return
    reasons = {
        "deep_recursion": "recursion-limit test: mutmut's trampolines deepen the stack",
        "subprocess": "runs frachybrid in a child process, outside mutmut's bookkeeping",
    }
    for item in items:
        for mark, reason in reasons.items():
            if mark in item.keywords:
                item.add_marker(pytest.mark.skip(reason=reason))
