"""Discrete controllers: accuracy claims, forms, streaming, export to scipy/python-control and to C."""

from __future__ import annotations

import math
import shutil
import subprocess
from dataclasses import dataclass

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.discrete import GLDiscretization, OustaloupTustin, discretize

TS = 1e-3
WN = np.pi / TS
ALPHAS = (0.3, 0.5, 0.71, 1.5)


@dataclass(frozen=True)
class Claim:
    """A method's stated accuracy for s^±α (module docstring of frachybrid.discrete.methods)."""

    method: str
    band: tuple[float, float]
    gain_db_per_alpha: float
    phase_deg_per_alpha: float


CLAIMS = [
    Claim("tustin-cfe", (WN / 20, WN / 4), 0.5, 4.2),
    Claim("al-alaoui-cfe", (WN / 20, WN / 4), 0.15, 17.5),
    Claim("oustaloup-tustin", (WN * 1e-4, WN / 4), 0.55, 1.3),
    Claim("gl", (WN * 1e-3, WN / 4), 0.9, 22.6),
]


@pytest.mark.parametrize("claim", CLAIMS, ids=[c.method for c in CLAIMS])
@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("sign", [1, -1], ids=["s^a", "s^-a"])
def test_every_method_meets_its_claim_on_powers(claim, alpha, sign):
    K = fh.tf(f"s^{alpha}") if sign > 0 else fh.tf(f"1/s^{alpha}")
    Kd = discretize(K, TS, claim.method)
    rep = Kd.error_report(band=claim.band)
    assert rep.gain_db <= claim.gain_db_per_alpha * alpha
    assert rep.phase_deg <= claim.phase_deg_per_alpha * alpha
    if Kd.sos is not None:  # stable: every pole inside (or, for exact integrators, on) the unit circle
        poles = np.concatenate([np.roots(s[3:]) for s in Kd.sos])
        assert np.max(np.abs(poles)) <= 1 + 1e-9


def test_oustaloup_tustin_fpi_over_the_loop_band():
    Kd = discretize(fh.fpi(0.15, 0.07, 0.71), 0.01, "oustaloup-tustin")
    rep = Kd.error_report(band=(0.05, 50.0))
    assert rep.gain_db < 0.05
    assert rep.phase_deg < 1.0
    assert Kd.sos.shape == (Kd.sos.shape[0], 6)


def test_error_report_clips_at_the_stated_fraction_of_nyquist():
    Kd = discretize(fh.tf("1/s^0.5"), TS, "tustin-cfe")
    rep = Kd.error_report(band=(1.0, 1e6), fraction=0.25)
    assert rep.band[1] == pytest.approx(WN / 4)
    with pytest.raises(fh.ModelError, match="empty"):
        Kd.error_report(band=(WN, 2 * WN))


@pytest.mark.parametrize("q", [0.3, 0.5, 1.2, 1.5, 1.8])
@pytest.mark.parametrize("L", [1, 10, 500])
def test_gl_memory_bound_is_the_exact_sum_of_the_dropped_taps(q, L):
    """The bound is the largest error an input held at ±M on the dropped lags can make: M T^-q Σ_{j>L} |w_j|.
    The sum is taken here directly over 4e6 taps plus the asymptotic tail j^(-q)/(q |Γ(-q)|)."""
    Ts, M = 1e-3, 2.0
    j = np.arange(1, 4_000_001, dtype=float)
    w = np.cumprod(1.0 - (q + 1.0) / j)  # w_1, w_2, ...
    J = j[-1]
    tail = J**-q / (q * abs(math.gamma(-q)))
    direct = M * Ts**-q * (float(np.sum(np.abs(w[L:]))) + tail)
    assert GLDiscretization(window=L).truncation_bound(q, Ts, M) == pytest.approx(direct, rel=1e-6)
    if 1 < q < 2 and L == 1:  # the case: the old asymptotic bound was 1.77x too small at q = 1.5
        old = M * (L * Ts) ** -q / abs(math.gamma(1 - q))
        assert GLDiscretization(window=L).truncation_bound(q, Ts, M) > old


