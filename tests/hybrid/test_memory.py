"""Memory policies: names, coordinates, and the exact memory-keeping resets against references."""

from __future__ import annotations

import numpy as np
import pytest
from pymittagleffler import mittag_leffler

import frachybrid as fh
from frachybrid.hybrid.memory import MEMORY, Keep, OustaloupMemory, ResetRestart, Restart, as_memory


def _E(a: float, b: float, z):
    return np.real(mittag_leffler(np.asarray(z, dtype=complex), a, b))


@pytest.mark.parametrize(
    ("name", "cls"),
    [("restart", Restart), ("keep", Keep), ("oustaloup", OustaloupMemory), ("reset-restart", ResetRestart)],
)
def test_names_resolve_to_policies(name, cls):
    assert isinstance(as_memory(name), cls)
    assert as_memory(cls()) == cls()
    assert MEMORY[name].name == name


def test_unknown_policy_lists_the_names():
    with pytest.raises(fh.SolverError, match="valid names: restart, keep, oustaloup, reset-restart"):
        as_memory("forever")
    with pytest.raises(fh.SolverError, match="applies to the oustaloup policies"):
        as_memory("keep", (1e-3, 1e3, 5))
    with pytest.raises(fh.SolverError):
        OustaloupMemory(band=(10.0, 1.0))


def test_oustaloup_shorthand_sets_the_band():
    p = as_memory("oustaloup", (1e-4, 1e4, 12))
    assert p == OustaloupMemory((1e-4, 1e4), 12)
    assert p.settings(1.0, 1e-3)["oustaloup"] == (1e-4, 1e4, 12)


def test_reset_restart_expands_only_non_reset_fractional_states():
    alpha = np.array([0.5, 1.0, 0.7])  # plant (fractional), integer, reset state
    coords = ResetRestart((1e-3, 1e3), 5).coordinates(alpha, {2}, 1.0, 1e-3)
    assert coords.alpha[-1] == 0.7  # the reset state is kept exact
    assert np.all(coords.alpha[:-1] == 1.0)  # the plant's s^-0.5 became an integer filter
    full = OustaloupMemory((1e-3, 1e3), 5).coordinates(alpha, {2}, 1.0, 1e-3)
    assert np.all(full.alpha == 1.0)


# --------------------------------------------------------------------------- keep: exact references
TIMES = (0.7321, 1.5, 2.2718)  # reset instants off every grid used


def _superposition(t, alpha, lam, b, K):
    """D^α x = λ x + b, x(0) = 0, reset to K b at TIMES: x = b t^α E_{α,α+1}(λt^α) + Σ J_k E_α(λ(t-t_k)^α)."""
    jumps: list[float] = []

    def x_at(tt):
        out = b * tt**alpha * _E(alpha, alpha + 1, lam * tt**alpha)
        for tk, jk in zip(TIMES, jumps, strict=False):
            if tt > tk:
                out += jk * _E(alpha, 1, lam * (tt - tk) ** alpha)
        return float(out)

    for tk in TIMES:
        jumps.append(K * b - x_at(tk))
    return np.array([x_at(tt) for tt in t])


def _keep_error(alpha, dt):
    lam, b, K = -1.0, 1.0, 0.3
    C = fh.ResetController(lam, 1.0, 1.0, 0.0, alpha, fh.FixedInstants(times=TIMES), fh.ToValue(K, 1, 1.0))
    r = fh.simulate(fh.Loop("0", C, reference=b), 3.0, dt, memory="keep")
    np.testing.assert_allclose(r.reset_times, TIMES, rtol=0, atol=1e-12)
    probe = np.array([0.5, 1.0, 2.0, 2.9, 3.0])
    grid = np.round(probe / dt).astype(int)
    xs = r.x_controller[:, 0]
    vals = np.array([xs[np.nonzero(np.isclose(r.t, p, rtol=0, atol=1e-12))[0][-1]] for p in grid * dt])
    return float(np.max(np.abs(vals - _superposition(grid * dt, alpha, lam, b, K))))


@pytest.mark.parametrize(("alpha", "order"), [(0.6, 1.6), (0.9, 1.9), (1.4, 2.0)])
def test_keep_matches_the_mittag_leffler_superposition_with_its_order(alpha, order):
    """Resets at fixed instants inside steps: the sub-step correction gives order min(2, 1 + α)."""
    dts = (0.02, 0.01, 0.005)
    errs = [_keep_error(alpha, dt) for dt in dts]
    assert errs[-1] < 2e-5
    observed = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert observed >= order - 0.25, f"observed order {observed:.2f}"


def test_keep_without_events_equals_the_linear_solver():
    loop = fh.Loop("1/(s^0.5+1)", fh.fpi(1.0, 0.5, 0.7))
    a = fh.simulate(loop, 5.0, 1e-3, memory="keep")
    b = fh.simulate(loop, 5.0, 1e-3)
    np.testing.assert_allclose(a.y, b.y, atol=1e-12)


def test_keep_agrees_with_a_wide_oustaloup_filter_and_differs_from_restart():
    """A fractional plant with a Clegg: keep (exact) and oustaloup (approximate, wide band) agree on the
    reset times to the filter's accuracy; restart cuts the plant's memory and differs."""
    loop = fh.Loop("1/(s^0.5+1)", fh.clegg(2.0))
    keep = fh.simulate(loop, 8.0, 1e-3, memory="keep")
    ous = fh.simulate(loop, 8.0, 1e-3, memory="oustaloup", oustaloup=(1e-4, 1e4, 12))
    rst = fh.simulate(loop, 8.0, 1e-3)
    assert keep.reset_times.size == ous.reset_times.size == 3
    np.testing.assert_allclose(keep.reset_times, ous.reset_times, atol=1e-3)
    assert abs(rst.reset_times[1] - keep.reset_times[1]) > 0.3
    assert "memory_note" not in keep.settings
    assert "memory_note" in rst.settings


def test_keep_hybrid_run_converges_with_zero_crossing_events():
    """Whole run with located zero crossings: reset times converge at order >= 1 + α - 0.25 (α = 0.5)."""
    loop = fh.Loop("1/(s^0.5+1)", fh.clegg(2.0))
    ref = fh.simulate(loop, 8.0, 1.25e-4, memory="keep").reset_times[:2]
    dts = (4e-3, 2e-3, 1e-3)
    errs = [np.max(np.abs(fh.simulate(loop, 8.0, dt, memory="keep").reset_times[:2] - ref)) for dt in dts]
    observed = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert observed >= 1.25, f"observed order {observed:.2f}"


@pytest.mark.parametrize("memory", ["restart", "keep", "oustaloup", "reset-restart"])
def test_every_policy_runs_the_fractional_reset_loop(memory):
    r = fh.simulate(fh.Loop("1/(s^0.5+1)", fh.pi_ci(1.0, 0.5, 0.5, 0.8)), 6.0, 2e-3, memory=memory)
    assert r.settings["memory"] == memory
    assert np.all(np.isfinite(r.y))
    assert r.settings["solved_steps"] <= 1.1 * r.settings["kept_steps"]
