"""Reset element families (FORE, SORE, CgLp, PI+CgLp), their base systems, DFs and HOSIDFs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.errors import ModelError, TuningError

W = np.array([0.1, 1.0, 7.0, 40.0])


@pytest.mark.parametrize("alpha", [1.0, 0.5, 1.3])
def test_fore_base(alpha: float) -> None:
    C = fh.fore(2.0, 0.3, k=1.5, alpha=alpha)
    expect = 1.5 / ((1j * W / 2.0) ** alpha + 1)
    assert np.allclose(C.base().freqresp(W), expect, rtol=1e-12)


def test_sore_base_is_the_state_space_response() -> None:
    C = fh.sore(3.0, 0.4, gamma=0.2, k=2.0)
    s = 1j * W
    assert np.allclose(C.base().freqresp(W), 2.0 / (s**2 / 9 + 0.8 * s / 3 + 1), rtol=1e-12)
    ss = fh.FractionalStateSpace(C.A_r, C.B_r[:, None], C.C_r[None, :], C.D_r, C.alpha)
    assert np.allclose(C.base().freqresp(W), ss.freqresp(W), rtol=1e-12)


def test_cglp_and_pi_cglp_bases() -> None:
    s = 1j * W
    assert np.allclose(fh.cglp(1.0, 100.0, 0.0, k=3.0).base().freqresp(W), 3.0 / (s / 100 + 1), rtol=1e-12)
    pic = fh.pi_cglp(2.0, 0.5, 1.0, 100.0, 0.0)
    assert np.allclose(pic.base().freqresp(W), 2.0 * (1 + 0.5 / s) / (s / 100 + 1), rtol=1e-12)


def test_mixed_order_coupled_base_refused() -> None:
    with pytest.raises(ModelError, match="different orders"):
        fh.cglp(1.0, 100.0, 0.0, alpha=0.5).base()


@pytest.mark.parametrize(
    "element",
    [
        fh.fore(2.0, 0.0),
        fh.fore(2.0, 0.5),
        fh.fore(2.0, -0.4),
        fh.sore(3.0, 0.4, gamma=0.2),
        fh.cglp(1.0, 30.0, 0.3),
    ],
    ids=["FORE", "GFORE 0.5", "GFORE -0.4", "GSORE", "CgLp"],
)
def test_closed_form_hosidf_matches_the_simulated_steady_state(element: fh.ResetController) -> None:
    w = [0.7, 4.0]
    closed = fh.hosidf(element, w, n=[1, 3, 5])
    numerical = fh.hosidf(element, w, n=[1, 3, 5], method="numerical", tol=1e-6)
    assert np.allclose(closed, numerical, atol=2e-4 * np.max(np.abs(closed)), rtol=0)


def test_partial_reset_is_not_the_full_reset() -> None:
    half, full = fh.fore(1.0, 0.5), fh.fore(1.0, 0.0)
    assert abs(fh.hosidf(half, [1.0])[0] - fh.hosidf(full, [1.0])[0]) > 0.05
    lin = fh.fore(1.0, 1.0)  # γ = 1: the linear FORE
    assert np.allclose(fh.hosidf(lin, W), 1 / (1j * W + 1), rtol=1e-12)
    assert np.all(np.abs(fh.hosidf(lin, W, n=3)) < 1e-12)


def test_hosidf_shapes_even_harmonics_and_errors() -> None:
    C = fh.cglp(1.0, 100.0, 0.2)
    H = fh.hosidf(C, W, n=[1, 2, 3, 4, 5])
    assert H.shape == (W.size, 5)
    assert np.all(H[:, [1, 3]] == 0)
    assert np.array_equal(fh.hosidf(C, W, n=3), H[:, 2])
    assert np.array_equal(fh.hosidf(C, W), fh.describing_function(C, W))
    with pytest.raises(ModelError, match="n"):
        fh.hosidf(C, W, n=0)
    with pytest.raises(ModelError, match="omega"):
        fh.hosidf(C, [-1.0])
    with pytest.raises(ModelError, match="method"):
        fh.hosidf(C, W, method="magic")


@pytest.mark.parametrize(
    "element",
    [fh.fore(2.0, 0.0, alpha=0.6), fh.fore(2.0, 0.4, alpha=0.8), fh.cglp(1.0, 30.0, 0.2, alpha=0.7)],
    ids=["FORE^0.6", "GFORE^0.8 partial", "CgLp with a fractional reset state"],
)
def test_fractional_restart_steady_state_from_one_half_period(element: fh.ResetController) -> None:
    """No closed form: 'auto' solves the restart steady state over one half period, which agrees
    with the simulated steady state (many periods, the simulator's own restart events)."""
    with pytest.raises(ModelError, match="closed form"):
        fh.hosidf(element, [1.0], method="closed_form")
    w = [0.5, 3.0]
    H = fh.hosidf(element, w, n=[1, 3], tol=1e-6)
    sim = fh.describing_function(element, w, "numerical", 3, "restart", points_per_period=16000, tol=1e-6)
    assert np.allclose(H, sim, atol=1e-5 * np.max(np.abs(H)), rtol=0)


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8, 1.0])
def test_periodic_restart_matches_the_cialpha_closed_form(alpha: float) -> None:
    from frachybrid.reset.describing import periodic_restart_hosidf

    w = np.array([0.5, 5.0])
    H = periodic_restart_hosidf(fh.clegg(1.0, alpha), w, [1, 3], tol=1e-9)
    assert np.allclose(H[:, 0], fh.cialpha_df(w, alpha), rtol=1e-8, atol=0)
    assert np.allclose(H[:, 1], fh.cialpha_df(w, alpha, 3), rtol=0, atol=1e-8 * np.abs(H[:, 0]).max())


