"""The design page in a real headless Chromium (Playwright): margins update with the k_p slider,
bad model strings show an inline error, nothing is loaded from outside localhost."""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import frachybrid as fh

playwright = pytest.importorskip("playwright.sync_api")
pytest.importorskip("panel")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="Debian's chromium is not installed (.ci/run installs it)"
)

NUMBER = re.compile(r"-?\d+\.?\d*")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """``frachybrid app`` in its own process group, stopped (with its worker) at the end; the
    server's log must hold no traceback (a callback that failed on the server leaves the page
    stale without saying so)."""
    port = _free_port()
    log = tmp_path_factory.mktemp("app") / "server.log"
    proc = subprocess.Popen(
        [sys.executable, "-m", "frachybrid.cli", "app", "vehicle-fpi", "--no-browser", "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=log.open("w"),
        start_new_session=True,
    )
    deadline = time.time() + 60
    while time.time() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            break
        except OSError:
            time.sleep(0.2)
    try:
        yield f"http://localhost:{port}/"
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)
        assert proc.returncode is not None  # the server is down
        text = log.read_text(errors="replace")
        assert "Traceback" not in text, text[-3000:]


#: Text of a Panel component: its content lives in the element's shadow root.
SHADOW_TEXT = (
    "e => e.shadowRoot ? Array.from(e.shadowRoot.children)"
    ".filter(c => c.tagName !== 'STYLE' && c.tagName !== 'LINK').map(c => c.innerText).join(' ')"
    " : e.innerText"
)


#: The SVG figures shown (images with SVG data URIs, inline SVGs with paths; through every shadow
#: root), each as its length and a 32-bit hash of its source.
SVG_SOURCES = (
    "(() => { const hash = s => s.length + ':' + Array.from(s).reduce((h, c) => (h * 31 + "
    "c.charCodeAt(0)) | 0, 0); const walk = r => Array.from(r.querySelectorAll('*')).flatMap(e => "
    "((e.tagName === 'IMG' && (e.getAttribute('src') || '').startsWith('data:image/svg')) ? "
    "[hash(e.getAttribute('src'))] : (e.tagName.toLowerCase() === 'svg' && e.querySelector('path')) ? "
    "[hash(e.outerHTML)] : []).concat(e.shadowRoot ? walk(e.shadowRoot) : [])); "
    "return walk(document); })()"
)


def _text(page, selector: str) -> str:
    return str(page.locator(selector).first.evaluate(SHADOW_TEXT))


def _wait_text(page, selector: str, predicate, timeout: float = 30.0) -> str:
    deadline = time.time() + timeout
    text = ""
    while time.time() < deadline:
        try:
            text = _text(page, selector)
        except Exception:  # not rendered yet
            text = ""
        if predicate(text):
            return text
        time.sleep(0.1)
    raise AssertionError(f"{selector}: still {text!r} after {timeout} s")


def _kp(page) -> str:
    """The full-precision k_p of its numeric box."""
    return str(page.locator(".fh-value-kp input").first.input_value())


def _settled(page, quiet: float = 1.5, timeout: float = 30.0) -> tuple[str, str]:
    """The phase-margin text and the k_p value once neither has changed for ``quiet`` seconds."""
    deadline = time.time() + timeout
    last = (_text(page, ".fh-pm"), _kp(page))
    since = time.time()
    while time.time() < deadline:
        time.sleep(0.1)
        now = (_text(page, ".fh-pm"), _kp(page))
        if now != last:
            last, since = now, time.time()
        elif time.time() - since >= quiet:
            return last
    raise AssertionError(f"the page did not settle: {last}")


def _pm(text: str) -> float:
    return float(NUMBER.findall(text.split(":", 1)[1])[0])