def test_gl_memory_bound_and_taps():
    m = GLDiscretization(window=500)
    assert m.truncation_bound(-0.5, 1e-3) == math.inf  # no finite bound for integrals
    assert GLDiscretization(window=3).truncation_bound(2.0, 1e-3) == 0.0  # D^2 has three taps
    Kd = discretize(fh.tf("s^0.5"), 1e-3, m)
    assert Kd.form == "taps"
    assert Kd.b.size == 501
    with pytest.raises(fh.ModelError, match="tap filter"):
        Kd.to_sos()


@pytest.mark.parametrize("method", ["tustin-cfe", "oustaloup-tustin", "gl"])
def test_step_stream_and_simulate_agree(method):
    Kd = discretize(fh.fpi(1.0, 2.0, 0.8), 1e-3, method, order=None if method != "gl" else 300)
    e = np.sin(np.arange(400) * 0.05) + 0.3
    u = Kd.simulate(e)
    st = Kd.stream()
    assert np.allclose([st.step(x) for x in e], u, rtol=1e-12, atol=1e-12)
    u0, s1 = Kd.step(e[0])
    assert u0 == pytest.approx(u[0])
    assert not np.shares_memory(s1, Kd.initial_state())
    u32 = Kd.simulate(e, dtype=np.float32)
    assert np.max(np.abs(u32 - u)) <= 1e-4 * np.max(np.abs(u))


def test_sos_and_control_exports_match_the_frequency_response():
    from scipy.signal import sosfilt

    Kd = discretize(fh.fpi(0.067, 13.4, 0.75), 1e-3, "oustaloup-tustin")
    e = np.random.default_rng(0).normal(size=300)
    assert np.allclose(sosfilt(Kd.to_sos(), e), Kd.simulate(e), rtol=1e-12, atol=1e-14)
    w = np.array([0.3, 3.0, 30.0])
    ss = Kd.to_control("ss")
    assert ss.dt == pytest.approx(1e-3)
    got = np.array([complex(ss(np.exp(1j * x * 1e-3))) for x in w])
    assert np.allclose(got, Kd.freqresp(w), rtol=1e-9)
    tf = Kd.to_control()  # expanded polynomials: accurate away from the poles clustered at z = 1
    assert np.allclose(complex(tf(np.exp(1j * 300.0 * 1e-3))), Kd.freqresp([300.0])[0], rtol=1e-4)


def test_bad_inputs():
    with pytest.raises(fh.ModelError, match="unknown discretisation method"):
        discretize(fh.fpi(1, 1, 0.5), 1e-3, "euler")
    with pytest.raises(fh.ModelError, match="Ts"):
        discretize(fh.fpi(1, 1, 0.5), -1.0)
    with pytest.raises(fh.ModelError, match="prewarp"):
        discretize(fh.fpi(1, 1, 0.5), 1e-3, OustaloupTustin(prewarp=5000.0))
    with pytest.raises(fh.ModelError, match="memory must be one of"):
        discretize(fh.clegg(1.0, 0.5), 1e-3, memory="forget")
    with pytest.raises(fh.ModelError, match="C identifier"):
        discretize(fh.fpi(1, 1, 0.5), 1e-3).to_c("9lives")


# ----------------------------------------------------------------------------- reset controllers
def test_sampled_reset_fires_where_the_error_changes_sign():
    Cd = discretize(fh.clegg(1.0, 1.0), 1e-2, "tustin-cfe")
    e = np.array([1.0, 0.5, -0.2, -0.1, 0.0, 0.3, 0.2])
    _, fired = Cd.simulate(e)
    assert fired.tolist() == [2, 5]  # a zero sample does not count as a sign
    rising = discretize(fh.clegg(1.0, 1.0, fh.ZeroCrossing("rising")), 1e-2)
    assert rising.simulate(e)[1].tolist() == [5]


def test_periodic_resets_fire_at_the_nearest_sample():
    C = fh.paper.zheng_reset(0.08, 8 / 3 * 1e-4, (-2.8e-4, -6.8e-7), 0.0014, 1e-3)
    Cd = discretize(C, 3e-4, "tustin-cfe")
    _, fired = Cd.simulate(np.ones(14), np.ones(14), np.zeros((14, 2)))
    assert fired.tolist() == [3, 7, 10, 13]  # 1, 2, 3, 4 ms to the nearest 0.3 ms sample


