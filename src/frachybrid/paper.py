"""Controllers and formulas particular to HosseinNia, Tejado and Vinagre, *Hybrid Systems and
Control With Fractional Dynamics (II): Control* — the strategies of its Table II and its printed
describing function.  Generic building blocks (:func:`~frachybrid.reset_pi`, :func:`~frachybrid.pi_ci`,
:func:`~frachybrid.clegg`, the conditions and maps) are in the top-level namespace.

Examples
--------
>>> from frachybrid import paper
>>> paper.general_reset(0.08, 8 / 3 * 1e-4, 1 / 3).name
'general reset'
"""

from __future__ import annotations

from frachybrid import _checks
from frachybrid.hybrid.reset_controllers import (
    FixedInstants,
    ResetController,
    StateFeedbackValue,
    ToValue,
    ToZero,
    VariableValue,
    ZeroCrossing,
    reset_pi,
)
from frachybrid.reset.describing import paper_cialpha_df

__all__ = [
    "general_periodic_reset",
    "general_reset",
    "paper_cialpha_df",
    "reset_pi_feedforward",
    "zheng_reset",
]


def reset_pi_feedforward(kp: float, ti: float, K: float, alpha: float = 1.0) -> ResetController:
    """PCI with feedforward (Nešić et al.): ``u = k_p e + (k_p/τ_i) x + K r``, ``x`` reset to 0 at e = 0.

    Parameters
    ----------
    kp : float
        Proportional gain ``k_p``.
    ti : float
        Integral time ``τ_i`` in seconds (``> 0``).
    K : float
        Feedforward gain (``1/P(0)`` in the paper).
    alpha : float
        Order of the integrator, in (0, 2].
    """
    K = _checks.real(K, "K")
    return reset_pi(kp, ti, alpha, ZeroCrossing(), ToZero(), feedforward=K, name="PCI+feedforward")


def general_reset(kp: float, ti: float, K: float, alpha: float = 1.0) -> ResetController:
    """General reset at zero crossings (eq. (resetnonzero)): ``x⁺ = K r / c_r`` with ``c_r = k_p/τ_i``.

    After a reset ``u = c_r x + D_r e = K r``: the controller output jumps to the
    feedforward value only when the error first crosses zero.

    Parameters
    ----------
    kp : float
        Proportional gain ``k_p``.
    ti : float
        Integral time ``τ_i`` in seconds (``> 0``).
    K : float
        Reset value gain (``1/P(0)`` in the paper).
    alpha : float
        Order of the integrator, in (0, 2].
    """
    cr = _checks.real(kp, "kp") / _checks.positive(ti, "ti")
    return reset_pi(kp, ti, alpha, ZeroCrossing(), ToValue(K, 1, cr), name="general reset")


def zheng_reset(
    kp: float, ti: float, E: tuple[float, ...], G: float, period: float, alpha: float = 1.0
) -> ResetController:
    """Reset PI at fixed instants of Zheng et al. (eq. (rcimp)): ``x⁺ = E x_p + G r`` every ``period`` s.

    Parameters
    ----------
    kp : float
        Proportional gain ``k_p``.
    ti : float
        Integral time ``τ_i`` in seconds (``> 0``).
    E : tuple of float
        State-feedback gains on the plant states (output coordinates ``y, y', ...``).
    G : float
        Reference gain.
    period : float
        Reset period in seconds.
    alpha : float
        Order of the integrator, in (0, 2].
    """
    return reset_pi(
        kp, ti, alpha, FixedInstants(period), StateFeedbackValue(E, G), name="Zheng periodic reset"
    )


def general_periodic_reset(
    kp: float, ti: float, K: float, period: float, alpha: float = 1.0
) -> ResetController:
    """General reset at fixed instants (eq. (fracresetnonzero)): ``x⁺ = (K r - D_r e(t_k))/c_r``.

    Parameters
    ----------
    kp : float
        Proportional gain ``k_p``.
    ti : float
        Integral time ``τ_i`` in seconds (``> 0``).
    K : float
        Reset value gain.
    period : float
        Reset period in seconds.
    alpha : float
        Order of the integrator, in (0, 2].
    """
    cr = _checks.real(kp, "kp") / _checks.positive(ti, "ti")
    return reset_pi(
        kp, ti, alpha, FixedInstants(period), VariableValue(K, 1, cr, kp), name="general periodic reset"
    )
