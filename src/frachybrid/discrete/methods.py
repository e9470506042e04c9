"""Discretisation methods for fractional operators: each turns ``s^q`` into a discrete filter.

Every method is a small frozen dataclass, chosen by instance or by its registered name
(:func:`get_discretization`).  The accuracy each one claims for ``s^{±α}``, measured by
:meth:`DiscreteController.error_report` for α ∈ {0.3, 0.5, 0.71, 1.5} at the default order and
asserted by ``tests/discrete`` (``ω_N = π/T``; the errors grow in proportion to α):

==================== =========================== ============== ===============
method               band                        gain error     phase error
==================== =========================== ============== ===============
``oustaloup-tustin`` ``[ω_N·1e-4, ω_N/4]``        ≤ 0.55 α dB    ≤ 1.3 α deg
``tustin-cfe``       ``[ω_N/20, ω_N/4]``          ≤ 0.5 α dB     ≤ 4.2 α deg
``al-alaoui-cfe``    ``[ω_N/20, ω_N/4]``          ≤ 0.15 α dB    ≤ 17.5 α deg
``gl``               ``[ω_N·1e-3, ω_N/4]``        ≤ 0.9 α dB     ≤ 22.6 α deg
==================== =========================== ============== ===============

``oustaloup-tustin`` is :func:`~frachybrid.discretize`'s default: every Table I controller whose
corner frequencies lie at or below ``ω_N/10`` follows ``K(jω)`` within 1 dB and 3° over
``[ω_N·1e-4, ω_N/4]`` (asserted by ``tests/discrete`` over random controllers of every family,
orders in (0, 2), gains over four decades and sampling periods over six: worst 0.998 dB, 2.7°).
Faster corners meet Tustin's frequency warping: a PID whose zeros sit at ``ω_N/4`` is off by up
to 8° there, whatever the method.  The CFE methods are accurate
only near Nyquist (at ``ω_N·1e-4`` Tustin-CFE is 19 dB and 60° off for the vehicle's FPI).

``"tustin-cfe"`` (:class:`TustinCFE`)
    ``s ≈ (2/T)(1 - z⁻¹)/(1 + z⁻¹)``; the fractional power ``((1 - x)/(1 + x))^φ`` (``x = z⁻¹``) by its
    continued-fraction expansion truncated to a rational of degree ``order`` (the convergent equals
    the ``[order/order]`` Padé approximant, computed from the exact Taylor series).  Poles and zeros
    interlace on the real axis inside the unit circle (stable, minimum phase).  Accurate near
    Nyquist; below ``ω_N/20`` the error grows (the expansion converges slowly near the branch
    point at ``z = 1``): use ``oustaloup-tustin`` for loops whose crossover is far below Nyquist.
``"al-alaoui-cfe"`` (:class:`AlAlaouiCFE`)
    The same with Al-Alaoui's operator ``s ≈ (8/(7T))(1 - z⁻¹)/(1 + z⁻¹/7)``: a better gain near
    Nyquist, a worse phase, a real pole at ``z = -1/7`` for the differentiators.
``"oustaloup-tustin"`` (:class:`OustaloupTustin`)
    The Oustaloup filter of each fractional power over a band (default ``(ω_N·1e-6, 100 ω_N)``: two
    decades past each end of the accuracy band, where the filter's edges no longer bend the phase),
    mapped with the bilinear transform prewarped at ``prewarp`` rad/s; integer powers by the same
    prewarped operator.  Accurate from the band's lower edge up to about ``ω_N/4``, where Tustin's
    frequency warping (a gain error, no phase error for a pure power) takes over.
``"gl"`` (:class:`GLDiscretization`)
    Grünwald–Letnikov: ``D^q e(t_k) ≈ T^{-q} Σ_{j=0}^{L} w_j^{(q)} e_{k-j}`` over a window of
    ``L = window`` samples (the short-memory principle).  First order in ``T`` (a phase lag of
    ``α ωT/2``); for ``q > 0`` and ``|e| <= M`` the truncation error is at most
    ``M (L T)^{-q} / |Γ(1 - q)|`` (:meth:`GLDiscretization.truncation_bound`).  Stored as two tap
    vectors (an ARX filter with ``L + 1`` taps), not as second-order sections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError

__all__ = [
    "DISCRETIZATION_METHODS",
    "AlAlaouiCFE",
    "DiscretizationMethod",
    "GLDiscretization",
    "OustaloupTustin",
    "TustinCFE",
    "get_discretization",
]


class DiscretizationMethod:
    """Base class: ``name`` is the registered name; ``form`` is ``"sos"`` or ``"taps"``."""

    name: ClassVar[str] = "method"
    form: ClassVar[str] = "sos"


def _power_series(p: float, c: float, n: int) -> NDArray[np.float64]:
    """Taylor coefficients (ascending) of ``((1 - x)/(1 + c x))^p`` up to ``x^n``."""
    from scipy.special import binom

    k = np.arange(n + 1)
    a = binom(p, k) * (-1.0) ** k
    b = binom(-p, k) * c**k
    return np.convolve(a, b)[: n + 1]


def operator_power(
    g: float, num: NDArray[np.float64], den: NDArray[np.float64], m: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(g num(z⁻¹)/den(z⁻¹))^m`` as ``(b, a)`` ascending in ``z⁻¹`` (``m`` any integer)."""
    b, a = np.array([1.0]), np.array([1.0])
    top, bot = (num, den) if m > 0 else (den, num)
    for _ in range(abs(m)):
        b, a = np.convolve(b, top), np.convolve(a, bot)
    return b * g**m, a


