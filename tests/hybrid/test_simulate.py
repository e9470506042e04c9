from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

import frachybrid as fh

PZT = "3e6/(s^2+1810*s+1e6)"
KP, TI = 0.08, 8 / 3 * 1e-4


def test_clegg_first_reset_and_periodic_orbit():
    """CI with 1/(s+1), unit step: first reset at 4π/(3√3); then y'' + y' + y = 1 from (y, x) = (1, 0)
    repeats every 2π/√3 (z = y - 1 = -(2/√3) e^{-t/2} sin(√3 t/2)), so the loop never settles."""
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 30.0, 1e-2)
    rt = r.reset_times
    assert rt[0] == pytest.approx(4 * math.pi / (3 * math.sqrt(3)), rel=1e-9)
    np.testing.assert_allclose(np.diff(rt), 2 * math.pi / math.sqrt(3), rtol=1e-9)
    # after each reset the state is (y, x_r) = (1, 0)
    for ev in r.events:
        np.testing.assert_allclose(ev.state_after, [1.0, 0.0], atol=1e-9)
    # orbit amplitude: min of y over a period = 1 - (2/√3) max_t e^{-t/2} sin(√3 t/2)
    tt = np.linspace(0, 2 * math.pi / math.sqrt(3), 200001)
    zmin = -np.max(2 / math.sqrt(3) * np.exp(-tt / 2) * np.sin(math.sqrt(3) * tt / 2))
    tail = r.t > rt[-2]
    assert np.min(r.y[tail]) == pytest.approx(1 + zmin, abs=1e-6)
    lc = r.metrics()["limit_cycle"]
    assert lc["detected"]
    assert lc["period"] == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-6)


def _reference_event_driven(A, B, E, Ew, t_final, reset):
    """Independent event-driven reference: exact flow for constant input via expm([[A, B], [0, 0]] t)."""
    t, x = 0.0, np.zeros(A.shape[0])
    times = []
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = B
    while t < t_final:

        def flow(tau, x=x):
            return (expm(M * tau) @ np.append(x, 1.0))[:n]

        def err(tau):
            return float(E @ flow(tau) + Ew)

        taus = np.linspace(1e-9, t_final - t, 4001)
        vals = np.array([err(s) for s in taus])
        idx = np.nonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))[0]
        if idx.size == 0:
            break
        tau = brentq(err, taus[idx[0]], taus[idx[0] + 1], xtol=1e-14)
        t += tau
        x = reset(flow(tau))
        times.append(t)
    return np.array(times)


def test_integer_reset_loop_against_independent_reference():
    """PCI on the micro-actuator (integer order) vs an event-driven reference built here."""
    loop = fh.Loop(PZT, fh.pi_ci(KP, TI, 1.0))
    r = fh.simulate(loop, 0.01, 1e-6)
    m = loop.matrices(0)
    Bw = m["B"] @ np.array([1.0, 0.0, 0.0])
    Eww = float(m["Ew"] @ np.array([1.0, 0.0, 0.0]))

    def reset(x):
        x = x.copy()
        x[2] = 0.0  # the CI state, after the 2 plant states
        return x

    ref = _reference_event_driven(m["A"], Bw, m["E"], Eww, 0.01, reset)
    n = min(ref.size, r.reset_times.size)
    assert n >= 3
    np.testing.assert_allclose(r.reset_times[:n], ref[:n], rtol=1e-9)


def test_no_resets_equals_linear_solver():
    loop = fh.Loop("1/(s^0.5+1)", fh.fpi(1.0, 0.5, 0.7))
    r = fh.simulate(loop, 5.0, 1e-3)
    T = (fh.fpi(1.0, 0.5, 0.7) * fh.tf("1/(s^0.5+1)")).feedback()
    ref = fh.step(T, 5.0, 1e-3)
    np.testing.assert_allclose(r.y, ref.y, atol=2e-6)


