"""Argument checks shared by every public entry point.

A number is a Python ``int``/``float`` or a numpy integer/floating scalar (or a
0-d array of those); ``bool``, strings, sequences and complex values are
rejected with the parameter's name and the value.  Nothing is silently
converted, clipped or rounded.  A numpy ``float32``/``float16`` scalar is taken
at its shortest decimal representation (``np.float32(0.01)`` is ``0.01``, the
number it prints as, not ``0.009999999776``).  Every check raises the caller's domain error
class (a :class:`~frachybrid.errors.FrachybridError`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from frachybrid.errors import FrachybridError, ModelError, SolverError

__all__ = [
    "MAX_SAMPLES",
    "MEMORY_BUDGET",
    "boolean",
    "check_samples",
    "integer",
    "is_number",
    "order",
    "positive",
    "real",
    "real_array",
    "show",
    "time_grid",
]

ErrorType = type[FrachybridError]

#: Most samples a time-domain call may allocate per signal (``t_final/dt + 1``).
MAX_SAMPLES = 200_000_000
#: Most bytes a time-domain call may plan to allocate.
MEMORY_BUDGET = 8 * 2**30
#: Exponents and orders are resolved to this many decimals (see ``quasipoly``).
ORDER_RESOLUTION = 1e-12


def show(value: Any, limit: int = 60) -> str:
    """``repr`` of a value, shortened to ``limit`` characters."""
    try:
        text = repr(value)
    except Exception:  # pragma: no cover - a repr that raises
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_number(value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, (int, float, np.integer, np.floating)):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"


def _as_float(value: Any, name: str, error: ErrorType) -> float:
    if not is_number(value):
        raise error(f"{name}: expected a real number, got {type(value).__name__} {show(value)}")
    if isinstance(value, np.ndarray):
        value = value[()]
    if isinstance(value, (np.float32, np.float16)):
        return float(str(value))
    return float(value)


def real(
    value: Any,
    name: str,
    error: ErrorType = ModelError,
    *,
    finite: bool = True,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """``value`` as a float, checked to be a real number (finite unless ``finite=False``) in a range.

    Parameters
    ----------
    value : Any
        The argument.
    name : str
        Its name, for the message.
    error : type
        Error class to raise.
    finite : bool
        Reject ``inf`` and ``nan`` (``nan`` is always rejected).
    low, high : float, optional
        Bounds; ``low_open``/``high_open`` make them strict.
    low_open, high_open : bool
        Strict bounds.

    Examples
    --------
    >>> real(2, "kp")
    2.0
    """
    v = _as_float(value, name, error)
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise error(f"{name} must be finite, got {show(value)}")
    if low is not None and (v < low or (low_open and v == low)):
        raise error(f"{name} must be {'>' if low_open else '>='} {low:g}, got {show(value)}")
    if high is not None and (v > high or (high_open and v == high)):
        raise error(f"{name} must be {'<' if high_open else '<='} {high:g}, got {show(value)}")
    return v


def positive(value: Any, name: str, error: ErrorType = ModelError) -> float:
    """A finite real number ``> 0``."""
    return real(value, name, error, low=0.0, low_open=True)


def order(value: Any, name: str, error: ErrorType = ModelError, high: float = 2.0) -> float:
    """A fractional order in ``(0, high]``, resolvable at :data:`ORDER_RESOLUTION`.

    Examples
    --------
    >>> order(0.71, "lam")
    0.71
    """
    v = _as_float(value, name, error)
    if not (math.isfinite(v) and 0.0 < v <= high):
        raise error(f"{name} must lie in (0, {high:g}], got {show(value)}")
    if v < ORDER_RESOLUTION:
        raise error(
            f"{name} = {show(value)} is below the exponent resolution {ORDER_RESOLUTION:g} "
            "(it would be rounded to 0)"
        )
    return v


def integer(
    value: Any, name: str, error: ErrorType = ModelError, *, low: int | None = None, high: int | None = None
) -> int:
    """An integer (Python or numpy; not ``bool``, not a float) in ``[low, high]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise error(f"{name}: expected an integer, got {type(value).__name__} {show(value)}")
    v = int(value)
    if low is not None and v < low:
        raise error(f"{name} must be >= {low}, got {v}")
    if high is not None and v > high:
        raise error(f"{name} must be <= {high}, got {v}")
    return v


