"""Benchmark: import time and first-call compilation cost.

Run: ``python benchmarks/import_time.py``. Each figure comes from a fresh child interpreter:

1. ``import numpy`` and ``import frachybrid`` (median of 5 children), and which heavy modules the
   import pulls in (none of scipy.optimize, scipy.stats, matplotlib, numba, dask should be);
2. the first ``fh.step`` and the first ``memory="keep"`` simulation with an empty numba cache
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
print(t1 - t0, t2 - t1)
"""


def child(code: str, env: dict[str, str] | None = None) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return out.stdout.split()


def main() -> None:
    for mod in ("numpy", "frachybrid"):
        runs = [child(IMPORT.format(mod=mod)) for _ in range(5)]
        t = float(np.median([float(r[0]) for r in runs]))
        print(
            f"1. import {mod}: {t:.3f} s (median of 5 fresh interpreters); heavy modules loaded: {runs[0][1]}"
        )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("empty numba cache", "warm numba cache"):
            step, keep = (float(v) for v in child(FIRST, env))
            print(f"2. {label}: first fh.step {step:.2f} s, first keep-memory simulate {keep:.2f} s")


if __name__ == "__main__":
    main()
