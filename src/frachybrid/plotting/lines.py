"""Long time series drawn at the resolution of a figure.

A run of 10^5–10^7 samples is far more than a figure has pixels; matplotlib then spends its time
on vertices nobody sees (and its ``legend(loc="best")`` scores every vertex against each candidate
box: 4.9 s of the report's 26 s before lines were thinned).  :func:`envelope` keeps, in each of
``points / 4`` buckets of consecutive samples, the first, the smallest, the largest and the last:
every extreme (an overshoot's peak, both sides of a reset's jump) stays where it was, and a
figure some thousand pixels wide draws the same picture.  Plotting only: results keep every
sample.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import ModelError

__all__ = ["DISPLAY_POINTS", "envelope"]

#: Samples drawn per line at most (four per bucket).
DISPLAY_POINTS = 8000


def envelope(
    t: NDArray[np.float64], y: NDArray[np.float64], points: int = DISPLAY_POINTS
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(t, y)`` thinned to at most ``points`` samples that keep each bucket's first, last, smallest
    and largest value (in their order); short series are returned as they are.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 100_001)
    >>> tt, yy = envelope(t, np.sin(40 * t), points=400)
    >>> len(tt) <= 400, float(yy.max()) == float(np.sin(40 * t).max())
    (True, True)
    """
    t = np.asarray(t)
    y = np.asarray(y)
    if t.ndim != 1 or t.shape != y.shape:
        raise ModelError(f"t and y must be 1-D of one length, got shapes {t.shape} and {y.shape}")
    n = t.size
    if n <= points or points < 4:
        return t, y
    buckets = points // 4
    m = -(-n // buckets)  # samples per bucket; the last one padded with the last sample
    padded = np.concatenate((y, np.full(buckets * m - n, y[-1]))) if buckets * m > n else y
    main = padded.reshape(buckets, m)
    start = np.arange(buckets) * m
    keep = [start, start + m - 1, start + np.argmin(main, axis=1), start + np.argmax(main, axis=1)]
    keep = [np.minimum(k, n - 1) for k in keep]
    idx = np.unique(np.concatenate(keep))
    return t[idx], y[idx]
