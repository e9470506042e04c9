"""Flows: exact LTI steps, restarted and memory-keeping convolution quadrature, event edge cases."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import frachybrid as fh

PZT = "3e6/(s^2+1810*s+1e6)"
KP, TI = 0.08, 8 / 3 * 1e-4


@pytest.mark.parametrize(
    ("loop", "flow"),
    [
        (fh.Loop(PZT, fh.pi_ci(KP, TI, 1.0)), "LTIFlow"),
        (fh.Loop(PZT, fh.paper.general_reset(KP, TI, 1 / 3, alpha=0.9)), "CQRestartFlow"),
    ],
)
def test_the_flow_follows_the_orders(loop, flow):
    r = fh.simulate(loop, 0.01, 1e-6)
    assert r.settings["flow"] == flow
    assert r.settings["solved_steps"] <= 1.1 * r.settings["kept_steps"]


def test_keep_flow_is_global():
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(2.0, 0.7)), 5.0, 1e-3, memory="keep")
    assert r.settings["flow"] == "CQKeepFlow"
    assert r.settings["solved_steps"] <= 1.01 * 5000 + 10


def test_lti_steps_end_exactly_on_scheduled_instants():
    """A reset every 0.3 s with dt = 0.07 s: the step before each instant is shortened, never smeared."""
    C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.0, fh.FixedInstants(0.3), fh.ToZero())
    r = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, 0.07)
    np.testing.assert_allclose(r.reset_times, [0.3, 0.6, 0.9], atol=1e-12)
    # exact: x = 1 - exp(-(t - t_k)) after each reset to 0
    edges = [0.0, *r.reset_times]
    for t0, t1 in itertools.pairwise(edges):
        sel = (r.t > t0) & (r.t < t1)
        np.testing.assert_allclose(r.x_controller[sel, 0], 1 - np.exp(-(r.t[sel] - t0)), atol=1e-12)


def test_keep_event_on_a_grid_point():
    """A scheduled reset exactly on a grid point: one sample per side, jump applied there."""
    C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 0.6, fh.FixedInstants(times=(0.5,)), fh.ToZero())
    r = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, 0.01, memory="keep")
    k = np.nonzero(np.isclose(r.t, 0.5, rtol=0, atol=1e-12))[0]
    assert k.size == 2
    assert r.x_controller[k[1], 0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(r.t) >= 0)


def test_keep_two_events_in_one_step():
    """Two reset instants inside the same step of dt = 0.1 s: both applied, times monotone."""
    C = fh.ResetController(
        -1.0, 1.0, 1.0, 0.0, 0.6, fh.FixedInstants(times=(0.52, 0.57)), fh.ToValue(0.2, 1, 1.0)
    )
    r = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, 0.1, memory="keep")
    np.testing.assert_allclose(r.reset_times, [0.52, 0.57], atol=1e-12)
    assert np.all(np.diff(r.t) >= 0)
    for ev in r.events:
        assert ev.state_after[0] == pytest.approx(0.2)
    # and it converges to the fine-grid run (the second event sees the first's singular start)
    fine = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, 1e-3, memory="keep").x_controller[-1, 0]
    errs = [
        abs(fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, dt, memory="keep").x_controller[-1, 0] - fine)
        for dt in (0.1, 0.01)
    ]
    assert errs[0] < 0.05  # ten steps in all, both events in one of them
    assert errs[1] < 1e-3


@pytest.mark.parametrize("memory", ["restart", "keep"])
def test_event_inside_the_start_up_block(memory):
    """A crossing within the first steps of a fractional solve (where starting weights couple the steps):
    the block is solved again without them before locating."""
    C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, fh.ZeroCrossing(), fh.ToZero())
    ref = lambda t: np.cos(40 * t)  # noqa: E731 - crosses zero at t = π/80 ≈ 0.039, in step 4 of dt = 0.01
    r = fh.simulate(fh.Loop("0", C, reference=ref), 0.2, 0.01, memory=memory)
    assert r.reset_times[0] == pytest.approx(math.pi / 80, abs=2e-4)


def test_time_is_monotone_and_repeats_only_at_events():
    for memory in ("restart", "keep"):
        r = fh.simulate(fh.Loop("1/(s^0.5+1)", fh.clegg(2.0)), 8.0, 1e-3, memory=memory)
        assert np.all(np.diff(r.t) >= 0)
        dup = r.t[1:][np.diff(r.t) == 0]
        np.testing.assert_allclose(np.sort(dup), np.sort(r.reset_times))


@pytest.mark.parametrize("dt", [1e-2, 5e-3])
def test_a_keep_memory_reset_inside_the_start_up_steps(dt):
    """A reset at a fixed instant inside the starting weights' block (0.015 s < 3 dt): those steps are
    solved again with the plain rule, the reset is applied inside its step, and the run converges."""
    C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 0.5, fh.FixedInstants(times=(0.015,)), fh.ToZero())
    loop = fh.Loop("1/(s^0.5+1)", C)
    ref = fh.simulate(loop, 1.0, 1e-4, memory="keep")
    r = fh.simulate(loop, 1.0, dt, memory="keep")
    assert r.reset_times.tolist() == [0.015]
    assert abs(r.y[-1] - ref.y[-1]) < 0.2 * dt


@pytest.mark.parametrize("tau", [0.05, 0.0437])
def test_a_keep_memory_run_records_every_grid_point(tau):
    """The global grid's point just before a scheduled event is a sample like any other (it was
    dropped: the event loop took a chunk's last point for the event's own instant)."""
    C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 0.5, fh.FixedInstants(times=(tau,)), fh.ToZero())
    r = fh.simulate(fh.Loop("1/(s^0.5+1)", C), 0.1, 0.01, memory="keep")
    grid = np.arange(11) * 0.01
    assert np.all(np.min(np.abs(r.t[:, None] - grid[None, :]), axis=0) < 1e-12)
    assert np.count_nonzero(np.isclose(r.t, tau, rtol=0, atol=1e-12)) == 2  # the event's two points
    assert r.t.size == 11 + (2 if not np.any(np.isclose(grid, tau)) else 1)
