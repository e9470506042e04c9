from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frachybrid as fh
from frachybrid import ParseError, tf


@pytest.mark.parametrize(
    ("text", "num", "den", "delay"),
    [
        ("4.39/(s+0.1746)", ((4.39, 0.0),), ((1.0, 1.0), (0.1746, 0.0)), 0.0),
        ("0.15 + 0.07/s^0.71", ((0.15, 0.71), (0.07, 0.0)), ((1.0, 0.71),), 0.0),
        ("3e6/(s^2+1810*s+1e6)", ((3e6, 0.0),), ((1.0, 2.0), (1810.0, 1.0), (1e6, 0.0)), 0.0),
        ("exp(-0.5*s)/(s^0.5+1)", ((1.0, 0.0),), ((1.0, 0.5), (1.0, 0.0)), 0.5),
        ("2s + .5", ((2.0, 1.0), (0.5, 0.0)), ((1.0, 0.0),), 0.0),
        ("s**(-0.5)", ((1.0, 0.0),), ((1.0, 0.5),), 0.0),
        ("s^-1.5", ((1.0, 0.0),), ((1.0, 1.5),), 0.0),
        ("(s+1)^2", ((1.0, 2.0), (2.0, 1.0), (1.0, 0.0)), ((1.0, 0.0),), 0.0),
        ("1/(s+1)^-1", ((1.0, 1.0), (1.0, 0.0)), ((1.0, 0.0),), 0.0),
        ("2*exp(-1.5 s)*3", ((6.0, 0.0),), ((1.0, 0.0),), 1.5),
        ("-(s)", ((-1.0, 1.0),), ((1.0, 0.0),), 0.0),
    ],
)
def test_parse_valid(text, num, den, delay):
    g = tf(text)
    assert g.num == num
    assert g.den == den
    assert g.delay == delay


@pytest.mark.parametrize(
    ("text", "column"),
    [
        ("s^s", 2),
        ("sin(s)", 0),
        ("4.39/(s+", 8),
        ("1/0", 1),
        ("", 0),
        ("nan", 0),
        ("inf", 0),
        ("1e999", 0),
        ("1 + exp(-s)", 2),
        ("exp(s)", 4),
        ("(s+1)^0.5", 6),
        ("2 3", 2),
        ("s $ 1", 2),
        ("1/exp(-s)", 1),
        ("((s)", 4),
        ("s)", 1),
    ],
)
def test_parse_errors_mark_the_column(text, column):
    with pytest.raises(ParseError) as info:
        tf(text)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.column == column
    assert repr(text)[1:-1] in str(err) or text in str(err)
    assert str(err).splitlines()[-1].index("^") == column + 4


@pytest.mark.deep_recursion
def test_deep_nesting_is_a_parse_error():
    with pytest.raises(ParseError, match="nested"):
        tf("(" * 500 + "s" + ")" * 500)


def test_non_string_is_a_parse_error():
    with pytest.raises(ParseError):
        fh.parse(3)  # type: ignore[arg-type]


_ALPHABET = st.sampled_from([*"s0123456789.+-*/^() e", "exp", "**", "s^0.5", "1e3"])


@settings(max_examples=400, deadline=None)
@given(st.lists(_ALPHABET, max_size=25).map("".join))
def test_random_strings_raise_only_parse_error(text):
    try:
        g = tf(text)
    except ParseError:
        return
    assert isinstance(g, fh.FractionalTransferFunction)


_coef = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False).filter(lambda c: abs(c) > 1e-3)
_exp = st.sampled_from([0.0, 0.3, 0.5, 0.71, 1.0, 1.5, 2.0, 2.5])
_terms = st.lists(st.tuples(_coef, _exp), min_size=1, max_size=4)


@settings(max_examples=200, deadline=None)
@given(_terms, _terms, st.sampled_from([0.0, 0.5, 1.25]))
def test_print_parse_round_trip(num, den, delay):
    try:
        g = fh.FractionalTransferFunction(num, den, delay)
    except fh.ModelError:
        return  # e.g. coefficients cancel to a zero denominator
    assert tf(str(g)) == g
    assert repr(g) == f"FractionalTransferFunction({str(g)!r})"
