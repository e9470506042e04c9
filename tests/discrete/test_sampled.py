"""Sampled-data loops: a discrete controller behind a zero-order hold on a continuous plant."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.discrete import GLDiscretization

SERVO = "0.93/(0.61*s+1)"
PZT = "3e6/(s^2+1810*s+1e6)"


def _order(errors: list[float]) -> list[float]:
    return [float(np.log2(a / b)) for a, b in itertools.pairwise(errors)]


@pytest.mark.parametrize(
    ("K", "method"),
    [
        (fh.pid(1.6, 18.5), lambda Ts: "tustin-cfe"),
        (fh.fpi(0.067, 13.4, 0.75), lambda Ts: GLDiscretization(window=round(4 / Ts) + 1)),
    ],
    ids=["PI tustin", "FPI gl full memory"],
)
def test_metrics_converge_to_the_continuous_design_at_first_order(K, method):
    ref = fh.simulate(fh.Loop(SERVO, K), 4.0, 1e-4).metrics()
    errs_os, errs_ise = [], []
    for Ts in (8e-3, 4e-3, 2e-3, 1e-3):
        m = fh.simulate(fh.Loop(SERVO, fh.discretize(K, Ts, method(Ts))), 4.0, 1e-4).metrics()
        errs_os.append(abs(m["overshoot_pct"] - ref["overshoot_pct"]))
        errs_ise.append(abs(m["ise"] - ref["ise"]))
    for p in _order(errs_os) + _order(errs_ise):
        assert 0.95 < p < 1.1  # the zero-order hold's half-sample delay: first order in Ts


def test_first_sample_at_zero_and_the_output_is_held():
    Kd = fh.discretize(fh.pid(2.0, 1.0), 0.1, "tustin-cfe")
    r = fh.simulate(fh.Loop("1/(s+1)", Kd), 1.0, 0.01)
    u0 = Kd.step(1.0)[0]
    assert r.u[0] == pytest.approx(u0)  # u(0) from e(0) = 1, before the plant moves
    inside = (r.t > 0.001) & (r.t < 0.0999)
    assert np.ptp(r.u[inside]) == 0.0  # held between samples
    assert r.events == () or all(ev.kind != "sample" for ev in r.events)


def test_sampled_reset_controllers_on_the_microactuator():
    from frachybrid.report.examples.microactuator import microactuator_controllers

    for name, C in microactuator_controllers().items():
        cont = fh.simulate(fh.Loop(PZT, C), 0.02, 1e-7)
        samp = fh.simulate(fh.Loop(PZT, fh.discretize(C, 2e-6, "tustin-cfe")), 0.02, 1e-6)
        mc, ms = cont.metrics(), samp.metrics()
        assert abs(ms["overshoot_pct"] - mc["overshoot_pct"]) < 0.1, name
        assert ms["max_u"] == pytest.approx(mc["max_u"], rel=2e-3), name
        assert len(samp.reset_times) == len(cont.reset_times), name
        shift = np.abs(samp.reset_times - cont.reset_times)
        assert np.all(shift[:2] <= 2e-6 + 1e-12), name  # the first resets: at the sample after the crossing
        assert np.all(shift <= 5 * 2e-6), name  # later ones drift with the hold's delay


def test_switched_plant_with_a_discrete_controller():
    plant = fh.SwitchedPlant(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.Schedule((20.0,), (1,)))
    Kd = fh.discretize(fh.fpi(0.15, 0.07, 0.71), 0.01, "oustaloup-tustin")
    r = fh.simulate(fh.Loop(plant, Kd, reference=20.0), 40.0, 0.01)
    assert r.switch_times.tolist() == [20.0]
    cont = fh.simulate(fh.Loop(plant, fh.fpi(0.15, 0.07, 0.71), reference=20.0), 40.0, 0.01, memory="keep")
    assert np.max(np.abs(np.interp(cont.t, r.t, r.y) - cont.y)) < 0.2  # km/h, of 20


def test_fractional_plant_keeps_its_memory_through_samples_by_default():
    Kd = fh.discretize(fh.pid(1.0, 1.0), 0.05, "tustin-cfe")
    r = fh.simulate(fh.Loop("1/(s^0.6+1)", Kd), 2.0, 0.01)
    assert r.settings["memory"] == "keep"
    cont = fh.simulate(fh.Loop("1/(s^0.6+1)", fh.pid(1.0, 1.0)), 2.0, 0.01, memory="keep")
    assert np.max(np.abs(np.interp(cont.t, r.t, r.y) - cont.y)) < 0.05


@pytest.mark.parametrize(("Ts", "dt", "most"), [(2.5e-3, 2.5e-3, 0), (2.5e-3, 1e-3, 1)])
def test_the_sample_intervals_reuse_their_steps_at_late_times(monkeypatch, Ts, dt, most):
    """The sample instants ``k Ts`` and the grid carry an ulp of ``t`` each; that is not a shorter
    step.  At t = 60 s it was 3e-12 of ``dt`` and made one matrix exponential per sample; a genuinely
    shorter last step (``Ts`` not a multiple of ``dt``) is made once and kept."""
    from frachybrid.hybrid import flows

    made: list[float] = []
    real = flows.foh_step

    def counting(A, B, h):
        made.append(h)
        return real(A, B, h)

    monkeypatch.setattr(flows, "foh_step", counting)
    C = fh.discretize(fh.fpi(0.138, 0.0673, 0.71), Ts, "oustaloup-tustin")
    r = fh.simulate(fh.Loop("4.39/(s+0.1746)", C, reference=20.0), 60.0, dt)
    assert len(made) - 1 <= most  # dt's step, and at most the one short step
    assert r.t[-1] == 60.0


def test_a_sampled_linear_controller_runs_the_arithmetic_of_its_step():
    """The runner's Python-float sections give what :meth:`DiscreteController.step` gives, bit for
    bit, and what ``scipy.signal.sosfilt`` gives to rounding."""
    C = fh.discretize(fh.fpi(0.138, 0.0673, 0.71), 2.5e-3, "oustaloup-tustin")
    e = np.random.default_rng(3).standard_normal(500)
    run = C.runner()
    got = np.array([run.update(k * C.Ts, float(x), 0.0, np.zeros(0))[0] for k, x in enumerate(e)])
    state, want = None, []
    for x in e:
        u, state = C.step(float(x), state)
        want.append(u)
    assert np.array_equal(got, want)
    np.testing.assert_allclose(got, C.simulate(e), rtol=0, atol=1e-12 * np.max(np.abs(got)))
    u32, _ = C.step(0.5, None, np.float32)  # other dtypes keep numpy's scalars
    assert u32 == pytest.approx(C.step(0.5)[0], rel=1e-6)


VEHICLE = "4.39/(s+0.1746)"
_FPI_25 = fh.discretize(fh.fpi(0.138, 0.0673, 0.71), 2.5e-3, "oustaloup-tustin")


@pytest.mark.parametrize(
    ("loop", "t_final", "dt"),
    [
        (fh.Loop(VEHICLE, _FPI_25, reference=20.0), 60.0, 2.5e-3),
        (fh.Loop(VEHICLE, _FPI_25, reference=("steps", [0.0, 5.0, 65.0], [0.0, 20.0, 0.0])), 120.0, 1e-3),
        (fh.Loop(VEHICLE, _FPI_25, reference=("steps", [0.0, 5.0013], [0.0, 20.0])), 20.0, 1e-3),
        (fh.Loop(SERVO, fh.discretize(fh.pid(0.5, 0.2), 2.5, "tustin-cfe")), 30.0, 1e-3),
        (
            fh.Loop(SERVO, fh.discretize(fh.fpi(0.067, 13.4, 0.75), 4e-3, GLDiscretization(window=500))),
            4.0,
            1e-4,
        ),
        (
            fh.Loop(
                SERVO,
                fh.discretize(fh.pid(1.6, 18.5), 1e-3, "tustin-cfe"),
                disturbance=0.3,
                noise=("steps", [0.0, 1.0], [0.0, 0.01]),
            ),
            4.0,
            1e-4,
        ),
        (fh.Loop(PZT, fh.discretize(fh.pid(0.4, 1200.0), 1e-5, "tustin-cfe")), 4e-3, 1e-6),
    ],
    ids=["Ts = dt", "reference steps", "step between samples", "Ts > one chunk", "GL taps", "d and n", "PZT"],
)
def test_the_compiled_sampled_loop_is_the_event_loop(monkeypatch, loop, t_final, dt):
    """A qualifying sampled-data loop runs in one compiled pass; the event loop, sample by sample,
    gives the same grid and records, and the same signals to rounding."""
    from frachybrid.hybrid import sampling

    ran = []
    real = sampling.compiled_run
    monkeypatch.setattr(sampling, "compiled_run", lambda *a: ran.append(real(*a)) or ran[-1])
    fast = fh.simulate(loop, t_final, dt)
    assert ran[-1] is not None
    slow = fh.simulate(loop, t_final, dt, sampled="event-loop")
    assert np.array_equal(fast.t, slow.t)
    assert np.array_equal(fast.r, slow.r)
    for name in ("y", "u", "e", "x_plant", "x_controller"):
        a, b = getattr(fast, name), getattr(slow, name)
        np.testing.assert_allclose(
            a, b, rtol=0, atol=1e-11 * max(1.0, float(np.max(np.abs(b)))), err_msg=name
        )
    assert fast.settings == slow.settings
    assert fast.events == slow.events == ()
    assert fast.diverged is slow.diverged is None


def test_a_diverging_compiled_sampled_loop_stops_where_the_event_loop_does(monkeypatch):

    loop = fh.Loop("1/(s-1)", fh.discretize(fh.pid(-50.0, -10.0), 1e-2, "tustin-cfe"))
    with pytest.warns(fh.DivergenceWarning):
        fast = fh.simulate(loop, 1000.0, 1e-2, max_state=1e6)
    with pytest.warns(fh.DivergenceWarning):
        slow = fh.simulate(loop, 1000.0, 1e-2, max_state=1e6, sampled="event-loop")
    assert fast.diverged == slow.diverged
    assert np.array_equal(fast.t, slow.t)
    np.testing.assert_allclose(fast.y, slow.y, rtol=1e-13)


@pytest.mark.parametrize(
    ("loop", "t_final", "dt"),
    [
        (fh.Loop("1/(s^0.5+1)", _FPI_25), 0.1, 2.5e-3),  # a fractional plant: the keep-memory flow
        (
            fh.Loop(
                PZT, fh.discretize(fh.paper.general_reset(0.08, 8 / 3 * 1e-4, 1 / 3), 1e-5, "tustin-cfe")
            ),
            2e-3,
            1e-5,
        ),
        (
            fh.Loop(fh.SwitchedPlant([VEHICLE, "4.45/(s+0.445)"], fh.Schedule((1.0,), (1,))), _FPI_25),
            2.0,
            1e-2,
        ),
    ],
    ids=["fractional plant", "reset controller", "scheduled switching"],
)
def test_other_sampled_loops_take_the_event_loop(monkeypatch, loop, t_final, dt):
    from frachybrid.hybrid import sampling

    ran = []
    real = sampling.compiled_run
    monkeypatch.setattr(sampling, "compiled_run", lambda *a: ran.append(real(*a)) or ran[-1])
    fh.simulate(loop, t_final, dt)
    assert ran == [None]


@pytest.mark.parametrize("per_sample", [1, 2, 4])
def test_a_fractional_plant_sampled_within_its_start_up_steps_converges(monkeypatch, per_sample):
    """Through the event loop, samples inside the first steps (the starting weights' block) used to
    fail ("cannot roll back into the start-up block") with two or more steps per sample, and were
    7.5e-3 off with one; those steps now take the plain rule and the run converges to a fine grid's."""

    loop = fh.Loop("1/(s^0.5+1)", _FPI_25)
    ref = fh.simulate(loop, 0.5, 2.5e-3 / 64, sampled="event-loop")
    r = fh.simulate(loop, 0.5, 2.5e-3 / per_sample, sampled="event-loop")
    tk = 2.5e-3 * np.arange(1, 200)
    err = np.max(np.abs(r.y[np.searchsorted(r.t, tk)] - ref.y[np.searchsorted(ref.t, tk)]))
    assert err < 6e-5 / per_sample


def _spy(monkeypatch, name):
    from frachybrid.hybrid import sampling

    ran: list[object] = []
    real = getattr(sampling, name)
    monkeypatch.setattr(sampling, name, lambda *a: ran.append(real(*a)) or ran[-1])
    return ran


_FRACTIONAL = {
    "1/(s^0.5+1)": fh.Loop("1/(s^0.5+1)", _FPI_25),
    "reference steps": fh.Loop("1/(s^0.5+1)", _FPI_25, reference=("steps", [0.0, 0.5], [1.0, -0.5])),
    "1/(s^1.3+0.5 s^0.5+1)": fh.Loop("1/(s^1.3+0.5*s^0.5+1)", _FPI_25),
}


@pytest.mark.parametrize("name", list(_FRACTIONAL))
def test_a_sampled_fractional_plant_by_superposition_converges_at_second_order(monkeypatch, name):
    """The free response plus one step response per change of the held output: each starts at a
    solve's t = 0, with its start-up corrections, so the run keeps the scheme's order (measured
    2.6-2.9) where the event loop's jumps inside the history give about 1 + α; at one step per sample
    it is about 100x closer to the fine grid (3.7e-7 against 5.0e-5 for 1/(s^0.5+1))."""
    loop = _FRACTIONAL[name]
    ran = _spy(monkeypatch, "superposed_run")
    Ts = 2.5e-3
    ref = fh.simulate(loop, 1.0, Ts / 64)
    tk = Ts * np.arange(1, 400)

    def err(r):
        return np.max(np.abs(r.y[np.searchsorted(r.t, tk)] - ref.y[np.searchsorted(ref.t, tk)]))

    errs = [err(fh.simulate(loop, 1.0, Ts / per)) for per in (1, 2, 4)]
    assert all(r is not None for r in ran)
    assert min(_order(errs)) > 2.3
    assert errs[0] < 1e-6

    assert (
        err(fh.simulate(loop, 1.0, Ts, sampled="event-loop")) > 5 * errs[0]
    )  # the event loop, for the record


def test_superposition_records_what_the_event_loop_records(monkeypatch):

    loop = _FRACTIONAL["reference steps"]
    fast = fh.simulate(loop, 2.0, 1.25e-3)
    slow = fh.simulate(loop, 2.0, 1.25e-3, sampled="event-loop")
    assert np.array_equal(fast.t, slow.t)
    assert np.array_equal(fast.r, slow.r)
    for name in ("y", "u", "e", "x_plant", "x_controller"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=0, atol=1e-4, err_msg=name)
    fs, ss = dict(fast.settings), dict(slow.settings)
    assert fs.pop("solved_steps") == 2 * round(2.0 / 1.25e-3)  # two solves of the grid
    ss.pop("solved_steps")
    assert fs == ss


@pytest.mark.parametrize(
    ("loop", "dt"),
    [
        (fh.Loop("1/(s^0.5+1)", _FPI_25), 1e-3),  # samples between grid points
        (
            fh.Loop("1/(s^0.5+1)", _FPI_25, reference=("steps", [0.0, 0.3], [1.0, 0.5]), feedforward=0.5),
            1.25e-3,
        ),
    ],
    ids=["off the grid", "a jump in the plant's input"],
)
def test_other_fractional_sampled_loops_take_the_event_loop(monkeypatch, loop, dt):
    ran = _spy(monkeypatch, "superposed_run")
    fh.simulate(loop, 0.6, dt)
    assert ran == [None]


@pytest.mark.parametrize(
    ("plant", "K"),
    [("1/(s^0.5-1)", fh.pid(-5.0, -1.0)), ("1/(s^0.5+1)", fh.pid(-50.0, -10.0))],
    ids=["unstable plant", "unstable loop"],
)
def test_a_growing_fractional_sampled_loop_takes_the_event_loop(monkeypatch, plant, K):
    """FFT sums spread the rounding of their largest terms to every output, so a step response or a
    run that grows by more than 1e8 goes through the event loop, which also finds where it diverges."""

    loop = fh.Loop(plant, fh.discretize(K, 1e-2, "tustin-cfe"))
    ran = _spy(monkeypatch, "superposed_run")
    with pytest.warns(fh.DivergenceWarning):
        fast = fh.simulate(loop, 20.0, 1e-2)
    assert ran == [None]
    with pytest.warns(fh.DivergenceWarning):
        slow = fh.simulate(loop, 20.0, 1e-2, sampled="event-loop")
    assert fast.diverged == slow.diverged
    assert np.array_equal(fast.t, slow.t)


def _reset_loops() -> dict[str, fh.Loop]:
    from frachybrid.report.examples.microactuator import microactuator_controllers

    loops = {
        name: fh.Loop(PZT, fh.discretize(C, 1e-5, "tustin-cfe"))
        for name, C in microactuator_controllers().items()
        if name != "PI"
    }
    loops["servo PCI, reference steps"] = fh.Loop(
        SERVO,
        fh.discretize(fh.clegg(1.0, 0.5), 1e-2, "tustin-cfe"),
        reference=("steps", [0.0, 1.0], [1.0, -1.0]),
    )
    return loops


@pytest.mark.parametrize("name", list(_reset_loops()))
def test_a_stepped_sampled_reset_loop_is_the_event_loop(monkeypatch, name):
    """A sampled reset controller (Python reset maps) on an exact integer-order plant: the plant is one
    compiled call per sample interval, the controller runs as in the event loop; the same grid,
    records and reset events."""

    loop = _reset_loops()[name]
    T, dt = (0.02, 1e-6) if "servo" not in name else (4.0, 1e-3)
    ran = _spy(monkeypatch, "stepped_run")
    fast = fh.simulate(loop, T, dt)
    assert ran[-1] is not None
    slow = fh.simulate(loop, T, dt, sampled="event-loop")
    assert np.array_equal(fast.t, slow.t)
    for sig in ("y", "u", "e", "x_plant", "x_controller"):
        a, b = getattr(fast, sig), getattr(slow, sig)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11 * max(1.0, float(np.max(np.abs(b)))), err_msg=sig)
    assert len(fast.events) == len(slow.events) > 0
    for e1, e2 in zip(fast.events, slow.events, strict=True):
        assert (e1.time, e1.kind, e1.mode_before, e1.mode_after) == (
            e2.time,
            e2.kind,
            e2.mode_before,
            e2.mode_after,
        )
        scale = max(1.0, float(np.max(np.abs(e2.state_before))))
        np.testing.assert_allclose(e1.state_before, e2.state_before, rtol=0, atol=1e-11 * scale)
        np.testing.assert_allclose(e1.state_after, e2.state_after, rtol=0, atol=1e-11 * scale)
    assert fast.settings == slow.settings