def test_linear_loop_integer_exact():
    loop = fh.Loop(PZT, fh.pid(KP, KP / TI))
    r = fh.simulate(loop, 0.01, 1e-6)
    T = (fh.pid(KP, KP / TI) * fh.tf(PZT)).feedback()
    ref = fh.step(T, 0.01, 1e-6)
    np.testing.assert_allclose(r.y, ref.y, atol=1e-9)


def test_microactuator_pi_row_of_table_ii():
    """Paper Table II, PI column: overshoot 36.30 % and max(u) 0.5305 (computed; printed values agree)."""
    m = fh.simulate(fh.Loop(PZT, fh.pid(KP, KP / TI)), 0.02, 1e-6).metrics()
    assert m["overshoot_pct"] == pytest.approx(36.30, abs=0.01)
    assert m["max_u"] == pytest.approx(0.5305, abs=5e-5)


@pytest.mark.parametrize(
    "controller",
    [
        fh.pi_ci(KP, TI, 1.0),
        fh.paper.reset_pi_feedforward(KP, TI, 1 / 3),
        fh.paper.general_reset(KP, TI, 1 / 3),
        fh.paper.zheng_reset(KP, TI, (-2.8e-4, -6.8e-7), 0.0014, 1e-3),
        fh.paper.general_periodic_reset(KP, TI, 1 / 3, 1e-3),
        fh.paper.general_reset(KP, TI, 1 / 3, alpha=0.9),
    ],
    ids=["PCI", "PCI+FF", "general", "Zheng", "general-periodic", "general-0.9"],
)
def test_every_table_ii_strategy_runs(controller):
    r = fh.simulate(fh.Loop(PZT, controller), 0.02, 1e-6)
    m = r.metrics()
    assert r.reset_times.size >= 1
    assert np.all(np.isfinite(r.y))
    # every reset strategy has less overshoot than the plain PI's 36.30 % (the paper's point) and some
    pi = fh.simulate(fh.Loop(PZT, fh.pid(KP, KP / TI)), 0.02, 1e-6).metrics()["overshoot_pct"]
    assert 0.1 < m["overshoot_pct"] < pi


def test_general_reset_jumps_u_to_feedforward_value():
    r = fh.simulate(fh.Loop(PZT, fh.paper.general_reset(KP, TI, 1 / 3)), 0.005, 1e-6)
    ev = r.events[0]
    idx = np.nonzero(r.t == ev.time)[0]
    assert r.u[idx[-1]] == pytest.approx(1 / 3, rel=1e-9)  # e = 0 at the reset: u = K r


def test_reset_to_k_r_does_not_refire():
    """First-order plant, DC gain 1 = 1/K: at the first crossing y = r and the reset makes u = K r, so
    the plant sits at equilibrium and e ≡ 0 afterwards: exactly one reset, no re-firing."""
    loop = fh.Loop("1/(s+1)", fh.paper.general_reset(0.5, 0.125, 1.0))  # PI kp=0.5, ki=4: underdamped
    r = fh.simulate(loop, 10.0, 1e-3)
    assert r.reset_times.size == 1
    after = r.t > r.reset_times[0]
    assert np.max(np.abs(r.e[after])) < 1e-12


def test_min_dwell_and_max_events():
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0))
    r = fh.simulate(loop, 30.0, 1e-2, min_dwell=5.0)
    assert np.all(np.diff(r.reset_times) >= 5.0)
    assert r.suppressed_events >= 1
    r2 = fh.simulate(loop, 30.0, 1e-2, max_events=2)
    assert r2.reset_times.size == 2
    assert r2.events_truncated


