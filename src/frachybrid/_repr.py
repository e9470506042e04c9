"""Small HTML summaries for notebooks (``_repr_html_`` of the result objects): a title, a
two-column table of key values, optionally a second table; never an array dump."""

from __future__ import annotations

import html
import math
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["NOISE", "fmt", "summary_html", "table_html"]

#: Values this small are printed as 0 (numerical noise of exact cancellations, e.g. "6.66e-14 %").
NOISE = 1e-12

_STYLE = "border-collapse:collapse;font-size:0.9em"
_CELL = "border:1px solid #ccc;padding:2px 6px;text-align:left"


def fmt(v: Any, digits: int = 6) -> str:
    """A value for display: numerical noise as 0, NaN as "not reached", booleans as yes/no."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "not reached"
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        if abs(v) < NOISE:
            return "0"
        return f"{v:.{digits}g}"
    return str(v)


def table_html(columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """An HTML table with a header."""
    head = "".join(f"<th style='{_CELL}'>{html.escape(c)}</th>" for c in columns)
    body = "".join(
        "<tr>" + "".join(f"<td style='{_CELL}'>{html.escape(fmt(v))}</td>" for v in r) + "</tr>" for r in rows
    )
    return f"<table style='{_STYLE}'><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def summary_html(title: str, items: Iterable[tuple[str, Any]], extra: str = "") -> str:
    """A titled two-column table of ``(label, value)`` items, then ``extra`` HTML."""
    rows = "".join(
        f"<tr><th style='{_CELL}'>{html.escape(k)}</th><td style='{_CELL}'>{html.escape(fmt(v))}</td></tr>"
        for k, v in items
    )
    return f"<div><b>{html.escape(title)}</b><table style='{_STYLE}'>{rows}</table>{extra}</div>"
