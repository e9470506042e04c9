"""Layout of the indicator state vector shared by the compiled kernels and the event watches.

Kept apart from :mod:`frachybrid.timesim.kernels` so that the event code can use it without
importing numba.
"""

from __future__ import annotations

__all__ = [
    "IND_ACTIVE",
    "IND_DIRECTION",
    "IND_DWELL_UNTIL",
    "IND_LAST_SIGN",
    "IND_SIZE",
    "IND_SUPPRESSED",
    "ZERO_BAND",
]

#: Slots: armed (0/1), direction (+1 rising, -1 falling, 0 both), last non-zero sign, end of the
#: dwell (s), count of crossings suppressed by the dwell.
IND_ACTIVE, IND_DIRECTION, IND_LAST_SIGN, IND_DWELL_UNTIL, IND_SUPPRESSED = 0, 1, 2, 3, 4
IND_SIZE = 5

#: Values within this fraction of the round-off scale of their terms count as zero.
ZERO_BAND = 1e-12
