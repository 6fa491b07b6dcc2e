"""Open a view in headless Chromium: console errors, screenshots at chosen times (reached by
seeking, as a user drags the slider), the animation clock after play, and where scene points
fall on the screen.

Uses Playwright for Python driving the system's Chromium (Debian package ``chromium``);
Playwright's own browser download is never used. The flags keep a root, offline, GPU-less
machine quiet (no sandbox, no network services, a fresh profile).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import UsageError

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync",
                  "--use-angle=swiftshader", "--enable-unsafe-swiftshader")
"""Chromium flags: headless, root-safe, offline; WebGL through the SwiftShader software
renderer (there is no GPU)."""


def find_chromium() -> str | None:
    """Path of a Chromium executable (``$FICTLOAD_CHROMIUM``, then the usual names)."""
    env = os.environ.get("FICTLOAD_CHROMIUM")
    if env:
        return env if Path(env).exists() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def missing_browser() -> str | None:
    """Why the browser checks cannot run here, or ``None`` if they can."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install fictload[test])"
    if find_chromium() is None:
        return "no Chromium executable (apt-get install chromium, or set FICTLOAD_CHROMIUM)"
    return None


@dataclass(frozen=True)
class Shot:
    """One screenshot: at animation time ``time`` [s] with some parts hidden.

    Attributes:
        name: File name stem.
        time: Animation time [s] to seek to (the animation stays paused), or ``None``: the
            page as it opened (only for shots before any other).
        hidden: Groups to hide (``robot``, ``arrows``, ``path_tube``, ``tip_trace``) or
            single arrows (``arrows/<name>``).
        slider: Reach ``time`` as a user does, by moving the panel's slider (1000 steps
            over the motion) instead of calling ``fictloadView.seek``.
    """

    name: str
    time: float | None
    hidden: tuple[str, ...] = ()
    slider: bool = False


@dataclass(frozen=True)
class BrowserRun:
    """What the browser saw.

    Attributes:
        errors: Console errors and uncaught page errors, in order.
        screenshots: PNG file per shot name.
        played: Animation time [s] reached after pressing play, once the shots were taken
            (the wait ends once it passes 0.1 s, or after 20 s); ``None`` without play.
        pixels: Pixel coordinates (x right, y down, from the top left) of the points
            asked for, shape (M, 2) (the camera does not move between shots).
    """

    errors: list[str]
    screenshots: dict[str, Path]
    played: float | None
    pixels: np.ndarray


GROUPS = ("robot", "arrows", "path_tube", "tip_trace")

_SLIDE = """(t) => {
  const slider = document.getElementById("fl-slider"), view = window.fictloadView;
  slider.value = Math.round(1000 * (t - view.start) / view.duration);
  slider.dispatchEvent(new Event("input"));
}"""
"""Move the panel's slider to time ``t`` [s] as a user would (an ``input`` event)."""


def capture(html: str | Path, shots: list[Shot], outdir: str | Path,
            size: tuple[int, int] = (1000, 700), play: bool = True,
            points: np.ndarray | None = None) -> BrowserRun:
    """Open ``html`` in headless Chromium, take each shot (seeking, never playing), then
    press play and read how far the animation ran.

    Args:
        html: The view's HTML file.
        shots: Screenshots to take, in order.
        outdir: Folder for the PNG files.
        size: Viewport width and height [px].
        play: Press play after the shots and measure the animation clock.
        points: Points in the scene's frame [m], shape (M, 3), to project to pixels.

    Raises:
        UsageError: No browser (see :func:`missing_browser`).
    """
    reason = missing_browser()
    if reason:
        raise UsageError(f"cannot open {html} in a browser: {reason}")
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    from playwright.sync_api import sync_playwright

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    errors: list[str] = []
    files: dict[str, Path] = {}
    played = None
    with tempfile.TemporaryDirectory(prefix="fictload-chromium-") as profile, \
            sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            profile, executable_path=find_chromium(), headless=True,
            args=list(CHROMIUM_FLAGS), viewport={"width": size[0], "height": size[1]})
        try:
            page = browser.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda exc: errors.append(f"page error: {exc}"))
            page.goto(Path(html).resolve().as_uri())
            page.wait_for_function("window.fictloadView !== undefined", timeout=60000)
            pixels = np.array(page.evaluate("(p) => window.fictloadView.project(p)",
                                            np.asarray(points, dtype=float).tolist()
                                            if points is not None else []),
                              dtype=float).reshape(-1, 2)
            for shot in shots:
                for name in (*GROUPS, *(h for h in shot.hidden if h not in GROUPS)):
                    page.evaluate("([n, v]) => window.fictloadView.setVisible(n, v)",
                                  [name, name not in shot.hidden])
                if shot.time is not None and shot.slider:
                    page.evaluate(_SLIDE, float(shot.time))
                elif shot.time is not None:
                    page.evaluate(f"window.fictloadView.seek({float(shot.time)})")
                # Software rendering: give the renderer a few frames to draw.
                page.wait_for_timeout(250)
                files[shot.name] = outdir / f"{shot.name}.png"
                page.screenshot(path=str(files[shot.name]))
            if play:
                page.evaluate("window.fictloadView.seek(0); window.fictloadView.play()")
                # A busy machine may render slowly: wait for the animation clock to pass
                # 0.1 s (or 20 s of wall time), then read it.
                with contextlib.suppress(PlaywrightTimeout):
                    page.wait_for_function("window.fictloadView.time() > 0.1", timeout=20000)
                played = float(page.evaluate("window.fictloadView.time()"))
        finally:
            browser.close()
    return BrowserRun(errors=errors, screenshots=files, played=played, pixels=pixels)
