"""Models and tasks shipped with fictload, their names, and the URDF files made from them.

Bundled models (``planar3r``, ``human21``) and tasks (``planar3r_pull_1N``, ...) can be
named instead of given as paths, from any folder, once fictload is installed:
``fictload show planar3r``, ``fictload plan planar3r_pull_1N -o out``, ``model: planar3r``
in a task file. :func:`resolve_model` and :func:`resolve_task` turn such names into paths.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..exceptions import FileError, did_you_mean
from ..robot.dh import DHTable
from ..robot.dh_io import load_table
from ..robot.fictitious import FictitiousRequest

MODELS_DIR = Path(__file__).parent
TASKS_DIR = MODELS_DIR.parent / "tasks"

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


def bundled_models() -> dict[str, Path]:
    """Bundled DH tables by name (``planar3r`` -> ``.../models/planar3r.yaml``)."""
    return {p.stem: p for p in sorted(MODELS_DIR.glob("*.yaml"))}


def bundled_tasks() -> dict[str, Path]:
    """Bundled task files by name (``planar3r_pull_1N`` -> ``.../tasks/....yaml``)."""
    return {p.stem: p for p in sorted(TASKS_DIR.glob("*.yaml"))}


def description(path: Path) -> str:
    """First line of a bundled file's ``description`` or leading comment, or ``""``."""
    lines = [line.strip() for line in path.read_text(encoding="utf-8").splitlines()]
    comment = next((x for x in lines if x), "")
    if comment.startswith("#"):
        return comment.lstrip("# ").strip()
    for text in lines:
        if text.startswith("description:"):
            return text.partition(":")[2].strip().strip("'\"")
    return ""


def _resolve(text: str | os.PathLike, names: dict[str, Path], kind: str, command: str) -> Path:
    path = Path(text)
    if path.exists() or str(text) not in names:
        # A bare word that is neither a file nor a bundled name: say both were tried.
        if not path.exists() and not path.suffix and len(path.parts) == 1:
            raise FileError(str(text), f"no such file, and no bundled {kind} of that name"
                                       f"{did_you_mean(str(text), names)} (`fictload "
                                       f"{command}` lists them)")
        return path
    return names[str(text)]


def resolve_model(text: str | os.PathLike) -> Path:
    """A model argument as a path: a file, a bundled model's name, or
    ``example-robot-data:<path under its robots folder>``.

    Raises:
        FileError: A bare word that is neither a file nor a bundled model.
        ModelError: An example-robot-data file that does not exist.
    """
    if os.fspath(text).startswith("example-robot-data:"):
        from ..robot.loading import resolve_source

        return resolve_source(text)
    return _resolve(text, bundled_models(), "model", "models")


def resolve_task(text: str | os.PathLike) -> Path:
    """A task argument as a path: a file or a bundled task's name.

    Raises:
        FileError: A bare word that is neither a file nor a bundled task.
    """
    return _resolve(text, bundled_tasks(), "task", "tasks")
