"""Discrete-time linear controllers: :func:`discretize` and :class:`DiscreteController`.

A :class:`DiscreteController` is stored as a cascade of second-order sections (``sos``, the
``scipy.signal`` layout ``[b0, b1, b2, 1, a1, a2]`` per row, overall gain folded into the first
section), or — for Grünwald–Letnikov — as two tap vectors ``b``, ``a`` (an ARX filter whose length
is the window).  It never stores an expanded high-order polynomial.  Arithmetic runs in float64 or
float32 (``dtype=``), the precision of the exported C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid import _checks
from frachybrid.discrete.methods import (
    _CFE,
    DiscretizationMethod,
    GLDiscretization,
    OustaloupTustin,
    get_discretization,
    operator_power,
)
from frachybrid.errors import ModelError
from frachybrid.hybrid.sampled import LinearSampleRunner, SampledController

__all__ = ["BAND_TOLERANCE", "DiscreteController", "ErrorReport", "check_band", "discretize"]

SS = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


# ----------------------------------------------------------------------------- state-space algebra
def _tf2ss(b: NDArray[np.float64], a: NDArray[np.float64]) -> SS:
    """Discrete ``b(z⁻¹)/a(z⁻¹)`` (ascending, ``a[0] = 1``) as state space (observable form)."""
    n = max(len(a), len(b)) - 1
    bb = np.zeros(n + 1)
    bb[: len(b)] = b
    aa = np.zeros(n + 1)
    aa[: len(a)] = a
    bb, aa = bb / aa[0], aa / aa[0]
    d = bb[0]
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[d]])
    A = np.zeros((n, n))
    A[:, 0] = -aa[1:]
    A[: n - 1, 1:] = np.eye(n - 1)
    B = (bb[1:] - aa[1:] * d)[:, None]
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return A, B, C, np.array([[d]])


def _parallel(x: SS, y: SS) -> SS:
    A = np.block(
        [[x[0], np.zeros((x[0].shape[0], y[0].shape[0]))], [np.zeros((y[0].shape[0], x[0].shape[0])), y[0]]]
    )
    return A, np.vstack([x[1], y[1]]), np.hstack([x[2], y[2]]), x[3] + y[3]


def _tustin(sys: SS, Ts: float, prewarp: float) -> SS:
    """A continuous ``(A, B, C, D)`` mapped by the bilinear rule ``s = c (z - 1)/(z + 1)`` with
    ``c = ω_p / tan(ω_p Ts / 2)`` (exact at the prewarp frequency ``ω_p``, rad/s): scipy's bilinear
    map with the step ``2/c``, as python-control's ``sample_system(..., "tustin",
    prewarp_frequency=ω_p)`` makes it (a test checks), without importing python-control."""
    from scipy.signal import cont2discrete

    Ad, Bd, Cd, Dd, _ = cont2discrete(sys, 2.0 * math.tan(prewarp * Ts / 2) / prewarp, method="bilinear")
    return tuple(np.asarray(x, dtype=np.float64) for x in (Ad, Bd, Cd, Dd))  # type: ignore[return-value]


def _series(first: SS, second: SS) -> SS:
    """``second ∘ first`` (the output of ``first`` feeds ``second``)."""
    A1, B1, C1, D1 = first
    A2, B2, C2, D2 = second
    A = np.block([[A1, np.zeros((A1.shape[0], A2.shape[0]))], [B2 @ C1, A2]])
    return A, np.vstack([B1, B2 @ D1]), np.hstack([D2 @ C1, C2]), D2 @ D1


def _inverse(x: SS) -> SS:
    A, B, C, D = x
    if abs(D[0, 0]) < 1e-300:
        raise ModelError("cannot invert a strictly proper discrete realisation")
    Di = 1.0 / D[0, 0]
    return A - B @ C * Di, B * Di, -C * Di, np.array([[Di]])


def _scaled(x: SS, c: float) -> SS:
    return x[0], x[1], x[2] * c, x[3] * c


def _cancel(w_z: NDArray[np.complex128], w_p: NDArray[np.complex128], tol: float = 1e-7) -> tuple[Any, Any]:
    """Drop zero/pole pairs of the delta-domain sets that coincide to rounding: the non-minimal
    parts of the realisation (terms in parallel that share a pole).

    Two values coincide when they are closer than ``tol (|w_p| + 1e-3 S)``, ``S`` the largest
    ``|w|`` (the realisation's scale, ``~2/T`` for a Tustin derivative): relative to the pole, with
    a floor for poles at or near ``w = 0`` (the integrator, ``z = 1``).  In the ``z`` domain a fixed
    tolerance cancelled genuine zeros near ``z = 1`` once ``T`` was small (a PID at ``T = 0.1 µs``
    lost one of its complex pair)."""
    scale = max([abs(v) for v in (*w_z, *w_p)], default=1.0)
    zs, ps = list(w_z), list(w_p)
    for zi in list(zs):
        if not ps:
            break
        d = [abs(zi - pj) for pj in ps]
        j = int(np.argmin(d))
        if d[j] <= tol * (abs(ps[j]) + 1e-3 * scale):
            zs.remove(zi)
            ps.pop(j)
    return np.array(zs, dtype=complex), np.array(ps, dtype=complex)


def _zpk(x: SS, Ts: float) -> tuple[NDArray[np.complex128], NDArray[np.complex128], float]:
    """Zeros, poles and gain of a SISO state space, without forming polynomials (well-conditioned).

    Poles and zeros are computed in the delta operator ``w = (z - 1)/T``: poles are ``eig((A - I)/T)``
    and zeros the finite generalised eigenvalues of the pencil ``[[(A - I)/T, B/T], [C, D]]``, then
    ``z = 1 + T w``.  A fast-sampled controller has its poles and zeros crowded near ``z = 1`` (at
    ``1 + T s`` for the continuous ones), where they are lost: a PID at ``T = 10 µs`` had its complex
    zero pair returned as two real zeros, one of which then cancelled the integrator's pole (1.3 dB
    and 3° off at 31 rad/s, the integral action gone below).  In ``w`` they sit near the continuous
    values, and the pencil is balanced by a diagonal similarity (which leaves ``N`` as it is) so
    that the large feedthrough of a Tustin derivative does not swamp them.  The gain comes from a
    test point.
    """
    from scipy.linalg import eigvals, matrix_balance

    A, B, C, D = x
    n = A.shape[0]
    Ad = (A - np.eye(n)) / Ts
    w_p = np.linalg.eigvals(Ad)
    M = np.block([[Ad, B / Ts], [C, D]])
    _, (scale, _) = matrix_balance(M, permute=False, separate=True)
    M = M / scale[:, None] * scale[None, :]
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        w = eigvals(M, N)
    w = w[np.isfinite(w) & (np.abs(w) < 1e10 / Ts)]
    w_z, w_p = _cancel(np.asarray(w, dtype=complex), np.asarray(w_p, dtype=complex))
    z, p = 1.0 + Ts * w_z, 1.0 + Ts * w_p
    z0 = 1.7 + 0.3j
    h = complex((C @ np.linalg.solve(z0 * np.eye(n) - A, B) + D)[0, 0])
    k = h * np.prod(z0 - p) / np.prod(z0 - z)
    return z, p, float(k.real)


def _sos_from_ss(x: SS, Ts: float) -> NDArray[np.float64]:
    from scipy.signal import zpk2sos

    A, _, _, D = x
    if A.shape[0] == 0:
        return np.array([[float(D[0, 0]), 0.0, 0.0, 1.0, 0.0, 0.0]])
    z, p, k = _zpk(x, Ts)
    # zeros at z = 0 to make the filter causal in z⁻¹ (as many zeros as poles)
    if z.size < p.size:
        z = np.concatenate([z, np.zeros(p.size - z.size)])
    real_p = np.abs(p.imag) <= 1e-12 * np.maximum(1.0, np.abs(p))
    real_z = np.abs(z.imag) <= 1e-12 * np.maximum(1.0, np.abs(z))
    if p.size == 0:  # every pole cancelled a zero (a PI whose integral is negligible): a static gain
        return np.array([[k, 0.0, 0.0, 1.0, 0.0, 0.0]])
    if not (np.all(real_p) and np.all(real_z)):
        return np.asarray(zpk2sos(z, p, k), dtype=float)
    return _first_order_sections(np.sort(z.real), np.sort(p.real), k)


def _first_order_sections(z: NDArray[np.float64], p: NDArray[np.float64], k: float) -> NDArray[np.float64]:
    """Real poles and zeros as first-order sections (each pole with its nearest free zero).

    Two real poles near ``z = 1`` in one second-order section move by ``sqrt(eps)`` when the
    coefficients are rounded (a double-root sensitivity); one pole per section moves by ``eps``.
    The Oustaloup and CFE filters have only real poles and zeros, many of them close to 1, so this
    keeps float32 implementations accurate.
    """
    free = list(z)
    rows = []
    for pole in sorted(p, key=lambda v: -abs(v)):  # the poles closest to the unit circle first
        j = int(np.argmin([abs(pole - zz) for zz in free]))
        zero = free.pop(j)
        rows.append([1.0, -zero, 0.0, 1.0, -pole, 0.0])
    sos = np.array(rows, dtype=float)
    sos[0, :3] *= k
    return sos


# ----------------------------------------------------------------------------- the controller
@dataclass(frozen=True)
class ErrorReport:
    """Worst deviation of a discrete controller from the exact ``K(jω)`` over a band.

    Attributes
    ----------
    band : (float, float)
        Frequencies (rad/s) checked, ``band[1]`` at most ``fraction`` of Nyquist.
    gain_db, phase_deg : float
        Largest ``|20 log10 |K_d/K||`` (dB) and ``|arg(K_d/K)|`` (degrees).
    omega_gain, omega_phase : float
        Where they occur (rad/s).
    """

    band: tuple[float, float]
    gain_db: float
    phase_deg: float
    omega_gain: float
    omega_phase: float

    def __str__(self) -> str:
        return (
            f"on [{self.band[0]:.4g}, {self.band[1]:.4g}] rad/s: gain error <= {self.gain_db:.3g} dB "
            f"(at {self.omega_gain:.4g}), phase error <= {self.phase_deg:.3g} deg (at {self.omega_phase:.4g})"
        )


@dataclass(frozen=True, eq=False)
class DiscreteController(SampledController):
    """A discrete-time implementation of a linear (fractional) controller, sampling period ``Ts``.

    Build one with :func:`discretize`.  ``u_k`` is computed from ``e_k`` and the past (the output
    is held between samples in a sampled-data loop).

    Attributes
    ----------
    model : FractionalTransferFunction
        The continuous controller.
    Ts : float
        Sampling period (s).
    method : DiscretizationMethod
    sos : ndarray of shape (n_sections, 6) or None
        Second-order sections (``"sos"`` form).
    b, a : ndarray or None
        Taps (``"taps"`` form, Grünwald–Letnikov), ascending in ``z⁻¹``, ``a[0] = 1``.
    band : (float, float) or None
        The band (rad/s) the controller was asked to follow ``K(jω)`` over (``discretize(band=)``);
        :meth:`error_report` checks it by default.

    Examples
    --------
    >>> import frachybrid as fh
    >>> Kd = fh.discretize(fh.pid(1.0, 1.0), 0.01)
    >>> Kd.Ts, Kd.sos.shape[1]
    (0.01, 6)
    """

    model: Any
    Ts: float
    method: DiscretizationMethod
    sos: NDArray[np.float64] | None = None
    b: NDArray[np.float64] | None = None
    a: NDArray[np.float64] | None = None
    band: tuple[float, float] | None = None

    @property
    def form(self) -> str:
        """``"sos"`` or ``"taps"``."""
        return "sos" if self.sos is not None else "taps"

    @property
    def n_states(self) -> int:
        """Numbers stored between samples (2 per section, or the two tap histories)."""
        if self.sos is not None:
            return 2 * self.sos.shape[0]
        assert self.b is not None
        assert self.a is not None
        return len(self.b) - 1 + len(self.a) - 1

    # ------------------------------------------------------------ frequency domain
    def freqresp(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``K_d(e^{jωTs})`` at ``omega`` (rad/s)."""
        w = _checks.real_array(omega, "omega", ndim=1)
        zi = np.exp(-1j * w * self.Ts)  # z⁻¹
        if self.sos is not None:
            out = np.ones(w.shape, dtype=complex)
            for s in self.sos:
                out *= (s[0] + s[1] * zi + s[2] * zi**2) / (s[3] + s[4] * zi + s[5] * zi**2)
            return out
        assert self.b is not None
        assert self.a is not None
        return np.asarray(np.polyval(self.b[::-1], zi) / np.polyval(self.a[::-1], zi), dtype=complex)

    def error_report(
        self, band: tuple[float, float] | None = None, fraction: float = 0.5, n: int = 400
    ) -> ErrorReport:
        """Worst gain (dB) and phase (deg) error against the exact ``K(jω)`` over ``band`` (rad/s).

        ``band`` defaults to the controller's own :attr:`band`, else ``(ω_N·1e-4, ω_N/4)``; its upper
        edge is clipped to ``fraction·ω_N`` (``ω_N = π/Ts``) and the clipping is visible in
        ``report.band``.
        """
        return band_error(self, self.band if band is None else band, fraction, n)

    # ------------------------------------------------------------ time domain
    def initial_state(self, dtype: Any = np.float64) -> NDArray[Any]:
        """The zero state (a flat array) for :meth:`step`."""
        return np.zeros(self.n_states, dtype=dtype)

    def step(
        self, e_k: float, state: NDArray[Any] | None = None, dtype: Any = np.float64
    ) -> tuple[float, NDArray[Any]]:
        """One sample: ``(u_k, next state)`` from the error ``e_k`` and the state (zero when omitted).

        Pure: the given state is not modified.  For streaming, :meth:`stream` keeps it for you.
        """
        dt_ = np.dtype(dtype)
        if self.sos is not None and dt_ == np.float64:  # Python floats: the same IEEE operations
            z = [0.0] * self.n_states if state is None else np.asarray(state, dtype=float).tolist()
            u = _sos_step(self._sections, float(e_k), z)
            return u, np.array(z)
        s = self.initial_state(dt_) if state is None else np.array(state, dtype=dt_)
        x = dt_.type(e_k)
        if self.sos is not None:
            sos = self.sos.astype(dt_)
            z = s.reshape(-1, 2)
            for i in range(sos.shape[0]):
                b0, b1, b2, _, a1, a2 = sos[i]
                y = b0 * x + z[i, 0]
                z[i, 0] = b1 * x - a1 * y + z[i, 1]
                z[i, 1] = b2 * x - a2 * y
                x = y
            return float(x), z.ravel()
        assert self.b is not None
        assert self.a is not None
        nb, na = len(self.b) - 1, len(self.a) - 1
        eh, uh = s[:nb], s[nb:]  # most recent first
        b, a = self.b.astype(dt_), self.a.astype(dt_)
        u = b[0] * x + np.dot(b[1:], eh) - np.dot(a[1:], uh)
        if nb:
            eh = np.concatenate([[x], eh[:-1]])
        if na:
            uh = np.concatenate([[u], uh[:-1]])
        return float(u), np.concatenate([eh, uh]).astype(dt_)

    @cached_property
    def _sections(self) -> tuple[tuple[float, float, float, float, float], ...]:
        """``(b0, b1, b2, a1, a2)`` of each section as Python floats (``a0 = 1``)."""
        assert self.sos is not None
        return tuple((b0, b1, b2, a1, a2) for b0, b1, b2, _, a1, a2 in self.sos.tolist())

    def stream(self, dtype: Any = np.float64) -> ControllerStream:
        """A streaming evaluator: ``st.step(e_k) -> u_k`` one sample at a time."""
        return ControllerStream(self, np.dtype(dtype))

    def simulate(self, e: ArrayLike, dtype: Any = np.float64) -> NDArray[np.float64]:
        """``u`` for the error sequence ``e`` (zero initial state), in float64 or float32 arithmetic."""
        from scipy.signal import lfilter, sosfilt

        dt_ = np.dtype(dtype)
        x = _checks.real_array(e, "e", ndim=1).astype(dt_)
        if self.sos is not None:
            return np.asarray(sosfilt(self.sos.astype(dt_), x), dtype=float)
        assert self.b is not None
        assert self.a is not None
        return np.asarray(lfilter(self.b.astype(dt_), self.a.astype(dt_), x), dtype=float)

    # ------------------------------------------------------------ export
    def to_sos(self) -> NDArray[np.float64]:
        """The sections for ``scipy.signal.sosfilt`` (a copy)."""
        if self.sos is None:
            raise ModelError(
                "a Grünwald–Letnikov controller is a tap filter (its window), not second-order sections; "
                "use .b and .a with scipy.signal.lfilter, or discretize with 'tustin-cfe'/'oustaloup-tustin'"
            )
        return self.sos.copy()

    def to_control(self, form: str = "tf") -> Any:
        """A python-control system with ``dt = Ts``.

        ``form="tf"`` (default) gives a ``TransferFunction``: expanded polynomials, for
        interoperability; where poles cluster near ``z = 1`` (fractional integrators, low
        frequencies) their evaluation loses accuracy.  ``form="ss"`` gives a ``StateSpace`` cascade
        of the sections, as well-conditioned as the controller itself.
        """
        import control
        from scipy.signal import sos2tf

        if form not in ("tf", "ss"):
            raise ModelError(f"form must be 'tf' or 'ss', got {form!r}")
        if form == "ss":
            if self.sos is not None:
                x: SS | None = None
                for sec in self.sos:
                    t = _tf2ss(sec[:3], sec[3:])
                    x = t if x is None else _series(x, t)
                assert x is not None
            else:
                assert self.b is not None
                assert self.a is not None
                x = _tf2ss(self.b, self.a)
            return control.ss(*x, self.Ts)
        if self.sos is not None:
            b, a = sos2tf(self.sos)
        else:
            b, a = self.b, self.a
        n = max(len(b), len(a))
        bz = np.concatenate([b, np.zeros(n - len(b))])  # ascending z⁻¹ -> descending z, same length
        az = np.concatenate([a, np.zeros(n - len(a))])
        return control.TransferFunction(bz, az, self.Ts)

    def to_c(self, name: str, dtype: str = "double", directory: Any = None) -> dict[str, str]:
        """Portable C99 for this controller (see :mod:`frachybrid.discrete.codegen`)."""
        from frachybrid.discrete.codegen import generate

        return generate(self, name, dtype, directory)

    # ------------------------------------------------------------ sampled-data loops
    def runner(self) -> Any:
        """A fresh per-simulation evaluator for :func:`frachybrid.simulate` (``update(t, e, r, xp)``)."""
        return _LinearRunner(self)

    def __repr__(self) -> str:
        n_taps = 0 if self.b is None else self.b.size
        size = f"{self.sos.shape[0]} sections" if self.sos is not None else f"{n_taps} taps"
        return f"DiscreteController({self.model}, Ts={self.Ts:g}, {self.method.name}, {size})"


