"""Names of models and tasks: bundled names, ``example-robot-data:`` paths and plain files.

Wherever fictload expects a model (the CLI's ``show``, ``loads``, ``verify``, ...; a task's
``model:``; :func:`fictload.load_models`) or a task (``plan``, ``check``, ``sweep``;
:func:`fictload.plan`, :func:`fictload.load_task`), it accepts, in this order:

1. a file that exists (relative paths: to the current folder, or in a task file to the task
   file's folder);
2. a bundled model's or task's name (``planar3r``, ``planar3r_pull_1N_fict``), from any
   folder once fictload is installed (``fictload models`` / ``fictload tasks`` list them);
3. ``example-robot-data:<path under its robots folder>`` for a model, e.g.
   ``example-robot-data:ur_description/urdf/ur5_robot.urdf``.

:func:`resolve_model` and :func:`resolve_task` turn such a text into the file's path, or
raise one error naming what was given and the nearest thing that exists: a bundled name
for a path to a bundled file that is not there (``../models/planar3r.yaml`` in a task file
copied out of the package: ``model: planar3r``), and for example-robot-data the file of the
same robot first (``ur5.urdf`` -> ``ur5_robot.urdf``, not ``ur3.urdf``).

This module is the base layer: it knows where files are, not what is in them.
"""

from __future__ import annotations

import difflib
import importlib.util
import os
import re
import sys
from collections.abc import Iterable
from pathlib import Path

from .exceptions import MissingFileError, ModelError, did_you_mean

__all__ = ["EXAMPLE_ROBOT_DATA", "MODELS_DIR", "TASKS_DIR", "bundled_models", "bundled_tasks",
           "closest_file", "example_robots_dir", "mesh_package_dirs", "resolve_model",
           "resolve_task"]

EXAMPLE_ROBOT_DATA = "example-robot-data:"
"""Prefix naming a file under example-robot-data's ``robots`` folder."""

PACKAGE_DIR = Path(__file__).parent
MODELS_DIR = PACKAGE_DIR / "models"
"""The bundled DH tables (``<name>.yaml``)."""
TASKS_DIR = PACKAGE_DIR / "tasks"
"""The bundled task files (``<name>.yaml``)."""


def bundled_models() -> dict[str, Path]:
    """Bundled DH tables by name (``planar3r`` -> ``.../models/planar3r.yaml``)."""
    return {p.stem: p for p in sorted(MODELS_DIR.glob("*.yaml"))}


def bundled_tasks() -> dict[str, Path]:
    """Bundled task files by name (``planar3r_pull_1N`` -> ``.../tasks/....yaml``)."""
    return {p.stem: p for p in sorted(TASKS_DIR.glob("*.yaml"))}


def example_robots_dir() -> Path:
    """The robots folder of example-robot-data 6.x (URDFs only, under cmeel.prefix/share).

    Raises:
        FileNotFoundError: The package is not installed.
    """
    prefixes = [Path(p) / "cmeel.prefix" for p in sys.path]
    spec = importlib.util.find_spec("pinocchio")  # located, not imported: no heavy import
    if spec is not None and spec.origin:
        prefixes.insert(0, Path(spec.origin).parents[4])
    for prefix in prefixes:
        robots = prefix / "share" / "example-robot-data" / "robots"
        if robots.is_dir():
            return robots
    raise FileNotFoundError("example-robot-data URDFs not found (pip install example-robot-data)")


def mesh_package_dirs() -> tuple[str, ...]:
    """Where example-robot-data's meshes live (its URDFs use ``package://`` paths); empty
    when the package is absent (fictload's own URDFs have no meshes)."""
    try:
        robots = example_robots_dir()
    except FileNotFoundError:
        return ()
    return (str(robots.parent.parent), str(robots.parent))


def _tokens(stem: str) -> list[str]:
    return [t for t in re.split(r"[_\-.\s]+", stem.lower()) if t]


def _family(stem: str) -> str:
    """The robot family of a file stem: its leading letters (``ur5_robot`` -> ``ur``)."""
    match = re.match(r"[a-z]+", stem.lower())
    return match.group(0) if match else ""


