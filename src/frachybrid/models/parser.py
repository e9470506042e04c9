"""A safe tokenizer and recursive-descent parser for transfer-function strings.

Grammar (whitespace is ignored)::

    expr    := term (("+" | "-") term)*
    term    := unary (("*" | "/") unary | juxtaposed)*
    unary   := ("+" | "-") unary | power
    power   := atom (("^" | "**") exponent)?
    atom    := NUMBER | "s" | "(" expr ")" | "exp" "(" expr ")"
    exponent:= ("+" | "-")? NUMBER | "(" ("+" | "-")? NUMBER ")"

* ``s^q`` takes any real ``q``; other bases take integer powers only.
* A number directly followed by ``s``, ``(`` or ``exp`` multiplies it (``2s``).
* ``exp(arg)`` is allowed only as a delay factor: ``arg`` must be ``-θ*s`` with
  ``θ >= 0``, and the factor must multiply (not be added to) the rest.
* Only ASCII letters, digits and operators are accepted (any Unicode white
  space separates tokens); a look-alike such as ``−`` (U+2212) is named in the
  error.

Stated limits (each raises :class:`~frachybrid.errors.ParseError` before any
expansion work): at most :data:`MAX_LENGTH` characters, nesting (parentheses,
``exp(``) at most :data:`MAX_DEPTH` deep, exponents of ``s`` at most
``quasipoly.MAX_EXPONENT``, integer powers of sums at most 64, and expansions of
at most ``quasipoly.MAX_TERMS`` terms (checked by a bound before expanding).

Nothing is evaluated with :func:`eval`; anything else raises
:class:`~frachybrid.errors.ParseError` with the column marked.
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass

from frachybrid.errors import ModelError, ParseError
from frachybrid.models import quasipoly as qp
from frachybrid.models.transfer import FractionalTransferFunction

__all__ = ["parse"]

_NUMBER = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
#: Longest model string accepted: enough for the printed form of any model within the caps
#: (2 x MAX_TERMS terms of at most 46 characters each, plus a delay factor).
MAX_LENGTH = 25_000
#: Deepest nesting of parentheses and ``exp(`` accepted.
MAX_DEPTH = 100
#: Largest integer power of a sum (``(s+1)^64``).
MAX_POWER = 64
_DIGITS = frozenset("0123456789")
_LETTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_")


def _describe(ch: str) -> str:
    if ch.isascii():
        return repr(ch)
    name = unicodedata.name(ch, "unnamed character")
    hint = "; use the ASCII '-'" if ch in "\u2212\u2013\u2014" else "; use ASCII characters only"
    return f"{ch!r} (U+{ord(ch):04X} {name}{hint})"


@dataclass(frozen=True)
class _Tok:
    kind: str  # NUM, S, EXP, OP, LP, RP, END
    text: str
    pos: int
    value: float = 0.0


def _tokenize(text: str) -> list[_Tok]:
    toks: list[_Tok] = []
    i = 0
    n = len(text)
    while i < n:
        ch = text[i]
        if ch.isspace():
            i += 1
            continue
        if ch in _DIGITS or (ch == "." and i + 1 < n and text[i + 1] in _DIGITS):
            m = _NUMBER.match(text, i)
            if m is None:  # pragma: no cover - guarded by the condition above
                raise ParseError("malformed number", text, i)
            val = float(m.group())
            if not math.isfinite(val):
                raise ParseError(f"number {m.group()[:30]!r} overflows", text, i)
            if val == 0.0 and any(c in "123456789" for c in re.split("[eE]", m.group())[0]):
                raise ParseError(f"number {m.group()[:30]!r} underflows to 0", text, i)
            toks.append(_Tok("NUM", m.group(), i, val))
            i = m.end()
            continue
        if ch in _LETTERS:
            m = _IDENT.match(text, i)
            if m is None:  # pragma: no cover - guarded by the condition above
                raise ParseError("malformed name", text, i)
            word = m.group()
            if word == "s":
                toks.append(_Tok("S", word, i))
            elif word == "exp":
                toks.append(_Tok("EXP", word, i))
            else:
                raise ParseError(f"unknown name {word!r}: only 's' and 'exp' are allowed", text, i)
            i = m.end()
            continue
        if text.startswith("**", i):
            toks.append(_Tok("OP", "^", i))
            i += 2
            continue
        if ch in "+-*/^":
            toks.append(_Tok("OP", ch, i))
            i += 1
            continue
        if ch == "(":
            toks.append(_Tok("LP", ch, i))
            i += 1
            continue
        if ch == ")":
            toks.append(_Tok("RP", ch, i))
            i += 1
            continue
        raise ParseError(f"unexpected character {_describe(ch)}", text, i)
    toks.append(_Tok("END", "", n))
    return toks


@dataclass(frozen=True)
class _Val:
    """A parsed sub-expression; ``delay_only`` marks a bare ``exp(-θ s)`` factor chain."""

    g: FractionalTransferFunction
    delay_only: bool = False


_ONE = FractionalTransferFunction(((1.0, 0.0),))


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = _tokenize(text)
        self.i = 0
        self.depth = 0

    # helpers
    def _enter(self, t: _Tok) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.error(f"parentheses and exp( nested deeper than {MAX_DEPTH}", t.pos)

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, kind: str, what: str) -> _Tok:
        t = self.peek()
        if t.kind != kind:
            found = "end of input" if t.kind == "END" else repr(t.text)
            raise ParseError(f"expected {what}, found {found}", self.text, t.pos)
        return self.take()

    def error(self, msg: str, pos: int) -> ParseError:
        return ParseError(msg, self.text, pos)

    # grammar
    def parse(self) -> FractionalTransferFunction:
        if not self.text.strip():
            raise self.error("empty model string", 0)
        v = self.expr()
        t = self.peek()
        if t.kind != "END":
            raise self.error(f"unexpected {t.text!r}", t.pos)
        return v.g

    def expr(self) -> _Val:
        left = self.term()
        while self.peek().kind == "OP" and self.peek().text in "+-":
            op = self.take()
            right = self.term()
            if left.delay_only or right.delay_only:
                raise self.error("exp(...) may only multiply the model, not be added", op.pos)
            try:
                g = left.g + right.g if op.text == "+" else left.g - right.g
            except ModelError as exc:
                raise self.error(str(exc), op.pos) from None
            left = _Val(g)
        return left

    def term(self) -> _Val:
        left = self.unary()
        while True:
            t = self.peek()
            if t.kind == "OP" and t.text in "*/":
                self.take()
                right = self.unary()
                left = self._combine(left, right, t)
            elif t.kind in ("S", "LP", "EXP", "NUM") and self.toks[self.i - 1].kind == "NUM":
                # juxtaposition: a number followed directly by s, '(' or exp
                if t.kind == "NUM":
                    raise self.error("two numbers in a row", t.pos)
                right = self.power()
                left = self._combine(left, right, _Tok("OP", "*", t.pos))
            else:
                return left

    def _combine(self, left: _Val, right: _Val, op: _Tok) -> _Val:
        try:
            if op.text == "*":
                return _Val(left.g * right.g, left.delay_only and right.delay_only)
            if right.delay_only:
                raise self.error("division by exp(...) is a time advance (non-causal)", op.pos)
            if right.g.is_zero:
                raise self.error("division by zero", op.pos)
            return _Val(left.g / right.g)
        except ModelError as exc:
            raise self.error(str(exc), op.pos) from None

    def unary(self) -> _Val:
        # a chain of signs is folded iteratively (no recursion, whatever its length)
        negative = False
        while self.peek().kind == "OP" and self.peek().text in "+-":
            negative ^= self.take().text == "-"
        v = self.power()
        return _Val(-v.g) if negative else v

    def power(self) -> _Val:
        base = self.atom()
        t = self.peek()
        if t.kind == "OP" and t.text == "^":
            self.take()
            q_pos = self.peek().pos
            q = self.exponent()
            g = base.g
            is_s_power = (
                not base.delay_only
                and g.den == ((1.0, 0.0),)
                and len(g.num) == 1
                and (g.num[0][0] == 1.0 and g.num[0][1] > 0)
            )
            if is_s_power:
                qq = g.num[0][1] * q
                if abs(qq) > qp.MAX_EXPONENT:
                    raise self.error(
                        f"power {q!r} is too large (|exponent of s| at most {qp.MAX_EXPONENT:g})", q_pos
                    )
                try:
                    if qq >= 0:
                        return _Val(FractionalTransferFunction(((1.0, qq),)))
                    return _Val(FractionalTransferFunction(((1.0, 0.0),), ((1.0, -qq),)))
                except ModelError as exc:
                    raise self.error(str(exc), q_pos) from None
            if not float(q).is_integer():
                raise self.error(f"non-integer power {q!r} is allowed only on s", q_pos)
            if base.delay_only:
                raise self.error("powers of exp(...) are not supported", q_pos)
            if q < 0 and base.g.is_zero:
                raise self.error("division by zero", q_pos)
            if abs(q) > MAX_POWER:
                raise self.error(f"power {q!r} is too large (at most {MAX_POWER})", q_pos)
            try:
                return _Val(base.g ** int(q))
            except ModelError as exc:
                raise self.error(str(exc), q_pos) from None
        return base

    def exponent(self) -> float:
        t = self.peek()
        paren = False
        if t.kind == "LP":
            self.take()
            paren = True
        sign = 1.0
        t = self.peek()
        if t.kind == "OP" and t.text in "+-":
            self.take()
            sign = -1.0 if t.text == "-" else 1.0
        num = self.expect("NUM", "a number as exponent")
        if paren:
            self.expect("RP", "')'")
        return sign * num.value

    def atom(self) -> _Val:
        t = self.peek()
        if t.kind == "NUM":
            self.take()
            return _Val(FractionalTransferFunction(((t.value, 0.0),)))
        if t.kind == "S":
            self.take()
            return _Val(FractionalTransferFunction(((1.0, 1.0),)))
        if t.kind == "LP":
            self.take()
            self._enter(t)
            v = self.expr()
            self.expect("RP", "')'")
            self.depth -= 1
            return v
        if t.kind == "EXP":
            self.take()
            self.expect("LP", "'(' after exp")
            self._enter(t)
            arg_pos = self.peek().pos
            arg = self.expr()
            self.expect("RP", "')'")
            self.depth -= 1
            g = arg.g
            ok = (
                not arg.delay_only
                and len(g.num) == 1
                and g.den == ((1.0, 0.0),)
                and g.num[0][1] == 1.0
                and g.num[0][0] <= 0
            )
            if not ok:
                raise self.error("exp(...) must be a delay exp(-theta*s) with theta >= 0", arg_pos)
            return _Val(FractionalTransferFunction(((1.0, 0.0),), delay=-g.num[0][0]), True)
        found = "end of input" if t.kind == "END" else repr(t.text)
        raise self.error(f"expected a number, 's', '(' or exp, found {found}", t.pos)


def parse(text: str) -> FractionalTransferFunction:
    """Parse a transfer-function string.

    Parameters
    ----------
    text : str
        E.g. ``"4.39/(s+0.1746)"``, ``"0.15 + 0.07/s^0.71"``, ``"exp(-0.5*s)/(s^0.5+1)"``.

    Raises
    ------
    ParseError
        For anything outside the grammar of this module, with the column marked.

    Examples
    --------
    >>> parse("2s + 1")
    FractionalTransferFunction('(2.0*s + 1.0)')
    """
    if not isinstance(text, str):
        raise ParseError(f"expected a string, got {type(text).__name__}", repr(text), 0)
    if len(text) > MAX_LENGTH:
        raise ParseError(f"model string longer than {MAX_LENGTH} characters", text[:40], 0)
    return _Parser(text).parse()
