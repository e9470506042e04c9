"""Frequency-response data: Bode, Nyquist, sensitivity functions, frequency grids."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import omega_grid
from frachybrid.models.transfer import FractionalTransferFunction, as_ftf

__all__ = [
    "BodeData",
    "NyquistData",
    "as_ftf",
    "bode",
    "complementary_sensitivity",
    "default_omega",
    "nyquist",
    "phase_steps",
    "sensitivity",
    "unwrapped_phase",
]


#: Decades either side of 1 rad/s that a default grid may reach (float64 spans about 1e±308).
OMEGA_DECADES = 290


def default_omega(G: FractionalTransferFunction, n: int = 1000) -> NDArray[np.float64]:
    """A logarithmic grid (rad/s) covering the corner frequencies of ``G`` by 3 decades.

    Corners are computed from logarithms (a ratio of coefficients 1e30/1e-320 would overflow) and
    kept within ``10^±(E - 3)``, ``E = min(OMEGA_DECADES, 300/q_max)`` for the highest order
    ``q_max`` of ``G``, so that the grid's ends and every ``ω^q`` on it stay finite and positive; a
    corner beyond is outside any physical band and the grid's end stands for it."""
    logs: list[float] = []
    for terms in (G.num, G.den):
        for (c1, q1), (c2, q2) in itertools.pairwise(terms):
            if c1 != 0 and c2 != 0 and q1 != q2:
                logs.append((math.log10(abs(c2)) - math.log10(abs(c1))) / (q1 - q2))
    # the grid's ends stay where every term c ω^q is finite (ω^2.75 overflows past 1e112 rad/s)
    q_max = max((abs(q) for terms in (G.num, G.den) for _, q in terms), default=1.0)
    edge = min(OMEGA_DECADES, 300.0 / max(q_max, 1.0)) - 3
    lo = min(max(min(logs, default=0.0), -edge), edge)
    hi = min(max(max(logs, default=0.0), -edge), edge)
    return np.logspace(lo - 3, hi + 3, n)


def phase_steps(v: NDArray[np.complex128]) -> NDArray[np.float64]:
    """``|arg v[k+1] - arg v[k]|`` wrapped to ``[0, π]``, from the angles (not the ratio, which
    overflows or divides by zero when a response underflows): a step next to a zero or non-finite
    value counts as 0 (its phase is undefined and refining around it cannot help)."""
    ok = np.isfinite(v) & (v != 0)
    a = np.angle(np.where(ok, v, 1.0))
    d = np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)
    return np.where(ok[1:] & ok[:-1], d, 0.0)


