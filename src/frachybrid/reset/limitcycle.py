"""Limit cycles of reset loops: the exact reset-to-reset (Poincaré) map and harmonic balance.

Poincaré map (integer-order loops, constant reference, zero-crossing resets)
-----------------------------------------------------------------------------
Let ``X⁺`` be the state just after a reset.  The loop flows exactly,
``X(τ) = e^{Aτ} X⁺ + ∫_0^τ e^{A(τ-s)} b ds``, until the error reaches zero at
``τ = T``, where the reset map gives the next post-reset state.  A periodic
orbit with one reset per period is a solution of

    e(X(T)) = 0,    R(X(T)) = X⁺,

solved by Newton's method (``scipy.optimize.root``) from the last reset of a
simulation.  A solution whose error crosses zero inside a flow interval (in the condition's
direction, on :data:`CHECK_POINTS` points per interval) is not an orbit of the loop, which would
have reset there: it is rejected (a guess of a two-reset period once converged to such a
one-reset "orbit").  If that fails, the two-reset map (one reset on each crossing
direction) is tried.  The Floquet multipliers of the fixed point (eigenvalues
of the map's Jacobian, by finite differences) tell whether the cycle attracts.

Harmonic balance (approximate)
------------------------------
Reset elements have amplitude-independent describing functions ``N(ω)``, so
``N(ω) P(jω) = -1`` gives no amplitude; :func:`harmonic_balance` reports the
frequency where ``arg N P = -180°`` and the gain there (a limit cycle is
suggested when that gain is close to 0 dB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import ModelError
from frachybrid.hybrid.loop import Loop
from frachybrid.hybrid.reset_controllers import ResetContext, ZeroCrossing
from frachybrid.timesim.lti import foh_state

__all__ = ["PoincareCycle", "harmonic_balance", "poincare_limit_cycle"]


@dataclass(frozen=True)
class PoincareCycle:
    """A periodic orbit of a reset loop.

    Attributes
    ----------
    found : bool
    period : float
        Seconds.
    resets_per_period : int
    post_reset_state : ndarray
        ``X⁺`` on the orbit.
    amplitude : float
        Half the peak-to-peak output over one period.
    multipliers : ndarray
        Eigenvalues of the Jacobian of the Poincaré map (``|μ| < 1``: attracting).
    residual : float

    Examples
    --------
    >>> import frachybrid as fh
    >>> c = fh.poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), t_final=30.0, dt=1e-2)
    >>> c.resets_per_period, [round(float(x), 9) for x in c.post_reset_state]
    (1, [1.0, 0.0])
    """

    found: bool
    period: float
    resets_per_period: int
    post_reset_state: NDArray[np.float64]
    amplitude: float
    multipliers: NDArray[np.complex128]
    residual: float


def poincare_limit_cycle(  # noqa: C901, PLR0915 (issue 28: to split)
    loop: Loop,
    t_guess: float | None = None,
    x_guess: NDArray[np.float64] | None = None,
    *,
    t_final: float | None = None,
    dt: float | None = None,
) -> PoincareCycle:
    """Fixed point of the reset-to-reset map of an integer-order reset loop with constant reference.

    Parameters
    ----------
    loop : Loop
        Integer-order plant and :class:`~frachybrid.hybrid.reset_controllers.ResetController` with
        zero-crossing resets; constant reference, no disturbance or noise.
    t_guess, x_guess : optional
        Initial guess of the period and post-reset state; by default from a
        simulation over ``t_final`` seconds with step ``dt``.

    Examples
    --------
    >>> import math
    >>> import frachybrid as fh
    >>> c = fh.poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), t_final=30.0, dt=1e-2)
    >>> c.found, round(c.period / (2 * math.pi / math.sqrt(3)), 10)
    (True, 1.0)
    """
    from frachybrid.hybrid.simulate import simulate

    ctrl = loop.controller.reset
    if ctrl is None or not isinstance(ctrl.condition, ZeroCrossing):
        raise ModelError("poincare_limit_cycle needs a reset controller with zero-crossing resets")
    if np.any(loop.alpha != 1.0):
        raise ModelError("the exact Poincaré map needs integer-order dynamics (all orders 1)")
    if loop.plant.n_modes != 1:
        raise ModelError("switched plants are not supported by the Poincaré map")
    r = float(loop.reference(np.array([0.0]))[0])
    if loop.reference.breakpoints:
        raise ModelError("the Poincaré map needs a constant reference")
    m = loop.matrices(0)
    A, b = m["A"], m["B"] @ np.array([r, 0.0, 0.0])
    E, e0 = m["E"], float(m["Ew"] @ np.array([r, 0.0, 0.0]))
    Y, y0 = m["Y"], float(m["Yw"] @ np.array([r, 0.0, 0.0]))
    nP = loop.n_plant
    n = A.shape[0]

    one = np.ones(1)

    def flow(x: NDArray[np.float64], tau: float) -> NDArray[np.float64]:
        # exact flow with the constant input (the first-order hold with w0 = w1)
        if tau == 0.0:
            return np.asarray(x, dtype=float).copy()
        return foh_state(A, b[:, None], x, one, one, tau, tau)

    def reset(x: NDArray[np.float64]) -> NDArray[np.float64]:

        ctx = ResetContext(0.0, r, 0.0, x[nP:], x[:nP])
        out = x.copy()
        out[nP:] = ctrl.reset(ctx)
        return out

    guesses: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    if t_guess is not None and x_guess is not None:
        guesses = {
            1: (np.asarray(x_guess, dtype=float), np.array([t_guess])),
            2: (np.asarray(x_guess, dtype=float), np.array([t_guess / 2, t_guess / 2])),
        }
    else:
        if t_final is None or dt is None:
            raise ModelError("give t_guess and x_guess, or t_final and dt for a simulation")
        sim = simulate(loop, t_final, dt)
        ev = [e for e in sim.events if e.kind == "reset"]
        if len(ev) < 4:
            return PoincareCycle(False, math.nan, 0, np.zeros(n), 0.0, np.zeros(0, complex), math.inf)
        times = np.array([e.time for e in ev])
        for k in (1, 2):
            guesses[k] = (ev[-1 - k].state_after, np.diff(times[-1 - k :]))
    for k in (1, 2):
        x_guess, taus0 = guesses[k]

        def F(z: NDArray[np.float64], k: int = k) -> NDArray[np.float64]:
            x = z[:n]
            taus = np.abs(z[n:])
            res = []
            for tau in taus:
                x_end = flow(x, float(tau))
                res.append(E @ x_end + e0)
                x = reset(x_end)
            return np.concatenate([x - z[:n], res])

        # unknowns: the post-reset state and k flow times; equations: k crossings and closure
        z0 = np.concatenate([x_guess, taus0])
        from scipy.optimize import root

        sol = root(F, z0, method="hybr", options={"xtol": 1e-13})
        resid = float(np.max(np.abs(F(sol.x))))
        if sol.success and resid < 1e-9 and np.all(np.abs(sol.x[n:]) > 1e-9):
            x_star = sol.x[:n]
            taus = np.abs(sol.x[n:])
            T = float(np.sum(taus))
            # the output over one period, and the error inside each flow interval: a crossing there
            # would have reset the loop earlier (a spurious fixed point of the map: rejected)
            ys: list[float] = []
            x = x_star
            crossed = False
            for tau in taus:
                xs = [flow(x, float(s)) for s in np.linspace(0.0, float(tau), CHECK_POINTS)]
                ys += [float(Y @ xi + y0) for xi in xs]
                es = np.array([float(E @ xi + e0) for xi in xs])
                crossed = crossed or _crosses_inside(es, ctrl.condition.direction)
                x = reset(flow(x, float(tau)))
            if crossed:
                continue
            mult = _multipliers(F, sol.x, n)
            return PoincareCycle(True, T, k, x_star, 0.5 * (max(ys) - min(ys)), mult, resid)
    return PoincareCycle(
        False, math.nan, 0, np.asarray(x_guess, dtype=float), 0.0, np.zeros(0, complex), math.inf
    )


#: Points per flow interval on which an orbit's output (amplitude) and error (no crossing inside
#: the interval) are checked.
CHECK_POINTS = 400


def _crosses_inside(es: NDArray[np.float64], direction: str) -> bool:
    """Whether the error samples of one flow interval change sign strictly inside it, in the reset
    condition's direction (the ends are the resets themselves; values within round-off of zero
    are no sign)."""
    tol = 1e-9 * max(float(np.max(np.abs(es))), 1e-300)
    s = np.sign(np.where(np.abs(es) <= tol, 0.0, es))[1:-1]
    s = s[s != 0]
    if s.size < 2:
        return False
    change = np.diff(s)
    if direction == "rising":
        return bool(np.any(change > 0))
    if direction == "falling":
        return bool(np.any(change < 0))
    return bool(np.any(change != 0))


def _multipliers(F: Any, z: NDArray[np.float64], n: int) -> NDArray[np.complex128]:
    """Eigenvalues of the Jacobian of the map restricted to the section (finite differences)."""
    J = np.zeros((z.size, z.size))
    for i in range(z.size):
        h = 1e-7 * max(1.0, abs(z[i]))
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        J[:, i] = (F(zp) - F(zm)) / (2 * h)
    # F = [P(x, T) - x, g]; eliminate T with the implicit function theorem
    Jx, JT = J[:n, :n] + np.eye(n), J[:n, n:]
    gx, gT = J[n:, :n], J[n:, n:]
    DP = Jx - JT @ np.linalg.solve(gT, gx)
    return np.asarray(np.linalg.eigvals(DP), dtype=np.complex128)


def harmonic_balance(
    controller: Any, plant: Any, omega: NDArray[np.float64] | None = None
) -> dict[str, float]:
    """Phase crossover of ``N(ω) P(jω)`` and its gain (harmonic-balance indication of a limit cycle).

    Parameters
    ----------
    controller : ResetController
    plant : model
    omega : ndarray, optional
        Grid (rad/s) for bracketing; default ``1e-3 .. 1e4``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> hb = fh.harmonic_balance(fh.clegg(1.0), "1/((s+1)^2)")
    >>> round(hb["omega_pi"], 4), hb["predicted"]
    (2.8922, False)
    """
    from scipy.optimize import brentq

    from frachybrid.frequency.response import as_ftf
    from frachybrid.reset.describing import describing_function

    g = as_ftf(plant, "plant")
    w = np.geomspace(1e-3, 1e4, 4000) if omega is None else np.asarray(omega, dtype=float)
    L = describing_function(controller, w) * g.freqresp(w)
    ph = np.unwrap(np.angle(L))
    k = np.floor((ph + math.pi) / (2 * math.pi))
    idx = np.nonzero(np.diff(k) != 0)[0]
    if idx.size == 0:
        return {"omega_pi": math.nan, "gain_db": -math.inf, "predicted": False}
    i = int(idx[0])
    target = -math.pi + 2 * math.pi * max(k[i], k[i + 1])

    def f(x: float) -> float:
        val = describing_function(controller, [math.exp(x)])[0] * g.freqresp(np.array([math.exp(x)]))[0]
        return float(ph[i] + math.atan2((val / L[i]).imag, (val / L[i]).real) - target)

    wp = math.exp(brentq(f, math.log(w[i]), math.log(w[i + 1])))
    val = describing_function(controller, [wp])[0] * g.freqresp(np.array([wp]))[0]
    gain_db = 20 * math.log10(abs(val))
    return {"omega_pi": wp, "gain_db": gain_db, "predicted": abs(gain_db) < 1.0}