def band_error(
    ctrl: Any, band: tuple[float, float] | None, fraction: float = 0.5, n: int = 400
) -> ErrorReport:
    """The :class:`ErrorReport` of any sampled filter with ``Ts``, ``freqresp`` and a continuous
    ``model`` (``band`` None: ``(ω_N·1e-4, ω_N/4)``); see :meth:`DiscreteController.error_report`."""
    wn = math.pi / ctrl.Ts
    fraction = _checks.real(fraction, "fraction", low=0.0, high=1.0, low_open=True)
    if band is None:
        band = (wn * 1e-4, wn / 4)
    lo, hi = band
    lo = _checks.positive(lo, "band[0] (rad/s)")
    hi = min(_checks.positive(hi, "band[1] (rad/s)"), fraction * wn)
    if lo >= hi:
        raise ModelError(f"band ({lo:g}, {hi:g}) rad/s is empty below {fraction:g} of Nyquist ({wn:g} rad/s)")
    w = np.geomspace(lo, hi, _checks.integer(n, "n", low=2))
    ratio = ctrl.freqresp(w) / ctrl.model.freqresp(w)
    g = np.abs(20 * np.log10(np.abs(ratio)))
    ph = np.abs(np.degrees(np.angle(ratio)))
    return ErrorReport((lo, hi), float(g.max()), float(ph.max()), float(w[g.argmax()]), float(w[ph.argmax()]))


