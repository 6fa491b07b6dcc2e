"""Models shipped with fictload and the URDF files generated from them (``urdf/``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..robot.dh import DHTable
from ..robot.dh_io import load_table
from ..robot.fictitious import FictitiousRequest
from ..robot.urdf import table_to_urdf_string

MODELS_DIR = Path(__file__).parent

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

    out = {}
    for filename, (model, requests) in BUNDLED_URDFS.items():
        table = bundled_table(model)
        if requests:
            table = extend(table, requests)
        out[filename] = table_to_urdf_string(table)
    return out