@dataclass(frozen=True)
class _CFE(DiscretizationMethod):
    order: int = 5
    c: ClassVar[float] = 1.0
    scale: ClassVar[float] = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "order", _checks.integer(self.order, "order", low=1, high=12))

    def operator(self, Ts: float) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        """``s ≈ g (num(z⁻¹)/den(z⁻¹))``: gain and coefficient arrays (ascending in ``z⁻¹``)."""
        return self.scale / Ts, np.array([1.0, -1.0]), np.array([1.0, self.c])

    def fractional(self, phi: float, Ts: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``s^phi`` (``|phi| < 1``) as ``(b, a)`` ascending in ``z⁻¹``: the CFE/Padé convergent."""
        from scipy.interpolate import pade

        n = self.order
        p, q = pade(_power_series(phi, self.c, 2 * n), n, n)
        b = p.coeffs[::-1] * (self.scale / Ts) ** phi
        a = q.coeffs[::-1]
        return b / a[0], a / a[0]

    def integer(self, m: int, Ts: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``s^m`` (``m`` a non-zero integer) as ``(b, a)``: the operator to the power ``m``."""
        return operator_power(*self.operator(Ts), m)


@dataclass(frozen=True)
class TustinCFE(_CFE):
    """Tustin generating function with a CFE of the fractional power, to degree ``order``."""

    name: ClassVar[str] = "tustin-cfe"


@dataclass(frozen=True)
class AlAlaouiCFE(_CFE):
    """Al-Alaoui generating function with a CFE of the fractional power, to degree ``order``."""

    name: ClassVar[str] = "al-alaoui-cfe"
    c: ClassVar[float] = 1.0 / 7.0
    scale: ClassVar[float] = 8.0 / 7.0


@dataclass(frozen=True)
class OustaloupTustin(DiscretizationMethod):
    """Oustaloup filters of order ``order`` on ``band`` (rad/s), then Tustin prewarped at ``prewarp``.

    ``band`` defaults to ``(ω_N·1e-6, 100 ω_N)`` (``ω_N = π/T``: both filter edges two decades past
    the accuracy band ``[ω_N·1e-4, ω_N/4]``, where they no longer bend its phase; the upper edge
    lies above Nyquist, where the bilinear map compresses it), ``order`` to 6 (13 poles over the
    eight decades) and ``prewarp`` to the band's geometric centre
    or ``ω_N/10``, whichever is lower (Tustin is then exact to ``(ωT)²/12`` well below Nyquist,
    where a controller's zeros make the relative error sensitive); a prewarp frequency at or past
    Nyquist is an error.
    """

    order: int = 6
    band: tuple[float, float] | None = None
    prewarp: float | None = None
    name: ClassVar[str] = "oustaloup-tustin"

    def __post_init__(self) -> None:
        object.__setattr__(self, "order", _checks.integer(self.order, "order", low=1, high=40))
        if self.band is not None:
            from frachybrid.approximation.oustaloup import BAND_RANGE

            lo = _checks.real(self.band[0], "band[0] (rad/s)", low=BAND_RANGE[0], high=BAND_RANGE[1])
            hi = _checks.real(self.band[1], "band[1] (rad/s)", low=BAND_RANGE[0], high=BAND_RANGE[1])
            if lo >= hi:
                raise ModelError(f"band must be (low, high) with low < high, got {self.band}")
            object.__setattr__(self, "band", (lo, hi))
        if self.prewarp is not None:
            object.__setattr__(self, "prewarp", _checks.positive(self.prewarp, "prewarp (rad/s)"))

    def resolved(self, Ts: float) -> tuple[float, float, float]:
        """``(w_b, w_h, prewarp)`` for this sampling period."""
        wn = math.pi / Ts
        lo, hi = self.band if self.band is not None else (wn * 1e-6, wn * 100)
        pw = self.prewarp if self.prewarp is not None else min(math.sqrt(lo * hi), wn / 10)
        if pw >= wn:
            raise ModelError(f"prewarp {pw:g} rad/s is at or past Nyquist π/Ts = {wn:g} rad/s")
        return lo, hi, pw


@dataclass(frozen=True)
class GLDiscretization(DiscretizationMethod):
    """Grünwald–Letnikov over a window of ``window`` samples (the short-memory principle).

    Parameters
    ----------
    window : int
        Samples of history kept, ``L`` (1 to 10⁶; default 1000).

    Examples
    --------
    >>> m = GLDiscretization(window=3)
    >>> [abs(float(w)) for w in m.weights(1.0, 1.0)]  # D¹: the backward difference 1, -1, then zeros
    [1.0, 1.0, 0.0, 0.0]
    """

    window: int = 1000
    name: ClassVar[str] = "gl"
    form: ClassVar[str] = "taps"

    def __post_init__(self) -> None:
        object.__setattr__(self, "window", _checks.integer(self.window, "window", low=1, high=10**6))

    def weights(self, q: float, Ts: float) -> NDArray[np.float64]:
        """``T^{-q} w_j^{(q)}``, ``j = 0..window``: ``w_j = (-1)^j binom(q, j)`` by the recurrence."""
        w = np.empty(self.window + 1)
        w[0] = 1.0
        for j in range(1, self.window + 1):
            w[j] = w[j - 1] * (1.0 - (q + 1.0) / j)
        return w * Ts ** (-q)

    def truncation_bound(self, q: float, Ts: float, bound: float = 1.0) -> float:
        """Truncation error bound of ``D^q`` (``q > 0``) for ``|e| <= bound``.

        The dropped taps are ``w_j``, ``j > L``; for ``q > 0`` they all have one sign and sum to
        ``-Σ_{j<=L} w_j = -(-1)^L binom(q - 1, L)`` (the partial sums of ``(1 - x)^q`` at ``x = 1``),
        so the error is at most ``M T^{-q} |binom(q - 1, L)|``: exact for an error signal held at
        ``±M`` on the dropped lags.  (The asymptote ``(L T)^{-q}/|Γ(1 - q)|`` is below it: 1.77 times
        for ``1 < q < 2`` at ``L = 1``.)  Integer ``q`` has finitely many taps: the bound is 0 once
        ``L >= q``.
        """
        from scipy.special import binom

        if q <= 0:
            return math.inf
        return float(bound * Ts ** (-q) * abs(binom(q - 1.0, self.window)))


DISCRETIZATION_METHODS: dict[str, type[DiscretizationMethod]] = {
    m.name: m for m in (TustinCFE, AlAlaouiCFE, OustaloupTustin, GLDiscretization)
}


def get_discretization(method: Any, order: int | None = None) -> DiscretizationMethod:
    """A method from an instance or a registered name (``order`` sets the CFE/Oustaloup order or the
    GL window).

    Examples
    --------
    >>> get_discretization("oustaloup-tustin")
    OustaloupTustin(order=6, band=None, prewarp=None)
    """
    if isinstance(method, DiscretizationMethod):
        return method
    if not isinstance(method, str) or method not in DISCRETIZATION_METHODS:
        raise ModelError(
            f"unknown discretisation method {_checks.show(method)}; "
            f"valid names: {', '.join(DISCRETIZATION_METHODS)}"
        )
    cls = DISCRETIZATION_METHODS[method]
    if order is None:
        return cls()
    if cls is GLDiscretization:
        return GLDiscretization(window=order)
    return cls(order=order)  # type: ignore[call-arg]