class ControllerStream:
    """Streaming evaluation of a :class:`DiscreteController` (the one mutable object of the module)."""

    def __init__(self, ctrl: DiscreteController, dtype: np.dtype[Any]) -> None:
        self.ctrl, self.dtype = ctrl, dtype
        self.state = ctrl.initial_state(dtype)

    def step(self, e_k: float) -> float:
        """``u_k`` for ``e_k``; the state advances."""
        u, self.state = self.ctrl.step(e_k, self.state, self.dtype)
        return u

    def reset(self) -> None:
        """Back to the zero state."""
        self.state = self.ctrl.initial_state(self.dtype)


def _sos_step(
    sections: tuple[tuple[float, float, float, float, float], ...], x: float, z: list[float]
) -> float:
    """One sample through the sections (transposed direct form II, float64); ``z`` (two numbers per
    section) is updated in place.  The arithmetic of :meth:`DiscreteController.step` in numpy scalars,
    in Python floats: a sample of 12 sections costs about 3 µs instead of 20."""
    for i, (b0, b1, b2, a1, a2) in enumerate(sections):
        y = b0 * x + z[2 * i]
        z[2 * i] = b1 * x - a1 * y + z[2 * i + 1]
        z[2 * i + 1] = b2 * x - a2 * y
        x = y
    return x


