"""Quasi-polynomials: finite sums of real coefficients times real powers of ``s``.

A quasi-polynomial is stored as a tuple of ``(coefficient, exponent)`` pairs in
canonical form: exponents snapped to 12 decimals (so that ``0.71 + 1`` and the
literal ``1.71`` are the same power), like powers merged, exact zeros dropped,
sorted by decreasing exponent.  Functions here are pure and operate on these
tuples; :class:`~frachybrid.models.transfer.FractionalTransferFunction` is built
on them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid.errors import ModelError

Terms = tuple[tuple[float, float], ...]

#: Exponents are snapped to this many decimals before like powers are merged.
EXPONENT_DECIMALS = 12
#: Largest ``|exponent|`` of a model (a stated complexity cap; ``s^1000`` is the highest power).
MAX_EXPONENT = 1000.0
#: Most terms of one quasi-polynomial (a stated complexity cap).
MAX_TERMS = 256
#: Most coefficient products one multiplication may form (checked before the work is done).
MAX_PAIRS = 1 << 20


def snap_exponent(q: float) -> float:
    """Snap an exponent to :data:`EXPONENT_DECIMALS` decimals (``-0.0`` becomes ``0.0``).

    Raises
    ------
    ModelError
        If a non-zero exponent would snap to zero (it is below the resolution).
    """
    snapped = round(float(q), EXPONENT_DECIMALS) + 0.0
    if snapped == 0.0 and q != 0.0:
        raise ModelError(
            f"exponent {q!r} is below the resolution 1e-{EXPONENT_DECIMALS} of exponents (it would become 0)"
        )
    return snapped


def _check_size(n: int, what: str) -> None:
    if n > MAX_TERMS:
        raise ModelError(
            f"{what} would have {n} terms, more than the cap MAX_TERMS = {MAX_TERMS} "
            "(expansions of sums of many distinct powers grow combinatorially)"
        )


def canonical(terms: Iterable[tuple[float, float]]) -> Terms:
    """Return the canonical form of a collection of ``(coefficient, exponent)`` pairs.

    Raises
    ------
    ModelError
        If a coefficient or exponent is not finite, an exponent is below the
        resolution, or the result has more than :data:`MAX_TERMS` terms.
    """
    items = terms if isinstance(terms, (list, tuple)) else list(terms)
    if len(items) > 64:
        return _canonical_vectorised(items)
    acc: dict[float, float] = {}
    for c, q in items:
        c = float(c)
        q = float(q)
        if not math.isfinite(c):
            raise ModelError(f"coefficient must be finite, got {c!r} (overflow?)")
        if not math.isfinite(q):
            raise ModelError(f"exponent must be finite, got {q!r}")
        key = snap_exponent(q)
        acc[key] = acc.get(key, 0.0) + c
    out = tuple(sorted(((c, q) for q, c in acc.items() if c != 0.0), key=lambda t: -t[1]))
    _check_size(len(out), "a quasi-polynomial")
    return out


def _canonical_vectorised(items: Any) -> Terms:
    """:func:`canonical` for many terms: the same snapping (Python ``round`` per distinct exponent)
    and the same sums, accumulated in input order (``np.add.at``)."""
    arr = np.asarray(items, dtype=float).reshape(-1, 2)
    c, q = arr[:, 0], arr[:, 1]
    if not np.all(np.isfinite(c)):
        raise ModelError("coefficient must be finite (overflow?)")
    if not np.all(np.isfinite(q)):
        raise ModelError("exponent must be finite")
    raw, inv_raw = np.unique(q, return_inverse=True)
    snapped = np.array([snap_exponent(float(x)) for x in raw])
    uniq, inv_snap = np.unique(snapped, return_inverse=True)
    sums = np.zeros(uniq.size)
    with np.errstate(over="ignore", invalid="ignore"):  # a sum past the float range: refused below
        np.add.at(sums, inv_snap[inv_raw], c)
    if not np.all(np.isfinite(sums)):
        raise ModelError("a sum of coefficients overflows: rescale the model (e.g. change time units)")
    keep = sums != 0.0
    out = tuple(zip(sums[keep][::-1].tolist(), uniq[keep][::-1].tolist(), strict=True))
    _check_size(len(out), "a quasi-polynomial")
    return out


def add(a: Terms, b: Terms) -> Terms:
    """Sum of two quasi-polynomials."""
    return canonical(a + b)


def _product(x: float, y: float, op: str) -> float:
    """``x*y`` or ``x/y`` for non-zero ``x``, refusing underflow to 0 and overflow to inf."""
    v = x * y if op == "*" else x / y
    if v == 0.0 or not math.isfinite(v):
        kind = "underflows to 0" if v == 0.0 else "overflows"
        raise ModelError(f"coefficient {x!r} {op} {y!r} {kind}: rescale the model (e.g. change time units)")
    return v


def scale(a: Terms, k: float) -> Terms:
    """Quasi-polynomial times a scalar (``k = 0`` gives the zero quasi-polynomial)."""
    if k == 0.0:
        return ()
    return canonical((_product(c, k, "*"), q) for c, q in a)


def divide(a: Terms, k: float) -> Terms:
    """Quasi-polynomial divided by a scalar (``c/k`` exactly, so ``k/k == 1.0``)."""
    return canonical((_product(c, k, "/"), q) for c, q in a)


def mul(a: Terms, b: Terms) -> Terms:
    """Product of two quasi-polynomials.

    Raises
    ------
    ModelError
        Before any work, if it would form more than :data:`MAX_PAIRS` products;
        if a coefficient underflows or overflows; or if the result has more than
        :data:`MAX_TERMS` terms.
    """
    if len(a) * len(b) > MAX_PAIRS:
        raise ModelError(
            f"a product of quasi-polynomials with {len(a)} and {len(b)} terms forms more than "
            f"MAX_PAIRS = {MAX_PAIRS} products"
        )
    if len(a) * len(b) <= 64:
        return canonical((_product(ca, cb, "*"), qa + qb) for ca, qa in a for cb, qb in b)
    A = np.asarray(a, dtype=float)
    B = np.asarray(b, dtype=float)
    with np.errstate(over="ignore", under="ignore"):  # refused just below, with a typed error
        c = np.multiply.outer(A[:, 0], B[:, 0]).ravel()
    if np.any(c == 0.0) or not np.all(np.isfinite(c)):
        i = int(np.argmax((c == 0.0) | ~np.isfinite(c)))
        _product(float(A[i // len(b), 0]), float(B[i % len(b), 0]), "*")
    q = np.add.outer(A[:, 1], B[:, 1]).ravel()
    return _canonical_vectorised(np.column_stack([c, q]))


def power_terms_bound(a: Terms, n: int) -> int:
    """Upper bound on the number of terms of ``a**n`` (``n >= 0``), computed without expanding.

    The exponents of ``a**n`` are sums of ``n`` exponents of ``a``: at most the
    multinomial count ``C(n + k - 1, k - 1)`` for ``k`` terms, and, when the
    exponents are commensurate with order ``q``, at most
    ``n (max - min)/q + 1``.
    """
    k = len(a)
    if k <= 1 or n <= 1:
        return k if n >= 1 else 1
    bound = math.comb(n + k - 1, k - 1)
    q = commensurate_order([e for _, e in a])
    if q is not None:
        span = a[0][1] - a[-1][1]
        bound = min(bound, round(n * span / q) + 1)
    return bound


def shift(a: Terms, dq: float) -> Terms:
    """Multiply by ``s**dq``."""
    return canonical((c, q + dq) for c, q in a)


def degree(a: Terms) -> float:
    """Highest exponent (``-inf`` for the zero quasi-polynomial)."""
    return a[0][1] if a else -math.inf


def lowest(a: Terms) -> float:
    """Lowest exponent (``inf`` for the zero quasi-polynomial)."""
    return a[-1][1] if a else math.inf


def evaluate(a: Terms, s: ArrayLike) -> NDArray[np.complex128]:
    """Evaluate at complex points ``s`` on the principal branch of ``s**q``."""
    s_arr = np.asarray(s, dtype=complex)
    out = np.zeros(s_arr.shape, dtype=complex)
    for c, q in a:
        if q == 0.0:
            out += c
        elif float(q).is_integer():
            out += c * s_arr ** int(q)
        else:
            out += c * np.power(s_arr, q)
    return out


def evaluate_jw(a: Terms, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Evaluate at ``s = j*omega`` (``omega >= 0`` in rad/s) with ``(j w)^q = w^q e^{j q pi/2}``.

    This form is exact for every real ``q`` and avoids the rounding of the
    complex logarithm.
    """
    out = np.zeros(omega.shape, dtype=complex)
    for c, q in a:
        if q == 0.0:
            out += c
        else:
            k = q % 4.0
            if k.is_integer():
                rot = (1.0, 1j, -1.0, -1j)[int(k)]
            else:
                rot = complex(math.cos(q * math.pi / 2), math.sin(q * math.pi / 2))
            out += c * rot * omega**q
    return out


