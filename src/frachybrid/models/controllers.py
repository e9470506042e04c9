"""Controller families of the paper's Table I.

Each factory returns a :class:`~frachybrid.models.transfer.FractionalTransferFunction`
in the paper's parameterisation ``K_p + K_i/s^λ + K_d s^μ``.  With ``λ = 1`` and
``μ = 1`` the result is exactly the integer-order controller.
"""

from __future__ import annotations

from frachybrid import _checks
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["fpd", "fpi", "fpid", "npid", "pid"]


def fpid(kp: float, ki: float, kd: float, lam: float, mu: float) -> FractionalTransferFunction:
    """Fractional PID ``K_p + K_i/s^λ + K_d s^μ``.

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral and derivative gains.
    lam, mu : float
        Integral order λ and derivative order μ, each in (0, 2].

    Examples
    --------
    >>> fpid(1.0, 2.0, 0.5, 0.8, 0.6)
    FractionalTransferFunction('(0.5*s^1.4 + s^0.8 + 2.0)/(s^0.8)')
    """
    kp, ki, kd = _checks.real(kp, "kp"), _checks.real(ki, "ki"), _checks.real(kd, "kd")
    lam, mu = _checks.order(lam, "lam"), _checks.order(mu, "mu")
    num = [(kp, lam), (ki, 0.0), (kd, lam + mu)]
    return FractionalTransferFunction(num, [(1.0, lam)])


def pid(kp: float, ki: float, kd: float = 0.0) -> FractionalTransferFunction:
    """PID ``K_p + K_i/s + K_d s`` (PI when ``kd = 0``).

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral and derivative gains.

    Examples
    --------
    >>> import frachybrid as fh
    >>> print(fh.pid(1.6, 18.5, 0.5))
    (0.5*s^2 + 1.6*s + 18.5)/(s)
    """
    kp, ki, kd = _checks.real(kp, "kp"), _checks.real(ki, "ki"), _checks.real(kd, "kd")
    return FractionalTransferFunction([(kp, 1.0), (ki, 0.0), (kd, 2.0)], [(1.0, 1.0)])


def fpi(kp: float, ki: float, lam: float) -> FractionalTransferFunction:
    """Fractional PI ``K_p + K_i/s^λ``; ``fpi(kp, ki, 1) == pid(kp, ki)`` exactly.

    Parameters
    ----------
    kp, ki : float
        Proportional and integral gains.
    lam : float
        Integral order λ in (0, 2].

    Examples
    --------
    >>> import frachybrid as fh
    >>> print(fh.fpi(0.15, 0.07, 0.71))
    (0.15*s^0.71 + 0.07)/(s^0.71)
    """
    kp, ki = _checks.real(kp, "kp"), _checks.real(ki, "ki")
    lam = _checks.order(lam, "lam")
    return FractionalTransferFunction([(kp, lam), (ki, 0.0)], [(1.0, lam)])


def fpd(kp: float, kd: float, mu: float) -> FractionalTransferFunction:
    """Fractional PD ``K_p + K_d s^μ``.

    Parameters
    ----------
    kp, kd : float
        Proportional and derivative gains.
    mu : float
        Derivative order μ in (0, 2].

    Examples
    --------
    >>> import frachybrid as fh
    >>> print(fh.fpd(1.0, 0.5, 0.8))
    (0.5*s^0.8 + 1.0)
    """
    kp, kd = _checks.real(kp, "kp"), _checks.real(kd, "kd")
    mu = _checks.order(mu, "mu")
    return FractionalTransferFunction([(kp, 0.0), (kd, mu)])


def npid(kp: float, ki: float, kd: float, n: float) -> FractionalTransferFunction:
    """PID with noise filter ``K_p + K_i/s + K_d s/(1 + s/N)``.

    Parameters
    ----------
    kp, ki, kd : float
        Gains.
    n : float
        Filter corner ``N`` in rad/s (``> 0``).

    Examples
    --------
    >>> import frachybrid as fh
    >>> fh.npid(1.0, 2.0, 0.5, 0.7).freqresp([1.0]).shape
    (1,)
    """
    kp, ki, kd = _checks.real(kp, "kp"), _checks.real(ki, "ki"), _checks.real(kd, "kd")
    n = _checks.positive(n, "n (filter corner, rad/s)")
    s = FractionalTransferFunction([(1.0, 1.0)])
    return kp + ki / s + kd * s / (1 + s / n)
