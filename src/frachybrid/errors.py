"""Typed exceptions raised by frachybrid.

Every error the package raises on purpose is a :class:`FrachybridError`; each
concrete class also derives from :class:`ValueError`, so code written against
the standard exceptions keeps working.  Messages name the offending parameter
and its value.  Wrong *types* (a string where a number is expected) raise the
same domain classes, with ``expected a real number, got str '1.5'``.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "AnalysisError",
    "DiscretizationWarning",
    "DivergenceWarning",
    "FrachybridError",
    "FrachybridWarning",
    "ModelError",
    "ParseError",
    "ReportError",
    "ScenarioError",
    "SolverError",
    "SpecUndefinedError",
    "TuningError",
    "ZenoError",
    "ZenoWarning",
]


class FrachybridError(Exception):
    """Base class of every error raised by frachybrid."""


class ParseError(FrachybridError, ValueError):
    """A model string could not be parsed.

    The message quotes the input and marks the offending column with ``^``;
    its first line alone is a complete one-line message.

    Attributes
    ----------
    text : str
        The input string.
    column : int
        Zero-based column of the problem.
    """

    def __init__(self, message: str, text: str, column: int) -> None:
        self._message = message
        self.text = text
        self.column = column
        start = 0 if len(text) <= 80 else max(0, column - 20)
        prefix = "... " if start > 0 else ""
        shown = prefix + text[start : start + 76] if len(text) > 80 else text
        marker = " " * (column - start + len(prefix) + 4) + "^"
        super().__init__(f"{message} (column {column + 1})\n    {shown}\n{marker}")

    def __reduce__(self) -> tuple[Any, ...]:
        # picklable (errors cross process boundaries in sweeps and the app's worker)
        return (type(self), (self._message, self.text, self.column))


class ModelError(FrachybridError, ValueError):
    """A model or parameter is invalid or an operation is not defined for it."""


class SolverError(FrachybridError, ValueError):
    """A time-domain solver was given invalid settings or failed."""


class ZenoError(SolverError):
    """Events accumulated or chattered and the simulation was asked to raise (``on_zeno="raise"``)."""


class TuningError(FrachybridError, ValueError):
    """A controller design problem is ill-posed."""


class SpecUndefinedError(TuningError):
    """A design specification is not defined for this loop, e.g. a phase margin or a sensitivity
    bound of a closed loop that is unstable (the message gives the Nyquist count)."""


class AnalysisError(FrachybridError, ValueError):
    """An analysis (metrics, describing functions, limit cycles) is not defined for its input."""


class ReportError(FrachybridError, ValueError):
    """A report or scenario request names something that does not exist (an example, a format)."""


class ScenarioError(FrachybridError, ValueError):
    """A scenario file could not be read or does not follow the schema.

    The message starts with the file and the first problem on one line; every problem is in
    :attr:`problems`, each naming its field path, the value and what was expected.

    Attributes
    ----------
    source : str
        The file or shipped scenario name.
    problems : list of str
        One line per problem, e.g. ``controller.alpha: 2.5 is outside (0, 2]``.
    """

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source = source
        self.problems = list(problems)
        more = (
            f" (and {len(problems) - 1} more: " + "; ".join(problems[1:]) + ")" if len(problems) > 1 else ""
        )
        super().__init__(f"{source}: {problems[0]}{more}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.source, self.problems))


class FrachybridWarning(UserWarning):
    """Base class of the warnings frachybrid issues (filter them with this class)."""


class DiscretizationWarning(FrachybridWarning):
    """A discrete controller does not follow ``K(jω)`` to the stated accuracy over a requested band
    (the message names the worst frequency)."""


class DivergenceWarning(FrachybridWarning):
    """A simulation was stopped because its values diverged (see ``result.diverged``), or its output
    grew against the loop's own scale (see ``result.growth``)."""


class SweepWarning(FrachybridWarning):
    """Cases of a sweep failed; their errors are in the result (``status`` and ``message``)."""


class ZenoWarning(FrachybridWarning):
    """Events accumulated (Zeno behaviour) or chattered; see ``result.zeno``."""