def to_string(a: Terms, var: str = "s") -> str:
    """Render as a parseable string with round-trip exact coefficients."""
    if not a:
        return "0"
    parts: list[str] = []
    for i, (c, q) in enumerate(a):
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        if q == 0.0:
            body = repr(mag)
        else:
            power = var if q == 1.0 else f"{var}^{_fmt_exp(q)}"
            body = power if mag == 1.0 else f"{mag!r}*{power}"
        if i == 0:
            parts.append(("-" if sign == "-" else "") + body)
        else:
            parts.append(f" {sign} {body}")
    return "".join(parts)


def to_latex(a: Terms) -> str:
    """Render as LaTeX."""
    if not a:
        return "0"
    parts: list[str] = []
    for i, (c, q) in enumerate(a):
        mag = abs(c)
        coef = f"{mag:.6g}"
        if q == 0.0:
            body = coef
        else:
            power = "s" if q == 1.0 else f"s^{{{q:g}}}"
            body = power if mag == 1.0 else f"{coef}\\,{power}"
        if i == 0:
            parts.append(("-" if c < 0 else "") + body)
        else:
            parts.append((" - " if c < 0 else " + ") + body)
    return "".join(parts)


def _fmt_exp(q: float) -> str:
    if float(q).is_integer():
        return str(int(q))
    return repr(q)


