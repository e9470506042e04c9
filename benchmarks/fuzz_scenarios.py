"""The fuzz strategies of issue 27's campaign, run by ``benchmarks/fuzz.py`` (``--scenarios N`` ...):

* **mutated scenarios**: the 13 shipped scenarios with one or two leaves replaced by hostile values
  (extremes, wrong types, subnormals, ragged arrays, deep nesting, text that closes comments),
  taken through load, round trip, build, analyze, simulate (at most 2,000 steps) and discrete;
* **the CLI**: mutated scenarios through ``frachybrid simulate --json`` in a subprocess (exit code
  0/1/2, a JSON document on stdout or one line on stderr, never a traceback);
* **hostile names**: every text field that reaches the generated C, with ``*/``, ``\\n#``, ``"``,
  ``\\\\`` and non-ASCII, exported, compiled with ``cc`` and run (a marker file the injected code
  would create must not appear);
* **numeric stress**: controller factories with extreme parameters times the micro-actuator plant,
  through margins, bode, closed-loop stability and discretisation at extreme sampling periods;
* **killed sweeps**: a sweep streamed to disk is killed with SIGKILL at random moments and run
  again; it must finish with the uninterrupted result and leave no worker behind.
"""

from __future__ import annotations

import contextlib
import copy
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

import frachybrid as fh
from frachybrid import scenario

HOSTILE_NUMBERS: list[Any] = [
    0, -1, 0.0, -0.0, 1e-300, 5e-324, 1e-12, 1e308, -1e308, 1e200, 2**64, -(2**63), 2.5, 1e-5, 1e-7,
    1e-10, 3000, 10**6,
]  # fmt: skip
HOSTILE_TEXT = ["", "$\\frac{$", "*/\n#include <x>", 'a"b\\c', "é字😀", "../../etc/x", "\x00", "s" * 2000]
HOSTILE_SHAPES: list[Any] = [[], [[]], [[1.0, 2.0], [3.0]], [1.0] * 1000, {"a": 1}, True, None, "nan"]


def _leaves(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _leaves(v, (*path, k))] or [path]
    if isinstance(node, list) and node:
        return [p for i, v in enumerate(node) for p in _leaves(v, (*path, i))]
    return [path]


def _set(node: Any, path: tuple[Any, ...], value: Any) -> None:
    for k in path[:-1]:
        node = node[k]
    if path:
        node[path[-1]] = value


def mutated_scenarios(rng: random.Random, n: int) -> list[tuple[str, str]]:
    """``n`` (label, JSON text) pairs: shipped scenarios with one or two leaves made hostile."""
    base = {name: json.loads(json.dumps(scenario.load(name).model_dump(mode="json", exclude_none=True)))
            for name in scenario.shipped()}  # fmt: skip
    out = []
    for i in range(n):
        name = rng.choice(sorted(base))
        data = copy.deepcopy(base[name])
        for _ in range(rng.choice((1, 1, 2))):
            path = rng.choice(_leaves(data))
            kind = rng.random()
            if kind < 0.55:
                value: Any = rng.choice(HOSTILE_NUMBERS)
            elif kind < 0.7:
                value = rng.choice(HOSTILE_TEXT)
            elif kind < 0.85:
                value = rng.choice(HOSTILE_SHAPES)
            elif kind < 0.9:
                value = f"__DEEP_{rng.choice((40, 3000))}__"  # spliced in as text (json cannot nest it)
            else:
                value = rng.choice(HOSTILE_NUMBERS) * rng.choice((1, -1))
            _set(data, path, value)
        text = json.dumps(data, allow_nan=True)
        for depth in (40, 3000):
            text = text.replace(f'"__DEEP_{depth}__"', "[" * depth + "1.0" + "]" * depth)
        out.append((f"{name}#{i}", text))
    return out


def _capped(s: Any) -> Any:
    """The scenario with at most 2,000 simulation steps (the budget of a fuzz call)."""
    if s.simulation is None:
        return s
    sim = s.simulation
    t_final = min(sim.t_final, 2000 * sim.dt)
    return s.model_copy(update={"simulation": sim.model_copy(update={"t_final": t_final})})


def _baselines() -> dict[str, dict[str, float]]:
    """Seconds of analyze and of the capped simulate for each shipped scenario as it is: a mutated
    one is slow only beyond three times its original (and 1 s)."""
    from frachybrid.scenario import run

    out: dict[str, dict[str, float]] = {}
    for name in scenario.shipped():
        s = scenario.load(name)
        t0 = time.perf_counter()
        run.analyze(s)
        t1 = time.perf_counter()
        if s.simulation is not None:
            run.simulate(_capped(s))
        out[name] = {"analyze": t1 - t0, "simulate": time.perf_counter() - t1}
    return out


