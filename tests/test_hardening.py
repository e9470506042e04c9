"""Regression tests for the defects found by fuzzing and hostile use (issue 10).

Each test names the reproducer it guards.  Timing is never asserted; cases that used to hang
now fail fast by construction (a stated complexity cap checked before any work).
"""

from __future__ import annotations

import ast
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import frachybrid as fh
from frachybrid import ModelError, ParseError, SolverError
from frachybrid.models import quasipoly as qp

SRC = Path(fh.__file__).parent


# --------------------------------------------------------------------------- parser
@pytest.mark.parametrize("text", ["é", "ѕ+1", "字/(s+1)", "s\u2212 1", "1/(s+1)😀", "²", "٣"])
def test_non_ascii_characters_are_parse_errors(text):
    with pytest.raises(ParseError, match=r"U\+[0-9A-F]{4}") as info:
        fh.tf(text)
    assert 0 <= info.value.column < len(text)


@pytest.mark.subprocess
def test_non_ascii_under_python_O_is_still_a_parse_error():
    code = "import frachybrid as fh\ntry:\n    fh.tf('é')\nexcept fh.ParseError:\n    print('typed')"
    out = subprocess.run([sys.executable, "-O", "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "typed"


def test_minus_sign_lookalike_is_named():
    with pytest.raises(ParseError, match="MINUS SIGN; use the ASCII '-'"):
        fh.tf("s\u22121")


@pytest.mark.parametrize(("sign", "n"), [("-", 985), ("-", 986), ("+", 985)])
def test_long_unary_sign_chains_fold_without_recursion(sign, n):
    g = fh.tf(sign * n + "s")
    negative = sign == "-" and n % 2 == 1
    assert g == (fh.tf("-s") if negative else fh.tf("s"))


@pytest.mark.deep_recursion
def test_nested_exp_counts_toward_the_depth_limit():
    with pytest.raises(ParseError, match="nested deeper"):
        fh.tf("exp(" * 197 + "-s" + ")" * 197)


@pytest.mark.deep_recursion
def test_nested_parentheses_limit():
    assert fh.tf("(" * 100 + "s" + ")" * 100) == fh.tf("s")
    with pytest.raises(ParseError, match="nested deeper"):
        fh.tf("(" * 101 + "s" + ")" * 101)


@pytest.mark.parametrize(
    "text",
    [
        "(0.2*s^0.1234567+0.2*s^0.2345671+0.2*s^0.3456712+0.2*s^0.4567123+0.2*s^0.5678912+0.2)^64",
        "(s^0.1234567+s^0.2345671+s^0.3456712+s^0.4567123+s^0.5678912+1)^64",
    ],
)
def test_expansion_over_the_cap_fails_before_any_work(text):
    with pytest.raises(ParseError, match="MAX_TERMS"):
        fh.tf(text)


def test_power_bound_is_exact_for_commensurate_sums():
    # (s+1)^64 has 65 terms and is within the caps; the bound does not refuse it
    g = fh.tf("(s+1)^64")
    assert len(g.num) == 65
    assert qp.power_terms_bound(((1.0, 1.0), (1.0, 0.0)), 64) == 65


def test_exponent_cap_is_consistent_between_parsing_and_printing():
    # s^999*s^2 would be s^1001, beyond MAX_EXPONENT: refused with the cap named
    with pytest.raises(ParseError, match="MAX_EXPONENT"):
        fh.tf("s^999*s^2")
    g = fh.tf("s^999*s")
    assert fh.tf(str(g)) == g


@pytest.mark.parametrize("text", ["1e-300/(1e300*s+1)", "1e-400", "0." + "0" * 400 + "1", "1e-200*1e-200*s"])
def test_underflow_to_zero_is_an_error(text):
    with pytest.raises(ParseError, match="underflow"):
        fh.tf(text)


def test_exponent_below_resolution_is_an_error():
    with pytest.raises(ParseError, match="resolution"):
        fh.tf("s^1e-13")


def test_printed_models_within_the_caps_fit_the_length_limit():
    # the longest printed term is 46 characters; MAX_TERMS terms above and below fit MAX_LENGTH
    from frachybrid.models.parser import MAX_LENGTH

    terms = [(-1.2345678901234567e-123, 999.123456789012 - k * 1.7) for k in range(qp.MAX_TERMS)]
    g = fh.FractionalTransferFunction(terms[:200], terms)
    text = str(g)
    assert len(text) <= MAX_LENGTH
    assert fh.tf(text) == g


# --------------------------------------------------------------------------- parameters
BAD_TYPES = [None, "abc", "1.5", True, [1.0], np.array([1.0, 2.0]), complex(1, 1), {}]

SLOTS = [
    (fh.pid, (0.1, 0.11, 0.223)),
    (fh.fpi, (0.15, 0.07, 0.71)),
    (fh.fpd, (1.0, 0.5, 0.6)),
    (fh.npid, (1.0, 2.0, 0.5, 10.0)),
    (fh.fpid, (1.0, 2.0, 0.5, 0.8, 0.6)),
    (fh.clegg, (1.0, 0.5)),
    (fh.pi_ci, (1.0, 0.5, 0.5, 0.8)),
    (fh.paper.general_reset, (0.08, 2.7e-4, 1 / 3, 0.9)),
    (fh.paper.general_periodic_reset, (0.08, 2.7e-4, 1 / 3, 1e-3)),
]


@pytest.mark.parametrize(
    ("factory", "args", "slot", "bad"),
    [(f, a, i, b) for f, a in SLOTS for i in range(len(a)) for b in BAD_TYPES],
    ids=lambda v: getattr(v, "__name__", None) or repr(v)[:12],
)
def test_wrong_types_in_factory_slots_are_model_errors(factory, args, slot, bad):
    new = list(args)
    new[slot] = bad
    with pytest.raises(ModelError):
        factory(*new)


@pytest.mark.parametrize(
    "call",
    [
        lambda: fh.pid(None, 1),
        lambda: fh.pid("abc", 1),
        lambda: fh.pid("1.5", 1),
        lambda: fh.pid(True, 1),
        lambda: fh.clegg(1, "0.5"),
        lambda: fh.clegg([1.0]),
        lambda: fh.pi_ci(1, 1, np.array([1.0, 2.0])),
        lambda: fh.fpi(1, 1, 5e-324),
        lambda: fh.fpi(1, 1, math.nan),
        lambda: fh.fpi(1, 1, 2.5),
    ],
)
def test_issue_reproducers_are_model_errors(call):
    with pytest.raises(ModelError):
        call()


def test_numpy_scalars_are_numbers_everywhere():
    g = fh.tf("1/(s+1)")
    r = fh.step(g, np.int64(10), np.float32(0.01))
    assert r.t[-1] == 10.0
    assert r.t.size == 1001
    assert fh.pid(np.float32(0.5), np.int64(2)) == fh.pid(0.5, 2.0)
    assert fh.fpi(np.float64(0.15), 0.07, np.array(0.71)) == fh.fpi(0.15, 0.07, 0.71)
    assert fh.clegg(np.float32(2.0), np.float32(0.5)).C_r[0] == 2.0


def test_float32_is_read_at_its_printed_value():
    from frachybrid._checks import real

    assert real(np.float32(0.01), "dt") == 0.01


# --------------------------------------------------------------------------- grids
@pytest.mark.parametrize(("t_final", "dt"), [(1, 5e-324), (1, 1e-300), (1e4, 1e-8)])
def test_oversized_grids_are_refused_with_samples_and_memory(t_final, dt):
    with pytest.raises(SolverError, match=r"samples would need about .*(TiB|GiB|unbounded memory)"):
        fh.step(fh.tf("1/(s+1)"), t_final, dt)


def test_oversized_simulation_is_refused_up_front():
    with pytest.raises(SolverError, match="samples"):
        fh.simulate(fh.Loop("1/(s+1)", fh.clegg()), 1e4, 1e-8)


@pytest.mark.parametrize("fn", [fh.step, fh.impulse])
def test_time_domain_entry_points_check_sizes(fn):
    with pytest.raises(SolverError, match="samples"):
        fn(fh.tf("1/(s+1)"), 1e9, 1e-3)


def test_lsim_and_solve_fde_check_sizes():
    with pytest.raises(SolverError, match="samples"):
        fh.solve_fde([[-1.0]], 0.5, [1.0], 1e9, 1e-3)


def test_divergence_is_flagged_and_cut():
    with pytest.warns(fh.errors.DivergenceWarning, match="diverged"):
        r = fh.step(fh.tf("1/(s-1)"), 1000, 0.01)
    assert r.diverged is not None
    assert 200 < r.diverged < 240
    assert np.all(np.isfinite(r.y))
    assert r.t[-1] < r.diverged


# --------------------------------------------------------------------------- error types
BUILTIN = {"ValueError", "TypeError", "RuntimeError", "KeyError", "IndexError", "Exception", "AssertionError"}


def test_the_package_raises_only_its_own_error_classes():
    offenders = []
    for path in SRC.rglob("*.py"):
        tree = ast.parse(path.read_text())
        # the mapping protocol requires KeyError from __getitem__ (mutmut renames it x___getitem____mutmut_N)
        protocol = {
            id(n)
            for f in ast.walk(tree)
            if isinstance(f, ast.FunctionDef) and "__getitem__" in f.name
            for n in ast.walk(f)
        }
        for node in ast.walk(tree):
            if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) and id(node) not in protocol:
                name = getattr(node.exc.func, "id", None)
                if name in BUILTIN:
                    offenders.append(f"{path.relative_to(SRC)}:{node.lineno} raises {name}")
    assert not offenders, offenders


def test_metrics_and_report_errors_are_typed():
    with pytest.raises(fh.errors.AnalysisError):
        fh.step_metrics(np.array([0.0]), np.ones(1), np.ones(1), np.ones(1), np.ones(1))
    from frachybrid.report.build import reproduce

    with pytest.raises(fh.errors.ReportError, match="unknown example"):
        reproduce("unused", only=["nope"])


def test_operators_with_foreign_types_defer_to_python():
    g = fh.tf("1/(s+1)")
    with pytest.raises(TypeError, match="unsupported operand"):
        g + "s"
    with pytest.raises(TypeError):
        g * object()


# --------------------------------------------------------------------------- CLI
def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "frachybrid.cli", *args], capture_output=True, text=True, check=False, **kw
    )


