"""The documentation site: built offline with warnings as errors (an API page for every public name,
the gallery run at build time), the tutorials' code runs and prints what it says, and Chromium
screenshots of the home page and an API page show nothing loaded from outside."""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import frachybrid

pytest.importorskip("sphinx")
pytest.importorskip("numpydoc")
pytest.importorskip("sphinx_gallery")
DOCS = Path(__file__).resolve().parents[1] / "docs"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    src = tmp_path_factory.mktemp("docs") / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("_build", "api", "auto_gallery"))
    out = src / "_build" / "html"
    p = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(src), str(out)],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert p.returncode == 0, p.stderr + p.stdout
    return out


def test_every_public_name_has_an_api_page(site):
    names = [n for n in frachybrid.__all__ if n != "__version__"]
    missing = [n for n in names if not (site / "api" / f"frachybrid.{n}.html").exists()]
    assert missing == []
    page = (site / "api" / "frachybrid.pseudo_sensitivity.html").read_text()
    assert "Parameters" in page
    assert "Examples" in page


def test_gallery_ran_at_build_time(site):
    pages = sorted((site / "auto_gallery").glob("plot_*.html"))
    assert len(pages) >= 3
    for p in pages:
        assert "<img" in p.read_text()  # its figure, made by running it


@pytest.mark.parametrize("tutorial", sorted((DOCS / "tutorials").glob("*.rst")), ids=lambda p: p.stem)
def test_tutorial_code_runs_and_prints_true(tutorial):
    blocks = re.findall(r"\.\. code-block:: python\n\n((?:   .*\n|\n)+)", tutorial.read_text())
    assert blocks
    ns: dict[str, object] = {}
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        for block in blocks:
            exec("\n".join(line[3:] for line in block.splitlines()), ns)
    out = buf.getvalue()
    assert "False" not in out
    assert out.strip()


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (.ci/run installs it)")
@pytest.mark.parametrize("page", ["index.html", "api/frachybrid.pseudo_sensitivity.html"])
def test_screenshot_with_nothing_from_outside(site, page, tmp_path):
    playwright = pytest.importorskip("playwright.sync_api")
    external: list[str] = []
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        tab = browser.new_page(viewport={"width": 1280, "height": 900})
        tab.on(
            "request", lambda r: external.append(r.url) if not r.url.startswith(("file:", "data:")) else None
        )
        tab.goto((site / page).as_uri())
        title = tab.title()
        shots = Path(os.environ.get("FRACHYBRID_ARTIFACTS", tmp_path))
        shots.mkdir(parents=True, exist_ok=True)
        shot = shots / f"docs-{Path(page).stem}.png"
        tab.screenshot(path=str(shot), full_page=False)
        browser.close()
    assert "frachybrid" in title
    assert shot.stat().st_size > 10_000
    assert external == []
