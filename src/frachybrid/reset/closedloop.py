"""Closed-loop frequency response of a reset control loop: HOSISFs and the pseudo-sensitivity.

For a unity loop ``e = r - y``, ``y = P u``, with a reset controller ``u = R[e]`` reset at every
zero crossing of ``e``, and ``r = sin(ωt)``, the periodic steady state with **two resets per
period** (at ``t_r + kπ/ω``) is found exactly in the frequency domain, following the idea of van
Eijk, Kostić and HosseinNia (IEEE L-CSS 2025): between resets the loop is linear, and a reset adds
the jump ``Δ_k = (-1)^k Δ = (A_R - I) x_r(t_k⁻)`` to the reset states, which acts like the impulse
train ``Σ_k Δ_k δ(t - t_k)`` into them.

Derivation (time measured from a reset, ``τ = t - t_r``, ``θ = ω t_r``)
    The impulse train has the odd Fourier coefficients ``c_n = ω/π``.  At harmonic ``n`` (``s = jnω``)
    the reset states' impulse path is ``Φ(s) diag(s^{α-1})`` with the controller resolvent
    ``Φ = (diag(s^α) - A_r)^{-1}`` (``s^{α-1} = 1`` at integer order; for a fractional state under
    ``memory="keep"`` a jump is a step of its value, ``x = Σ J_k H(t - t_k) + I^α[f]``).  So
    ``e_Δ`` has the harmonics ``g_n Δ`` with ``g_n = -S(s) P(s) C_r Φ(s) diag(s^{α-1}) c_n``,
    ``S = 1/(1 + P L)`` the linear sensitivity, and the linear response is
    ``e_lin = Im[e_1 e^{j(ωτ + θ)}]`` with ``e_1 = S(jω)(1 - P(jω) K_ff)``.
    The reset states' left limit is ``x_R(0⁻) = Im[X_1 e^{jθ}] + M Δ``: ``X_1 = Φ(jω) B_r e_1``,
    and ``M`` is the exact jump response ``-E (I + E)^{-1}``, ``E = e^{A_RR π/ω}`` (the
    antiperiodic solution of ``z' = A_RR z`` with the jumps), plus the harmonics of ``Φ B_r g_n``
    (the jumps fed back through the plant).  Both conditions are linear in ``Δ`` and in
    ``(sin θ, cos θ)``: ``Δ = (I - J M)^{-1} J (sin θ Re X_1 + cos θ Im X_1)``, ``J = (A_R - I)_RR``,
    and ``e(0) = 0`` gives ``tan θ`` in closed form, so no root finding is needed.
    The HOSISFs in the ``b_n + j a_n`` convention of :func:`~frachybrid.hosidf` are
    ``S_1 = e_1 + 2j g_1 Δ e^{-jθ}``, ``S_n = 2j g_n Δ e^{-jnθ}`` (``n`` odd > 1), even ones 0; for
    ``y = r - e`` they are ``T_1 = 1 - S_1``, ``T_n = -S_n``.  The pseudo-sensitivity is
    ``max_t |e(t)|`` over the period, the harmonic sum evaluated on a grid and refined.

Accuracy
    Everything but the harmonic sums is exact.  ``e`` is continuous at a reset (the plant is
    strictly proper) and its harmonics decay like ``n^{-1-ρ}`` for a plant of relative degree
    ``ρ``; ``harmonics`` truncates the sums, so a plant of relative degree 2 is resolved to ~1e-4
    with 21 harmonics and one of degree 1 needs more (``tests/reset/test_closedloop.py`` measures
    both against the simulator).

Where it does not apply it says so: ``two_resets`` is False where the solution's ``e`` crosses zero
between the two assumed resets (more resets happen; ``resets_per_period`` counts them), and the
analysis refuses loops it cannot describe (a switched plant, a plant with feedthrough, a reset state
driven by non-reset states, a fractional reset state with its own dynamics, fractional states under
a memory other than ``keep``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import frequencies, integer
from frachybrid.errors import ModelError
from frachybrid.models.statespace import jw_power, resolvent

__all__ = ["LureLoop", "PseudoSensitivity", "crossover_grid", "pseudo_sensitivity"]

#: Grid points per half period on which ``max |e|`` is searched (then refined by a parabola).
GRID = 256


@dataclass(frozen=True)
class PseudoSensitivity:
    """Closed-loop harmonics of a reset loop driven by ``r = sin(ωt)`` (:func:`pseudo_sensitivity`).

    Attributes
    ----------
    omega : ndarray
        Frequencies, rad/s.
    magnitude : ndarray
        Pseudo-sensitivity ``|S_∞(ω)| = max_t |e(t)|`` of the periodic steady state.
    harmonics : tuple of int
        The odd harmonics ``1, 3, ..., N`` of the columns of ``S`` and ``T``.
    S, T : ndarray of complex
        HOSISFs ``r → e`` and ``r → y`` of a unity loop (``w → z`` and ``w → y`` of a
        :class:`LureLoop`), shape ``(len(omega), len(harmonics))``.
    linear : ndarray of complex
        The base linear loop's sensitivity ``S(jω)`` (no resets; ``w → z`` of a :class:`LureLoop`).
    reset_phase : ndarray
        ``θ = ω t_r`` in [0, π): the resets are at ``t = (θ + kπ)/ω``.
    resets_per_period : ndarray of int
        Zero crossings of the solution's ``e`` per period (2 where the assumption holds).
    two_resets : ndarray of bool
        Where the two-resets-per-period assumption holds (elsewhere the values are not the loop's).
    harmonics_used : ndarray of int
        Truncation of the harmonic sums reached per frequency (see ``tol``).
    error_estimate : ndarray
        Relative change of the peak and HOSISFs at the last refinement (NaN where none was made):
        ``<= tol`` where two resets per period hold.  Where they do not, refinement stops once the
        flag is settled, and this says how far the (not physical) values still moved.
    settings : dict
        ``harmonics``, ``tol`` and ``memory`` as given.

    Examples
    --------
    >>> import frachybrid as fh
    >>> loop = fh.Loop("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0))
    >>> ps = fh.pseudo_sensitivity(loop, [0.1, 1.0])
    >>> bool(ps.two_resets.all()), round(float(ps.magnitude[0]), 4)
    (True, 0.1036)
    """

    omega: NDArray[np.float64]
    magnitude: NDArray[np.float64]
    harmonics: tuple[int, ...]
    S: NDArray[np.complex128]
    T: NDArray[np.complex128]
    linear: NDArray[np.complex128]
    reset_phase: NDArray[np.float64]
    resets_per_period: NDArray[np.int64]
    two_resets: NDArray[np.bool_]
    harmonics_used: NDArray[np.int64]
    error_estimate: NDArray[np.float64]
    settings: dict[str, Any] = field(default_factory=dict)

    def valid_peak_index(self) -> int:
        """Index of the largest ``magnitude`` where two resets per period hold (-1 if nowhere)."""
        if not self.two_resets.any():
            return -1
        return int(np.argmax(np.where(self.two_resets, self.magnitude, -np.inf)))

    def to_pandas(self) -> Any:
        """A DataFrame over ``omega``: the magnitude, ``|S|`` of the base loop, the flags, ``|S_n|``."""
        import pandas as pd

        cols: dict[str, Any] = {
            "omega": self.omega,
            "pseudo_sensitivity": self.magnitude,
            "linear_abs_S": np.abs(self.linear),
            "resets_per_period": self.resets_per_period,
            "two_resets": self.two_resets,
        }
        for i, n in enumerate(self.harmonics):
            cols[f"abs_S{n}"] = np.abs(self.S[:, i])
        return pd.DataFrame(cols)

    def plot(self, **kwargs: Any) -> Any:
        """Plot with :func:`frachybrid.plotting.frequency.pseudo_sensitivity_plot`; returns the figure."""
        from frachybrid.plotting.frequency import pseudo_sensitivity_plot

        return pseudo_sensitivity_plot(self, **kwargs)

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html

        k = self.valid_peak_index()
        return summary_html(
            "Pseudo-sensitivity",
            [
                ("frequencies", int(self.omega.size)),
                ("harmonics", f"1..{self.harmonics[-1]} (odd)"),
                ("peak |S∞| where two resets hold", float(self.magnitude[k]) if k >= 0 else "nowhere"),
                ("at ω (rad/s)", float(self.omega[k]) if k >= 0 else "—"),
                ("peak linear |S|", float(np.max(np.abs(self.linear)))),
                ("two resets per period", bool(self.two_resets.all())),
            ],
        )


def crossover_grid(
    controller: Any, plant: Any, decades: float = 2.0, points: int = 200
) -> NDArray[np.float64]:
    """Frequencies (rad/s) for a reset loop's closed-loop analysis: ``points`` log-spaced over
    ``decades`` either side of the base linear loop's gain crossover (1 rad/s where the base loop
    has none or the controller no base transfer function).

    Examples
    --------
    >>> import frachybrid as fh
    >>> w = crossover_grid(fh.fore(1.0), "1/(s*(s+1))", points=5)
    >>> w.size, bool(w[0] < w[-1])
    (5, True)
    """
    from frachybrid.errors import FrachybridError
    from frachybrid.frequency.margins import margins
    from frachybrid.models.transfer import as_ftf

    try:
        wc = float(margins(controller.base() * as_ftf(plant, "plant")).gain_crossover)
    except FrachybridError:  # no base transfer function: a neutral centre
        wc = math.nan
    centre = math.log10(wc) if math.isfinite(wc) and wc > 0 else 0.0
    n = integer(points, "points", low=2, high=MAX_FREQUENCIES)
    return np.logspace(centre - decades, centre + decades, n)


def _policy_name(memory: Any) -> str:
    from frachybrid.hybrid.memory import as_memory

    return str(as_memory(memory).name)


@dataclass(frozen=True)
class LureLoop:
    """A reset control loop in Lur'e form: the reset controller ``u = R[z]`` in feedback with linear
    blocks, ``z = G_wz w + G_uz u`` (the controller's input) and ``y = G_wy w + G_uy u`` (an output
    of interest), for one exogenous input ``w``.

    A unity loop with plant ``P`` is ``G_wz = 1``, ``G_uz = -P``, ``G_wy = 0``, ``G_uy = P``
    (:func:`pseudo_sensitivity` of a :class:`~frachybrid.Loop` builds exactly this).

    Parameters
    ----------
    G_wz, G_uz, G_wy, G_uy : model
        Proper transfer functions (strings, fractional transfer functions, python-control models);
        ``G_uz`` strictly proper, so that ``z`` is continuous at a reset.
    controller : ResetController

    Examples
    --------
    >>> import frachybrid as fh
    >>> lure = fh.LureLoop("1", "-1/(s*(s+1))", "0", "1/(s*(s+1))", fh.fore(1.0, k=1.0))
    >>> ps = fh.pseudo_sensitivity(lure, [3.0])  # the unity loop again
    >>> round(float(ps.magnitude[0]), 4)
    1.0414
    """

    G_wz: Any
    G_uz: Any
    G_wy: Any
    G_uy: Any
    controller: Any

    def __init__(self, G_wz: Any, G_uz: Any, G_wy: Any, G_uy: Any, controller: Any) -> None:
        from frachybrid.hybrid.reset_controllers import ResetController
        from frachybrid.models.transfer import as_ftf

        for name, G in (("G_wz", G_wz), ("G_uz", G_uz), ("G_wy", G_wy), ("G_uy", G_uy)):
            F = as_ftf(G, name)
            if F.delay or not F.is_proper:
                raise ModelError(f"{name} must be a proper transfer function without delay, got {F}")
            object.__setattr__(self, name, F)
        if not self.G_uz.is_strictly_proper:
            raise ModelError(
                f"G_uz = {self.G_uz} has feedthrough: z then jumps at a reset and its zero crossing is "
                "not defined by the two-resets model (G_uz must be strictly proper)"
            )
        if not isinstance(controller, ResetController):
            raise ModelError(f"controller must be a ResetController, got {type(controller).__name__}")
        object.__setattr__(self, "controller", controller)


@dataclass(frozen=True)
class _Problem:
    """The reset controller, its reset-state mask and the four blocks' frequency responses."""

    C: Any
    R: NDArray[np.bool_]
    blocks: Any  # callable: |s| grid -> (G_wz, G_uz, G_wy, G_uy) responses


def _state_space_response(p: Any, sabs: NDArray[np.float64]) -> NDArray[np.complex128]:
    return np.asarray(p.freqresp(sabs.ravel())).reshape(sabs.shape)


def _unity_blocks(p: Any, ff: float) -> Any:
    def blocks(sabs: NDArray[np.float64]) -> tuple[Any, Any, Any, Any]:
        P = _state_space_response(p, sabs)
        return 1.0 - P * ff, -P, P * ff, P

    return blocks


def _lure_blocks(lure: LureLoop) -> Any:
    def blocks(sabs: NDArray[np.float64]) -> tuple[Any, Any, Any, Any]:
        wz, uz, wy, uy = (_response(G, sabs) for G in (lure.G_wz, lure.G_uz, lure.G_wy, lure.G_uy))
        return wz, uz, wy, uy

    return blocks


def _checked_controller(C: Any) -> NDArray[np.bool_]:
    from frachybrid.hybrid.reset_controllers import ToZero, ZeroCrossing

    if not isinstance(C.condition, ZeroCrossing) or C.condition.direction != "either":
        raise ModelError(
            "pseudo_sensitivity: resets at every zero crossing of e only (fixed instants or other "
            f"conditions have no two-resets-per-period steady state), got {type(C.condition).__name__}"
        )
    if not isinstance(C.reset_map, ToZero):
        raise ModelError(
            "pseudo_sensitivity: reset maps other than ToZero (with any partial A_R) make the jump "
            f"depend on r or the plant, got {type(C.reset_map).__name__}"
        )
    R = np.asarray(C.reset_mask)
    A, AR = np.asarray(C.A_r), np.asarray(C.A_R) - np.eye(C.nstates)
    if np.any(A[np.ix_(R, ~R)]) or np.any(AR[np.ix_(R, ~R)]):
        raise ModelError(
            "pseudo_sensitivity: a reset state driven by, or reset from, a non-reset state (A_r or A_R "
            "coupling reset rows to other states) is not supported; put the reset element first"
        )
    frac = np.asarray(C.alpha) != 1.0
    if np.any(A[frac & R]):
        raise ModelError(
            "pseudo_sensitivity: a fractional reset state with its own dynamics (a non-zero A_r row) "
            "has a jump response whose harmonics decay like n^(-1-α); only pure CI^α reset states "
            "are fractional here"
        )
    return R


def _integer(G: Any) -> bool:
    return all(float(q).is_integer() for _, q in (*G.num, *G.den))


def _checked(loop: Any, memory: Any) -> _Problem:
    """The problem of a unity :class:`~frachybrid.Loop` or a :class:`LureLoop`, refused with the
    reason where the analysis does not describe it."""
    from frachybrid.hybrid.loop import Loop

    if isinstance(loop, LureLoop):
        C, fractional = (
            loop.controller,
            not all(_integer(G) for G in (loop.G_wz, loop.G_uz, loop.G_wy, loop.G_uy)),
        )
        blocks = _lure_blocks(loop)
    elif isinstance(loop, Loop):
        C = loop.controller.reset
        if C is None:
            raise ModelError("pseudo_sensitivity: the loop's controller has no reset (use fh.sensitivity)")
        if len(loop.plant.subsystems) != 1:
            raise ModelError(
                "pseudo_sensitivity: one plant mode only (a switched plant has no single steady state)"
            )
        p = loop.plant.subsystems[0]
        if p.D != 0:
            raise ModelError(
                f"pseudo_sensitivity: the plant has feedthrough D = {p.D!r}; e then jumps at a reset and "
                "its zero crossing is not defined by the two-resets model (use a strictly proper plant)"
            )
        fractional = not np.all(p.alpha == 1.0)
        blocks = _unity_blocks(p, loop.feedforward)
    else:
        raise ModelError(f"loop must be a frachybrid.Loop or a LureLoop, got {type(loop).__name__}")
    R = _checked_controller(C)
    if (fractional or np.any(np.asarray(C.alpha) != 1.0)) and _policy_name(memory) != "keep":
        raise ModelError(
            f"pseudo_sensitivity: memory = {memory!r} with fractional states; the frequency-domain "
            "model (linear flow plus jumps) is the loop under memory='keep'; under restart a reset "
            "also cuts fractional memory, which no linear model describes: simulate instead"
        )
    return _Problem(C, R, blocks)


def pseudo_sensitivity(
    loop: Any, omega: ArrayLike, harmonics: int = 21, memory: Any = "keep", *, tol: float | None = 1e-4
) -> PseudoSensitivity:
    """HOSISFs and pseudo-sensitivity of a reset loop, for ``r = sin(ωt)`` (see the module docstring).

    Parameters
    ----------
    loop : Loop or LureLoop
        A unity loop with one plant mode (strictly proper; fractional allowed) and a
        :class:`~frachybrid.ResetController` reset to zero (any partial ``A_R``) at every zero
        crossing of ``e`` (its reference, disturbance and noise are not used; its feedforward is);
        or the same controller in a general :class:`LureLoop`.
    omega : array_like
        Frequencies in rad/s (``> 0``).
    harmonics : int
        Highest odd harmonic ``N`` of the returned HOSISFs, and the first truncation of the sums
        (odd, ``>= 1``).
    memory : str or MemoryPolicy
        Must be ``"keep"`` when the loop has fractional states (the model's semantics); any policy
        at integer order, where they coincide.
    tol : float or None
        Relative tolerance of the harmonic sums: at each frequency the truncation is tripled
        (``N, 3N, 9N, ...``, at most :data:`MAX_HARMONICS`) until the peak and the returned
        HOSISFs change by at most ``tol`` relative to the peak (where more than two resets per
        period happen, only until that flag is the same at two truncations).  ``None`` keeps ``N`` harmonics
        (the fastest; its error is that of the truncation).

    Returns
    -------
    PseudoSensitivity
        ``harmonics_used`` gives the truncation reached per frequency.

    Raises
    ------
    AnalysisError
        If ``tol`` is not reached within :data:`MAX_HARMONICS` harmonics (the message gives the
        change reached).

    Examples
    --------
    >>> import frachybrid as fh
    >>> loop = fh.Loop("1/(s*(s+1))", fh.fore(1.0, 0.0, k=1.0))
    >>> ps = fh.pseudo_sensitivity(loop, [3.0])
    >>> round(float(ps.magnitude[0]), 4), int(ps.resets_per_period[0])
    (1.0414, 2)
    """
    from frachybrid._checks import real
    from frachybrid.errors import AnalysisError

    w = frequencies(omega)
    if w.size > MAX_FREQUENCIES:
        raise ModelError(f"omega: {w.size} frequencies, more than MAX_FREQUENCIES = {MAX_FREQUENCIES}")
    N = integer(harmonics, "harmonics", low=1, high=MAX_HARMONICS)
    if N % 2 == 0:
        raise ModelError(f"harmonics must be odd (even harmonics vanish), got {N!r}")
    if tol is not None:
        tol = real(tol, "tol", low=0.0, low_open=True)
    pb = _checked(loop, memory)
    sol = _solve_chunked(pb, w, N, N)
    used = np.full(w.size, N, dtype=np.int64)
    pending = np.arange(w.size) if tol is not None else np.arange(0)
    n_cur, last = N, np.full(w.size, np.nan)
    while pending.size:
        if 3 * n_cur > MAX_HARMONICS:
            raise AnalysisError(
                f"pseudo_sensitivity: the harmonic sums did not settle to tol = {tol:g} within "
                f"{n_cur} harmonics at omega = {w[pending[0]]:g} rad/s (last relative change "
                f"{last[pending[0]]:.2g}); where two resets per period hold, values to that accuracy "
                "come from tol=None with many harmonics"
            )
        n_cur *= 3
        finer = _solve_chunked(pb, w[pending], n_cur, N)
        last[pending] = _changes(sol, finer, pending)
        # where more resets happen the two-reset values are not the loop's: refine only until the
        # flag itself is settled (the same crossing count at two truncations)
        settled_flag = (finer["crossings"] > 0) & (finer["crossings"] == sol["crossings"][pending])
        for key, val in finer.items():
            sol[key][pending] = val
        used[pending] = n_cur
        pending = pending[(last[pending] > tol) & ~settled_flag]
    crossings = sol["crossings"]
    return PseudoSensitivity(
        omega=w,
        magnitude=sol["magnitude"],
        harmonics=tuple(range(1, N + 1, 2)),
        S=sol["S"],
        T=sol["T"],
        linear=sol["linear"],
        reset_phase=sol["theta"],
        resets_per_period=2 + 2 * crossings,
        two_resets=crossings == 0,
        harmonics_used=used,
        error_estimate=last,
        settings={"harmonics": N, "tol": tol, "memory": _policy_name(memory)},
    )


#: Most frequencies of one call (a stated budget, checked before any work).
MAX_FREQUENCIES = 100_000

#: Largest truncation of the harmonic sums.
MAX_HARMONICS = 60_001

#: Most (frequency, harmonic) pairs formed at once (memory: ~16 n² bytes each).
CHUNK = 400_000


def _changes(coarse: dict[str, Any], fine: dict[str, Any], idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """Relative change of the peak and HOSISFs from ``coarse`` (rows ``idx``) to ``fine``."""
    scale = np.maximum(fine["magnitude"], 1e-300)
    d = np.maximum(
        np.abs(fine["magnitude"] - coarse["magnitude"][idx]),
        np.max(np.abs(fine["S"] - coarse["S"][idx]), axis=1),
    )
    return np.asarray(d / scale)


def _solve_chunked(pb: _Problem, w: NDArray[np.float64], N: int, keep: int) -> dict[str, Any]:
    """:func:`_solve` over chunks of frequencies of at most :data:`CHUNK` harmonic pairs."""
    per = max(1, CHUNK // ((N + 1) // 2))
    out = [_solve(pb, w[i : i + per], N, keep) for i in range(0, w.size, per)]
    return {k: np.concatenate([o[k] for o in out]) for k in out[0]}


def _solve(pb: _Problem, w: NDArray[np.float64], N: int, keep: int) -> dict[str, Any]:
    """The two-reset periodic solution with odd harmonics up to ``N`` (HOSISFs up to ``keep``)."""
    C, R = pb.C, pb.R
    ns = np.arange(1, N + 1, 2)
    sabs = w[:, None] * ns[None, :]  # |s| = nω, shape (nw, K)
    Gwz, Guz, Gwy, Guy = (np.broadcast_to(np.asarray(G, dtype=complex), sabs.shape) for G in pb.blocks(sabs))
    A, B, Cr, alpha = np.asarray(C.A_r), np.asarray(C.B_r), np.asarray(C.C_r), np.asarray(C.alpha)
    Phi = resolvent(A, alpha, sabs)
    PhiB = Phi @ B
    L = PhiB @ Cr + C.D_r
    ret = 1.0 - Guz * L
    if np.any(np.abs(ret) < 1e-12):
        wk, nk = np.argwhere(np.abs(ret) < 1e-12)[0]
        raise ModelError(
            f"pseudo_sensitivity: 1 + P L vanishes at {ns[nk]} × omega = {ns[nk] * w[wk]:g} rad/s (the "
            "base loop has a pole on the imaginary axis there): no periodic steady state"
        )
    S = 1.0 / ret
    # z per unit jump of each reset state: S G_uz C Φ diag(s^{α-1}) c_n, c_n = ω/π (unity: -S P ...)
    Q = np.einsum("i,...ij->...j", Cr, Phi) * jw_power(sabs, alpha, -1.0) * (w[:, None, None] / math.pi)
    g = ((S * Guz)[..., None] * Q)[..., R]  # (nw, K, r)
    e1 = S[:, 0] * Gwz[:, 0]
    X1 = (PhiB[:, 0] * e1[:, None])[:, R]
    fb = 2 * np.real(np.einsum("wki,wkj->wij", PhiB[..., R], g))  # x_R(0⁻) through the loop
    M = fb + _jump_response(A[np.ix_(R, R)], w)
    J = (np.asarray(C.A_R) - np.eye(C.nstates))[np.ix_(R, R)]
    K = np.eye(int(R.sum())) - J @ M
    pq = np.linalg.solve(K, (J @ np.stack([X1.real, X1.imag], axis=-1)))  # (nw, r, 2)
    # the reset trigger z_s = C_s z (z itself without a shaping filter) is zero at τ = 0
    Cs = np.ones_like(sabs, dtype=complex) if C.shaping is None else _response(C.shaping, sabs)
    G = 2 * np.real((Cs[..., None] * g).sum(axis=1))  # z_s(0) per unit jump
    es1 = Cs[:, 0] * e1
    a1 = es1.real + np.einsum("wi,wi->w", G, pq[..., 0])
    a2 = es1.imag + np.einsum("wi,wi->w", G, pq[..., 1])
    theta = np.mod(np.arctan2(-a2, a1), math.pi)
    delta = np.sin(theta)[:, None] * pq[..., 0] + np.cos(theta)[:, None] * pq[..., 1]
    a = np.einsum("wki,wi->wk", g, delta)  # harmonics of z_Δ, τ-frame coefficients
    mag = _peak(_waveform(e1, theta, a, ns), e1, theta, a, ns)
    crossings = _crossings(_waveform(es1, theta, Cs * a, ns))
    k = (keep + 1) // 2
    rot = np.exp(-1j * ns[None, :k] * theta[:, None])
    Sn = 2j * a[:, :k] * rot
    Sn[:, 0] += e1
    # u = L z + (jumps through C Φ): its harmonics, then y = G_wy w + G_uy u
    ua = L[:, :k] * a[:, :k] + np.einsum("wki,wi->wk", Q[:, :k][..., R], delta)
    Un = 2j * ua * rot
    Un[:, 0] += L[:, 0] * e1
    Tn = Guy[:, :k] * Un
    Tn[:, 0] += Gwy[:, 0]
    return {
        "magnitude": mag,
        "crossings": crossings,
        "theta": theta,
        "S": Sn,
        "T": Tn,
        "linear": S[:, 0] * Gwz[:, 0],
    }


def _jump_response(ARR: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
    """``z(0⁻) = -E (I + E)^{-1}`` per unit jump, ``E = e^{A_RR π/ω}``: the antiperiodic response of
    the reset states' own dynamics to the jumps ``±Δ`` (shape ``(len(w), r, r)``)."""
    from scipy.linalg import expm

    eye = np.eye(ARR.shape[0])
    out = np.zeros((w.size, *ARR.shape))
    if ARR.size == 0:  # nothing is reset (A_R = I): the linear loop
        return out
    for m, wk in enumerate(w.tolist()):
        E = expm(ARR * (math.pi / wk))
        IE = eye + E
        if np.linalg.cond(IE) > 1e13:
            raise ModelError(
                f"pseudo_sensitivity: I + exp(A_r π/ω) is singular at omega = {wk:g} rad/s (the reset "
                "states resonate at an odd multiple of ω): no antiperiodic steady state"
            )
        out[m] = -np.linalg.solve(IE.T, E.T).T
    return out


def _response(S: Any, sabs: NDArray[np.float64]) -> NDArray[np.complex128]:
    """``G(jnω)`` of a transfer function (a shaping filter, a Lur'e block) on the ``(nw, K)`` grid
    (its exact frequency response)."""
    return np.asarray(S.freqresp(sabs.ravel())).reshape(sabs.shape)


def _phases() -> NDArray[np.float64]:
    return np.linspace(0.0, math.pi, GRID + 1)


def _waveform(
    e1: NDArray[np.complex128], theta: NDArray[np.float64], a: NDArray[np.complex128], ns: NDArray[np.int64]
) -> NDArray[np.float64]:
    """The signal with linear part ``Im[e1 e^{j(φ + θ)}]`` and jump harmonics ``a`` on ``φ ∈ [0, π]``."""
    phi = _phases()
    e = np.imag(e1[:, None] * np.exp(1j * (phi[None, :] + theta[:, None])))
    return np.asarray(e + 2 * np.real(a @ np.exp(1j * np.outer(ns, phi))))


def _peak(
    e: NDArray[np.float64],
    e1: NDArray[np.complex128],
    theta: NDArray[np.float64],
    a: NDArray[np.complex128],
    ns: NDArray[np.int64],
) -> NDArray[np.float64]:
    """``max |e|`` over the half period: the grid's largest, refined at a parabola's vertex."""
    phi = _phases()
    absv = np.abs(e)
    k = np.clip(np.argmax(absv, axis=1), 1, GRID - 1)
    rows = np.arange(e.shape[0])
    y0, y1, y2 = absv[rows, k - 1], absv[rows, k], absv[rows, k + 1]
    den = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(den < 0, 0.5 * (y0 - y2) / den, 0.0)
    off = np.clip(off, -1.0, 1.0)
    # evaluate the series at the parabola's vertex (exact value there, not the parabola's)
    phv = phi[k] + off * (math.pi / GRID)
    ev = np.imag(e1 * np.exp(1j * (phv + theta))) + 2 * np.real(
        np.sum(a * np.exp(1j * np.outer(phv, ns)), axis=1)
    )
    return np.asarray(np.maximum(np.max(absv, axis=1), np.abs(ev)))


def _crossings(e: NDArray[np.float64]) -> NDArray[np.int64]:
    """Sign changes strictly inside the half period (values within 1e-9 of the peak count as 0)."""
    inner = e[:, 1:-1]
    scale = np.max(np.abs(e), axis=1, keepdims=True)
    sig = np.where(np.abs(inner) > 1e-9 * scale, np.sign(inner), 0.0)
    crossings = np.zeros(e.shape[0], dtype=np.int64)
    for r in range(e.shape[0]):
        s = sig[r][sig[r] != 0]
        crossings[r] = int(np.count_nonzero(s[1:] != s[:-1]))
    return crossings
