"""Every spec restates an analysis function and equals it wherever both are defined (issue 26, defect 2).

Over 240 random fractional-order loops (stable, open-loop unstable, integrating, delayed; one to three
plants) each spec's value is compared with the function it restates, computed here independently:
``fh.margins`` for the phase margin and the crossover gain, a five-point stencil of the unwrapped
phase for the phase slope, dense evaluations of ``fh.sensitivity`` /
``fh.complementary_sensitivity`` (or of ``L(jω)`` for a delayed loop) polished by a bounded search for the
peaks, ``fh.quadratic_stability`` for the phase difference, the closed loop's own DC gain for the
steady-state error.  Where the closed loop is not stable the margins are not margins: the spec refuses
with :class:`~frachybrid.SpecUndefinedError`, and the stability verdict is checked against
python-control's closed-loop poles (integer order) or a Padé approximation (delays).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import frachybrid as fh
from frachybrid.design.specs import spec_table

N_LOOPS = 240


def _plant(rng: np.random.Generator) -> fh.FractionalTransferFunction:
    a = float(rng.uniform(0.2, 3.0))
    b = float(rng.uniform(0.5, 4.0))
    kind = int(rng.integers(0, 6))
    if kind == 0:
        return fh.tf(f"{b}/(s+{a})")
    if kind == 1:
        return fh.tf(f"{b}/(s-{a / 3})")  # open-loop unstable
    if kind == 2:
        return fh.tf(f"{b}/(s*(s+{a}))")  # integrating
    if kind == 3:
        alpha = float(rng.uniform(0.3, 1.7))
        return fh.tf(f"{b}/(s^{alpha:.3f}+{a})")
    if kind == 4:
        tau = float(rng.uniform(0.02, 0.5))
        return fh.tf(f"exp(-{tau:.3f}*s)*{b}/(s+{a})")  # delayed
    return fh.tf(f"{b}/(s^2+{0.2 * a}*s+{a})")  # lightly damped


def _controller(rng: np.random.Generator) -> fh.FractionalTransferFunction:
    kp, ki, kd = (float(x) for x in rng.uniform(0.05, 3.0, 3))
    lam, mu = (float(x) for x in rng.uniform(0.3, 1.5, 2))
    kind = int(rng.integers(0, 4))
    if kind == 0:
        return fh.pid(kp, ki, 0.1 * kd)
    if kind == 1:
        return fh.fpi(kp, ki, lam)
    if kind == 2:
        return fh.fpd(kp, 0.2 * kd, mu)
    return fh.fpid(kp, ki, 0.1 * kd, lam, mu)


def _loop(seed: int) -> tuple[fh.FractionalTransferFunction, list[fh.FractionalTransferFunction]]:
    rng = np.random.default_rng(1000 + seed)
    n = 1 + int(rng.integers(0, 3))
    return _controller(rng), [_plant(rng) for _ in range(n)]


def _dense_peak_db(values, lo: float, hi: float) -> float:
    """Independent peak: 60 000 log points, each local maximum polished by a bounded search."""
    w = np.geomspace(lo, hi, 60_000)
    m = np.abs(values(w))
    best = float(np.max(m))
    idx = np.nonzero((m[1:-1] >= m[:-2]) & (m[1:-1] >= m[2:]))[0] + 1
    for k in idx[np.argsort(m[idx])[::-1][:6]]:
        r = minimize_scalar(
            lambda x: -float(np.abs(values(np.array([math.exp(x)])))[0]),
            bounds=(math.log(w[k - 1]), math.log(w[k + 1])),
            method="bounded",
            options={"xatol": 1e-12},
        )
        best = max(best, float(-r.fun))
    return 20 * math.log10(best)


def _s_values(L: fh.FractionalTransferFunction):
    if L.delay:
        return lambda w: 1 / (1 + L.freqresp(w))
    S = fh.sensitivity(L)
    return S.freqresp


def _t_values(L: fh.FractionalTransferFunction):
    if L.delay:
        return lambda w: L.freqresp(w) / (1 + L.freqresp(w))
    return fh.complementary_sensitivity(L).freqresp


def _winding_stable(L: fh.FractionalTransferFunction) -> bool | None:
    """Fractional loops: the argument principle written out here on a dense grid, independently of
    frachybrid's stability code: Z = q_n/2 - Δarg D(jω)/π for D = den + num e^{-sτ} (None if unclear)."""
    num, den, tau = L.num, L.den, L.delay
    qn = den[0][1]
    if num[0][1] > qn or (num[0][1] == qn and tau):
        return None
    w = np.geomspace(1e-9, 1e9, 80_000)
    if tau:
        w = np.union1d(w, np.linspace(1e-9, 2e3, 40_000))

    def poly(terms, x):
        return sum(c * (1j * x) ** q for c, q in terms)

    d = poly(den, w) + poly(num, w) * np.exp(-1j * tau * w)
    if np.min(np.abs(d) / np.maximum(1.0, w**qn)) < 1e-8:
        return None
    d0 = sum(c for c, q in den if q == 0) + sum(c for c, q in num if q == 0)
    phase = np.unwrap(np.angle(d))
    start = 0.0 if d0 > 0 else math.pi
    phase += 2 * math.pi * round((start - phase[0]) / (2 * math.pi))
    end = qn * math.pi / 2 + (0.0 if den[0][0] > 0 else math.pi)
    total = phase[-1] + ((end - phase[-1] + math.pi) % (2 * math.pi) - math.pi) - start
    z = qn / 2 - total / math.pi
    if abs(z - round(z)) > 0.05:
        return None
    return round(z) == 0


