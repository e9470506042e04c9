"""Sampled-data loops: the sampler event of a discrete controller behind a zero-order hold.

A loop whose controller is a :class:`~frachybrid.discrete.DiscreteController` or a
:class:`~frachybrid.discrete.reset.DiscreteResetController` has one controller state, the held
output ``u``; the :class:`Sampler` fires at ``t_k = k Ts`` (``k = 0, 1, ...``), reads ``e(t_k)``
(and ``r``, the plant states), runs the discrete controller one sample and holds the new ``u``
until the next sample.  The plant flows in continuous time in between, with every continuous
event (switching, exogenous jumps) and memory policy of :func:`frachybrid.simulate`.  Samples are
not listed in ``result.events``, except those at which a sampled reset controller reset (recorded
as ``"reset"``); they do not count toward ``max_events`` and are not Zeno candidates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from frachybrid.hybrid.events import EventContext, EventSource, Outcome

__all__ = ["Sampler"]


@dataclass(frozen=True, eq=False)
class Sampler(EventSource):
    """Sampling instants ``k Ts`` of a discrete controller (``runner`` holds its state for one run)."""

    Ts: float = 1.0
    runner: Any = field(default=None, repr=False)
    kind: ClassVar[str] = "sample"
    #: Also applied at ``t = 0``, before the flow starts (the first sample).
    fires_at_start: ClassVar[bool] = True

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, Any]]:
        """``k Ts`` for ``k >= 1`` inside the horizon."""
        n = math.ceil(t_final / self.Ts - 1e-9)
        return [(k * self.Ts, None) for k in range(1, n) if k * self.Ts < t_final * (1 - 1e-12)]

    def apply(self, ctx: EventContext, payload: Any) -> Outcome:
        """Run the controller one sample; the held output is the loop's controller state."""
        n_p = ctx.loop.n_plant
        u, reset = self.runner.update(
            ctx.t, float(ctx.signals["e"]), float(ctx.signals["r"]), np.asarray(ctx.state[:n_p])
        )
        out = ctx.state.copy()
        out[n_p] = u
        return Outcome(out, ctx.mode, "reset" if reset else "")
