"""Benchmark: FFT threads on a quiet and on a busy machine (issue 32, item 1).

Run: ``python benchmarks/threads.py [--steps 1000000] [--repeats 3]``.

``fh.step`` of ``1/(s^0.5 + 1)`` over ``--steps`` steps is timed with one FFT thread (the
default) and with two, first with nothing else running and then with one core kept busy by
another process (a child spinning in a loop), interleaved so that every figure sees the same
machine.  Printed: the medians, the busy/quiet ratio per thread count (issue 32's goal for the
default: at most 1.5) and two threads against one.  On a 2-core machine the second thread gains a
few per cent when quiet and costs several times when the other core is busy, hence the default.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np

import frachybrid as fh
from frachybrid.timesim import fft


def _spin(stop: mp.synchronize.Event) -> None:  # the other process keeping one core busy
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1


def _time(n_threads: int, steps: int) -> float:
    t_final = 1.0
    dt = t_final / steps
    with fft.use(threads=n_threads):
        t0 = time.perf_counter()
        fh.step("1/(s^0.5+1)", t_final, dt)
        return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    _time(1, args.steps)  # compile and plan once
    _time(2, args.steps)
    times: dict[tuple[str, int], list[float]] = {}
    ctx = mp.get_context("spawn")
    for _ in range(args.repeats):
        for load in ("quiet", "busy"):
            stop = ctx.Event()
            spinner = ctx.Process(target=_spin, args=(stop,)) if load == "busy" else None
            if spinner is not None:
                spinner.start()
                time.sleep(0.5)  # let it take its core
            try:
                for k in (1, 2):
                    times.setdefault((load, k), []).append(_time(k, args.steps))
            finally:
                if spinner is not None:
                    stop.set()
                    spinner.join()
    med = {key: float(np.median(v)) for key, v in times.items()}
    print(f"fh.step, {args.steps:.0e} steps, backend {fft.backend().name}, default threads {fft.threads()}")
    for k in (1, 2):
        print(
            f"  {k} thread(s): quiet {med['quiet', k]:.3f} s, one core busy {med['busy', k]:.3f} s, "
            f"busy/quiet {med['busy', k] / med['quiet', k]:.2f}x"
        )
    print(
        f"  two threads against one: quiet {med['quiet', 1] / med['quiet', 2]:.2f}x faster, "
        f"busy {med['busy', 1] / med['busy', 2]:.2f}x faster"
    )


if __name__ == "__main__":
    main()
