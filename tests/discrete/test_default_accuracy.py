"""The default discretisation follows K(jω) within 1 dB and 3° over [1e-4 ω_N, ω_N/4] for every Table I
family (issue 26, defect 5); a requested band is met or warned about; fast sampling keeps the integrator.

The reference is the exact ``K(jω)`` evaluated here from the family's own formula, not from the
controller's transfer function object.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.discrete.controller import BAND_TOLERANCE
from frachybrid.frequency.peaks import _corners

FAMILIES = ("pid", "fpi", "fpd", "npid", "fpid")


def _exact(family: str, p: dict[str, float], w: np.ndarray) -> np.ndarray:
    s = 1j * w
    if family == "pid":
        return p["kp"] + p["ki"] / s + p["kd"] * s
    if family == "fpi":
        return p["kp"] + p["ki"] / s ** p["lam"]
    if family == "fpd":
        return p["kp"] + p["kd"] * s ** p["mu"]
    if family == "npid":
        return p["kp"] + p["ki"] / s + p["kd"] * s / (1 + s / p["n"])
    return p["kp"] + p["ki"] / s ** p["lam"] + p["kd"] * s ** p["mu"]


def _terms(family: str, p: dict[str, float], w: np.ndarray) -> np.ndarray:
    """Σ |term|: how much the terms can cancel (the conditioning of the relative error)."""
    s = 1j * w
    t = [abs(p["kp"]) * np.ones_like(w)]
    if "ki" in p:
        t.append(np.abs(p["ki"] / s ** p.get("lam", 1.0)))
    if "kd" in p:
        d = p["kd"] * s ** p.get("mu", 1.0)
        t.append(np.abs(d / (1 + s / p["n"]) if family == "npid" else d))
    return np.sum(t, axis=0)


def _random_controller(rng: np.random.Generator) -> tuple[str, dict[str, float]]:
    family = FAMILIES[int(rng.integers(0, 5))]
    kp, ki, kd = (float(x) for x in 10 ** rng.uniform(-2, 2, 3))
    lam, mu = (float(x) for x in rng.uniform(0.05, 1.95, 2))
    n = float(10 ** rng.uniform(0, 3))
    params = {
        "pid": {"kp": kp, "ki": ki, "kd": kd},
        "fpi": {"kp": kp, "ki": ki, "lam": lam},
        "fpd": {"kp": kp, "kd": kd, "mu": mu},
        "npid": {"kp": kp, "ki": ki, "kd": kd, "n": n},
        "fpid": {"kp": kp, "ki": ki, "kd": kd, "lam": lam, "mu": mu},
    }[family]
    return family, params


CASES = []
_rng = np.random.default_rng(26)
while len(CASES) < 300:
    fam, par = _random_controller(_rng)
    Ts = float(10 ** _rng.uniform(-6, 0))
    K = getattr(fh, fam)(*par.values())
    wn = math.pi / Ts
    w = np.geomspace(wn * 1e-4, wn / 4, 400)
    # the stated condition: corners at or below ω_N/10 and terms that do not cancel by more than 3x
    if _corners(K)[1] > wn / 10 or np.max(_terms(fam, par, w) / np.abs(_exact(fam, par, w))) > 3:
        continue
    CASES.append((fam, par, Ts))


@pytest.mark.parametrize(("family", "params", "Ts"), CASES)
def test_default_follows_every_family_within_1_db_and_3_deg(family, params, Ts):
    K = getattr(fh, family)(*params.values())
    Kd = fh.discretize(K, Ts)
    assert Kd.method.name == "oustaloup-tustin"
    wn = math.pi / Ts
    w = np.geomspace(wn * 1e-4, wn / 4, 600)
    ratio = Kd.freqresp(w) / _exact(family, params, w)
    assert np.max(np.abs(20 * np.log10(np.abs(ratio)))) <= 1.0
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) <= 3.0


def test_every_family_is_exercised():
    assert {c[0] for c in CASES} == set(FAMILIES)


@pytest.mark.parametrize(
    ("K", "Ts"),
    [
        (fh.fpi(0.15, 0.07, 0.71), 0.01),  # the vehicle's FPI
        (fh.pid(0.1, 0.11, 0.223), 0.01),  # the vehicle's PID
        (fh.pid(1.6, 18.5), 1e-3),  # the servo PI
        (fh.pid(1.528, 23.16, 0.152), 1e-3),  # the servo PID
        (fh.fpi(0.067, 13.4, 0.75), 1e-3),  # the servo FPI
        (fh.pid(0.08, 300.0), 1e-5),  # the micro-actuator PI
    ],
)
def test_the_papers_controllers(K, Ts):
    rep = fh.discretize(K, Ts).error_report()
    assert rep.gain_db <= 1.0
    assert rep.phase_deg <= 3.0


def test_the_issue_case_tustin_cfe_is_off_at_low_frequency():
    """Tustin-CFE is accurate only near Nyquist: at 0.01 rad/s it is ~19 dB / 60° off."""
    K = fh.fpi(0.15, 0.07, 0.71)
    rep = fh.discretize(K, 0.01, "tustin-cfe").error_report((0.01, 0.02))
    assert rep.gain_db > 15
    assert rep.phase_deg > 50


@pytest.mark.parametrize("Ts", [1e-4, 1e-5, 1e-6])
def test_fast_sampling_keeps_the_integrator(Ts):
    """A PID at T = 10 µs lost its integrator (a zero of the pair cancelled its pole in the z domain)."""
    K = fh.pid(1.528, 23.16, 0.152)
    Kd = fh.discretize(K, Ts, "tustin-cfe")
    w = np.array([1e-3, 1e-1, 10.0])
    np.testing.assert_allclose(Kd.freqresp(w), K.freqresp(w), rtol=1e-4)
    assert Kd.sos.shape[0] == 1  # poles at z = 1 and z = -1 in one section
    poles = np.roots(Kd.sos[0, 3:])
    assert np.min(np.abs(poles - 1)) < 1e-12


def test_a_requested_band_places_the_filters_and_is_kept():
    K = fh.fpi(0.15, 0.07, 0.71)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Kd = fh.discretize(K, 0.01, band=(1e-5, 5.0))
    assert Kd.band == (1e-5, 5.0)
    assert Kd.method.band[0] == pytest.approx(1e-7)
    rep = Kd.error_report()
    assert rep.band == (1e-5, 5.0)
    assert rep.gain_db <= BAND_TOLERANCE[0]
    assert rep.phase_deg <= BAND_TOLERANCE[1]


def test_a_band_the_method_cannot_meet_is_warned_with_its_worst_frequency():
    K = fh.fpi(0.15, 0.07, 0.71)
    with pytest.warns(fh.DiscretizationWarning, match=r"worst at 0\.01 rad/s"):
        fh.discretize(K, 0.01, "tustin-cfe", band=(0.01, 1.0))


@pytest.mark.parametrize(
    ("band", "message"),
    [((1.0, 0.5), "omega_low < omega_high"), ((1.0, 400.0), "Nyquist"), ((0.0, 1.0), "band"), ("x", "band")],
)
def test_bad_bands_are_refused(band, message):
    with pytest.raises(fh.ModelError, match=message):
        fh.discretize(fh.fpi(1, 1, 0.5), 0.01, band=band)


def test_export_prints_the_achieved_error_over_the_band(tmp_path):
    import json
    import subprocess
    import sys

    f = tmp_path / "s.toml"
    f.write_text(
        'name = "s"\n[plant]\nmodel = "1/(s+1)"\n'
        '[controller]\nkind = "fpi"\nkp = 0.15\nki = 0.07\nlam = 0.71\n'
        "[discrete]\nTs = 0.01\nband = [0.001, 10.0]\n",
        encoding="utf-8",
    )
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "export", str(f), "--c", str(tmp_path / "c"), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    (rep,) = doc["error_report"]
    assert rep["band"] == [0.001, 10.0]
    assert rep["gain_db"] <= 1.0
    assert rep["phase_deg"] <= 3.0
    p = subprocess.run(
        [sys.executable, "-m", "frachybrid", "export", str(f), "--c", str(tmp_path / "c")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert "against the exact K(jω): on [0.001, 10] rad/s: gain error" in p.stdout