class _LinearRunner(LinearSampleRunner):
    """One run of a :class:`DiscreteController` (sections or taps)."""

    def __init__(self, ctrl: DiscreteController) -> None:
        self.ctrl = ctrl
        self.state = ctrl.initial_state()  # the taps form's; sections keep theirs in _z
        self._z = [0.0] * ctrl.n_states if ctrl.sos is not None else None

    def update(self, t: float, e: float, r: float, xp: NDArray[np.float64]) -> tuple[float, bool]:
        if self._z is not None:
            return _sos_step(self.ctrl._sections, e, self._z), False
        u, self.state = self.ctrl.step(e, self.state)
        return u, False

    @property
    def n_sections(self) -> int | None:
        """Second-order sections (``None`` for the taps form)."""
        return None if self.ctrl.sos is None else int(self.ctrl.sos.shape[0])

    def compiled(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(sections, taps_b, taps_a, state)`` for :func:`frachybrid.timesim.kernels.sampled_lti`: the
        sections' ``b0, b1, b2, a1, a2`` rows (none for the taps form), the taps (empty for sections)
        and a copy of the current state in the kernel's layout."""
        c = self.ctrl
        if self._z is not None:
            assert c.sos is not None
            return (
                np.ascontiguousarray(c.sos[:, [0, 1, 2, 4, 5]]),
                np.zeros(1),
                np.zeros(1),
                np.array(self._z),
            )
        assert c.b is not None
        assert c.a is not None
        return np.zeros((0, 5)), np.asarray(c.b, float), np.asarray(c.a, float), np.array(self.state, float)


# ----------------------------------------------------------------------------- discretize
def _split(beta: float) -> tuple[int, float]:
    """``β = m + φ`` with ``m`` rounded toward zero and ``|φ| < 1`` (so ``s^{0.3}`` is one fractional
    filter, not a differentiator times ``s^{-0.7}``)."""
    m = math.trunc(beta + math.copysign(1e-12, beta))
    phi = beta - m
    return m, 0.0 if abs(phi) < 1e-12 else phi


def _oustaloup_term(meth: OustaloupTustin, beta: float, Ts: float) -> SS:
    """``s^{-β}``: exact integer part by the prewarped Tustin operator, fractional part by an
    Oustaloup filter mapped with the same prewarped bilinear transform."""
    from frachybrid.approximation.oustaloup import oustaloup

    lo, hi, pw = meth.resolved(Ts)
    m, phi = _split(beta)
    c = pw / math.tan(pw * Ts / 2)  # s ≈ c (1 - z⁻¹)/(1 + z⁻¹), exact at the prewarp frequency
    b, a = operator_power(c, np.array([1.0, -1.0]), np.array([1.0, 1.0]), -m)
    out = _tf2ss(b, a)
    if abs(phi) > 1e-12:
        out = _series(out, _tustin(oustaloup(-phi, lo, hi, meth.order).matrices(), Ts, pw))
    return out


def _cfe_term(meth: _CFE, beta: float, Ts: float) -> SS:
    """``s^{-β}`` with the method's generating function (integer part exact, fractional by CFE)."""
    m, phi = _split(beta)
    b, a = np.array([1.0]), np.array([1.0])
    if m:
        bi, ai = meth.integer(-m, Ts)
        b, a = np.convolve(b, bi), np.convolve(a, ai)
    if abs(phi) > 1e-12:
        bf, af = meth.fractional(-phi, Ts)
        b, a = np.convolve(b, bf), np.convolve(a, af)
    return _tf2ss(b, a)


def _structured_ss(K: Any, meth: Any, Ts: float) -> SS:
    """``K = N'(z)/D'(z)`` with every term ``c s^{q - q_D}`` discretised by the method (the structure of
    :func:`frachybrid.approximate`): parallel sums, and the exact inverse of the biproper ``D'``."""
    qd = K.den[0][1]
    make = _oustaloup_term if isinstance(meth, OustaloupTustin) else _cfe_term

    def total(terms: Any) -> SS:
        out: SS | None = None
        for c, q in terms:
            t = _scaled(make(meth, qd - q, Ts), c)
            out = t if out is None else _parallel(out, t)
        assert out is not None
        return out

    return _series(_inverse(total(K.den)), total(K.num))


#: Sampling periods (s) :func:`discretize` accepts: a femtosecond to about 30,000 years.  Beyond,
#: the default band ``ω_N·1e-6`` (``ω_N = π/Ts``) and the filters' coefficients leave float64's
#: normal range (Ts = 1e308 divided by zero; 1e-300 gave coefficients of 1e300).
TS_RANGE = (1e-15, 1e12)
#: Decades below Nyquist a requested band may reach (its filters are placed two decades lower).
BAND_DECADES = 12

#: The accuracy :func:`discretize` checks over a requested band: gain (dB) and phase (deg) errors.
BAND_TOLERANCE = (1.0, 3.0)


def discretize(
    K: Any,
    Ts: float,
    method: str | DiscretizationMethod = "oustaloup-tustin",
    order: int | None = None,
    *,
    band: tuple[float, float] | None = None,
    **kwargs: Any,
) -> Any:
    """A discrete-time implementation of ``K`` with sampling period ``Ts`` (s).

    Parameters
    ----------
    K : FractionalTransferFunction, str, or ResetController
        A linear controller (every Table I family; improper ones such as ``s^0.5`` or a PID become
        proper discrete filters through the generating function), or a reset controller (then a
        :class:`~frachybrid.discrete.reset.DiscreteResetController`).
    Ts : float
        Sampling period (s).
    method : {"oustaloup-tustin", "tustin-cfe", "al-alaoui-cfe", "gl"} or DiscretizationMethod
        See :mod:`frachybrid.discrete.methods` for each one's accuracy.  The default,
        ``"oustaloup-tustin"``, follows every Table I controller within 1 dB and 3° over
        ``[ω_N·1e-4, ω_N/4]`` (``ω_N = π/Ts``).
    order : int, optional
        CFE degree (default 5), Oustaloup order (default 6) or GL window in samples (default 1000).
    band : (float, float), optional
        ``(omega_low, omega_high)`` in rad/s over which ``K_d`` must follow ``K(jω)`` (below
        ``ω_N``).  For ``"oustaloup-tustin"`` it places the filters (two decades below
        ``omega_low`` up to ``10 ω_N``) and the prewarp frequency (the band's geometric centre, at
        most ``ω_N/10``), unless the method instance sets them.  The achieved error over the band
        is checked: beyond :data:`BAND_TOLERANCE` (1 dB, 3°) a
        :class:`~frachybrid.DiscretizationWarning` names the worst frequency.  The controller keeps
        the band (:attr:`DiscreteController.band`) for its :meth:`~DiscreteController.error_report`.
    **kwargs
        For reset controllers: ``memory`` ("restart", "keep", a diffusive rule
        "diffusive-erase" | "-project" | "-scale" | "-dc-jump", or a :class:`~frachybrid.Diffusive`),
        and for a diffusive memory ``horizon`` (s) and ``tol``; see
        :func:`~frachybrid.discrete.reset.discretize_reset` and :mod:`frachybrid.discrete.diffusive`.

    Examples
    --------
    >>> import frachybrid as fh
    >>> Kd = fh.discretize(fh.fpi(0.15, 0.07, 0.71), 0.01, "oustaloup-tustin")
    >>> Kd.sos.shape[1]
    6
    """
    from frachybrid.hybrid.reset_controllers import ResetController

    Ts = sample_period(Ts)
    meth = get_discretization(method, order)
    wanted = None if band is None else _band(band, Ts)
    if wanted is not None and isinstance(meth, OustaloupTustin) and meth.band is None:
        lo, hi = wanted
        pw = meth.prewarp if meth.prewarp is not None else min(math.sqrt(lo * hi), math.pi / Ts / 10)
        meth = OustaloupTustin(meth.order, (lo / 100, 10 * math.pi / Ts), pw)
    if isinstance(K, ResetController):
        from frachybrid.discrete.reset import discretize_reset

        return discretize_reset(K, Ts, meth, band=wanted, **kwargs)
    if kwargs:
        raise ModelError(f"unknown keyword argument(s) for a linear controller: {', '.join(sorted(kwargs))}")
    from frachybrid.frequency.response import as_ftf

    g = as_ftf(K, "K")
    if g.delay:
        raise ModelError("K has a delay: discretise the delay-free part and add the delay as samples")
    if not g.num:  # K = 0: the zero filter
        out = DiscreteController(g, Ts, meth, sos=np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]]), band=wanted)
    elif isinstance(meth, GLDiscretization):
        with np.errstate(over="ignore", invalid="ignore"):
            b = sum(c * meth.weights(q, Ts) for c, q in g.num)
            a = sum(c * meth.weights(q, Ts) for c, q in g.den)
            b, a = np.asarray(b, dtype=float), np.asarray(a, dtype=float)
            b, a = b / a[0], a / a[0]
        _finite(g, Ts, meth, b, a)
        out = DiscreteController(g, Ts, meth, b=b, a=a, band=wanted)
    else:
        out = DiscreteController(g, Ts, meth, sos=_sections(g, meth, Ts), band=wanted)
    if wanted is not None:
        check_band(out, wanted)
    return out


