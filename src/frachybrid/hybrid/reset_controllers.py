"""Reset controllers in the paper's general form (eqs. (resetnonzero), (fracresetnonzero), (rcimp)).

``D^α x_r = A_r x_r + B_r e`` between resets, ``u = C_r x_r + D_r e``; at a reset
``x_r⁺ = A_R x_r + B_R v`` where the reset value ``v`` comes from a *reset map*
and the instants from a *reset condition*.  Conditions and maps are small
frozen objects, so new variants are added without touching the controller or the simulator:

* a condition is a :class:`ResetCondition`, an :class:`~frachybrid.hybrid.events.EventSource`
  that says when (``scheduled`` instants and/or an ``indicator``); its ``apply`` resets the
  controller through its map;
* a map is a :class:`ResetMap` with ``value(ctx)``.

The paper's particular strategies (general reset, Zheng et al., ...) live in
:mod:`frachybrid.paper`; :func:`reset_pi` is the one-state reset PI they are built on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError
from frachybrid.hybrid.events import BecomesTrue, Crossing, EventContext, EventSource, Outcome

__all__ = [
    "RESET_CONDITIONS",
    "RESET_MAPS",
    "CallableValue",
    "FixedInstants",
    "PredicateReset",
    "ResetCondition",
    "ResetContext",
    "ResetController",
    "ResetMap",
    "StateFeedbackValue",
    "ToValue",
    "ToZero",
    "VariableValue",
    "ZeroCrossing",
    "clegg",
    "pi_ci",
    "reset_pi",
]


# ----------------------------------------------------------------------------- conditions
class ResetCondition(EventSource):
    """Base class of reset conditions.

    Extension contract: override :meth:`~frachybrid.hybrid.events.EventSource.scheduled` and/or
    :meth:`~frachybrid.hybrid.events.EventSource.indicator`; :meth:`apply` resets the loop's
    controller with its :class:`ResetMap` (override it for a condition with its own effect).

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> import frachybrid as fh
    >>> from frachybrid.hybrid.events import Crossing
    >>> @dataclass(frozen=True)
    ... class OutputAbove(fh.ResetCondition):  # a new condition is one class
    ...     level: float = 0.8
    ...     def indicator(self, mode):
    ...         return Crossing("y", level=self.level, direction="rising")
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0, condition=OutputAbove())), 5.0, 1e-2)
    >>> len(r.reset_times) >= 1
    True
    """

    kind: ClassVar[str] = "reset"

    def apply(self, ctx: EventContext, payload: Any) -> Outcome:
        """``x_r⁺ = A_R x_r + B_R v`` with ``v`` from the controller's reset map."""
        ctrl = ctx.loop.controller.reset
        if ctrl is None:  # pragma: no cover - the simulator binds conditions of reset controllers only
            raise ModelError("a reset condition fired in a loop without a reset controller")
        n_p = ctx.loop.n_plant
        rc = ResetContext(
            ctx.t, float(ctx.signals["r"]), float(ctx.signals["e"]), ctx.state[n_p:], ctx.state[:n_p]
        )
        out = ctx.state.copy()
        out[n_p:] = ctrl.reset(rc)
        return Outcome(out, ctx.mode)


