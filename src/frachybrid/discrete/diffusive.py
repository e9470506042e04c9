"""Diffusive reset states in discrete time: each fractional integrator as first-order sections.

Under a diffusive memory (``"diffusive-erase"``, ``"-project"``, ``"-scale"``, ``"-dc-jump"``; see
:mod:`frachybrid.hybrid.diffusive` for the representation and the rules), a sampled reset
controller's integrator ``s^{-α}`` is the quadrature of its diffusive state,

``x = Σ_k w_k z_k``,  ``dz_k/dt = -ξ_k z_k + v``  (``0 < α < 1``),

and for ``1 ≤ α < 2`` an integrator ``dy/dt = Σ_k w_k z_k`` of the order ``α - 1`` modes (``α = 1``:
``dy/dt = v``, no modes), ``x = y``.  Each mode is sampled **exactly for an input linear between
samples** (first-order hold), ``z_k ← a_k z_k + b0_k v_{n-1} + b1_k v_n`` with ``a_k = e^{-ξ_k Ts}``
(and the integrator's row likewise), computed from the matrix exponential of the hold's augmented
system (Van Loan).  So the states are ordinary first-order sections a microcontroller runs, and a
reset is the continuous rule applied to the ``z_k`` (and ``y``), sample for sample as
:class:`~frachybrid.hybrid.diffusive.DiffusiveCoordinates` applies it in continuous time.

The quadrature covers ``[Ts, horizon]`` within ``tol`` (the nodes of
:func:`~frachybrid.hybrid.diffusive.diffusive_modes` for ``dt = Ts``, ``t_final = horizon``).
Beyond the horizon the modes slower than ``1/horizon`` are lumped into the never-decaying ``ξ = 0``
mode: the kernel's relative error grows as about ``tol · (t/horizon)^{2-α}``.  The sampled
integral of a smooth input is second-order accurate in ``Ts`` (the hold's interpolation error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError

__all__ = ["DIFFUSIVE_MEMORY", "DiffusiveFilter", "diffusive_filter", "rule_of"]

#: The discrete memory names of the diffusive rules (``"diffusive"`` is ``"diffusive-erase"``).
DIFFUSIVE_MEMORY = (
    "diffusive",
    "diffusive-erase",
    "diffusive-project",
    "diffusive-scale",
    "diffusive-dc-jump",
)


def rule_of(memory: str) -> str | None:
    """The diffusive rule of a discrete memory name, or None for ``"restart"``/``"keep"``."""
    if memory == "diffusive":
        return "erase"
    return memory[len("diffusive-") :] if memory.startswith("diffusive-") else None


def _hold(A: NDArray[np.float64], B: NDArray[np.float64], Ts: float) -> tuple[Any, Any, Any]:
    """``(Φ, b0, b1)`` of ``dx/dt = A x + B v`` over one step with ``v`` linear from ``v_0`` to ``v_1``:
    ``x_1 = Φ x_0 + b0 v_0 + b1 v_1`` (Van Loan's augmented exponential)."""
    from scipy.linalg import expm

    n = A.shape[0]
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = A * Ts
    M[:n, n] = B * Ts
    M[n, n + 1] = 1.0  # the input's slope state: u(s) = v_0 + (v_1 - v_0) s/Ts, s in units of Ts
    E = expm(M)
    Phi, G1, G2 = E[:n, :n], E[:n, n], E[:n, n + 1]
    return Phi, G1 - G2, G2


@dataclass(frozen=True, eq=False)
class DiffusiveFilter:
    """The sampled diffusive state of one integrator ``s^{-α}`` (see the module docstring).

    Attributes
    ----------
    alpha : float
        Order in (0, 2).
    Ts : float
        Sampling period (s).
    xi, w : ndarray
        The modes' rates (1/s; order ``α`` for ``α < 1``, ``α - 1`` above) and output weights.
    a, b0, b1 : ndarray
        Each mode's step ``z ← a z + b0 v_{n-1} + b1 v_n``.
    c, e0, e1 : ndarray
        The integrator's step ``y ← y + Σ (c z + e0 v_{n-1} + e1 v_n) + g0 v_{n-1} + g1 v_n`` (``α ≥ 1``).
    g0, g1 : float
        The integrator's direct input terms (``Ts/2`` each for ``α = 1``, else 0).

    Examples
    --------
    >>> f = diffusive_filter(0.5, 1e-3, 10.0)
    >>> y, s = f.step(1.0, f.initial_state())
    >>> bool(0 < y < 2 * (1e-3) ** 0.5)   # ≈ I^0.5 of a ramp-in over one step
    True
    """

    alpha: float
    Ts: float
    xi: NDArray[np.float64]
    w: NDArray[np.float64]
    a: NDArray[np.float64]
    b0: NDArray[np.float64]
    b1: NDArray[np.float64]
    c: NDArray[np.float64]
    e0: NDArray[np.float64]
    e1: NDArray[np.float64]
    g0: float = 0.0
    g1: float = 0.0

    @property
    def integrator(self) -> bool:
        """Whether ``x`` is an integrator's state (``α ≥ 1``)."""
        return self.alpha >= 1.0

    @property
    def n_modes(self) -> int:
        """Number of diffusive modes (first-order sections)."""
        return int(self.xi.size)

    @property
    def n_states(self) -> int:
        """Modes, the integrator (``α ≥ 1``) and the held input ``v_{n-1}``."""
        return self.n_modes + int(self.integrator) + 1

    @cached_property
    def direction(self) -> NDArray[np.float64]:
        """The ``"project"`` rule's ``Δz ∝ ξ``, normalised to a unit change of ``x`` (``α < 1``)."""
        d = np.where(self.xi > 0, self.xi, 0.0)
        return np.asarray(d / float(self.w @ d))

    @cached_property
    def model(self) -> Any:
        """The continuous integrator ``s^{-α}`` the filter samples."""
        from frachybrid.models.transfer import FractionalTransferFunction

        return FractionalTransferFunction(((1.0, 0.0),), ((1.0, self.alpha),))

    def freqresp(self, omega: Any) -> NDArray[np.complex128]:
        """``X(z)/V(z)`` at ``z = e^{jωTs}`` (``omega`` in rad/s): each mode is
        ``(b1 + b0 z⁻¹)/(1 - a z⁻¹)``, the integrator ``1/(1 - z⁻¹)`` of its input terms."""
        w = _checks.real_array(omega, "omega", ndim=1)
        zi = np.exp(-1j * w * self.Ts)[:, None]
        modes = (self.b1 + self.b0 * zi) / (1.0 - self.a * zi)  # Z_k/V, one column per mode
        if not self.integrator:
            return np.asarray(modes @ self.w.astype(complex))
        into = modes * self.c * zi + self.e0 * zi + self.e1  # per mode: its share of y's increment
        total = into.sum(axis=1) + self.g0 * zi[:, 0] + self.g1
        return np.asarray(total / (1.0 - zi[:, 0]))

    def error_report(
        self, band: tuple[float, float] | None = None, fraction: float = 0.5, n: int = 400
    ) -> Any:
        """Worst gain (dB) and phase (deg) error against ``(jω)^{-α}`` over ``band`` (rad/s); see
        :meth:`frachybrid.discrete.controller.DiscreteController.error_report`."""
        from frachybrid.discrete.controller import band_error

        return band_error(self, band, fraction, n)

    def initial_state(self, dtype: Any = np.float64) -> NDArray[Any]:
        """The zero state: ``[z_0 … z_{m-1}, (y,) v_{n-1}]``."""
        return np.zeros(self.n_states, dtype=dtype)

    def output(self, state: NDArray[Any]) -> float:
        """``x`` of a state."""
        m = self.n_modes
        return float(state[m]) if self.integrator else float(self.w @ state[:m])

    def step(self, v: float, state: NDArray[Any], dtype: Any = np.float64) -> tuple[float, NDArray[Any]]:
        """One sample: ``(x_n, next state)`` for the input ``v_n``; the given state is not modified."""
        dt_ = np.dtype(dtype)
        s = np.array(state, dtype=dt_)
        m, vn, vp = self.n_modes, dt_.type(v), s[-1]
        z = s[:m]
        zn = self.a.astype(dt_) * z + self.b0.astype(dt_) * vp + self.b1.astype(dt_) * vn
        if self.integrator:
            dy = np.sum(self.c.astype(dt_) * z + self.e0.astype(dt_) * vp + self.e1.astype(dt_) * vn)
            s[m] = s[m] + dy + dt_.type(self.g0) * vp + dt_.type(self.g1) * vn
            x = float(s[m])
        else:
            x = float(np.sum(self.w.astype(dt_) * zn))
        s[:m] = zn
        s[-1] = vn
        return x, s

    def reset(self, state: NDArray[Any], x_old: float, x_new: float, rule: str) -> NDArray[Any]:
        """The state after ``x`` is reset from ``x_old`` (its value at the sample, :meth:`output`) to
        ``x_new`` under ``rule`` (the held input is kept: it is the input, not memory)."""
        s = np.array(state, copy=True)
        m = self.n_modes
        jump = x_new - x_old
        if self.integrator:
            if rule == "scale" and x_old != 0.0:
                s[: m + 1] *= x_new / x_old
            elif rule in ("dc-jump", "project"):  # the modes hold the derivative's memory
                s[m] += jump
            else:  # erase, and scale of a zero state
                s[:m] = 0.0
                s[m] = x_new
            if m == 0:  # α = 1: no memory, every rule sets the integrator
                s[0] = x_new
            return s
        if rule == "dc-jump":
            s[0] += jump / self.w[0]
        elif rule == "scale" and x_old != 0.0:
            s[:m] *= x_new / x_old
        elif rule == "project":
            s[:m] += jump * self.direction
        else:
            s[:m] = 0.0
            s[0] = x_new / self.w[0]
        return s


def diffusive_filter(alpha: float, Ts: float, horizon: float, tol: float = 1e-7) -> DiffusiveFilter:
    """The sampled diffusive state of ``s^{-alpha}`` over ``[Ts, horizon]`` (s) within ``tol``.

    Parameters
    ----------
    alpha : float
        Order in (0, 2).
    Ts : float
        Sampling period (s).
    horizon : float
        Time (s) over which the kernel is within ``tol`` (more than ``Ts``).
    tol : float
        Relative accuracy of the quadrature of the kernel.

    Returns
    -------
    DiffusiveFilter

    Raises
    ------
    ModelError
        For an order outside (0, 2), ``horizon <= Ts`` or ``tol <= 0``.
    SolverError
        If the quadrature needs more than :data:`~frachybrid.hybrid.diffusive.MAX_MODES` modes.

    Examples
    --------
    >>> diffusive_filter(0.7, 1e-3, 100.0).n_modes > 10
    True
    """
    from frachybrid.hybrid.diffusive import diffusive_modes

    a = _checks.real(alpha, "alpha", ModelError, low=0.0, high=2.0, low_open=True, high_open=True)
    Ts = _checks.real(Ts, "Ts", ModelError, low=0.0, low_open=True)
    tol = _checks.real(tol, "tol", ModelError, low=0.0, low_open=True)
    horizon = _checks.real(horizon, "horizon", ModelError, low=Ts, low_open=True)
    empty = np.zeros(0)
    if a == 1.0:
        return DiffusiveFilter(a, Ts, empty, empty, empty, empty, empty, empty, empty, empty, Ts / 2, Ts / 2)
    xi, w = diffusive_modes(a if a < 1.0 else a - 1.0, horizon, Ts, tol)
    m = xi.size
    A_, B0, B1, C, E0, E1 = (np.empty(m) for _ in range(6))
    for k in range(m):  # each mode with the integrator it drives (the row is unused for α < 1)
        Phi, b0, b1 = _hold(np.array([[-xi[k], 0.0], [w[k], 0.0]]), np.array([1.0, 0.0]), Ts)
        A_[k], B0[k], B1[k] = math.exp(-xi[k] * Ts), b0[0], b1[0]  # the decay exactly
        C[k], E0[k], E1[k] = Phi[1, 0], b0[1], b1[1]
    if a < 1.0:
        C, E0, E1 = empty, empty, empty
    return DiffusiveFilter(a, Ts, xi, w, A_, B0, B1, C, E0, E1)