def _finite(g: Any, Ts: float, meth: Any, *arrays: Any) -> None:
    """Refuse coefficients beyond float64 (gains of 1e300 times (2/Ts)^q) with the reason."""
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ModelError(
            f"K = {g} sampled at Ts = {Ts:g} s by {meth.name} has coefficients beyond float64 (its gains "
            "times powers of 2/Ts overflow): rescale the controller's units or choose another Ts"
        )


def _sections(g: Any, meth: Any, Ts: float) -> NDArray[np.float64]:
    """The second-order sections of ``g`` by a generating-function method, checked finite."""
    with np.errstate(over="ignore", invalid="ignore"):
        ss = _structured_ss(g, meth, Ts)
    _finite(g, Ts, meth, *ss)
    try:
        sos = _sos_from_ss(ss, Ts)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ModelError(
            f"K = {g} sampled at Ts = {Ts:g} s by {meth.name}: its poles and zeros cannot be computed "
            f"({exc}); the controller's coefficients span too many decades for this Ts"
        ) from None
    _finite(g, Ts, meth, sos)
    return sos


def sample_period(Ts: Any, name: str = "Ts (s)") -> float:
    """``Ts`` checked to be a number within :data:`TS_RANGE`."""
    return _checks.real(Ts, name, low=TS_RANGE[0], high=TS_RANGE[1])


