"""The reproduce report in a real headless Chromium at a desktop and a phone width: no horizontal
overflow of the page, every in-page link resolves, a linked row is highlighted, screenshots saved."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from frachybrid.cli import main

playwright = pytest.importorskip("playwright.sync_api")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="Debian's chromium is not installed (.ci/run installs it)"
)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["reproduce", "--only", "microactuator", "--fast", "--quiet", "--out", str(out)]) == 0
    return out / "report.html"


@pytest.mark.parametrize("width", [1280, 390])
def test_no_horizontal_overflow_and_every_anchor_resolves(report, width, tmp_path):
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": width, "height": 900})
        page.goto(report.as_uri())
        overflow = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
        local = "a[href^='#']"
        missing = page.evaluate(
            "sel => Array.from(document.querySelectorAll(sel))"
            ".map(a => a.getAttribute('href').slice(1)).filter(id => !document.getElementById(id))",
            local,
        )
        n_links = page.evaluate("sel => document.querySelectorAll(sel).length", local)
        external = page.evaluate(
            "Array.from(document.querySelectorAll('a[href], img[src]')).map(e => e.getAttribute('href') || "
            "e.getAttribute('src')).filter(u => !u.startsWith('#') && !u.startsWith('data:'))"
        )
        first = page.evaluate("document.querySelector('#differs-list a, nav a').getAttribute('href')")
        page.goto(report.as_uri() + first)
        target = page.evaluate(f"getComputedStyle(document.getElementById('{first[1:]}')).outlineStyle")
        shots = Path(os.environ.get("FRACHYBRID_ARTIFACTS", tmp_path))
        shots.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(shots / f"report-{width}.png"))
        browser.close()
    assert overflow <= 0, f"the page scrolls sideways by {overflow} px at {width} px"
    assert n_links > 10
    assert missing == []
    assert external == []  # the one file is complete: figures embedded, no sibling links
    assert target == "solid"  # the linked element is highlighted (:target)