@dataclass(frozen=True)
class ZeroCrossing(ResetCondition):
    """Reset when the error crosses zero (or the shaped error ``C_s e``, see ``ResetController(shaping=)``).

    Parameters
    ----------
    direction : {"either", "rising", "falling"}
        Which sign changes count (``"rising"``: from negative to positive).
    signal : {"e", "e_s"}
        The signal watched: ``e``, or the shaped error ``e_s = C_s e`` (set by a
        :class:`ResetController` with a shaping filter; without one ``e_s`` is ``e``).

    A crossing needs a strict sign change between non-zero values, so an error
    that stays exactly at zero after a reset never re-fires.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.clegg(1.0, condition=fh.ZeroCrossing("rising"))  # reset only when e rises through 0
    """

    direction: Literal["either", "rising", "falling"] = "either"
    signal: Literal["e", "e_s"] = "e"

    def __post_init__(self) -> None:
        if not isinstance(self.direction, str) or self.direction not in ("either", "rising", "falling"):
            raise ModelError(f"direction must be 'either', 'rising' or 'falling', got {self.direction!r}")
        if not isinstance(self.signal, str) or self.signal not in ("e", "e_s"):
            raise ModelError(f"signal must be 'e' or 'e_s' (the shaped error), got {self.signal!r}")

    def indicator(self, mode: int) -> Crossing:
        """:attr:`signal` crossing zero in :attr:`direction` (detected in compiled code)."""
        return Crossing(self.signal, direction=self.direction)


#: Most reset instants a :class:`FixedInstants` condition may schedule in one run (a stated budget).
MAX_SCHEDULED = 1_000_000


@dataclass(frozen=True)
class FixedInstants(ResetCondition):
    """Reset at ``t_k = offset + k·period`` seconds (``k >= 1``), or at explicit ``times``.

    Parameters
    ----------
    period : float, optional
        Reset period (s, ``> 0``).
    offset : float
        Shift of the periodic instants (s).
    times : tuple of float
        Explicit reset instants (s).

    Examples
    --------
    >>> import frachybrid as fh
    >>> fh.FixedInstants(period=0.5).instants(2.0)
    [0.5, 1.0, 1.5]
    """

    period: float | None = None
    offset: float = 0.0
    times: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.period is not None:
            object.__setattr__(self, "period", _checks.positive(self.period, "period (s)"))
        object.__setattr__(self, "offset", _checks.real(self.offset, "offset (s)"))
        times = _checks.real_array(self.times, "times (s)", ndim=1)
        object.__setattr__(self, "times", tuple(times.tolist()))
        if self.period is None and not self.times:
            raise ModelError("FixedInstants needs a period or explicit times")

    def scheduled(self, t_final: float, n_modes: int) -> list[tuple[float, Any]]:
        """The reset instants inside the horizon."""
        return [(t, None) for t in self.instants(t_final)]

    def instants(self, t_final: float) -> list[float]:
        """All reset instants in ``(0, t_final)``.

        Counted before they are made: more than :data:`MAX_SCHEDULED` instants (a period of 1e-300 s,
        an offset of -1e308 s) raise a :class:`~frachybrid.ModelError` naming the period.
        """
        out = [t for t in self.times if 0 < t < t_final]
        if self.period is not None:
            p, off = float(self.period), float(self.offset)
            end = t_final - 1e-12 * t_final
            x_lo, x_hi = -off / p, (end - off) / p
            count = 0.0 if off + p >= end else math.inf
            if count and math.isfinite(x_lo) and math.isfinite(x_hi):
                k_lo = max(1.0, math.floor(x_lo) + 1.0)  # the first k with off + k p > 0
                k_hi = math.ceil(x_hi) - 1.0  # the last k with off + k p < end
                count = k_hi - k_lo + 1.0
            if count > MAX_SCHEDULED:
                many = f"{count:.3g}" if math.isfinite(count) else "too many"
                raise ModelError(
                    f"FixedInstants: period {p:g} s (offset {off:g} s) gives {many} reset instants "
                    f"before t_final = {t_final:g} s, more than MAX_SCHEDULED = {MAX_SCHEDULED:.0e}"
                )
            if count > 0:
                ks = np.arange(k_lo, k_hi + 1.0)
                ts = off + ks * p
                out.extend(ts[(ts > 0) & (ts < end)].tolist())
        return sorted(set(out))


