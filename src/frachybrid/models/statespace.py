"""Fractional state space with one order per state, and realisations of transfer functions.

``D^{α_i} x_i = (A x + B u)_i``, ``y = C x + D u`` with Caputo derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import order, real, real_array
from frachybrid.errors import ModelError

__all__ = ["FractionalStateSpace", "jw_power", "realize", "resolvent"]

MAX_ORDER = 2.0


def _mat(name: str, m: ArrayLike, shape: tuple[int, int]) -> NDArray[np.float64]:
    raw = real_array(m, name)
    a = raw.reshape(shape) if raw.size == math.prod(shape) and raw.size else None
    if a is None:
        if raw.size == 0 and math.prod(shape) == 0:
            a = np.zeros(shape)
        else:
            raise ModelError(
                f"{name}: expected {math.prod(shape)} values (shape {shape}), got shape {raw.shape}"
            )
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class FractionalStateSpace:
    """An immutable SISO fractional state-space model with per-state orders.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n,) or (n, 1) array_like
    C : (n,) or (1, n) array_like
    D : float
    alpha : float or (n,) array_like
        Caputo order of each state, in (0, 2].

    Examples
    --------
    >>> sys = FractionalStateSpace([[-1.0]], [1.0], [1.0], 0.0, 0.5)
    >>> sys.alpha
    array([0.5])
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: float
    alpha: NDArray[np.float64]

    def __init__(self, A: ArrayLike, B: ArrayLike, C: ArrayLike, D: float, alpha: ArrayLike) -> None:
        a = np.atleast_2d(real_array(A, "A"))
        n = a.shape[0]
        if a.ndim != 2 or a.shape != (n, n):
            raise ModelError(f"A must be square, got shape {a.shape}")
        object.__setattr__(self, "A", _mat("A", a, (n, n)))
        object.__setattr__(self, "B", _mat("B", B, (n, 1)))
        object.__setattr__(self, "C", _mat("C", C, (1, n)))
        object.__setattr__(self, "D", real(D, "D"))
        al_in = real_array(alpha, "alpha")
        if al_in.size not in (1, n) and n:
            raise ModelError(f"alpha: expected 1 or {n} orders, got {al_in.size}")
        al = np.array(
            [
                order(v, "alpha", high=MAX_ORDER)
                for v in np.broadcast_to(al_in.ravel()[:1] if al_in.size == 1 else al_in.ravel(), (n,))
            ]
        )
        al.setflags(write=False)
        object.__setattr__(self, "alpha", al)

    @property
    def nstates(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def is_integer_order(self) -> bool:
        """True if every order is 1."""
        return bool(np.all(self.alpha == 1.0))

    def freqresp(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response ``C (diag((jω)^α) - A)^{-1} B + D`` at ``omega`` (rad/s), vectorised
        over the frequencies (:func:`resolvent`)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        Phi = resolvent(self.A, self.alpha, w)
        return np.asarray(np.einsum("i,...ij,j->...", self.C[0], Phi, self.B[:, 0]) + self.D)


def jw_power(omega: ArrayLike, alpha: ArrayLike, shift: float = 0.0) -> NDArray[np.complex128]:
    """``(jω)^(α + shift)`` for every frequency (rad/s, ``>= 0``) and order, on a trailing order axis
    (``0^a = 0`` for ``a > 0``).

    Examples
    --------
    >>> np.round(jw_power([4.0], [0.5]), 12)  # (4j)^0.5 = 2 e^{jπ/4}
    array([[1.41421356+1.41421356j]])
    """
    w = np.asarray(omega, dtype=float)
    a = np.asarray(alpha, dtype=float) + shift
    with np.errstate(divide="ignore"):
        logw = np.log(w)[..., None]
    with np.errstate(invalid="ignore"):
        out = np.exp(a * (logw + 0.5j * np.pi))
    return np.asarray(np.where(np.isfinite(logw), out, 0.0))


def resolvent(A: ArrayLike, alpha: ArrayLike, omega: ArrayLike) -> NDArray[np.complex128]:
    """``(diag((jω)^α) - A)^{-1}`` at every frequency of ``omega`` (any shape, rad/s): shape
    ``omega.shape + (n, n)``, one batched inversion.

    Examples
    --------
    >>> resolvent([[-1.0]], [1.0], [1.0])  # 1/(j + 1)
    array([[[0.5-0.5j]]])
    """
    Am = np.asarray(A, dtype=float)
    w = np.asarray(omega, dtype=float)
    n = Am.shape[0]
    M = -np.broadcast_to(Am, (*w.shape, n, n)).astype(complex)
    idx = np.arange(n)
    M[..., idx, idx] += jw_power(w, alpha)
    return np.asarray(np.linalg.inv(M))


def realize(G: Any) -> FractionalStateSpace:
    """Realise a proper transfer function as fractional state space (zero initial state).

    The *chain* realisation: with the sorted union ``0 = e_0 < e_1 < ... < e_n`` of
    the exponents of ``N`` and ``D``, states ``x_{k+1} = D^{e_k} z`` of a partial
    state ``z`` with ``D(s) Z = U`` satisfy ``D^{e_{k+1} - e_k} x_{k+1} = x_{k+2}``
    and the last one solves ``D(s) z = u`` for its highest derivative; the output
    is ``y = Σ n_k D^{e_k} z``.  Sequential Caputo derivatives of a zero-initial
    state compose like ``s^a s^b = s^{a+b}``, so the transfer function is exactly
    ``N/D``.  Gaps larger than 2 are split into equal orders ``<= 2``.  For a
    commensurate system this is the controllable canonical form in ``s^q``.

    Parameters
    ----------
    G : model
        A proper transfer function without delay.

    Returns
    -------
    FractionalStateSpace

    Raises
    ------
    ModelError
        If ``G`` is improper or has a delay.

    Examples
    --------
    >>> import frachybrid as fh
    >>> ss = fh.realize("1/(s^0.5+1)")
    >>> ss.alpha.tolist()
    [0.5]
    """
    from frachybrid.models.transfer import as_ftf

    g = as_ftf(G)
    if not g.is_proper:
        raise ModelError(f"cannot realise an improper system: {g}")
    if g.delay:
        raise ModelError(f"cannot realise a delay (delay {g.delay!r} s) as fractional state space")
    top = g.den[0][1]
    if top == 0:
        return FractionalStateSpace(np.zeros((0, 0)), np.zeros(0), np.zeros(0), g.dcgain(), 1.0)
    grid = sorted({q for _, q in g.num} | {q for _, q in g.den} | {0.0})
    # split gaps larger than MAX_ORDER
    levels = [0.0]
    for e in grid[1:]:
        gap = e - levels[-1]
        k = max(1, math.ceil(gap / MAX_ORDER - 1e-12))  # a gap of 1e-12 still is one state
        levels += [levels[-1] + gap * (i + 1) / k for i in range(k)]
    n = len(levels) - 1  # states x_1..x_n = D^{levels[0..n-1]} z
    pos = {round(e, 12): i for i, e in enumerate(levels)}
    dcoef = np.zeros(n + 1)
    for c, q in g.den:
        dcoef[pos[round(q, 12)]] = c
    ncoef = np.zeros(n + 1)
    for c, q in g.num:
        ncoef[pos[round(q, 12)]] = c
    lead = dcoef[n]
    A = np.zeros((n, n))
    for k in range(n - 1):
        A[k, k + 1] = 1.0
    A[n - 1, :] = -dcoef[:n] / lead
    B = np.zeros(n)
    B[n - 1] = 1.0 / lead
    Dd = ncoef[n] / lead
    C = ncoef[:n] - ncoef[n] * dcoef[:n] / lead
    alpha = np.diff(levels)
    return FractionalStateSpace(A, B, C, Dd, alpha)
