"""Integer-order approximations of fractional operators (Oustaloup filters).

Approximations are stored as zeros, poles and gain and exported to
python-control as a *cascade of first-order sections in state space* — never
as an expanded high-order polynomial, whose coefficients span dozens of
orders of magnitude and lose the response to rounding.

Methods
-------
``"oustaloup"``
    ``s^f ≈ K ∏_{k=-N}^{N} (s + ω'_k)/(s + ω_k)`` with
    ``ω'_k = ω_b (ω_h/ω_b)^((k+N+(1-f)/2)/(2N+1))``,
    ``ω_k  = ω_b (ω_h/ω_b)^((k+N+(1+f)/2)/(2N+1))``, ``K = ω_h^f``.
``"refined"``
    The refined (modified) Oustaloup filter of Xue, Zhao and Chen (2006): the
    same zeros and poles times ``(d s² + b ω_h s)/(d(1-f)s² + b ω_h s + d f)``,
    gain ``(d ω_h / b)^f``, ``b = 10``, ``d = 9``.  It is more accurate near the band
    edges but carries a mid-band gain offset of about ``20 log10(0.9^f)`` dB
    (``-0.3`` dB for ``f = 0.71``), measured in the tests.

Orders outside ``[0, 1)`` are split as ``s^α = s^n s^f`` with ``n = floor(α)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import integer, omega_grid, real, show
from frachybrid._lazy import control_types
from frachybrid.errors import ModelError
from frachybrid.frequency.response import as_ftf
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["ZPKApproximation", "approximate", "approximation_error", "oustaloup", "ss_freqresp"]

METHODS = ("oustaloup", "refined")


@dataclass(frozen=True)
class ZPKApproximation:
    """A rational approximation ``gain * ∏(s - z) / ∏(s - p)``.

    Attributes
    ----------
    zeros, poles : ndarray of complex
    gain : float
    alpha : float
        The order approximated.
    band : tuple of float
        ``(ω_b, ω_h)`` in rad/s.

    Examples
    --------
    >>> import frachybrid as fh
    >>> z = fh.oustaloup(0.5, 1e-2, 1e2, 5)  # s^0.5 on [1e-2, 1e2] rad/s
    >>> z.alpha, z.band, len(z.zeros)
    (0.5, (0.01, 100.0), 11)
    """

    zeros: NDArray[np.complex128]
    poles: NDArray[np.complex128]
    gain: float
    alpha: float
    band: tuple[float, float]

    def freqresp(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response at ``omega`` (rad/s), evaluated in product form."""
        s = 1j * np.asarray(omega, dtype=float)
        out = np.full(s.shape, self.gain, dtype=complex)
        for z in self.zeros:
            out *= s - z
        for p in self.poles:
            out /= s - p
        return out

    @property
    def is_proper(self) -> bool:
        """True if there are no more zeros than poles."""
        return len(self.zeros) <= len(self.poles)

    def to_control(self) -> Any:
        """A python-control ``StateSpace``: a cascade of first-order sections (:meth:`matrices`)."""
        import control

        return control.ss(*self.matrices())

    def matrices(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(A, B, C, D)`` of the cascade of first-order sections, as numpy arrays (``(n, n)``,
        ``(n, 1)``, ``(1, n)``, ``(1, 1)``; no python-control needed).

        Examples
        --------
        >>> import frachybrid as fh
        >>> A, B, C, D = fh.oustaloup(-0.5, 1e-2, 1e2, 2).matrices()
        >>> A.shape, B.shape, C.shape, D.shape
        ((6, 6), (6, 1), (1, 6), (1, 1))
        """
        if not self.is_proper:
            raise ModelError(
                f"s^{self.alpha:g} approximation is improper ({len(self.zeros)} zeros, "
                f"{len(self.poles)} poles): no state-space form; approximate a proper system"
            )
        return _cascade(self.zeros, self.poles, self.gain)


def _cascade(
    zeros: NDArray[np.complex128], poles: NDArray[np.complex128], gain: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Lower-triangular state space of ``gain * ∏ (s - z_k)/(s - p_k)``, one state per pole.

    Section ``k`` is ``(s - z_k)/(s - p_k) = 1 + (p_k - z_k)/(s - p_k)`` (or
    ``1/(s - p_k)`` once the zeros are used up); its input is the previous
    section's output.  The matrices are assembled directly, each entry a
    product of at most two section parameters.
    """
    if np.any(np.abs(np.imag(zeros)) > 0) or np.any(np.abs(np.imag(poles)) > 0):
        raise ModelError("cascade realisation supports real zeros and poles only")
    # pair each pole with the zero nearest to it on a log scale: well-conditioned sections
    zr = sorted(np.real(zeros), key=abs)
    pr = sorted(np.real(poles), key=abs)
    n = len(pr)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    cy = np.zeros(n)
    dy = float(gain)
    for k, p in enumerate(pr):
        A[k, :k] = cy[:k]
        A[k, k] = p
        B[k, 0] = dy
        if zr:
            z = zr.pop(0)
            c, d = p - z, 1.0
        else:
            c, d = 1.0, 0.0
        cy = d * cy
        cy[k] += c
        dy = d * dy
    return A, B, cy.reshape(1, n), np.array([[dy]])


#: Band edges (rad/s) an Oustaloup filter may have: its gain ``wh^α`` and the products of its
#: poles stay within float64 (a band of (5e-324, 1e308) gave NaN coefficients).
BAND_RANGE = (1e-100, 1e100)


def _check_band(wb: Any, wh: Any, n: Any) -> tuple[float, float, int]:
    wb = real(wb, "wb (rad/s)", low=BAND_RANGE[0], high=BAND_RANGE[1])
    wh = real(wh, "wh (rad/s)", low=BAND_RANGE[0], high=BAND_RANGE[1])
    if not wb < wh:
        raise ModelError(f"need 0 < wb < wh (rad/s), got wb={wb!r}, wh={wh!r}")
    n = integer(n, "n (pole/zero pairs on each side)", low=1, high=200)
    return wb, wh, n


def _check_method(method: Any) -> str:
    if not isinstance(method, str) or method not in METHODS:
        raise ModelError(f"method must be one of {METHODS}, got {show(method)}")
    return method


def oustaloup(
    alpha: float, wb: float = 1e-3, wh: float = 1e3, n: int = 5, method: str = "oustaloup"
) -> ZPKApproximation:
    """Oustaloup approximation of ``s^alpha`` valid on ``[wb, wh]`` rad/s.

    Parameters
    ----------
    alpha : float
        Order (any real); the integer part is exact.
    wb, wh : float
        Band edges in rad/s.
    n : int
        ``2n + 1`` zero/pole pairs.
    method : {"oustaloup", "refined"}

    Examples
    --------
    >>> import numpy as np
    >>> a = oustaloup(0.5, 1e-3, 1e3, 8)
    >>> bool(abs(np.angle(a.freqresp([1.0])[0], deg=True) - 45) < 0.1)
    True
    """
    _check_method(method)
    alpha = real(alpha, "alpha")
    if abs(alpha) > 1000:
        raise ModelError(f"alpha must satisfy |alpha| <= 1000, got {alpha!r}")
    wb, wh, n = _check_band(wb, wh, n)
    ni = math.floor(alpha)
    f = alpha - ni
    zeros: list[complex] = []
    poles: list[complex] = []
    gain = 1.0
    if f > 0:
        k = np.arange(-n, n + 1)
        mu = wh / wb
        wz = wb * mu ** ((k + n + 0.5 * (1 - f)) / (2 * n + 1))
        wp = wb * mu ** ((k + n + 0.5 * (1 + f)) / (2 * n + 1))
        zeros += list(-wz)
        poles += list(-wp)
        if method == "oustaloup":
            gain = wh**f
        else:
            b, d = 10.0, 9.0
            # (d s^2 + b wh s)/(d(1-f) s^2 + b wh s + d f) as zeros, poles and gain
            zeros += [0.0, -b * wh / d]
            poles += list(np.roots([d * (1 - f), b * wh, d * f]))
            gain = (d * wh / b) ** f * d / (d * (1 - f))
    if ni > 0:
        zeros += [0.0] * ni
    elif ni < 0:
        poles += [0.0] * (-ni)
    return ZPKApproximation(
        np.asarray(zeros, dtype=complex), np.asarray(poles, dtype=complex), float(gain), alpha, (wb, wh)
    )


def _ss_inverse(sys: Any) -> Any:
    import control

    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if abs(D[0, 0]) == 0:
        raise ModelError("cannot invert a strictly proper realisation")
    Di = 1.0 / D[0, 0]
    return control.ss(A - B @ C * Di, B * Di, -C * Di, [[Di]])


def approximate(
    G: Any,
    wb: float = 1e-3,
    wh: float = 1e3,
    n: int = 5,
    method: str = "oustaloup",
    delay_order: int | None = None,
) -> Any:
    """Integer-order state-space approximation of a proper fractional transfer function.

    ``G = N(s)/D(s)`` is rewritten as ``N'(s)/D'(s)`` with ``N' = N/s^{deg D}``,
    ``D' = D/s^{deg D}``; every term of ``N'`` and ``D'`` is then a power
    ``s^{-β}``, ``β >= 0``, realised as ``s^{-floor β}`` (exact integrators) times
    an Oustaloup filter of ``s^{-(β - floor β)}``.  ``N'`` and ``D'`` are sums
    (parallel connections) and ``G ≈ N' D'^{-1}`` (series with an exact inverse,
    which exists because ``D'`` is biproper).  The realisation is exact given the
    filters but need not be minimal.

    Parameters
    ----------
    G : FractionalTransferFunction or str
    wb, wh, n, method
        As in :func:`oustaloup`.
    delay_order : int, optional
        Padé order for the delay; required when ``G`` has one.

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import frachybrid as fh
    >>> Z = fh.approximate("1/s^0.5", 1e-2, 1e2, 5)  # an Oustaloup filter of s^-0.5 on [1e-2, 1e2]
    >>> type(Z).__name__
    'StateSpace'

    """
    import control

    g = as_ftf(G)
    if not g.is_proper:
        raise ModelError(f"G must be proper to have a state-space approximation, got {g}")
    _check_method(method)
    wb, wh, n = _check_band(wb, wh, n)
    if delay_order is not None:
        delay_order = integer(delay_order, "delay_order", low=1, high=20)
    if g.is_integer_order:
        sys = control.ss(FractionalTransferFunction(g.num, g.den).to_control())
        return _with_delay(sys, g.delay, delay_order)
    qd = g.den[0][1]

    def term_ss(c: float, beta: float) -> Any:
        if beta == 0:
            return control.ss([], [], [], [[c]])
        z = oustaloup(-beta, wb, wh, n, method)
        sys = z.to_control()
        return control.ss(sys.A, sys.B, sys.C * c, sys.D * c)

    def sum_ss(terms: tuple[tuple[float, float], ...]) -> Any:
        out = None
        for c, q in terms:
            t = term_ss(c, qd - q)
            out = t if out is None else control.parallel(out, t)
        return out

    sys = control.series(_ss_inverse(sum_ss(g.den)), sum_ss(g.num))
    return _with_delay(sys, g.delay, delay_order)


def _with_delay(sys: Any, delay: float, delay_order: int | None) -> Any:
    import control

    if not delay:
        return sys
    if delay_order is None:
        raise ModelError(f"G has a delay of {delay!r} s: give delay_order for a Padé approximation")
    num, den = control.pade(delay, delay_order)
    return control.series(control.ss(control.tf(num, den)), sys)


def ss_freqresp(sys: Any, omega: ArrayLike) -> NDArray[np.complex128]:
    """Frequency response of a SISO python-control model by direct linear solves.

    ``C (jωI - A)^{-1} B + D`` is solved at each frequency (no conversion to
    polynomials), which keeps wide-band filters accurate.
    """
    if not isinstance(sys, control_types()):
        raise ModelError(
            f"expected a python-control StateSpace or TransferFunction, got {type(sys).__name__}"
        )
    import control

    w = omega_grid(omega)
    if not isinstance(sys, control.StateSpace):
        sys = control.ss(sys)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if n == 0:
        return np.full(w.shape, D[0, 0], dtype=complex)
    eye = np.eye(n)
    sol = np.linalg.solve(1j * w[:, None, None] * eye[None] - A[None], np.broadcast_to(B, (w.size, n, 1)))
    return (C @ sol)[:, 0, 0] + D[0, 0]


def approximation_error(
    G: Any, approx: Any, wb: float, wh: float, n_points: int = 2000
) -> tuple[float, float]:
    """Worst gain error (dB) and phase error (degrees) of ``approx`` against ``G`` on ``[wb, wh]``.

    Parameters
    ----------
    G : model
        The exact system.
    approx : ZPKApproximation or python-control model
    wb, wh : float
        Band in rad/s.
    n_points : int
        Logarithmic grid points in the band.

    Examples
    --------
    >>> import frachybrid as fh
    >>> Z = fh.approximate("1/s^0.5", 1e-2, 1e2, 5)
    >>> gain_db, phase_deg = fh.approximation_error("1/s^0.5", Z, 1e-1, 1e1)
    >>> gain_db < 0.5 and phase_deg < 3.0
    True
    """
    g = as_ftf(G)
    wb, wh, _ = _check_band(wb, wh, 1)
    n_points = integer(n_points, "n_points", low=2, high=10**7)
    w = np.geomspace(wb, wh, n_points)
    exact = g.freqresp(w)
    app = approx.freqresp(w) if isinstance(approx, ZPKApproximation) else ss_freqresp(approx, w)
    if app.shape != w.shape:
        raise ModelError(f"approx: expected a SISO approximation, got {type(approx).__name__}")
    ratio = app / exact
    gain_err = float(np.max(np.abs(20 * np.log10(np.abs(ratio)))))
    phase_err = float(np.max(np.abs(np.degrees(np.angle(ratio)))))
    return gain_err, phase_err