@dataclass(frozen=True)
class PredicateReset(ResetCondition):
    """Reset when ``fn(t, signals)`` becomes True (evaluated per step; located to the step).

    ``signals`` holds ``r, y, u, e, d, n`` at the step.

    Parameters
    ----------
    fn : callable
        ``fn(t, signals) -> bool`` with ``t`` in seconds and ``signals`` the loop signals at ``t``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.clegg(1.0, condition=fh.PredicateReset(lambda t, s: s["y"] > 0.9))
    >>> r = fh.simulate(fh.Loop("1/(s+1)", C), 5.0, 1e-2)
    >>> len(r.reset_times) >= 1
    True
    """

    fn: Callable[[float, dict[str, float]], bool]

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ModelError(f"PredicateReset.fn must be callable, got {type(self.fn).__name__}")

    def indicator(self, mode: int) -> BecomesTrue:
        """The predicate turning true."""
        return BecomesTrue(self.fn)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- maps
@dataclass(frozen=True)
class ResetContext:
    """What a reset map may use: time, reference, error, controller and plant states.

    Parameters
    ----------
    t : float
        Time of the reset (s).
    r, e : float
        Reference and error at ``t``.
    x_r : ndarray
        Controller states just before the reset.
    x_p : ndarray
        Plant states (output coordinates).

    Examples
    --------
    >>> import numpy as np
    >>> import frachybrid as fh
    >>> C = fh.clegg(1.0)
    >>> C.reset(fh.ResetContext(t=1.0, r=2.0, e=0.0, x_r=np.array([0.7]), x_p=np.zeros(1)))
    array([0.])
    """

    t: float
    r: float
    e: float
    x_r: NDArray[np.float64]
    x_p: NDArray[np.float64]


class ResetMap:
    """Base class: ``value(ctx)`` returns ``v`` in ``x_r⁺ = A_R x_r + B_R v``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> class Half(fh.ResetMap):  # a new reset map is one class: v = r / 2
    ...     def value(self, ctx):
    ...         return 0.5 * ctx.r
    >>> C = fh.ResetController(0.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), Half())
    """

    def value(self, ctx: ResetContext) -> float:
        """The reset value ``v``."""
        raise NotImplementedError


@dataclass(frozen=True)
class ToZero(ResetMap):
    """``v = 0`` (classic reset).

    Examples
    --------
    >>> import frachybrid as fh
    >>> fh.clegg(1.0).reset_map  # the classic reset: x_r+ = 0
    ToZero()
    """

    def value(self, ctx: ResetContext) -> float:
        """Zero."""
        return 0.0


@dataclass(frozen=True)
class ToValue(ResetMap):
    """``v = K r / (n_reset c_r)`` — reset to a non-zero value (eq. (resetnonzero)).

    Parameters
    ----------
    K : float
        Gain on the reference.
    n_reset : int
        Number of reset states ``n_R``.
    c_r : float
        Output gain ``c_r`` of each reset state.

    Examples
    --------
    >>> import numpy as np
    >>> import frachybrid as fh
    >>> ctx = fh.ResetContext(t=1.0, r=2.0, e=0.0, x_r=np.zeros(1), x_p=np.zeros(1))
    >>> fh.ToValue(0.5, 1, 2.0).value(ctx)  # K r / (n_R c_r) = 0.5 · 2 / 2
    0.5
    """

    K: float
    n_reset: int
    c_r: float

    def __post_init__(self) -> None:
        _check_value_map(self)

    def value(self, ctx: ResetContext) -> float:
        """``K r / (n_reset c_r)``."""
        return self.K * ctx.r / (self.n_reset * self.c_r)


