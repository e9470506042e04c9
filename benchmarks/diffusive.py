"""Benchmark: the diffusive memory's accuracy against its number of modes, and its cost per step and
per event against restart and keep, in one process (warm JIT, best of 3).

    python benchmarks/diffusive.py [--quick]

1. Accuracy table: ``1/s^α`` in a unity loop, step reference, on [0, 100] s (dt = 1e-2): the largest
   error against ``1 - E_α(-t^α)`` (pymittagleffler) for each tolerance, with the modes used.
2. Cost per step: a CI^0.5 in a loop with ``1/(s+1)`` and no resets (``r = 1``), 1e5 steps, under
   ``restart``, ``keep`` and ``Diffusive``; and per event: periodic resets (up to 1e3 events), the
   cost per event ``(time with events - time without) / events``.
3. Discrete time: the sampled diffusive controller's Python runner (µs per sample) and its generated
   C (ns per sample, 1e6 samples, ``cc -O2``), against the same controller with ``memory="restart"``
   on its Oustaloup filters.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from pymittagleffler import mittag_leffler

import frachybrid as fh
from frachybrid.hybrid.diffusive import diffusive_modes


def best(fn: Any, repeat: int = 3) -> tuple[float, Any]:
    out, tmin = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        tmin = min(tmin, time.perf_counter() - t0)
    return tmin, out


def accuracy(quick: bool) -> None:
    print("1. accuracy: 1/s^α unity loop on [0, 100] s, dt = 1e-2, max |y - (1 - E_α(-t^α))|")
    print(f"{'alpha':>6} {'tol':>8} {'modes':>6} {'max error':>11}")
    tols = (1e-3, 1e-5, 1e-7) if quick else (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
    for a in (0.3, 0.5, 0.7, 1.5):
        for tol in tols:
            r = fh.simulate(
                fh.Loop(f"1/(s^{a})", fh.tf("1"), reference=1.0), 100.0, 1e-2, memory=fh.Diffusive(tol=tol)
            )
            exact = 1 - np.real(mittag_leffler(-(r.t**a).astype(complex), a, 1.0))
            modes = diffusive_modes(a if a < 1 else a - 1, 100.0, 1e-2, tol)[0].size
            print(f"{a:6g} {tol:8.0e} {modes:6d} {np.max(np.abs(r.y - exact)):11.2e}")


def cost(quick: bool) -> None:
    n = 20_000 if quick else 100_000
    dt = 1e-3
    T = n * dt
    policies: dict[str, Any] = {"restart": "restart", "keep": "keep", "diffusive (erase)": fh.Diffusive()}

    def loop(cond: Any) -> Any:  # a CI^0.5 reset at fixed instants only (no zero-crossing resets)
        return fh.Loop("1/(s+1)", fh.ResetController(0.0, 1.0, 1.0, 0.0, 0.5, cond), reference=1.0)

    never = fh.FixedInstants(times=(2 * T,))
    fh.simulate(loop(never), 0.1, dt, memory=fh.Diffusive())  # warm
    print(f"\n2. cost: CI^0.5 with 1/(s+1), {n} steps of {dt:g} s")
    base: dict[str, float] = {}
    for name, mem in policies.items():
        t, _ = best(lambda mem=mem: fh.simulate(loop(never), T, dt, memory=mem))
        base[name] = t
        print(f"  {name:18s} no events: {1e6 * t / n:7.2f} µs/step ({t / base['restart']:.2f} × restart)")
    for events in (10, 100, 1000):
        cond = fh.FixedInstants(period=T / (events + 1))
        for name, mem in policies.items():
            t, r = best(lambda mem=mem, cond=cond: fh.simulate(loop(cond), T, dt, memory=mem))
            k = r.reset_times.size
            per = (t - base[name]) / max(k, 1)
            shown = f"{1e6 * per:9.1f} µs/event" if per > 0 else "  < noise"
            print(f"  {name:18s} {k:5d} events: {shown}")


def discrete(quick: bool) -> None:
    print("\n3. discrete: CI^0.5 sampled at Ts = 1e-3 s")
    e = np.sin(np.arange(20_000 if quick else 100_000) / 300.0)
    for memory in ("restart", "diffusive-erase"):
        Kd = fh.discretize(
            fh.clegg(1.0, 0.5), 1e-3, memory=memory, **({"horizon": 100.0} if "diff" in memory else {})
        )
        t, _ = best(lambda Kd=Kd: Kd.simulate(e), repeat=1)
        print(f"  {memory:16s} Python runner: {1e6 * t / e.size:7.2f} µs/sample  ({Kd!r})")
        cc = shutil.which("cc")
        if cc is None:
            continue
        with tempfile.TemporaryDirectory() as d:
            Kd.to_c("ctl", "double", d)
            bench = Path(d) / "bench.c"
            bench.write_text(
                '#include <stdio.h>\n#include <time.h>\n#include "ctl.h"\nint main(void){ctl_state s;ctl_init(&s);'
                "double acc=0;long k;clock_t c=clock();for(k=0;k<1000000;++k)acc+=ctl_step(&s,(k%600<300)?1.0:-1.0,0,0);"
                'printf("%g %g\\n",(double)(clock()-c)/CLOCKS_PER_SEC,acc);return 0;}\n'
            )
            exe = Path(d) / "b"
            subprocess.run([cc, "-O2", "-o", str(exe), str(bench), str(Path(d) / "ctl.c")], check=True)
            secs = float(
                subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()[0]
            )
            print(f"  {memory:16s} generated C:   {1e9 * secs / 1e6:7.1f} ns/sample")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smaller sizes")
    args = p.parse_args()
    accuracy(args.quick)
    cost(args.quick)
    discrete(args.quick)


if __name__ == "__main__":
    main()
