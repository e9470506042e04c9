"""Time-stepping methods: small frozen objects with a declared order, chosen by instance or name.

Extension contract: a method provides ``weights(alpha, n)`` returning the
convolution weights ``w_0..w_n`` and the first-point corrections ``s_0..s_n``
of the Volterra form ``x_n = T_n + h^α(Σ w_{n-j} f_j + s_n f_0 + ...)``, a
declared ``order`` and ``uses_starting_weights``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import SolverError
from frachybrid.timesim import weights as wts

__all__ = ["METHODS", "GrunwaldLetnikov", "Method", "ProductTrapezoidal", "get_method"]


@dataclass(frozen=True)
class Method:
    """Base class of the time-stepping methods."""

    name: ClassVar[str] = "base"
    #: Declared convergence order (the test suite checks it against exact solutions).
    order: ClassVar[float] = 0.0
    #: Powers of ``t`` the base rule integrates exactly (no starting correction needed).
    exact_exponents: ClassVar[tuple[float, ...]] = ()
    #: Powers below this limit get starting weights.
    correction_limit: ClassVar[float] = 1.0
    #: The weights integrate the piecewise-linear interpolant of ``f`` exactly (product integration),
    #: so an event inside a step can be corrected by splitting that step (see ``timesim.history``).
    product_integration: ClassVar[bool] = False
    starting_weights: bool = True
    max_terms: int = 6
    stiff_check: bool = True

    def weights(self, alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Convolution weights and first-point corrections for order ``alpha`` and ``n`` steps."""
        raise NotImplementedError

    @property
    def uses_starting_weights(self) -> bool:
        """Whether Lubich starting weights are added."""
        return self.starting_weights


@dataclass(frozen=True)
class GrunwaldLetnikov(Method):
    """Grünwald–Letnikov scheme for the Caputo derivative (implicit, first order).

    Parameters
    ----------
    starting_weights : bool
        Lubich starting weights for ``t^0`` and ``t^γ``, ``γ = Σ k_i α_i < 1``: without
        them the order on a solution like ``t^α`` drops to ``α``.
    max_terms : int
        Most starting exponents used.
    stiff_check : bool
        Drop the starting weights of a segment whose corrected first steps depart from the plain
        rule's by more than half their size (orders all below 1; see
        :data:`frachybrid.timesim.startup.STIFF_DEPARTURE`).

    Written as convolution quadrature of the backward Euler rule:
    ``x_n - x_0 = h^α Σ_j β_{n-j} f_j`` with the coefficients ``β`` of ``(1-ζ)^{-α}``;
    this is identical to ``h^{-α} Σ_k (-1)^k C(α,k) (x_{n-k} - x_0) = f_n``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.step("1/(s^0.5+1)", 1.0, 1e-3, method=fh.GrunwaldLetnikov())
    >>> 0.0 < float(r.y[-1]) < 1.0
    True
    """

    name: ClassVar[str] = "gl"
    order: ClassVar[float] = 1.0

    def weights(self, alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """GL weights; no first-point correction."""
        return wts.gl_weights(alpha, n), np.zeros(n + 1)


@dataclass(frozen=True)
class ProductTrapezoidal(Method):
    """Implicit product-integration trapezoidal rule (Garrappa's FDE_PI2_IM).

    Parameters
    ----------
    starting_weights : bool
        Add Lubich starting weights that integrate ``t^γ`` exactly for every
        ``γ = Σ k_i α_i < 1`` (at most ``max_terms``).  This restores order 2 when
        the solution behaves like ``t^α`` at its start — at ``t = 0`` and after
        every reset with memory restart.  Without them the order drops to
        ``1 + α`` for ``α < 1``.
    max_terms : int
        Most starting exponents used (the Vandermonde-type system grows
        ill-conditioned with more; such blocks are solved with 40-digit weights, see
        :mod:`frachybrid.timesim.startup`).
    stiff_check : bool
        Drop the starting weights of a segment whose corrected first steps depart from the plain
        rule's by more than half their size: on a grid coarse against the fastest state
        (``h^α |λ| >> 1``) the expansion they assume fails (orders all below 1; see
        :data:`frachybrid.timesim.startup.STIFF_DEPARTURE` and ``benchmarks/stiff_start.py``).

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.step("1/(s^0.5+1)", 1.0, 1e-3, method=fh.ProductTrapezoidal())  # the default
    >>> 0.0 < float(r.y[-1]) < 1.0
    True
    """

    name: ClassVar[str] = "trapezoidal"
    order: ClassVar[float] = 2.0
    exact_exponents: ClassVar[tuple[float, ...]] = (0.0, 1.0)
    product_integration: ClassVar[bool] = True

    def weights(self, alpha: float, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Trapezoid weights and first-point corrections."""
        return wts.trapezoid_weights(alpha, n)


METHODS: dict[str, Method] = {
    "gl": GrunwaldLetnikov(),
    "gl-plain": GrunwaldLetnikov(starting_weights=False),
    "trapezoidal": ProductTrapezoidal(),
    "trapezoidal-plain": ProductTrapezoidal(starting_weights=False),
}


def get_method(method: str | Method) -> Method:
    """Resolve a method given by name or instance.

    Raises
    ------
    SolverError
        For an unknown name; the message lists the valid names.
    """
    if isinstance(method, Method):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method]
    raise SolverError(f"unknown method {method!r}; valid names: {', '.join(sorted(METHODS))}")