@pytest.mark.parametrize(("ki", "alpha"), [(5.0, 0.6), (3.0, 0.8), (1.0, 1.2)])
def test_fractional_reset_loop_converges(ki, alpha):
    """Whole hybrid simulation with a CI^α: the first reset time converges at order >= 1.5 as dt shrinks
    (measured ~2.1-2.3)."""
    loop = fh.Loop("1/(s+1)", fh.clegg(ki, alpha))
    ref = fh.simulate(loop, 8.0, 2.5e-4)
    errs, steps = [], []
    for dt in (4e-3, 2e-3, 1e-3):
        r = fh.simulate(loop, 8.0, dt)
        errs.append(abs(r.reset_times[0] - ref.reset_times[0]))
        steps.append(dt)
    order = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert order >= 1.5, f"observed order {order:.2f}"


def test_memory_semantics_agree_before_first_reset_and_differ_after():
    """Fractional plant: "restart" forgets the plant's memory at a reset, "oustaloup" keeps it."""
    loop = fh.Loop("1/(s^0.5+1)", fh.clegg(2.0))
    a = fh.simulate(loop, 6.0, 1e-3)
    b = fh.simulate(loop, 6.0, 1e-3, memory="oustaloup", oustaloup=(1e-4, 1e4, 12))
    t1 = a.reset_times[0]
    assert b.reset_times[0] == pytest.approx(t1, rel=2e-3)
    before = a.t < 0.9 * t1
    yb = np.interp(a.t[before], b.t, b.y)
    np.testing.assert_allclose(a.y[before], yb, atol=5e-3)
    after = a.t > t1 + 1.0
    assert np.max(np.abs(a.y[after] - np.interp(a.t[after], b.t, b.y))) > 1e-2


def test_memory_semantics_agree_for_integer_plant():
    loop = fh.Loop(PZT, fh.paper.general_reset(KP, TI, 1 / 3, alpha=1.1))
    a = fh.simulate(loop, 0.01, 1e-6).metrics()
    b = fh.simulate(loop, 0.01, 1e-6, memory="oustaloup").metrics()
    assert a["overshoot_pct"] == pytest.approx(b["overshoot_pct"], abs=0.1)


def test_switched_vehicle_schedule_and_random():
    plant = fh.SwitchedPlant(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.Schedule((5.0,), (1,)))
    r = fh.simulate(fh.Loop(plant, fh.fpi(0.15, 0.07, 0.71)), 10.0, 1e-2)
    assert r.switch_times.tolist() == [5.0]
    k = np.nonzero(r.t == 5.0)[0]
    assert r.y[k[0]] == pytest.approx(r.y[k[-1]])  # velocity continuous across the switch
    assert set(np.unique(r.mode)) == {0, 1}
    rnd = fh.SwitchedPlant(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.RandomSwitching(3.0, 1.0, seed=4))
    a = fh.simulate(fh.Loop(rnd, fh.fpi(0.15, 0.07, 0.71)), 30.0, 1e-2)
    b = fh.simulate(fh.Loop(rnd, fh.fpi(0.15, 0.07, 0.71)), 30.0, 1e-2)
    np.testing.assert_array_equal(a.switch_times, b.switch_times)
    assert np.all(np.diff(np.concatenate([[0.0], a.switch_times])) >= 1.0)


def test_signal_dependent_switching_with_hysteresis():
    def rule(t, s, m):
        return (1 if s["u"] < -0.01 else 0) if m == 0 else (0 if s["u"] > 0.01 else 1)

    plant = fh.SwitchedPlant(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.SignalRule(rule, min_dwell=0.5))
    ref = ("steps", [0.0, 20.0], [10.0, 0.0])
    r = fh.simulate(
        fh.Loop(plant, fh.pid(0.1, 0.11, 0.223), reference=ref, derivative_filter=50.0), 40.0, 1e-2
    )
    assert r.switch_times.size >= 1
    assert np.all(np.diff(r.switch_times) >= 0.5 - 1e-9)


