"""What a fractional state remembers at an event: memory policies, one object each.

A Caputo state ``x_i = x_i(t_0) + I^{α_i}_{t_0}[f_i]`` depends on its whole history since its
lower terminal ``t_0``.  At a reset or a switch that history can be handled in several ways, all of
them physically meaningful for some implementation; the choice is always named and recorded in
``result.settings["memory"]``:

:class:`Restart` (``"restart"``, the default)
    The lower terminal of *every* fractional state moves to the event instant: the history before
    it is forgotten and the state's value is the new initial value.  Exact for integer-order
    states; for the reset states it is the classic definition of a fractional reset; for
    fractional states that are *not* reset (a fractional plant, a PI^α part) it cuts their memory,
    which ``result.settings["memory_note"]`` then says.  Each segment restarts the solver with
    starting weights, so it keeps order 2.
:class:`Keep` (``"keep"``)
    Every fractional state keeps its whole history from ``t = 0``; a reset of ``x_i`` to ``v`` adds
    the jump ``v - x_i(t_k⁻)`` (``x = x(0) + Σ_k J_k H(t - t_k) + I^α[f]``); states that are not
    reset flow as if nothing happened.  The convolution history is global and never restarted;
    events inside a step are handled by a sub-step correction (see
    :mod:`frachybrid.timesim.history`), order ``min(2, 1 + α)`` with events.
:class:`OustaloupMemory` (``"oustaloup"``)
    Each fractional operator ``x_i = I^{α_i}[v_i]`` is an Oustaloup filter of ``s^{-α_i}`` on a band
    whose integer-order states flow through events and are reset: the loop becomes integer-order
    and is simulated exactly (an approximation of the fractional dynamics, valid in the band).
    Resetting ``x_i`` to ``a`` sets the filter state to ``a`` times its integrator direction (the
    state that holds a constant output with zero input); ``a = 0`` clears it.
:class:`ResetRestart` (``"reset-restart"``)
    The reset states restart exactly as under :class:`Restart`; every other fractional state is an
    Oustaloup filter as under :class:`OustaloupMemory`, so it keeps its memory.

Extension contract: a policy provides :meth:`MemoryPolicy.coordinates` (how fractional states are
realised: exactly, or expanded into filters) and ``keeps_history`` (whether the remaining
fractional states keep their history through events or restart).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from frachybrid import _checks
from frachybrid.errors import ModelError, SolverError

__all__ = [
    "MEMORY",
    "Coordinates",
    "Keep",
    "MemoryPolicy",
    "OustaloupMemory",
    "ResetRestart",
    "Restart",
    "as_memory",
]


@dataclass(frozen=True)
class Coordinates:
    """Working coordinates ``Z`` with ``X = L Z`` (the identity unless states are filter-expanded).

    Attributes
    ----------
    L : (nX, nZ) array
    alpha : (nZ,) array
        Orders of the working states.
    Af, Bf : arrays
        Block-diagonal filter dynamics and how the fractional derivative ``v`` enters.
    blocks : tuple of (state index, slice of its filter states)
    z_dc : tuple of arrays
        Integrator direction of each expanded state's filter (scaled to unit output).
    """

    L: NDArray[np.float64]
    alpha: NDArray[np.float64]
    Af: NDArray[np.float64]
    Bf: NDArray[np.float64]
    blocks: tuple[tuple[int, slice], ...] = ()
    z_dc: tuple[NDArray[np.float64], ...] = ()

    def lift(
        self, A: NDArray[np.float64], B: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``D^α X = A X + B w`` in working coordinates."""
        return self.Af + self.Bf @ A @ self.L, self.Bf @ B

    def state(
        self, Z: NDArray[np.float64], X_new: NDArray[np.float64], changed: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        """Working state after ``X`` changes to ``X_new`` in the components ``changed``."""
        out = Z.copy()
        expanded, column = self._targets
        for i in changed.nonzero()[0].tolist():
            if i in expanded:
                sl, zd = expanded[i]
                out[sl] = X_new[i] * zd
            else:
                out[column[i]] = X_new[i]
        return out

    @cached_property
    def _targets(self) -> tuple[dict[int, tuple[slice, NDArray[np.float64]]], dict[int, int]]:
        """Where a changed ``X_i`` goes (made once: :meth:`state` runs at every event and sample):
        the filter states and DC shape of an expanded state, else the one working state it is."""
        expanded = {i: (sl, zd) for (i, sl), zd in zip(self.blocks, self.z_dc, strict=True)}
        column = {i: int(np.flatnonzero(row)[0]) for i, row in enumerate(self.L) if i not in expanded}
        return expanded, column

    @classmethod
    def identity(cls, alpha: NDArray[np.float64]) -> Coordinates:
        """Every state as it is."""
        n = alpha.size
        return cls(np.eye(n), alpha.copy(), np.zeros((n, n)), np.eye(n))

    @classmethod
    def oustaloup(
        cls, alpha: NDArray[np.float64], band: tuple[float, float], n: int, expand: set[int]
    ) -> Coordinates:
        """States in ``expand`` (fractional ones) realised by Oustaloup filters of ``s^-α`` on ``band``."""
        from scipy.linalg import null_space

        from frachybrid.approximation.oustaloup import oustaloup

        wb, wh = band

        def realise(i: int, a: float) -> Realisation | None:
            if a == 1.0 or i not in expand:
                return None
            Af, B, C, _ = oustaloup(-float(a), wb, wh, n).matrices()
            ns = null_space(Af)
            if ns.shape[1] != 1:
                raise ModelError(f"Oustaloup filter of s^-{a:g} has no unique integrator direction")
            return Af, B[:, 0], C[0], ns[:, 0] / float(C[0] @ ns[:, 0])

        return cls(*assemble(alpha, realise))


#: A fractional state's realisation as filter states: ``(Af, Bf, Cf, z_dc)``, its output ``Cf z`` with
#: ``z' = Af z + Bf v`` and ``z_dc`` the state holding a unit output with no input.
Realisation = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def assemble(
    alpha: NDArray[np.float64], realise: Any
) -> tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    tuple[tuple[int, slice], ...],
    tuple[NDArray[np.float64], ...],
]:
    """``(L, alpha, Af, Bf, blocks, z_dc)`` of :class:`Coordinates` with each state ``i`` realised by
    ``realise(i, alpha_i)`` (None: kept as it is)."""
    nX = alpha.size
    cols: list[NDArray[np.float64]] = []
    af_blocks: list[NDArray[np.float64]] = []
    bf_rows: list[NDArray[np.float64]] = []
    blocks: list[tuple[int, slice]] = []
    zdc: list[NDArray[np.float64]] = []
    z_alpha: list[float] = []
    pos = 0
    for i, a in enumerate(alpha.tolist()):
        r = realise(i, a)
        if r is None:
            Af, Bf, Cf, zd = np.zeros((1, 1)), np.ones(1), np.ones(1), None
            z_alpha.append(float(a))
        else:
            Af, Bf, Cf, zd = r
            z_alpha += [1.0] * Af.shape[0]
        m = Af.shape[0]
        af_blocks.append(Af)
        Bi = np.zeros((m, nX))
        Bi[:, i] = Bf
        bf_rows.append(Bi)
        c = np.zeros((nX, m))
        c[i, :] = Cf
        cols.append(c)
        if zd is not None:
            blocks.append((i, slice(pos, pos + m)))
            zdc.append(zd)
        pos += m
    L = np.hstack(cols)
    nZ = L.shape[1]
    Af_all = np.zeros((nZ, nZ))
    p = 0
    for blk in af_blocks:
        k = blk.shape[0]
        Af_all[p : p + k, p : p + k] = blk
        p += k
    return L, np.asarray(z_alpha), Af_all, np.vstack(bf_rows), tuple(blocks), tuple(zdc)


