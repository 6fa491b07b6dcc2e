"""Models and tasks shipped with fictload, their names, and the URDF files made from them.

Bundled models (``planar3r``, ``human21``) and tasks (``planar3r_pull_1N``, ...) can be
named instead of given as paths, from any folder, once fictload is installed:
``fictload show planar3r``, ``fictload plan planar3r_pull_1N -o out``, ``model: planar3r``
in a task file. :func:`fictload.names.resolve_model` and :func:`~fictload.names.resolve_task`
turn such names into paths (re-exported here).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..files import parse_structured
from ..names import (
    MODELS_DIR,
    TASKS_DIR,
    bundled_models,
    bundled_tasks,
    resolve_model,
    resolve_task,
)
from ..robot.dh import DHTable
from ..robot.dh_io import load_table
from ..robot.fictitious import FictitiousRequest

__all__ = ["BUNDLED_URDFS", "MODELS_DIR", "PAPER_3R_FICTITIOUS", "TASKS_DIR", "bundled_models",
           "bundled_table", "bundled_tasks", "bundled_urdf_texts", "description", "model_path",
           "planar_chain", "resolve_model", "resolve_task"]

PAPER_3R_FICTITIOUS = (FictitiousRequest("j3", ("fx", "fy"), "child"),)
"""The paper's Table 2: two prismatic fictitious joints between links 2 and 3, reported in
link 3's frame (child side of joint 3)."""

BUNDLED_URDFS: dict[str, tuple[str, tuple[FictitiousRequest, ...]]] = {
    "planar3r.urdf": ("planar3r", ()),
    "planar3r_fict_j3.urdf": ("planar3r", PAPER_3R_FICTITIOUS),
}
"""File name in ``urdf/`` -> (bundled model, fictitious requests)."""


def planar_chain(links: int, length: float = 3.0, mass: float = 30.0,
                 effort: float | None = None) -> DHTable:
    """An N-link planar arm like the 3R (thin rods, revolute about z, gravity -Y).

    Total length and mass are shared evenly, so the paper's 3R path stays reachable for
    any N: used to measure how planning time grows with the number of joints.
    """
    from ..robot.dh import DHJoint

    a, m = length / links, mass / links
    rod = m * a * a / 12.0
    joints = tuple(
        DHJoint(f"j{i + 1}", a=a, mass=m, com=np.array([-a / 2, 0.0, 0.0]),
                inertia=np.diag([0.0, rod, rod]), effort=effort)
        for i in range(links))
    return DHTable(name=f"planar{links}r", convention="standard", joints=joints,
                   gravity=np.array([0.0, -9.81, 0.0]))


def model_path(name: str) -> Path:
    """Path of a bundled DH table, e.g. ``model_path("planar3r")``."""
    path = MODELS_DIR / f"{name}.yaml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in MODELS_DIR.glob("*.yaml")))
        raise FileNotFoundError(f"no bundled model '{name}' (bundled: {known})")
    return path


def bundled_table(name: str) -> DHTable:
    """Load a bundled DH table."""
    return load_table(model_path(name))


def bundled_urdf_texts() -> dict[str, str]:
    """The text every file in ``urdf/`` must have (file name -> URDF)."""
    from ..robot.fictitious import extend
    from ..robot.urdf import table_to_urdf_string

    out = {}
    for filename, (model, requests) in BUNDLED_URDFS.items():
        table = bundled_table(model)
        if requests:
            table = extend(table, requests)
        out[filename] = table_to_urdf_string(table)
    return out


def description(path: Path) -> str:
    """The first sentence, whole, of a bundled file's ``description:`` (else of its leading
    comment), on one line; ``""`` if it has neither.

    A sentence ends at a full stop followed by a capital letter or the end of the text, so
    ``Fig. 6`` or ``1.75 m`` do not end it.
    """
    text = path.read_text(encoding="utf-8")
    data = parse_structured(text, str(path))
    found = data.get("description") if isinstance(data, dict) else None
    if not isinstance(found, str) or not found.strip():
        comment = []
        for line in text.splitlines():
            if not line.startswith("#"):
                break
            comment.append(line.lstrip("#").strip())
        found = " ".join(comment)
    found = " ".join(found.split())
    match = re.search(r"\.(?=\s+[A-Z(\"']|$)", found)
    return found[:match.end()] if match else found
