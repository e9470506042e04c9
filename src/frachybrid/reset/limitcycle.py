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
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import ModelError
from frachybrid.hybrid.loop import Loop
from frachybrid.hybrid.reset_controllers import ResetContext, ZeroCrossing
from frachybrid.hybrid.signals import Constant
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


def poincare_limit_cycle(
    loop: Loop,
    t_guess: float | None = None,
    x_guess: NDArray[np.float64] | None = None,
    *,
    t_final: float | None = None,
    dt: float | None = None,
    memory: Any = None,
) -> PoincareCycle:
    """Fixed point of the reset-to-reset map of an integer-order reset loop with constant reference.

    A fractional loop is analysed exactly in its diffusive modes with ``memory=fh.Diffusive(rule)``
    (:mod:`frachybrid.hybrid.diffusive`): the loop is then integer-order in them, and the reset rule
    is the chosen one; the post-reset state is returned in the loop's own coordinates.

    Parameters
    ----------
    loop : Loop
        Integer-order plant and :class:`~frachybrid.hybrid.reset_controllers.ResetController` with
        zero-crossing resets; constant reference, no disturbance or noise.  The map is autonomous:
        a reset map is called with ``t = nan`` (one that reads the time is refused).
    t_guess, x_guess : optional
        Initial guess of the period and post-reset state; by default from a
        simulation over ``t_final`` seconds with step ``dt`` (with a diffusive memory, the
        simulation's reset instants are replayed on the modes: give ``t_final`` and ``dt``).
    memory : Diffusive, optional
        For fractional loops: the diffusive representation and its reset rule.

    Examples
    --------
    >>> import math
    >>> import frachybrid as fh
    >>> c = fh.poincare_limit_cycle(fh.Loop("1/(s+1)", fh.clegg(1.0)), t_final=30.0, dt=1e-2)
    >>> c.found, round(c.period / (2 * math.pi / math.sqrt(3)), 10)
    (True, 1.0)
    """
    rmap = _ResetToReset.of(loop, memory, t_final, dt)
    if rmap.coords is not None:
        assert t_final is not None  # checked by _ResetToReset.of
        assert dt is not None
        guesses = _diffusive_guesses(loop, rmap, memory, t_final, dt)
    else:
        guesses = _guesses(loop, rmap.n, t_guess, x_guess, t_final, dt)
    nX = loop.alpha.size
    if guesses is None:
        return PoincareCycle(False, math.nan, 0, np.zeros(nX), 0.0, np.zeros(0, complex), math.inf)
    for k in (1, 2):
        cycle = rmap.fixed_point(*guesses[k])
        if cycle is not None:
            return rmap.in_loop_coordinates(cycle)
    return PoincareCycle(False, math.nan, 0, rmap.to_x(guesses[2][0]), 0.0, np.zeros(0, complex), math.inf)


def _diffusive_guesses(
    loop: Loop, rmap: _ResetToReset, memory: Any, t_final: float, dt: float
) -> dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] | None:
    """The guesses of :func:`_guesses` in the diffusive modes: the simulation's reset instants
    replayed on them (flow, reset, flow ...) from the zero state."""
    from frachybrid.hybrid.simulate import simulate

    times = np.array([e.time for e in simulate(loop, t_final, dt, memory=memory).events if e.kind == "reset"])
    if times.size < 4:
        return None
    z, t, post = np.zeros(rmap.n), 0.0, []
    for tk in times.tolist():
        z = rmap.reset(rmap.flow(z, tk - t))
        t = tk
        post.append(z)
    return {k: (post[-1 - k], np.diff(times[-1 - k :])) for k in (1, 2)}