def test_noise_and_disturbance_inputs():
    noise = ((np.linspace(0, 10, 1001)), 0.01 * np.sin(2 * np.pi * 20 * np.linspace(0, 10, 1001)))
    K_pid = fh.pid(0.1, 0.11, 0.223)
    a = fh.simulate(fh.Loop("4.39/(s+0.1746)", K_pid, noise=noise, derivative_filter=1e3), 10.0, 1e-3)
    b = fh.simulate(fh.Loop("4.39/(s+0.1746)", fh.fpi(0.15, 0.07, 0.71), noise=noise), 10.0, 1e-3)
    tail = a.t > 5
    assert np.std(a.u[tail]) > np.std(b.u[tail])  # the PID passes high-frequency noise to u
    d = fh.simulate(fh.Loop("1/(s+1)", fh.pid(1.0, 1.0), reference=0.0, disturbance=1.0), 20.0, 1e-2)
    assert abs(d.y[-1]) < 1e-3  # integral action rejects a constant output disturbance


def test_result_helpers():
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 10.0, 1e-2)
    df = r.to_pandas()
    assert {"r", "y", "u", "e", "mode"} <= set(df.columns)
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), r.t)
    assert r.plot() is not None
    assert r.settings["dt"] == 1e-2


@pytest.mark.parametrize(
    ("kwargs", "exc"),
    [
        ({"memory": "forever"}, fh.SolverError),
        ({"dt": -1.0}, fh.SolverError),
        ({"min_dwell": -1.0}, fh.SolverError),
    ],
)
def test_errors(kwargs, exc):
    args = {"t_final": 1.0, "dt": 0.1} | kwargs
    with pytest.raises(exc):
        fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), **args)


def test_improper_controller_needs_filter():
    with pytest.raises(fh.ModelError, match="derivative_filter"):
        fh.Loop("1/(s+1)", fh.pid(1.0, 1.0, 1.0))
    with pytest.raises(fh.ModelError, match="same state structure"):
        fh.SwitchedPlant(["1/(s+1)", "1/(s^2+s+1)"], fh.Schedule((), ()))


def test_predicate_reset_and_callable_map():
    seen = []

    def value(ctx):
        seen.append(ctx.t)
        return 0.5 * ctx.r

    C = fh.ResetController(
        0.0, 1.0, 1.0, 0.5, 1.0, fh.PredicateReset(lambda t, s: s["y"] > 0.8), fh.CallableValue(value)
    )
    r = fh.simulate(fh.Loop("1/(s+1)", C), 10.0, 1e-2)
    assert r.reset_times.size >= 1
    assert seen[0] == r.reset_times[0]
    ev = r.events[0]
    assert ev.state_after[1] == pytest.approx(0.5)


@pytest.mark.parametrize("direction", ["rising", "falling"])
# resetting in one direction only, this loop is unstable (|y| ~ 3e3 by t = 40 s): growth is flagged
@pytest.mark.filterwarnings("ignore::frachybrid.DivergenceWarning")
def test_zero_crossing_direction(direction):
    C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(direction))
    r = fh.simulate(fh.Loop("1/(s^2+0.2*s+1)", C, reference=("steps", [0.0], [1.0])), 40.0, 1e-2)
    assert len(r.events) >= 5  # the test means nothing if no crossing fires
    sign = 1.0 if direction == "rising" else -1.0
    for ev in r.events:
        k = int(np.nonzero(r.t >= ev.time)[0][0])
        e_before = r.e[k - 1]
        e_after = r.e[min(k + 3, r.t.size - 1)]
        assert sign * e_before < 0 < sign * e_after
    # and every crossing of e in that direction fired: each sign change on the record is an event
    left = r.to_pandas()
    left = left[~left["after_event"]]
    e, t = left["e"].to_numpy(), left.index.to_numpy()
    wanted = np.nonzero((np.sign(e[:-1]) == -sign) & (np.sign(e[1:]) == sign))[0]
    for i in wanted:
        assert np.min(np.abs(r.reset_times - t[i + 1])) <= 1e-2 + 1e-12


