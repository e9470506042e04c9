"""Benchmark: the design page as a user meets it, in a real headless Chromium (Playwright).

Run: ``python benchmarks/app_speed.py``.  Prints, for ``frachybrid app vehicle-fpi``:

1. seconds from launching the server to the first page showing a phase margin (goal ≤ 3 s on 2 cores);
2. the k_p slider: one step pressed the moment the phase margin shows (the page still drawing its
   first response), then, once the first response is drawn and a second has passed, 20 steps with
   the keyboard: the time from each step to the phase margin on the page changing (median and 95th
   percentile; goal ≤ 200 ms);
3. the sampled vehicle response: the time from ticking "simulate the discrete implementation" to the
   page saying the sampled run is drawn (its note above the Bokeh response; goal ≤ 2 s).

Ratios against the goals are printed; nothing here is asserted (no timing in the tests).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np

SHADOW_TEXT = (
    "e => e.shadowRoot ? Array.from(e.shadowRoot.children)"
    ".filter(c => c.tagName !== 'STYLE' && c.tagName !== 'LINK').map(c => c.innerText).join(' ')"
    " : e.innerText"
)


def _text(page, selector: str) -> str:
    try:
        return str(page.locator(selector).first.evaluate(SHADOW_TEXT))
    except Exception:
        return ""


def main() -> None:
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, headless=True, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1300, "height": 1000})
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "frachybrid.cli",
                "app",
                "vehicle-fpi",
                "--no-browser",
                "--port",
                str(port),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            while True:
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                    break
                except OSError:
                    time.sleep(0.05)
            t_listen = time.perf_counter() - t0
            page.goto(f"http://localhost:{port}/")
            while "Phase margin" not in _text(page, ".fh-pm"):
                time.sleep(0.02)
            t_pm = time.perf_counter() - t0
            handle = page.locator(".fh-slider-kp .noUi-handle").first
            handle.focus()

            def step() -> float:
                before = _text(page, ".fh-pm")
                ts = time.perf_counter()
                handle.press("ArrowRight")
                while _text(page, ".fh-pm") == before and time.perf_counter() - ts < 10:
                    time.sleep(0.005)
                return time.perf_counter() - ts

            early = step()  # at once, while the page still draws its first response
            while "continuous run" not in _text(page, ".fh-response-note") and time.perf_counter() - t0 < 60:
                time.sleep(0.02)
            t_complete = time.perf_counter() - t0
            time.sleep(1.0)  # the browser done drawing
            steps = [step() for _ in range(20)]
            time.sleep(3)  # the last continuous simulation
            ts = time.perf_counter()
            page.locator("input[type=checkbox]").first.check()
            while "sampled run" not in _text(page, ".fh-response-note") and time.perf_counter() - ts < 60:
                time.sleep(0.02)
            t_sampled = time.perf_counter() - ts
        finally:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=15)
            browser.close()
    st = np.array(steps)
    p50, p95 = float(np.median(st)), float(np.percentile(st, 95))
    print(f"server listening after {t_listen:.2f} s")
    print(f"first phase margin on the page after {t_pm:.2f} s (goal 3 s: {t_pm / 3:.2f}x)")
    print(f"a k_p step pressed at that moment, while the first response is drawn: {1e3 * early:.0f} ms")
    print(f"first response drawn (the page complete) after {t_complete:.2f} s")
    print(
        f"k_p slider step to the new phase margin: median {1e3 * p50:.0f} ms, 95th percentile {1e3 * p95:.0f} ms "
        f"(goal 200 ms: {p95 / 0.2:.2f}x)"
    )
    print(f"sampled vehicle response after {t_sampled:.2f} s (goal 2 s: {t_sampled / 2:.2f}x)")
    print("slider steps (ms):", " ".join(f"{1e3 * x:.0f}" for x in steps))


if __name__ == "__main__":
    main()
