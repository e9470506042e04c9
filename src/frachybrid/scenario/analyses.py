"""The analyses a scenario can ask for (``analyses = [...]``), each a function of a
:class:`~frachybrid.scenario.study.Study` that returns an :class:`Analysis`.

:data:`ANALYSES` is the registry the schema's ``Analysis`` literal, :meth:`Study.analyze` and the
report read: name -> (for linear controllers?, function); an analysis asked of the other kind of
controller is skipped with the reason in :data:`SKIPS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from frachybrid.scenario.study import Study

__all__ = ["ANALYSES", "SKIPS", "Analysis", "one_line"]


@dataclass(frozen=True)
class Analysis:
    """One analysis's outcome: its records, or the reason it was skipped.

    Attributes
    ----------
    name : str
        The analysis (a key of :data:`ANALYSES`, or ``"poincare"``).
    records : tuple of dict
        One record per subsystem, or one record for the whole loop (``single``).
    skipped : str or None
        Why the analysis does not apply (then ``records`` is empty).
    single : bool
        One record for the loop rather than a table.

    Examples
    --------
    >>> record = {"max_phase_difference_deg": 26.8, "pair": [0, 1]}
    >>> a = Analysis("quadratic_stability", (record,), single=True)
    >>> a.to_dict()["pair"], a.table()["columns"]
    ([0, 1], ['max_phase_difference_deg', 'pair'])
    """

    name: str
    records: tuple[dict[str, Any], ...] = ()
    skipped: str | None = None
    single: bool = False

    @classmethod
    def skip(cls, name: str, reason: str) -> Analysis:
        """The analysis skipped, with the reason (white space collapsed)."""
        return cls(name, skipped=one_line(reason))

    def to_dict(self) -> Any:
        """``{"skipped": reason}``, the one record, or the list of records (as in ``results.json``)."""
        if self.skipped is not None:
            return {"skipped": self.skipped}
        return dict(self.records[0]) if self.single else [dict(r) for r in self.records]

    def table(self) -> dict[str, Any] | None:
        """The records as a table (nested records flattened to ``"key sub"`` columns; a value a
        record lacks shown as ``"—"``), or None when skipped."""
        if self.skipped is not None:
            return None
        rows = [_flat(r) for r in self.records]
        cols: list[str] = []
        for r in rows:
            cols += [c for c in r if c not in cols]
        return {"columns": cols, "rows": [{c: r.get(c, "—") for c in cols} for r in rows]}


def one_line(reason: object) -> str:
    """A reason (an exception's message) on one line, its white space collapsed.

    Parameters
    ----------
    reason : object
        Usually an exception.

    Examples
    --------
    >>> one_line(ValueError("two  words,\\n  two lines"))
    'two words, two lines'
    """
    return " ".join(str(reason).split())


def _flat(record: dict[str, Any]) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for k, v in record.items():
        if isinstance(v, dict):
            flat.update({f"{k} {k2}": v2 for k2, v2 in v.items()})
        else:
            flat[k] = v
    return flat


def _margins(st: Study) -> Analysis:
    return Analysis("margins", tuple(st.margins().rows()))


def _stability(st: Study) -> Analysis:
    from frachybrid.frequency.stability import closed_loop_stability

    rows = []
    for i, g in enumerate(st.plants):
        rep = closed_loop_stability(st.controller, g)
        rows.append(
            {
                "subsystem": i,
                "stable": rep.is_stable,
                "verdict": rep.verdict,
                "closed_loop_unstable": rep.closed_loop_unstable,
                "open_loop_unstable": rep.open_loop_unstable,
                "encirclements": rep.encirclements,
                "reason": rep.reason,
            }
        )
    return Analysis("stability", tuple(rows))


def _quadratic(st: Study) -> Analysis:
    q = st.quadratic()
    if q.skipped is not None:
        return Analysis.skip("quadratic_stability", q.skipped)
    return Analysis("quadratic_stability", (q.to_dict(),), single=True)


def _df_margins(st: Study) -> Analysis:
    from frachybrid.reset.analysis import describing_function_margins

    rows = []
    for i, g in enumerate(st.plants):
        row: dict[str, Any] = {"subsystem": i}
        for mem in ("restart", "keep"):
            try:
                wc, pm = describing_function_margins(st.controller, g, memory=mem)
                row[mem] = {"gain_crossover": wc, "phase_margin_deg": pm}
            except Exception as exc:  # not defined for this controller: say why
                row[mem] = {"skipped": one_line(exc)}
        rows.append(row)
    return Analysis("df_margins", tuple(rows))


def _limit_cycle(st: Study) -> Analysis:
    return Analysis("limit_cycle", st.harmonic_balance())


#: Frequencies of the closed-loop (pseudo-sensitivity) analysis: decades either side of the base
#: loop's crossover, and points per decade.
CLOSED_LOOP_DECADES, CLOSED_LOOP_POINTS = 2.0, 50


def _closed_loop(st: Study) -> Analysis:
    """Pseudo-sensitivity of each subsystem's reset loop (:func:`frachybrid.pseudo_sensitivity`)."""
    from frachybrid.hybrid.loop import Loop
    from frachybrid.reset.closedloop import crossover_grid, pseudo_sensitivity

    rows: list[dict[str, Any]] = []
    for i, g in enumerate(st.plants):
        n = int(2 * CLOSED_LOOP_DECADES * CLOSED_LOOP_POINTS) + 1
        w = crossover_grid(st.controller, g, CLOSED_LOOP_DECADES, n)
        try:
            ps = pseudo_sensitivity(Loop(g, st.controller), w)
        except Exception as exc:  # the analysis does not describe this loop: say why
            rows.append({"subsystem": i, "skipped": one_line(exc)})
            continue
        rows.append({"subsystem": i, **_pseudo_sensitivity_record(ps, w)})
    return Analysis("closed_loop", tuple(rows))


def _pseudo_sensitivity_record(ps: Any, w: Any) -> dict[str, Any]:
    import numpy as np

    k, kl = ps.valid_peak_index(), int(np.argmax(np.abs(ps.linear)))
    bad = ps.omega[~ps.two_resets]
    return {
        # over the frequencies where two resets per period hold (elsewhere not the loop's)
        "peak_pseudo_sensitivity_db": 20 * math.log10(float(ps.magnitude[k])) if k >= 0 else None,
        "at_omega": float(ps.omega[k]) if k >= 0 else None,
        "peak_linear_sensitivity_db": 20 * math.log10(float(abs(ps.linear[kl]))),
        "linear_at_omega": float(ps.omega[kl]),
        "two_resets_everywhere": bool(ps.two_resets.all()),
        "more_resets_between": [float(bad.min()), float(bad.max())] if bad.size else None,
        "omega_range": [float(w[0]), float(w[-1])],
        "max_harmonics_used": int(ps.harmonics_used.max()),
    }


def _poincare(st: Study) -> Analysis:
    if not st.is_reset:
        return Analysis.skip("poincare", "the Poincaré map is for reset controllers")
    p = st.poincare()
    if "skipped" in p:
        return Analysis.skip("poincare", p["skipped"])
    return Analysis("poincare", (p,), single=True)


#: Analysis name -> (for linear controllers only? None: both kinds, function of the study).
ANALYSES: dict[str, tuple[bool | None, Callable[[Study], Analysis]]] = {
    "margins": (True, _margins),
    "stability": (True, _stability),
    "quadratic_stability": (True, _quadratic),
    "df_margins": (False, _df_margins),
    "limit_cycle": (False, _limit_cycle),
    "closed_loop": (False, _closed_loop),
    "poincare": (None, _poincare),
}
#: Why an analysis is skipped for the other kind of controller.
SKIPS = {
    "margins": "a reset controller has no transfer function; see df_margins",
    "stability": "closed-loop stability of a reset loop: see limit_cycle and H_beta",
    "quadratic_stability": "defined for linear controllers",
    "df_margins": "describing functions are for reset controllers",
    "limit_cycle": "limit-cycle prediction is for reset controllers",
    "closed_loop": "the pseudo-sensitivity is for reset controllers; see margins and |S|",
}
