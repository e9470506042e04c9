"""Benchmark: hybrid loops, side by side in one process (warm JIT, best of 3).

    python benchmarks/hybrid_loop.py [--quick]

1. The paper's loops: the micro-actuator with a fractional general reset (α = 0.9, 2e5 steps) and
   the vehicle with the FPI and random switching (1e5 steps).
2. Every memory policy on a fractional plant with a Clegg integrator: time, steps solved / steps
   kept (goal <= 1.1), and the floor: one linear solve of the same length (``fh.step``).
3. Per-event cost against the number of events (periodic resets of a CI^0.7 state, 1e5 steps, up to
   1e4 events; ``--alpha 0.1`` for an order whose start-up block is refined in double-double, which
   takes the Python path), for ``restart`` in the compiled event path
   (:mod:`frachybrid.hybrid.compiled_events`, the default) and in the Python path
   (``event_path="python"``), and for ``keep`` (one global history): the cost per event is (time
   with events - time without) / events, also in plain steps of the run without events (best of 5
   below 1000 events; a difference below the timing noise prints as ``< noise``).  Then a
   PI^0.5 + CI^0.5 loop reset at the zero crossings of ``e`` (about 1600 resets in 1e5 steps),
   against the same loop whose condition never fires.
4. ``reset-restart`` against ``restart`` + ``oustaloup`` on the same loop (goal: no slower than their sum).
5. A sampled-data loop: the vehicle's throttle subsystem with the FPI discretised
   (oustaloup-tustin, 12 sections) at Ts = dt = 2.5 ms, 60 s (24000 samples), against the peer: the
   same loop as one discrete-time system (python-control: ``c2d`` of the plant with a zero-order
   hold, the controller's ``to_control("ss")``, ``feedback``, ``forced_response``), with the largest
   difference of ``y`` at the sample instants; and the same loop through the event loop, sample
   by sample (``fh.simulate(..., sampled="event-loop")``).  Then the same
   controller on a fractional plant: superposition against the event loop, with their errors; and a
   sampled reset controller (Python reset maps) on the micro-actuator, stepped against the event loop.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

import frachybrid as fh


def best(fn: Any, repeat: int = 3) -> tuple[float, Any]:
    out, tmin = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        tmin = min(tmin, time.perf_counter() - t0)
    return tmin, out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smaller sizes")
    p.add_argument("--alpha", type=float, default=0.7, help="order of the reset state in part 3")
    args = p.parse_args()
    scale = 10 if args.quick else 1
    pzt = fh.Loop("3e6/(s^2+1810*s+1e6)", fh.paper.general_reset(0.08, 8 / 3 * 1e-4, 1 / 3, alpha=0.9))
    fh.simulate(pzt, 1e-3, 1e-6)  # warm the JIT
    t, r = best(lambda: fh.simulate(pzt, 0.02, 1e-7 * scale))
    print(
        f"micro-actuator, general reset alpha=0.9, {0.02 / (1e-7 * scale):.0e} steps: {t:.3f} s "
        f"({len(r.reset_times)} resets, solved/kept {r.settings['solved_steps'] / r.settings['kept_steps']:.3f})"
    )
    plant = fh.SwitchedPlant(["4.39/(s+0.1746)", "4.45/(s+0.445)"], fh.RandomSwitching(8.0, 2.0, seed=1))
    car = fh.Loop(plant, fh.fpi(0.15, 0.07, 0.71), reference=("steps", [0.0, 50.0], [10.0, 0.0]))
    t, r = best(lambda: fh.simulate(car, 100.0, 1e-3 * scale))
    print(
        f"vehicle, FPI, random switching, {100 / (1e-3 * scale):.0e} steps: {t:.3f} s ({len(r.switch_times)} switches)"
    )

    print("\nmemory policies: 1/(s^0.5+1) with a Clegg integrator, 8 s")
    loop = fh.Loop("1/(s^0.5+1)", fh.clegg(2.0))
    dt = 1e-4 * scale
    n = round(8.0 / dt)
    t_floor, _ = best(lambda: fh.step("1/(s^0.5+1)", 8.0, dt))
    print(f"{'policy':<15}{'time s':>9}{'x floor':>9}{'resets':>8}{'solved/kept':>13}")
    times = {}
    for memory in ("restart", "keep", "oustaloup", "reset-restart"):
        band = (1e-3, 1e4, 8) if memory in ("oustaloup", "reset-restart") else None
        t, r = best(
            lambda memory=memory, band=band: fh.simulate(loop, 8.0, dt, memory=memory, oustaloup=band)
        )
        times[memory] = t
        ratio = r.settings["solved_steps"] / r.settings["kept_steps"]
        print(f"{memory:<15}{t:>9.3f}{t / t_floor:>9.2f}{len(r.reset_times):>8}{ratio:>13.3f}")
    print(f"floor: fh.step of the plant alone, {n} steps: {t_floor:.3f} s")
    total = times["restart"] + times["oustaloup"]
    print(
        f"reset-restart {times['reset-restart']:.3f} s vs restart + oustaloup {total:.3f} s: "
        f"ratio {times['reset-restart'] / total:.2f} (goal <= 1)"
    )

    per_event(args.alpha, scale)
    zero_crossings(scale)
    sampled(scale)


def _per_event_row(events: int, runs: dict[str, Any], base: dict[str, float], steps: int) -> str:
    """One row of part 3: time and cost per event (in us and in plain steps) of each path."""
    row = [f"{events:>8}"]
    for key, fn in runs.items():
        # the slow paths once at 1000 events and more; the compiled one (fast) best of 5 everywhere
        t, r = best(fn, repeat=1 if events >= 1000 and key != "compiled" else 5)
        if events == 0:
            base[key] = t
            row.append(f"{t:>10.3f}{'':>10}{'':>8}")
            continue
        per = (t - base[key]) / events
        plain = per / (base[key] / steps)
        # a difference below the timing noise (a few ms) is shown as such, not as a negative cost
        cost = f"{per * 1e6:>10.1f}{plain:>8.0f}" if per >= 0 else f"{'< noise':>10}{'< 0':>8}"
        row.append(f"{t:>10.3f}{cost}")
        if key == "compiled":
            row.append(f"{r.settings['compiled_instants'] / max(1, len(r.events)):>9.2f}")
    return "".join(row)


def per_event(alpha: float, scale: int) -> None:
    """Part 3: periodic resets of a CI^alpha state, compiled event path against the Python path."""
    steps = 100_000 // scale
    T = 10.0
    print(
        f"\nper-event cost: CI^{alpha} state D^a x = -x + 1, reset to 0 at fixed instants, {steps} steps\n"
        "(cost = (time with events - time without) / events; 'steps': that cost in plain steps of the run "
        "without events; 'kernel': share of the instants the compiled path committed)"
    )
    head = f"{'time s':>10}{'per ev us':>10}{'steps':>8}"
    print(f"{'events':>8}{'restart compiled':>28}{'kernel':>9}{'restart python':>28}{'keep':>28}")
    print(f"{'':>8}{head}{'':>9}{head}{head}")
    base: dict[str, float] = {}
    for events in (0, 10, 100, 1000, 10_000 // scale):
        cond = fh.FixedInstants(T / (events + 1)) if events else fh.FixedInstants(times=(2 * T,))
        lp = fh.Loop("0", fh.ResetController(-1.0, 1.0, 1.0, 0.0, alpha, cond, fh.ToZero()), reference=1.0)

        def run(memory: str, path: str, lp: fh.Loop = lp) -> Any:
            return lambda: fh.simulate(lp, T, T / steps, memory=memory, max_events=10**6, event_path=path)

        runs = {
            "compiled": run("restart", "auto"),
            "python": run("restart", "python"),
            "keep": run("keep", "auto"),
        }
        print(_per_event_row(events, runs, base, steps))


def zero_crossings(scale: int) -> None:
    """Part 3b: a PI^0.5 + CI^0.5 loop reset at the zero crossings of e (a bounded limit cycle)."""
    T, dt = 400.0 / scale, 4e-3
    plant = "100/(s^2+2*s+100)"
    loops = {
        "resets": fh.Loop(plant, fh.pi_ci(0.3, 0.2, 0.5, 0.5)),
        "none": fh.Loop(plant, fh.pi_ci(0.3, 0.2, 0.5, 0.5, condition=fh.FixedInstants(times=(2 * T,)))),
    }
    print(f"\nzero crossings: {plant} with PI^0.5 + CI^0.5 (kp 0.3, ti 0.2, p_reset 0.5), {T / dt:.0f} steps")
    print(
        f"{'path':<10}{'resets':>8}{'time s':>9}{'no resets s':>13}{'per ev us':>11}{'steps':>8}{'kernel':>8}"
    )
    for path in ("auto", "python"):
        t0, _ = best(lambda path=path: fh.simulate(loops["none"], T, dt, event_path=path))
        t1, r = best(lambda path=path: fh.simulate(loops["resets"], T, dt, event_path=path, max_events=10**6))
        n = len(r.events)
        per = (t1 - t0) / max(n, 1)
        share = r.settings["compiled_instants"] / max(1, n)
        print(
            f"{path:<10}{n:>8}{t1:>9.3f}{t0:>13.3f}{per * 1e6:>11.1f}{per / (t0 / (T / dt)):>8.0f}{share:>8.2f}"
        )


def sampled(scale: int) -> None:
    """Part 5: one sampled-data loop against the same loop as one discrete-time system."""
    import control

    Ts, T = 2.5e-3, 60.0 / scale
    plant = "4.39/(s+0.1746)"
    C = fh.discretize(fh.fpi(0.138, 0.0673, 0.71), Ts, "oustaloup-tustin")
    loop = fh.Loop(plant, C, reference=20.0)
    n = round(T / Ts)
    t_ours, r = best(lambda: fh.simulate(loop, T, Ts))
    # the same loop sample by sample through the event loop
    t_events, _ = best(lambda: fh.simulate(loop, T, Ts, sampled="event-loop"), repeat=1)
    cl = control.feedback(C.to_control("ss") * control.c2d(control.ss(control.tf([4.39], [1.0, 0.1746])), Ts))
    tk = Ts * np.arange(n)
    t_peer, out = best(lambda: control.forced_response(cl, tk, np.full(n, 20.0)))
    # ours at the sample instants (their left limits: the plant output is continuous)
    idx = np.searchsorted(r.t, tk, side="left")
    diff = float(np.max(np.abs(r.y[idx] - np.asarray(out.outputs))))
    print(
        f"\nsampled-data loop: vehicle throttle, FPI oustaloup-tustin (12 sections), Ts = dt = {Ts:g} s, {n} samples"
    )
    print(f"{'':<34}{'time s':>9}{'us/sample':>11}")
    print(f"{'frachybrid simulate':<34}{t_ours:>9.3f}{1e6 * t_ours / n:>11.1f}")
    print(f"{'  the event loop, sample by sample':<34}{t_events:>9.3f}{1e6 * t_events / n:>11.1f}")
    print(f"{'python-control forced_response':<34}{t_peer:>9.3f}{1e6 * t_peer / n:>11.1f}")
    print(
        f"ratio {t_ours / t_peer:.2f}; largest |y - y_peer| at the samples: {diff:.2e} (y up to {np.max(np.abs(r.y)):.3g})"
    )
    # a fractional plant: memory kept through the samples, by superposition or through the event loop
    frac = fh.Loop("1/(s^0.5+1)", C, reference=1.0)
    t_sup, r_sup = best(lambda: fh.simulate(frac, T / 6, Ts))
    t_frac, r_ev = best(lambda: fh.simulate(frac, T / 6, Ts, sampled="event-loop"), repeat=1)
    fine = fh.simulate(frac, T / 6, Ts / 64)
    tk = Ts * np.arange(1, n // 6)

    def error(res: Any) -> float:
        return float(np.max(np.abs(res.y[np.searchsorted(res.t, tk)] - fine.y[np.searchsorted(fine.t, tk)])))

    print(f"\nthe same controller on 1/(s^0.5+1) (memory kept), {n // 6} samples at dt = Ts:")
    print(f"{'':<34}{'time s':>9}{'us/sample':>11}{'max err':>10}")
    for name, t_run, res in (("superposition", t_sup, r_sup), ("the event loop", t_frac, r_ev)):
        print(f"{name:<34}{t_run:>9.3f}{1e6 * t_run / (n / 6):>11.1f}{error(res):>10.1e}")
    print("(error against the superposition at dt = Ts/64, at the sample instants)")
    # a sampled reset controller: its reset maps run in Python at each sample
    pzt = fh.Loop(
        "3e6/(s^2+1810*s+1e6)",
        fh.discretize(fh.paper.general_reset(0.08, 8 / 3 * 1e-4, 1 / 3), 1e-5, "tustin-cfe"),
    )
    k = round(0.02 / scale / 1e-5)
    t_st, r_st = best(lambda: fh.simulate(pzt, 0.02 / scale, 1e-6))
    t_ev, _ = best(lambda: fh.simulate(pzt, 0.02 / scale, 1e-6, sampled="event-loop"), repeat=1)
    print(
        f"\nsampled general reset on the micro-actuator, Ts = 10 us, dt = 1 us, {k} samples ({len(r_st.events)} resets):"
    )
    print(f"{'':<34}{'time s':>9}{'us/sample':>11}")
    print(f"{'stepped (plant compiled)':<34}{t_st:>9.3f}{1e6 * t_st / k:>11.1f}")
    print(f"{'the event loop':<34}{t_ev:>9.3f}{1e6 * t_ev / k:>11.1f}")


if __name__ == "__main__":
    main()
