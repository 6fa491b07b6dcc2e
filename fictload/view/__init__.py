"""3-D views of motions and their loads: a self-contained HTML file drawn by meshcat.

:func:`write_view` writes the file for a planning result, a recorded motion's loads or an
output folder; :func:`show_view` displays one in a Jupyter notebook. :mod:`.scene` gathers what
is drawn, :mod:`.html` draws it, :mod:`.browser` checks it in headless Chromium.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..extras import require_extra
from .html import render, write_html
from .scene import Scene, scene_from_outdir, scene_from_result

__all__ = ["Scene", "render", "scene_from_outdir", "scene_from_result", "show_view",
           "write_html", "write_view"]


def _scene(source: Any) -> Scene:
    if isinstance(source, Scene):
        return source
    if isinstance(source, str | Path):
        return scene_from_outdir(source)
    return scene_from_result(source)


def write_view(source: Any, path: str | Path) -> Path:
    """Write the HTML view of a result, a recorded motion's loads, or an output folder.

    Raises:
        MissingExtraError: meshcat is not installed (``pip install 'fictload[view]'``).
    """
    require_extra("view", "the 3-D view")
    return write_html(_scene(source), path)


def show_view(source: Any, height: int = 480):
    """The view as an IPython ``HTML`` object: ``fictload.show_view(result)`` as the last
    line of a Jupyter cell shows it inline (the page goes into an iframe's ``srcdoc``, so
    it works with a remote kernel and in a saved notebook)."""
    import html as html_text

    require_extra("view", "the 3-D view")
    from IPython.display import HTML

    page = html_text.escape(render(_scene(source)), quote=True)
    return HTML(f'<div style="width: 100%; height: {height}px"><iframe srcdoc="{page}" '
                'style="width: 100%; height: 100%; border: none"></iframe></div>')
