"""Fuzz the public surface: model strings, every parameter slot of the factories, the time-domain
entry points and the CLI.

    python benchmarks/fuzz.py [--parser N] [--scenarios N] [--cli-json N] [--kills N] [--seed S]
                              [--timeout T] [--quick]

The strategies of issue 27's campaign (mutated scenarios through every stage, the CLI's
``simulate --json``, hostile names through the generated C, numeric stress, killed sweeps) live in
``benchmarks/fuzz_scenarios.py``.

Every call runs under a per-call timeout (SIGALRM, default 10 s) and is classified:

* ``ok``       the call returned a sane value (a parsed model that prints and parses back to an equal
               model; a result whose arrays are finite, or whose divergence is flagged);
* ``typed``    a ``frachybrid.FrachybridError`` (or a ``TypeError`` raised by Python itself for an
               unsupported operator, never by frachybrid);
* ``other``    any other exception (a crash);
* ``garbage``  a call that returned but should not have: a round trip that changes the model, a wrong
               argument type silently accepted, non-finite output without a flag;
* ``slow``     calls that took more than 1 s (whatever their outcome; a timeout counts here too).

The goal is 0 ``other``, 0 ``garbage`` and 0 ``slow``.  One table is printed per family, then the
first few offending inputs of each kind.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import random
import signal
import time
import warnings
from collections import Counter, defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid.cli import main as cli_main


class _TimeoutError(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _TimeoutError


class Recorder:
    """Runs calls under a timeout and tallies their outcomes per family."""

    def __init__(self, timeout: float, show: int = 5) -> None:
        self.timeout = timeout
        self.show = show
        self.counts: dict[str, Counter[str]] = defaultdict(Counter)
        self.examples: dict[tuple[str, str], list[str]] = defaultdict(list)

    def _note(self, family: str, kind: str, what: str) -> None:
        self.counts[family][kind] += 1
        if len(self.examples[(family, kind)]) < self.show:
            self.examples[(family, kind)].append(what[:160])

    def run(
        self,
        family: str,
        what: str,
        call: Callable[[], Any],
        check: Callable[[Any], str],
        slow: float = 1.0,
        timeout: float | None = None,
    ) -> None:
        """``check(result)`` returns "ok", "parsed" or a garbage description; a call longer than
        ``slow`` seconds is listed as slow, one longer than ``timeout`` (default the recorder's) is
        stopped."""
        self.counts[family]["tried"] += 1
        signal.setitimer(signal.ITIMER_REAL, self.timeout if timeout is None else timeout)
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = call()
            verdict = check(result)
        except _TimeoutError:
            verdict = "timeout"
        except fh.FrachybridError:
            verdict = "typed"
        except TypeError as exc:
            # Python's own operator TypeError is expected; one raised inside frachybrid is not
            tb = exc.__traceback__
            while tb is not None and tb.tb_next is not None:
                tb = tb.tb_next
            inside = tb is not None and "frachybrid" in tb.tb_frame.f_code.co_filename
            verdict = f"other: TypeError: {exc}" if inside else "typed"
        except Exception as exc:
            verdict = f"other: {type(exc).__name__}: {exc}"
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        elapsed = time.perf_counter() - t0
        if elapsed > slow or verdict == "timeout":
            self._note(family, "slow", f"{elapsed:.2f} s: {what}")
        if verdict in ("ok", "parsed", "typed"):
            self.counts[family][verdict] += 1
        elif verdict == "timeout":
            self.counts[family]["other"] += 1
            self._note(family, "other", f"timeout: {what}")
        elif verdict.startswith("other"):
            self._note(family, "other", f"{verdict[:100]} <- {what}")
        else:
            self._note(family, "garbage", f"{verdict[:100]} <- {what}")

    def table(self) -> str:
        cols = ("tried", "parsed", "ok", "typed", "other", "garbage", "slow")
        lines = [f"{'family':<22}" + "".join(f"{c:>10}" for c in cols)]
        total: Counter[str] = Counter()
        for fam, c in self.counts.items():
            lines.append(f"{fam:<22}" + "".join(f"{c[k]:>10}" for k in cols))
            total.update(c)
        lines.append(f"{'total':<22}" + "".join(f"{total[k]:>10}" for k in cols))
        for (fam, kind), ex in sorted(self.examples.items()):
            if kind in ("other", "garbage", "slow"):
                lines.append(f"\n{fam} / {kind}:")
                lines += [f"  {e!r}" for e in ex]
        return "\n".join(lines)


# ----------------------------------------------------------------------------------- model strings
UNICODE = "éѕ字−–—²³½٣\u200b\u00a0\u2003😀ÅßΣ\x00\x07\t\n"
ASCII = "s0123456789.+-*/^()eE _ x"


def _number(rng: random.Random) -> str:
    kind = rng.randrange(8)
    if kind == 0:
        return str(rng.randrange(0, 1000))
    if kind == 1:
        return f"{rng.uniform(0, 10):.{rng.randrange(1, 8)}f}"
    if kind == 2:
        return f"{rng.uniform(1, 10):.3f}e{rng.randrange(-400, 400)}"
    if kind == 3:
        return "." + str(rng.randrange(1, 999))
    if kind == 4:
        return "1" * rng.randrange(1, 400)
    if kind == 5:
        return "0." + "0" * rng.randrange(1, 400) + "1"
    return f"{rng.uniform(0, 5):.{rng.randrange(1, 4)}f}"


def _expr(rng: random.Random, depth: int) -> str:
    if depth <= 0 or rng.random() < 0.3:
        c = rng.randrange(5)
        if c == 0:
            return _number(rng)
        if c == 1:
            return "s"
        if c == 2:
            return f"s^{rng.choice(['', '-', '(-'])}{_number(rng)}".replace("(-", "(-") + (
                ")" if rng.random() < 0.1 else ""
            )
        if c == 3:
            return f"exp(-{_number(rng)}*s)"
        return f"{_number(rng)}s"
    op = rng.choice(["+", "-", "*", "/", "^", " ", "**"])
    left, right = _expr(rng, depth - 1), _expr(rng, depth - 1)
    if op in ("^", "**"):
        return (
            f"({left}){op}{rng.choice(['2', '3', '-1', '0.5', '64', '65', '-2', str(rng.randrange(0, 80))])}"
        )
    if rng.random() < 0.4:
        return f"({left}){op}({right})"
    return f"{left}{op}{right}"


def _mutate(rng: random.Random, text: str) -> str:
    chars = list(text)
    for _ in range(rng.randrange(1, 4)):
        pos = rng.randrange(len(chars) + 1)
        action = rng.randrange(3)
        alphabet = UNICODE if rng.random() < 0.4 else ASCII
        if action == 0 or not chars:
            chars.insert(pos, rng.choice(alphabet))
        elif action == 1 and pos < len(chars):
            del chars[pos]
        elif pos < len(chars):
            chars[pos] = rng.choice(alphabet)
    return "".join(chars)


def _special(rng: random.Random) -> str:
    k = rng.randrange(7)
    n = rng.randrange(1, 1200)
    if k == 0:
        return rng.choice("+-") * n + rng.choice(["s", "1", "(s+1)"])
    if k == 1:
        return "exp(" * n + "-s" + ")" * n
    if k == 2:
        return "(" * n + "s" + ")" * n
    if k == 3:
        terms = rng.randrange(2, 8)
        body = "+".join(f"{rng.uniform(0.1, 2):.2f}*s^{rng.uniform(0, 1):.7f}" for _ in range(terms))
        return f"({body}+1)^{rng.randrange(2, 65)}"
    if k == 4:
        return "*".join(
            f"(s^{rng.uniform(0, 2):.6f}+{rng.uniform(0.1, 3):.3f})" for _ in range(rng.randrange(2, 40))
        )
    if k == 5:
        return "s^" + _number(rng) + "*s^" + _number(rng)
    return "".join(rng.choice(ASCII + UNICODE) for _ in range(rng.randrange(1, 60)))


def _model_check(g: Any) -> str:
    if not isinstance(g, fh.FractionalTransferFunction):
        return f"returned {type(g).__name__}"
    text = str(g)
    try:
        back = fh.tf(text)
    except fh.FrachybridError as exc:
        return f"printed form {text[:60]!r} does not parse: {str(exc).splitlines()[0][:60]}"
    if back != g:
        return f"round trip changed the model: {text[:60]!r}"
    return "parsed"


def fuzz_parser(rec: Recorder, n: int, rng: random.Random) -> None:
    for i in range(n):
        k = i % 4
        if k == 0:
            text = _expr(rng, rng.randrange(1, 6))
        elif k == 1:
            text = _mutate(rng, _expr(rng, rng.randrange(1, 5)))
        elif k == 2:
            text = _special(rng)
        else:
            text = _mutate(
                rng,
                rng.choice(
                    [
                        "4.39/(s+0.1746)",
                        "0.15 + 0.07/s^0.71",
                        "3e6/(s^2+1810*s+1e6)",
                        "exp(-0.5*s)/(s^0.5+1)",
                        "(s+1)^2/(s^1.5+2s+1)",
                    ]
                ),
            )
        rec.run("parser", repr(text), lambda text=text: fh.tf(text), _model_check)


# ----------------------------------------------------------------------------------- parameter slots
WRONG_TYPES: list[Any] = [
    None,
    "abc",
    "1.5",
    True,
    False,
    [1.0],
    (1.0, 2.0),
    np.array([1.0, 2.0]),
    {},
    complex(1, 1),
    object(),
    b"1",
    np.bool_(True),
]
BAD_NUMBERS: list[Any] = [math.nan, math.inf, -math.inf, 0, -1, 1e308, -1e308, 5e-324, 1e-300, 1e300, 3]
GOOD_NUMPY: list[Any] = [np.float32(0.5), np.int64(2), np.float64(0.7), np.array(0.6)]


def _sane(result: Any) -> str:
    """A returned object is sane when its numeric content is finite (or divergence is flagged)."""
    for attr in ("y", "u", "x"):
        arr = getattr(result, attr, None)
        flagged = getattr(result, "diverged", None) is not None
        if isinstance(arr, np.ndarray) and arr.size and not np.all(np.isfinite(arr[1:])) and not flagged:
            return f"non-finite {attr} without a divergence flag"
    if isinstance(result, fh.FractionalTransferFunction):
        return _model_check(result).replace("parsed", "ok")
    return "ok"


FACTORIES: dict[str, tuple[Callable[..., Any], tuple[Any, ...]]] = {
    "pid": (fh.pid, (0.1, 0.11, 0.223)),
    "fpi": (fh.fpi, (0.15, 0.07, 0.71)),
    "fpd": (fh.fpd, (1.0, 0.5, 0.6)),
    "npid": (fh.npid, (1.0, 2.0, 0.5, 10.0)),
    "fpid": (fh.fpid, (1.0, 2.0, 0.5, 0.8, 0.6)),
    "clegg": (fh.clegg, (1.0, 0.5)),
    "pi_ci": (fh.pi_ci, (1.0, 0.5, 0.5, 0.8)),
    "general_reset": (fh.paper.general_reset, (0.08, 2.7e-4, 1 / 3, 0.9)),
    "reset_pi_feedforward": (fh.paper.reset_pi_feedforward, (0.08, 2.7e-4, 1 / 3, 0.9)),
    "zheng_reset": (fh.paper.zheng_reset, (0.08, 2.7e-4, (-2.8e-4, -6.8e-7), 0.0014, 1e-3)),
    "general_periodic_reset": (fh.paper.general_periodic_reset, (0.08, 2.7e-4, 1 / 3, 1e-3)),
    "oustaloup": (fh.oustaloup, (0.5, 1e-3, 1e3, 5)),
    "FixedInstants": (fh.FixedInstants, (1e-3, 0.0)),
    "RandomSwitching": (fh.RandomSwitching, (8.0, 3.0, 7)),
    "Schedule": (fh.Schedule, ((1.0, 2.0), (1, 0))),
    "FractionalStateSpace": (fh.FractionalStateSpace, ([[-1.0]], [1.0], [1.0], 0.0, 0.5)),
    "ResetController": (fh.ResetController, (0.0, 1.0, 1.0, 0.5, 1.0)),
    "PhaseMargin": (fh.PhaseMargin, (80.0, 0.8)),
    "SensitivityBound": (fh.SensitivityBound, (6.0, 0.1)),
    "QuadraticStability": (fh.QuadraticStability, (0.0,)),
    "tf": (fh.tf, ("4.39/(s+0.1746)",)),
    "margins": (fh.margins, ("4.39/(s+0.1746)",)),
    "cialpha_df": (fh.cialpha_df, ([1.0], 0.5)),
    "Loop": (fh.Loop, ("1/(s+1)", fh.clegg(), 1.0, 0.0)),
    "ZeroCrossing": (fh.ZeroCrossing, ("rising",)),
    "ToValue": (fh.ToValue, (1.0, 1, 2.0)),
    "VariableValue": (fh.VariableValue, (1.0, 1, 2.0, 0.5)),
    "StateFeedbackValue": (fh.StateFeedbackValue, ((1.0, 2.0), 0.5)),
    "GainCrossover": (fh.GainCrossover, (0.8,)),
    "NoiseRejection": (fh.NoiseRejection, (-20.0, 10.0)),
    "FlatPhase": (fh.FlatPhase, (0.8,)),
    "SteadyStateError": (fh.SteadyStateError, (0.0,)),
    "bode": (fh.bode, ("1/(s^0.5+1)", [0.1, 1.0])),
    "nyquist": (fh.nyquist, ("1/(s^0.5+1)", [0.1, 1.0])),
    "margins(omega)": (fh.margins, ("1/(s^0.5+1)^3", np.geomspace(1e-3, 1e3, 500))),
    "stability": (fh.stability, (fh.tf("1/(s^0.5+1)"),)),
    "sensitivity": (fh.sensitivity, ("1/(s^0.5+1)",)),
    "approximate": (fh.approximate, ("1/(s^0.5+1)", 1e-3, 1e3, 5)),
    "approximation_error": (fh.approximation_error, ("s^0.5", fh.oustaloup(0.5), 1e-2, 1e2, 100)),
    "quadratic_stability": (
        fh.quadratic_stability,
        (["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.fpi(0.15, 0.07, 0.71)),
    ),
    "clegg_df": (fh.clegg_df, ([1.0, 2.0],)),
    "paper_cialpha_df": (fh.paper.paper_cialpha_df, ([1.0], 0.5)),
    "describing_function": (fh.describing_function, (fh.clegg(1.0, 0.5), [1.0], "closed_form", 1)),
    "harmonic_balance": (fh.harmonic_balance, (fh.clegg(1.0), "1/(s+1)")),
    "solve_fde": (fh.solve_fde, ([[-1.0]], 0.5, [1.0], 1.0, 1e-2)),
    "SwitchedPlant": (fh.SwitchedPlant, (["1/(s+1)", "2/(s+2)"], fh.Schedule((1.0,), (1,)))),
    "tune_switching": (
        lambda *a: (
            fh.tune_switching(*a, n_starts=2, phase_margin=80, crossover=0.8)
            if a[2] is None
            else fh.tune_switching(*a, n_starts=2)
        ),
        (["4.39/(s+0.1746)", "4.45/(s+0.445)"], "fpi", None, None, None, 0, 0),
    ),
}


#: Slots where an array-like is a legitimate value, and slots holding model strings.
ARRAY_SLOTS = (
    {("ResetController", i) for i in (0, 1, 2, 4)}
    | {("FractionalStateSpace", i) for i in (0, 1, 2, 4)}
    | {
        ("cialpha_df", 0),
        ("zheng_reset", 2),
        ("Schedule", 0),
        ("Schedule", 1),
        ("StateFeedbackValue", 0),
        ("bode", 1),
        ("nyquist", 1),
        ("margins(omega)", 1),
        ("clegg_df", 0),
        ("paper_cialpha_df", 0),
        ("describing_function", 1),
        ("quadratic_stability", 0),
        ("solve_fde", 0),
        ("solve_fde", 1),
        ("solve_fde", 2),
        ("SwitchedPlant", 0),
        ("tune_switching", 0),
    }
)
MODEL_SLOTS = {
    ("tf", 0),
    ("margins", 0),
    ("stability", 0),
    ("Loop", 0),
    ("Loop", 1),
    ("bode", 0),
    ("nyquist", 0),
    ("margins(omega)", 0),
    ("sensitivity", 0),
    ("approximate", 0),
    ("approximation_error", 0),
    ("quadratic_stability", 1),
    ("harmonic_balance", 1),
    ("tune_switching", 1),
}
#: Documented meanings of None (defaults): no feedforward, default grid, specs from shortcuts, ...
NONE_OK = {
    ("Loop", 3),
    ("bode", 1),
    ("nyquist", 1),
    ("margins(omega)", 1),
    ("tune_switching", 2),
    ("tune_switching", 3),
    ("tune_switching", 4),
}


def fuzz_factories(rec: Recorder) -> None:
    for name, (fn, args) in FACTORIES.items():
        rec.run("factories", f"{name}{args!r:.80}", lambda fn=fn, args=args: fn(*args), _sane)
        for slot in range(len(args)):
            for bad in WRONG_TYPES:
                if (name, slot) in ARRAY_SLOTS and isinstance(bad, (tuple, list, np.ndarray)):
                    continue  # a sequence where a sequence is expected
                if (name, slot) in MODEL_SLOTS and isinstance(bad, str):
                    continue  # any string is a model string (parsed or rejected)
                new = list(args)
                new[slot] = bad

                def check(result: Any, bad: Any = bad, name: str = name, slot: int = slot) -> str:
                    if (name, slot) in NONE_OK and bad is None:
                        return "ok"
                    return f"accepted wrong type {type(bad).__name__} in slot {slot}"

                rec.run(
                    "factories", f"{name} slot {slot} = {bad!r:.40}", lambda fn=fn, new=new: fn(*new), check
                )
            for bad in BAD_NUMBERS + GOOD_NUMPY:
                if isinstance(args[slot], (str, tuple, list)):
                    continue
                new = list(args)
                new[slot] = bad
                rec.run(
                    "factories", f"{name} slot {slot} = {bad!r:.40}", lambda fn=fn, new=new: fn(*new), _sane
                )


# ----------------------------------------------------------------------------------- time domain
MODELS = [
    "1/(s+1)",
    "1/(s^0.5+1)",
    "1/(s-1)",
    "1/(s^0.5-1)",
    "(s+1)/(s^1.5+2*s+1)",
    "1/s",
    "1/s^0.7",
    "3e6/(s^2+1810*s+1e6)",
    "1e-300/(s+1)",
    "1/(s^2+1)",
    "s/(s+1)",
    "2",
    "1/(1e-6*s+1)",
]
GRIDS: list[tuple[Any, Any]] = [
    (1.0, 0.01),
    (10.0, 0.001),
    (1e4, 1e-8),
    (1.0, 5e-324),
    (1.0, 1e-300),
    (np.int64(10), np.float32(0.01)),
    (1.0, 0.3),
    (0.0, 0.1),
    (-1.0, 0.1),
    (math.inf, 0.1),
    (math.nan, 0.1),
    (1.0, None),
    ("1", 0.1),
    (1.0, [0.1]),
    (1000.0, 0.01),
    (1.0, 2.0),
    (4000.0, 10.0),  # stiff steps (h |λ| >> 1) with a reset in almost every step
    (400 * 59358.42, 59358.42),  # located instants on the dwell's end (a former infinite loop)
]


def fuzz_time(rec: Recorder) -> None:
    for model in MODELS:
        for t_final, dt in GRIDS:
            what = f"({model!r}, {t_final!r}, {dt!r})"
            rec.run("step", what, lambda m=model, a=t_final, b=dt: fh.step(m, a, b), _sane)
            rec.run("impulse", what, lambda m=model, a=t_final, b=dt: fh.impulse(m, a, b), _sane)
            if dt is not None and not isinstance(dt, list):
                rec.run("lsim", what, lambda m=model, a=t_final, b=dt: _lsim(m, a, b), _sane)
            rec.run(
                "simulate",
                "clegg " + what,
                lambda m=model, a=t_final, b=dt: fh.simulate(fh.Loop(m, fh.clegg(1.0)), a, b),
                _sane,
            )
            for memory in ("keep", "reset-restart"):
                rec.run(
                    "simulate",
                    f"clegg^0.7 {memory} " + what,
                    lambda m=model, a=t_final, b=dt, mem=memory: fh.simulate(
                        fh.Loop(m, fh.clegg(1.0, 0.7)), a, b, memory=mem
                    ),
                    _sane,
                )
            rec.run(
                "simulate",
                "pid " + what,
                lambda m=model, a=t_final, b=dt: fh.simulate(fh.Loop(m, fh.pid(0.5, 0.5)), a, b),
                _sane,
            )
    loop = fh.Loop("1/(s+1)", fh.clegg())
    for bad in WRONG_TYPES + BAD_NUMBERS:
        for kw in ("method", "memory", "min_dwell", "max_events"):

            def check(r: Any, kw: str = kw, bad: Any = bad) -> str:
                numeric = (
                    kw in ("min_dwell", "max_events")
                    and isinstance(bad, (int, float))
                    and not isinstance(bad, bool)
                )
                # memory=None is the documented default (the policy chosen per loop)
                valid = numeric or (kw == "memory" and bad is None)
                return _sane(r) if valid else f"accepted {kw}={bad!r:.30}"

            rec.run(
                "simulate",
                f"{kw}={bad!r:.40}",
                lambda kw=kw, bad=bad: fh.simulate(loop, 1.0, 0.01, **{kw: bad}),
                check,
            )


def _lsim(model: str, t_final: Any, dt: Any) -> Any:
    """lsim on the grid when one can be built, else on the raw (bad) values as the time array."""
    try:
        n = int(min(1e5, float(t_final) / float(dt))) + 1
        t: Any = np.arange(n) * float(dt) if n >= 2 else [t_final, dt]
    except (TypeError, ValueError, OverflowError, ZeroDivisionError):
        t = [t_final, dt]
    return fh.lsim(model, np.ones(np.shape(t)), t)


# ----------------------------------------------------------------------------------- CLI
def fuzz_cli(rec: Recorder, rng: random.Random, n: int) -> None:
    import tempfile

    tmp = tempfile.mkdtemp()
    afile = f"{tmp}/file"
    open(afile, "w").close()
    argvs: list[list[str]] = [
        ["tf", "1/(s+1)", "--bode", "--out", afile],
        ["tf", "1/(s+1)", "--bode", "--out", "/proc/x"],
        ["tf", "é/(s+1)"],
        ["tf", "-" * 990 + "s"],
        ["tf", "--", "-" * 990 + "s"],
        ["tf", "1/(s+1)", "--step", "--t-final", "nan"],
        ["tf", "1/(s+1)", "--step", "--t-final", "-1"],
        ["reproduce", "--only", "nope"],
        ["reproduce", "--format", "pdf"],
        ["bogus"],
        [],
        ["tf"],
        ["tf", "(s+1)^99"],
    ]
    for _ in range(n):
        argvs.append(
            [
                "tf",
                _mutate(rng, _expr(rng, 3)),
                *rng.sample(["--margins", "--step", "--bode"], rng.randrange(0, 2)),
                "--out",
                tmp,
            ]
        )

    def run(argv: list[str]) -> int:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
            code = cli_main(argv)
        lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
        if code not in (0, 1, 2) or (code != 0 and len(lines) != 1) or "Traceback" in err.getvalue():
            raise RuntimeError(f"exit {code}, stderr {err.getvalue()[:120]!r}")
        return code

    for argv in argvs:
        rec.run("cli", " ".join(argv)[:120], lambda argv=argv: run(argv), lambda code: "ok")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--parser", type=int, default=100_000, help="number of model strings (default 1e5)")
    p.add_argument("--cli", type=int, default=300, help="random CLI calls")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timeout", type=float, default=10.0, help="per-call timeout in seconds")
    p.add_argument("--scenarios", type=int, default=2400, help="mutated scenario files (default 2400)")
    p.add_argument("--cli-json", type=int, default=200, help="mutated scenarios through simulate --json")
    p.add_argument("--numeric", type=int, default=300, help="numeric stress probes")
    p.add_argument("--kills", type=int, default=6, help="sweeps killed with SIGKILL and resumed")
    p.add_argument("--quick", action="store_true", help="2,000 model strings, 50 CLI calls, 150 scenarios")
    p.add_argument("--show", type=int, default=5, help="offending inputs listed per family and kind")
    args = p.parse_args()
    if args.quick:
        args.parser, args.cli = 2000, 50
        args.scenarios, args.cli_json, args.numeric, args.kills = 150, 10, 100, 1
    signal.signal(signal.SIGALRM, _alarm)
    rng = random.Random(args.seed)
    rec = Recorder(args.timeout, args.show)
    t0 = time.perf_counter()
    fh.step("1/(s^0.5+1)", 1.0, 0.01)  # compile the kernels outside the timed calls
    fh.simulate(fh.Loop("1/(s^0.5+1)", fh.clegg(1.0, 0.5)), 1.0, 0.01)
    import control  # noqa: F401 - its first import (about 1 s, import_time.py's business) is not a slow input

    fuzz_parser(rec, args.parser, rng)
    fuzz_factories(rec)
    fuzz_time(rec)
    fuzz_cli(rec, rng, args.cli)
    from fuzz_scenarios import run_all

    run_all(rec, rng, args.scenarios, args.cli_json, args.numeric, args.kills)
    print(rec.table())
    print(f"\nseed {args.seed}, per-call timeout {args.timeout:g} s, total {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
