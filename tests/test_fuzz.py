"""Property-based fuzzing of the public surface (sized for CI; ``benchmarks/fuzz.py`` runs 10^5+ inputs).

Properties:
* ``tf(text)`` on any text returns a model or raises ``ParseError`` (never anything else);
* a parsed model prints as a string that parses back to an equal model;
* models built from random terms round-trip through ``str`` too;
* every factory given any value returns a sane object or raises a ``FrachybridError``;
* the time-domain entry points given any grid return finite (or divergence-flagged) results or
  raise a ``FrachybridError``.
"""

from __future__ import annotations

import contextlib
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import frachybrid as fh

FAST = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

numbers = st.one_of(
    st.integers(0, 10**6).map(str),
    st.floats(0, 1e6, allow_nan=False).map(lambda x: f"{x:.6g}"),
    st.sampled_from(["1e-400", "1e400", ".5", "0.71", "1e-300", "5e-324"]),
)
atoms = st.one_of(
    numbers,
    st.just("s"),
    st.builds(lambda q: f"s^{q}", numbers),
    st.builds(lambda q: f"s^-{q}", numbers),
    st.builds(lambda t: f"exp(-{t}*s)", numbers),
)


def _combine(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", "*", "/", " ", "**"]), children).map(
            lambda t: f"({t[0]}){t[1]}({t[2]})"
        ),
        st.tuples(children, st.integers(-3, 70)).map(lambda t: f"({t[0]})^{t[1]}"),
        st.tuples(st.sampled_from(["-", "+", "--", "-" * 50]), children).map(lambda t: t[0] + t[1]),
    )


expressions = st.recursive(atoms, _combine, max_leaves=12)
junk = st.text(
    alphabet=st.sampled_from(list("s0123456789.+-*/^() eE") + list("éѕ字−²٣\u00a0\u200b😀\x00")), max_size=60
)


def _parse_or_error(text: str) -> fh.FractionalTransferFunction | None:
    try:
        return fh.tf(text)
    except fh.ParseError:
        return None


@FAST
@given(st.one_of(expressions, junk, st.text(max_size=40)))
def test_parse_returns_a_model_or_a_parse_error(text):
    g = _parse_or_error(text)
    if g is not None:
        assert isinstance(g, fh.FractionalTransferFunction)
        assert fh.tf(str(g)) == g


coefs = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False).filter(
    lambda c: c == 0 or abs(c) > 1e-100
)
exps = st.floats(0, 50, allow_nan=False).map(lambda q: round(q, 7))
term_lists = st.lists(st.tuples(coefs, exps), min_size=1, max_size=8)


@FAST
@given(term_lists, term_lists, st.floats(0, 10, allow_nan=False))
def test_models_from_terms_round_trip_through_str(num, den, delay):
    try:
        g = fh.FractionalTransferFunction(num, den, delay)
    except fh.ModelError:
        return
    assert fh.tf(str(g)) == g


anything = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(-5, 5), max_size=3),
    st.complex_numbers(max_magnitude=5),
    st.sampled_from([np.float32(0.5), np.int64(3), np.array([1.0, 2.0]), np.array(0.3), {}]),
)

FACTORIES = {
    "pid": (fh.pid, (0.1, 0.11, 0.223)),
    "fpi": (fh.fpi, (0.15, 0.07, 0.71)),
    "fpid": (fh.fpid, (1.0, 2.0, 0.5, 0.8, 0.6)),
    "npid": (fh.npid, (1.0, 2.0, 0.5, 10.0)),
    "clegg": (fh.clegg, (1.0, 0.5)),
    "pi_ci": (fh.pi_ci, (1.0, 0.5, 0.5, 0.8)),
    "general_reset": (fh.paper.general_reset, (0.08, 2.7e-4, 1 / 3, 0.9)),
    "zheng_reset": (fh.paper.zheng_reset, (0.08, 2.7e-4, (-2.8e-4, -6.8e-7), 0.0014, 1e-3)),
    "oustaloup": (fh.oustaloup, (0.5, 1e-3, 1e3, 5)),
    "RandomSwitching": (fh.RandomSwitching, (8.0, 3.0, 7)),
    "PhaseMargin": (fh.PhaseMargin, (80.0, 0.8)),
    "FixedInstants": (fh.FixedInstants, (1e-3, 0.0)),
}


@FAST
@given(st.sampled_from(sorted(FACTORIES)), st.data())
def test_factories_accept_good_values_and_type_bad_ones(name, data):
    fn, args = FACTORIES[name]
    slot = data.draw(st.integers(0, len(args) - 1))
    value = data.draw(anything)
    new = list(args)
    new[slot] = value
    try:
        out = fn(*new)
    except fh.FrachybridError:
        return
    # accepted: the value must have been a real number (or a sequence where one is expected)
    ok_number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    ok_number = ok_number or (isinstance(value, np.ndarray) and value.ndim == 0)
    ok_sequence = isinstance(args[slot], tuple) and isinstance(value, (list, np.ndarray))
    assert ok_number or ok_sequence, f"{name} accepted {value!r} in slot {slot}"
    assert out is not None


grid_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10, 10**13),
    st.sampled_from([5e-324, 1e-300, 1e-8, 0.01, np.float32(0.01), np.int64(10), "1", None, [0.1]]),
)
models = st.sampled_from(["1/(s+1)", "1/(s^0.5+1)", "1/(s-1)", "1/s^0.7", "(s+1)/(s^1.5+2*s+1)", "2"])


def _sane(r) -> None:
    for arr in (r.y, r.u):
        assert np.all(np.isfinite(arr[1:])) or r.diverged is not None


@settings(max_examples=120, deadline=None)
@given(models, grid_values, grid_values, st.sampled_from(["step", "impulse", "simulate", "keep"]))
def test_time_domain_calls_return_sane_results_or_typed_errors(model, t_final, dt, which):
    if isinstance(t_final, (int, float, np.number)) and isinstance(dt, (int, float, np.number)):
        with np.errstate(all="ignore"), contextlib.suppress(OverflowError, ZeroDivisionError):
            if dt > 0 and t_final / dt > 2e4:  # keep the CI run short; huge grids are refused anyway
                t_final = dt * 2e4 if math.isfinite(dt * 2e4) else t_final
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.errors.FrachybridWarning)
        try:
            if which == "step":
                r = fh.step(model, t_final, dt)
            elif which == "impulse":
                r = fh.impulse(model, t_final, dt)
            else:
                memory = "keep" if which == "keep" else "restart"
                r = fh.simulate(fh.Loop(model, fh.clegg(1.0, 0.7)), t_final, dt, memory=memory)
        except fh.FrachybridError:
            return
    _sane(r)


@pytest.mark.parametrize("argv", [["tf", "é"], ["tf", "(s+1)^65"], ["reproduce", "--only", "x"], ["tf"]])
def test_cli_errors_are_exit_code_two(argv, capsys):
    from frachybrid.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1