class MemoryPolicy:
    """Base class of memory policies (see the module docstring for the contract).

    Examples
    --------
    >>> import frachybrid as fh
    >>> isinstance(fh.Keep(), fh.MemoryPolicy), fh.Keep().keeps_history
    (True, True)
    """

    name: ClassVar[str] = "policy"
    #: The fractional working states keep their history through events (else they restart).
    keeps_history: ClassVar[bool] = False

    def coordinates(
        self, alpha: NDArray[np.float64], reset_rows: set[int], t_final: float, dt: float
    ) -> Coordinates:
        """How the closed-loop states are realised (exactly by default)."""
        return Coordinates.identity(alpha)

    def settings(self, t_final: float, dt: float) -> dict[str, Any]:
        """What the result records about this policy."""
        return {"memory": self.name}


@dataclass(frozen=True)
class Restart(MemoryPolicy):
    """Every fractional state restarts at every event (the default; see the module docstring).

    Examples
    --------
    >>> import frachybrid as fh
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), 5.0, 1e-2, memory=fh.Restart())
    >>> r.settings["memory"]
    'restart'
    """

    name: ClassVar[str] = "restart"


@dataclass(frozen=True)
class Keep(MemoryPolicy):
    """Every fractional state keeps its whole history; resets add jumps (see the module docstring).

    Examples
    --------
    >>> import frachybrid as fh
    >>> loop = fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5))
    >>> r = fh.simulate(loop, 5.0, 1e-2, memory=fh.Keep())  # the same as memory="keep"
    >>> r.settings["memory"]
    'keep'
    """

    name: ClassVar[str] = "keep"
    keeps_history: ClassVar[bool] = True


