"""Benchmark: import time and first-call compilation cost.

Run: ``python benchmarks/import_time.py``. Each figure comes from a fresh child interpreter:

1. ``import numpy`` and ``import frachybrid`` (median of 7 children, interleaved so that both see
   the same machine load), their ratio (issue 32's goal: at most 2), and which heavy modules the
   import pulls in (none of scipy.optimize, scipy.stats, matplotlib, numba, dask should be); then
   the first use of the whole public API (``frachybrid.__all__`` read once, which imports every
   module the names live in), again against ``import numpy``;
2. the first ``fh.step``, the first ``memory="keep"`` simulation and then the first run through the
   compiled event path (:mod:`frachybrid.hybrid.compiled_events`) with an empty numba cache
   (``NUMBA_CACHE_DIR`` set to a new temporary directory) and then with that cache warm.
   An editable install caches next to the sources instead, so the cold figure is the one a user
   sees once after installing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

import numpy as np

IMPORT = """
import time, sys
t0 = time.perf_counter()
import {mod}
{extra}
print(time.perf_counter() - t0)
heavy = [m for m in ("scipy.optimize", "scipy.stats", "matplotlib", "numba", "dask", "pandas", "pyfftw") if m in sys.modules]
print(",".join(heavy) or "-")
"""

FIRST = """
import time
import frachybrid as fh
t0 = time.perf_counter()
fh.step("1/(s^0.5+1)", 1.0, 1e-3)
t1 = time.perf_counter()
fh.simulate(fh.Loop("1/(s^0.5+1)", fh.clegg(1.0, 0.7)), 5.0, 1e-3, memory="keep")
t2 = time.perf_counter()
C = fh.ResetController(-1.0, 1.0, 1.0, 0.0, 0.7, fh.FixedInstants(0.01), fh.ToZero())
r = fh.simulate(fh.Loop("0", C, reference=1.0), 1.0, 1e-3)
t3 = time.perf_counter()
assert r.settings["compiled_instants"] > 0
print(t1 - t0, t2 - t1, t3 - t2)
"""


def child(code: str, env: dict[str, str] | None = None) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return out.stdout.split()


def main() -> None:
    cases = {
        "import numpy": IMPORT.format(mod="numpy", extra=""),
        "import frachybrid": IMPORT.format(mod="frachybrid", extra=""),
        "import frachybrid + every public name": IMPORT.format(
            mod="frachybrid", extra="[getattr(frachybrid, n) for n in frachybrid.__all__]"
        ),
    }
    runs: dict[str, list[list[str]]] = {k: [] for k in cases}
    for _ in range(7):
        for label, code in cases.items():
            runs[label].append(child(code))
    median = {k: float(np.median([float(r[0]) for r in v])) for k, v in runs.items()}
    for label, t in median.items():
        print(
            f"1. {label}: {t:.3f} s = {t / median['import numpy']:.2f}x import numpy "
            f"(median of 7 fresh interpreters); heavy modules loaded: {runs[label][0][1]}"
        )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("empty numba cache", "warm numba cache"):
            step, keep, events = (float(v) for v in child(FIRST, env))
            print(
                f"2. {label}: first fh.step {step:.2f} s, first keep-memory simulate {keep:.2f} s, "
                f"then the first run in the compiled event path {events:.2f} s"
            )


if __name__ == "__main__":
    main()