def test_python_control_plant_and_state_feedback_map():
    import control

    plant = control.tf([3e6], [1, 1810, 1e6])
    C = fh.paper.zheng_reset(KP, TI, (-2.8e-4, -6.8e-7), 0.0014, 1e-3)
    r = fh.simulate(fh.Loop(plant, C), 0.005, 1e-6)
    ev = r.events[0]
    x_p = ev.state_before[:2]
    assert ev.state_after[2] == pytest.approx(-2.8e-4 * x_p[0] - 6.8e-7 * x_p[1] + 0.0014)


def test_restart_of_non_reset_fractional_states_is_recorded():
    plant = fh.SwitchedPlant(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.Schedule((5.0,), (1,)))
    r = fh.simulate(fh.Loop(plant, fh.fpi(0.15, 0.07, 0.71)), 10.0, 1e-2)
    assert "memory_note" in r.settings
    r2 = fh.simulate(fh.Loop(plant, fh.fpi(0.15, 0.07, 0.71)), 10.0, 1e-2, memory="oustaloup")
    assert "memory_note" not in r2.settings
    r3 = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0, 0.8)), 5.0, 1e-2)
    assert "memory_note" not in r3.settings  # the only fractional state is the reset one


def test_reset_restart_keeps_plant_memory():
    """Fractional plant + Clegg: "reset-restart" keeps the plant's memory like "oustaloup" does,
    while the reset state restarts exactly; "restart" differs after the first reset."""
    loop = fh.Loop("1/(s^0.5+1)", fh.clegg(2.0))
    band = (1e-4, 1e4, 12)
    a = fh.simulate(loop, 6.0, 1e-3, memory="reset-restart", oustaloup=band)
    b = fh.simulate(loop, 6.0, 1e-3, memory="oustaloup", oustaloup=band)
    c = fh.simulate(loop, 6.0, 1e-3)
    assert "memory_note" not in a.settings
    after = a.t > a.reset_times[0] + 1.0
    ya = a.y[after]
    assert np.max(np.abs(ya - np.interp(a.t[after], b.t, b.y))) < 2e-2
    assert np.max(np.abs(ya - np.interp(a.t[after], c.t, c.y))) > 1e-2


def test_time_points_repeat_only_at_events():
    r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0)), 30.0, 1e-3)  # several chunks between resets
    dup = r.t[1:][np.diff(r.t) == 0]
    np.testing.assert_allclose(np.sort(dup), np.sort(r.reset_times))


@pytest.mark.parametrize("alpha", [1.0, 0.8])
def test_partial_reset_keeps_non_reset_states_exactly(alpha):
    """PI^α + CI^α: only the CI state is reset; the PI^α and plant states pass unchanged, bit for bit."""
    r = fh.simulate(fh.Loop("1/(s+1)", fh.pi_ci(2.0, 0.2, 0.5, alpha)), 10.0, 1e-3)
    resets = [ev for ev in r.events if ev.kind == "reset"]
    assert resets
    for ev in resets:
        assert ev.state_after[0] == ev.state_before[0]  # plant
        assert ev.state_after[1] == ev.state_before[1]  # PI^α integrator (A_R = 1)
        assert ev.state_after[2] == 0.0  # CI^α, reset to zero


# --------------------------------------------------------------------------- abnormal endings
def _zeno_reference(t):
    return np.where(t < 1, (1 - t) * np.sin(1 / np.maximum(1 - t, 1e-300)), 0.0)


def test_accumulating_resets_are_flagged_and_regularized():
    """A Clegg on 0.001/(s+1) tracking (1 - t) sin(1/(1 - t)): resets accumulate towards t = 1."""
    loop = fh.Loop("0.001/(s+1)", fh.clegg(), reference=_zeno_reference)
    with pytest.warns(fh.ZenoWarning, match="accumulating"):
        r = fh.simulate(loop, 1.5, 1e-4)
    assert r.zeno is not None
    assert r.zeno.kind == "accumulating"
    assert r.zeno.action == "regularize"
    assert r.zeno.dwell == pytest.approx(1e-3)
    assert 0.9 < r.zeno.time < 1.0
    after = r.reset_times[r.reset_times > r.zeno.time]
    assert np.all(np.diff(after) >= r.zeno.dwell - 1e-12)
    assert r.t[-1] == pytest.approx(1.5)


