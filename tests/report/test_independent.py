"""The report's numbers recomputed here from the public API, with no code shared with ``report/``.

Catches a report value replaced by the printed one, a widened tolerance, or a status that does not
follow the rule (half a unit of the printed digit + the stated uncertainty).
"""

from __future__ import annotations

import math
from decimal import Decimal

import numpy as np
import pytest

import frachybrid as fh

from .conftest import finding as _finding


def _half_unit(text: str) -> float:
    """Half a unit of the last printed digit, computed without the report's helper."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


def test_every_status_follows_the_rule(doc):
    for ex in doc["examples"]:
        for f in ex["findings"]:
            if not isinstance(f["paper"], str):
                continue
            diff = abs(float(f["computed"]) - float(Decimal(f["paper"])))
            allowed = _half_unit(f["paper"]) + f["uncertainty"]
            if f["status"] == "match":
                assert diff <= allowed + 1e-12, f
            else:
                assert diff > allowed, f
                assert f["reason"], f
            if f["status"] == "close":
                # nothing looser than 2 % may be called close
                assert f["rel_tolerance"] <= 0.02
                assert diff <= f["rel_tolerance"] * abs(float(f["paper"])), f
            # the uncertainty must be a numerical one, far below the printed value
            assert f["uncertainty"] <= 0.05 * max(abs(float(f["paper"])), 1e-3), f


def test_vehicle_pid_phase_difference_recomputed(doc):
    from numpy.polynomial import polynomial as P

    # c_i = den K den G_i + num K num G_i for K = (0.223 s^2 + 0.1 s + 0.11)/s, G_i = b/(s + a)
    w = np.geomspace(1e-4, 1e3, 400_000)
    phases = []
    for b, a in ((4.39, 0.1746), (4.45, 0.445)):
        c = P.polyadd(P.polymul([0, 1], [a, 1]), b * np.array([0.11, 0.1, 0.223]))
        phases.append(np.unwrap(np.angle(P.polyval(1j * w, c))))
    ours = float(np.degrees(np.max(np.abs(phases[0] - phases[1]))))
    f = _finding(doc, "vehicle.PID.max_phase_difference")
    assert f["computed"] == pytest.approx(ours, abs=1e-4)
    assert f["paper"] == "10.57"
    assert f["status"] == "close"  # 10.583 is not within 0.005 of 10.57


def test_servo_base_margins_recomputed(doc):
    import control

    P = control.tf([0.93], [0.61, 1])
    for name, K in (
        ("PI", control.tf([1.6, 18.5], [1, 0])),
        ("PID", control.tf([0.152, 1.528, 23.16], [1, 0])),
    ):
        _, pm, _, wc = control.margin(K * P)
        assert _finding(doc, f"servo.{name}.pm")["computed"] == pytest.approx(pm, abs=1e-3)
        assert _finding(doc, f"servo.{name}.crossover")["computed"] == pytest.approx(wc, rel=1e-4)
        assert _finding(doc, f"servo.{name}.pm")["status"] == "differs"  # about 41°, not 45°


def test_microactuator_pi_row_recomputed(doc):
    import control

    # the PI loop is linear: python-control's exact step response of the closed loop
    kp, ti = 0.08, 8 / 3 * 1e-4
    L = control.tf([kp * ti, kp], [ti, 0]) * control.tf([3e6], [1, 1810, 1e6])
    T = control.feedback(L, 1)
    t = np.linspace(0, 0.02, 200_001)
    y = control.step_response(T, t).outputs
    u = control.step_response(
        control.feedback(control.tf([kp * ti, kp], [ti, 0]), control.tf([3e6], [1, 1810, 1e6])), t
    ).outputs
    f = _finding(doc, "microactuator.PI.overshoot")
    assert f["computed"] == pytest.approx(100 * (np.max(y) - 1), abs=2e-3)
    assert f["status"] == "match"
    assert _finding(doc, "microactuator.PI.max_u")["computed"] == pytest.approx(np.max(np.abs(u)), abs=2e-5)
    ise = float(np.sum(0.5 * ((1 - y[1:]) ** 2 + (1 - y[:-1]) ** 2) * np.diff(t)))
    assert _finding(doc, "microactuator.PI.ise")["computed"] == pytest.approx(ise, rel=1e-3)


def test_periodic_overshoot_is_not_called_a_match(doc):
    f = _finding(doc, "microactuator.General reset (periodic).overshoot")
    assert f["status"] == "differs"  # 2.77 % against 3.2 %: 13 % apart
    assert float(f["computed"]) == pytest.approx(2.77, abs=0.01)


def test_zheng_limit_is_the_simulated_value(doc):
    f = _finding(doc, "microactuator.zheng_u_limit")
    r = fh.simulate(
        fh.Loop(
            "3e6/(s^2+1810*s+1e6)", fh.paper.zheng_reset(0.08, 8 / 3 * 1e-4, (-2.8e-4, -6.8e-7), 0.0014, 1e-3)
        ),
        0.1,
        1e-6,
    )
    k = int(np.nonzero(r.t == r.reset_times[-1])[0][-1])  # the sample just after the last reset
    assert f["computed"] == pytest.approx(float(r.u[k]), abs=1e-9)
    assert not math.isclose(f["computed"], 0.336, abs_tol=1e-4)


def test_servo_retuning_boundary_is_computed(doc):
    f = _finding(doc, "servo.retuning_boundary")
    # independent: the FPI K_p + K_i/s^a meeting |K P(j5.5)| = 1 and PM 45° exactly, K_p(a) changes sign at f
    w = 5.5
    Pj = 0.93 / (0.61j * w + 1)
    target = np.exp(1j * np.radians(45 - 180)) / Pj

    def kp(a):
        b = (1j * w) ** -a
        ki = target.imag / b.imag
        return target.real - ki * b.real

    a0 = float(f["computed"])
    assert kp(a0 - 1e-3) * kp(a0 + 1e-3) < 0
    assert kp(0.65) < 0 < kp(0.70)
