"""Fractional-order transfer functions.

A :class:`FractionalTransferFunction` is ``exp(-delay*s) * N(s) / D(s)`` where
``N`` and ``D`` are quasi-polynomials (sums of ``c * s**q`` with real ``c`` and
real ``q >= 0``).  Instances are immutable and hashable, and equal systems
compare equal: the stored form is canonical (see :func:`_normalise`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frachybrid._checks import is_number, real
from frachybrid._lazy import control_types
from frachybrid.errors import ModelError
from frachybrid.models import quasipoly as qp

if TYPE_CHECKING:
    from frachybrid.models.stability import StabilityReport

__all__ = ["FractionalTransferFunction", "as_ftf", "tf"]

Terms = qp.Terms


def _normalise(num: Terms, den: Terms, delay: float) -> tuple[Terms, Terms, float]:
    """Canonical form: common lowest power of ``s`` removed, leading denominator coefficient 1.

    No common factors other than powers of ``s`` are cancelled: ``(s+1)/(s+1)``
    stays as it is (use :meth:`FractionalTransferFunction.minreal` for integer order).
    """
    if not den:
        raise ModelError("denominator is zero: the transfer function is undefined")
    if not num:
        return (), ((1.0, 0.0),), 0.0
    m = min(qp.lowest(num), qp.lowest(den))
    if m != 0.0:
        num = qp.shift(num, -m)
        den = qp.shift(den, -m)
    lead = den[0][0]
    if lead != 1.0:
        num = qp.divide(num, lead)
        den = qp.divide(den, lead)
    return num, den, delay


@dataclass(frozen=True, eq=True, repr=False, init=False)
class FractionalTransferFunction:
    """A SISO fractional-order transfer function ``exp(-delay s) N(s)/D(s)``.

    Parameters
    ----------
    num, den : sequence of (coefficient, exponent)
        Terms ``c * s**q`` of numerator and denominator (``q >= 0``).
    delay : float, optional
        Input delay ``theta >= 0`` in seconds.

    Examples
    --------
    >>> from frachybrid import tf
    >>> G = tf("4.39/(s+0.1746)")
    >>> K = tf("0.15 + 0.07/s^0.71")
    >>> L = K * G
    >>> round(float(abs(L.freqresp([0.8])[0])), 4)
    1.073
    """

    num: Terms
    den: Terms
    delay: float = field(default=0.0)

    def __init__(
        self,
        num: Sequence[tuple[float, float]],
        den: Sequence[tuple[float, float]] = ((1.0, 0.0),),
        delay: float = 0.0,
    ) -> None:
        delay = real(delay, "delay", low=0.0)
        n = qp.validate_terms(num, "num")
        d = qp.validate_terms(den, "den")
        n, d, delay = _normalise(n, d, delay)
        qp.check_exponent_cap(n, "num")
        qp.check_exponent_cap(d, "den")
        object.__setattr__(self, "num", n)
        object.__setattr__(self, "den", d)
        object.__setattr__(self, "delay", delay + 0.0)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_arrays(
        cls,
        num_coefs: ArrayLike,
        num_exps: ArrayLike,
        den_coefs: ArrayLike,
        den_exps: ArrayLike,
        delay: float = 0.0,
    ) -> FractionalTransferFunction:
        """Build from coefficient and exponent arrays.

        Examples
        --------
        >>> FractionalTransferFunction.from_arrays([1.0], [0.0], [1.0, 1.0], [1.5, 0.0])
        FractionalTransferFunction('1.0/(s^1.5 + 1.0)')
        """
        nc, ne = np.atleast_1d(num_coefs), np.atleast_1d(num_exps)
        dc, de = np.atleast_1d(den_coefs), np.atleast_1d(den_exps)
        if nc.shape != ne.shape:
            raise ModelError(f"num_coefs {nc.shape} and num_exps {ne.shape} differ in shape")
        if dc.shape != de.shape:
            raise ModelError(f"den_coefs {dc.shape} and den_exps {de.shape} differ in shape")
        return cls(
            tuple(zip(nc.tolist(), ne.tolist(), strict=True)),
            tuple(zip(dc.tolist(), de.tolist(), strict=True)),
            delay,
        )

    @classmethod
    def from_control(cls, sys: Any) -> FractionalTransferFunction:
        """Build from a SISO python-control ``TransferFunction`` or ``StateSpace``."""
        if not isinstance(sys, control_types()):  # not imported: not one of its models
            raise ModelError(f"expected a python-control TransferFunction, got {type(sys).__name__}")
        import control

        if isinstance(sys, control.StateSpace):
            sys = control.ss2tf(sys)
        if not isinstance(sys, control.TransferFunction):
            raise ModelError(f"expected a python-control TransferFunction, got {type(sys).__name__}")
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ModelError(f"only SISO systems are supported, got {sys.noutputs}x{sys.ninputs}")
        if not sys.isctime():
            raise ModelError("only continuous-time systems are supported (dt must be 0)")
        num = np.asarray(sys.num[0][0], dtype=float)
        den = np.asarray(sys.den[0][0], dtype=float)
        nt = [(float(c), float(len(num) - 1 - i)) for i, c in enumerate(num)]
        dt = [(float(c), float(len(den) - 1 - i)) for i, c in enumerate(den)]
        return cls(nt, dt)

    # ------------------------------------------------------------------ properties
    @property
    def exponents(self) -> tuple[float, ...]:
        """All exponents of numerator and denominator, sorted and unique."""
        return tuple(sorted({q for _, q in self.num} | {q for _, q in self.den}))

    @property
    def is_integer_order(self) -> bool:
        """True if every exponent is an integer."""
        return all(float(q).is_integer() for q in self.exponents)

    @property
    def is_zero(self) -> bool:
        """True for the zero transfer function."""
        return not self.num

    @property
    def relative_degree(self) -> float:
        """``deg D - deg N`` (``inf`` for the zero system)."""
        if self.is_zero:
            return math.inf
        return qp.degree(self.den) - qp.degree(self.num)

    @property
    def is_proper(self) -> bool:
        """True if ``deg N <= deg D``."""
        return self.relative_degree >= 0

    @property
    def is_strictly_proper(self) -> bool:
        """True if ``deg N < deg D``."""
        return self.relative_degree > 0

    def commensurate_order(self, *, tol: float = 1e-9, min_order: float = 1e-3) -> float | None:
        """Largest ``q`` with every exponent an integer multiple of ``q``.

        See :func:`frachybrid.models.quasipoly.commensurate_order` for ``tol`` and
        ``min_order``.  Returns ``None`` if there is none ``>= min_order``.
        """
        return qp.commensurate_order(self.exponents, tol=tol, min_order=min_order)

    # ------------------------------------------------------------------ evaluation
    def __call__(self, s: ArrayLike) -> NDArray[np.complex128] | complex:
        """Evaluate at complex ``s`` (principal branch of ``s**q``)."""
        s_arr = np.asarray(s, dtype=complex)
        with np.errstate(divide="ignore", invalid="ignore"):
            val = qp.evaluate(self.num, s_arr) / qp.evaluate(self.den, s_arr)
            if self.delay:
                val = val * np.exp(-self.delay * s_arr)
        if val.ndim == 0:
            return complex(val)
        return val

    def freqresp(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response ``G(j omega)``.

        Parameters
        ----------
        omega : array_like
            Frequencies in rad/s, ``>= 0``.

        Returns
        -------
        ndarray of complex
            Same shape as ``omega``.
        """
        w = np.asarray(omega)
        if w.dtype.kind not in "iuf" and w.size:
            raise ModelError(f"omega: expected real frequencies in rad/s, got {w.dtype} values")
        w = w.astype(float, copy=False)
        if not np.all(np.isfinite(w)):
            raise ModelError("omega must be finite")
        if np.any(w < 0):
            raise ModelError(f"omega must be >= 0 rad/s, got min {float(np.min(w))!r}")
        with np.errstate(divide="ignore", invalid="ignore"):
            val = qp.evaluate_jw(self.num, w) / qp.evaluate_jw(self.den, w)
        if self.delay:
            val = val * np.exp(-1j * self.delay * w)
        return val

    def dcgain(self) -> float:
        """Limit of ``G(s)`` as ``s -> 0`` along the positive real axis.

        Returns ``0.0`` or ``+-inf`` when the limit is zero or infinite.
        """
        if self.is_zero:
            return 0.0
        (cn, qn), (cd, qd) = self.num[-1], self.den[-1]
        if qn > qd:
            return 0.0
        if qn < qd:
            return math.copysign(math.inf, cn / cd)
        return cn / cd

    def is_stable(self, **kwargs: Any) -> StabilityReport:
        """Stability of the poles (roots of the denominator); see :func:`frachybrid.stability`."""
        from frachybrid.models.stability import stability

        return stability(self, **kwargs)

    # ------------------------------------------------------------------ algebra
    def _coerce(self, other: object) -> FractionalTransferFunction | None:
        """``other`` as a transfer function, or ``None`` if it is not a model (operators then defer)."""
        if isinstance(other, FractionalTransferFunction):
            return other
        if is_number(other):
            return FractionalTransferFunction(((real(other, "operand"), 0.0),))
        if isinstance(other, control_types()):
            return FractionalTransferFunction.from_control(other)
        return None

    def _operand(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            raise ModelError(f"expected a transfer function or a number, got {type(other).__name__}")
        return o

    def __add__(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        if self.is_zero:
            return o
        if o.is_zero:
            return self
        if self.delay != o.delay:
            raise ModelError(
                f"cannot add systems with different delays ({self.delay!r} s and {o.delay!r} s):"
                " the sum is not a single-delay transfer function"
            )
        if self.den == o.den:  # common denominator: no spurious common factor
            num, den = qp.add(self.num, o.num), self.den
        else:
            num = qp.add(qp.mul(self.num, o.den), qp.mul(o.num, self.den))
            den = qp.mul(self.den, o.den)
        return FractionalTransferFunction(num, den, self.delay if num else 0.0)

    __radd__ = __add__

    def __neg__(self) -> FractionalTransferFunction:
        return FractionalTransferFunction(qp.scale(self.num, -1.0), self.den, self.delay)

    def __pos__(self) -> FractionalTransferFunction:
        return self

    def __sub__(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return self + (-o)

    def __rsub__(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return o + (-self)

    def __mul__(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return FractionalTransferFunction(
            qp.mul(self.num, o.num), qp.mul(self.den, o.den), self.delay + o.delay
        )

    __rmul__ = __mul__

    def inv(self) -> FractionalTransferFunction:
        """``1/G``; raises :class:`ModelError` for the zero system or a delayed system."""
        if self.is_zero:
            raise ModelError("cannot invert the zero transfer function")
        if self.delay:
            raise ModelError(f"cannot invert a delayed system (delay {self.delay!r} s): non-causal")
        return FractionalTransferFunction(self.den, self.num)

    def __truediv__(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return self * o.inv()

    def __rtruediv__(self, other: object) -> FractionalTransferFunction:
        o = self._coerce(other)
        if o is None:
            return NotImplemented
        return o * self.inv()

    def __pow__(self, n: int) -> FractionalTransferFunction:
        if not isinstance(n, (int, np.integer)) or isinstance(n, (bool, np.bool_)):
            raise ModelError(f"only integer powers are defined, got {n!r}")
        n = int(n)
        base = self if n >= 0 else self.inv()
        k = abs(n)
        # complexity caps, checked before any expansion
        for name, terms in (("numerator", base.num), ("denominator", base.den)):
            if terms and qp.degree(terms) * k > qp.MAX_EXPONENT:
                raise ModelError(
                    f"power {n}: the {name} would reach s^{qp.degree(terms) * k:g}, above the cap "
                    f"MAX_EXPONENT = {qp.MAX_EXPONENT:g}"
                )
            bound = qp.power_terms_bound(terms, k)
            if bound > qp.MAX_TERMS:
                raise ModelError(
                    f"power {n} of a {name} with {len(terms)} terms may expand to up to {bound} terms, "
                    f"more than the cap MAX_TERMS = {qp.MAX_TERMS}"
                )
        out = FractionalTransferFunction(((1.0, 0.0),))
        for _ in range(k):
            out = out * base
        return out

    def feedback(self, other: object = 1, sign: int = -1) -> FractionalTransferFunction:
        """Closed loop ``G / (1 - sign*G*H)``: negative feedback by default.

        Parameters
        ----------
        other : FractionalTransferFunction or float
            Feedback path ``H`` (default unity).
        sign : {-1, +1}
            Feedback sign.
        """
        if isinstance(sign, bool) or sign not in (-1, 1):
            raise ModelError(f"sign must be -1 or +1, got {sign!r}")
        h = self._operand(other)
        if self.delay or h.delay:
            raise ModelError("feedback of a delayed system is not a rational-with-delay model")
        num = qp.mul(self.num, h.den)
        den = qp.add(qp.mul(self.den, h.den), qp.scale(qp.mul(self.num, h.num), -float(sign)))
        return FractionalTransferFunction(num, den)

    def minreal(self, tol: float = 1e-9) -> FractionalTransferFunction:
        """Cancel common pole-zero pairs (integer-order systems only)."""
        if not self.is_integer_order:
            raise ModelError("minreal is only defined for integer-order systems")
        import control

        return FractionalTransferFunction.from_control(
            control.minreal(self.to_control(), tol=tol, verbose=False)
        )

    def to_control(self) -> Any:
        """Exact python-control ``TransferFunction`` (integer order, no delay)."""
        if not self.is_integer_order:
            raise ModelError("system has fractional exponents; use frachybrid.approximate()")
        if self.delay:
            raise ModelError("system has a delay; use frachybrid.approximate(..., delay_order=n)")
        import control

        return control.tf(_dense(self.num), _dense(self.den))

    # ------------------------------------------------------------------ display
    def __str__(self) -> str:
        body = f"({qp.to_string(self.num)})/({qp.to_string(self.den)})"
        if len(self.num) == 1 and self.num[0][1] == 0.0 and self.num[0][0] > 0:
            body = f"{qp.to_string(self.num)}/({qp.to_string(self.den)})"
        if self.den == ((1.0, 0.0),):
            body = f"{qp.to_string(self.num)}" if len(self.num) <= 1 else f"({qp.to_string(self.num)})"
        if self.delay:
            body = f"exp(-{self.delay!r}*s)*{body}"
        return body

    def __repr__(self) -> str:
        return f"FractionalTransferFunction({str(self)!r})"

    def _repr_latex_(self) -> str:
        body = f"\\frac{{{qp.to_latex(self.num)}}}{{{qp.to_latex(self.den)}}}"
        if self.delay:
            body = f"e^{{-{self.delay:g}s}}" + body
        return f"$${body}$$"


def _dense(terms: Terms) -> list[float]:
    deg = int(qp.degree(terms))
    out = [0.0] * (deg + 1)
    for c, q in terms:
        out[deg - int(q)] = c
    return out


def tf(*args: Any, delay: float = 0.0) -> FractionalTransferFunction:
    """Create a :class:`FractionalTransferFunction`.

    Parameters
    ----------
    *args
        One of: a string (``tf("0.15 + 0.07/s^0.71")``); a python-control
        ``TransferFunction``/``StateSpace``; two sequences of ``(coef, exp)`` pairs
        ``tf(num, den)``; four arrays ``tf(num_coefs, num_exps, den_coefs, den_exps)``;
        or a number.
    delay : float
        Input delay in seconds (not allowed together with a string, which has ``exp(-θ*s)``).

    Examples
    --------
    >>> tf("3e6/(s^2+1810*s+1e6)").dcgain()
    3.0
    """
    from frachybrid.models.parser import parse

    if len(args) == 1:
        (a,) = args
        if isinstance(a, str):
            if delay:
                raise ModelError("give the delay inside the string as exp(-theta*s)")
            return parse(a)
        if isinstance(a, FractionalTransferFunction):
            return a if not delay else a * FractionalTransferFunction(((1.0, 0.0),), delay=delay)
        if is_number(a):
            return FractionalTransferFunction(((real(a, "tf"), 0.0),), delay=delay)
        g = FractionalTransferFunction.from_control(a)
        return g if not delay else FractionalTransferFunction(g.num, g.den, delay)
    if len(args) == 2:
        return FractionalTransferFunction(args[0], args[1], delay)
    if len(args) == 4:
        return FractionalTransferFunction.from_arrays(*args, delay=delay)
    raise ModelError(f"tf() takes 1, 2 or 4 positional arguments, got {len(args)}")


def as_ftf(G: Any, name: str = "G") -> FractionalTransferFunction:
    """Coerce a model (string, number, python-control object) to a transfer function.

    Parameters
    ----------
    G : FractionalTransferFunction, str, number or python-control model
    name : str
        What the value is called in an error message.

    Raises
    ------
    ModelError
        Naming ``name``, when ``G`` is not a model.

    Examples
    --------
    >>> as_ftf("1/(s+1)").den
    ((1.0, 1.0), (1.0, 0.0))
    """
    if isinstance(G, FractionalTransferFunction):
        return G
    try:
        return tf(G)
    except TypeError:
        pass
    except ModelError as exc:
        raise ModelError(f"{name}: {exc}") from None
    raise ModelError(f"{name}: expected a transfer function, got {type(G).__name__}")
