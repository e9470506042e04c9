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
from frachybrid.frequency.response import as_ftf, default_omega, phase_steps, unwrapped_phase
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["MAX_DELAY_STEPS", "Margins", "gain_crossovers", "margins", "phase_at"]

#: Most linear grid steps (of 0.2 rad of delay phase each) searched for crossings of a delayed loop.
MAX_DELAY_STEPS = 100_000
#: The refinement of the bracketing grid stops adding points beyond this size.
MAX_GRID_POINTS = 2_000_000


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

    Examples
    --------
    >>> import frachybrid as fh
    >>> m = fh.margins("1/s")  # crossover at 1 rad/s, phase -90°
    >>> m.gain_crossover, m.phase_margin
    (1.0, 90.0)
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
    w = _reach_end_crossings(L, np.geomspace(base[0] * 1e-2, base[-1] * 1e2, n))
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
        bad = np.nonzero(phase_steps(v) > 0.2)[0]
        if bad.size == 0 or w.size > MAX_GRID_POINTS:
            break
        w = np.insert(w, bad + 1, np.sqrt(w[bad] * w[bad + 1]))
    return w


def _end_gain(terms_num: tuple[float, float], terms_den: tuple[float, float]) -> float | None:
    """``|L|`` in the limit where these leading (or lowest) terms dominate, if it is finite and not 0."""
    (cn, qn), (cd, qd) = terms_num, terms_den
    return abs(cn / cd) if qn == qd else None