def _band(band: Any, Ts: float) -> tuple[float, float]:
    if not isinstance(band, (tuple, list)) or len(band) != 2:
        raise ModelError(f"band: expected (omega_low, omega_high) in rad/s, got {_checks.show(band)}")
    lo = _checks.positive(band[0], "band[0] (rad/s)")
    hi = _checks.positive(band[1], "band[1] (rad/s)")
    wn = math.pi / Ts
    if not lo < hi:
        raise ModelError(f"band: need omega_low < omega_high, got ({lo:g}, {hi:g}) rad/s")
    if hi >= wn:
        raise ModelError(f"band: omega_high = {hi:g} rad/s is at or past Nyquist π/Ts = {wn:g} rad/s")
    if lo < wn * 10.0**-BAND_DECADES:
        raise ModelError(
            f"band: omega_low = {lo:g} rad/s is more than {BAND_DECADES} decades below Nyquist "
            f"π/Ts = {wn:g} rad/s (no filter of finite order spans that; use a larger Ts)"
        )
    return lo, hi


def check_band(ctrl: DiscreteController, band: tuple[float, float]) -> ErrorReport:
    """The error report over ``band``; a :class:`~frachybrid.DiscretizationWarning` naming the worst
    frequency when it exceeds :data:`BAND_TOLERANCE`."""
    import warnings

    from frachybrid.errors import DiscretizationWarning

    rep = ctrl.error_report(band, fraction=1.0, n=800)
    gain_tol, phase_tol = BAND_TOLERANCE
    if rep.gain_db > gain_tol or rep.phase_deg > phase_tol:
        worst = rep.omega_gain if rep.gain_db / gain_tol >= rep.phase_deg / phase_tol else rep.omega_phase
        warnings.warn(
            f"{ctrl.method.name} does not follow K(jω) to {gain_tol:g} dB / {phase_tol:g} deg over the "
            f"requested band [{band[0]:.4g}, {band[1]:.4g}] rad/s: {rep} (worst at {worst:.4g} rad/s); "
            "use 'oustaloup-tustin', a higher order, or a smaller Ts",
            DiscretizationWarning,
            stacklevel=3,
        )
    return rep