def test_periodic_refusals() -> None:
    with pytest.raises(ModelError, match="restart, keep or diffusive steady state"):
        fh.hosidf(fh.fore(1.0, alpha=0.5), [1.0], method="periodic", memory="oustaloup")
    with pytest.raises(ModelError, match="orders in"):
        fh.hosidf(fh.fore(1.0, alpha=1.5), [1.0], method="periodic")


def test_keep_memory_uses_the_closed_form_or_the_simulation() -> None:
    ci = fh.clegg(1.0, 0.5)
    assert np.allclose(fh.hosidf(ci, W, memory="keep"), fh.cialpha_df(W, 0.5, memory="keep"))


@pytest.mark.parametrize("theta", [10.0, 30.0, 45.0])
def test_cglp_design_gives_the_lead_at_unit_gain(theta: float) -> None:
    d = fh.cglp_design(theta, 8.0)
    N = fh.describing_function(d.element(), [8.0])[0]
    assert abs(N) == pytest.approx(1.0, abs=1e-12)
    assert math.degrees(np.angle(N)) == pytest.approx(theta, abs=1e-9)
    assert d.omega_r == pytest.approx(0.8)
    assert d.omega_f == pytest.approx(80.0)


def test_cglp_design_out_of_range() -> None:
    with pytest.raises(TuningError, match="reaches leads from"):
        fh.cglp_design(89.0, 8.0)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: fh.fore(0.0), "omega_r"),
        (lambda: fh.fore(1.0, gamma=1.5), "gamma"),
        (lambda: fh.fore(1.0, gamma=-1.0), "gamma"),
        (lambda: fh.sore(1.0, 0.0), "zeta"),
        (lambda: fh.cglp(10.0, 5.0, 0.0), "omega_f must exceed"),
        (lambda: fh.pi_cglp(1.0, 0.0, 1.0, 10.0, 0.0), "omega_i"),
        (lambda: fh.fore(1.0, alpha=2.5), "alpha"),
    ],
)
def test_bad_parameters(make, match) -> None:
    with pytest.raises(ModelError, match=match):
        make()


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8])
def test_keep_steady_state_in_the_frequency_domain_is_the_closed_form(alpha: float) -> None:
    from frachybrid.reset.describing import keep_hosidf

    H = keep_hosidf(fh.clegg(1.0, alpha), W, [1, 3, 5])
    for col, k in enumerate((1, 3, 5)):
        assert np.allclose(H[:, col], fh.cialpha_df(W, alpha, k, "keep"), rtol=1e-12, atol=1e-15)


