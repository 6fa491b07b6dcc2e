"""The headless-browser driver (fictload.view.browser): where it looks for Chromium, why it
cannot run, and, in a real Chromium, that it reports a page's errors (the view tests'
``errors == []`` can fail) and takes a shot without playing."""

from __future__ import annotations

import builtins
import os
import stat
from pathlib import Path

import pytest
from helpers import ROOT

from fictload.cli import main
from fictload.exceptions import UsageError
from fictload.view.browser import Shot, capture, find_chromium, missing_browser

MOTIONS = ROOT / "fictload" / "motions"


def _executable(path: Path) -> Path:
    path.write_text("#!/bin/sh\nexit 0\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


def test_fictload_chromium_names_the_browser_or_none(tmp_path, monkeypatch):
    mine = _executable(tmp_path / "my-chromium")
    monkeypatch.setenv("FICTLOAD_CHROMIUM", str(mine))
    assert find_chromium() == str(mine)
    # A variable naming nothing is not overridden by a browser on the PATH: the user asked
    # for that one.
    monkeypatch.setenv("FICTLOAD_CHROMIUM", str(tmp_path / "absent"))
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    _executable(tmp_path / "chromium")
    assert find_chromium() is None
    assert missing_browser() == ("no Chromium executable (apt-get install chromium, or set "
                                 "FICTLOAD_CHROMIUM)")


@pytest.mark.parametrize("names", [("chromium",), ("chromium-browser",), ("google-chrome",),
                                   ("chromium-browser", "google-chrome")])
def test_the_path_is_searched_in_order(tmp_path, monkeypatch, names):
    monkeypatch.delenv("FICTLOAD_CHROMIUM", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    for name in names:
        _executable(tmp_path / name)
    assert find_chromium() == str(tmp_path / names[0])


def test_no_browser_anywhere(tmp_path, monkeypatch):
    monkeypatch.delenv("FICTLOAD_CHROMIUM", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert find_chromium() is None
    assert "no Chromium executable" in missing_browser()


def test_without_playwright_the_reason_says_how_to_install_it(monkeypatch):
    real_import = builtins.__import__

    def no_playwright(name, *args, **kwargs):
        if name.startswith("playwright"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_playwright)
    assert missing_browser() == ("Playwright for Python is not installed "
                                 "(pip install fictload[test])")


def test_capture_without_a_browser_is_a_usage_error_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("FICTLOAD_CHROMIUM", str(tmp_path / "absent"))
    html = tmp_path / "view.html"
    html.write_text("<html></html>")
    with pytest.raises(UsageError, match=(r"^cannot open .*view\.html in a browser: no "
                                          r"Chromium executable")):
        capture(html, [Shot("a", None)], tmp_path / "shots")
    assert not (tmp_path / "shots").exists()


@pytest.fixture(scope="module")
def broken_view(tmp_path_factory):
    """The 3R's recorded pull as ``fictload loads --view`` writes it, with a script that
    logs a console error and throws added at the end of the page."""
    reason = missing_browser()
    if reason:
        pytest.skip(f"headless-browser test skipped: {reason}")
    tmp = tmp_path_factory.mktemp("broken_view")
    out = tmp / "rec"
    assert main(["loads", str(ROOT / "fictload" / "models" / "planar3r.yaml"), "--motion",
                 str(MOTIONS / "planar3r_pull_1N_recorded.csv"), "-f", "j3:fx,fy", "--loads",
                 str(MOTIONS / "planar3r_pull_1N_loads.yaml"), "-o", str(out), "--no-plots",
                 "--view"]) == 0
    page = (out / "view.html").read_text()
    assert page.count("</body>") == 1
    bad = out / "broken.html"
    bad.write_text(page.replace("</body>", "<script>console.error('fl-test: a logged error');"
                                "throw new Error('fl-test: thrown');</script></body>"))
    return out, bad


@pytest.mark.slow
def test_console_and_page_errors_are_reported_in_order(broken_view, tmp_path):
    """A page that logs an error and throws: both are in ``errors`` (so the view tests'
    ``errors == []`` catches a broken page); without play the clock is not read, and a
    shot of the page as it opened is a PNG of the viewport's size."""
    from PIL import Image

    out, bad = broken_view
    run = capture(bad, [Shot("opened", None)], tmp_path / "shots", size=(640, 480),
                  play=False)
    mine = [e for e in run.errors if "fl-test" in e]
    assert mine == ["fl-test: a logged error", "page error: fl-test: thrown"], run.errors
    assert run.played is None
    assert run.pixels.shape == (0, 2)
    assert list(run.screenshots) == ["opened"]
    with Image.open(run.screenshots["opened"]) as image:
        assert image.format == "PNG" and image.size == (640, 480)
    # The same view unbroken: no error at all.
    clean = capture(out / "view.html", [], tmp_path / "clean", play=False)
    assert clean.errors == [] and clean.screenshots == {}

