"""Closed-loop stability of delayed loops against an independent zero count.

The reference counts the zeros of ``D(s) = den(s) + num(s) e^{-sτ}`` in ``Re s > 0`` by the argument
principle on a half-disc written here (the imaginary axis from ``-jR`` to ``jR`` and the right
semicircle, sampled until no step turns ``arg D`` by more than 0.3 rad), never by the code under
test.  ``R`` is where ``|num/den| < (1 + |L(j∞)|)/2`` for every ``|s| >= R`` in ``Re s >= 0``, so no zero lies
beyond it.  The family covers retarded and neutral loops, monic and non-monic denominators, gains
on both sides of 1 at the phase crossover (so both verdicts), and gains above 1 far from the
corners (where a short tracked band would miss the encirclement).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh


def _poly_text(c):
    n = len(c) - 1
    return "(" + " + ".join(f"({x!r})*s^{n - i}" for i, x in enumerate(c)) + ")"


def _count(num, den, tau):
    """Zeros of ``den + num e^{-sτ}`` in ``Re s > 0`` (None: a zero within 1e-6 of the axis)."""
    num, den = np.asarray(num, float), np.asarray(den, float)
    c_inf = abs(num[0] / den[0]) if num.size == den.size else 0.0
    assert c_inf < 1.0
    bound = (1.0 + c_inf) / 2  # |e^{-sτ}| <= 1 in Re s >= 0: no zero where |num/den| < 1
    R = 1.0
    theta = np.linspace(-math.pi / 2, math.pi / 2, 2001)
    while True:  # |num/den| < bound on |s| >= R (400 half circles out to 1e6 R)
        s = R * np.exp(1j * theta)[None, :] * np.geomspace(1.0, 1e6, 400)[:, None]
        if np.max(np.abs(np.polyval(num, s) / np.polyval(den, s))) < bound:
            break
        R *= 2.0
    R *= 1.5

    def D(s):
        return np.polyval(den, s) + np.polyval(num, s) * np.exp(-s * tau)

    axis = 1j * np.linspace(-R, R, int(max(2e4, 40 * R * tau)) + 1)
    arc = R * np.exp(1j * np.linspace(math.pi / 2, -math.pi / 2, int(max(2e4, 40 * R * tau)) + 1))
    path = np.concatenate([axis, arc[1:]])
    v = D(path)
    if np.min(np.abs(D(axis)) / (1 + np.abs(axis) ** (den.size - 1))) < 1e-6:
        return None
    for _ in range(30):  # refine where the argument turns too fast
        steps = np.abs(np.angle(v[1:] / v[:-1]))
        bad = np.nonzero(steps > 0.3)[0]
        if bad.size == 0:
            break
        mid = (path[bad] + path[bad + 1]) / 2
        path = np.insert(path, bad + 1, mid)
        v = np.insert(v, bad + 1, D(mid))
    turn = float(np.sum(np.angle(v[1:] / v[:-1])))
    # the contour runs up the axis and back down the arc: clockwise around the right half-plane
    n = -turn / (2 * math.pi)
    assert abs(n - round(n)) < 1e-6
    return round(n)


CASES = [
    # (num, den, tau): retarded, monic
    ([2.0], [1.0, 1.0], 1.0),
    ([2.5], [1.0, 1.0], 1.0),
    ([5.0, 1.0], [1.0, 3.0, 2.0], 0.7),
    ([12.0], [1.0, 3.0, 3.0, 1.0], 0.2),
    ([0.6], [1.0, 0.1, 1.0], 0.3),
    # retarded, non-monic (the leading coefficient is not 1)
    ([3.0], [4.0, 1.0], 0.5),
    ([30.0], [0.5, 1.0, 2.0], 0.4),
    ([1.0, 2.0], [10.0, 3.0, 1.0], 1.5),
    # neutral (equal degrees): |L(j∞)| = |num_0/den_0| < 1, non-monic
    ([0.5, 2.0], [2.0, 1.0], 1.0),
    ([1.2, 6.0], [2.0, 1.0], 0.8),
    ([0.8, 1.04], [1.0, 0.8], 2.0),
    ([1.6, 2.08], [2.0, 1.6], 2.0),
    ([-0.9, 3.0], [1.0, 2.0], 0.5),
    ([0.3, 0.0, 1.0], [1.0, 0.4, 1.0], 0.9),
    # a gain above 1 far beyond the corners (a resonance at 50 rad/s)
    ([2000.0], [1.0, 10.0, 2500.0], 0.05),
    ([800.0], [1.0, 10.0, 2500.0], 0.05),
]


@pytest.mark.parametrize(("num", "den", "tau"), CASES)
def test_delayed_loop_verdict_and_count_equal_an_independent_contour_count(num, den, tau):
    z = _count(num, den, tau)
    assert z is not None, "a case on the boundary: choose another"
    L = fh.tf(f"{_poly_text(num)}/{_poly_text(den)}*exp(-{tau!r}*s)")
    r = fh.closed_loop_stability(L)
    assert r.closed_loop_unstable == z
    assert r.verdict == ("stable" if z == 0 else "unstable")


def test_the_family_has_both_verdicts_and_both_delay_types():
    counts = [_count(n, d, t) for n, d, t in CASES]
    assert 0 in counts
    assert any(c and c > 0 for c in counts)
    assert any(len(n) == len(d) for n, d, _ in CASES)
    assert any(d[0] != 1.0 for _, d, _ in CASES)
