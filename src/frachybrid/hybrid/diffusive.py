"""The diffusive (frequency-distributed) representation of fractional states, and what a reset of one means.

For ``0 < α < 1`` the integral ``x = I^α v`` has the infinite-dimensional state ``z(ξ, t)``
(Montseny; Trigeassou and Maamri 2011):

``∂z/∂t = -ξ z + v``,  ``x = ∫_0^∞ μ_α(ξ) z(ξ, t) dξ``,  ``μ_α(ξ) = sin(απ)/π · ξ^(-α)``,

because ``∫_0^∞ μ_α(ξ) e^{-ξt} dξ = t^{α-1}/Γ(α)``, the kernel of ``I^α``.  An order ``1 < α < 2`` is
``I^1 I^{α-1}``: the diffusive state of order ``α - 1`` drives an integrator.

Quadrature (:func:`diffusive_modes`)
    With ``ξ = e^u`` the weight is ``sin(απ)/π · e^{(1-α)u} du``, smooth in ``u``, decaying
    exponentially at ``u → -∞`` and double-exponentially (through ``e^{-ξt}``) at ``u → +∞``: the
    trapezoidal rule in ``u`` converges exponentially in the step.  Nodes span ``ξ`` from
    ``ξ_lo = tol^{1/(2-α)}/t_final`` (slower modes are constant over the run: their trapezoid
    weights, a geometric series, are lumped into one mode at ``ξ = 0``) to ``ξ_hi = 1000/dt`` (faster
    modes follow ``v`` within a fraction of a step: they are lumped into one mode that keeps their
    static gain and their lag, again geometric series).  The step is chosen from ``tol``; the loop
    in the modes is integer-order and the simulator flows it with matrix exponentials.

A reset of ``x`` to ``x⁺`` is a map on ``z``, and it is not unique (:data:`RULES`):

``"erase"``
    ``z ↦ 0`` except the ``ξ = 0`` mode, which takes ``x⁺``: the past is forgotten.  For a pure
    CI^α this is the Caputo restart ``x = x⁺ + I^α_{t_k}[v]`` (memory ``"restart"``).
``"dc-jump"``
    The jump ``x⁺ - x`` goes into the ``ξ = 0`` mode, which never decays; every other mode keeps its
    value: ``x = Σ_k J_k H(t - t_k) + I^α[v]``, memory ``"keep"``.
``"scale"``
    ``z ↦ (x⁺/x) z`` (every mode, the history rescaled); at ``x = 0`` as ``"erase"``.
``"project"``
    The smallest change of ``z`` giving ``x⁺`` in the norm ``∫ μ_α(ξ) |Δz(ξ)|² / ξ dξ`` (changing a
    slow mode, the long memory, costs the most): ``Δz(ξ) ∝ ξ``.  The jump goes into the fastest
    modes, which forget it within ``1/ξ``: since ``∫ μ_α ξ dξ`` diverges, the projected jump
    concentrates at the quadrature's highest ``ξ`` and the reset is undone almost at once.  This
    rule depends on the quadrature (it is reported, not hidden: a finding, not a controller).  For
    ``1 < α < 2`` the state is the integrator's and the modes hold its derivative's memory: the
    jump goes into the integrator.

The ``"oustaloup"`` policy sets a reset filter to the new value along its DC direction: it is the
erase rule on a coarse quadrature (equal within the filter's approximation error), not scale or
project (``tests/hybrid/test_diffusive.py`` tells them apart with a partial reset).

Every rule runs where the simulator realises states: :class:`Diffusive` is a memory policy, the loop
becomes integer-order in the modes and flows exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError, SolverError
from frachybrid.hybrid.memory import MEMORY, Coordinates, MemoryPolicy, assemble

__all__ = ["MAX_MODES", "RULES", "Diffusive", "DiffusiveCoordinates", "diffusive_modes"]

#: The reset rules (see the module docstring).
RULES = ("erase", "project", "scale", "dc-jump")

#: Most quadrature modes per fractional state (a stated budget).
MAX_MODES = 400


def _step(tol: float) -> float:
    """Trapezoid step in ``u = ln ξ`` for a relative kernel error ``tol`` (exponential convergence:
    measured, h = 0.5 gives ~1e-7, 0.35 ~1e-10)."""
    return float(min(1.0, max(0.2, 2.0 / math.log10(1.0 / tol) + 0.1)))


def diffusive_modes(
    alpha: float, t_final: float, dt: float, tol: float = 1e-7
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes ``ξ_k`` (1/s) and weights ``w_k`` of ``t^{α-1}/Γ(α) ≈ Σ_k w_k e^{-ξ_k t}`` for ``0 < α < 1``.

    The first node is ``ξ = 0`` (the lumped slow modes) and the last the lumped fast ones; see the
    module docstring.

    Parameters
    ----------
    alpha : float
        Order in (0, 1).
    t_final, dt : float
        Horizon and step (s) the representation must cover.
    tol : float
        Relative accuracy of the kernel on ``[dt, t_final]``.

    Returns
    -------
    xi, w : ndarray

    Raises
    ------
    SolverError
        If more than :data:`MAX_MODES` modes would be needed (the message gives the tolerance the
        budget reaches).

    Examples
    --------
    >>> import math
    >>> xi, w = diffusive_modes(0.5, 10.0, 1e-3)
    >>> t = 2.0
    >>> round(float(np.sum(w * np.exp(-xi * t))) / (t ** -0.5 / math.gamma(0.5)), 6)
    1.0
    """
    a = _checks.real(alpha, "alpha", SolverError, low=0.0, high=1.0, low_open=True, high_open=True)
    tol = _checks.real(tol, "tol", SolverError, low=0.0, low_open=True, high=0.1)
    xi_lo = tol ** (1.0 / (2.0 - a)) / t_final
    xi_hi = 1e3 / dt
    h = _step(tol)
    n = math.ceil((math.log(xi_hi) - math.log(xi_lo)) / h) + 1
    if n > MAX_MODES:
        reach = 10 ** (-2.0 / (h * n / MAX_MODES - 0.1))
        raise SolverError(
            f"the diffusive representation of I^{a:g} needs {n} modes for tol = {tol:g} on "
            f"[{dt:g}, {t_final:g}] s, more than MAX_MODES = {MAX_MODES}; about tol = {reach:.1g} fits"
        )
    u = math.log(xi_lo) + h * np.arange(n)
    c = math.sin(a * math.pi) / math.pi
    w = h * c * np.exp((1.0 - a) * u)
    # the slow modes below ξ_lo, lumped at ξ = 0 with the weight the trapezoid rule gives them (the
    # geometric series of its nodes u_0 - h, u_0 - 2h, ...): the sum stays the full-line trapezoid,
    # exponentially accurate in h, rather than a midpoint rule cut at u_0 (error (βh)²/24)
    beta = 1.0 - a
    w0 = h * c * math.exp(beta * u[0]) * math.exp(-beta * h) / (1.0 - math.exp(-beta * h))
    # the fast modes above ξ_hi follow v within a fraction of a step: they are lumped into one mode
    # with their static gain G0 = Σ w_k/ξ_k and their lag G1 = Σ w_k/ξ_k² (both geometric series),
    # ξ_f = G0/G1, w_f = G0 ξ_f: keeping G1 too makes the lump's error third order in 1/(ξ_hi dt)
    # (with G0 alone, 1/(ξ_hi dt) times the fast modes' share: 2e-5 of a first step at α = 0.4)
    g0 = h * c * math.exp(-a * u[-1]) * math.exp(-a * h) / (1.0 - math.exp(-a * h))
    g1 = h * c * math.exp(-(1.0 + a) * u[-1]) * math.exp(-(1.0 + a) * h) / (1.0 - math.exp(-(1.0 + a) * h))
    xi_f = g0 / g1
    return np.concatenate([[0.0], np.exp(u), [xi_f]]), np.concatenate([[w0], w, [g0 * xi_f]])


