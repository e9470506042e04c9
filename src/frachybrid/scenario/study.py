"""A scenario's built models and the analyses every front end shows of them, computed once.

The CLI, the scenario report, sweeps and the app all need the same things of a scenario: its
plants and controller, whether the controller resets, the margins of each subsystem, the spec
table and the quadratic-stability verdict.  :class:`Study` builds each once (on first use) and
gives them as objects and as the rows the front ends print.

>>> from frachybrid import scenario
>>> st = Study(scenario.load("vehicle-fpi"))
>>> st.is_reset, len(st.plants), round(st.worst_margins().phase_margin, 2)
(False, 2, 80.69)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

from frachybrid.scenario import build
from frachybrid.scenario import schema as sc

__all__ = ["Study", "margins_row", "spec_status"]


def margins_row(m: Any) -> dict[str, float]:
    """A :class:`~frachybrid.Margins` as the row every front end prints.

    Parameters
    ----------
    m : Margins

    Examples
    --------
    >>> import frachybrid as fh
    >>> sorted(margins_row(fh.margins("2/(s+1)^2")))
    ['gain_crossover', 'gain_margin_db', 'phase_crossover', 'phase_margin_deg']
    """
    return {
        "gain_crossover": m.gain_crossover,
        "phase_margin_deg": m.phase_margin,
        "phase_crossover": m.phase_crossover,
        "gain_margin_db": m.gain_margin,
    }


def spec_status(v: Any) -> str:
    """``"pass"``, ``"FAIL"`` or ``"undefined"`` for a :class:`~frachybrid.design.specs.SpecValue`.

    Parameters
    ----------
    v : SpecValue

    Examples
    --------
    >>> import frachybrid as fh
    >>> (v,) = fh.spec_table([fh.PhaseMargin(45, 1.0)], fh.pid(1.6, 18.5), ["4.39/(s+0.1746)"])
    >>> spec_status(v)
    'FAIL'
    """
    return "pass" if v.passed else ("undefined" if not v.defined else "FAIL")


@dataclass(frozen=True)
class Study:
    """A scenario with its models built and its frequency-domain analyses computed on first use.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario.
    """

    scenario: sc.Scenario

    @cached_property
    def plants(self) -> list[Any]:
        """The subsystems, as fractional transfer functions."""
        return build.build_plants(self.scenario.plant)

    @cached_property
    def controller(self) -> Any:
        """The controller (linear or reset)."""
        return build.build_controller(self.scenario.controller)

    @property
    def is_reset(self) -> bool:
        """Whether the controller resets (then it has no transfer function)."""
        return self.scenario.controller.kind in sc.RESET_KINDS

    @cached_property
    def margins(self) -> list[Any]:
        """:func:`frachybrid.margins` of the open loop on each subsystem (linear controllers)."""
        from frachybrid.frequency.margins import margins

        return [margins(self.controller * g) for g in self.plants]

    def worst_margins(self) -> Any:
        """The subsystem margins with the smallest phase margin."""
        return min(self.margins, key=lambda m: m.phase_margin)

    def margins_rows(self) -> list[dict[str, Any]]:
        """One :func:`margins_row` per subsystem, with its index."""
        return [{"subsystem": i, **margins_row(m)} for i, m in enumerate(self.margins)]

    @cached_property
    def spec_values(self) -> list[Any]:
        """The scenario's specs evaluated on its controller over every subsystem."""
        from frachybrid.design.specs import spec_table

        return list(spec_table(build.build_specs(self.scenario.specs), self.controller, self.plants))

    def spec_rows(self) -> list[dict[str, Any]]:
        """The spec table's rows: spec, target, achieved, unit, status, note."""
        return [
            {
                "spec": v.name,
                "target": v.target,
                "achieved": v.achieved,
                "unit": v.unit,
                "status": spec_status(v),
                "note": v.note,
            }
            for v in self.spec_values
        ]

    @cached_property
    def quadratic(self) -> Any:
        """:func:`frachybrid.quadratic_stability` of the subsystems under the controller."""
        from frachybrid.design.quadratic import quadratic_stability

        return quadratic_stability(self.plants, self.controller)