def _reach_end_crossings(L: FractionalTransferFunction, w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Extend the grid by decades below its first point (above its last) while ``|L|`` there lies
    on the other side of 1 from its finite limit ``|L(0)|`` (``|L(∞)|``): a gain crossover can sit
    arbitrarily close to ``ω = 0`` when ``|L(0)|`` is near 1 (``1.000000000001/(s+1)²`` crosses at
    1e-6 rad/s; closer to 1 than the round-off band of :func:`gain_crossovers`, 1e-13 in ``log|L|``,
    there is no crossover to tell from round-off), and close to ``∞`` for a biproper loop.  At most
    300 decades each way."""
    if L.is_zero:
        return w
    lo = _end_gain(L.num[-1], L.den[-1])
    hi = None if L.delay else _end_gain(L.num[0], L.den[0])
    below: list[float] = []
    above: list[float] = []
    if lo is not None and lo != 1.0:
        x = float(w[0])
        for _ in range(300):
            if (abs(complex(L.freqresp(np.array([x]))[0])) > 1.0) == (lo > 1.0) or x < 1e-300:
                break
            x /= 10.0
            below.append(x)
    if hi is not None and hi != 1.0:
        x = float(w[-1])
        for _ in range(300):
            if (abs(complex(L.freqresp(np.array([x]))[0])) > 1.0) == (hi > 1.0) or x > 1e300:
                break
            x *= 10.0
            above.append(x)
    if not below and not above:
        return w
    pieces = [np.geomspace(below[-1], w[0], 40 * len(below) + 1)[:-1]] if below else []
    pieces.append(w)
    if above:
        pieces.append(np.geomspace(w[-1], above[-1], 40 * len(above) + 1)[1:])
    return np.concatenate(pieces)


def phase_at(L: FractionalTransferFunction, omega: float, ref_omega: float, ref_phase: float) -> float:
    """Continuous phase (rad) at ``omega`` given the unwrapped phase at a nearby ``ref_omega``."""
    v = complex(L.freqresp(np.array([omega]))[0])
    v0 = complex(L.freqresp(np.array([ref_omega]))[0])
    return ref_phase + math.atan2((v / v0).imag, (v / v0).real)


def gain_crossovers(L: Any, omega: ArrayLike | None = None) -> NDArray[np.float64]:
    """All frequencies (rad/s) where ``|L(j omega)| = 1``.

    Parameters
    ----------
    L : FractionalTransferFunction or python-control model or str
        Open loop.
    omega : array_like, optional
        Increasing grid (rad/s) for bracketing, as in :func:`margins`.

    Examples
    --------
    >>> from frachybrid import tf, gain_crossovers
    >>> gain_crossovers(tf("2/(s+1)")).round(6).tolist()
    [1.732051]
    """
    g = as_ftf(L, "L")
    w = _grid(g, omega)
    with np.errstate(divide="ignore"):
        lm = np.log(np.abs(g.freqresp(w)))
    # bracket sign changes between grid points that are off the level |L| = 1 by more than round-off;
    # an all-pass loop (|L| = 1 at every frequency) has no isolated crossover and none is reported
    off = np.nonzero(np.abs(lm) > 1e-13)[0]
    idx = off[:-1][np.sign(lm[off[:-1]]) != np.sign(lm[off[1:]])]
    nxt = off[1:][np.sign(lm[off[:-1]]) != np.sign(lm[off[1:]])]

    def f(x: NDArray[np.float64], sel: NDArray[np.intp]) -> NDArray[np.float64]:
        with np.errstate(divide="ignore"):
            return np.asarray(np.log(np.abs(g.freqresp(np.exp(x)))))

    roots = _bracketed_roots(f, np.log(w[idx]), np.log(w[nxt]))
    return np.sort(np.exp(roots[np.isfinite(roots)]))


def _bracketed_roots(
    f: Any, a: NDArray[np.float64], b: NDArray[np.float64], xtol: float = 1e-14
) -> NDArray[np.float64]:
    """Roots of a vectorised ``f(x, sel)`` in each bracket ``[a_i, b_i]`` (NaN where none), all at once.

    ``f`` is called with points ``x`` and the indices ``sel`` of the brackets they belong to.

    The Illinois variant of regula falsi (superlinear, never leaves its bracket) runs on every
    bracket together, one call of ``f`` per iteration, until each bracket is narrower than
    ``xtol (1 + |x|)``.  A bracket whose end values do not change sign has no crossing, unless an
    end lies on the level to round-off (``|f| < 1e-12``): then that end is the root (a crossing
    that exists only in round-off along a flat stretch is not a crossing).
    """
    a = np.asarray(a, dtype=float).copy()
    b = np.asarray(b, dtype=float).copy()
    out = np.full(a.shape, np.nan)
    if a.size == 0:
        return out
    every = np.arange(a.size)
    fa, fb = f(a, every), f(b, every)
    same = fa * fb > 0
    near = np.where(np.abs(fa) <= np.abs(fb), a, b)
    on_level = same & (np.minimum(np.abs(fa), np.abs(fb)) < 1e-12)
    out[on_level] = near[on_level]
    out[~same & (fa == 0)] = a[~same & (fa == 0)]
    out[~same & (fa != 0) & (fb == 0)] = b[~same & (fa != 0) & (fb == 0)]
    live = np.nonzero(~same & (fa != 0) & (fb != 0))[0]
    a, b, fa, fb = a[live], b[live], fa[live], fb[live]
    side = np.zeros(live.size, dtype=np.int8)
    for _ in range(200):
        if live.size == 0:
            break
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            c = (a * fb - b * fa) / (fb - fa)  # NaN when an end value is infinite (|L| = 0 there)
        # a step that lands on an end (or outside, in round-off, or NaN) falls back to bisection
        bad = ~((c > np.minimum(a, b)) & (c < np.maximum(a, b)))
        c[bad] = 0.5 * (a[bad] + b[bad])
        fc = f(c, live)
        flip = fc * fb < 0
        # Illinois: halve the retained end's value when the same end is kept twice in a row
        a = np.where(flip, b, a)
        fa = np.where(flip, fb, np.where(side == -1, fa * 0.5, fa))
        side = np.where(flip, 1, -1).astype(np.int8)
        b, fb = c, fc
        done = (fc == 0) | (np.abs(b - a) <= xtol * (1.0 + np.abs(b)))
        out[live[done]] = b[done]
        keep = ~done
        live, a, b, fa, fb, side = live[keep], a[keep], b[keep], fa[keep], fb[keep], side[keep]
    out[live] = b
    return out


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

    # gain crossovers, each phase continued from the grid point below it
    wcs = gain_crossovers(g, w)
    below = np.maximum(0, np.searchsorted(w, wcs) - 1)
    phc = np.degrees(ph[below] + np.angle(g.freqresp(wcs) / g.freqresp(w[below])))
    gcs = [(float(a), float(b)) for a, b in zip(wcs, np.remainder(phc, 360.0) - 180.0, strict=True)]
    # phase crossovers: arg L = -180 (mod 360), each continued from the grid point below it
    k = np.floor((ph + math.pi) / (2 * math.pi))
    idx = np.nonzero(np.diff(k) != 0)[0]
    target = -math.pi + 2 * math.pi * np.maximum(k[idx], k[idx + 1])
    ref = g.freqresp(w[idx])

    def fp(x: NDArray[np.float64], sel: NDArray[np.intp]) -> NDArray[np.float64]:
        v = g.freqresp(np.exp(x))
        return np.asarray(ph[idx[sel]] + np.angle(v / ref[sel]) - target[sel])

    roots = _bracketed_roots(fp, np.log(w[idx]), np.log(w[idx + 1]))
    found = np.isfinite(roots)
    wp = np.exp(roots[found])
    mag = np.abs(g.freqresp(wp))
    with np.errstate(divide="ignore"):
        gms = np.where(mag > 0, -20 * np.log10(np.where(mag > 0, mag, 1.0)), np.inf)
    pcs: list[tuple[float, float]] = [(float(a), float(b)) for a, b in zip(wp, gms, strict=True)]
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
