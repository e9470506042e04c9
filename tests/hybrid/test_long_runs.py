"""Long runs around powers of two, with events just before, on and just after leaf and level
boundaries of the convolution history (issue 26, defect 4: keep memory raised "cannot roll back past
a pushed leaf" when a zero crossing sat on the last grid point of a leaf)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.timesim.history import LEAF

POLICIES = ["restart", "keep", "oustaloup", "reset-restart"]
H = 1e-3


def _run(n_steps: int, memory: str, drift: float) -> fh.SimulationResult:
    """CI^0.5 driven by a sinusoid whose zero crossings fall on every leaf boundary ``j LEAF h``,
    moved by ``j * drift`` steps (a drift of 1e-10 puts them just after the grid point, -1e-10
    just before, 0.37 anywhere in the step)."""
    period = LEAF * H * (1 + drift / LEAF)
    loop = fh.Loop("0", fh.clegg(alpha=0.5), reference=lambda t: np.sin(math.pi * t / period))
    return fh.simulate(loop, n_steps * H, H, memory=memory)


def _check(r: fh.SimulationResult, n_steps: int, drift: float) -> None:
    assert r.t[0] == 0.0
    assert r.t[-1] == pytest.approx(n_steps * H, rel=1e-12)
    assert np.all(np.diff(r.t) >= 0)
    assert np.max(np.diff(r.t)) <= H * (1 + 1e-9)
    period = LEAF * H * (1 + drift / LEAF)
    expected = [j * period for j in range(1, int(n_steps * H / period) + 2) if j * period < n_steps * H]
    # every crossing fires once, at its instant (a crossing within rounding of t_final may not)
    assert len(r.reset_times) in (len(expected), len(expected) - 1)
    # located by quadratic interpolation: O(h^3) of the sinusoid
    np.testing.assert_allclose(r.reset_times, expected[: len(r.reset_times)], rtol=0, atol=1e-5 * H)
    assert np.all(np.isfinite(r.u))


@pytest.mark.parametrize("memory", POLICIES)
@pytest.mark.parametrize("k", [10, 13, 16])
@pytest.mark.parametrize("delta", [-1, 0, 1])
@pytest.mark.parametrize("drift", [0.0, -1e-10, 1e-10, 0.37])
def test_every_policy_around_powers_of_two(memory, k, delta, drift):
    n = 2**k + delta
    _check(_run(n, memory, drift), n, drift)


@pytest.mark.parametrize("memory", ["keep", "restart"])
@pytest.mark.parametrize("drift", [0.0, 1e-10])
def test_a_run_of_2_to_the_20_steps(memory, drift):
    n = 2**20
    _check(_run(n, memory, drift), n, drift)


@pytest.mark.parametrize("n", [65535, 65536, 65537, 68000])
def test_the_issue_case(n):
    """The reported run: 65536 steps failed, 65537 worked, 68000 failed again."""
    loop = fh.Loop("0", fh.clegg(alpha=0.5), reference=np.sin)
    r = fh.simulate(loop, 20 * np.pi, 20 * np.pi / n, memory="keep")
    assert len(r.reset_times) == 19
    np.testing.assert_allclose(r.reset_times, np.arange(1, 20) * np.pi, atol=1e-9)


@pytest.mark.parametrize("alpha", [0.5, 0.7, 1.5])
def test_keep_memory_describing_function_over_20_periods(alpha):
    el = fh.clegg(alpha=alpha)
    n = fh.describing_function(
        el, [1.0], method="numerical", memory="keep", periods=20, points_per_period=2000
    )
    exact = fh.cialpha_df([1.0], alpha, memory="keep")
    assert abs(n[0] - exact[0]) <= 2e-4 * abs(exact[0])
