"""Shared test helpers: table comparison, valid table mappings, file writing."""

from __future__ import annotations

import copy
import json
import math
import shutil
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fictload import DHJoint, DHTable

ROOT = Path(__file__).resolve().parents[1]
"""The repository's top folder; every test locates files from here."""
TASKS = ROOT / "fictload" / "tasks"
MODELS = ROOT / "fictload" / "models"
PLANAR3R = MODELS / "planar3r.yaml"


def copy_sources(dest: Path) -> Path:
    """What ``pip install <checkout>`` builds from (pyproject, README, LICENSE, the package),
    copied into ``dest`` as a fresh checkout would have it; returns ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, dest / name)
    shutil.copytree(ROOT / "fictload", dest / "fictload",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def _same(x: Any, y: Any, atol: float) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return x.shape == y.shape and bool(np.allclose(x, y, rtol=0, atol=atol))
    if isinstance(x, tuple) and isinstance(y, tuple):
        return len(x) == len(y) and all(_same(a, b, atol) for a, b in zip(x, y, strict=True))
    if isinstance(x, float) and isinstance(y, float):
        return abs(x - y) <= atol
    return x == y


def table_differences(a: DHTable, b: DHTable, atol: float = 0.0,
                      skip: tuple[str, ...] = ("path",)) -> list[str]:
    """Every field (table and row) on which two tables differ; empty if equal.

    Fields are enumerated with :func:`dataclasses.fields`, so fields added to the data
    model later are compared too.
    """
    out = []
    for f in fields(DHTable):
        if f.name in skip or f.name == "joints":
            continue
        if not _same(getattr(a, f.name), getattr(b, f.name), atol):
            out.append(f"table.{f.name}: {getattr(a, f.name)!r} != {getattr(b, f.name)!r}")
    if len(a.joints) != len(b.joints):
        return [*out, f"{len(a.joints)} rows != {len(b.joints)} rows"]
    for ja, jb in zip(a.joints, b.joints, strict=True):
        for f in fields(DHJoint):
            va, vb = getattr(ja, f.name), getattr(jb, f.name)
            if not _same(va, vb, atol):
                out.append(f"{ja.name}.{f.name}: {va!r} != {vb!r}")
    return out


def valid_table_dict() -> dict[str, Any]:
    """A small valid table mapping (two rows) to mutate in rejection tests."""
    return copy.deepcopy({
        "name": "arm",
        "convention": "standard",
        "gravity": [0, 0, -9.81],
        "joints": [
            {"name": "shoulder", "type": "revolute", "theta": 0.0, "d": 0.1, "a": 0.5,
             "alpha": math.pi / 2, "lower": -2.0, "upper": 2.0, "mass": 2.0,
             "com": [-0.25, 0, 0], "inertia": {"ixx": 0.01, "iyy": 0.05, "izz": 0.05}},
            {"name": "elbow", "type": "prismatic", "theta": 0.0, "d": 0.0, "a": 0.3,
             "alpha": 0.0, "lower": -0.2, "upper": 0.2, "mass": 1.0,
             "com": [0, 0, 0.1], "inertia": [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.01]]},
        ],
    })


def write_table(directory: Path, data: Any, name: str = "table.yaml") -> Path:
    """Write a mapping as YAML (or JSON by suffix) and return the path."""
    path = Path(directory) / name
    if path.suffix == ".json":
        path.write_text(json.dumps(data))
    else:
        path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def se3_close(a: np.ndarray, b: np.ndarray, atol: float) -> bool:
    """Two 4x4 transforms equal to ``atol`` entrywise."""
    return bool(np.allclose(np.asarray(a), np.asarray(b), rtol=0, atol=atol))


def motion(joint_type: str, q: float) -> np.ndarray:
    """Rz(q) for a revolute joint, Tz(q) for a prismatic one (4, 4), written out."""
    out = np.eye(4)
    if joint_type == "revolute":
        c, s = math.cos(q), math.sin(q)
        out[:2, :2] = [[c, -s], [s, c]]
    else:
        out[2, 3] = q
    return out


def expected_reporting_frame(original: DHTable, name: str, q: np.ndarray,
                             side: str) -> np.ndarray:
    """World pose of joint ``name``'s reporting frame J, from the ORIGINAL table.

    docs/conventions.md: standard DH ``J = F_(i-1) Rz(theta_i) Tz(d_i)``; modified DH ``J = F_i``;
    ``child`` moves with q_i, ``parent`` is J at q_i = 0 (fixed to link i-1).
    """
    i = original.index(name)
    joint = original.joints[i]
    frames = original.frames(q)
    if original.convention == "standard":
        at_zero = frames[i] @ motion("revolute", joint.theta) @ motion("prismatic", joint.d)
        return at_zero @ motion(joint.type, q[i]) if side == "child" else at_zero
    child = frames[i + 1]
    return child if side == "child" else child @ np.linalg.inv(motion(joint.type, q[i]))


def extended_q(original: DHTable, extended: DHTable, q: np.ndarray) -> np.ndarray:
    """Joint vector of the extended table: real values from q, fictitious ones 0."""
    out = np.zeros(extended.dof)
    for i, joint in enumerate(original.joints):
        out[extended.index(joint.name)] = q[i]
    return out


def png_ink(path: Path, size: tuple[int, int]) -> float:
    """Decode a PNG, check its pixel size (width, height), return the fraction of pixels
    that are not background white (a blank or failed figure gives ~0)."""
    import matplotlib.image

    image = matplotlib.image.imread(str(path))
    assert image.shape[1::-1] == size, f"{path}: {image.shape[1::-1]} pixels, expected {size}"
    rgb = image[..., :3]
    return float(np.mean(np.any(rgb < 0.95, axis=-1)))


def read_columns(path: Path) -> dict[str, np.ndarray]:
    """A CSV file with a header row as ``{column: values (N,)}`` (floats)."""
    import csv

    with Path(path).open(newline="") as handle:
        rows = list(csv.reader(handle))
    data = np.array(rows[1:], dtype=float).reshape(len(rows) - 1, len(rows[0]))
    return {name: data[:, k] for k, name in enumerate(rows[0])}
