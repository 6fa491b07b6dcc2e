"""The documentation site builds with ``mkdocs build --strict`` and renders in headless Chromium.

The browser opens the built site through a local HTTP server (as a reader's browser would
from any static host) and looks for real content: the landing page's text and picture, and
on the API reference page a docstring that mkdocstrings rendered from the source.
"""

from __future__ import annotations

import functools
import http.server
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from helpers import ROOT

from fictload.view.browser import CHROMIUM_FLAGS, find_chromium, missing_browser


def build_site(outdir: Path) -> Path:
    """``mkdocs build --strict`` into ``outdir``; fails the test with mkdocs' own messages."""
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(outdir)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return outdir


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    pytest.importorskip("mkdocs", reason="the docs extra is not installed (pip install "
                                         "'fictload[docs]')")
    return build_site(tmp_path_factory.mktemp("site"))


@pytest.fixture(scope="module")
def served(site):
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args) -> None:
            pass

    handler = functools.partial(Quiet, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


@pytest.mark.slow
def test_site_builds_with_every_page(site: Path) -> None:
    for page in ("index.html", "reference/planning.html", "benchmarks/planner.html",
                 "changelog.html", "conventions.html"):
        assert (site / page).is_file(), page
    # The benchmark records are included from benchmarks/*.md, not copied: the built page
    # carries the record's own first table row.
    record = (ROOT / "benchmarks" / "planner.md").read_text(encoding="utf-8")
    first_row = next(line for line in record.splitlines() if line.startswith("| 3R 1 N"))
    cell = first_row.split("|")[6].strip()          # the cost of the first row
    assert cell in (site / "benchmarks" / "planner.html").read_text(encoding="utf-8")


def _open(url: str, shot: Path) -> tuple[dict, list[str]]:
    from playwright.sync_api import sync_playwright

    errors: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=find_chromium(), headless=True,
                                     args=list(CHROMIUM_FLAGS))
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda exc: errors.append(f"page error: {exc}"))
            page.goto(url, wait_until="load")
            page.wait_for_selector("article h1", timeout=30000)
            seen = page.evaluate("""() => ({
                title: document.title,
                h1: document.querySelector('article h1').innerText,
                text: document.querySelector('article').innerText,
                nav: document.querySelectorAll('nav.md-nav a').length,
                images: [...document.querySelectorAll('article img')].map(
                    i => ({src: i.getAttribute('src'), width: i.naturalWidth})),
                docstrings: document.querySelectorAll('article .doc-object').length,
            })""")
            page.screenshot(path=str(shot))
        finally:
            browser.close()
    return seen, errors


@pytest.mark.slow
def test_site_renders_in_chromium(served: str, tmp_path: Path) -> None:
    reason = missing_browser()
    if reason:
        pytest.skip(f"headless-browser docs test skipped: {reason}")
    home, errors = _open(f"{served}/index.html", tmp_path / "index.png")
    assert errors == [], errors
    assert home["title"].startswith("fictload")
    assert "constraint loads" in home["text"] and "pip install" in home["text"]
    assert home["nav"] > 20, home["nav"]
    assert home["images"] and all(img["width"] > 100 for img in home["images"]), home["images"]

    api, errors = _open(f"{served}/reference/planning.html", tmp_path / "api.png")
    assert errors == [], errors
    assert api["docstrings"] >= 5, api["docstrings"]
    # plan's own docstring, rendered by mkdocstrings from fictload/planning/planner.py
    assert "Plan the optimal motion of a task" in api["text"]
    assert "PlanResult" in api["text"] and "load_task" in api["text"]