def test_coupled_fractional_element_under_keep_against_the_simulator() -> None:
    """A pure CI^0.5 reset state (partial reset 0.3) driving an integer lead: no closed form; 'auto'
    solves the keep steady state exactly in the frequency domain."""
    C = fh.ResetController(
        [[0.0, 0.0], [30.0, -30.0]],
        [1.0, 0.0],
        [1.0, 2.0],
        0.0,
        [0.5, 1.0],
        A_R=np.diag([0.3, 1.0]),
        B_R=[0, 0],
    )
    w = [0.5, 3.0]
    H = fh.hosidf(C, w, n=[1, 3], memory="keep")
    sim = fh.describing_function(C, w, "numerical", 3, "keep", points_per_period=8000, tol=1e-5)
    assert np.allclose(H, sim, atol=1e-5 * np.max(np.abs(H)), rtol=0)
    with pytest.raises(ModelError, match="own dynamics"):
        fh.hosidf(fh.fore(1.0, alpha=0.5), w, method="periodic", memory="keep")


# ------------------------------------------------------------------ every parameter named (issue 26)
@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: fh.fore(-1.0), "omega_r"),
        (lambda: fh.fore(1.0, k=math.nan), "k"),
        (lambda: fh.fore(1.0, alpha=0.0), "alpha"),
        (lambda: fh.sore(-1.0, 0.5), "omega_r"),
        (lambda: fh.sore(1.0, -0.5), "zeta"),
        (lambda: fh.sore(1.0, 0.5, gamma=2.0), "gamma"),
        (lambda: fh.sore(1.0, 0.5, k=math.inf), "k"),
        (lambda: fh.cglp(-1.0, 10.0, 0.0), "omega_r"),
        (lambda: fh.cglp(1.0, -10.0, 0.0), "omega_f"),
        (lambda: fh.cglp(1.0, 10.0, 1.5), "gamma"),
        (lambda: fh.cglp(1.0, 10.0, 0.0, k=math.nan), "k"),
        (lambda: fh.cglp(1.0, 10.0, 0.0, alpha=2.5), "alpha"),
        (lambda: fh.pi_cglp(math.nan, 1.0, 1.0, 10.0, 0.0), "kp"),
        (lambda: fh.pi_cglp(1.0, -1.0, 1.0, 10.0, 0.0), "omega_i"),
        (lambda: fh.pi_cglp(1.0, 1.0, -1.0, 10.0, 0.0), "omega_r"),
        (lambda: fh.pi_cglp(1.0, 1.0, 1.0, -10.0, 0.0), "omega_f"),
        (lambda: fh.pi_cglp(1.0, 1.0, 10.0, 5.0, 0.0), "omega_f must exceed"),
        (lambda: fh.pi_cglp(1.0, 1.0, 1.0, 10.0, -1.0), "gamma"),
        (lambda: fh.pi_cglp(1.0, 1.0, 1.0, 10.0, 0.0, alpha=0.0), "alpha"),
        (lambda: fh.cglp_design(math.nan, 5.0), "theta"),
        (lambda: fh.cglp_design(20.0, -5.0), "omega_c"),
        (lambda: fh.cglp_design(20.0, 5.0, r=1.0), "r"),
        (lambda: fh.cglp_design(20.0, 5.0, f=0.5), "f"),
    ],
)
def test_every_parameter_is_named_in_its_error(make, name) -> None:
    with pytest.raises(ModelError, match=rf"\b{name}\b"):
        make()


def test_cglp_with_equal_corners_is_refused_and_just_above_is_built() -> None:
    with pytest.raises(ModelError, match="omega_f must exceed"):
        fh.cglp(2.0, 2.0, 0.0)
    with pytest.raises(ModelError, match="omega_f must exceed"):
        fh.pi_cglp(1.0, 1.0, 2.0, 2.0, 0.0)
    assert int(np.count_nonzero(fh.cglp(2.0, 2.0 * (1 + 1e-12), 0.0).reset_mask)) == 1