@dataclass(frozen=True)
class DiffusiveCoordinates(Coordinates):
    """Working coordinates with fractional states in diffusive modes, and the reset ``rule``.

    Attributes
    ----------
    rule : str
        One of :data:`RULES`.
    weights : tuple of arrays
        Output weight of each mode, per expanded state (for ``"project"``).
    rates : tuple of arrays
        ``ξ_k`` of each mode, per expanded state (0 for the ``ξ = 0`` mode and an integrator).
    """

    rule: str = "erase"
    weights: tuple[NDArray[np.float64], ...] = ()
    rates: tuple[NDArray[np.float64], ...] = ()

    def state(
        self, Z: NDArray[np.float64], X_new: NDArray[np.float64], changed: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """Working state after ``X`` changes to ``X_new`` in ``changed``, by the reset rule."""
        out = Z.copy()
        expanded, column = self._targets
        X_old = self.L @ Z
        data = {i: k for k, (i, _) in enumerate(self.blocks)}
        for i in changed.nonzero()[0].tolist():
            if i not in expanded:
                out[column[i]] = X_new[i]
                continue
            sl, zd = expanded[i]
            jump = float(X_new[i] - X_old[i])
            if self.rule == "dc-jump":
                out[sl] = Z[sl] + jump * zd
            elif self.rule == "scale" and X_old[i] != 0.0:
                out[sl] = Z[sl] * (X_new[i] / X_old[i])
            elif self.rule == "project":
                k = data[i]
                w, xi = self.weights[k], self.rates[k]
                direction = np.where(xi > 0, xi, 0.0)  # Δz ∝ ξ: the fast modes take the jump
                gain = float(w @ direction)
                if gain > 0:
                    out[sl] = Z[sl] + jump * direction / gain
                else:  # 1 < α < 2: x is the integrator's state, the modes its derivative's memory
                    out[sl] = Z[sl] + jump * zd
            else:  # erase (and scale of a zero state)
                out[sl] = X_new[i] * zd
        return out


def _block(alpha: float, t_final: float, dt: float, tol: float) -> tuple[Any, Any, Any, Any, Any]:
    """``(Af, Bf, Cf, z_dc, rates)`` of the modes of ``s^{-α}`` (with an integrator for α > 1)."""
    if alpha < 1.0:
        xi, w = diffusive_modes(alpha, t_final, dt, tol)
        Af, Bf, Cf = np.diag(-xi), np.ones(xi.size), w
        zd = np.zeros(xi.size)
        zd[0] = 1.0 / w[0]
        return Af, Bf, Cf, zd, xi
    xi, w = diffusive_modes(alpha - 1.0, t_final, dt, tol)  # I^{α-1} into an integrator
    m = xi.size
    Af = np.zeros((m + 1, m + 1))
    Af[:m, :m] = np.diag(-xi)
    Af[m, :m] = w
    Bf = np.concatenate([np.ones(m), [0.0]])
    Cf = np.concatenate([np.zeros(m), [1.0]])
    zd = np.zeros(m + 1)
    zd[m] = 1.0
    return Af, Bf, Cf, zd, np.concatenate([xi, [0.0]])


def diffusive_coordinates(
    alpha: NDArray[np.float64], t_final: float, dt: float, tol: float, rule: str
) -> Coordinates:
    """Every fractional state of the loop in diffusive modes (integer-order states as they are)."""
    weights: list[NDArray[np.float64]] = []
    rates: list[NDArray[np.float64]] = []

    def realise(i: int, a: float) -> Any:
        if a == 1.0:
            return None
        Af, Bf, Cf, zd, xi = _block(a, t_final, dt, tol)
        weights.append(np.asarray(Cf, dtype=float))
        rates.append(xi)
        return Af, Bf, Cf, zd

    parts = assemble(alpha, realise)
    return DiffusiveCoordinates(*parts, rule, tuple(weights), tuple(rates))


@dataclass(frozen=True)
class Diffusive(MemoryPolicy):
    """Fractional states in their diffusive representation, reset by a named ``rule`` (see the module
    docstring for the representation, the quadrature and the rules).

    Parameters
    ----------
    rule : {"erase", "project", "scale", "dc-jump"}
        What a reset does to the diffusive state ``z(ξ)``.
    tol : float
        Relative accuracy of the quadrature of the ``I^α`` kernel on ``[dt, t_final]``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> loop = fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5))
    >>> a = fh.simulate(loop, 5.0, 1e-3, memory=fh.Diffusive("dc-jump"))
    >>> b = fh.simulate(loop, 5.0, 1e-3, memory="keep")       # dc-jump is keep
    >>> bool(abs(a.y[-1] - b.y[-1]) < 1e-4)
    True
    """

    rule: str = "erase"
    tol: float = 1e-7
    name: ClassVar[str] = "diffusive"
    keeps_history: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if not isinstance(self.rule, str) or self.rule not in RULES:
            raise ModelError(f"rule must be one of {RULES}, got {_checks.show(self.rule)}")
        object.__setattr__(self, "tol", _checks.real(self.tol, "tol", ModelError, low=0.0, low_open=True))

    def coordinates(
        self, alpha: NDArray[np.float64], reset_rows: set[int], t_final: float, dt: float
    ) -> Coordinates:
        """Every fractional state in diffusive modes."""
        if not np.any(alpha != 1.0):
            return Coordinates.identity(alpha)
        return diffusive_coordinates(alpha, t_final, dt, self.tol, self.rule)

    def settings(self, t_final: float, dt: float) -> dict[str, Any]:
        """Name, rule and tolerance."""
        return {"memory": f"{self.name}-{self.rule}", "rule": self.rule, "tol": self.tol}


MEMORY["diffusive"] = Diffusive()  # the default rule (erase)
for _rule in RULES:  # each rule by name too ("diffusive-dc-jump"), for scenario files and sweeps
    MEMORY[f"diffusive-{_rule}"] = Diffusive(_rule)