@dataclass(frozen=True)
class VariableValue(ResetMap):
    """``v = (K r - D_r e(t_k)) / (n_R c_r)``: variable value at fixed instants (eq. (fracresetnonzero)).

    Parameters
    ----------
    K : float
        Gain on the reference.
    n_reset : int
        Number of reset states ``n_R``.
    c_r : float
        Output gain ``c_r`` of each reset state.
    D_r : float
        The controller's feedthrough.

    Examples
    --------
    >>> import numpy as np
    >>> import frachybrid as fh
    >>> ctx = fh.ResetContext(t=1.0, r=2.0, e=0.4, x_r=np.zeros(1), x_p=np.zeros(1))
    >>> fh.VariableValue(0.5, 1, 2.0, 1.0).value(ctx)  # (0.5 · 2 - 1 · 0.4) / 2
    0.3
    """

    K: float
    n_reset: int
    c_r: float
    D_r: float

    def __post_init__(self) -> None:
        _check_value_map(self)
        object.__setattr__(self, "D_r", _checks.real(self.D_r, "D_r"))

    def value(self, ctx: ResetContext) -> float:
        """``(K r - D_r e) / (n_reset c_r)``."""
        return (self.K * ctx.r - self.D_r * ctx.e) / (self.n_reset * self.c_r)


@dataclass(frozen=True)
class StateFeedbackValue(ResetMap):
    """``v = E · x_p + G r`` (Zheng et al., the paper's eq. (rcimp)); ``x_p`` in output coordinates.

    Parameters
    ----------
    E : tuple of float
        Gains on the plant states (output coordinates).
    G : float
        Gain on the reference.

    Examples
    --------
    >>> import numpy as np
    >>> import frachybrid as fh
    >>> ctx = fh.ResetContext(t=1.0, r=2.0, e=0.0, x_r=np.zeros(1), x_p=np.array([0.5]))
    >>> round(fh.StateFeedbackValue((0.1,), 0.2).value(ctx), 12)  # 0.1 · 0.5 + 0.2 · 2
    0.45
    """

    E: tuple[float, ...]
    G: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "E", tuple(_checks.real_array(self.E, "E", ndim=1).tolist()))
        object.__setattr__(self, "G", _checks.real(self.G, "G"))

    def value(self, ctx: ResetContext) -> float:
        """``E x_p + G r``."""
        if len(self.E) != ctx.x_p.size:
            raise ModelError(f"E has {len(self.E)} entries but the plant has {ctx.x_p.size} states")
        return float(np.dot(self.E, ctx.x_p) + self.G * ctx.r)


@dataclass(frozen=True)
class CallableValue(ResetMap):
    """``v = fn(ctx)`` for a user function of a :class:`ResetContext`.

    Parameters
    ----------
    fn : callable
        ``fn(ctx) -> float``: the reset value ``v`` from a :class:`ResetContext`.

    Examples
    --------
    >>> import numpy as np
    >>> import frachybrid as fh
    >>> m = fh.CallableValue(lambda ctx: 0.1 * ctx.r)
    >>> m.value(fh.ResetContext(t=1.0, r=2.0, e=0.0, x_r=np.zeros(1), x_p=np.zeros(1)))
    0.2
    """

    fn: Callable[[ResetContext], float]

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ModelError(f"CallableValue.fn must be callable, got {type(self.fn).__name__}")

    def value(self, ctx: ResetContext) -> float:
        """Call the user function."""
        return float(self.fn(ctx))


#: Reset conditions a scenario file names (``[controller.condition] kind``), by that name.  The
#: scenario schema, :func:`frachybrid.scenario.build`, the sampled controller
#: (:mod:`frachybrid.discrete.reset`) and the C generator cover each (``tests/test_registries.py``);
#: :class:`PredicateReset` takes a Python function and stays in Python.
RESET_CONDITIONS: dict[str, type[ResetCondition]] = {
    "zero_crossing": ZeroCrossing,
    "periodic": FixedInstants,
    "instants": FixedInstants,
}
#: Reset maps a scenario file names (``[controller.reset] kind``), by that name (covered as above;
#: :class:`CallableValue` takes a Python function and stays in Python).
RESET_MAPS: dict[str, type[ResetMap]] = {
    "zero": ToZero,
    "value": ToValue,
    "variable": VariableValue,
    "state_feedback": StateFeedbackValue,
}