@pytest.mark.parametrize(
    "K", [fh.clegg(1.0, 0.5), fh.pi_ci(1.0, 1.0, 1.0), fh.clegg(1.0)], ids=["CI^0.5", "PCI", "CI"]
)
def test_a_sampled_reset_controller_on_a_fractional_plant_by_superposition(monkeypatch, K):
    """The controller's reset maps run in Python and read the plant's state at each sample (the free
    response plus the step responses at the samples' lags); the resets are the event loop's, and
    the run converges at the scheme's order (measured 2.7) where the event loop's is about 1.7
    (measured 7.2e-4 against 1.9e-5 at one step per sample for CI^0.5)."""

    Ts = 1e-2
    loop = fh.Loop(
        "1/(s^0.5+1)", fh.discretize(K, Ts, "tustin-cfe"), reference=("steps", [0.0, 2.0], [1.0, -1.0])
    )
    ran = _spy(monkeypatch, "superposed_run")
    ref = fh.simulate(loop, 4.0, Ts / 64)
    tk = Ts * np.arange(1, 400)

    def err(r):
        return np.max(np.abs(r.y[np.searchsorted(r.t, tk)] - ref.y[np.searchsorted(ref.t, tk)]))

    runs = [fh.simulate(loop, 4.0, Ts / per) for per in (1, 2, 4)]
    assert all(r is not None for r in ran)
    assert min(_order([err(r) for r in runs])) > 2.3
    slow = fh.simulate(loop, 4.0, Ts, sampled="event-loop")
    assert np.array_equal(runs[0].t, slow.t)
    assert [e.time for e in runs[0].events] == [e.time for e in slow.events]
    assert len(slow.events) >= 1
    assert err(slow) > 10 * err(runs[0])


def test_the_compiled_sampled_loop_is_python_controls_discrete_closed_loop():
    """Independent reference: the same loop as one discrete-time system in python-control (the plant
    by ``c2d`` with a zero-order hold, the controller's ``to_control("ss")``, ``feedback``): ``y``
    at the samples agrees to rounding."""
    import control

    Ts, T = 2.5e-3, 6.0
    r = fh.simulate(fh.Loop(VEHICLE, _FPI_25, reference=20.0), T, Ts)
    plant = control.c2d(control.ss(control.tf([4.39], [1.0, 0.1746])), Ts)
    cl = control.feedback(_FPI_25.to_control("ss") * plant)
    tk = Ts * np.arange(round(T / Ts))
    ref = np.asarray(control.forced_response(cl, tk, np.full(tk.size, 20.0)).outputs)
    np.testing.assert_allclose(r.y[np.searchsorted(r.t, tk)], ref, rtol=0, atol=1e-11)