@pytest.mark.parametrize(
    ("make", "name", "n"),
    [
        (lambda: fh.sore(3.0, 0.4, gamma=0.2), "SORE", 2),
        (lambda: fh.cglp(1.0, 10.0, 0.3), "CgLp", 2),
        (lambda: fh.pi_cglp(2.0, 0.5, 1.0, 10.0, -0.4), "PI+CgLp", 3),
        (lambda: fh.fore(2.0, 0.5), "FORE(γ=0.5)", 1),
    ],
)
def test_reset_rows_zero_crossings_and_names(make, name, n) -> None:
    """What each element resets, and when: a SORE scales both states by γ; a CgLp only its GFORE
    state (the lead's and the PI's states flow through); every reset is to γ x, with no input jump,
    at the zero crossings of e."""
    element = make()  # built inside the test, so that the mutation run links it to the constructors
    assert element.name == name
    assert isinstance(element.condition, fh.ZeroCrossing)
    g = element.A_R[0, 0]
    expect = g * np.eye(n) if name == "SORE" else np.diag([g] + [1.0] * (n - 1))
    assert g == {"SORE": 0.2, "CgLp": 0.3, "PI+CgLp": -0.4, "FORE(γ=0.5)": 0.5}[name]
    np.testing.assert_array_equal(element.A_R, expect)
    np.testing.assert_array_equal(element.B_R, np.zeros(n))
    assert repr(element).count(name) >= 1


def _response(C: fh.ResetController) -> np.ndarray:
    """The base linear system's response from its state space (mixed orders have no single-power
    transfer function)."""
    ss = fh.FractionalStateSpace(C.A_r, C.B_r[:, None], C.C_r[None, :], C.D_r, C.alpha)
    return np.asarray(ss.freqresp(W))


def test_cglp_bases_with_orders_and_corners_off_one() -> None:
    """``ω_r = 2``, ``α = 0.6``: the GFORE ``1/((s/ω_r)^α + 1)`` (``ω_r^α`` in its state equation) into
    the lead ``(s/ω_r + 1)/(s/ω_f + 1)``, then the PI ``k_p (1 + ω_i/s)`` (its integrator fed by the
    lead's output), each against the transfer function written here."""
    s = 1j * W
    gfore = 1.0 / ((s / 2.0) ** 0.6 + 1.0)
    lead = (s / 2.0 + 1.0) / (s / 30.0 + 1.0)
    np.testing.assert_allclose(
        _response(fh.cglp(2.0, 30.0, 0.2, k=1.5, alpha=0.6)), 1.5 * gfore * lead, rtol=1e-10
    )
    got = _response(fh.pi_cglp(0.8, 0.3, 2.0, 30.0, 0.2, alpha=0.6))
    np.testing.assert_allclose(got, 0.8 * (1 + 0.3 / s) * gfore * lead, rtol=1e-10)
    got = _response(fh.pi_cglp(0.8, 0.3, 2.0, 30.0, 0.2))
    np.testing.assert_allclose(got, 0.8 * (1 + 0.3 / s) / (s / 2.0 + 1.0) * lead, rtol=1e-10)


def test_sore_defaults_are_a_full_reset_and_unit_gain() -> None:
    default, explicit = fh.sore(3.0, 0.4), fh.sore(3.0, 0.4, 0.0, 1.0)
    for field in ("A_r", "B_r", "C_r", "A_R"):
        assert np.array_equal(getattr(default, field), getattr(explicit, field))
    assert np.array_equal(default.A_R, np.zeros((2, 2)))


@pytest.mark.parametrize(("r", "f"), [(1.5, 10.0), (10.0, 1.5)])
def test_cglp_design_takes_any_ratio_above_one(r: float, f: float) -> None:
    d = fh.cglp_design(5.0, 8.0, r=r, f=f)
    assert d.omega_r == pytest.approx(8.0 / r, rel=1e-15)
    assert d.omega_f == pytest.approx(8.0 * f, rel=1e-15)


def test_cglp_design_refuses_a_unit_ratio() -> None:
    with pytest.raises(ModelError, match=r"\bf\b"):
        fh.cglp_design(20.0, 5.0, f=1.0)


@pytest.mark.parametrize("theta", [10.0, 17.3, 45.0])
def test_cglp_design_reaches_the_lead_to_round_off(theta: float) -> None:
    """The partial reset is solved to 1e-14 (brentq's default 2e-12 missed 10° by 2e-12°)."""
    d = fh.cglp_design(theta, 8.0)
    assert abs(d.theta - theta) <= 1e-12
    N = fh.describing_function(d.element(), [8.0])[0]
    assert abs(math.degrees(np.angle(N)) - theta) <= 1e-11