def _check_value_map(m: Any) -> None:
    object.__setattr__(m, "K", _checks.real(m.K, "K"))
    object.__setattr__(m, "n_reset", _checks.integer(m.n_reset, "n_reset", low=1))
    c_r = _checks.real(m.c_r, "c_r")
    if c_r == 0.0:
        raise ModelError("c_r must be non-zero (the reset value is divided by it)")
    object.__setattr__(m, "c_r", c_r)


# ----------------------------------------------------------------------------- controller
def _arr(name: str, v: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    a = _checks.real_array(v, name, shape=shape)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ResetController:
    """A (fractional) reset controller.

    Parameters
    ----------
    A_r, B_r, C_r, D_r : array_like
        ``D^α x_r = A_r x_r + B_r e``, ``u = C_r x_r + D_r e``.
    alpha : float or array_like
        Order of each controller state, in (0, 2].
    condition : ZeroCrossing, FixedInstants or PredicateReset
    reset_map : ResetMap
    A_R : array_like, optional
        Partial-reset matrix (default zeros: every state reset).
    B_R : array_like, optional
        Where ``v`` enters (default: ones on the reset states).
    feedforward : float
        Static gain ``K`` added as ``u += K r`` at all times (reset PI with feedforward).
    name : str
    shaping : model, optional
        A proper shaping filter ``C_s(s)`` in the reset-trigger path: a :class:`ZeroCrossing`
        condition then fires at the zero crossings of ``e_s = C_s e`` instead of ``e``.  Its
        states (never reset) follow the controller's in the simulated state, ``[x_r, x_s]``
        (:meth:`augmented`); a string, transfer function or python-control model (kept as a
        :class:`~frachybrid.FractionalTransferFunction`).

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, A_R=0.5)  # a first-order reset element keeping half
    >>> C.reset_mask.tolist()
    [True]
    """

    A_r: NDArray[np.float64]
    B_r: NDArray[np.float64]
    C_r: NDArray[np.float64]
    D_r: float
    alpha: NDArray[np.float64]
    condition: Any
    reset_map: ResetMap
    A_R: NDArray[np.float64]
    B_R: NDArray[np.float64]
    feedforward: float = 0.0
    name: str = field(default="reset controller")
    shaping: Any = None
    _shaping_ss: Any = field(default=None, repr=False)

    def __init__(
        self,
        A_r: ArrayLike,
        B_r: ArrayLike,
        C_r: ArrayLike,
        D_r: float,
        alpha: ArrayLike = 1.0,
        condition: Any = None,
        reset_map: ResetMap | None = None,
        A_R: ArrayLike | None = None,
        B_R: ArrayLike | None = None,
        feedforward: float = 0.0,
        name: str = "reset controller",
        shaping: Any = None,
    ) -> None:
        A = np.atleast_2d(_checks.real_array(A_r, "A_r"))
        n = A.shape[0]
        if A.ndim != 2 or A.shape != (n, n) or n == 0:
            raise ModelError(f"A_r must be a non-empty square matrix, got shape {A.shape}")
        object.__setattr__(self, "A_r", _arr("A_r", A, (n, n)))
        object.__setattr__(self, "B_r", _arr("B_r", B_r, (n,)))
        object.__setattr__(self, "C_r", _arr("C_r", C_r, (n,)))
        object.__setattr__(self, "D_r", _checks.real(D_r, "D_r"))
        al_in = _checks.real_array(alpha, "alpha")
        if al_in.size not in (1, n):
            raise ModelError(f"alpha: expected 1 or {n} orders, got {al_in.size}")
        al = np.array([_checks.order(a, "alpha") for a in np.broadcast_to(al_in.ravel(), (n,))])
        al.setflags(write=False)
        object.__setattr__(self, "alpha", al)
        cond = ZeroCrossing() if condition is None else condition
        if not isinstance(cond, ResetCondition):
            raise ModelError(
                "condition must be a ResetCondition (ZeroCrossing, FixedInstants, PredicateReset, ...), "
                f"got {cond!r}"
            )
        object.__setattr__(self, "condition", cond)
        rm = ToZero() if reset_map is None else reset_map
        if not isinstance(rm, ResetMap):
            raise ModelError(f"reset_map must be a ResetMap, got {type(rm).__name__}")
        object.__setattr__(self, "reset_map", rm)
        object.__setattr__(self, "A_R", _arr("A_R", np.zeros((n, n)) if A_R is None else A_R, (n, n)))
        if B_R is None:
            reset_states = ~np.any(self.A_R != 0, axis=1)
            B_R = reset_states.astype(float)
        object.__setattr__(self, "B_R", _arr("B_R", B_R, (n,)))
        object.__setattr__(self, "feedforward", _checks.real(feedforward, "feedforward"))
        if not isinstance(name, str):
            raise ModelError(f"name must be a string, got {type(name).__name__}")
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "shaping", None if shaping is None else shaping_filter(shaping))
        if self.shaping is not None:
            from frachybrid.models.statespace import realize

            if not isinstance(cond, ZeroCrossing):
                raise ModelError(
                    f"shaping: a shaping filter shapes the zero-crossing trigger; the condition is "
                    f"{type(cond).__name__}"
                )
            object.__setattr__(self, "_shaping_ss", realize(self.shaping))
        if isinstance(cond, ZeroCrossing):  # the trigger watched: C_s e with a shaping filter, else e
            want: Literal["e", "e_s"] = "e" if self.shaping is None else "e_s"
            if cond.signal != want:
                object.__setattr__(self, "condition", replace(cond, signal=want))

    @property
    def nstates(self) -> int:
        """Number of controller states."""
        return int(self.A_r.shape[0])

    @property
    def reset_mask(self) -> NDArray[np.bool_]:
        """Which controller states a reset changes (``A_R`` rows unlike the identity's, or ``B_R != 0``)."""
        return np.asarray(np.any(np.eye(self.nstates) != self.A_R, axis=1) | (self.B_R != 0))

    def reset(self, ctx: ResetContext) -> NDArray[np.float64]:
        """``x_r⁺ = A_R x_r + B_R v`` (shaping-filter states, after the ``n`` controller states in
        ``ctx.x_r``, are never reset)."""
        n = self.nstates
        head = np.asarray(self.A_R @ ctx.x_r[:n] + self.B_R * self.reset_map.value(ctx), dtype=float)
        return head if ctx.x_r.size == n else np.concatenate([head, ctx.x_r[n:]])

    def with_shaping(self, shaping: Any) -> ResetController:
        """The same controller with the shaping filter ``C_s`` in its reset-trigger path (None: without).

        Examples
        --------
        >>> import frachybrid as fh
        >>> C = fh.fore(1.0).with_shaping("(s/2+1)/(s/20+1)")  # reset at zero crossings of a lead of e
        >>> C.augmented()[0].shape
        (2, 2)
        """
        return ResetController(
            self.A_r,
            self.B_r,
            self.C_r,
            self.D_r,
            self.alpha,
            self.condition,
            self.reset_map,
            self.A_R,
            self.B_R,
            self.feedforward,
            self.name,
            shaping,
        )

    def augmented(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float, NDArray[np.float64]]:
        """``(A, B, C, D, alpha)`` of the state ``[x_r, x_s]`` (controller, then shaping filter): the
        controller as simulated.  Without a shaping filter, the controller's own matrices."""
        if self.shaping is None:
            return self.A_r, self.B_r, self.C_r, self.D_r, self.alpha
        S, n = self._shaping_ss, self.nstates
        m = S.nstates
        A = np.zeros((n + m, n + m))
        A[:n, :n], A[n:, n:] = self.A_r, S.A
        B = np.concatenate([self.B_r, np.asarray(S.B)[:, 0]])
        C = np.concatenate([self.C_r, np.zeros(m)])
        return A, B, C, self.D_r, np.concatenate([self.alpha, S.alpha])

    def trigger(self) -> tuple[NDArray[np.float64], float]:
        """``(row on [x_r, x_s], gain on e)`` of the reset-trigger signal ``e_s = C_s x_s + D_s e``
        (``(0, 1)``, i.e. ``e`` itself, without a shaping filter)."""
        n = self.nstates
        if self.shaping is None:
            return np.zeros(n), 1.0
        S = self._shaping_ss
        return np.concatenate([np.zeros(n), np.asarray(S.C)[0]]), float(S.D)

    def base(self) -> Any:
        """The base linear controller (no resets) as a transfer function ``C_r (s^α - A_r)^{-1} B_r + D_r``.

        Independent states (diagonal ``A_r``) give a sum of first-order terms; coupled states of one
        common order ``α`` give the rational function of ``λ = s^α`` of the state space (by
        ``scipy.signal.ss2tf``).  Coupled states of different orders have no such form and are
        refused: use ``fh.FractionalStateSpace(A_r, B_r, C_r, D_r, alpha)``, whose frequency
        response is exact.

        Returns
        -------
        FractionalTransferFunction

        Examples
        --------
        >>> import frachybrid as fh
        >>> G = fh.sore(2.0, 0.5).base()  # 4/(s² + 2 s + 4)
        >>> bool(abs(G.freqresp([2.0])[0] + 1j) < 1e-12)  # -j at ω = ω_r
        True
        """
        from frachybrid.models.transfer import FractionalTransferFunction

        if np.any(self.A_r - np.diag(np.diag(self.A_r))):
            if np.any(self.alpha != self.alpha[0]):
                raise ModelError(
                    "base(): coupled states (A_r not diagonal) of different orders "
                    f"{self.alpha.tolist()} have no transfer function in one power of s; use "
                    "FractionalStateSpace(A_r, B_r, C_r, D_r, alpha)"
                )
            from scipy.signal import ss2tf

            num, den = ss2tf(self.A_r, self.B_r[:, None], self.C_r[None, :], [[self.D_r]])
            a, n = float(self.alpha[0]), self.nstates

            def terms(p: Any) -> tuple[tuple[float, float], ...]:
                return tuple((float(c), a * (n - i)) for i, c in enumerate(p) if c != 0) or ((0.0, 0.0),)

            return FractionalTransferFunction(terms(np.ravel(num)), terms(np.ravel(den)))
        K = FractionalTransferFunction(((self.D_r, 0.0),))
        for i in range(self.nstates):
            term = FractionalTransferFunction(
                ((self.C_r[i] * self.B_r[i], 0.0),), ((1.0, self.alpha[i]), (-self.A_r[i, i], 0.0))
            )
            K = K + term
        return K