def _band(band: Any, n: Any, t_final: float, dt: float) -> tuple[tuple[float, float], int]:
    if band is None:
        wb, wh = 0.01 / t_final, 0.5 / dt
    else:
        b = _checks.real_array(band, "band (w_b, w_h)", SolverError, shape=(2,))
        wb, wh = float(b[0]), float(b[1])
        if not 0 < wb < wh:
            raise SolverError(f"band must satisfy 0 < w_b < w_h rad/s, got {tuple(b.tolist())}")
    return (wb, wh), _checks.integer(n, "n (Oustaloup order)", SolverError, low=1, high=60)


@dataclass(frozen=True)
class OustaloupMemory(MemoryPolicy):
    """Fractional operators as Oustaloup filters whose states flow through events.

    Parameters
    ----------
    band : (w_b, w_h), optional
        Band in rad/s (default ``(0.01/t_final, 0.5/dt)``).
    n : int
        Order of each filter (``2n + 1`` zero/pole pairs).

    Examples
    --------
    >>> import frachybrid as fh
    >>> policy = fh.OustaloupMemory((1e-2, 1e3), 7)  # filters of order 7 on [1e-2, 1e3] rad/s
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), 5.0, 1e-2, memory=policy)
    >>> r.settings["memory"]
    'oustaloup'
    """

    band: tuple[float, float] | None = None
    n: int = 7
    name: ClassVar[str] = "oustaloup"

    def __post_init__(self) -> None:
        _band(self.band, self.n, 1.0, 1e-3)

    def coordinates(
        self, alpha: NDArray[np.float64], reset_rows: set[int], t_final: float, dt: float
    ) -> Coordinates:
        """Every fractional state expanded."""
        band, n = _band(self.band, self.n, t_final, dt)
        expand = {i for i, a in enumerate(alpha) if a != 1.0}
        return Coordinates.oustaloup(alpha, band, n, expand) if expand else Coordinates.identity(alpha)

    def settings(self, t_final: float, dt: float) -> dict[str, Any]:
        """Name, band and order used."""
        band, n = _band(self.band, self.n, t_final, dt)
        return {"memory": self.name, "oustaloup": (*band, n)}


@dataclass(frozen=True)
class ResetRestart(OustaloupMemory):
    """Reset states restart exactly; the other fractional states keep memory through Oustaloup filters.

    Parameters
    ----------
    band : (float, float), optional
        Band (rad/s) of the Oustaloup filters (default from ``t_final`` and ``dt``).
    n : int
        Order of each filter.

    Examples
    --------
    >>> import frachybrid as fh
    >>> policy = fh.ResetRestart((1e-2, 1e3), 7)
    >>> r = fh.simulate(fh.Loop("1/(s+1)", fh.clegg(1.0, 0.5)), 5.0, 1e-2, memory=policy)
    >>> r.settings["memory"]
    'reset-restart'
    """

    name: ClassVar[str] = "reset-restart"

    def coordinates(
        self, alpha: NDArray[np.float64], reset_rows: set[int], t_final: float, dt: float
    ) -> Coordinates:
        """Non-reset fractional states expanded, reset states exact."""
        band, n = _band(self.band, self.n, t_final, dt)
        expand = {i for i, a in enumerate(alpha) if a != 1.0 and i not in reset_rows}
        return Coordinates.oustaloup(alpha, band, n, expand) if expand else Coordinates.identity(alpha)


MEMORY: dict[str, MemoryPolicy] = {
    "restart": Restart(),
    "keep": Keep(),
    "oustaloup": OustaloupMemory(),
    "reset-restart": ResetRestart(),
}


def as_memory(memory: Any, oustaloup: Any = None) -> MemoryPolicy:
    """Resolve a policy given by instance or by name (``oustaloup=(w_b, w_h, n)`` sets a filter band).

    Raises
    ------
    SolverError
        For an unknown name; the message lists the valid names.
    """
    if isinstance(memory, MemoryPolicy):
        policy = memory
    elif isinstance(memory, str) and memory in MEMORY:
        policy = MEMORY[memory]
    else:
        raise SolverError(f"unknown memory policy {_checks.show(memory)}; valid names: {', '.join(MEMORY)}")
    if oustaloup is not None:
        band = _checks.real_array(oustaloup, "oustaloup (w_b, w_h, n)", SolverError, shape=(3,))
        if not isinstance(policy, OustaloupMemory):
            raise SolverError(
                f"oustaloup=(w_b, w_h, n) applies to the oustaloup policies, not {policy.name!r}"
            )
        if band[2] != math.floor(band[2]):
            raise SolverError(f"oustaloup n must be an integer, got {band[2]!r}")
        policy = type(policy)((float(band[0]), float(band[1])), int(band[2]))
    return policy


# ``memory="diffusive"``: its module registers the policy in MEMORY (imported here, as a module, so
# that either import order works)
importlib.import_module("frachybrid.hybrid.diffusive")