def _one_line_error(r: subprocess.CompletedProcess, code: int) -> str:
    assert r.returncode == code, (r.returncode, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    return lines[0]


@pytest.mark.subprocess
def test_cli_out_is_an_existing_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    line = _one_line_error(_cli("tf", "1/(s+1)", "--bode", "--out", str(f)), 2)
    assert "not a folder" in line


@pytest.mark.subprocess
def test_cli_out_cannot_be_created():
    line = _one_line_error(_cli("tf", "1/(s+1)", "--bode", "--out", "/proc/x"), 2)
    assert "/proc/x" in line


@pytest.mark.subprocess
def test_cli_non_ascii_model():
    line = _one_line_error(_cli("tf", "é/(s+1)"), 2)
    assert "U+00E9" in line


@pytest.mark.subprocess
def test_cli_sign_chain_model():
    r = _cli("tf", "--", "-" * 990 + "s")
    assert r.returncode == 0, r.stderr
    assert "model:        s" in r.stdout


@pytest.mark.subprocess
def test_cli_usage_error_is_one_line():
    _one_line_error(_cli("tf"), 2)
    _one_line_error(_cli("nosuchcommand"), 2)


@pytest.mark.subprocess
def test_cli_broken_pipe_exits_quietly():
    p = subprocess.Popen(
        [sys.executable, "-m", "frachybrid.cli", "info"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert p.stdout is not None
    assert p.stderr is not None
    p.stdout.close()  # the reader goes away before the command writes
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    assert p.returncode in (0, 1)
    assert "Traceback" not in err
    assert "BrokenPipeError" not in err


# --------------------------------------------------------------------------- global state
@pytest.mark.subprocess
def test_plotting_never_changes_the_matplotlib_backend(tmp_path):
    code = (
        "import matplotlib, frachybrid as fh\n"
        "fh.bode('1/(s+1)').plot(); fh.step('1/(s+1)', 1.0, 0.01).plot()\n"
        "fh.simulate(fh.Loop('1/(s+1)', fh.clegg()), 1.0, 0.01).plot()\n"
        "print(matplotlib.get_backend())"
    )
    env = {**os.environ, "MPLBACKEND": "svg"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip().lower() == "svg"


def test_detached_figures_need_no_pyplot():
    from frachybrid.plotting import detached_figures

    with detached_figures():
        fig = fh.bode("1/(s+1)").plot()
    import matplotlib.pyplot as plt

    assert fig.number not in plt.get_fignums() if hasattr(fig, "number") else True
    assert fig.canvas is not None


def test_every_error_class_survives_pickling():
    """Errors cross process boundaries (sweep workers, the app's simulation worker)."""
    import pickle

    import frachybrid as fh
    from frachybrid import errors

    samples = [fh.ParseError("expected ')'", "1/(s+", 5), fh.ScenarioError("S.toml", ["a: b", "c: d"])]
    samples += [
        getattr(errors, n)("message") for n in errors.__all__ if n not in ("ParseError", "ScenarioError")
    ]
    for exc in samples:
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc)
        assert str(back) == str(exc)


@pytest.mark.parametrize("noise", [0.0, 2.2e-16, -2.2e-16])
def test_first_reach_does_not_depend_on_rounding_at_the_reference(noise):
    """A response that arrives at r_f and stays there is reached when it arrives, wherever rounding
    puts its last bits afterwards (the servo FPCI's 0.32 s against 1.03 s)."""
    from frachybrid.metrics import step_metrics

    t = np.linspace(0.0, 2.0, 2001)
    y = np.minimum(t / 0.5, 1.0)
    y[t > 0.5] += noise * np.sign(np.sin(37.0 * t[t > 0.5]))
    y[t > 1.5] = 1.0 + abs(noise)
    r = np.ones_like(t)
    m = step_metrics(t, r, y, np.zeros_like(t), r - y)
    assert m.first_reach_time == pytest.approx(0.5, abs=1e-6)