def _reference_stable(K: fh.FractionalTransferFunction, g: fh.FractionalTransferFunction) -> bool | None:
    """Closed-loop stability from python-control's poles (integer order; Padé for a delay), or the
    test's own argument-principle count (fractional), or None."""
    import control

    L = K * g
    if not L.is_integer_order:
        return _winding_stable(L)
    if L.delay:
        num, den = control.pade(L.delay, 12)
        rational = fh.FractionalTransferFunction(L.num, L.den).to_control()
        cl = control.feedback(rational * control.tf(num, den), 1)
    else:
        cl = control.feedback(L.to_control(), 1)
    poles = control.poles(cl)
    if np.any(np.abs(poles.real) < 1e-7):
        return None
    return bool(np.all(poles.real < 0))


@pytest.mark.parametrize("seed", range(N_LOOPS))
def test_specs_equal_the_analysis_they_restate(seed):
    K, plants = _loop(seed)
    stable = [fh.closed_loop_stability(K, g) for g in plants]
    for g, st in zip(plants, stable, strict=True):
        ref = _reference_stable(K, g)
        if ref is not None:
            assert st.is_stable is ref, (str(K), str(g), st)
        if st.closed_loop_unstable >= 0:
            assert st.encirclements == st.closed_loop_unstable - st.open_loop_unstable
    all_stable = all(s.is_stable for s in stable)

    # phase margin and crossover gain at each plant's critical crossover: fh.margins' numbers
    for i, g in enumerate(plants):
        m = fh.margins(K * g)
        if not math.isfinite(m.gain_crossover):
            continue
        pm = fh.PhaseMargin(45.0, m.gain_crossover)
        assert pm.measure(K, [g]).achieved == pytest.approx(m.phase_margin, abs=1e-7)
        gc = fh.GainCrossover(m.gain_crossover).measure(K, [g])
        assert abs(gc.achieved) < 1e-7
        if stable[i].is_stable:
            assert pm.evaluate(K, [g]).achieved == pytest.approx(m.phase_margin, abs=1e-7)
        else:
            with pytest.raises(fh.SpecUndefinedError, match=r"Nyquist|imaginary axis|infinitely many"):
                pm.evaluate(K, [g])
        # the phase slope at the crossover: a five-point stencil of the unwrapped phase (deg per rad/s)
        h = 1e-4 * m.gain_crossover
        pts = m.gain_crossover + h * np.array([-2.0, -1.0, 1.0, 2.0])
        ph = np.degrees(np.unwrap(np.angle((K * g).freqresp(pts))))
        slope = (ph[0] - 8 * ph[1] + 8 * ph[2] - ph[3]) / (12 * h)
        flat = fh.FlatPhase(m.gain_crossover).measure(K, [g]).achieved
        assert flat == pytest.approx(slope, rel=1e-5, abs=1e-7 * (1 + abs(slope)))
        # the worst subsystem decides the value over all plants
        worst = min(fh.PhaseMargin(45.0, m.gain_crossover).measure(K, [h]).achieved for h in plants)
        assert pm.measure(K, plants).achieved == worst

    # sensitivity and noise bounds: the exact peaks of |S| and |T|
    omega_s, omega_t = 0.3, 5.0
    sb, nr = fh.SensitivityBound(6.0, omega_s), fh.NoiseRejection(-3.0, omega_t)
    if all_stable:
        s_ref = max(
            max(_dense_peak_db(_s_values(K * g), omega_s * 1e-7, omega_s), _s_at_zero_db(K * g))
            for g in plants
        )
        s_spec = sb.evaluate(K, plants).achieved
        assert s_spec == pytest.approx(s_ref, abs=1e-6)
        t_ref = max(
            max(_dense_peak_db(_t_values(K * g), omega_t, omega_t * 1e7), _t_at_infinity_db(K * g))
            for g in plants
        )
        t_spec = nr.evaluate(K, plants).achieved
        assert t_spec == pytest.approx(t_ref, abs=1e-6)
        sse = fh.SteadyStateError(0.1).evaluate(K, plants).achieved
        assert sse == pytest.approx(max(_dc_error(K * g) for g in plants), abs=1e-12)
    else:
        for spec in (sb, nr, fh.SteadyStateError(0.1)):
            with pytest.raises(fh.SpecUndefinedError):
                spec.evaluate(K, plants)
        rows = spec_table([sb, nr], K, plants)
        assert not any(r.defined or r.passed for r in rows)
        assert all("undefined" in r.note for r in rows)

    # closed-loop stability count
    bad = fh.ClosedLoopStable().evaluate(K, plants).achieved
    assert bad == sum(not s.is_stable for s in stable)

    # quadratic stability: the report's refined maximum (no delays: the test is for quasi-polynomials)
    if not any(g.delay for g in plants):
        q = fh.QuadraticStability().evaluate(K, plants).achieved
        assert q == fh.quadratic_stability(plants, K).max_phase_difference