def shaping_filter(model: Any) -> Any:
    """A proper shaping filter as a transfer function (no delay, not a static gain)."""
    from frachybrid.models.transfer import as_ftf

    G = as_ftf(model, "shaping")
    if G.delay:
        raise ModelError(f"shaping: a delay (θ = {G.delay:g} s) is not supported in the reset trigger")
    if G.relative_degree < 0:
        raise ModelError(
            f"shaping: the filter {G} is improper (relative degree {G.relative_degree:g} < 0): it "
            "cannot be realised; add poles"
        )
    if all(q == 0 for _, q in G.num) and all(q == 0 for _, q in G.den):
        raise ModelError(f"shaping: {G} is a static gain; a gain does not move zero crossings (omit it)")
    return G


# ----------------------------------------------------------------------------- conveniences
def _check_pos(name: str, v: Any) -> float:
    return _checks.positive(v, name)


def reset_pi(
    kp: float,
    ti: float,
    alpha: float = 1.0,
    condition: Any = None,
    reset_map: ResetMap | None = None,
    feedforward: float = 0.0,
    name: str = "reset PI",
) -> ResetController:
    """One-state reset PI ``u = k_p e + (k_p/τ_i) x``, ``D^α x = e``, reset by a condition and a map.

    The base of every strategy of the paper's Table II (see :mod:`frachybrid.paper`).

    Parameters
    ----------
    kp : float
        Proportional gain.
    ti : float
        Integral time in seconds (``> 0``).
    alpha : float
        Order of the integrator, in (0, 2].
    condition : ResetCondition, optional
        Default :class:`ZeroCrossing`.
    reset_map : ResetMap, optional
        Default :class:`ToZero`.
    feedforward : float
        Static gain ``K`` with ``u += K r``.
    name : str
        Name in results.

    Examples
    --------
    >>> reset_pi(0.08, 8 / 3 * 1e-4).C_r
    array([300.])
    """
    kp = _checks.real(kp, "kp")
    ti = _check_pos("ti", ti)
    alpha = _checks.order(alpha, "alpha")
    return ResetController(
        0.0, 1.0, kp / ti, kp, alpha, condition, reset_map, feedforward=feedforward, name=name
    )


