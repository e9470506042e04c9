"""HOSIDFs under each diffusive reset rule, solved in the modes (frachybrid.reset.diffusive_hosidf):
against the CI^α closed forms (erase is restart, dc-jump is keep), the restart half-period solve with a
shaping filter, the simulated steady state for every rule, and the refusals."""

from __future__ import annotations

import numpy as np
import pytest

import frachybrid as fh
from frachybrid.errors import ModelError
from frachybrid.hybrid.diffusive import RULES
from frachybrid.reset.describing import cialpha_df, linear_reset_hosidf, periodic_restart_hosidf
from frachybrid.reset.diffusive_hosidf import diffusive_hosidf

W = [0.3, 1.0, 10.0]


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.75])
@pytest.mark.parametrize(("rule", "memory"), [("erase", "restart"), ("dc-jump", "keep")])
def test_erase_and_dc_jump_are_the_restart_and_keep_closed_forms(alpha, rule, memory):
    H = diffusive_hosidf(fh.clegg(1.0, alpha), W, [1, 3, 5], rule)
    ref = np.stack([cialpha_df(W, alpha, k, memory) for k in (1, 3, 5)], axis=1)
    assert np.max(np.abs(H - ref) / np.abs(ref[:, :1])) <= 1e-8


def test_erase_with_a_shaping_filter_is_the_restart_half_period_solve():
    """The reset fires at the crossings of C_s e, a phase ahead of e's: both methods rotate alike."""
    C = fh.clegg(1.0, 0.6).with_shaping("(s/0.3+1)/(s/30+1)")
    H = diffusive_hosidf(C, [1.0, 3.0], [1, 3], "erase")
    ref = periodic_restart_hosidf(C, [1.0, 3.0], [1, 3], tol=1e-8)
    assert np.max(np.abs(H - ref) / np.abs(ref[:, :1])) <= 1e-7


@pytest.mark.parametrize("rule", RULES)
def test_every_rule_is_the_simulated_steady_state(rule):
    """A partial reset with its own dynamics (FORE γ = 0.5, α = 0.6): the periodic solve in the modes
    against the simulated periodic steady state with the same policy (converged to 1e-5)."""
    F = fh.fore(1.0, 0.5, alpha=0.6)
    H = diffusive_hosidf(F, [1.0], [1, 3], rule)
    sim = fh.hosidf(F, [1.0], [1, 3], memory=fh.Diffusive(rule), method="numerical", tol=1e-5)
    assert np.max(np.abs(H - sim)) <= 3e-4 * abs(H[0, 0])


def test_the_rules_are_four_different_elements_on_a_partial_reset():
    F = fh.fore(1.0, 0.5, alpha=0.6)
    H = {rule: diffusive_hosidf(F, [1.0], [1], rule)[0, 0] for rule in RULES}
    values = list(H.values())
    assert min(abs(a - b) for i, a in enumerate(values) for b in values[i + 1 :]) > 1e-3


def test_project_undoes_the_reset_so_the_df_is_the_base_response():
    """The projected jump lives in modes faster than ξ_max: the DF is ``(jω)^{-α}``, H3 vanishes."""
    H = diffusive_hosidf(fh.clegg(1.0, 0.5), [1.0], [1, 3], "project", tol=1e-10)
    assert abs(H[0, 0] - (1j) ** -0.5) <= 1e-6
    assert abs(H[0, 1]) <= 1e-6


@pytest.mark.parametrize("rule", RULES)
def test_an_integer_order_element_is_one_element_under_every_rule(rule):
    C = fh.ResetController(-2.0, 1.0, 1.0, 0.3, 1.0, fh.ZeroCrossing(), A_R=0.4)
    H = diffusive_hosidf(C, W, [1, 3], rule)
    np.testing.assert_allclose(H, linear_reset_hosidf(C, W, 3), rtol=1e-9)


def test_hosidf_and_the_df_route_a_diffusive_memory_to_the_periodic_solve():
    C = fh.pi_ci(1.0, 1.0, 0.6, 0.6)
    direct = diffusive_hosidf(C, [2.0], [1, 3], "dc-jump", tol=1e-7)
    by_name = fh.hosidf(C, [2.0], [1, 3], memory="diffusive-dc-jump")
    by_policy = fh.describing_function(C, [2.0], "periodic", 3, fh.Diffusive("dc-jump"))
    np.testing.assert_allclose(by_name, direct, rtol=1e-9)
    np.testing.assert_allclose(by_policy, direct, rtol=1e-9)


def test_scale_refuses_a_reset_that_mixes_states():
    C = fh.ResetController(np.zeros((2, 2)), [1.0, 1.0], [1.0, 1.0], 0.0, [0.5, 0.5], fh.ZeroCrossing(),
                           A_R=[[0.0, 0.5], [0.0, 1.0]])  # fmt: skip
    with pytest.raises(ModelError, match="scale rule is linear only"):
        diffusive_hosidf(C, [1.0], [1], "scale")
    assert np.isfinite(diffusive_hosidf(C, [1.0], [1], "erase")).all()  # the linear rules apply


@pytest.mark.parametrize(
    ("kwargs", "match"), [({"rule": "forget"}, "rule must be one of"), ({"ks": [2]}, "odd")]
)
def test_bad_arguments_are_refused_by_name(kwargs, match):
    args = {"rule": "erase", "ks": [1], **kwargs}
    with pytest.raises(ModelError, match=match):
        diffusive_hosidf(fh.clegg(1.0, 0.5), [1.0], args["ks"], args["rule"])


@pytest.mark.parametrize(("rule", "memory"), [("erase", "restart"), ("dc-jump", "keep")])
def test_closed_forms_hold_off_the_unit_frequency(rule: str, memory: str) -> None:
    """The modes cover PERIODS periods of each frequency, whatever it is: at 0.2 and 3 rad/s the
    CI^0.5's erase and dc-jump HOSIDFs are its restart and keep closed forms."""
    w = np.array([0.2, 3.0])
    H = diffusive_hosidf(fh.clegg(1.0, 0.5), w, [1, 3], rule)
    ref = np.stack([cialpha_df(w, 0.5, k, memory) for k in (1, 3)], axis=1)
    assert np.allclose(H, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def _fore_beside_ci(A_R) -> fh.ResetController:
    """An integer FORE state and a CI^0.5 state, both reset by the rows of ``A_R``."""
    A = [[-1.0, 0.0], [0.0, 0.0]]
    return fh.ResetController(A, [1.0, 1.0], [1.0, 1.0], 0.0, [1.0, 0.5], fh.ZeroCrossing(), A_R=A_R)


def test_scale_on_a_partially_reset_state_beside_an_integer_one() -> None:
    """The FORE state fully reset and the CI^0.5 state keeping half its value, under the scale rule
    (the fractional state's modes sit after the integer state's column): exactly in the modes
    against the simulated periodic steady state under the same policy."""
    C = _fore_beside_ci([[0.0, 0.0], [0.0, 0.5]])
    H = diffusive_hosidf(C, [1.5], [1, 3], "scale")
    N = fh.describing_function(C, [1.5], "numerical", 3, fh.Diffusive("scale"), tol=1e-5)
    assert np.allclose(H, N, rtol=0, atol=2e-6 * np.abs(N).max())


def test_scale_refuses_a_reset_row_that_reads_another_state() -> None:
    with pytest.raises(ModelError, match="scale rule is linear only"):
        diffusive_hosidf(_fore_beside_ci([[0.0, 0.0], [0.3, 0.5]]), [1.5], [1], "scale")
