"""The report chapter on what a reset of a fractional state means: its equivalences and claims."""

from __future__ import annotations

import pytest

from frachybrid.report.examples import EXAMPLES


@pytest.fixture(scope="module")
def chapter():
    return EXAMPLES["memory"].run(fast=True)


def test_the_equivalences_hold_where_they_should(chapter):
    status = {f.key: f.status for f in chapter.findings}
    assert status["memory.erase_is_restart"] == "match"
    assert status["memory.dc_jump_is_keep"] == "match"
    rows = {
        r["controller"]: r
        for r in chapter.tables["equivalences: max |Δy| on [0, 20] s, 1/(s+1), r = sin t"]["rows"]
    }
    assert rows["PI^0.6+CI^0.6"]["erase vs restart"] > 1e-2  # restart also cuts the PI^α memory
    assert all(r["erase vs oustaloup"] < 1e-3 for r in rows.values())


def test_which_rules_reproduce_the_papers_claims(chapter):
    values = {f.key: f.computed for f in chapter.findings}
    assert values["memory.printed_df_rule"] == "dc-jump"  # the printed DF_FPICI is the keep DF
    assert "dc-jump" in values["memory.fpci_075_rules"]
    assert "erase" not in values["memory.fpci_075_rules"]


def test_the_figure_draws(chapter):
    from frachybrid.plotting.frequency import detached_figures

    with detached_figures():
        figs = EXAMPLES["memory"].figures(chapter)
    assert set(figs) == {"memory_z_reset"}
