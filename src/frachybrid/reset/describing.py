"""Describing functions of reset elements and reset controllers.

For an input ``e = sin(ωt)`` the steady-state output is periodic; its first
harmonic ``b_1 sin ωt + a_1 cos ωt`` defines ``N(ω) = b_1 + j a_1`` (higher odd
harmonics ``k`` give the HOSIDF ``N_k``).  Reset elements here are linear
between resets, so ``N`` does not depend on the amplitude.

Closed forms (``method="closed_form"``)
---------------------------------------
Integer-order linear reset elements
    Any ``A_r`` (coupled states), any partial reset ``x⁺ = A_R x`` and feedthrough ``D_r``:
    :func:`linear_reset_hosidf`, from the half-period matrix exponential (the HOSIDF closed form of
    Saikumar, Heinen and HosseinNia, CEP 2021).  Even harmonics vanish.
Clegg integrator
    ``N(ω) = (1/(jω)) (1 + j 4/π)``: magnitude ``1.619/ω``, phase ``-38.15°``.
CI^α (restart memory)
    Between resets the state is ``x = ω^{-α} X(ωt)`` with
    ``X(τ) = I^α[sin](τ) = τ^{α+1} E_{2,α+2}(-τ²)`` and half-wave symmetry, so
    ``N(ω) = ω^{-α} (2j/π) ∫_0^π X(τ) e^{-jτ} dτ``.  The integral is evaluated by
    400-point Gauss–Legendre quadrature of the (entire) Mittag-Leffler series:
    this is the exact describing function of the CI^α under memory restart,
    computed to ~1e-13.
CI^α (keep memory)
    With the whole history kept (:class:`~frachybrid.hybrid.memory.Keep`), the steady state is
    the Weyl integral ``ω^{-α} sin(ωt - φ)``, ``φ = απ/2``, minus the jumps that zero the state at
    each crossing ``t_k = kπ/ω``, where it equals ``∓ω^{-α} sin φ``: on ``(0, π/ω)``
    ``x = ω^{-α}(sin(ωt - φ) + sin φ)``.  Its first harmonic is exactly
    ``N(ω) = ω^{-α}((4/π) sin φ + e^{-jφ}) = (4/(πω^α))(sin(απ/2) + (π/4) e^{-jαπ/2})``, and the
    odd harmonics ``k > 1`` are ``N_k = 4 sin φ/(π k ω^α)``.
The paper's eq. (DF_FPICI)
    prints the CI^α term as ``P_reset / [(4τ_i/(πω^α))(sin(απ/2) + (π/4)e^{-jαπ/2})]``,
    which grows like ``ω^α`` and at ``α = 1`` is *not* the Clegg DF.  Its reciprocal
    ``(4/(πω^α))(sin(απ/2) + (π/4)e^{-jαπ/2})`` is exactly the keep-memory DF above (and the
    Clegg DF at ``α = 1``); :func:`frachybrid.paper.paper_cialpha_df` implements that reading.
    It differs from the restart-memory DF for ``α ≠ 1``: the paper's formula describes a CI^α
    whose state keeps its history through resets.

Anything else (a fractional element with coupled states or a partial reset) has no closed form here,
and ``"closed_form"`` refuses it rather than returning another element's value.

Numerical (``method="numerical"``)
----------------------------------
The reset controller is driven by ``e = sin(ωt)`` in the hybrid simulator with its own ``A_R``,
and a period of the periodic steady state is projected onto the harmonics; the run is doubled
until the harmonics settle to ``tol`` (see :func:`_steady_harmonics`: a fractional state that keeps
its memory has a start-up transient that decays only algebraically, extrapolated over the periods).
A controller whose states are independent and each fully reset or never reset is split: its
non-reset states are linear (their frequency response is exact) and each reset state is simulated
alone, so non-reset fractional memory is never cut.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numpy.polynomial.legendre import leggauss
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import frequencies, integer, order, real, show
from frachybrid.errors import ModelError
from frachybrid.hybrid.reset_controllers import ResetController, ZeroCrossing

__all__ = [
    "cialpha_df",
    "clegg_df",
    "describing_function",
    "hosidf",
    "keep_hosidf",
    "linear_reset_hosidf",
    "paper_cialpha_df",
    "periodic_restart_hosidf",
]

#: Gauss-Legendre nodes of the restart CI^α quadrature (computed on first use: an eigen-solve
#: at import took 1.7 s on a busy machine).
GAUSS_POINTS = 400


@functools.cache
def _gauss() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    nodes, weights = leggauss(GAUSS_POINTS)
    return nodes, weights


def _ml2(beta: float, z: NDArray[np.float64], terms: int = 80) -> NDArray[np.float64]:
    """``E_{2,β}(z)`` by its series (used for ``|z| <= π² ≈ 9.9``: terms decay like 1/Γ(2k))."""
    from scipy.special import gamma

    k = np.arange(terms)
    return np.sum(z[:, None] ** k / gamma(2 * k + beta), axis=1)


def clegg_df(omega: ArrayLike) -> NDArray[np.complex128]:
    """Clegg integrator ``(1/(jω))(1 + 4j/π)`` at ``omega`` (rad/s).

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s, positive).

    Returns
    -------
    ndarray
        ``N(ω)``, complex.

    Examples
    --------
    >>> import numpy as np
    >>> from frachybrid import clegg_df
    >>> n = clegg_df([1.0])[0]  # 4/π - j
    >>> round(float(np.degrees(np.angle(n))), 2)
    -38.15
    """
    w = frequencies(omega)
    return np.asarray((1 + 4j / math.pi) / (1j * w), dtype=np.complex128)


def cialpha_df(
    omega: ArrayLike, alpha: float, harmonic: int = 1, memory: str = "restart"
) -> NDArray[np.complex128]:
    """Exact describing function (harmonic ``k``) of CI^α at ``omega`` (rad/s).

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s.
    alpha : float
        Order of the CI^α, in (0, 2].
    harmonic : int
        Odd harmonic (1: the describing function).
    memory : {"restart", "keep"}
        What the state remembers at a reset (see the module docstring for both closed forms).

    Examples
    --------
    >>> bool(np.allclose(cialpha_df([2.0], 1.0), clegg_df([2.0])))
    True
    >>> bool(np.allclose(cialpha_df([2.0], 1.0, memory="keep"), clegg_df([2.0])))
    True
    """
    alpha = order(alpha, "alpha")
    harmonic = integer(harmonic, "harmonic", low=1)
    if harmonic % 2 == 0:
        raise ModelError(f"harmonic must be an odd positive integer, got {harmonic!r}")
    w = frequencies(omega)
    if not isinstance(memory, str) or memory not in ("restart", "keep"):
        raise ModelError(f"closed forms exist for memory 'restart' and 'keep', got {show(memory)}")
    if memory == "keep":
        phi = alpha * math.pi / 2
        if harmonic == 1:
            n = 4 / math.pi * math.sin(phi) + complex(math.cos(phi), -math.sin(phi))
        else:
            n = complex(4 * math.sin(phi) / (math.pi * harmonic), 0.0)
        return np.asarray(n * w ** (-alpha), dtype=np.complex128)
    nodes, weights = _gauss()
    tau = (nodes + 1) * math.pi / 2
    wq = weights * math.pi / 2
    X = tau ** (alpha + 1) * _ml2(alpha + 2, -(tau**2))
    # k-th harmonic of a half-wave antisymmetric signal: (2/π) ∫_0^π X (sin kτ + j cos kτ) dτ
    n1 = 2j / math.pi * np.sum(wq * X * np.exp(-1j * harmonic * tau))
    return n1 * w ** (-alpha)


def paper_cialpha_df(omega: ArrayLike, alpha: float) -> NDArray[np.complex128]:
    """The corrected (reciprocal) reading of the paper's CI^α term:
    ``(4/(πω^α))(sin(απ/2) + (π/4) e^{-jαπ/2})``, the exact CI^α DF under memory keep.

    Parameters
    ----------
    omega : array_like
        Frequencies in rad/s.
    alpha : float
        Order of the CI^α.
    """
    w = frequencies(omega)
    alpha = order(alpha, "alpha")
    return (
        4
        / (math.pi * w**alpha)
        * (math.sin(alpha * math.pi / 2) + math.pi / 4 * np.exp(-1j * alpha * math.pi / 2))
    )


def _harmonics(t: NDArray[np.float64], y: NDArray[np.float64], omega: float, k: int) -> complex:
    """``b_k + j a_k`` over one period ``[t[0], t[0] + 2π/ω]`` (trapezoid on the given points)."""
    T = t[-1] - t[0]
    s = np.sin(k * omega * t)
    c = np.cos(k * omega * t)
    b = 2 / T * float(np.sum(0.5 * ((y * s)[1:] + (y * s)[:-1]) * np.diff(t)))
    a = 2 / T * float(np.sum(0.5 * ((y * c)[1:] + (y * c)[:-1]) * np.diff(t)))
    return complex(b, a)


#: Most periods a numerical describing function simulates while waiting for its harmonics to settle.
MAX_PERIODS = 1536


def _period_harmonics(
    element: ResetController, omega: float, ks: list[int], memory: Any, periods: int, points_per_period: int
) -> NDArray[np.complex128]:
    """Harmonics ``ks`` of the element driven by ``e = sin(ωt)`` over each of ``periods`` periods
    (its feedforward, an ``r`` path, excluded): shape ``(periods, len(ks))``."""
    from frachybrid.hybrid.loop import Loop
    from frachybrid.hybrid.signals import Sine
    from frachybrid.hybrid.simulate import simulate

    T = 2 * math.pi / omega
    loop = Loop("0", element, reference=Sine(1.0, omega))  # a named sine: the compiled event path
    res = simulate(loop, periods * T, T / points_per_period, memory=memory)
    u = res.u - element.feedforward * np.sin(omega * res.t)
    out = np.zeros((periods, len(ks)), dtype=complex)
    for m in range(periods):
        sel = (res.t >= m * T - 1e-12 * T) & (res.t <= (m + 1) * T + 1e-12 * T)
        out[m] = [_harmonics(res.t[sel], u[sel], omega, k) for k in ks]
    return out


def _richardson(h: NDArray[np.complex128], m: int) -> NDArray[np.complex128]:
    """Extrapolate the period-``m``, ``2m``, ``4m`` harmonics (0-based rows ``m-1``...) to infinitely
    many periods, for an algebraically decaying start-up transient ``c m^{-p}`` (``p`` observed)."""
    h1, h2, h4 = h[m - 1], h[2 * m - 1], h[4 * m - 1]
    d1, d2 = h2 - h1, h4 - h2
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.abs(d1) / np.abs(d2)
    good = np.isfinite(r) & (r > 1.0)
    return np.where(good, h4 + d2 / np.where(good, r - 1.0, 1.0), h4)


def _steady_harmonics(
    element: ResetController,
    omega: float,
    ks: list[int],
    memory: Any,
    periods: int,
    points_per_period: int,
    tol: float,
) -> NDArray[np.complex128]:
    """The periodic steady state's harmonics, to the relative tolerance ``tol``.

    The run is doubled from ``periods`` periods until the harmonics of its last period and of the
    period half-way through agree within ``tol`` (a transient that has died by half the run), or,
    for a transient that decays only algebraically (a fractional state that keeps its memory), until
    two Richardson extrapolations over periods ``m, 2m, 4m`` and ``2m, 4m, 8m`` do.  (Two
    consecutive periods are no test: an algebraic transient ``c m^{-p}`` changes by ``p/m`` of
    itself from one period to the next.)  More than :data:`MAX_PERIODS` periods raise an
    :class:`~frachybrid.AnalysisError`.
    """
    from frachybrid.errors import AnalysisError

    n = max(periods, 2)
    while True:
        h = _period_harmonics(element, omega, ks, memory, n, points_per_period)
        scale = max(float(np.max(np.abs(h[-1]))), 1e-300)
        if float(np.max(np.abs(h[-1] - h[n // 2 - 1]))) <= tol * scale:
            return h[-1]
        if n >= 8:
            m = n // 8
            e1, e2 = _richardson(h, m), _richardson(h, 2 * m)
            if float(np.max(np.abs(e2 - e1))) <= tol * scale:
                return e2
        if 2 * n > MAX_PERIODS:
            raise AnalysisError(
                f"the numerical describing function at omega = {omega:g} rad/s did not settle to "
                f"tol = {tol:g} within {n} periods (periods {n // 2} and {n} differ by "
                f"{float(np.max(np.abs(h[-1] - h[n // 2 - 1]))) / scale:.2g} relative); raise tol"
            )
        n *= 2


def _splits_into_states(element: ResetController) -> bool:
    """Independent states (diagonal ``A_r``), each either fully reset to zero (an ``A_R`` row of
    zeros) or never reset (an identity row): then each reset state is a CI^α-like element alone."""
    A, R = np.asarray(element.A_r), np.asarray(element.A_R)
    diag = not np.any(A - np.diag(np.diag(A))) and not np.any(R - np.diag(np.diag(R)))
    return bool(diag and np.all(np.isin(np.diag(R), (0.0, 1.0))))


def linear_reset_hosidf(
    element: ResetController, omega: ArrayLike, harmonics: int = 1
) -> NDArray[np.complex128]:
    """Closed-form HOSIDFs of an integer-order linear reset element (any ``A_r``, partial ``A_R``).

    For ``x' = A x + B e``, ``u = C x + D e``, ``x⁺ = A_ρ x`` at every zero crossing of
    ``e = sin(ωt)`` (``A_ρ = A_R``; the map resets to zero), the steady state is half-wave
    antisymmetric.  On ``(0, π/ω)`` it is ``x = x_p(t) + e^{At} v`` with the sinusoidal response
    ``x_p = Im[(jωI - A)^{-1} B e^{jωt}]`` and ``v = x⁺_0 - x_p(0)``, where the post-reset state
    solves ``(I + A_ρ e^{Aπ/ω}) x⁺_0 = -A_ρ Γ``, ``Γ = x(π/ω⁻) - e^{Aπ/ω} x⁺_0`` the forced part
    of the half period.  The odd harmonics ``b_n + j a_n`` of ``u`` are then

    ``H_n = δ_{n1} (C (jωI - A)^{-1} B + D) + (2ω/π) j C (jnωI - A)^{-1} (e^{Aπ/ω} + I) v``

    (the closed form of Saikumar, Heinen and HosseinNia, CEP 2021, written for this
    convention); even harmonics vanish.

    Parameters
    ----------
    element : ResetController
        Integer-order (every ``alpha = 1``), reset to zero at every zero crossing of ``e``.
    omega : array_like
        Frequencies in rad/s.
    harmonics : int
        Highest odd harmonic; the result has shape ``(len(omega), (harmonics + 1) // 2)``.

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> import frachybrid as fh
    >>> N = linear_reset_hosidf(fh.clegg(), [2.0])[0, 0]
    >>> bool(np.isclose(N, fh.clegg_df([2.0])[0]))
    True
    """
    from scipy.linalg import expm

    if not np.all(np.asarray(element.alpha) == 1.0):
        raise ModelError(
            "linear_reset_hosidf: the closed form is for integer-order elements (every alpha = 1)"
        )
    w = frequencies(omega)
    harmonics = integer(harmonics, "harmonics", low=1)
    A = np.asarray(element.A_r, dtype=float)
    B = np.asarray(element.B_r, dtype=float)
    C = np.asarray(element.C_r, dtype=float)
    R = np.asarray(element.A_R, dtype=float)
    eye = np.eye(A.shape[0])
    ks = list(range(1, harmonics + 1, 2))
    out = np.zeros((w.size, len(ks)), dtype=complex)
    theta = reset_phase(element, w)
    for m, wk in enumerate(w.tolist()):
        E = expm(A * (math.pi / wk))
        G = _solve(1j * wk * eye - A, B.astype(complex), f"jωI - A_r at ω = {wk:g}")
        rot = np.exp(1j * theta[m])
        xp0 = (G * rot).imag  # Im[G e^{jθ}]: the sinusoidal response at the reset (τ = 0)
        # forced part of the half period: x(π/ω⁻) for x(0⁺) = 0 is x_p(π/ω) - e^{Aπ/ω} x_p(0) = -x_p0 - E x_p0
        gamma = -xp0 - E @ xp0
        x0 = np.real(_solve(eye + R @ E, (-R @ gamma).astype(complex), f"I + A_R e^(A_r π/ω) at ω = {wk:g}"))
        v = x0 - xp0
        tail = (E + eye) @ v
        for col, k in enumerate(ks):
            h = (
                (2 * wk / math.pi)
                * 1j
                * (C @ _solve(1j * k * wk * eye - A, tail.astype(complex), "jnωI - A_r"))
                * np.exp(-1j * k * theta[m])  # from the reset's time frame back to e's
            )
            if k == 1:
                h += C @ G + element.D_r
            out[m, col] = h
    return out


def reset_phase(element: ResetController, omega: ArrayLike) -> NDArray[np.float64]:
    """``θ = ωt_r`` in [0, π) of the resets for ``e = sin ωt``: 0 without a shaping filter, else
    where ``C_s e = |C_s(jω)| sin(ωt + arg C_s(jω))`` crosses zero, ``θ = -arg C_s(jω) mod π``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> C = fh.fore(1.0).with_shaping("1/(s+1)")  # a lag of 45° at 1 rad/s: resets 45° later
    >>> round(float(np.degrees(reset_phase(C, [1.0])[0])), 9)
    45.0
    """
    w = frequencies(omega)
    if element.shaping is None:
        return np.zeros(w.size)
    return np.asarray(np.mod(-np.angle(element.shaping.freqresp(w)), math.pi))


def _solve(M: NDArray[Any], b: NDArray[Any], what: str) -> NDArray[Any]:
    if np.linalg.cond(M) > 1e13:
        raise ModelError(f"no periodic steady state: {what} is singular")
    return np.asarray(np.linalg.solve(M, b))


def describing_function(
    element: Any,
    omega: ArrayLike,
    method: str = "closed_form",
    harmonics: int = 1,
    memory: Any = "restart",
    *,
    periods: int = 6,
    points_per_period: int = 4000,
    tol: float = 1e-4,
) -> NDArray[np.complex128]:
    """Describing function of a reset element or controller.

    Parameters
    ----------
    element : ResetController
        Reset to zero at every zero crossing of ``e`` (its feedforward, a path from ``r``, is not
        part of the ``e -> u`` describing function).
    omega : array_like
        Frequencies in rad/s.
    method : {"closed_form", "numerical"}
        ``"closed_form"``: every integer-order element (any ``A_r``, partial resets ``A_R``; see
        :func:`linear_reset_hosidf`), and fractional elements whose states are independent and
        each fully reset or never reset (CI^α closed forms under ``"restart"`` or ``"keep"``).
        Anything else is refused with the reason.  ``"periodic"`` (restart memory, orders in
        (0, 1]): the restart steady state solved over one half period
        (:func:`periodic_restart_hosidf`), to ``tol``.  ``"numerical"``: the periodic steady state of
        the element simulated with its own ``A_R`` (split into single states where they are
        independent and fully reset or never reset, so that no other state's memory is cut).
    harmonics : int
        ``1`` for the describing function; ``k > 1`` returns an array of shape
        ``(len(omega), (k+1)//2)`` with the odd harmonics ``1, 3, ..., k`` (HOSIDF).
    memory : str or MemoryPolicy
        Memory semantics: for ``"closed_form"`` ``"restart"`` or ``"keep"``; for ``"numerical"``
        any policy of :func:`frachybrid.simulate`.
    periods, points_per_period : int
        Starting simulation length (periods) and resolution for ``"numerical"``.
    tol : float
        ``"numerical"``: relative tolerance of the periodic steady state; the run is doubled until
        the harmonics settle to it (algebraic start-up transients by Richardson extrapolation over
        the periods), at most :data:`MAX_PERIODS` periods.

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> import frachybrid as fh
    >>> half = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 1.0, fh.ZeroCrossing(), A_R=0.5)
    >>> N = fh.describing_function(half, [1.0])
    >>> round(float(abs(N[0])), 4), round(float(np.degrees(np.angle(N[0]))), 2)
    (0.7164, -35.77)
    """
    if not isinstance(element, ResetController):
        raise ModelError(f"element must be a ResetController, got {type(element).__name__}")
    if not isinstance(element.condition, ZeroCrossing) or element.condition.direction != "either":
        raise ModelError("describing functions are defined here for resets at every zero crossing of e")
    if not isinstance(method, str) or method not in ("closed_form", "periodic", "numerical"):
        raise ModelError(f"method must be 'closed_form', 'periodic' or 'numerical', got {show(method)}")
    if method == "periodic" and _memory_name(memory) is None and _diffusive_rule(memory) is None:
        raise ModelError(
            "method='periodic' solves the restart, keep or diffusive steady state; got memory = "
            f"{show(memory)} (use method='numerical' for other policies)"
        )
    harmonics = integer(harmonics, "harmonics", low=1)
    if harmonics % 2 == 0:
        raise ModelError(f"harmonics must be an odd positive integer, got {harmonics!r}")
    periods = integer(periods, "periods", low=2, high=10_000)
    points_per_period = integer(points_per_period, "points_per_period", low=16, high=10**7)
    from frachybrid.hybrid.reset_controllers import ToZero

    if not isinstance(element.reset_map, ToZero):
        raise ModelError(
            "describing functions need reset to zero (ToZero): a reset to a value set by r or the "
            "plant makes the e -> u map depend on more than e"
        )
    tol = real(tol, "tol", low=0.0, low_open=True)
    w = frequencies(omega)
    ks = list(range(1, harmonics + 1, 2))
    if element.shaping is not None or not _splits_into_states(element):
        if method == "closed_form":
            if not np.all(np.asarray(element.alpha) == 1.0):
                raise ModelError(
                    "no closed form for a fractional reset element with coupled states or a partial "
                    "reset (A_R not 0/1 on its diagonal); use method='numerical'"
                )
            out = linear_reset_hosidf(element, w, harmonics)
        elif method == "periodic":
            out = _periodic(element, w, ks, memory, tol)
        else:
            out = np.array(
                [
                    _steady_harmonics(element, float(wk), ks, memory, periods, points_per_period, tol)
                    for wk in w
                ]
            )
        return out[:, 0] if harmonics == 1 else out
    out = np.zeros((w.size, len(ks)), dtype=complex)
    out[:, 0] += element.D_r
    for i in range(element.nstates):
        gain = element.C_r[i] * element.B_r[i]
        if gain != 0:
            out += gain * _state_harmonics(element, i, w, ks, method, memory, periods, points_per_period, tol)
    return out[:, 0] if harmonics == 1 else out


def _state_harmonics(
    element: ResetController,
    i: int,
    w: NDArray[np.float64],
    ks: list[int],
    method: str,
    memory: Any,
    periods: int,
    points_per_period: int,
    tol: float,
) -> NDArray[np.complex128]:
    """Harmonics of state ``i`` alone (``D^α x = a x + e``, ``u = x``), shape ``(len(w), len(ks))``:
    the frequency response for a state that is never reset, else its reset element's harmonics."""
    a, aii = float(element.alpha[i]), float(element.A_r[i, i])
    out = np.zeros((w.size, len(ks)), dtype=complex)
    if not element.reset_mask[i]:
        out[:, 0] = 1.0 / ((1j * w) ** a - aii)
        return out
    one = ResetController(aii, 1.0, 1.0, 0.0, a, ZeroCrossing())
    if method == "periodic":
        return _periodic(one, w, ks, memory, tol)
    if method == "numerical":
        return np.array(
            [_steady_harmonics(one, float(wk), ks, memory, periods, points_per_period, tol) for wk in w]
        )
    if a == 1.0:
        return linear_reset_hosidf(one, w, ks[-1])
    if aii != 0:
        raise ModelError(
            "closed forms exist for fractional pure (CI^α) reset integrators only (A_r[i,i] = 0); "
            "use method='numerical'"
        )
    return np.stack([cialpha_df(w, a, k, memory) for k in ks], axis=1)


def _diffusive_rule(memory: Any) -> str | None:
    """The reset rule of a diffusive memory (policy or name), else None."""
    from frachybrid.hybrid.memory import MEMORY

    policy = MEMORY.get(memory) if isinstance(memory, str) else memory
    return getattr(policy, "rule", None) if getattr(type(policy), "name", None) == "diffusive" else None


def _memory_name(memory: Any) -> str | None:
    """``"restart"``/``"keep"`` for those policies (by name or instance), else None."""
    name = memory if isinstance(memory, str) else getattr(type(memory), "name", None)
    return name if name in ("restart", "keep") else None


def _has_closed_form(element: ResetController, memory: Any) -> bool:
    """Whether ``method="closed_form"`` applies: integer order, or independent states fully reset or
    never reset whose fractional reset states are pure CI^α under restart or keep."""
    if np.all(np.asarray(element.alpha) == 1.0):
        return True
    if element.shaping is not None or not _splits_into_states(element) or _memory_name(memory) is None:
        return False
    frac_reset = (np.asarray(element.alpha) != 1.0) & element.reset_mask
    return bool(np.all(np.diag(np.asarray(element.A_r))[frac_reset] == 0.0))


def _keep_periodic_applies(element: ResetController) -> bool:
    """Whether the frequency-domain keep steady state applies: every reset state integer-order or a
    pure CI^α, reset states not driven by the others (see :func:`keep_hosidf`)."""
    from frachybrid.reset.closedloop import _checked_controller

    try:
        _checked_controller(element)
    except ModelError:
        return False
    return True


def _periodic(
    element: ResetController, w: NDArray[np.float64], ks: list[int], memory: Any, tol: float
) -> Any:
    rule = _diffusive_rule(memory)
    if rule is not None:  # exactly in the diffusive modes, to the quadrature's tolerance
        from frachybrid.reset.diffusive_hosidf import diffusive_hosidf

        quad = memory.tol if not isinstance(memory, str) else 1e-7
        return diffusive_hosidf(element, w, ks, rule, tol=min(quad, tol))
    if _memory_name(memory) == "keep":
        return keep_hosidf(element, w, ks)
    return periodic_restart_hosidf(element, w, ks, tol=tol)


def keep_hosidf(element: ResetController, omega: ArrayLike, ks: list[int]) -> NDArray[np.complex128]:
    """HOSIDFs of a reset element under ``memory="keep"``, exactly, in the frequency domain.

    Under keep a reset adds the jump ``Δ_k = (A_R - I) x(t_k⁻)`` to a state that keeps its whole
    history (``x = Σ_k Δ_k H(t - t_k) + I^α[A_r x + B_r e]``), so the element is linear plus the
    antiperiodic jump train, and its steady state is that of :func:`~frachybrid.pseudo_sensitivity`
    with no plant (the :class:`~frachybrid.LureLoop` ``z = e``, ``y = u``).  With no feedback the
    harmonic ``n`` of ``u`` is exact by itself (no truncated sum enters it); the jump solves a linear
    equation with the exact jump response ``-E (I + E)^{-1}``, ``E = e^{A_RR π/ω}``.  It applies
    where every reset state is integer-order or a pure CI^α (a fractional reset state with its own
    dynamics is refused) and reset states are not driven by the others.

    Parameters
    ----------
    element : ResetController
    omega : array_like
        Frequencies in rad/s.
    ks : list of int
        Odd harmonics.

    Returns
    -------
    ndarray of complex
        Shape ``(len(omega), len(ks))``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> H = keep_hosidf(fh.clegg(1.0, 0.5), [1.0], [1, 3])
    >>> closed = [fh.cialpha_df([1.0], 0.5, k, "keep")[0] for k in (1, 3)]  # CI^α: its closed form
    >>> bool(np.allclose(H[0], closed))
    True
    """
    from frachybrid.reset.closedloop import LureLoop, pseudo_sensitivity

    w = frequencies(omega)
    top = max(ks)
    ps = pseudo_sensitivity(LureLoop("1", "0", "0", "1", element), w, harmonics=top, memory="keep", tol=None)
    return np.asarray(ps.T[:, [(k - 1) // 2 for k in ks]])


def _auto_method(element: ResetController, memory: Any) -> str:
    """The closed form where one exists, else the one-period solution (restart: over a half period in
    time; keep: in the frequency domain), else simulation."""
    if _has_closed_form(element, memory):
        return "closed_form"
    if _diffusive_rule(memory) is not None:
        return "periodic"
    if _memory_name(memory) == "restart" and np.all(np.asarray(element.alpha) <= 1.0):
        return "periodic"
    if _memory_name(memory) == "keep" and _keep_periodic_applies(element):
        return "periodic"
    return "numerical"


def hosidf(
    element: Any,
    omega: ArrayLike,
    n: Any = 1,
    memory: Any = "restart",
    *,
    method: str = "auto",
    tol: float = 1e-4,
) -> NDArray[np.complex128]:
    """Higher-order sinusoidal-input describing functions ``H_n(ω)`` of a reset element.

    For ``e = sin(ωt)`` the periodic steady-state output is ``Σ_n |H_n| sin(nωt + arg H_n)``;
    ``n = 1`` is the describing function (:func:`describing_function`).  Resets at every zero
    crossing of ``e`` make the steady state half-wave antisymmetric, so even harmonics are exactly 0.

    Parameters
    ----------
    element : ResetController
        Reset to zero (``ToZero``, with any partial reset ``A_R``) at every zero crossing of ``e``.
    omega : array_like
        Frequencies in rad/s (``> 0``).
    n : int or sequence of int
        Harmonic(s), each ``>= 1``.
    memory : str or MemoryPolicy
        Memory semantics of fractional states (irrelevant at integer order).
    method : {"auto", "closed_form", "periodic", "numerical"}
        ``"auto"``: the closed form where one exists (every integer-order element, with coupled
        ``A_r``, partial ``A_R`` and ``D_r``; independent CI^α states under ``"restart"`` or
        ``"keep"``); else the periodic steady state solved directly (``"periodic"``: under
        ``"restart"`` with orders in (0, 1] over one half period, :func:`periodic_restart_hosidf`;
        under ``"keep"`` exactly in the frequency domain, :func:`keep_hosidf`; under a
        :class:`~frachybrid.Diffusive` rule exactly in the diffusive modes,
        :func:`~frachybrid.reset.diffusive_hosidf.diffusive_hosidf`); else the simulated
        periodic steady state converged to ``tol`` (see :func:`describing_function`).
    tol : float
        Relative tolerance of the ``"periodic"`` and ``"numerical"`` steady states.

    Returns
    -------
    ndarray of complex
        Shape ``(len(omega),)`` for an int ``n``, ``(len(omega), len(n))`` for a sequence.

    Examples
    --------
    >>> import frachybrid as fh
    >>> H = fh.hosidf(fh.clegg(), [1.0], n=[1, 2, 3])
    >>> np.round(np.abs(H[0]), 4).tolist()  # |H_3| = 4/(3π) for the Clegg integrator
    [1.619, 0.0, 0.4244]
    """
    if not isinstance(element, ResetController):
        raise ModelError(f"element must be a ResetController, got {type(element).__name__}")
    scalar = isinstance(n, (int, np.integer)) and not isinstance(n, bool)
    ns = [
        integer(k, "n", low=1)
        for k in ([n] if scalar else np.atleast_1d(np.asarray(n, dtype=object)).tolist())
    ]
    if not ns:
        raise ModelError("n: give at least one harmonic")
    if not isinstance(method, str) or method not in ("auto", "closed_form", "periodic", "numerical"):
        raise ModelError(
            f"method must be 'auto', 'closed_form', 'periodic' or 'numerical', got {show(method)}"
        )
    w = frequencies(omega)
    odd = sorted({k for k in ns if k % 2 == 1})
    out = np.zeros((w.size, len(ns)), dtype=complex)
    if odd:
        if method == "auto":
            method = _auto_method(element, memory)
        top = odd[-1]
        h = describing_function(element, w, method, top, memory, tol=tol).reshape(w.size, -1)
        for col, k in enumerate(ns):
            if k % 2 == 1:
                out[:, col] = h[:, (k - 1) // 2]
    return out[:, 0] if scalar else out


#: Most steps per half period of the semi-analytic restart steady state.
MAX_HALF_STEPS = 2**17


def _half_period(
    element: ResetController, w: float, m: int, theta: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Times and output over the first half period of the restart steady state, ``m`` steps.

    Under restart every state's lower terminal moves to each reset, so on ``[0, π/ω)`` the state is
    ``x(t) = Φ(t) x⁺ + F(t)``: ``Φ`` the responses to unit initial states and ``F`` the response to
    ``sin ωt`` from rest (each one exact solve of ``D^α x = A x + b``, order 2).  Half-wave symmetry
    and the reset give ``x⁺ = -A_R x(π/ω⁻)``, i.e. ``(I + A_R Φ(π/ω)) x⁺ = -A_R F(π/ω)``.
    """
    from frachybrid.timesim.api import solve_fde

    A, B = np.asarray(element.A_r), np.asarray(element.B_r)
    n, h = element.nstates, math.pi / w
    dt = h / m
    alpha = np.asarray(element.alpha)
    cols = [solve_fde(A, alpha, np.eye(n)[j], h, dt).x for j in range(n)]
    F = solve_fde(A, alpha, np.zeros(n), h, dt, forcing=lambda t: np.outer(np.sin(w * t + theta), B)).x
    Phi = np.stack(cols, axis=2)  # (m+1, n, n)
    R = np.asarray(element.A_R)
    x0 = _solve(np.eye(n) + R @ Phi[-1], -R @ F[-1], "I + A_R Φ(π/ω)")  # a real system
    x = Phi @ x0 + F
    t = np.linspace(0.0, h, m + 1)
    return t, x @ np.asarray(element.C_r) + element.D_r * np.sin(w * t + theta)


def _half_harmonics(
    t: NDArray[np.float64], u: NDArray[np.float64], w: float, ks: list[int]
) -> NDArray[np.complex128]:
    """Odd harmonics ``b_k + j a_k`` of the antiperiodic extension of ``u`` on ``[0, π/ω]``
    (composite Simpson: ``m`` even)."""
    h = t[1] - t[0]
    wts = np.ones(t.size)
    wts[1:-1:2], wts[2:-1:2] = 4.0, 2.0
    wts *= h / 3
    out = np.empty(len(ks), dtype=complex)
    for i, k in enumerate(ks):
        out[i] = (2 * w / math.pi) * np.sum(wts * u * np.exp(-1j * k * w * t)) * 1j
    return out


def periodic_restart_hosidf(
    element: ResetController, omega: ArrayLike, ks: list[int], *, tol: float = 1e-8
) -> NDArray[np.complex128]:
    """HOSIDFs of a (fractional) reset element under ``memory="restart"``, from one half period.

    The periodic steady state is solved for directly (:func:`_half_period`): no start-up transient,
    no simulated periods.  The half period is resolved with ``m = 256, 512, ...`` steps until two
    consecutive results agree to ``tol`` relative to the largest harmonic, then the last one is
    returned (the solver is order 2 and Simpson's rule order ``1 + α`` or better at the
    fractional start, so the last difference bounds the error).  Orders must be in (0, 1] (a
    restarted state of order in (1, 2] also needs its derivative's value, not defined by ``A_R``).

    Parameters
    ----------
    element : ResetController
        Reset to zero at every zero crossing of ``e``, any ``A_r`` and partial ``A_R``.
    omega : array_like
        Frequencies in rad/s.
    ks : list of int
        Odd harmonics.
    tol : float
        Relative tolerance.

    Returns
    -------
    ndarray of complex
        Shape ``(len(omega), len(ks))``.

    Examples
    --------
    >>> import frachybrid as fh
    >>> H = periodic_restart_hosidf(fh.clegg(1.0, 0.5), [1.0], [1])
    >>> bool(abs(H[0, 0] - fh.cialpha_df([1.0], 0.5)[0]) < 1e-7)
    True
    """
    from frachybrid.errors import AnalysisError

    if np.any(np.asarray(element.alpha) > 1.0):
        raise ModelError(
            "the restart steady state is defined here for orders in (0, 1]; a restarted state of "
            f"order above 1 also needs a derivative value (orders {np.asarray(element.alpha).tolist()})"
        )
    w = frequencies(omega)
    tol = real(tol, "tol", low=0.0, low_open=True)
    out = np.empty((w.size, len(ks)), dtype=complex)
    thetas = reset_phase(element, w)
    for i, wk in enumerate(w.tolist()):
        m, th = 256, float(thetas[i])
        rot = np.exp(-1j * np.asarray(ks) * th)  # the reset's time frame back to e's
        prev = _half_harmonics(*_half_period(element, wk, m, th), wk, ks) * rot
        while True:
            m *= 2
            cur = _half_harmonics(*_half_period(element, wk, m, th), wk, ks) * rot
            change = float(np.max(np.abs(cur - prev))) / max(float(np.max(np.abs(cur))), 1e-300)
            if change <= tol:
                break
            if m >= MAX_HALF_STEPS:
                raise AnalysisError(
                    f"the restart steady state at omega = {wk:g} rad/s did not settle to tol = {tol:g} "
                    f"within {m} steps per half period (last change {change:.2g})"
                )
            prev = cur
        out[i] = cur
    return out
