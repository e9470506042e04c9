"""Describing-function open-loop analysis of reset loops: crossover and phase margin of ``N(ω) P(jω)``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid._checks import frequencies
from frachybrid.frequency.response import as_ftf
from frachybrid.reset.describing import describing_function

__all__ = ["describing_function_margins"]


def describing_function_margins(
    controller: Any, plant: Any, omega: NDArray[np.float64] | None = None, memory: str = "restart"
) -> tuple[float, float]:
    """Gain crossover (rad/s) and phase margin (degrees) of ``N(ω) P(jω)`` (first crossing).

    Parameters
    ----------
    controller : ResetController
        Reset at every zero crossing, reset to zero, independent states.
    plant : model
    omega : ndarray, optional
        Grid (rad/s) for bracketing; default ``1e-3 .. 1e5``.
    memory : {"restart", "keep"}
        Which exact closed-form CI^α describing function (see :mod:`frachybrid.reset.describing`).

    Returns ``(nan, inf)`` if ``|N P|`` never crosses 1 on ``omega``.
    """
    g = as_ftf(plant, "plant")
    w = np.geomspace(1e-3, 1e5, 3000) if omega is None else frequencies(omega)

    def L(x: NDArray[np.float64]) -> NDArray[np.complex128]:

        return describing_function(controller, x, memory=memory) * g.freqresp(x)

    mag = np.log(np.abs(L(w)))
    idx = np.nonzero(np.sign(mag[1:]) != np.sign(mag[:-1]))[0]
    if idx.size == 0:
        return math.nan, math.inf
    i = int(idx[0])
    from scipy.optimize import brentq

    wc = math.exp(
        brentq(
            lambda x: float(np.log(np.abs(L(np.array([math.exp(x)]))[0]))),
            math.log(w[i]),
            math.log(w[i + 1]),
            xtol=1e-14,
        )
    )
    ph = math.degrees(float(np.angle(L(np.array([wc]))[0])))
    return wc, float(np.remainder(ph, 360.0) - 180.0)