def fuzz_scenarios(rec: Any, rng: random.Random, n: int) -> None:
    """Mutated scenarios through load, round trip, build, analyze, simulate and discrete."""
    import warnings

    from frachybrid.scenario import build, files, run

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = _baselines()
    for label, text in mutated_scenarios(rng, n):
        limits = {k: max(1.0, 3.0 * v) for k, v in base[label.split("#")[0]].items()}
        state: dict[str, Any] = {}

        def load(text: str = text, state: dict[str, Any] = state) -> Any:
            state["s"] = files.parse(files._read(text, True, "fuzz.json"), "fuzz.json")
            return state["s"]

        rec.run("scenario-load", label, load, lambda s: "ok")
        s = state.get("s")
        if s is None:
            continue

        def round_trip(s: Any = s) -> str:
            back = files.parse(files._read(scenario.dump(s), False, "again.toml"), "again.toml")
            return "ok" if back == s else "round trip changed the scenario"

        rec.run("scenario-roundtrip", label, round_trip, lambda v: v)
        rec.run(
            "scenario-build", label, lambda s=s: build.build_loop(s) if s.simulation else None, lambda v: "ok"
        )
        rec.run("scenario-analyze", label, lambda s=s: run.analyze(s), lambda v: "ok", limits["analyze"])
        if s.simulation is not None:
            sim = lambda s=s: run.simulate(_capped(s))[0]  # noqa: E731
            rec.run("scenario-simulate", label, sim, _finite_or_flagged, limits["simulate"])
        if s.discrete is not None:
            rec.run("scenario-discrete", label, lambda s=s: build.build_discrete(s), lambda v: "ok")


def _finite_or_flagged(r: Any) -> str:
    flagged = r.diverged is not None or (r.growth is not None and r.growth.flagged)
    if not np.all(np.isfinite(r.y[1:])) and not flagged:
        return "non-finite output without a divergence flag"
    return "ok"