def test_phase_margin_follows_the_kp_slider_and_errors_are_inline(server, tmp_path):
    external: list[str] = []
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1300, "height": 1000})
        page.on(
            "request",
            lambda r: (
                external.append(r.url)
                if not r.url.startswith(
                    ("http://localhost", "http://127.0.0.1", "ws://localhost", "data:", "blob:")
                )
                else None
            ),
        )
        page.goto(server)
        first = _wait_text(page, ".fh-pm", lambda t: "Phase margin" in t)
        pm0 = _pm(first)
        K0 = fh.fpi(0.15, 0.07, 0.71)
        G = [fh.tf("4.39/(s+0.1746)"), fh.tf("4.45/(s+0.445)")]
        assert pm0 == pytest.approx(min(fh.margins(K0 * g).phase_margin for g in G), abs=6e-3)

        handle = page.locator(".fh-slider-kp .noUi-handle").first
        handle.focus()
        for _ in range(20):
            handle.press("ArrowRight")
        _wait_text(page, ".fh-pm", lambda t: "Phase margin" in t and _pm(t) != pm0)
        moved, label = _settled(page)
        # the spinner and its "simulating" label show only while a run is in flight
        deadline = time.time() + 60
        label_shown = page.get_by_text("simulating", exact=True)
        while label_shown.count() and label_shown.first.is_visible() and time.time() < deadline:
            time.sleep(0.1)
        assert not page.locator(".fh-busy").first.is_visible()
        assert not (label_shown.count() and label_shown.first.is_visible())
        kp = float(NUMBER.findall(label)[0])
        assert kp > 0.15
        K1 = fh.fpi(kp, 0.07, 0.71)
        expected = min(fh.margins(K1 * g).phase_margin for g in G)
        assert _pm(moved) == pytest.approx(expected, abs=6e-3)  # displayed with 5 significant digits

        box = page.locator("input[type=text]").first
        box.fill("1/(s+")
        box.press("Enter")
        err = _wait_text(page, ".fh-error", lambda t: "not a valid model" in t)
        assert "plant" in err

        # a valid edit is applied (it once failed on the server in Bokeh, leaving stale results)
        box.fill("4.39/(s+0.1746); 1.2/(s+0.05)")
        box.press("Enter")
        edited = _wait_text(page, ".fh-pm", lambda t: "Phase margin" in t and abs(_pm(t) - _pm(moved)) > 1e-3)
        G2 = [fh.tf("4.39/(s+0.1746)"), fh.tf("1.2/(s+0.05)")]
        assert _pm(edited) == pytest.approx(min(fh.margins(K1 * g).phase_margin for g in G2), abs=6e-3)
        assert _text(page, ".fh-error").strip() == ""

        # the lazily drawn tabs (only the shown one is in the page): each draws a figure of its own
        # when shown, without an error
        seen: set[str] = set()
        for tab in ("Nyquist", "Nichols", "Closed loop"):
            page.get_by_text(tab).first.click()
            page.wait_for_function(f"{SVG_SOURCES}.some(s => !{sorted(seen)!r}.includes(s))", timeout=30_000)
            seen |= set(page.evaluate(SVG_SOURCES))
        assert _text(page, ".fh-error").strip() == ""

        shots = Path(os.environ.get("FRACHYBRID_ARTIFACTS", tmp_path))
        shots.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(shots / "app.png"), full_page=True)
        assert (shots / "app.png").stat().st_size > 10_000
        browser.close()
    assert external == []  # every asset from the local server


#: Lengths of the response's control data in the page's Bokeh documents (the data the browser draws).
RESPONSE_DATA = (
    "(() => { const out = []; for (const d of Bokeh.documents) { const ms = d._all_models || d.all_models;"
    " for (const m of (ms.values ? ms.values() : ms)) { if (m.data && m.data.u !== undefined) "
    "out.push(m.data.u.length); } } return out; })()"
)


def test_the_memory_choice_changes_the_response(server):
    """Load the servomotor FPCI, pick the diffusive dc-jump rule: the response is simulated again
    and its note names the memory (the paper's "no limit cycle at α = 0.75" holds under it)."""
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1300, "height": 1000})
        page.goto(server)
        _wait_text(page, ".fh-pm", lambda t: "Phase margin" in t)
        page.locator("select").first.select_option("servo-fpci")
        _wait_text(page, ".fh-response-note", lambda t: "memory restart" in t, timeout=60)
        page.locator(".fh-memory select").first.select_option("diffusive-dc-jump")
        note = _wait_text(page, ".fh-response-note", lambda t: "diffusive-dc-jump" in t, timeout=60)
        assert "limit cycle no" in note
        assert max(page.evaluate(RESPONSE_DATA)) > 100  # the interactive (Bokeh) response has its data
        browser.close()
