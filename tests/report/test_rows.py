"""Every report row with a status (match, close, differs) recomputed here, with no code shared with
``frachybrid.report`` (issue 26: replacing a row by its printed value, or widening its uncertainty,
must fail a test).

Integer-order loops are recomputed by an event-driven simulation written here on
``scipy.integrate.solve_ivp`` (zero-crossing events located by the integrator, resets applied between
segments); frequency-domain rows by closed forms and root finding on hand-written ``L(jω)``;
fractional loops through the public API at a different ``dt`` than the report's, with the
periodicity and trend checks written here.  The statuses themselves follow from the rule, which
``test_independent.py::test_every_status_follows_the_rule`` checks for every row.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

import frachybrid as fh

from .conftest import finding


def _keys_with_status(doc):
    return [f["key"] for ex in doc["examples"] for f in ex["findings"] if f["status"] != "computed"]


# ----------------------------------------------------------------------------- a reset-loop simulator
# PZT micro-actuator P = b/(s² + a2 s + a1); reset PI x' = e, u = kp e + (kp/τi) x (+ K_ff r)
A1, A2, B = 1e6, 1810.0, 3e6
KP, TI = 0.08, 8 / 3 * 1e-4
CR = KP / TI
K_FF = 1 / 3
ZHENG_E, ZHENG_G = (-2.8e-4, -6.8e-7), 0.0014


def _pzt_rhs(kp: float, cr: float, ff: float) -> Callable:
    def f(t, z):
        y, yd, x, _ = z
        e = 1.0 - y
        u = kp * e + cr * x + ff
        return [yd, -A1 * y - A2 * yd + B * u, e, e * e]

    return f


def _simulate_pzt(strategy: str, t_final: float) -> dict:
    """One Table II strategy, event by event: returns dense samples of t, y, u and the reset log."""
    ff = K_FF if strategy == "PCI+Feedforward" else 0.0
    f = _pzt_rhs(KP, CR, ff)
    periodic = strategy in ("Zheng et al.", "General reset (periodic)")
    z = np.zeros(4)
    t0 = 0.0
    direction = 0.0
    ts, ys, us, resets = [], [], [], []

    def reset(t, z):
        y, yd, x, q = z
        e = 1.0 - y
        if strategy in ("PCI", "PCI+Feedforward"):
            x = 0.0
        elif strategy == "General reset":
            x = K_FF / CR
        elif strategy == "General reset (periodic)":
            x = (K_FF - KP * e) / CR
        elif strategy == "Zheng et al.":
            x = ZHENG_E[0] * y + ZHENG_E[1] * yd + ZHENG_G
        return np.array([y, yd, x, q])

    while t0 < t_final - 1e-15:
        if periodic:
            t1 = min(t_final, (math.floor(t0 / 1e-3 + 1e-9) + 1) * 1e-3)
            sol = solve_ivp(f, (t0, t1), z, method="DOP853", rtol=1e-12, atol=1e-15, dense_output=True)
            t_end, z_end, hit = t1, sol.y[:, -1], t1 < t_final - 1e-15
        elif strategy == "PI":
            sol = solve_ivp(f, (t0, t_final), z, method="DOP853", rtol=1e-12, atol=1e-15, dense_output=True)
            t_end, z_end, hit = t_final, sol.y[:, -1], False
        else:

            def ev(t, z):
                return 1.0 - z[0]

            ev.terminal = True
            ev.direction = direction
            sol = solve_ivp(
                f, (t0, t_final), z, method="DOP853", rtol=1e-12, atol=1e-15, dense_output=True, events=ev
            )
            hit = sol.t_events[0].size > 0
            t_end = float(sol.t_events[0][0]) if hit else t_final
            z_end = sol.y_events[0][0] if hit else sol.y[:, -1]
        tt = np.linspace(t0, t_end, max(2000, int(4e6 * (t_end - t0))))
        zz = sol.sol(tt)
        ts.append(tt)
        ys.append(zz[0])
        us.append(KP * (1 - zz[0]) + CR * zz[2] + ff)
        if hit:
            z_new = reset(t_end, z_end)
            resets.append((t_end, z_end.copy(), z_new.copy()))
            # e' = -y' is continuous here: e moves on into the other side, and the next crossing comes
            # back, in the direction of y'
            if not periodic:
                direction = 1.0 if z_end[1] > 0 else -1.0
            z = z_new
        else:
            z = z_end
        t0 = t_end
    t = np.concatenate(ts)
    return {"t": t, "y": np.concatenate(ys), "u": np.concatenate(us), "ise": float(z[3]), "resets": resets}


@pytest.fixture(scope="module")
def pzt():
    names = ("PCI", "PI", "PCI+Feedforward", "General reset", "Zheng et al.", "General reset (periodic)")
    return {n: _simulate_pzt(n, 0.02) for n in names}


def _first_reach(t, y, level=1.0 - 1e-9):
    k = int(np.nonzero(y >= level)[0][0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


STRATEGIES = ("PCI", "PI", "PCI+Feedforward", "General reset", "Zheng et al.", "General reset (periodic)")


def _check(f: dict, exact: float, tol: float) -> None:
    """The row's value is the exact one, and its stated uncertainty is an honest numerical one: at most
    100 times its actual error (or 1e-6 of the value), so that a widened uncertainty cannot turn a
    'close' into a 'match'."""
    err = abs(f["computed"] - exact)
    assert err <= tol, (f["key"], f["computed"], exact)
    assert f["uncertainty"] <= max(100 * err, 1e-6 * max(1.0, abs(exact))), f


@pytest.mark.parametrize("name", STRATEGIES)
def test_table_ii_rows(doc, pzt, name):
    s = pzt[name]
    _check(finding(doc, f"microactuator.{name}.max_u"), float(np.max(np.abs(s["u"]))), 2e-6)
    _check(finding(doc, f"microactuator.{name}.overshoot"), max(0.0, 100 * (float(np.max(s["y"])) - 1)), 2e-4)
    _check(finding(doc, f"microactuator.{name}.ts"), 1e3 * _first_reach(s["t"], s["y"]), 2e-5)
    _check(finding(doc, f"microactuator.{name}.ise"), s["ise"], 1e-5 * s["ise"])


def test_pci_max_deviation_and_limit_cycle_rows(doc):
    s = _simulate_pzt("PCI", 0.1)
    reach = _first_reach(s["t"], s["y"])
    after = s["t"] >= reach
    100 * float(np.max(np.abs(s["y"][after] - 1)))
    short = _simulate_pzt("PCI", 0.02)
    dev20 = 100 * float(np.max(np.abs(short["y"][short["t"] >= _first_reach(short["t"], short["y"])] - 1)))
    assert finding(doc, "microactuator.PCI.max_deviation")["computed"] == pytest.approx(dev20, abs=2e-4)
    assert finding(doc, "microactuator.PCI.overshoot_100ms")["computed"] == pytest.approx(
        100 * (float(np.max(s["y"])) - 1), abs=2e-4
    )
    # a limit cycle: the post-reset states repeat (two resets per period here)
    post = np.array([z for _, _, z in s["resets"]])
    times = np.array([t for t, _, _ in s["resets"]])
    periodic = any(
        np.allclose(post[-1][:3], post[-1 - k][:3], rtol=1e-6, atol=1e-9)
        and abs(np.diff(times)[-1] - np.diff(times)[-1 - k]) < 1e-9
        for k in (1, 2)
    )
    assert finding(doc, "microactuator.PCI.limit_cycle")["computed"] is periodic is True


def test_zheng_u_limit_row(doc):
    s = _simulate_pzt("Zheng et al.", 0.1)
    _t_last, _, z_new = s["resets"][-1]
    u_after = KP * (1 - z_new[0]) + CR * z_new[2]
    assert finding(doc, "microactuator.zheng_u_limit")["computed"] == pytest.approx(u_after, abs=1e-6)


@pytest.mark.parametrize("memory", ["restart", "keep"])
def test_general_reset_alpha_trend_rows(doc, memory):
    """Higher α: less overshoot, slower; recomputed at dt = 2 µs (the report's fast run uses 1 µs)."""
    mps, tss = [], []
    for a in (0.8, 0.9, 1.0, 1.1, 1.2):
        C = fh.ResetController(0.0, 1.0, CR, KP, a, fh.ZeroCrossing(), fh.ToValue(K_FF, 1, CR))
        r = fh.simulate(fh.Loop("3e6/(s^2+1810*s+1e6)", C), 0.02, 2e-6, memory=memory)
        mps.append(100 * (float(np.max(r.y)) - 1))
        tss.append(_first_reach(r.t, r.y))
    trend = all(b < a for a, b in itertools.pairwise(mps)) and all(b > a for a, b in itertools.pairwise(tss))
    key = "microactuator.claim.alpha_trend" + ("" if memory == "restart" else "_keep")
    assert finding(doc, key)["computed"] is trend


# ----------------------------------------------------------------------------- vehicle (frequency domain)
G_VEH = ((4.39, 0.1746), (4.45, 0.445))


def _fpi(w, kp=0.15, ki=0.07, lam=0.71):
    return kp + ki / (1j * w) ** lam


def _pid(w, kp=0.1, ki=0.11, kd=0.223):
    return kp + ki / (1j * w) + kd * 1j * w


def _margins(L: Callable[[np.ndarray], np.ndarray]) -> tuple[float, float]:
    """The crossover and the phase margin ((arg L mod 360) - 180) of a loop with one crossover
    (``L`` evaluated on arrays of ω)."""
    w = np.geomspace(1e-3, 1e3, 20001)
    m = np.abs(L(w))
    k = int(np.nonzero(np.diff(np.sign(m - 1)))[0][0])
    wc = brentq(lambda x: abs(L(np.array([x]))[0]) - 1, w[k], w[k + 1], xtol=1e-15, rtol=1e-15)
    return wc, float(np.remainder(math.degrees(np.angle(L(np.array([wc]))[0])), 360) - 180)


@pytest.mark.parametrize("name", ["FPI", "PID"])
def test_vehicle_printed_controllers_on_g1(doc, name):
    b, a = G_VEH[0]
    K = _fpi if name == "FPI" else _pid
    wc, pm = _margins(lambda w: K(w) * b / (1j * w + a))
    assert finding(doc, f"vehicle.{name}.crossover_G1")["computed"] == pytest.approx(wc, rel=1e-10)
    assert finding(doc, f"vehicle.{name}.pm_G1")["computed"] == pytest.approx(pm, abs=1e-8)
    assert finding(doc, f"vehicle.{name}.crossover_G1")["paper"] == "0.8"
    assert finding(doc, f"vehicle.{name}.pm_G1")["paper"] == "80"


def test_vehicle_forced_gains(doc):
    b, a = G_VEH[0]
    w = 0.8
    target = np.exp(1j * math.radians(80 - 180)) / (b / (1j * w + a))
    assert finding(doc, "vehicle.PID.kp_forced")["computed"] == pytest.approx(target.real, rel=1e-12)
    q = (1j * w) ** -0.71
    ki = target.imag / q.imag
    assert finding(doc, "vehicle.FPI.ki_forced")["computed"] == pytest.approx(ki, rel=1e-12)
    assert finding(doc, "vehicle.FPI.kp_forced")["computed"] == pytest.approx(
        target.real - ki * q.real, rel=1e-12
    )


def _char(name: str, w: np.ndarray, b: float, a: float) -> np.ndarray:
    """c_i(jω) = den K den G_i + num K num G_i, written out for each printed controller."""
    s = 1j * w
    if name == "FPI":
        return s**0.71 * (s + a) + b * (0.15 * s**0.71 + 0.07)
    return s * (s + a) + b * (0.223 * s**2 + 0.1 * s + 0.11)


@pytest.mark.parametrize("name", ["FPI", "PID"])
def test_vehicle_phase_difference_and_quadratic_stability(doc, name):
    w = np.geomspace(1e-6, 1e4, 400_001)
    ph = [np.unwrap(np.angle(_char(name, w, b, a))) for b, a in G_VEH]
    d = np.abs(ph[0] - ph[1])
    k = int(np.argmax(d))

    def neg(x):
        v = [_char(name, np.array([math.exp(x)]), b, a)[0] for b, a in G_VEH]
        return -abs(
            ph[0][k]
            + np.angle(v[0] / np.exp(1j * ph[0][k]))
            - ph[1][k]
            - np.angle(v[1] / np.exp(1j * ph[1][k]))
        )

    r = minimize_scalar(
        neg, bounds=(math.log(w[k - 1]), math.log(w[k + 1])), method="bounded", options={"xatol": 1e-12}
    )
    sup = math.degrees(max(float(d[k]), -float(r.fun)))
    f = finding(doc, f"vehicle.{name}.max_phase_difference")
    assert f["computed"] == pytest.approx(sup, abs=1e-6)
    # each closed loop stable: the argument principle on c_i, counted here (Z = q_n/2 - Δarg/π)
    qn = 1.71 if name == "FPI" else 2.0
    stable = []
    for phase in ph:
        start = 0.0  # c_i(0) = b ki > 0
        delta = phase[-1] + ((qn * math.pi / 2 - phase[-1] + math.pi) % (2 * math.pi) - math.pi) - start
        stable.append(round(qn / 2 - delta / math.pi) == 0)
    assert finding(doc, f"vehicle.{name}.quadratically_stable")["computed"] is (all(stable) and sup < 90)


def test_vehicle_pid_overshoots_more(doc):
    """Throttle only, 20 km/h steps at 5 s: the PID (rolled off by 1/(1 + s/10), the Loop's
    derivative_filter) by python-control, the FPI through fh.step of its closed loop (a solver the
    report does not use here)."""
    import control

    b, a = G_VEH[0]
    nf = 10.0
    s = control.tf("s")
    K = (0.1 + 0.11 / s + 0.223 * s) / (1 + s / nf)
    T = control.feedback(K * control.tf([b], [1, a]), 1)
    t = np.linspace(0, 60, 60001)
    y = control.step_response(T, t).outputs
    pid_ns = 100 * (float(np.max(y)) - 1)
    G1 = fh.tf(f"{b}/(s+{a})")
    r = fh.step((fh.fpi(0.15, 0.07, 0.71) * G1).feedback(), 60.0, 1e-3)
    fpi_ns = 100 * (float(np.max(r.y)) - 1)
    assert finding(doc, "vehicle.throttle_only.PID.overshoot")["computed"] == pytest.approx(pid_ns, abs=0.05)
    assert finding(doc, "vehicle.throttle_only.FPI.overshoot")["computed"] == pytest.approx(fpi_ns, abs=0.05)
    # the switched manoeuvre through the public API at a finer dt than the report's fast 10 ms
    sw = {}
    for name in ("FPI", "PID"):
        sc = fh.scenario.load(f"vehicle-{name.lower()}")
        kw = fh.scenario.simulate_kwargs(sc.simulation)
        kw["dt"] = 5e-3
        res = fh.simulate(fh.scenario.build_loop(sc), **kw)
        sw[name] = res.metrics(window=(5.0, 65.0 - 1e-9))["overshoot_pct"]
    claim = pid_ns > fpi_ns + 5.0 and sw["PID"] > sw["FPI"]
    assert finding(doc, "vehicle.claim.pid_more_overshoot")["computed"] is claim


def test_vehicle_robustness_by_an_independent_monte_carlo(doc):
    """Our own 80 draws of the four gains and poles (±20 %, numpy's generator, seed 11): the FPI passes
    'quadratically stable and PM ≥ 75° on both' more often than the PID, as the report says."""
    rng = np.random.default_rng(11)
    passes = {"FPI": 0, "PID": 0}
    for _ in range(80):
        g = [(b * rng.uniform(0.8, 1.2), a * rng.uniform(0.8, 1.2)) for b, a in G_VEH]
        for name, K in (("FPI", _fpi), ("PID", _pid)):
            pms = [_margins(lambda w, b=b, a=a, K=K: K(w) * b / (1j * w + a))[1] for b, a in g]
            w = np.geomspace(1e-5, 1e4, 60_001)
            ph = [np.unwrap(np.angle(_char(name, w, b, a))) for b, a in g]
            ok = min(pms) >= 75.0 and float(np.degrees(np.max(np.abs(ph[0] - ph[1])))) < 90
            passes[name] += ok
    assert finding(doc, "vehicle.robustness.fpi_vs_pid")["computed"] is (passes["FPI"] > passes["PID"])


# ----------------------------------------------------------------------------- servo
SERVO = (0.93, 0.61)  # P = 0.93/(0.61 s + 1)


def _servo(w):
    return SERVO[0] / (SERVO[1] * 1j * w + 1)


@pytest.mark.parametrize(
    ("name", "K"),
    [
        ("PI", lambda w: 1.6 + 18.5 / (1j * w)),
        ("PID", lambda w: 1.528 + 23.16 / (1j * w) + 0.152 * 1j * w),
        ("FPI", lambda w: 0.067 + 13.4 / (1j * w) ** 0.75),
    ],
)
def test_servo_base_margins(doc, name, K):
    wc, pm = _margins(lambda w: K(w) * _servo(w))
    assert finding(doc, f"servo.{name}.crossover")["computed"] == pytest.approx(wc, rel=1e-10)
    assert finding(doc, f"servo.{name}.pm")["computed"] == pytest.approx(pm, abs=1e-8)


def _servo_reset(kp: float, ki: float, t_final: float, kd: float = 0.0, nf: float = 500.0) -> dict:
    """PCI (kd = 0) or PCID (a filtered derivative in parallel) on the servo, event by event: x' = e,
    reset x := 0 at each zero crossing of e; the derivative filter state is never reset."""
    k_plant, tau = SERVO

    def f(t, z):
        y, x, d = z
        e = 1.0 - y
        # derivative kd s/(1 + s/nf) on e: output kd nf (e - d), with d' = nf (e - d)
        u = kp * e + ki * x + kd * nf * (e - d)
        return [(k_plant * u - y) / tau, e, nf * (e - d)]

    z, t0, direction, resets, ts, ys = np.zeros(3), 0.0, 0.0, [], [], []
    while t0 < t_final - 1e-12:

        def ev(t, z):
            return 1.0 - z[0]

        ev.terminal, ev.direction = True, direction
        sol = solve_ivp(
            f, (t0, t_final), z, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True, events=ev
        )
        hit = sol.t_events[0].size > 0
        t1 = float(sol.t_events[0][0]) if hit else t_final
        tt = np.linspace(t0, t1, max(200, int(2000 * (t1 - t0))))
        ts.append(tt)
        ys.append(sol.sol(tt)[0])
        if not hit:
            break
        z = sol.y_events[0][0].copy()
        z[1] = 0.0
        # e moves away from zero with the sign of -y' just after the reset; the next crossing comes back
        direction = 1.0 if f(t1, z)[0] > 0 else -1.0
        resets.append((t1, z.copy()))
        t0 = t1
    return {"t": np.concatenate(ts), "y": np.concatenate(ys), "resets": resets}


def _periodic(resets, tol=1e-6) -> bool:
    if len(resets) < 5:
        return False
    times = np.array([t for t, _ in resets])
    post = np.array([z for _, z in resets])
    d = np.diff(times)
    for k in (1, 2):
        if np.allclose(post[-1], post[-1 - k], rtol=tol, atol=1e-9) and abs(d[-1] - d[-1 - k]) < tol * d[-1]:
            return True
    return False


def test_servo_integer_reset_loops(doc):
    pci = _servo_reset(1.6, 18.5, 8.0)
    pcid = _servo_reset(1.528, 23.16, 8.0, kd=0.152)
    assert finding(doc, "servo.PCI.limit_cycle")["computed"] is _periodic(pci["resets"]) is True
    assert finding(doc, "servo.PCID.limit_cycle")["computed"] is _periodic(pcid["resets"]) is True
    # overshoot reduced: the base loops by python-control, the resets from the runs above
    import control

    s = control.tf("s")
    P = control.tf([SERVO[0]], [SERVO[1], 1])
    t = np.linspace(0, 8, 80001)
    base = {
        "PI": 1.6 + 18.5 / s,
        "PID": (1.528 + 23.16 / s + 0.152 * s) / (1 + s / 500.0),  # the Loop's roll-off
    }
    mp = {
        n: 100 * (float(np.max(control.step_response(control.feedback(K * P, 1), t).outputs)) - 1)
        for n, K in base.items()
    }
    fpi = fh.step((fh.fpi(0.067, 13.4, 0.75) * fh.tf("0.93/(0.61*s+1)")).feedback(), 8.0, 1e-3)
    mp["FPI"] = 100 * (float(np.max(fpi.y)) - 1)
    fpci = fh.simulate(fh.Loop("0.93/(0.61*s+1)", fh.reset_pi(0.067, 0.067 / 13.4, 0.75)), 8.0, 5e-4)
    mp_reset = {
        "PCI": max(0.0, 100 * (float(np.max(pci["y"])) - 1)),
        "PCID": max(0.0, 100 * (float(np.max(pcid["y"])) - 1)),
        "FPCI": max(0.0, 100 * (float(np.max(fpci.y)) - 1)),
    }
    reduced = mp_reset["PCI"] < mp["PI"] and mp_reset["PCID"] < mp["PID"] and mp_reset["FPCI"] < mp["FPI"]
    assert finding(doc, "servo.claim.overshoot_reduced")["computed"] is reduced


def _fpci_run(alpha: float, memory: str = "restart") -> fh.SimulationResult:
    return fh.simulate(
        fh.Loop("0.93/(0.61*s+1)", fh.reset_pi(0.067, 0.067 / 13.4, alpha)), 8.0, 5e-4, memory=memory
    )


def _sim_periodic(r: fh.SimulationResult) -> bool:
    """Post-reset states and intervals that repeat over the last resets, the resets going on."""
    resets = [(ev.time, ev.state_after) for ev in r.events if ev.kind == "reset"]
    if len(resets) < 5 or r.t[-1] - resets[-1][0] > 2 * (resets[-1][0] - resets[-2][0]):
        return False
    return _periodic(resets, tol=1e-4)


def test_servo_fpci_alpha_rows(doc):
    alphas = np.round(np.arange(0.5, 1.0001, 0.05), 2)
    runs = {float(a): _fpci_run(float(a)) for a in alphas}
    cycles = {a: _sim_periodic(r) for a, r in runs.items()}
    rises = []
    for r in runs.values():
        y = r.y
        t10 = r.t[np.nonzero(y >= 0.1)[0][0]]
        t90 = r.t[np.nonzero(y >= 0.9)[0][0]]
        rises.append(t90 - t10)
    faster = all(b <= a + 1e-9 for a, b in itertools.pairwise(rises))
    assert finding(doc, "servo.claim.higher_alpha_faster")["computed"] is faster
    lcs = [cycles[float(a)] for a in alphas]
    monotone = all((not b) or a for a, b in zip(lcs[1:], lcs[:-1], strict=True))
    assert finding(doc, "servo.claim.lower_alpha_fewer_cycles")["computed"] is monotone
    assert finding(doc, "servo.FPCI.limit_cycle")["computed"] is cycles[0.75]
    keep = _fpci_run(0.75, "keep")
    stopped = bool(keep.reset_times.size < 3 and keep.t[-1] - keep.reset_times[-1] > 4.0)
    assert finding(doc, "servo.FPCI.limit_cycle_keep")["computed"] is stopped


@functools.lru_cache(maxsize=64)
def _ci_alpha_gain(alpha: float, memory: str) -> complex:
    """N(ω) ω^α of the CI^α, written out here: keep by its closed form, restart by quadrature of the
    Riemann-Liouville integral of sin over a half period (the steady state restarts at each crossing)."""
    from scipy.integrate import quad

    if memory == "keep":
        phi = alpha * math.pi / 2
        return 4 / math.pi * math.sin(phi) + complex(math.cos(phi), -math.sin(phi))

    def X(tau):  # I^α[sin](τ) from 0
        inner = quad(lambda s: (tau - s) ** (alpha - 1) * math.sin(s), 0, tau, limit=200)[0]
        return inner / math.gamma(alpha)

    re = quad(lambda tau: X(tau) * math.cos(tau), 0, math.pi, limit=200)[0]
    im = quad(lambda tau: -X(tau) * math.sin(tau), 0, math.pi, limit=200)[0]
    return 2j / math.pi * complex(re, im)


def _ci_alpha_df(alpha: float, w, memory: str):
    return _ci_alpha_gain(alpha, memory) * np.asarray(w, dtype=float) ** -alpha


def _df_margins(p_reset: float, alpha: float, memory: str) -> tuple[float, float]:
    kp, ti = 1.6, 1.6 / 18.5

    def N(w):
        return kp * (
            1 + (1 - p_reset) / (ti * (1j * w) ** alpha) + p_reset / ti * _ci_alpha_df(alpha, w, memory)
        )

    return _margins(lambda w: N(w) * _servo(w))


@pytest.mark.parametrize("memory", ["restart", "keep"])
def test_servo_df_claims(doc, memory):
    g = {(p, a): _df_margins(p, a, memory) for p in (0.25, 0.5, 0.75) for a in (0.5, 0.75, 1.0)}
    beats = all(g[(0.5, a)][1] > g[(0.5, 1.0)][1] and g[(0.5, a)][0] > g[(0.5, 1.0)][0] for a in (0.5, 0.75))
    pairs = ((0.25, 0.5), (0.5, 0.75))
    lower = all(
        g[(p1, a)][1] > g[(p2, a)][1] and g[(p1, a)][0] > g[(p2, a)][0]
        for a in (0.5, 0.75, 1.0)
        for p1, p2 in pairs
    )
    suffix = "" if memory == "restart" else "_keep"
    assert finding(doc, "servo.claim.df_pialpha_beats_pici" + suffix)["computed"] is beats
    assert finding(doc, "servo.claim.df_lower_preset_higher" + suffix)["computed"] is lower


def test_keep_df_of_ci_alpha_is_simulated_to_1e_minus_4():
    """The README's claim: the simulated keep-memory CI^α DF agrees with its closed form to 1e-4."""
    for alpha in (0.2, 0.8, 1.5, 1.8):
        num = fh.describing_function(fh.clegg(1.0, alpha), [1.0], method="numerical", memory="keep")[0]
        assert abs(num / _ci_alpha_gain(alpha, "keep") - 1) <= 1e-4


def test_every_uncertainty_says_how_it_was_derived(doc):
    """A number compared with a printed one carries its uncertainty and its derivation; a frequency-
    domain or closed-form value is exact to far below any printed digit."""
    for ex in doc["examples"]:
        for f in ex["findings"]:
            if f["status"] == "computed" or isinstance(f["computed"], bool):
                continue
            assert f["uncertainty_from"], f
            if "dt" not in f["uncertainty_from"]:
                assert f["uncertainty"] <= 1e-6 * max(1.0, abs(f["computed"])), f


def test_every_status_row_is_recomputed_here(doc):
    """The rows this file recomputes, against the report's own list: a new row needs a test."""
    import inspect
    import re

    src = inspect.getsource(inspect.getmodule(test_every_status_row_is_recomputed_here))
    covered = set(re.findall(r'finding\(doc, f?"([^"]+)"', src))
    expanded = set()
    for pattern in covered:
        if "{" not in pattern:
            expanded.add(pattern)
            continue
        regex = "^" + re.sub(r"\\\{[^}]*\\\}", ".+", re.escape(pattern)) + "$"
        expanded |= {k for k in _keys_with_status(doc) if re.match(regex, k)}
    # the suffixed keys built by string concatenation
    expanded |= {
        "microactuator.claim.alpha_trend",
        "microactuator.claim.alpha_trend_keep",
        "servo.claim.df_pialpha_beats_pici",
        "servo.claim.df_pialpha_beats_pici_keep",
        "servo.claim.df_lower_preset_higher",
        "servo.claim.df_lower_preset_higher_keep",
    }
    missing = sorted(set(_keys_with_status(doc)) - expanded)
    assert not missing, missing


def _y_on_grid(r: fh.SimulationResult, t: np.ndarray) -> np.ndarray:
    tu, first = np.unique(r.t, return_index=True)
    return np.interp(t, tu, r.y[first])


def test_memory_equivalence_rows(doc):
    """The chapter's two equivalences recomputed at a finer step than the report's (5e-4 s), with the
    restart and keep solvers on one side and the diffusive modes on the other."""
    t = np.linspace(0.0, 20.0, 4001)
    cases = [fh.clegg(1.0, 0.5), fh.clegg(1.0, 0.75), fh.pi_ci(1.0, 1.0, 0.6, 0.6)]
    erase, dc = [], []
    for C in cases:
        loop = fh.Loop("1/(s+1)", C, reference=np.sin)

        def y(memory, loop=loop):
            return _y_on_grid(fh.simulate(loop, 20.0, 5e-4, memory=memory), t)

        erase.append(float(np.max(np.abs(y(fh.Diffusive("erase")) - y("restart")))))
        dc.append(float(np.max(np.abs(y(fh.Diffusive("dc-jump")) - y("keep")))))
    assert finding(doc, "memory.erase_is_restart")["computed"] is (erase[0] < 1e-5)
    assert erase[2] > 1e-2  # the PI^α state: restart cuts its memory, erase does not
    assert finding(doc, "memory.dc_jump_is_keep")["computed"] is (max(dc) < 1e-4)


def test_memory_hosidf_row(doc):
    """erase ≡ restart and dc-jump ≡ keep for the HOSIDF, recomputed against the CI^α closed forms
    (the chapter compares with the half-period and frequency-domain solves instead)."""
    from frachybrid.reset.describing import cialpha_df

    C = fh.clegg(1.0, 0.5)
    gaps = []
    for rule, memory in (("erase", "restart"), ("dc-jump", "keep")):
        H = fh.hosidf(C, [1.0], [1, 3], memory=fh.Diffusive(rule))[0]
        ref = np.array([cialpha_df([1.0], 0.5, k, memory)[0] for k in (1, 3)])
        gaps.append(float(np.max(np.abs(H - ref)) / abs(ref[0])))
    assert finding(doc, "memory.hosidf_erase_is_restart")["computed"] is (max(gaps) < 1e-6)