@pytest.mark.parametrize("memory", ["restart", "keep"])
def test_memory_policies_of_a_fractional_reset_state(memory):
    Cd = discretize(fh.clegg(1.0, 0.6), 1e-3, "oustaloup-tustin", memory=memory)
    e = np.concatenate([np.ones(50), -np.ones(50)])
    u, fired = Cd.simulate(e)
    assert fired.tolist() == [50]
    assert u[50] == pytest.approx(0.0, abs=1e-12)  # reset to zero at the crossing
    if memory == "restart":  # the memory of the positive error is gone: the integral of -1 from zero
        ref, _ = Cd.simulate(-np.ones(50))
        assert np.allclose(u[51:], ref[:49], atol=1e-12)
    else:  # kept: it still feels the first 50 samples, unlike the restarted one
        ref, _ = discretize(fh.clegg(1.0, 0.6), 1e-3, "oustaloup-tustin", memory="restart").simulate(e)
        assert np.max(np.abs(u[51:] - ref[51:])) > 1e-3


# ----------------------------------------------------------------------------- C export
CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (.ci/run installs one)")


def _run_c(ctrl, dtype, tmp_path, lines):
    files = ctrl.to_c("ctl", dtype, tmp_path)
    assert set(files) == {"ctl.h", "ctl.c", "main.c"}
    assert "malloc" not in files["ctl.c"]
    assert "#include <math.h>" not in files["ctl.c"]
    exe = tmp_path / "ctl"
    subprocess.run(
        [CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off",
         "-o", str(exe), str(tmp_path / "main.c"), str(tmp_path / "ctl.c")],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    out = subprocess.run(
        [str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True
    )
    return np.array(out.stdout.split(), dtype=float)


def _lines(*cols):
    return [" ".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]


E = np.sin(2 * np.pi * np.arange(3000) / 700) * np.exp(-np.arange(3000) / 2000) + 0.1


@needs_cc
@pytest.mark.parametrize("dtype", ["double", "float"])
@pytest.mark.parametrize("method", ["tustin-cfe", "oustaloup-tustin", "gl"])
def test_generated_c_matches_linear_simulate(tmp_path, dtype, method):
    Kd = discretize(fh.fpi(0.067, 13.4, 0.75), 1e-3, method, order=200 if method == "gl" else None)
    uc = _run_c(Kd, dtype, tmp_path, _lines(E, np.ones_like(E)))
    u = Kd.simulate(E, dtype=np.float32 if dtype == "float" else np.float64)
    tol = 1e-12 if dtype == "double" else 1e-5
    assert np.max(np.abs(uc - u)) <= tol * np.max(np.abs(u))


RESETS = {
    "PI^0.7+CI^0.7 keep": (lambda: fh.pi_ci(0.08, 8 / 3 * 1e-4, 0.5, alpha=0.7), "keep"),
    "PI^0.7+CI^0.7 restart": (lambda: fh.pi_ci(0.08, 8 / 3 * 1e-4, 0.5, alpha=0.7), "restart"),
    "general reset": (lambda: fh.paper.general_reset(0.08, 8 / 3 * 1e-4, 1 / 3), "restart"),
    "general periodic": (lambda: fh.paper.general_periodic_reset(0.08, 8 / 3 * 1e-4, 1 / 3, 1e-3), "restart"),
    "Zheng state feedback": (
        lambda: fh.paper.zheng_reset(0.08, 8 / 3 * 1e-4, (-2.8e-4, -6.8e-7), 0.0014, 1e-3),
        "restart",
    ),
    "GFORE partial keep": (lambda: fh.fore(500.0, 0.5), "keep"),
    "GSORE restart": (lambda: fh.sore(800.0, 0.5, gamma=0.3), "restart"),
    "PI+CgLp (coupled) restart": (lambda: fh.pi_cglp(1.0, 100.0, 300.0, 3e4, 0.2), "restart"),
    "fractional CgLp (coupled) keep": (lambda: fh.cglp(300.0, 3e4, 0.2, alpha=0.6), "keep"),
    "FORE with a shaping filter": (
        lambda: fh.fore(500.0, 0.2).with_shaping("(s/300+1)/(s/3e4+1)"),
        "restart",
    ),
}


@needs_cc
@pytest.mark.parametrize("dtype", ["double", "float"])
@pytest.mark.parametrize("name", list(RESETS))
def test_generated_c_matches_reset_simulate(tmp_path, dtype, name):
    make, memory = RESETS[name]
    Cd = discretize(make(), 1e-5, "oustaloup-tustin", memory=memory)
    r = np.ones_like(E)
    xp = np.column_stack([np.cos(np.arange(E.size) / 300), np.sin(np.arange(E.size) / 300)])
    uc = _run_c(Cd, dtype, tmp_path, _lines(E, r, xp[:, 0], xp[:, 1]))
    u, fired = Cd.simulate(E, r, xp, dtype=np.float32 if dtype == "float" else np.float64)
    assert fired.size >= 4  # the input sequence includes resets
    tol = 1e-12 if dtype == "double" else 1e-5
    assert np.max(np.abs(uc - u)) <= tol * np.max(np.abs(u))


@pytest.mark.parametrize("method", ["gl", "tustin-cfe", "oustaloup-tustin"])
def test_restart_and_keep_of_an_integer_order_reset_state(method):
    """The docstring's claim: equal sequences under "gl" only; the Tustin-based methods differ by
    g·e_k after the reset at sample k until the next (g = Ts/2, or tan(pT/2)/p prewarped at p: the
    half of the trapezoid the cleared filter state held)."""
    Ts = 1e-2
    e = np.concatenate([np.linspace(1, 0.2, 40), -np.linspace(0.3, 1, 40), np.linspace(0.5, 0.1, 40)])
    Cr = discretize(fh.clegg(1.0, 1.0), Ts, method, memory="restart")
    u_r, fired = Cr.simulate(e)
    u_k, fired_k = discretize(fh.clegg(1.0, 1.0), Ts, method, memory="keep").simulate(e)
    assert fired.tolist() == fired_k.tolist() == [40, 80]
    if method == "gl":
        np.testing.assert_allclose(u_k, u_r, rtol=0, atol=1e-12)
    else:
        g = float(Cr.filters[0].sos[0, 0])  # the trapezoid's weight: Ts/2, or tan(pT/2)/p prewarped
        assert g == pytest.approx(Ts / 2, rel=1e-3)
        d = u_k - u_r
        np.testing.assert_allclose(d[:41], 0.0, atol=1e-12)
        np.testing.assert_allclose(d[41:80], g * e[40], rtol=1e-9)  # after the first reset
        np.testing.assert_allclose(d[81:], g * e[80], rtol=1e-9)  # after the second


@pytest.mark.parametrize(
    ("alpha", "n", "Ts", "prewarp"), [(-0.5, 3, 0.01, 2.0), (-0.71, 5, 0.1, 0.3), (0.4, 2, 1e-3, 50.0)]
)
def test_prewarped_tustin_matches_python_control(alpha, n, Ts, prewarp):
    """The numpy bilinear map of the Oustaloup filters against python-control's sample_system."""
    import control

    from frachybrid.discrete.controller import _tustin

    sys = fh.oustaloup(alpha, 1e-3, 1e3, n).matrices()
    ours = _tustin(sys, Ts, prewarp)
    theirs = control.sample_system(control.ss(*sys), Ts, method="tustin", prewarp_frequency=prewarp)
    for a, b in zip(ours, (theirs.A, theirs.B, theirs.C, theirs.D), strict=True):
        np.testing.assert_allclose(a, np.asarray(b), rtol=1e-12, atol=1e-12 * np.max(np.abs(b)))


def test_oustaloup_matrices_are_those_of_to_control():
    z = fh.oustaloup(-0.6, 1e-2, 1e2, 4)
    ss = z.to_control()
    for a, b in zip(z.matrices(), (ss.A, ss.B, ss.C, ss.D), strict=True):
        np.testing.assert_array_equal(a, np.asarray(b))
    import dataclasses

    improper = dataclasses.replace(z, zeros=np.append(z.zeros, [-1.0] * (len(z.poles) - len(z.zeros) + 1)))
    with pytest.raises(fh.ModelError, match="improper"):
        improper.matrices()
