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

``--recheck`` runs again only the last run's non-equivalent survivors with the current tests and
merges their new verdicts into the last run's (kept in ``mutants/verdicts.json``): after a test is
added, minutes instead of a whole run.  (Changing ``[tool.mutmut]``'s test selection makes mutmut
forget every verdict; the merged file keeps them.)  It refuses when a mutated source file changed
after that run: mutmut then makes that file's mutants again, from coverage measured on the mutated
tree, and their names no longer match the last run's; run ``--fresh`` for its module instead.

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
import json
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
VERDICTS = ROOT / "mutants" / "verdicts.json"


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


def merge(previous: dict[str, str], fresh: dict[str, str], names: list[str]) -> dict[str, str]:
    """The last run's verdicts with those of ``names`` from ``fresh`` (a name the re-run did not
    reach keeps its old verdict)."""
    out = dict(previous)
    out.update({n: fresh[n] for n in names if fresh.get(n, "not checked") != "not checked"})
    return out


def _changed_sources() -> list[str]:
    """Package files modified after the last run's verdicts were written."""
    if not VERDICTS.exists():
        return []
    stamp = VERDICTS.stat().st_mtime
    src = ROOT / "src"
    return sorted(str(p.relative_to(src)) for p in src.rglob("*.py") if p.stat().st_mtime > stamp)


def _verdicts() -> dict[str, str]:
    """The merged verdicts of the last run (``--recheck`` updates them), else mutmut's own."""
    if VERDICTS.exists():
        return dict(json.loads(VERDICTS.read_text(encoding="utf-8")))
    return _results()


def _mutmut_run(children: int, names: list[str]) -> bool:
    """``mutmut run`` of ``names`` (patterns; all mutants when empty); True when it failed."""
    run = subprocess.run(
        [sys.executable, "-m", "mutmut", "run", "--max-children", str(children), *names],
        cwd=ROOT,
        check=False,
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:  # e.g. a selected test failing in the unmutated stats run
        tail = (run.stdout + run.stderr).strip().splitlines()[-30:]
        print(f"mutmut run failed (exit {run.returncode}); its last lines:\n" + "\n".join(tail))
        return True
    return False


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--modules", nargs="+", metavar="GLOB", help="module patterns, e.g. 'frachybrid.frequency.*'"
    )
    p.add_argument("--children", type=int, default=2, help="parallel test processes")
    p.add_argument("--fresh", action="store_true", help="delete mutants/ and start over")
    p.add_argument("--report-only", action="store_true", help="only print the table of the last run")
    p.add_argument("--max-rate", type=float, default=0.05, help="allowed non-equivalent surviving share")
    p.add_argument("--recheck", action="store_true", help="run the last run's survivors again and merge")
    args = p.parse_args(argv)
    if args.fresh:
        shutil.rmtree(ROOT / "mutants", ignore_errors=True)
    patterns = mutant_patterns(args.modules) if args.modules else []
    equivalent = equivalent_survivors()
    t0 = time.perf_counter()
    if args.recheck:
        changed = _changed_sources()
        if changed:
            print(
                "--recheck: changed since the last run (run --fresh for their modules): " + ", ".join(changed)
            )
            return 2
        previous = _verdicts()
        names = [n for n, st in previous.items() if st == "survived" and n not in equivalent]
        names = [n for n in names if not patterns or any(fnmatch.fnmatch(n, pt) for pt in patterns)]
        if not names:
            print("nothing to recheck: the last run left no non-equivalent survivors here")
            return 0
        if _mutmut_run(args.children, names):
            return 2
        status = merge(previous, _results(), names)
    elif args.report_only:  # mutmut's verdicts, the merged ones where mutmut has none
        kept = _verdicts() if VERDICTS.exists() else {}
        status = {n: kept.get(n, st) if st == "not checked" else st for n, st in _results().items()}
    else:
        if _mutmut_run(args.children, patterns):
            return 2
        status = _results()
    VERDICTS.parent.mkdir(exist_ok=True)
    VERDICTS.write_text(json.dumps(status, indent=0, sort_keys=True), encoding="utf-8")
    if patterns:
        status = {n: s for n, s in status.items() if any(fnmatch.fnmatch(n, pt) for pt in patterns)}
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