def closest_file(wanted: str, candidates: Iterable[str]) -> str | None:
    """The candidate path nearest ``wanted``, a path that does not exist, or ``None``.

    Ranked, most important first: the same file name elsewhere; the same robot (the
    wanted stem is a whole word of the candidate's stem: ``ur5`` in ``ur5_robot``); the
    same folder; the same family (``ur``); then the similarity of the stems and of the
    whole paths. A candidate must share the folder or the family, or be similar (ratio
    >= 0.6), to be suggested at all.
    """
    want = Path(wanted)
    stem, folder = want.stem.lower(), want.parent.as_posix().lower()
    best, best_key = None, None
    for text in candidates:
        path = Path(text)
        other = path.stem.lower()
        ratio = difflib.SequenceMatcher(None, stem, other).ratio()
        same_folder = folder not in ("", ".") and path.parent.as_posix().lower() == folder
        same_family = bool(_family(stem)) and _family(stem) == _family(other)
        if not (same_folder or same_family or ratio >= 0.6):
            continue
        key = (path.name.lower() == want.name.lower(), stem in _tokens(other), same_folder,
               same_family, ratio,
               difflib.SequenceMatcher(None, want.as_posix().lower(), text.lower()).ratio())
        if best_key is None or key > best_key:
            best, best_key = text, key
    return best


def _example_robot_data(text: str) -> Path:
    try:
        robots = example_robots_dir()
    except FileNotFoundError as exc:
        raise ModelError(f"{text}: {exc}", source=text) from None
    relative = text[len(EXAMPLE_ROBOT_DATA):].lstrip("/")
    path = robots / relative
    if not relative or not path.is_file():
        near = sorted(str(p.relative_to(robots)) for p in robots.rglob("*.urdf"))
        guess = closest_file(relative, near)
        hint = f" (did you mean '{EXAMPLE_ROBOT_DATA}{guess}'?)" if guess else ""
        raise ModelError(f"{text}: no such file in example-robot-data's robots folder "
                         f"{robots}{hint}", source=text)
    return path


def _resolve(text: str | os.PathLike, names: dict[str, Path], kind: str, command: str,
             base: Path | None) -> Path:
    raw = os.fspath(text)
    path = Path(raw)
    if base is not None and not path.is_absolute():
        path = base / path
    if path.exists():
        return path
    if raw in names:
        return names[raw]
    listing = f"`fictload {command}` lists them"
    if not path.suffix and len(Path(raw).parts) == 1:
        # A bare word that is neither a file nor a bundled name: say both were tried.
        raise MissingFileError(raw, f"no such file, and no bundled {kind} of that name"
                                    f"{did_you_mean(raw, names)} ({listing})")
    where = f" (relative to {base})" if base is not None and not Path(raw).is_absolute() else ""
    stem = Path(raw).stem
    if stem in names:  # a path to a bundled file that is not there, e.g. a copied task
        raise MissingFileError(raw, f"file not found{where}; the bundled {kind} of that "
                                    f"name is '{stem}': give its name", bundled=stem)
    guess = closest_file(stem, names)
    hint = f" (did you mean the bundled {kind} '{guess}'?)" if guess else ""
    raise MissingFileError(raw, f"file not found{where}{hint}")


def resolve_model(text: str | os.PathLike, base: str | os.PathLike | None = None) -> Path:
    """The path of a model: a file, a bundled model's name, or
    ``example-robot-data:<path under its robots folder>``.

    Args:
        text: What the user gave.
        base: Folder that relative paths are relative to (a task file's); ``None``: the
            current folder.

    Returns:
        The path of an existing file.

    Raises:
        MissingFileError: Neither a file nor a bundled model (with the nearest bundled
            name; ``bundled`` set for a path to a bundled file that is not there).
        ModelError: example-robot-data is not installed or has no such file (with the
            nearest file of the same robot).
    """
    raw = os.fspath(text)
    if raw.startswith(EXAMPLE_ROBOT_DATA):
        return _example_robot_data(raw)
    return _resolve(raw, bundled_models(), "model", "models",
                    None if base is None else Path(base))


def resolve_task(text: str | os.PathLike) -> Path:
    """The path of a task: a file or a bundled task's name.

    Returns:
        The path of an existing file.

    Raises:
        MissingFileError: Neither a file nor a bundled task (with the nearest bundled name).
    """
    return _resolve(text, bundled_tasks(), "task", "tasks", None)
