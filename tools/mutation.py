"""Mutation testing of the numerical core with mutmut (not run in CI).

    pip install -e ".[dev]" mutmut && python tools/mutation.py [--modules GLOB ...] [--children 2]

mutmut (configured under ``[tool.mutmut]`` in ``pyproject.toml``) copies the package to
``mutants/``, applies one mutation at a time (operators, constants, comparisons, arguments) and
runs the tests that reach the mutated function; a mutant that no test fails "survives".  Lines
that only build error messages are not mutated (``do_not_mutate_patterns``): a changed message
changes no number a user sees.  The run resumes where it stopped (mutmut keeps its state in
``mutants/``); ``--fresh`` starts over.

At the end a table gives, per module, the mutants tried, killed, survived, timed out and the
surviving rate, then lists the survivors (``mutmut show NAME`` prints the diff of one).
On the 2-core machine the whole core takes under an hour.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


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
        m = re.match(r"\s*([\w.]+__mutmut_\d+):\s*(.+)$", line)
        if m:
            status[m.group(1)] = m.group(2).strip()
    return status


def _module(name: str) -> str:
    # frachybrid.models.controllers.x_fpi__mutmut_3 -> frachybrid.models.controllers
    parts = name.split(".")
    return ".".join(p for p in parts[:-1] if not p.startswith("x") or p == parts[0]) or parts[0]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--children", type=int, default=2, help="parallel test processes")
    p.add_argument("--fresh", action="store_true", help="delete mutants/ and start over")
    p.add_argument("--report-only", action="store_true", help="only print the table of the last run")
    args = p.parse_args()
    if args.fresh:
        shutil.rmtree(ROOT / "mutants", ignore_errors=True)
    t0 = time.perf_counter()
    if not args.report_only:
        subprocess.run(
            [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.children)],
            cwd=ROOT,
            check=False,
            stdout=subprocess.DEVNULL,
        )
    status = _results()
    table: dict[str, Counter[str]] = defaultdict(Counter)
    survivors: dict[str, list[str]] = defaultdict(list)
    for name, st in status.items():
        mod = _module(name)
        table[mod]["tried"] += 1
        key = {"killed": "killed", "survived": "survived", "timeout": "timeout"}.get(st, "other")
        table[mod][key] += 1
        if st == "survived":
            survivors[mod].append(name)
    print(
        f"{'module':<42}{'tried':>7}{'killed':>8}{'survived':>10}{'timeout':>9}{'other':>7}{'surviving':>11}"
    )
    total: Counter[str] = Counter()
    for mod in sorted(table):
        c = table[mod]
        total.update(c)
        rate = c["survived"] / c["tried"] if c["tried"] else 0.0
        print(
            f"{mod:<42}{c['tried']:>7}{c['killed']:>8}{c['survived']:>10}{c['timeout']:>9}{c['other']:>7}{rate:>10.1%}"
        )
    rate = total["survived"] / total["tried"] if total["tried"] else 0.0
    print(
        f"{'total':<42}{total['tried']:>7}{total['killed']:>8}{total['survived']:>10}{total['timeout']:>9}"
        f"{total['other']:>7}{rate:>10.1%}"
    )
    print(f"\nelapsed {time.perf_counter() - t0:.0f} s; survivors (mutmut show NAME for the diff):")
    for mod in sorted(survivors):
        print(f"  {mod}: " + ", ".join(n.split(".")[-1] for n in survivors[mod]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
