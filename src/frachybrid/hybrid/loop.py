"""The closed loop: plant (possibly switched), controller (linear or reset), exogenous signals.

Signals (all SISO)::

    y = C_p x_p + D_p u + d          (plant output plus output disturbance d)
    e = r - y - n                    (error on the measurement corrupted by noise n)
    u = C_c x_c + D_c e + K_ff r     (controller output plus static feedforward)

The algebraic loop through ``D_p D_c`` is solved exactly.  Improper linear
controllers (e.g. an ideal PID, ``K_d s``) have no state-space form: they are
given a roll-off ``1/(1 + s/N)^k`` with ``N = derivative_filter`` rad/s (``k`` the
smallest integer making the controller proper); without ``derivative_filter`` a
:class:`~frachybrid.errors.ModelError` is raised.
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
from frachybrid.frequency.response import as_ftf
from frachybrid.hybrid.events import Breakpoints, EventSource
from frachybrid.hybrid.reset_controllers import ResetController
from frachybrid.hybrid.sampled import SampledController
from frachybrid.hybrid.signals import Signal, as_signal
from frachybrid.hybrid.switching import Schedule, SwitchedPlant
from frachybrid.models.statespace import FractionalStateSpace, realize
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["ControllerRealization", "Loop", "LoopMatrices"]


@dataclass(frozen=True)
class LoopMatrices:
    """Closed-loop matrices of one plant mode; the exogenous input is ``w = [r, d, n]``.

    ``D^α X = A X + B w`` with ``X = [x_p, x_c]``, and the loop signals
    ``y = Y·X + Yw·w``, ``u = U·X + Uw·w``, ``e = E·X + Ew·w``.  Mapping access
    (``m["A"]``) is kept for the field names.  The simulator keeps one per plant mode in its working
    coordinates (``X = L Z``, the rows multiplied by ``L``).

    Parameters
    ----------
    A, B : ndarray
        ``D^α X = A X + B w``.
    Y, Yw, U, Uw, E, Ew : ndarray
        Rows of ``y``, ``u``, ``e`` on the state and on ``w = [r, d, n]``.
    ES, ESw : ndarray, optional
        Rows of the reset-trigger signal ``e_s`` (``C_s e`` with a shaping filter; default ``e``).

    Examples
    --------
    >>> import frachybrid as fh
    >>> m = fh.Loop("1/(s+1)", fh.clegg(1.0)).matrices(0)  # x = [x_p, x_r]
    >>> m.A.tolist()
    [[-1.0, 1.0], [-1.0, 0.0]]
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    Y: NDArray[np.float64]
    Yw: NDArray[np.float64]
    U: NDArray[np.float64]
    Uw: NDArray[np.float64]
    E: NDArray[np.float64]
    Ew: NDArray[np.float64]
    ES: NDArray[np.float64] = None  # type: ignore[assignment]  # (set to E in __post_init__)
    ESw: NDArray[np.float64] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.ES is None:
            object.__setattr__(self, "ES", self.E)
            object.__setattr__(self, "ESw", self.Ew)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return getattr(self, name)

    def signal(self, name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(row on X, row on w)`` of the linear signal ``"y"``, ``"u"``, ``"e"`` or ``"e_s"``."""
        rows = {"y": (self.Y, self.Yw), "u": (self.U, self.Uw), "e": (self.E, self.Ew)}
        rows["e_s"] = (self.ES, self.ESw)
        return rows[name]

    def signals(self, X: NDArray[np.float64], W: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """The loop signals ``r, y, u, e, d, n`` and the reset trigger ``e_s`` on samples (rows of
        ``X`` and ``W``)."""
        e = X @ self.E + W @ self.Ew
        return {
            "r": W[:, 0],
            "y": X @ self.Y + W @ self.Yw,
            "u": X @ self.U + W @ self.Uw,
            "e": e,
            "d": W[:, 1],
            "n": W[:, 2],
            "e_s": e if self.ES is self.E else X @ self.ES + W @ self.ESw,
        }

    def scales(self, X: NDArray[np.float64], W: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """Magnitude of the terms each linear signal is summed from (its round-off scale)."""
        aX, aW = np.abs(X), np.abs(W)
        return {
            name: aX @ np.abs(row) + aW @ np.abs(roww)
            for name, (row, roww) in (
                ("y", (self.Y, self.Yw)),
                ("u", (self.U, self.Uw)),
                ("e", (self.E, self.Ew)),
                ("e_s", (self.ES, self.ESw)),
            )
        }

    def rhs(self, X: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
        """``A X + B w`` at one instant."""
        return np.asarray(self.A @ X + self.B @ w)


@dataclass(frozen=True)
class ControllerRealization:
    """Controller in state space with its (optional) reset law."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: float
    alpha: NDArray[np.float64]
    reset: ResetController | None
    feedforward: float
    model: Any
    #: The linear controller as simulated (with its derivative filter), None unless given as a
    #: transfer function (for the closed-loop verdict of :mod:`frachybrid.hybrid.growth`).
    transfer: Any = None


def _controller(K: Any, derivative_filter: float | None) -> ControllerRealization:
    if isinstance(K, SampledController):
        # sampled-data loop: one state, the zero-order-held output, updated by the sampler's events
        return ControllerRealization(np.zeros((1, 1)), np.zeros(1), np.ones(1), 0.0, np.ones(1), None, 0.0, K)
    if isinstance(K, ResetController):
        A, B, C, D, alpha = K.augmented()  # with a shaping filter's states after the controller's
        return ControllerRealization(
            np.asarray(A), np.asarray(B), np.asarray(C), D, np.asarray(alpha), K, K.feedforward, K
        )
    if isinstance(K, FractionalStateSpace):
        sys = K
    else:
        g = as_ftf(K, "controller")
        if not g.is_proper:
            if derivative_filter is None:
                raise ModelError(
                    f"controller {g} is improper (no state-space form); give derivative_filter=N (rad/s) for "
                    "a roll-off 1/(1+s/N)^k, or use npid()"
                )
            N = _checks.positive(derivative_filter, "derivative_filter (rad/s)")
            k = math.ceil(-g.relative_degree - 1e-12)
            g = g * FractionalTransferFunction(((1.0, 0.0),), ((1.0 / N, 1.0), (1.0, 0.0))) ** k
        sys = realize(g)
    return ControllerRealization(
        np.asarray(sys.A),
        np.asarray(sys.B[:, 0]),
        np.asarray(sys.C[0]),
        sys.D,
        np.asarray(sys.alpha),
        None,
        0.0,
        K,
        None if isinstance(K, FractionalStateSpace) else g,
    )


def _signal_text(sig: Any) -> str:
    """A signal in a few words: its value if constant, else its kind."""
    value = getattr(sig, "value", None)
    if isinstance(value, (int, float)):
        return f"{value:g}"
    return type(sig).__name__


@dataclass(frozen=True, eq=False)
class Loop:
    """A closed loop to simulate with :func:`frachybrid.simulate`.

    Parameters
    ----------
    plant : model or SwitchedPlant
        Transfer function, string, fractional state space, python-control model,
        or a :class:`~frachybrid.hybrid.switching.SwitchedPlant`.
    controller : model or ResetController
    reference : number, signal, callable, ``("steps", times, values)`` or ``(times, values)``
        Reference ``r(t)`` (default a unit step).
    feedforward : float, optional
        Static feedforward gain ``K_ff`` (``u += K_ff r``), added to any controller's own.
    disturbance, noise : signal, optional
        Output disturbance ``d(t)`` and measurement noise ``n(t)``.
    derivative_filter : float, optional
        Roll-off corner (rad/s) for improper linear controllers.

    Examples
    --------
    >>> import frachybrid as fh
    >>> loop = fh.Loop("1/(s+1)", fh.pid(1.0, 1.0), reference=1.0)
    >>> loop.n_plant, loop.sampled
    (1, False)
    """

    plant: SwitchedPlant
    controller: ControllerRealization
    reference: Signal
    disturbance: Signal
    noise: Signal
    feedforward: float

    def __init__(
        self,
        plant: Any,
        controller: Any,
        reference: Any = 1.0,
        feedforward: float | None = None,
        disturbance: Any = None,
        noise: Any = None,
        derivative_filter: float | None = None,
    ) -> None:
        sp = plant if isinstance(plant, SwitchedPlant) else SwitchedPlant([plant], Schedule((), ()))
        object.__setattr__(self, "plant", sp)
        ctrl = _controller(controller, derivative_filter)
        object.__setattr__(self, "controller", ctrl)
        if reference is None:
            raise ModelError(
                "reference: give a number, a profile or a function of t (None is not a reference)"
            )
        object.__setattr__(self, "reference", as_signal(reference, "reference"))
        object.__setattr__(self, "disturbance", as_signal(disturbance, "disturbance"))
        object.__setattr__(self, "noise", as_signal(noise, "noise"))
        ff = 0.0 if feedforward is None else _checks.real(feedforward, "feedforward")
        object.__setattr__(self, "feedforward", ff + ctrl.feedforward)

    def _summary(self) -> list[tuple[str, Any]]:
        ctrl = self.controller
        name = getattr(ctrl.model, "name", None) or str(ctrl.model)
        kind = "reset" if ctrl.reset is not None else "sampled" if self.sampled else "linear"
        plants = [str(g) for g in self.plant.models] if hasattr(self.plant, "models") else []
        return [
            ("plant", "; ".join(plants) or f"{self.plant.n_modes} mode(s)"),
            ("plant modes", self.plant.n_modes),
            ("controller", f"{name} ({kind}, {ctrl.A.shape[0]} states)"),
            ("orders", ", ".join(f"{a:g}" for a in self.alpha)),
            ("reference", _signal_text(self.reference)),
            ("disturbance / noise", f"{_signal_text(self.disturbance)} / {_signal_text(self.noise)}"),
            ("feedforward", self.feedforward),
        ]

    def __repr__(self) -> str:
        """A short summary (no matrices; see :meth:`matrices`)."""
        items = dict(self._summary())
        return (
            f"Loop(plant={items['plant']!r}, controller={items['controller']!r}, "
            f"reference={items['reference']!r})"
        )

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html

        return summary_html("Loop", self._summary())

    @property
    def sampled(self) -> bool:
        """True for a sampled-data loop (a discrete controller behind a zero-order hold)."""
        return isinstance(self.controller.model, SampledController)

    @property
    def n_plant(self) -> int:
        """Plant states."""
        return self.plant.subsystems[0].nstates

    @property
    def alpha(self) -> NDArray[np.float64]:
        """Orders of the closed-loop state ``[x_p, x_c]``."""
        return np.concatenate([self.plant.alpha, self.controller.alpha])

    def matrices(self, mode: int) -> LoopMatrices:
        """Closed-loop matrices for a plant mode (see :class:`LoopMatrices`)."""
        p = self.plant.subsystems[mode]
        c = self.controller
        Ap, Bp, Cp, Dp = np.asarray(p.A), np.asarray(p.B[:, 0]), np.asarray(p.C[0]), p.D
        npl, nc = Ap.shape[0], c.A.shape[0]
        den = 1.0 + c.D * Dp
        if den == 0:
            raise ModelError("algebraic loop 1 + D_c D_p = 0 is singular")
        g = 1.0 / den
        Ux = g * np.concatenate([-c.D * Cp, c.C])
        Uw = g * np.array([c.D + self.feedforward, -c.D, -c.D])
        Yx = np.concatenate([Cp, np.zeros(nc)]) + Dp * Ux
        Yw = Dp * Uw + np.array([0.0, 1.0, 0.0])
        Ex = -Yx
        Ew = np.array([1.0, 0.0, -1.0]) - Yw
        A = np.zeros((npl + nc, npl + nc))
        A[:npl, :npl] = Ap
        A[npl:, npl:] = c.A
        A[:npl] += np.outer(Bp, Ux)
        A[npl:] += np.outer(c.B, Ex)
        B = np.vstack([np.outer(Bp, Uw), np.outer(c.B, Ew)])
        if c.reset is None or c.reset.shaping is None:
            return LoopMatrices(A, B, Yx, Yw, Ux, Uw, Ex, Ew)
        row, ds = c.reset.trigger()  # e_s = C_s x_s + D_s e
        ES = ds * Ex + np.concatenate([np.zeros(npl), row])
        return LoopMatrices(A, B, Yx, Yw, Ux, Uw, Ex, Ew, ES, ds * Ew)

    def exogenous(self, t: NDArray[np.float64], left_end: bool = False) -> NDArray[np.float64]:
        """``w = [r, d, n]`` at times ``t``, shape ``(len(t), 3)``; optionally the last as a left limit."""
        w = np.empty((np.size(t), 3))
        for k, sig in enumerate((self.reference, self.disturbance, self.noise)):
            sig.into(t, w[:, k])
            if left_end and t.size and sig.breakpoints:  # elsewhere the left limit is the value
                w[-1, k] = sig.left(t[-1:])[0]
        return w

    def exogenous_at(self, t: float, left_end: bool = False) -> NDArray[np.float64]:
        """``w = [r, d, n]`` at one time ``t`` (s), or its left limit: :meth:`exogenous` for one
        point, without arrays per signal (the simulator asks twice at every event)."""
        sigs = (self.reference, self.disturbance, self.noise)
        return np.array([s.at(t, left_end and bool(s.breakpoints)) for s in sigs])

    @cached_property
    def breakpoints(self) -> tuple[float, ...]:
        """Times where an exogenous signal jumps (formed once: the simulator asks per segment)."""
        return tuple(
            sorted(set(self.reference.breakpoints + self.disturbance.breakpoints + self.noise.breakpoints))
        )

    def event_sources(self) -> list[EventSource]:
        """Everything that can interrupt this loop's flow: the reset condition, the switching rule,
        the jumps of the exogenous signals."""
        out: list[EventSource] = []
        if self.sampled:
            from frachybrid.hybrid.sampling import Sampler

            out.append(Sampler(self.controller.model.Ts, self.controller.model.runner()))
        if self.controller.reset is not None:
            out.append(self.controller.reset.condition)
        out.append(self.plant.rule)
        if self.breakpoints:
            out.append(Breakpoints(self.breakpoints))
        return out
