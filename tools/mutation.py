"""Mutation testing of the numerical core with mutmut (not run in CI).

    pip install -e ".[dev]" mutmut
    python tools/mutation.py --modules "frachybrid.frequency.*" "frachybrid.metrics" [--children 2]

The files mutated and the tests run are ``[tool.mutmut]``'s ``only_mutate`` and
``pytest_add_cli_args_test_selection``: the floors of issue 26 and the tests that exercise them
directly (a few minutes for a module; the end-to-end suites would cost 15-20 s per mutant).

mutmut (configured under ``[tool.mutmut]`` in ``pyproject.toml``) copies the package to
``mutants/``, applies one mutation at a time (operators, constants, comparisons, arguments) and
runs the tests that reach the mutated function; a mutant that no test fails "survives".  Lines
that only build error messages are not mutated (``do_not_mutate_patterns``): a changed message
changes no number a user sees.  The run resumes where it stopped (mutmut keeps its state in
``mutants/``); ``--fresh`` starts over.

``--modules`` takes module patterns (``frachybrid.frequency.*``, ``frachybrid.metrics``; fnmatch,
``*`` spans dots): only their mutants are run and tabulated.  Survivors that are *equivalent*
mutants (no input can tell them from the original) are listed with the reason in
``tools/mutation_survivors.toml``; the table counts them apart, and the run fails (exit 1) when the
non-equivalent survivors of a module exceed ``--max-rate`` (default 5 %) of its mutants.

At the end a table gives, per module, the mutants tried, killed, survived (of which equivalent),
timed out and the non-equivalent surviving rate, then lists the non-equivalent survivors
(``mutmut show NAME`` prints the diff of one).
"""

from __future__ import annotations

import argparse
import fnmatch
import re
import shutil
import subprocess
import sys
import time
import tomllib
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SURVIVORS = Path(__file__).resolve().parent / "mutation_survivors.toml"


def _results() -> dict[str, str]:
    out = subprocess.run(
        [sys.executable, "-m", "mutmut", "results", "--all", "true"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    ).stdout
    status: dict[str, str] = {}
    for line in out.splitlines():
        m = re.match(r"\s*([\w.ǁ]+__mutmut_\d+):\s*(.+)$", line)
        if m:
            status[m.group(1)] = m.group(2).strip()
    return status


def module_of(name: str) -> str:
    """``frachybrid.models.controllers.x_fpi__mutmut_3`` -> ``frachybrid.models.controllers``."""
    parts = name.split(".")
    return ".".join(p for p in parts[:-1] if not p.startswith(("x_", "xǁ"))) or parts[0]


def mutant_patterns(modules: list[str]) -> list[str]:
    """mutmut's name filters for module patterns: every mutant of each matching module."""
    return [m if m.endswith("*") else f"{m}.*" for m in modules]


def equivalent_survivors(path: Path = SURVIVORS) -> dict[str, str]:
    """The survivors that are equivalent mutants, each with the reason (``tools/mutation_survivors.toml``)."""
    if not path.exists():
        return {}
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    return {name: str(entry["reason"]) for name, entry in data.get("equivalent", {}).items()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--modules", nargs="+", metavar="GLOB", help="module patterns, e.g. 'frachybrid.frequency.*'"
    )
    p.add_argument("--children", type=int, default=2, help="parallel test processes")
    p.add_argument("--fresh", action="store_true", help="delete mutants/ and start over")
    p.add_argument("--report-only", action="store_true", help="only print the table of the last run")
    p.add_argument("--max-rate", type=float, default=0.05, help="allowed non-equivalent surviving share")
    args = p.parse_args(argv)
    if args.fresh:
        shutil.rmtree(ROOT / "mutants", ignore_errors=True)
    patterns = mutant_patterns(args.modules) if args.modules else []
    t0 = time.perf_counter()
    if not args.report_only:
        run = subprocess.run(
            [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.children), *patterns],
            cwd=ROOT,
            check=False,
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:  # e.g. a selected test failing in the unmutated stats run
            tail = (run.stdout + run.stderr).strip().splitlines()[-30:]
            print(f"mutmut run failed (exit {run.returncode}); its last lines:\n" + "\n".join(tail))
            return 2
    status = _results()
    if patterns:
        status = {n: s for n, s in status.items() if any(fnmatch.fnmatch(n, pt) for pt in patterns)}
    equivalent = equivalent_survivors()
    table: dict[str, Counter[str]] = defaultdict(Counter)
    survivors: dict[str, list[str]] = defaultdict(list)
    for name, st in status.items():
        mod = module_of(name)
        table[mod]["tried"] += 1
        key = {"killed": "killed", "survived": "survived", "timeout": "timeout"}.get(st, "other")
        table[mod][key] += 1
        if st == "survived":
            if name in equivalent:
                table[mod]["equivalent"] += 1
            else:
                survivors[mod].append(name)
    head = f"{'module':<40}{'tried':>7}{'killed':>8}{'survived':>10}{'equiv':>7}{'timeout':>9}{'other':>7}"
    print(head + f"{'non-eq':>9}")
    total: Counter[str] = Counter()
    failing = []
    for mod in sorted(table):
        c = table[mod]
        total.update(c)
        rate = (c["survived"] - c["equivalent"]) / c["tried"] if c["tried"] else 0.0
        if rate > args.max_rate:
            failing.append(mod)
        print(
            f"{mod:<40}{c['tried']:>7}{c['killed']:>8}{c['survived']:>10}{c['equivalent']:>7}{c['timeout']:>9}"
            f"{c['other']:>7}{rate:>8.1%}"
        )
    rate = (total["survived"] - total["equivalent"]) / total["tried"] if total["tried"] else 0.0
    print(
        f"{'total':<40}{total['tried']:>7}{total['killed']:>8}{total['survived']:>10}{total['equivalent']:>7}"
        f"{total['timeout']:>9}{total['other']:>7}{rate:>8.1%}"
    )
    print(
        f"\nelapsed {time.perf_counter() - t0:.0f} s; "
        "non-equivalent survivors (mutmut show NAME for the diff):"
    )
    for mod in sorted(survivors):
        print(f"  {mod}: " + ", ".join(n.split(".")[-1] for n in survivors[mod]))
    if failing:
        print(f"\nabove {args.max_rate:.0%} non-equivalent survivors: {', '.join(failing)}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
