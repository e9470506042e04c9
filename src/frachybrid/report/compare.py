"""How a computed number is set beside the paper's printed one: the status rule, stated once.

A printed value is stored as the string the paper prints (``"10.57"``), so its precision is
known: half a unit of its last printed digit (``0.005`` for ``"10.57"``, ``0.5`` for
``"80"``).  A computed value is compared with it by one rule (:data:`RULE`):

``match``
    ``|computed - printed| <= half a unit of the last printed digit + our numerical
    uncertainty``.  Each finding states its uncertainty and how it was derived
    (``uncertainty_from``): the change when the time step is doubled for simulated values, the
    change on a four times denser frequency grid for margins and phase differences, a rounding
    bound (16 ulp) for closed forms.
``close``
    Not a match, but within a stated relative tolerance; the finding shows that tolerance and
    a computed reason (a number that supports an explanation), never a bare assertion.
``differs``
    Neither; the finding carries a reason, computed where one was found.
``computed``
    No printed counterpart.

Yes/no claims of the paper are ``match`` or ``differs``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal
from typing import Any, Literal

from frachybrid.errors import ReportError

__all__ = ["RULE", "Finding", "Printed", "claim", "compare", "computed"]

Status = Literal["match", "close", "differs", "computed"]

RULE = (
    "match: |computed − printed| ≤ half a unit of the last printed digit + our stated numerical "
    "uncertainty; close: within the relative tolerance shown, with a computed reason; differs: "
    "neither (reason given, computed where one was found); computed: no printed value."
)


@dataclass(frozen=True)
class Printed:
    """A value as the paper prints it.

    Attributes
    ----------
    text : str
        The printed digits (``"10.57"``, ``"0.284"``, ``"80"``).
    unit : str
        Unit of the printed value.
    where : str
        Where it is printed (``"Table II"``, ``"Example 1 text"``).
    """

    text: str
    unit: str = ""
    where: str = ""

    def __post_init__(self) -> None:
        try:
            Decimal(self.text)
        except ArithmeticError:
            raise ReportError(f"printed value {self.text!r} is not a decimal number") from None

    @property
    def value(self) -> float:
        """The printed number."""
        return float(self.text)

    @property
    def half_unit(self) -> float:
        """Half a unit of the last printed digit (the printed precision)."""
        exponent = Decimal(self.text).as_tuple().exponent
        assert isinstance(exponent, int)
        return 0.5 * 10.0**exponent


@dataclass(frozen=True)
class Finding:
    """A reproduced number next to the paper's.

    ``tolerance`` is the absolute match tolerance (printed precision + ``uncertainty``);
    ``rel_tolerance`` the tolerance of a ``close`` status.
    """

    key: str
    quantity: str
    computed: float | str | bool
    paper: str | bool | None
    unit: str
    status: Status
    reason: str = ""
    tolerance: float | None = None
    uncertainty: float | None = None
    rel_tolerance: float | None = None
    where: str = ""
    uncertainty_from: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (with the difference where both values are numbers)."""
        diff = None
        number = isinstance(self.computed, (int, float)) and not isinstance(self.computed, bool)
        if number and isinstance(self.paper, str):
            diff = float(self.computed) - float(self.paper)
        return {
            "key": self.key,
            "quantity": self.quantity,
            "computed": _jsonable(self.computed),
            "paper": self.paper,
            "difference": diff,
            "unit": self.unit,
            "tolerance": self.tolerance,
            "uncertainty": self.uncertainty,
            "uncertainty_from": self.uncertainty_from,
            "rel_tolerance": self.rel_tolerance,
            "status": self.status,
            "reason": self.reason,
            "where": self.where,
        }


def _jsonable(v: Any) -> Any:
    if isinstance(v, (bool, str)) or v is None:
        return v
    f = float(v)
    return f if math.isfinite(f) else str(f)


def compare(
    key: str,
    quantity: str,
    computed_value: float,
    printed: Printed,
    *,
    uncertainty: float,
    uncertainty_from: str,
    close_rel: float | None = None,
    reason: str = "",
    reason_match: str = "",
) -> Finding:
    """Apply :data:`RULE` to one number.

    Parameters
    ----------
    key, quantity : str
        Identifier and description of the finding.
    computed_value : float
        Our value, in the printed value's unit.
    printed : Printed
        The paper's value.
    uncertainty : float
        Our numerical uncertainty (absolute, same unit), stated and shown.
    uncertainty_from : str
        How the uncertainty was derived (``"dt vs 2 dt"``, ...): required, never a bare constant.
    close_rel : float, optional
        Relative tolerance for ``close``; without it a non-match ``differs``.
    reason : str
        Computed reason for a ``close`` or ``differs`` status (required for those).
    reason_match : str
        Optional note for a ``match``.
    """
    if uncertainty < 0 or not math.isfinite(uncertainty):
        raise ReportError(f"{key}: the numerical uncertainty must be finite and >= 0, got {uncertainty!r}")
    if not isinstance(uncertainty_from, str) or not uncertainty_from.strip():
        raise ReportError(f"{key}: say how the uncertainty was derived (uncertainty_from)")
    tol = printed.half_unit + uncertainty
    diff = abs(computed_value - printed.value) if math.isfinite(computed_value) else math.inf
    if diff <= tol:
        status: Status = "match"
        why = reason_match
    elif close_rel is not None and diff <= close_rel * abs(printed.value):
        status, why = "close", reason
    else:
        status, why = "differs", reason
    if status != "match" and not why:
        raise ReportError(f"{key}: a {status} finding needs a reason")
    return Finding(
        key,
        quantity,
        computed_value,
        printed.text,
        printed.unit,
        status,
        why,
        tol,
        uncertainty,
        close_rel if status == "close" else None,
        printed.where,
        uncertainty_from,
    )


def claim(key: str, quantity: str, computed_answer: bool, paper_answer: bool, reason: str) -> Finding:
    """A yes/no claim of the paper: ``match`` when our answer is the paper's; the reason shows the numbers."""
    if not reason:
        raise ReportError(f"{key}: a claim needs the computed numbers behind it")
    status: Status = "match" if computed_answer == paper_answer else "differs"
    return Finding(key, quantity, computed_answer, paper_answer, "", status, reason)


def computed(key: str, quantity: str, value: float | str | bool, unit: str = "", note: str = "") -> Finding:
    """A number with no printed counterpart."""
    return Finding(key, quantity, value, None, unit, "computed", note)