def _chattering_loop():
    rule = fh.SignalRule(lambda t, s, m: 1 if s["y"] > 0.5 else 0)
    return fh.Loop(fh.SwitchedPlant(["1/(s+1)", "-1/(s+1)"], rule), fh.pid(2.0, 0.0))


def test_chattering_switches_are_flagged_and_regularized():
    with pytest.warns(fh.ZenoWarning, match="chattering"):
        r = fh.simulate(_chattering_loop(), 100.0, 0.01)
    assert r.zeno is not None
    assert r.zeno.kind == "chattering"
    assert r.switch_times.size < 1000  # not one per step any more
    later = r.switch_times[r.switch_times > r.zeno.time]
    assert np.all(np.diff(later) >= r.zeno.dwell - 1e-9)


def test_on_zeno_stop_and_raise():
    with pytest.warns(fh.ZenoWarning, match="stopped"):
        r = fh.simulate(_chattering_loop(), 100.0, 0.01, on_zeno="stop")
    assert r.zeno is not None
    assert r.zeno.action == "stop"
    assert r.t[-1] == pytest.approx(r.zeno.time)
    with pytest.raises(fh.ZenoError, match="chattering"):
        fh.simulate(_chattering_loop(), 100.0, 0.01, on_zeno="raise")


def test_max_events_flags_instead_of_crashing():
    with pytest.warns(fh.ZenoWarning):
        r = fh.simulate(_chattering_loop(), 100.0, 0.01, max_events=100)
    assert r.events_truncated
    assert len(r.events) == 100
    assert r.t[-1] == pytest.approx(100.0)


@pytest.mark.parametrize(
    ("controller", "t_final"),
    [(fh.pid(0.5, 0.0), 2000.0), (fh.clegg(0.1), 1000.0), (fh.clegg(0.1, 0.7), 1000.0)],
)
def test_divergence_stops_the_run_with_a_flag(controller, t_final):
    with pytest.warns(fh.DivergenceWarning, match="diverged"):
        r = fh.simulate(fh.Loop("1/(s-1)", controller), t_final, 0.01)
    assert r.diverged is not None
    assert r.diverged < t_final
    assert np.all(np.isfinite(r.y))
    assert r.t[-1] <= r.diverged


def test_simulation_size_is_checked_up_front():
    with pytest.raises(fh.SolverError, match="samples would need"):
        fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), 1e4, 1e-8)


def test_on_zeno_is_validated():
    with pytest.raises(fh.SolverError, match="on_zeno"):
        fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), 1.0, 0.1, on_zeno="ignore")


@pytest.mark.parametrize("dt", [10.0, 100.0, 59358.42])
def test_keep_stays_bounded_on_stiff_steps_with_chattering_resets(dt):
    """h|λ| >> 1 and an event in (almost) every step: the chord rule for f(τ-) keeps 'keep' bounded.

    Regression: with f(τ-) from the interpolated state the error grew ~10x per event (|y| ~ 1e28 at
    dt = 100); at dt = 59358.42 the located instant fell on the dwell's end, one dwell test said
    "inside" and the other "outside", and the run looped on the same step.
    """
    loop = fh.Loop("1/(s+1)", fh.clegg(1.0, 0.7))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.errors.ZenoWarning)
        keep = fh.simulate(loop, 400 * dt, dt, memory="keep")
        restart = fh.simulate(loop, 400 * dt, dt, memory="restart")
    assert len(keep.events) > 5
    assert keep.diverged is None
    # the loop settles at y = 1 either way; the reset controller's input stays of order one
    assert np.max(np.abs(keep.y)) < 2.0
    assert np.max(np.abs(restart.y)) < 2.0
    assert abs(keep.y[-1] - 1.0) < 0.5


