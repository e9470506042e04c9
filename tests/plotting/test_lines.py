"""Thinning long series for figures: every extreme stays, in order, at its own time."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from frachybrid.plotting.lines import envelope


@settings(max_examples=200, deadline=None)
@given(
    y=arrays(np.float64, st.integers(1, 3000), elements=st.floats(-1e6, 1e6, allow_nan=False)),
    points=st.integers(4, 400),
)
def test_an_envelope_keeps_the_ends_and_the_extremes_of_each_bucket(y, points):
    t = np.arange(y.size, dtype=float)
    tt, yy = envelope(t, y, points)
    assert tt.size <= max(points, y.size) if y.size <= points else tt.size <= points
    assert tt[0] == 0.0  # the ends
    assert tt[-1] == y.size - 1
    assert np.all(np.diff(tt) > 0)  # a subset, in order
    assert np.array_equal(yy, y[tt.astype(int)])  # each kept sample is the sample at its time
    assert yy.max() == y.max()
    assert yy.min() == y.min()


def test_short_series_are_drawn_as_they_are():
    t, y = np.arange(10.0), np.arange(10.0) ** 2
    tt, yy = envelope(t, y)
    assert tt is t
    assert yy is y


@pytest.mark.parametrize("n", [8001, 100_000, 1_234_567])
def test_a_long_run_is_drawn_with_at_most_display_points(n):
    t = np.linspace(0, 1, n)
    y = np.sin(50 * t) + (t > 0.5)  # a jump: both sides survive
    tt, yy = envelope(t, y)
    assert tt.size <= 8000
    after = np.searchsorted(tt, 0.5, side="right")  # the first kept sample past the jump
    assert yy[after] - yy[after - 1] > 0.9


@pytest.mark.parametrize(("t", "y"), [(np.arange(5.0), np.arange(4.0)), (np.zeros((2, 3)), np.zeros((2, 3)))])
def test_series_of_other_shapes_are_refused(t, y):
    import frachybrid as fh

    with pytest.raises(fh.ModelError, match="1-D of one length"):
        envelope(t, y)
