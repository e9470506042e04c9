"""Reference margins from python-control's own test suite, as typed records with their source.

Source: python-control, ``control/tests/margin_test.py`` (fixtures ``tsys`` and
``tsys_zmore``; the ``example*`` systems are from Bavafi-Toosi, "A note on the Gain and
Phase Margin Concepts", J. Control and Systems Engineering 3(1), 2015).  Gain margins
there are ratios; frachybrid reports dB (``-20 log10 |L|``), so records keep the ratio and
the test converts.  ``w_pc`` is the phase-crossover frequency of the critical gain margin
(python-control's ``wg``), ``w_gc`` the gain-crossover frequency of the critical phase
margin (``wp``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

inf, nan = math.inf, math.nan
SOURCE = "python-control control/tests/margin_test.py"


@dataclass(frozen=True)
class MarginRef:
    """One system: numerator/denominator polynomial coefficients and its critical margins."""

    name: str
    num: tuple[float, ...]
    den: tuple[float, ...]
    gm_ratio: float
    pm_deg: float
    w_pc: float
    w_gc: float
    atol: float
    source: str = SOURCE


def _poly(*factors: tuple[float, ...]) -> tuple[float, ...]:
    out = [1.0]
    for f in factors:
        new = [0.0] * (len(out) + len(f) - 1)
        for i, a in enumerate(out):
            for j, b in enumerate(f):
                new[i + j] += a * b
        out = new
    return tuple(out)


_EX21_NUM = tuple(0.002 * c for c in _poly((1, 0.02), (1, 0.05), (1, 5), (1, 10)))
_EX21_DEN = _poly((1, -0.0005), (1, 0.0001), (1, 0.01), (1, 0.2), (1, 1), (1, 100), (1, 100))

REFERENCES: tuple[MarginRef, ...] = (
    MarginRef("tsys (s+2)/(s^2+2s+3)", (1, 2), (1, 2, 3), inf, inf, nan, nan, 1.5e-2),
    MarginRef("tsys 1/(s^3+2s^2+3s+4)", (1,), (1, 2, 3, 4), 2.0, inf, 1.7321, nan, 1.5e-2),
    MarginRef(
        "tsys 8.75(4s^2+0.4s+1)/((100s+1)(s^2+0.22s+1)(s^2/100+0.008s+1))",
        tuple(8.75 * c for c in (4, 0.4, 1)),
        _poly((100, 1), (1, 0.22, 1), (1 / 100, 2 * 0.04 / 10, 1)),
        2.2716,
        97.5941,
        10.0053,
        0.0850,
        1.5e-2,
    ),
    MarginRef("tsys 1/(1+s)", (1,), (1, 1), inf, inf, nan, nan, 1.5e-2),
    MarginRef("tsys 3(10+s)/(2+s)", (3, 30), (1, 2), inf, inf, nan, nan, 1.5e-2),
    MarginRef("tsys 0.01(10-s)/((2+s)(1+s))", (-0.01, 0.1), (1, 3, 2), 300.0, inf, 5.6569, nan, 1.5e-2),
    MarginRef("typem1 K=2", (2, 0), (1, 1), inf, -120.0007, nan, 0.5774, 1.5e-3),
    MarginRef("type0 K=0.8", (0.8,), (1, 3, 3, 1), 10.0014, inf, 1.7322, nan, 1.5e-3),
    MarginRef("type0 K=2", (2.0,), (1, 3, 3, 1), 4.000, 67.6058, 1.7322, 0.7663, 1e-2),
    MarginRef("type1 K=1", (1, 0.1), (1, 1, 0), inf, 144.9032, nan, 0.3162, 1e-4),
    MarginRef("type2 K=1", (1, 0.1), (1, 1, 0, 0), inf, 44.4594, nan, 0.7907, 1e-4),
    MarginRef(
        "type3 K=1", _poly((1, 0.1), (1, 0.1)), (1, 1, 0, 0, 0), 0.0626, 37.1748, 0.1119, 0.7951, 1.5e-3
    ),
    # L(0) = -100 is finite, real and negative: the critical gain margin 0.01 sits at omega = 0
    MarginRef("example21 K=1", _EX21_NUM, _EX21_DEN, 0.0100, -14.5640, 0.0, 0.0022, 1e-2),
    MarginRef(
        "example21 K=1000",
        tuple(1000 * c for c in _EX21_NUM),
        _EX21_DEN,
        0.1793,
        22.5215,
        0.0243,
        0.0630,
        1e-2,
    ),
    MarginRef(
        "example21 K=5000",
        tuple(5000 * c for c in _EX21_NUM),
        _EX21_DEN,
        4.5596,
        21.2101,
        0.4385,
        0.1868,
        1.5e-3,
    ),
    # control.margin(tf(2, [1, -1])) = (0.5, 60.0, 0.0, 1.7321): L(0) = -2 is a phase crossover at 0
    MarginRef(
        "2/(s-1)", (2,), (1, -1), 0.5, 60.0, 0.0, 1.7321, 1e-3, "control.margin, python-control 0.10.2"
    ),
)

#: ``stability_margins(example21, returnall=True)``: every phase crossover (GM ratio, omega) and
#: the one gain crossover; rtol 1e-3, atol 1e-3 in python-control's test.
EXAMPLE21_ALL_GM = (0.01, 179.2931, 2.2798e4, 1.5946e7, 7.2477e8)
EXAMPLE21_ALL_WPC = (0.0, 0.0243, 0.4385, 6.8640, 84.9323)
EXAMPLE21_ALL_PM = (-14.5640,)
EXAMPLE21_ALL_WGC = (0.0022,)