@pytest.mark.parametrize(("alpha", "bound"), [(0.1, 5e-9), (0.7, 1e-6)])
def test_restart_segments_against_piecewise_mittag_leffler(alpha, bound):
    """``D^α x = -x + 1`` reset to 0 every 0.25 s with memory restart: each segment is exactly
    ``1 - E_α(-(t - τ)^α)`` from its reset ``τ`` (Podlubny 1999, (4.4)-(4.10); pymittagleffler).
    At α = 0.1 every segment's start-up block is the ill-conditioned one (six close exponents),
    solved with 40-digit weights: 1.9e-9 at dt = 2 ms, where a float64 block gave 3.3e-6."""
    from tests.timesim.reference import ml

    C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, alpha, fh.FixedInstants(0.25), fh.ToZero())
    r = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, 2e-3, memory="restart")
    t = np.asarray(r.t)
    x = np.asarray(r.x_controller)[:, 0]
    tau = np.floor(t / 0.25 + 1e-9) * 0.25
    before = np.zeros(t.size, dtype=bool)  # the sample before a reset (same time, pre-jump value)
    before[:-1] = t[:-1] == t[1:]
    before[-1] = True  # t_final = 1 s is a reset instant the run does not reach
    s = t - np.where(before, tau - 0.25, tau)
    exact = np.where(s > 0, 1.0 - ml(alpha, 1.0, -(np.maximum(s, 1e-300) ** alpha)), 0.0)
    assert len(r.reset_times) == 3
    assert np.max(np.abs(x - exact)) < bound


@pytest.mark.parametrize(
    ("bad", "first"), [(None, None), ((3, np.nan), 3), ((2, np.inf), 2), ((4, 2e100), 4), ((0, -np.nan), 0)]
)
def test_divergence_is_the_first_sample_beyond_the_bound_or_not_finite(bad, first):
    from frachybrid.hybrid.flows import Chunk
    from frachybrid.hybrid.run import diverged_at

    Z = np.ones((6, 3))
    if bad is not None:
        Z[bad[0], 1] = bad[1]
        Z[5, 2] = np.nan  # a later one does not move the first
    chunk = Chunk(np.arange(6.0), Z, np.zeros((6, 3)), 0, True)
    assert diverged_at(chunk, 1e100) == first


_GRID_CONTROLLERS = {
    "Clegg CI^0.5": fh.clegg(1.0, 0.5),
    "fixed instants": fh.ResetController(
        -1.0, 1.0, 1.0, 0.0, 0.5, fh.FixedInstants(times=(0.004, 0.013, 0.5)), fh.ToZero()
    ),
    "sampled FPI": fh.discretize(fh.fpi(1.0, 0.5, 0.6), 3e-3, "tustin-cfe"),
    "sampled reset": fh.discretize(fh.clegg(1.0, 0.5), 1e-2, "tustin-cfe"),
}


@pytest.mark.parametrize("memory", ["restart", "keep", "oustaloup"])
@pytest.mark.parametrize("name", list(_GRID_CONTROLLERS))
@pytest.mark.parametrize("plant", ["1/(s^0.5+1)", "3/(s+2)"])
def test_the_records_cover_the_horizon_without_gaps(plant, name, memory):
    """Every run starts at 0, ends at t_final, never goes back, and leaves no gap wider than dt
    (the keep-memory flow dropped the grid point before each scheduled event)."""
    loop = fh.Loop(plant, _GRID_CONTROLLERS[name], reference=("steps", [0.0, 0.3, 0.6], [1.0, -1.0, 0.5]))
    dt = 1e-2
    r = fh.simulate(loop, 1.0, dt, memory=memory, oustaloup=(1e-2, 1e3, 5) if memory == "oustaloup" else None)
    assert r.t[0] == 0.0
    assert r.t[-1] == pytest.approx(1.0, abs=1e-12)
    steps = np.diff(r.t)
    assert np.all(steps >= 0)
    assert np.max(steps) <= dt * (1 + 1e-9)