def _t_at_infinity_db(L: fh.FractionalTransferFunction) -> float:
    """|T(j∞)| from the degrees: L → ∞ gives 0 dB, L → 0 gives -inf, L → c gives |c/(1+c)|."""
    excess = L.num[0][1] - L.den[0][1]
    if excess > 0:
        return 0.0
    if excess < 0:
        return -math.inf
    c = L.num[0][0] / L.den[0][0]
    return 20 * math.log10(abs(c / (1 + c)))


def _s_at_zero_db(L: fh.FractionalTransferFunction) -> float:
    """|S(0)| from the lowest terms: L → 0 gives 0 dB, L → ∞ gives -inf, L(0) = c gives |1/(1+c)|."""
    excess = L.num[-1][1] - L.den[-1][1]
    if excess > 0:
        return 0.0
    if excess < 0:
        return -math.inf
    c = L.num[-1][0] / L.den[-1][0]
    return -20 * math.log10(abs(1 + c))


def _dc_error(L: fh.FractionalTransferFunction) -> float:
    dc = L.dcgain()
    return 0.0 if math.isinf(dc) else abs(1 / (1 + dc))


def test_the_issue_case_unstable_plant():
    """G = 1/(s-1), K = 1.6 + 18.5/s: the spec said 367.98° and 'pass'; fh.margins says 7.98°."""
    G, K = fh.tf("1/(s-1)"), fh.pid(1.6, 18.5)
    m = fh.margins(K * G)
    v = fh.PhaseMargin(45, m.gain_crossover).evaluate(K, [G])
    assert v.achieved == pytest.approx(7.977909589986837, abs=1e-9)
    assert v.achieved == pytest.approx(m.phase_margin, abs=1e-12)
    assert not v.passed


def test_an_unstable_closed_loop_has_no_phase_margin():
    G, K = fh.tf("1/(s-1)"), fh.tf("0.5")
    with pytest.raises(fh.SpecUndefinedError, match=r"Z = N \+ P = 0 \+ 1"):
        fh.PhaseMargin(45, 1.0).evaluate(K, [G])
    row = spec_table([fh.PhaseMargin(45, 1.0)], K, [G])[0]
    assert not row.defined
    assert not row.passed
    assert "Nyquist" in row.note


@pytest.mark.parametrize(
    ("L", "ref"),
    [
        # a phase crossing at omega = 0 (L(0) = -2): fh.margins' conventions
        ("-2/(s+1)", None),
        # an integrator and a delay
        ("exp(-0.2*s)/s", None),
        # phase below -360 at the crossover: PM in [-180, 180) as fh.margins gives it
        ("8*exp(-2*s)/(s+1)", None),
    ],
)
def test_phase_margin_matches_margins_off_the_path(L, ref):
    g = fh.tf(L)
    m = fh.margins(g)
    if math.isfinite(m.gain_crossover):
        assert fh.PhaseMargin(0, m.gain_crossover).measure(fh.tf("1"), [g]).achieved == pytest.approx(
            m.phase_margin, abs=1e-9
        )
