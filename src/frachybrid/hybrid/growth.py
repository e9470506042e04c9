"""Whether a simulated loop stayed bounded: growth against the loop's own scale, and the
closed-loop stability verdict where one can be computed.

A run is *stopped* as diverged only when a state becomes non-finite or exceeds a bound (see
:func:`frachybrid.simulate`); a loop can grow by twenty decades long before that.  So every
:class:`~frachybrid.SimulationResult` carries a :class:`Growth`:

* the loop's **scale** is the largest magnitude of its exogenous signals over the run (reference,
  output disturbance, measurement noise) and of its initial state and output (1 when all are 0);
* the **growth ratio** is the largest ``|y|`` over the last :data:`TAIL_FRACTION` of the run
  divided by that scale (a settled loop has a ratio of order one, whatever its transient);
* for a linear time-invariant loop (one plant, a linear controller, no sampler) the
  **closed-loop verdict** of :func:`frachybrid.closed_loop_stability` on the simulated controller
  (with its derivative filter) times the plant;

and its verdict is ``"stopped"`` (the run was cut), ``"unstable"`` (the closed loop has
right-half-plane poles, however little the run has grown yet), ``"growing"`` (a ratio beyond
:data:`GROWTH_LIMIT`) or ``"bounded"``.  ``Growth.flagged`` is True for all but the last.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["GROWTH_LIMIT", "TAIL_FRACTION", "Growth", "closed_loop_verdict", "growth"]

#: Late-time output over the loop's scale beyond which a run is flagged as growing.
GROWTH_LIMIT = 1e3
#: The final share of the run (by time) whose output the growth ratio measures.
TAIL_FRACTION = 0.1

Verdict = Literal["bounded", "growing", "unstable", "stopped"]


@dataclass(frozen=True)
class Growth:
    """How a simulated loop's output grew (see :mod:`frachybrid.hybrid.growth`).

    Attributes
    ----------
    verdict : {"bounded", "growing", "unstable", "stopped"}
    ratio : float
        Largest ``|y|`` over the last :data:`TAIL_FRACTION` of the run, over :attr:`scale`.
    scale : float
        The loop's own scale: largest ``|r|``, ``|d|``, ``|n|``, ``|x(0)|``, ``|y(0)|`` (1 if all 0).
    stopped_at : float or None
        Time (s) at which the run was stopped (``SimulationResult.diverged``).
    closed_loop : str or None
        ``"stable"``, ``"unstable"`` or ``"marginal"`` for a linear time-invariant loop; None
        where no verdict applies (resets, switching, a sampler), see :attr:`reason`.
    reason : str
        The evidence in words.
    """

    verdict: Verdict
    ratio: float
    scale: float
    stopped_at: float | None
    closed_loop: str | None
    reason: str

    @property
    def flagged(self) -> bool:
        """True unless the verdict is ``"bounded"``."""
        return self.verdict != "bounded"


def closed_loop_verdict(loop: Any) -> tuple[str | None, str]:
    """``(verdict, why)`` of :func:`frachybrid.closed_loop_stability` for a linear time-invariant
    loop; ``(None, why not)`` otherwise."""
    from frachybrid.errors import FrachybridError
    from frachybrid.frequency.stability import closed_loop_stability

    if loop.sampled:
        return None, "a sampled-data loop (no continuous closed-loop verdict)"
    if loop.controller.reset is not None:
        return None, "a reset controller (no linear closed-loop verdict)"
    if len(loop.plant.subsystems) != 1:
        return None, "a switched plant (see quadratic_stability)"
    K = loop.controller.transfer
    if K is None:
        return None, "the controller is given in state space"
    try:
        rep = closed_loop_stability(K, loop.plant.models[0])
    except FrachybridError as exc:
        return None, f"no verdict: {exc}"
    return rep.verdict, f"closed loop {rep.verdict} (Z = {rep.closed_loop_unstable} poles in Re s > 0)"


def growth(
    t: NDArray[np.float64],
    y: NDArray[np.float64],
    W: NDArray[np.float64],
    Z0: NDArray[np.float64],
    stopped_at: float | None,
    loop: Any,
) -> Growth:
    """The :class:`Growth` of a run: times ``t`` (s), output ``y``, exogenous ``W = [r, d, n]`` per
    sample, initial state ``Z0``, the stop time and the loop (for the closed-loop verdict)."""
    with np.errstate(invalid="ignore"):
        parts = [np.abs(W[np.isfinite(W)]), np.abs(Z0[np.isfinite(Z0)]), np.abs(y[:1][np.isfinite(y[:1])])]
    scale = max((float(p.max()) for p in parts if p.size), default=0.0) or 1.0
    tail = t >= t[-1] - TAIL_FRACTION * (t[-1] - t[0])
    late = np.abs(y[tail])
    ratio = float(late.max() / scale) if np.all(np.isfinite(late)) else float("inf")
    verdict_cl, why = closed_loop_verdict(loop)
    if stopped_at is not None:
        verdict: Verdict = "stopped"
        reason = f"stopped at t = {stopped_at:.6g} s (a state non-finite or beyond the bound)"
    elif verdict_cl == "unstable":
        verdict = "unstable"
        reason = f"{why}; over the run |y| reached {ratio:.3g} x the loop's scale {scale:.3g}"
    elif ratio > GROWTH_LIMIT:
        verdict = "growing"
        reason = f"late |y| is {ratio:.3g} x the loop's scale {scale:.3g} (limit {GROWTH_LIMIT:g}); {why}"
    else:
        verdict = "bounded"
        reason = f"late |y| is {ratio:.3g} x the loop's scale {scale:.3g}; {why}"
    return Growth(verdict, ratio, scale, stopped_at, verdict_cl, reason)
