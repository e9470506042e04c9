"""Peak gains over a frequency band: ``sup |G(jω)|`` on ``[ω_lo, ω_hi]``, limits at ``0`` and ``∞`` included.

The supremum is located on a logarithmic grid spanning the corner frequencies of the model by six
decades on either side (the band's own ends kept), refined where the response turns by more than
0.2 rad or changes by more than 0.5 dB between neighbours, and then polished by a bounded scalar
search between the neighbours of each of the largest grid maxima.  At an open end of the band the
exact limit is taken from the lowest (``ω → 0``) or highest (``ω → ∞``) terms: beyond six decades
past the last corner the leading correction dominates, so ``|G|`` is monotone there and its
supremum is the larger of the limit and the last grid value.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frachybrid._checks import real
from frachybrid.errors import ModelError
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["Peak", "closed_loop_peak", "peak_gain"]

#: Most grid points one peak search may evaluate (a delayed response needs a linear grid).
MAX_PEAK_POINTS = 2_000_000

Values = Callable[[NDArray[np.float64]], NDArray[np.complex128]]


@dataclass(frozen=True)
class Peak:
    """Largest gain over a band.

    Attributes
    ----------
    gain_db : float
        ``20 log10 sup |G(jω)|`` (dB; ``-inf`` for a response that is zero on the band).
    omega : float
        Where it is attained (rad/s); ``0.0`` or ``inf`` when it is the limit at an end of the band.

    Examples
    --------
    >>> import frachybrid as fh
    >>> p = fh.peak_gain("1/(s^2+0.2*s+1)")  # resonance at √(1 - 2ζ²) with ζ = 0.1
    >>> round(p.omega, 6), round(p.gain_db, 3)
    (0.989949, 14.023)
    """

    gain_db: float
    omega: float


def _corners(g: FractionalTransferFunction) -> tuple[float, float]:
    scales: list[float] = []
    for terms in (g.num, g.den):
        for (c1, q1), (c2, q2) in itertools.pairwise(terms):
            scales.append((abs(c2) / abs(c1)) ** (1.0 / (q1 - q2)))
    if g.delay:
        scales.append(1.0 / g.delay)
    return min(scales, default=1.0), max(scales, default=1.0)


def _db(x: float) -> float:
    return 20 * math.log10(x) if x > 0 else -math.inf


def _band(band: tuple[float, float], name: str) -> tuple[float, float]:
    if not isinstance(band, (tuple, list)) or len(band) != 2:
        raise ModelError(f"{name}: expected (omega_low, omega_high) in rad/s, got {band!r}")
    lo = real(band[0], f"{name}[0]", low=0.0)
    hi = real(band[1], f"{name}[1]", low=0.0, finite=False)
    if not lo < hi:
        raise ModelError(f"{name}: need omega_low < omega_high, got ({lo!r}, {hi!r})")
    return lo, hi


def _grid(a: float, b: float, delay: float) -> NDArray[np.float64]:
    w = np.geomspace(a, b, max(16, int(100 * math.log10(b / a)) + 1))
    if delay:
        n_lin = math.ceil((b - a) * delay / 0.2)
        if n_lin > MAX_PEAK_POINTS:
            raise ModelError(
                f"the peak search of a delayed response over [{a:.3g}, {b:.3g}] rad/s would need {n_lin} "
                f"points (more than MAX_PEAK_POINTS = {MAX_PEAK_POINTS}); give a narrower band"
            )
        w = np.union1d(w, np.linspace(a, b, n_lin + 1))  # n_lin steps of at most 0.2/delay
    return w


def _refined(values: Values, w: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    from frachybrid.frequency.response import phase_steps

    v = values(w)
    for _ in range(40):
        turn = phase_steps(v)
        with np.errstate(divide="ignore", invalid="ignore"):
            jump = np.nan_to_num(np.abs(np.diff(20 * np.log10(np.abs(v)))), nan=0.0, posinf=0.0)
        bad = np.nonzero((turn > 0.2) | (jump > 0.5))[0]
        if bad.size == 0 or w.size > MAX_PEAK_POINTS:
            break
        mid = np.sqrt(w[bad] * w[bad + 1])
        w, v = np.insert(w, bad + 1, mid), np.insert(v, bad + 1, values(mid))
    return w, v


def band_peak(
    values: Values,
    band: tuple[float, float],
    corners: tuple[float, float],
    limits: tuple[float, float],
    delay: float = 0.0,
) -> Peak:
    """``sup |values(ω)|`` over ``band`` (rad/s) given the response's corner frequencies and its
    exact magnitudes as ``ω → 0`` and ``ω → ∞`` (used when the band reaches them)."""
    from scipy.optimize import minimize_scalar

    lo, hi = band
    a = lo if lo > 0 else corners[0] * 1e-6
    b = hi if math.isfinite(hi) else corners[1] * 1e6
    if lo == 0.0:
        a = min(a, b * 1e-6)
    if not math.isfinite(hi):
        b = max(b, a * 1e6)
    w, v = _refined(values, _grid(a, b, delay))
    mag = np.abs(v)
    if not np.all(np.isfinite(mag)):
        k = int(np.nonzero(~np.isfinite(mag))[0][0])
        return Peak(math.inf, float(w[k]))
    best = (float(np.max(mag)), float(w[int(np.argmax(mag))]))
    inner = np.nonzero((mag[1:-1] >= mag[:-2]) & (mag[1:-1] >= mag[2:]))[0] + 1
    for k in inner[np.argsort(mag[inner])[::-1][:4]].tolist():
        x0, x1 = math.log(w[k - 1]), math.log(w[k + 1])

        def neg(x: float) -> float:
            return -float(np.abs(values(np.array([math.exp(x)]))[0]))

        res = minimize_scalar(neg, bounds=(x0, x1), method="bounded", options={"xatol": 1e-13})
        if -res.fun > best[0]:
            best = (float(-res.fun), math.exp(float(res.x)))
    if lo == 0.0 and limits[0] > best[0]:
        best = (limits[0], 0.0)
    if not math.isfinite(hi) and limits[1] > best[0]:
        best = (limits[1], math.inf)
    return Peak(_db(best[0]), best[1])


def _end_gains(g: FractionalTransferFunction) -> tuple[complex | float, complex | float]:
    """``G(0+)`` and ``G(∞)``: ``0``, ``inf`` or the real ratio of the lowest/highest terms."""

    def ratio(cn: float, qn: float, cd: float, qd: float) -> float:
        if qn == qd:
            return cn / cd
        return 0.0 if qn > qd else math.inf

    low = ratio(g.num[-1][0], g.num[-1][1], g.den[-1][0], g.den[-1][1])
    high_q = g.num[0][1] - g.den[0][1]
    high = 0.0 if high_q < 0 else (math.inf if high_q > 0 else g.num[0][0] / g.den[0][0])
    return low, high


def peak_gain(G: object, band: tuple[float, float] = (0.0, math.inf)) -> Peak:
    """Largest gain ``sup |G(jω)|`` (dB) over a frequency band.

    Parameters
    ----------
    G : FractionalTransferFunction or python-control model or str
        The response.
    band : (float, float)
        ``(omega_low, omega_high)`` in rad/s; ``0`` and ``inf`` include the limits.

    Returns
    -------
    Peak
        The supremum in dB and where it is attained.

    Examples
    --------
    >>> import frachybrid as fh
    >>> p = fh.peak_gain("1/(s^2 + 0.2*s + 1)")
    >>> round(p.gain_db, 4), round(p.omega, 4)
    (14.023, 0.9899)
    """
    from frachybrid.frequency.response import as_ftf

    g = as_ftf(G, "G")
    lo, hi = _band(band, "band")
    if g.is_zero:
        return Peak(-math.inf, lo)
    low, high = _end_gains(g)
    # |e^{-jωτ}| = 1: the gain is that of the rational part
    rational = FractionalTransferFunction(g.num, g.den)
    return band_peak(rational.freqresp, (lo, hi), _corners(rational), (abs(low), abs(high)))


def closed_loop_peak(L: object, which: str, band: tuple[float, float]) -> Peak:
    """Largest ``|S|`` (``which="S"``, ``1/(1 + L)``) or ``|T|`` (``"T"``, ``L/(1 + L)``) over ``band``.

    Works on ``L(jω)`` directly, so delayed loops are allowed.  At ``ω → ∞`` a biproper delayed
    loop (``L(∞) = c e^{-jωτ}``, ``|c| < 1``) keeps oscillating: the limit taken is its supremum
    ``1/(1 - |c|)`` (S) or ``|c|/(1 - |c|)`` (T).  Over an infinite band a delayed loop is searched up to
    a frequency ``ω_b`` past its last corner, beyond which the tail is bounded by ``1/(1 - m)`` (S)
    or ``m/(1 - m)`` (T), ``m`` the largest ``|L|`` there; ``ω_b`` is raised tenfold until the peak
    found exceeds that bound (then it is exact).  Where it never does (``m`` within 1e-6 of its
    limit, or the grid budget reached), the bound itself is returned: an upper bound of the
    supremum, tight to the difference between ``m`` and its limit.

    Parameters
    ----------
    L : model
        Open loop ``K G``.
    which : {"S", "T"}
        Sensitivity or complementary sensitivity.
    band : (float, float)
        Frequency band (rad/s); ``0`` and ``inf`` allowed.

    Returns
    -------
    Peak

    Examples
    --------
    >>> import frachybrid as fh
    >>> p = fh.closed_loop_peak(fh.tf("2/(s+1)^2"), "S", (0, float("inf")))
    >>> round(p.gain_db, 4), round(p.omega, 4)
    (1.7609, 2.2361)
    """
    from frachybrid.frequency.response import as_ftf

    g = as_ftf(L, "L")
    if which not in ("S", "T"):
        raise ModelError(f"which must be 'S' or 'T', got {which!r}")
    lo, hi = _band(band, "band")

    def closed(x: complex | float) -> float:
        if x == math.inf:
            return 1.0 if which == "T" else 0.0
        if 1 + x == 0:
            return math.inf
        return abs(x / (1 + x)) if which == "T" else abs(1 / (1 + x))

    low, high = _end_gains(g)
    if g.delay and hi == math.inf and high != math.inf:
        c = abs(high)
        if c >= 1.0:
            return Peak(math.inf, math.inf)  # 1 + c e^{-jωτ} comes arbitrarily close to 0
        return _delayed_peak(g, which, lo, closed(low), c)
    return band_peak(_closed_values(g, which), (lo, hi), _corners(g), (closed(low), closed(high)), g.delay)


def _closed_values(g: FractionalTransferFunction, which: str) -> Values:
    def values(w: NDArray[np.float64]) -> NDArray[np.complex128]:
        lv = g.freqresp(w)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(lv / (1 + lv) if which == "T" else 1 / (1 + lv))

    return values


def _tail_gain(rational: FractionalTransferFunction, w_b: float) -> float:
    """Largest ``|L|`` over ``[ω_b, 1e6 ω_b]`` (beyond the last corner it only falls)."""
    return float(np.max(np.abs(rational.freqresp(np.geomspace(w_b, w_b * 1e6, 200)))))


def _delayed_peak(g: FractionalTransferFunction, which: str, lo: float, low_limit: float, c: float) -> Peak:
    """The peak of a proper delayed loop over ``[lo, ∞)`` (``|L(j∞)| = c < 1``): searched up to
    ``ω_b`` and the tail beyond it bounded through ``m = sup |L|`` there, ``ω_b`` raised tenfold
    until the bound cannot matter or ``m`` is within 1e-6 of its limit ``c``."""
    rational = FractionalTransferFunction(g.num, g.den)
    w_b = max(_corners(rational)[1] * 10.0, lo * 10.0)
    while _tail_gain(rational, w_b) >= max(1e-2, (1 + 2 * c) / 3) and w_b < 1e300:
        w_b *= 10.0
    while True:
        m = _tail_gain(rational, w_b)
        bound = (m if which == "T" else 1.0) / (1 - m)
        peak = band_peak(_closed_values(g, which), (lo, w_b), _corners(g), (low_limit, 0.0), g.delay)
        if peak.gain_db >= _db(bound):
            return peak
        if m - c < 1e-6 * max(1.0, c) or (10 * w_b - lo) * g.delay / 0.2 > MAX_PEAK_POINTS:
            return Peak(_db(bound), math.inf)
        w_b *= 10.0