def unwrapped_phase(G: FractionalTransferFunction, omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unwrapped phase (rad) of ``G(j omega)``, anchored to the exact low-frequency asymptote.

    ``omega`` must be increasing and fine enough that consecutive phase steps are
    below pi.
    """
    val = G.freqresp(omega)
    ph = np.unwrap(np.angle(val))
    if G.is_zero:
        return ph
    (cn, qn), (cd, qd) = G.num[-1], G.den[-1]
    anchor = math.atan2(0.0, cn / cd) + (qn - qd) * math.pi / 2 - G.delay * float(omega[0])
    k = round((anchor - ph[0]) / (2 * math.pi))
    return ph + 2 * math.pi * k


@dataclass(frozen=True)
class BodeData:
    """Bode data: ``omega`` (rad/s), ``magnitude_db`` (dB), ``phase_deg`` (degrees, unwrapped).

    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s).
    magnitude_db : ndarray
        ``20 log10 |G(jω)|`` (dB).
    phase_deg : ndarray
        ``arg G(jω)``, unwrapped (degrees).

    Examples
    --------
    >>> import frachybrid as fh
    >>> b = fh.bode("1/s", [1.0])
    >>> float(b.magnitude_db[0]), float(b.phase_deg[0])
    (0.0, -90.0)
    """

    omega: NDArray[np.float64]
    magnitude_db: NDArray[np.float64]
    phase_deg: NDArray[np.float64]

    def plot(self, **kwargs: Any) -> Any:
        """Plot with :func:`frachybrid.plotting.bode_plot`; returns the figure."""
        from frachybrid.plotting.frequency import bode_plot

        return bode_plot(self, **kwargs)

    def to_pandas(self) -> Any:
        """A DataFrame indexed by ``omega`` (rad/s) with columns ``magnitude_db``, ``phase_deg``."""
        import pandas as pd

        return pd.DataFrame(
            {"magnitude_db": self.magnitude_db, "phase_deg": self.phase_deg},
            index=pd.Index(self.omega, name="omega"),
        )


@dataclass(frozen=True)
class NyquistData:
    """Nyquist data: ``omega`` (rad/s) and the complex response ``response``.

    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s).
    response : ndarray
        ``G(jω)`` (complex).

    Examples
    --------
    >>> import frachybrid as fh
    >>> complex(fh.nyquist("1/s", [1.0]).response[0])
    -1j
    """

    omega: NDArray[np.float64]
    response: NDArray[np.complex128]

    def plot(self, **kwargs: Any) -> Any:
        """Plot with :func:`frachybrid.plotting.nyquist_plot`; returns the figure."""
        from frachybrid.plotting.frequency import nyquist_plot

        return nyquist_plot(self, **kwargs)

    def to_pandas(self) -> Any:
        """A DataFrame indexed by ``omega`` (rad/s) with ``real``, ``imag``, ``magnitude``, ``phase_deg``."""
        import pandas as pd

        r = self.response
        return pd.DataFrame(
            {"real": r.real, "imag": r.imag, "magnitude": np.abs(r), "phase_deg": np.degrees(np.angle(r))},
            index=pd.Index(self.omega, name="omega"),
        )


def bode(G: Any, omega: ArrayLike | None = None) -> BodeData:
    """Bode data of ``G`` over ``omega`` (rad/s; default :func:`default_omega`).

    Parameters
    ----------
    G : model
        Transfer function, model string, number or python-control model.
    omega : array_like, optional
        Frequencies (rad/s, positive).

    Returns
    -------
    BodeData

    Examples
    --------
    >>> from frachybrid import tf, bode
    >>> b = bode(tf("1/s^0.5"), [1.0])
    >>> float(b.phase_deg[0])
    -45.0
    """
    g = as_ftf(G)
    w = default_omega(g) if omega is None else omega_grid(omega)
    val = g.freqresp(w)
    with np.errstate(divide="ignore"):
        mag = 20 * np.log10(np.abs(val))
    return BodeData(w, mag, np.degrees(unwrapped_phase(g, w)))


def nyquist(G: Any, omega: ArrayLike | None = None) -> NyquistData:
    """Nyquist data of ``G`` over ``omega`` (rad/s).

    Parameters
    ----------
    G : model
        Transfer function, model string, number or python-control model.
    omega : array_like, optional
        Frequencies (rad/s, positive; default :func:`default_omega`).

    Returns
    -------
    NyquistData

    Examples
    --------
    >>> import frachybrid as fh
    >>> complex(fh.nyquist("1/(s+1)", [1.0]).response[0])
    (0.5-0.5j)
    """
    g = as_ftf(G)
    w = default_omega(g) if omega is None else omega_grid(omega)
    return NyquistData(w, g.freqresp(w))


def sensitivity(L: Any) -> FractionalTransferFunction:
    """Sensitivity ``S = 1/(1 + L)`` of the open loop ``L``.

    Parameters
    ----------
    L : model
        Open loop ``K G``.

    Returns
    -------
    FractionalTransferFunction

    Examples
    --------
    >>> import frachybrid as fh
    >>> S = fh.sensitivity("1/s")  # s/(s + 1)
    >>> complex(S.freqresp([1.0])[0])
    (0.5+0.5j)
    """
    g = as_ftf(L, "L")
    return FractionalTransferFunction(((1.0, 0.0),)).feedback(g)


def complementary_sensitivity(L: Any) -> FractionalTransferFunction:
    """Complementary sensitivity ``T = L/(1 + L)`` of the open loop ``L``.

    Parameters
    ----------
    L : model
        Open loop ``K G``.

    Returns
    -------
    FractionalTransferFunction

    Examples
    --------
    >>> import frachybrid as fh
    >>> T = fh.complementary_sensitivity("1/s")  # 1/(s + 1)
    >>> complex(T.freqresp([1.0])[0])
    (0.5-0.5j)
    """
    return as_ftf(L, "L").feedback(1)
