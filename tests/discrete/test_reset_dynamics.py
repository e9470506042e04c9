"""Sampled reset elements with their own dynamics (a_ii ≠ 0, coupled A_r, partial resets) follow
the continuous element: the integrators are sampled and A_r is closed around them each sample."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frachybrid as fh

ELEMENTS = {
    "FORE γ=0.5": fh.fore(1.0, 0.5),
    "FORE γ=-0.3": fh.fore(2.0, -0.3),
    "GSORE": fh.sore(2.0, 0.5, gamma=0.3),
    "CgLp": fh.cglp(0.5, 20.0, 0.2),
    "PI+CgLp": fh.pi_cglp(1.0, 0.2, 0.5, 20.0, 0.2),
    "FORE, shaped trigger": fh.fore(1.0, 0.3).with_shaping("(s/0.5+1)/(s/50+1)"),
    "CgLp, lagged trigger": fh.cglp(0.5, 20.0, 0.2).with_shaping("1/(s/2+1)"),
}


@pytest.mark.parametrize("memory", ["restart", "keep"])
@pytest.mark.parametrize("name", list(ELEMENTS))
def test_sampled_element_follows_the_continuous_one(name: str, memory: str) -> None:
    C, Ts, w, t_final = ELEMENTS[name], 1e-3, 1.3, 15.0
    res = fh.simulate(fh.Loop("0", C, reference=lambda t: np.sin(w * t)), t_final, Ts, memory=memory)
    tk = np.arange(round(t_final / Ts) + 1) * Ts  # the samples (the run's grid restarts at events)
    u, fired = fh.discretize(C, Ts, "tustin-cfe", memory=memory).simulate(np.sin(w * tk))
    assert fired.size == res.reset_times.size  # the same resets (of e, or of the shaped C_s e)
    lag = fired * Ts - res.reset_times  # a sampled reset fires at the first sample after
    assert np.all((lag >= -1e-3 * Ts) & (lag <= 1.001 * Ts))
    # a reset up to one sample late gives an error that dies with the fastest state (the CgLp's
    # lead pole): skip five of its time constants after each reset
    fast = float(np.max(np.abs(np.linalg.eigvals(C.augmented()[0]))))
    near = np.zeros(tk.size, bool)
    for k in fired:
        near[max(k - 2, 0) : k + 3 + int(5 / (fast * Ts))] = True
    t, first = np.unique(res.t, return_index=True)
    uc = np.interp(tk, t, res.u[first])
    assert np.max(np.abs(u - uc)[~near]) <= 2e-3 * float(np.max(np.abs(res.u)))


def test_the_partial_reset_decays_with_the_state_dynamics() -> None:
    """The regression: a reset value of a FORE must decay as e^{-ω_r t}, not stay as an offset."""
    C, Ts = fh.fore(1.0, 0.5), 1e-3
    e = np.concatenate([np.ones(1000), -1e-9 * np.ones(3000)])  # one reset at sample 1000, then ~0
    u, fired = fh.discretize(C, Ts, "tustin-cfe").simulate(e)
    assert fired.tolist() == [1000]
    x0 = 0.5 * (1 - math.exp(-1.0))  # γ x(1 s⁻)
    t = (np.arange(1001, 4000) - 1000) * Ts
    assert np.allclose(u[1001:], x0 * np.exp(-t), atol=2e-6)


def test_coupled_states_are_accepted_and_ill_posed_sampling_refused() -> None:
    D = fh.discretize(fh.sore(2.0, 0.5), 1e-3)
    assert D.loop_inverse.shape == (2, 2)
    with pytest.raises(fh.ModelError, match="singular"):
        fh.discretize(fh.ResetController([[2e3]], [1.0], [1.0], 0.0), 1e-3, "tustin-cfe")
