"""The status rule of the report (``frachybrid.report.compare``), checked from first principles."""

from __future__ import annotations

import pytest

from frachybrid.errors import ReportError
from frachybrid.report.compare import Printed, claim, compare


@pytest.mark.parametrize(
    ("text", "half"),
    [("10.57", 0.005), ("80", 0.5), ("0.8", 0.05), ("650.3390", 0.00005), ("3.2", 0.05), ("0.18", 0.005)],
)
def test_half_unit_of_the_last_printed_digit(text, half):
    assert Printed(text).half_unit == pytest.approx(half, rel=1e-12)


def test_match_is_printed_precision_plus_uncertainty():
    p = Printed("10.57")
    assert compare("k", "q", 10.574, p, uncertainty=0.0, uncertainty_from="u").status == "match"
    assert compare("k", "q", 10.576, p, uncertainty=0.0, uncertainty_from="u", reason="r").status == "differs"
    assert compare("k", "q", 10.576, p, uncertainty=0.002, uncertainty_from="u").status == "match"


def test_close_shows_its_relative_tolerance_and_needs_a_reason():
    p = Printed("24.56")
    f = compare(
        "k",
        "q",
        24.16,
        p,
        uncertainty=0.0,
        uncertainty_from="u",
        close_rel=0.02,
        reason="sensitivity 24.45 %",
    )
    assert f.status == "close"
    assert f.rel_tolerance == 0.02
    with pytest.raises(ReportError, match="reason"):
        compare("k", "q", 24.16, p, uncertainty=0.0, uncertainty_from="u", close_rel=0.02)
    far = compare(
        "k", "q", 2.77, Printed("3.2"), uncertainty=0.0, uncertainty_from="u", close_rel=0.02, reason="r"
    )
    assert far.status == "differs"
    assert far.rel_tolerance is None


def test_an_uncertainty_needs_its_derivation():
    with pytest.raises(ReportError, match="uncertainty_from"):
        compare("k", "q", 10.574, Printed("10.57"), uncertainty=1e-9, uncertainty_from="")


def test_claims_need_their_numbers():
    assert claim("k", "q", True, True, "numbers").status == "match"
    assert claim("k", "q", False, True, "numbers").status == "differs"
    with pytest.raises(ReportError):
        claim("k", "q", True, True, "")


def test_printed_values_must_be_decimal_strings():
    with pytest.raises(ReportError):
        Printed("about 45")
