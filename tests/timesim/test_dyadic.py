"""The dyadic first-order-hold flow that locates crossings of integer-order loops (issue 27: a loop of
huge gain took 15 s for 860 crossings with one ``expm`` per Brent evaluation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.timesim.lti import DyadicFOH, foh_state


def _system(seed: int, stiff: float) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    d = int(rng.integers(1, 6))
    A = -np.eye(d) * rng.uniform(0.1, 10) + rng.normal(size=(d, d))
    A[0, 0] -= stiff
    return A, rng.normal(size=(d, 3)), rng.normal(size=d), rng.normal(size=3), rng.normal(size=3)


def _reference(A, B, x0, w0, w1, h, tau):
    """The state at ``tau`` from the augmented matrix's exponential in 50-digit arithmetic."""
    mp = pytest.importorskip("mpmath")
    d, p = A.shape[0], B.shape[1]
    M = np.zeros((d + 2 * p, d + 2 * p))
    M[:d, :d], M[:d, d : d + p], M[d : d + p, d + p :] = A, B, np.eye(p)
    with mp.workdps(50):
        E = mp.expm(mp.matrix(M.tolist()) * mp.mpf(tau))
        v0 = [mp.mpf(x) for x in np.concatenate([x0, w0, (w1 - w0) / h])]
        return np.array([float(mp.fsum(E[i, j] * v0[j] for j in range(d + 2 * p))) for i in range(d)])


@pytest.mark.parametrize("seed", range(12))  # 36 cases, 50-digit exponentials: about 10 s
@pytest.mark.parametrize("stiff", [0.0, 1e6, 1e20])
def test_dyadic_states_are_the_exact_flow(seed, stiff):
    """Dyadic points from 2^-44 of a step up, and :func:`foh_state`, agree with the exponential in 50
    digits to 1e-14 relative (squaring ``expm`` itself from 2^-44 lost six digits; scipy's ``expm``
    is off by 4e-12 for the modes of 1e6 and by 0.1 for those of 1e20)."""
    A, B, x0, w0, w1 = _system(seed, stiff)
    h = 10.0 ** np.random.default_rng(seed).uniform(-4, 0)
    flow = DyadicFOH(A, B, h, 44)
    v = flow.start(x0, w0, w1)
    tau = 0.0
    for j in (1, 3, 4, 20, 44):
        v = flow.advance(v, j)
        tau += h * 2.0**-j
    exact = _reference(A, B, x0, w0, w1, h, tau)
    scale = max(1.0, np.max(np.abs(exact)), np.max(np.abs(x0)))
    assert np.max(np.abs(v[: A.shape[0]] - exact)) <= 1e-14 * scale
    assert np.max(np.abs(foh_state(A, B, x0, w0, w1, h, tau) - exact)) <= 1e-14 * scale


def test_bisection_finds_the_crossing_of_a_known_flow():
    """``x' = -x + 1`` from 0 crosses 1/2 at ln 2."""
    flow = DyadicFOH(np.array([[-1.0]]), np.array([[1.0, 0.0, 0.0]]), 1.0, 50)
    v0 = flow.start(np.zeros(1), np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    tau, x = flow.bisect(lambda v: float(v[0] - 0.5), v0)
    assert tau == pytest.approx(math.log(2.0), abs=2e-15)
    assert x[0] == pytest.approx(0.5, abs=2e-15)


def test_a_huge_gain_loop_resets_where_the_error_is_zero():
    """``kp = 2^64`` on the micro-actuator (|A h| ~ 1e19): at every reset the error is zero to 1e-12
    of its range (the located crossing), whatever the reset does to it afterwards."""
    loop = fh.Loop("3e6/(s^2+1810*s+1e6)", fh.reset_pi(2.0**64, 8 / 3 * 1e-4))
    r = fh.simulate(loop, 2e-4, 2e-7)
    assert r.reset_times.size > 10
    span = np.max(np.abs(r.e))
    for ev in r.events:
        k = int(np.searchsorted(r.t, ev.time))  # the row just before the event
        assert r.t[k] == ev.time
        assert abs(r.e[k]) <= 1e-12 * span
