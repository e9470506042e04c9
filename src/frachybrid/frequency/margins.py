"""Gain and phase margins of open loops (fractional or integer order).

Crossings are bracketed on a dense logarithmic grid (adaptively refined where
the phase turns quickly) and then located with Brent's method; no value is
read off a grid point.  Conventions follow ``control.margin`` (its polynomial
method, ``control/margins.py``), at the ends of the axis too:

* the phase margin of a crossing is ``(arg L mod 360°) - 180°``; the critical
  gain crossover is the one with the smallest ``|PM|``;
* the critical phase crossover is the one whose gain margin is closest to 0 dB
  (gain margins are reported in dB, ``-20 log10 |L|``);
* ``ω = 0`` is a phase crossover when ``L(0)`` is finite, real and negative
  (e.g. ``2/(s-1)``: GM ``-6.02`` dB, i.e. the ratio 0.5, at ``ω = 0``);
  ``L(0) = 0`` or an infinite ``L(0)`` (integrators) is not;
* a crossing reached only in the limit ``ω → ∞`` is not reported (the
  polynomial method finds finite roots only), and neither is a gain crossover at
  ``ω = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import real_array
from frachybrid.errors import ModelError
from frachybrid.frequency.response import as_ftf, default_omega, unwrapped_phase
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["MAX_DELAY_STEPS", "Margins", "gain_crossovers", "margins", "phase_at"]

#: Most linear grid steps (of 0.2 rad of delay phase each) searched for crossings of a delayed loop.
MAX_DELAY_STEPS = 100_000


@dataclass(frozen=True)
class Margins:
    """Stability margins of an open loop.

    Attributes
    ----------
    gain_crossover : float
        Critical gain-crossover frequency (rad/s), ``nan`` if ``|L|`` never crosses 1.
    phase_margin : float
        Phase margin (degrees) at ``gain_crossover``, ``inf`` if none.
    phase_crossover : float
        Critical phase-crossover frequency (rad/s), ``nan`` if none.
    gain_margin : float
        Gain margin (dB) at ``phase_crossover``, ``inf`` if none.
    gain_crossovers : tuple of (omega, phase margin in degrees)
    phase_crossovers : tuple of (omega, gain margin in dB)
    """

    gain_crossover: float
    phase_margin: float
    phase_crossover: float
    gain_margin: float
    gain_crossovers: tuple[tuple[float, float], ...]
    phase_crossovers: tuple[tuple[float, float], ...]

    def to_pandas(self) -> Any:
        """Every crossover as a row: kind, ``omega`` (rad/s, the index) and its margin."""
        import pandas as pd

        rows = [("gain crossover", w, pm, "deg") for w, pm in self.gain_crossovers]
        rows += [("phase crossover", w, gm, "dB") for w, gm in self.phase_crossovers]
        df = pd.DataFrame(rows, columns=["kind", "omega", "margin", "unit"])
        return df.set_index("omega").sort_index()

    def _repr_html_(self) -> str:
        from frachybrid._repr import summary_html

        return summary_html(
            "Margins",
            [
                ("gain crossover (rad/s)", self.gain_crossover),
                ("phase margin (deg)", self.phase_margin),
                ("phase crossover (rad/s)", self.phase_crossover),
                ("gain margin (dB)", self.gain_margin),
                ("crossings (gain / phase)", f"{len(self.gain_crossovers)} / {len(self.phase_crossovers)}"),
            ],
        )


def _grid(L: FractionalTransferFunction, omega: ArrayLike | None) -> NDArray[np.float64]:
    if omega is not None:
        w = real_array(omega, "omega", ndim=1)
        if w.size < 2 or np.any(np.diff(w) <= 0) or w[0] <= 0:
            raise ModelError("omega must be an increasing 1-D array of positive rad/s values")
        return w
    base = default_omega(L, 16)
    n = int(200 * math.log10(base[-1] / base[0] * 1e4)) + 1
    w = np.geomspace(base[0] * 1e-2, base[-1] * 1e2, n)
    if L.delay:
        # the delay turns the phase by theta*d(omega): keep each step below 0.2 rad, and stop
        # where |L| < 1e-6 (gain margins beyond 120 dB are not reported for delayed loops) or
        # after MAX_DELAY_STEPS linear steps (theta*omega <= 0.2*MAX_DELAY_STEPS rad)
        mag = np.abs(L.freqresp(w))
        keep = np.nonzero(mag >= 1e-6)[0]
        top = w[min(keep[-1] + 1, w.size - 1)] if keep.size else w[-1]
        lin_step = 0.2 / L.delay
        top = min(top, w[0] + MAX_DELAY_STEPS * lin_step)
        lin = np.arange(w[0], top, lin_step)
        w = np.union1d(w[w <= top], lin)
    for _ in range(30):
        v = L.freqresp(w)
        step = np.abs(np.angle(v[1:] / v[:-1]))
        bad = np.nonzero(step > 0.2)[0]
        if bad.size == 0:
            break
        w = np.insert(w, bad + 1, np.sqrt(w[bad] * w[bad + 1]))
    return w


def phase_at(L: FractionalTransferFunction, omega: float, ref_omega: float, ref_phase: float) -> float:
    """Continuous phase (rad) at ``omega`` given the unwrapped phase at a nearby ``ref_omega``."""
    v = complex(L.freqresp(np.array([omega]))[0])
    v0 = complex(L.freqresp(np.array([ref_omega]))[0])
    return ref_phase + math.atan2((v / v0).imag, (v / v0).real)


def gain_crossovers(L: Any, omega: ArrayLike | None = None) -> NDArray[np.float64]:
    """All frequencies (rad/s) where ``|L(j omega)| = 1``."""
    g = as_ftf(L, "L")
    w = _grid(g, omega)
    with np.errstate(divide="ignore"):
        lm = np.log(np.abs(g.freqresp(w)))
    # bracket sign changes between grid points that are off the level |L| = 1 by more than round-off;
    # an all-pass loop (|L| = 1 at every frequency) has no isolated crossover and none is reported
    off = np.nonzero(np.abs(lm) > 1e-13)[0]
    idx = off[:-1][np.sign(lm[off[:-1]]) != np.sign(lm[off[1:]])]
    nxt = off[1:][np.sign(lm[off[:-1]]) != np.sign(lm[off[1:]])]
    out: list[float] = []

    def f(x: float) -> float:
        return float(np.log(np.abs(g.freqresp(np.array([math.exp(x)]))[0])))

    for i, j in zip(idx.tolist(), nxt.tolist(), strict=True):
        root = _bracketed_root(f, math.log(w[i]), math.log(w[j]))
        if root is not None:
            out.append(math.exp(root))
    return np.sort(np.asarray(out, dtype=float))


def _bracketed_root(f: Any, a: float, b: float) -> float | None:
    """Brent root of ``f`` on ``[a, b]``; ``None`` if the scalar values do not change sign.

    Grid brackets come from vectorised evaluations; a crossing that exists only in
    round-off (``|L| = 1`` to 1e-16 along a flat stretch) is not a crossing.
    """
    from scipy.optimize import brentq

    fa, fb = f(a), f(b)
    if fa * fb > 0:
        # a grid point lying on the level to round-off is the root; otherwise no crossing
        near = min((abs(fa), a), (abs(fb), b))
        return near[1] if near[0] < 1e-12 else None
    if fa == 0:
        return a
    if fb == 0:
        return b
    return float(brentq(f, a, b, xtol=1e-14, rtol=1e-14))


def _zero_frequency_crossing(L: FractionalTransferFunction) -> tuple[float, float] | None:
    """``(0, GM dB)`` when ``L(0)`` is finite, real and negative (a -180° crossing at ``ω = 0``)."""
    (cn, qn), (cd, qd) = L.num[-1], L.den[-1]
    if qn != qd or cn / cd >= 0:
        return None
    return 0.0, -20 * math.log10(abs(cn / cd))


def margins(L: Any, omega: ArrayLike | None = None) -> Margins:
    """Gain and phase margins of the open loop ``L``.

    Parameters
    ----------
    L : FractionalTransferFunction or python-control model or str
        Open loop.
    omega : array_like, optional
        Increasing frequency grid (rad/s) used for bracketing; by default one
        spanning the corner frequencies of ``L`` by 5 decades, refined
        adaptively.

    Examples
    --------
    >>> from frachybrid import tf, fpi, margins
    >>> m = margins(fpi(0.15, 0.07, 0.71) * tf("4.39/(s+0.1746)"))
    >>> round(m.gain_crossover, 3), round(m.phase_margin, 2)
    (0.85, 80.69)
    """
    g = as_ftf(L, "L")
    if g.is_zero:
        raise ModelError("L is the zero transfer function: no margins")
    w = _grid(g, omega)
    ph = unwrapped_phase(g, w)

    def ph_cont(x: float, i: int) -> float:
        return phase_at(g, x, float(w[i]), float(ph[i]))

    # gain crossovers
    gcs: list[tuple[float, float]] = []
    for wc in gain_crossovers(g, w):
        i = max(0, int(np.searchsorted(w, wc)) - 1)
        phc = math.degrees(ph_cont(wc, i))
        gcs.append((float(wc), float(np.remainder(phc, 360.0) - 180.0)))
    # phase crossovers: arg L = -180 (mod 360)
    k = np.floor((ph + math.pi) / (2 * math.pi))
    idx = np.nonzero(np.diff(k) != 0)[0]
    pcs: list[tuple[float, float]] = []
    for i in idx.tolist():
        target = -math.pi + 2 * math.pi * max(k[i], k[i + 1])

        def fp(x: float, i: int = i, target: float = float(target)) -> float:
            return ph_cont(math.exp(x), i) - target

        x = _bracketed_root(fp, math.log(w[i]), math.log(w[i + 1]))
        if x is None:
            continue
        wp = math.exp(x)
        mag = abs(complex(g.freqresp(np.array([wp]))[0]))
        pcs.append((wp, -20 * math.log10(mag) if mag > 0 else math.inf))
    zero = _zero_frequency_crossing(g)
    if zero is not None:
        pcs.insert(0, zero)
    if gcs:
        wgc, pm = min(gcs, key=lambda t: abs(t[1]))
    else:
        wgc, pm = math.nan, math.inf
    if pcs:
        wpc, gm = min(pcs, key=lambda t: abs(t[1]))
    else:
        wpc, gm = math.nan, math.inf
    return Margins(wgc, pm, wpc, gm, tuple(gcs), tuple(pcs))