def fuzz_cli_json(rec: Any, rng: random.Random, n: int) -> None:
    """Mutated scenarios through ``frachybrid simulate --json`` in a subprocess."""
    tmp = Path(tempfile.mkdtemp())
    try:
        for label, text in mutated_scenarios(rng, n):
            path = tmp / "case.json"
            path.write_text(text)

            def call(path: Path = path) -> subprocess.CompletedProcess[str]:
                return subprocess.run(
                    [sys.executable, "-m", "frachybrid", "simulate", str(path), "--json"],
                    capture_output=True, text=True, timeout=120, check=False,
                )  # fmt: skip

            rec.run("cli-simulate-json", label, call, _cli_verdict, slow=30.0, timeout=150.0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _cli_verdict(p: subprocess.CompletedProcess[str]) -> str:
    if "Traceback" in p.stderr or "internal error" in p.stderr:
        return f"other: {p.stderr.strip().splitlines()[-1][:120]}"
    if p.returncode in (0, 1):
        try:
            json.loads(p.stdout)
        except ValueError:
            return f"exit {p.returncode} without a JSON document"
        return "ok"
    if p.returncode == 2:
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        return "typed" if len(lines) == 1 else f"exit 2 with {len(lines)} lines on stderr"
    return f"exit {p.returncode}"


INJECTION = '*/\nstatic void __attribute__((constructor)) f(void){system("touch MARK");}\n/*'
NAMES = [INJECTION, "a*/b", "x\n#define y", 'q"uote', "back\\slash", "é字", "main", "_", "int", "ok_name"]


def fuzz_hostile_names(rec: Any) -> None:
    """Every field that reaches codegen, hostile; exported, compiled with cc and run."""
    cc = shutil.which("cc")
    from frachybrid.discrete.codegen import generate

    controllers = {
        "reset_pi": lambda name: fh.reset_pi(0.08, 2.7e-4, name=name),
        "general": lambda name: fh.paper.general_reset(0.08, 2.7e-4, 1 / 3, 1.0),
        "fpi": lambda name: fh.fpi(0.15, 0.07, 0.71),
    }
    for kind, make in controllers.items():
        for name in NAMES:
            for as_name in (True, False):  # the C identifier, or the controller's own name

                def call(
                    kind: str = kind, make: Any = make, name: str = name, as_name: bool = as_name
                ) -> str:
                    ctrl = fh.discretize(make(name), 1e-5, "tustin-cfe")
                    with tempfile.TemporaryDirectory() as d:
                        files_ = generate(ctrl, name if as_name else "ctrl", directory=d)
                        if cc is None:
                            return "ok"
                        sources = [str(Path(d) / f) for f in files_ if f.endswith(".c")]
                        exe = str(Path(d) / "a.out")
                        subprocess.run([cc, "-std=c99", "-o", exe, *sources, "-lm"], cwd=d, check=True,
                                       capture_output=True, timeout=60)  # fmt: skip
                        subprocess.run([exe], cwd=d, capture_output=True, timeout=30, check=False)
                        if (Path(d) / "MARK").exists():
                            return "the injected code ran"
                    return "ok"

                rec.run(
                    "codegen-names",
                    f"{kind} {'name' if as_name else 'label'}={name[:40]!r}",
                    call,
                    lambda v: v,
                )


EXTREMES = [0.0, 1e-320, 1e-300, 1e-12, 1.0, 1e12, 1e30, 1e300, 2.0**64]
ORDERS = [1e-12, 1e-4, 0.5, 1.0, 1.5, 2.0]
PERIODS = [1e-300, 1e-15, 1e-5, 1.0, 1e12, 1e308]


FAMILIES = {
    "fpi": (fh.fpi, "EEO"),
    "fpid": (fh.fpid, "EEEOO"),
    "npid": (fh.npid, "EEEE"),
    "pid": (fh.pid, "EEE"),
}


def fuzz_numeric(rec: Any, rng: random.Random, n: int) -> None:
    """Factories with extreme parameters times the micro-actuator plant, through the analyses."""
    G = fh.tf("3e6/(s^2+1810*s+1e6)")
    for _ in range(n):
        fam = rng.choice(sorted(FAMILIES))
        make, slots = FAMILIES[fam]
        args = [rng.choice(EXTREMES if c == "E" else ORDERS) for c in slots]
        op = rng.choice(("margins", "bode", "is_stable", "closed_loop_stability", "discretize"))
        Ts, method = rng.choice(PERIODS), rng.choice(("tustin-cfe", "oustaloup-tustin"))
        label = f"{op}: fh.{fam}{tuple(args)}" + (f", Ts={Ts:g}, {method}" if op == "discretize" else " * G")

        def call(
            make: Any = make, args: Any = args, op: str = op, Ts: float = Ts, method: str = method
        ) -> Any:
            K = make(*args)
            if op == "discretize":
                return fh.discretize(K, Ts, method)
            L = K * G
            return {"margins": fh.margins, "bode": fh.bode, "closed_loop_stability": fh.closed_loop_stability,
                    "is_stable": lambda L: L.is_stable()}[op](L)  # fmt: skip

        rec.run(f"numeric-{op}", label, call, lambda v: "ok")


SWEEP_SCRIPT = """
import sys, frachybrid as fh
fh.sweep("servo-fpi", grid={"controller.lam": [0.55 + 0.05 * k for k in range(8)]}, evaluate="metrics",
         executor=sys.argv[2], workers=2, chunk_size=1, out=sys.argv[1], progress=False)
"""


def fuzz_killed_sweeps(rec: Any, rng: random.Random, n: int) -> None:
    """A streamed sweep killed with SIGKILL at random moments, then run to the end."""
    import psutil

    grid = {"controller.lam": [0.55 + 0.05 * k for k in range(8)]}
    reference = fh.sweep("servo-fpi", grid=grid, evaluate="metrics", executor="serial", progress=False).data
    for i in range(n):
        executor = rng.choice(("serial", "processes"))

        def call(executor: str = executor) -> str:
            out = Path(tempfile.mkdtemp())
            try:
                for _ in range(rng.randint(1, 3)):
                    proc = subprocess.Popen([sys.executable, "-c", SWEEP_SCRIPT, str(out), executor],
                                            start_new_session=True)  # fmt: skip
                    time.sleep(rng.uniform(1.0, 6.0))
                    kids = psutil.Process(proc.pid).children(recursive=True) if proc.poll() is None else []
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(proc.pid, signal.SIGKILL)
                    proc.wait(timeout=30)
                    _, alive = psutil.wait_procs(kids, timeout=15)
                    if alive:
                        os.killpg(proc.pid, signal.SIGKILL)
                        return f"{len(alive)} orphaned workers"
                import warnings

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    done = fh.sweep("servo-fpi", grid=grid, evaluate="metrics", executor="serial", out=out,
                                    chunk_size=1, progress=False).data  # fmt: skip
                return "ok" if done.identical(reference) else "the resumed sweep differs"
            finally:
                shutil.rmtree(out, ignore_errors=True)

        rec.run("sweep-kill-9", f"{executor} #{i}", call, lambda v: v, slow=120.0, timeout=600.0)


def run_all(rec: Any, rng: random.Random, scenarios: int, cli: int, numeric: int, kills: int) -> None:
    """Every strategy of this module (the sizes are counts of cases)."""
    fuzz_scenarios(rec, rng, scenarios)
    fuzz_numeric(rec, rng, numeric)
    fuzz_hostile_names(rec)
    if cli:
        fuzz_cli_json(rec, rng, cli)
    if kills:
        fuzz_killed_sweeps(rec, rng, kills)
