"""Text that reaches a figure, and writing figures to files.

User text (scenario names, units, labels, sweep parameters) is drawn literally: matplotlib reads
``$...$`` as mathtext and a name such as ``$\\frac{$`` made ``savefig`` raise.  :func:`literal`
escapes the dollar signs, so every label shows exactly what was typed (to draw mathtext, set the
text on the returned figure yourself).  :func:`save_figure` writes a file atomically: a figure
that fails to render leaves no partial file behind.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Any, overload

__all__ = ["literal", "save_figure"]


@overload
def literal(text: str) -> str: ...
@overload
def literal(text: None) -> None: ...
def literal(text: str | None) -> str | None:
    """``text`` with its ``$`` escaped, so matplotlib draws it as typed (None stays None).

    Examples
    --------
    >>> literal("cost ($)")
    'cost (\\\\$)'
    """
    return None if text is None else str(text).replace("$", r"\$")


def save_figure(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """``fig.savefig(path, **kwargs)`` through a temporary file in the same folder, renamed into place
    only once the figure has rendered (the format comes from the suffix)."""
    target = Path(path)
    fmt = kwargs.pop("format", None) or target.suffix.lstrip(".") or None
    # a fresh name opened exclusively (not mkstemp: its 0600 mode would stay on the renamed file)
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}.tmp")
    try:
        with open(tmp, "xb") as fh:
            fig.savefig(fh, format=fmt, **kwargs)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