def clegg(ki: float = 1.0, alpha: float = 1.0, condition: Any = None) -> ResetController:
    """Clegg integrator CI (``alpha = 1``) or CI^α: ``D^α x = e``, ``u = ki x``, reset to 0 at ``e = 0``.

    Parameters
    ----------
    ki : float
        Integral gain.
    alpha : float
        Order in (0, 2].
    condition : reset condition, optional
        Default :class:`ZeroCrossing` (either direction).

    Examples
    --------
    >>> clegg(2.0).C_r
    array([2.])
    """
    ki = _checks.real(ki, "ki")
    alpha = _checks.order(alpha, "alpha")
    return ResetController(0.0, 1.0, ki, 0.0, alpha, condition, ToZero(), name=f"CI^{alpha:g}")


def pi_ci(kp: float, ti: float, p_reset: float, alpha: float = 1.0, condition: Any = None) -> ResetController:
    """PI^α + CI^α (the paper's eq. (controlFPICI)).

    ``R = k_p (1 + (1 - P_reset)/(τ_i s^α) + P_reset CI^α / τ_i)``: two states with
    ``D^α x_i = e``; ``x_1`` (the PI^α integrator) is never reset, ``x_2`` (the
    CI^α) is reset to 0.  ``C_r = k_p [(1 - P_reset)/τ_i, P_reset/τ_i]``,
    ``D_r = k_p``, ``A_R = diag(1, 0)``.  (The paper prints
    ``C_r = [0, k_p/τ_i]``, which does not reproduce its own eq. (controlFPICI);
    this form does.)  ``p_reset = 1`` gives the PCI^α (one state), ``p_reset = 0`` the PI^α.

    Parameters
    ----------
    kp : float
        Proportional gain ``k_p``.
    ti : float
        Integral time ``τ_i`` in seconds (``> 0``).
    p_reset : float
        Fraction of the integral action that is reset, in [0, 1].
    alpha : float
        Order of both integrators, in (0, 2].
    condition : reset condition, optional
        Default :class:`ZeroCrossing`.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.pi_ci(1.0, 0.5, 0.6)  # 60 % of the integral action reset at e = 0
    >>> C.nstates, C.A_R.tolist()
    (2, [[1.0, 0.0], [0.0, 0.0]])
    """
    kp = _checks.real(kp, "kp")
    ti = _check_pos("ti", ti)
    p_reset = _checks.real(p_reset, "p_reset", low=0.0, high=1.0)
    alpha = _checks.order(alpha, "alpha")
    if p_reset == 1.0:  # the PI^α state would be unobservable: the PCI^α alone
        return reset_pi(kp, ti, alpha, condition, ToZero(), name=f"PCI^{alpha:g}")
    C = [kp * (1 - p_reset) / ti, kp * p_reset / ti]
    return ResetController(
        np.zeros((2, 2)),
        [1.0, 1.0],
        C,
        kp,
        alpha,
        condition,
        ToZero(),
        A_R=np.diag([1.0, 0.0]),
        B_R=[0.0, 1.0],
        name=f"PI^{alpha:g}+CI^{alpha:g}",
    )