def commensurate_order(
    exponents: Iterable[float], *, tol: float = 1e-9, min_order: float = 1e-3
) -> float | None:
    """Largest ``q`` such that every exponent is an integer multiple of ``q``.

    Each exponent is matched to the simplest fraction within ``tol``
    (:meth:`fractions.Fraction.limit_denominator`); the result is the greatest
    common divisor of those fractions.

    Parameters
    ----------
    exponents : iterable of float
        Exponents (non-negative).
    tol : float
        Absolute tolerance for matching an exponent given as a decimal to a fraction.
    min_order : float
        Commensurate orders below this bound are reported as ``None``.

    Returns
    -------
    float or None
        The commensurate order, or ``None`` if there is none ``>= min_order``.
        Only zero exponents give ``1.0``.
    """
    max_den = max(1, math.ceil(1.0 / min_order))
    fracs: list[Fraction] = []
    for q in exponents:
        if q == 0.0:
            continue
        f = Fraction(q).limit_denominator(max_den)
        if abs(float(f) - q) > tol:
            return None
        fracs.append(abs(f))
    if not fracs:
        return 1.0
    num = 0
    den = 1
    for f in fracs:
        den = den * f.denominator // math.gcd(den, f.denominator)
    for f in fracs:
        num = math.gcd(num, f.numerator * (den // f.denominator))
    g = Fraction(num, den)
    if float(g) < min_order:
        return None
    return float(g)


def validate_terms(terms: Iterable[tuple[float, float]], name: str) -> Terms:
    """Canonicalise user-given terms: real numbers only, exponents in ``[0, MAX_EXPONENT]``."""
    from frachybrid._checks import real

    if isinstance(terms, (str, bytes)):
        raise ModelError(f"{name}: expected (coefficient, exponent) pairs, got a string {terms!r:.60}")
    pairs: list[tuple[float, float]] = []
    try:
        for k, item in enumerate(terms):
            if type(item) is tuple and len(item) == 2 and type(item[0]) is float and type(item[1]) is float:
                pairs.append(item)
                continue
            if isinstance(item, (str, bytes)) or len(item) != 2:
                raise ModelError(f"{name}[{k}]: expected a (coefficient, exponent) pair, got {item!r:.60}")
            pairs.append((real(item[0], f"{name}[{k}] coefficient"), real(item[1], f"{name}[{k}] exponent")))
    except TypeError:
        raise ModelError(
            f"{name}: expected a sequence of (coefficient, exponent) pairs, got {terms!r:.60}"
        ) from None
    out = canonical(pairs)
    for _, q in out:
        if q < 0:
            raise ModelError(f"{name}: exponents must be >= 0, got {q!r}")
    return out


def check_exponent_cap(a: Terms, name: str) -> None:
    """Refuse exponents above :data:`MAX_EXPONENT` (a model's stated complexity cap)."""
    if a and a[0][1] > MAX_EXPONENT:
        raise ModelError(f"{name}: exponent {a[0][1]!r} exceeds the cap MAX_EXPONENT = {MAX_EXPONENT:g}")