def boolean(value: Any, name: str, error: ErrorType = ModelError) -> bool:
    """A ``bool`` (or numpy bool)."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{name}: expected True or False, got {type(value).__name__} {show(value)}")
    return bool(value)


def real_array(
    value: Any,
    name: str,
    error: ErrorType = ModelError,
    *,
    shape: tuple[int, ...] | None = None,
    ndim: int | None = None,
    finite: bool = True,
) -> NDArray[np.float64]:
    """A float64 copy of a numeric array-like, optionally reshaped to ``shape`` (same size required).

    Strings, objects, booleans and complex values are rejected.
    """
    if isinstance(value, (str, bytes)):
        raise error(f"{name}: expected numbers, got {type(value).__name__} {show(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nesting
        raise error(f"{name}: expected a numeric array, got {show(value)} ({exc})") from None
    if arr.dtype.kind not in "iuf" and arr.size:
        raise error(f"{name}: expected real numbers, got {arr.dtype} values {show(value)}")
    out = np.array(arr, dtype=float)
    if ndim is not None and out.ndim != ndim:
        raise error(f"{name}: expected a {ndim}-D array, got shape {out.shape}")
    if shape is not None:
        if out.size != math.prod(shape):
            raise error(f"{name}: expected {math.prod(shape)} values (shape {shape}), got shape {out.shape}")
        out = out.reshape(shape)
    if finite and not np.all(np.isfinite(out)):
        raise error(f"{name} contains non-finite values: {show(value)}")
    return out


def check_samples(n_samples: float, n_signals: int, what: str, error: ErrorType = SolverError) -> None:
    """Refuse a time grid whose arrays would exceed :data:`MAX_SAMPLES` or :data:`MEMORY_BUDGET`.

    Parameters
    ----------
    n_samples : float
        Samples per signal (``t_final/dt + 1``; may be ``inf``).
    n_signals : int
        float64 arrays of that length the call keeps alive (states, history, outputs).
    what : str
        What is being allocated (for the message).
    error : type
        Error class.
    """
    need = n_samples * 8.0 * max(1, n_signals)
    if not math.isfinite(n_samples) or n_samples > MAX_SAMPLES or need > MEMORY_BUDGET:
        count = (
            "t_final/dt overflows: infinitely many samples"
            if not math.isfinite(n_samples)
            else (f"{n_samples:.3g} samples")
        )
        raise error(
            f"{what}: {count} would need about {_bytes(need)} "
            f"(limits: {MAX_SAMPLES:.3g} samples, {_bytes(MEMORY_BUDGET)}); "
            "use a larger dt or a shorter t_final"
        )


def _bytes(n: float) -> str:
    if not math.isfinite(n):
        return "unbounded memory"
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


#: Largest horizon (s) of a time grid: the quadrature forms t^(alpha+1) with alpha <= 2.
MAX_TIME = 1e50
#: Shortest step (s) a time grid may have: powers ``dt^α`` (α <= 2) stay normal floats, and the
#: step keeps its 53 bits (a subnormal ``dt = 5e-324`` has one, and its runs stopped as "diverged").
MIN_DT = 1e-50


def time_grid(
    t_final: Any, dt: Any, n_signals: int = 8, *, what: str = "time grid", whole: bool = True
) -> tuple[float, float, int]:
    """Check ``t_final`` and ``dt`` (seconds) and the grid size; return ``(t_final, dt, n_steps)``.

    Parameters
    ----------
    t_final, dt : float
        Horizon and step in seconds (``0 < dt <= t_final``).
    n_signals : int
        Arrays of the grid's length the caller allocates (for the memory estimate).
    what : str
        Name for the messages.
    whole : bool
        Require ``t_final`` to be a whole number of steps ``dt`` (to 1e-9 relative).

    Examples
    --------
    >>> time_grid(1, 0.1)
    (1.0, 0.1, 10)
    """
    tf_ = real(t_final, "t_final", SolverError, low=0.0, low_open=True)
    h = real(dt, "dt", SolverError, low=0.0, low_open=True)
    if h > tf_:
        raise SolverError(f"dt = {show(dt)} s is larger than t_final = {show(t_final)} s")
    if tf_ > MAX_TIME:
        raise SolverError(
            f"t_final = {show(t_final)} s is beyond the supported time scale (at most {MAX_TIME:g} s, where "
            "powers t^(alpha+1) of the quadrature stay finite); rescale time"
        )
    ratio = tf_ / h
    check_samples(ratio + 1.0, n_signals, f"{what} t_final = {tf_:g} s, dt = {h:g} s")
    if h < MIN_DT:
        raise SolverError(
            f"dt = {show(dt)} s is below the supported time scale (at least {MIN_DT:g} s, where powers "
            "dt^alpha of the quadrature stay normal floats); rescale time"
        )
    n = round(ratio)
    if whole and abs(n * h - tf_) > 1e-9 * tf_:
        raise SolverError(f"t_final = {show(t_final)} s is not a whole number of steps dt = {show(dt)} s")
    return tf_, h, max(1, math.ceil(ratio - 1e-9) if not whole else n)


def external_stacklevel() -> int:
    """``stacklevel`` for :func:`warnings.warn` that points at the first caller outside frachybrid."""
    import os
    import sys

    pkg = os.path.dirname(os.path.abspath(__file__))
    frame = sys._getframe(1)
    level = 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(pkg):
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    return level


def frequencies(value: Any, name: str = "omega", error: ErrorType = ModelError) -> NDArray[np.float64]:
    """Frequencies in rad/s: finite and ``> 0`` (a scalar becomes a 1-element array)."""
    w = np.atleast_1d(real_array(value, name, error))
    if w.ndim != 1 or w.size == 0:
        raise error(f"{name}: expected a non-empty 1-D array of frequencies (rad/s), got shape {w.shape}")
    if np.any(w <= 0):
        raise error(f"{name} must be > 0 rad/s, got min {float(np.min(w))!r}")
    return w


def models(value: Any, name: str, error: ErrorType = ModelError, minimum: int = 1) -> list[Any]:
    """A list or tuple of at least ``minimum`` models (each checked later by its consumer)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise error(f"{name}: expected a list of models, got {type(value).__name__} {show(value)}")
    if len(value) < minimum:
        raise error(f"{name}: need at least {minimum} models, got {len(value)}")
    return list(value)


def omega_grid(value: Any, name: str = "omega", error: ErrorType = ModelError) -> NDArray[np.float64]:
    """A 1-D array of finite frequencies ``>= 0`` rad/s."""
    w = np.atleast_1d(real_array(value, name, error))
    if w.ndim != 1 or w.size == 0:
        raise error(f"{name}: expected a non-empty 1-D array of frequencies (rad/s), got shape {w.shape}")
    if np.any(w < 0):
        raise error(f"{name} must be >= 0 rad/s, got min {float(np.min(w))!r}")
    return w