def _guesses(
    loop: Loop,
    n: int,
    t_guess: float | None,
    x_guess: NDArray[np.float64] | None,
    t_final: float | None,
    dt: float | None,
) -> dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] | None:
    """Post-reset state and flow times to start from, for 1 and 2 resets per period (None: the
    simulation had fewer than 4 resets)."""
    if t_guess is not None and x_guess is not None:
        x0 = np.asarray(x_guess, dtype=float)
        if x0.shape != (n,):
            raise ModelError(f"x_guess must have the loop's {n} states, got shape {x0.shape}")
        return {1: (x0, np.array([t_guess])), 2: (x0, np.array([t_guess / 2, t_guess / 2]))}
    if t_final is None or dt is None:
        raise ModelError("give t_guess and x_guess, or t_final and dt for a simulation")
    from frachybrid.hybrid.simulate import simulate

    ev = [e for e in simulate(loop, t_final, dt).events if e.kind == "reset"]
    if len(ev) < 4:
        return None
    times = np.array([e.time for e in ev])
    return {k: (ev[-1 - k].state_after, np.diff(times[-1 - k :])) for k in (1, 2)}


@dataclass(frozen=True)
class _ResetToReset:
    """The exact flow and reset of an integer-order reset loop with constant inputs."""

    A: NDArray[np.float64]
    b: NDArray[np.float64]
    E: NDArray[np.float64]
    e0: float
    Y: NDArray[np.float64]
    r: float
    n_plant: int
    ctrl: Any
    coords: Any = None  # DiffusiveCoordinates of a fractional loop (the map runs on its modes)
    changed: Any = None  # the loop states a reset changes (mask on X)

    @classmethod
    def of(
        cls, loop: Loop, memory: Any = None, t_final: float | None = None, dt: float | None = None
    ) -> _ResetToReset:
        from frachybrid.hybrid.diffusive import Diffusive

        ctrl = loop.controller.reset
        if ctrl is None or not isinstance(ctrl.condition, ZeroCrossing):
            raise ModelError("poincare_limit_cycle needs a reset controller with zero-crossing resets")
        if memory is not None and not isinstance(memory, Diffusive):
            raise ModelError(
                f"memory: the exact Poincaré map takes a Diffusive policy (or none), got {memory!r}"
            )
        if np.any(loop.alpha != 1.0) and memory is None:
            raise ModelError(
                "the exact Poincaré map needs integer-order dynamics (all orders 1); for a fractional "
                "loop give memory=fh.Diffusive(rule)"
            )
        if loop.plant.n_modes != 1:
            raise ModelError("switched plants are not supported by the Poincaré map")
        if not isinstance(loop.reference, Constant):
            raise ModelError("the Poincaré map needs a constant reference")
        for name in ("disturbance", "noise"):
            sig = getattr(loop, name)
            if not (isinstance(sig, Constant) and sig.value == 0.0):
                raise ModelError(f"the Poincaré map needs a loop without {name} (got {sig!r})")
        r = float(loop.reference.value)
        m = loop.matrices(0)
        w = np.array([r, 0.0, 0.0])
        # the reset trigger e_s: the error, or C_s e with a shaping filter (its states are in the loop's)
        if memory is None or not np.any(loop.alpha != 1.0):
            return cls(m["A"], m["B"] @ w, m["ES"], float(m["ESw"] @ w), m["Y"], r, loop.n_plant, ctrl)
        n_p = loop.n_plant
        changed = np.zeros(loop.alpha.size, bool)
        changed[n_p:][np.asarray(ctrl.reset_mask)] = True
        if t_final is None or dt is None:
            raise ModelError("with a diffusive memory give t_final and dt (the guess replays a simulation)")
        coords = memory.coordinates(loop.alpha, set(np.nonzero(changed)[0].tolist()), t_final, dt)
        A, B = coords.lift(m["A"], m["B"])
        L = coords.L
        return cls(A, B @ w, m["ES"] @ L, float(m["ESw"] @ w), m["Y"] @ L, r, n_p, ctrl, coords, changed)

    def to_x(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The loop's own state of a working state (the identity without diffusive modes)."""
        return z if self.coords is None else np.asarray(self.coords.L @ z)

    def in_loop_coordinates(self, cycle: PoincareCycle) -> PoincareCycle:
        """The cycle with its post-reset state in the loop's coordinates."""
        if self.coords is None:
            return cycle
        return replace(cycle, post_reset_state=self.to_x(cycle.post_reset_state))

    @property
    def n(self) -> int:
        return int(self.A.shape[0])

    def flow(self, x: NDArray[np.float64], tau: float) -> NDArray[np.float64]:
        """The state ``tau`` seconds on (exact: a first-order hold with equal ends is constant)."""
        if tau == 0.0:
            return np.array(x, dtype=float)
        one = np.ones(1)
        return foh_state(self.A, self.b[:, None], x, one, one, tau, tau)

    def reset(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """The controller's reset at a zero crossing of the error (``e = 0``; ``t`` is not defined);
        on diffusive modes, the loop state's reset mapped by the policy's rule."""
        if self.coords is not None:
            X = np.asarray(self.coords.L @ x)
            return np.asarray(self.coords.state(x, self._reset_x(X), self.changed))
        return self._reset_x(x)

    def _reset_x(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        n_p = self.n_plant
        out = x.copy()
        with np.errstate(invalid="ignore"):
            out[n_p:] = self.ctrl.reset(ResetContext(math.nan, self.r, 0.0, x[n_p:], x[:n_p]))
        if not np.all(np.isfinite(out[n_p:])):
            raise ModelError(
                "the reset map gave a non-finite state: the Poincaré map is autonomous, so a reset "
                "map may not read the time (ctx.t)"
            )
        return out

    def residual(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Closure and crossing equations of ``z = (post-reset state, flow times)``."""
        n = self.n
        x = z[:n]
        res = []
        for tau in np.abs(z[n:]):
            x_end = self.flow(x, float(tau))
            res.append(self.E @ x_end + self.e0)
            x = self.reset(x_end)
        return np.concatenate([x - z[:n], res])

    def fixed_point(self, x0: NDArray[np.float64], taus0: NDArray[np.float64]) -> PoincareCycle | None:
        """The orbit with ``len(taus0)`` resets per period from this guess, or None."""
        from scipy.optimize import root

        n = self.n
        sol = root(self.residual, np.concatenate([x0, taus0]), method="hybr", options={"xtol": 1e-13})
        resid = float(np.max(np.abs(self.residual(sol.x))))
        if not (sol.success and resid < 1e-9 and np.all(np.abs(sol.x[n:]) > 1e-9)):
            return None
        x_star, taus = sol.x[:n], np.abs(sol.x[n:])
        amplitude = self._checked_amplitude(x_star, taus)
        if amplitude is None:
            return None
        mult = _multipliers(self.residual, sol.x, n)
        return PoincareCycle(True, float(np.sum(taus)), taus.size, x_star, amplitude, mult, resid)

    def _checked_amplitude(self, x_star: NDArray[np.float64], taus: NDArray[np.float64]) -> float | None:
        """Half the output's peak-to-peak over one period; None for a spurious fixed point of the
        map: an error that crosses zero inside a flow interval (it would have reset earlier), or
        one that never leaves zero (an equilibrium, not a crossing)."""
        ys: list[float] = []
        x = x_star
        for tau in taus:
            xs = [self.flow(x, float(s)) for s in np.linspace(0.0, float(tau), CHECK_POINTS)]
            ys += [float(self.Y @ xi) for xi in xs]  # y0 (a constant) cancels in the peak-to-peak
            es = np.array([float(self.E @ xi + self.e0) for xi in xs])
            if _crosses_inside(es, self.ctrl.condition.direction) or not _leaves_zero(es, x):
                return None
            x = self.reset(self.flow(x, float(tau)))
        return 0.5 * (max(ys) - min(ys))


def _leaves_zero(es: NDArray[np.float64], x: NDArray[np.float64]) -> bool:
    """Whether the error inside a flow interval is nonzero beyond round-off of the state."""
    scale = max(float(np.max(np.abs(x))), 1.0)
    return bool(np.max(np.abs(es[1:-1])) > 1e-12 * scale)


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
