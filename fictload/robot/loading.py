"""One loader for every model source: DH table files, URDF files, example-robot-data.

:func:`load_models` returns the pair every consumer needs: the model *with* the requested
fictitious joints (what the planner optimises) and the *original* model (the oracle:
same bodies, no inserted joints, the same reporting frames). It is the only place that
decides between a DH table and a URDF, applies ``lock`` / ``keep`` and sets gravity.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import ModelError, closest
from .dh_io import load_table
from .fictitious import FictitiousRequest, parse_request
from .model import RobotModel, model_from_table

__all__ = ["EXAMPLE_ROBOT_DATA", "example_robots_dir", "load_models", "resolve_source"]

EXAMPLE_ROBOT_DATA = "example-robot-data:"
"""Prefix naming a file under example-robot-data's ``robots`` folder."""


def example_robots_dir() -> Path:
    """The robots folder of example-robot-data 6.x (URDFs only, under cmeel.prefix/share).

    Raises:
        FileNotFoundError: The package is not installed.
    """
    candidates = [Path(pin.__file__).parents[4]] + [Path(p) / "cmeel.prefix"
                                                    for p in sys.path]
    for prefix in candidates:
        robots = prefix / "share" / "example-robot-data" / "robots"
        if robots.is_dir():
            return robots
    raise FileNotFoundError("example-robot-data URDFs not found (pip install example-robot-data)")


def resolve_source(source: str | os.PathLike) -> Path:
    """A model path, with ``example-robot-data:<relative path>`` resolved.

    Raises:
        ModelError: example-robot-data is named but not installed, or has no such file
            (the message shows its robots folder).
    """
    text = os.fspath(source)
    if not text.startswith(EXAMPLE_ROBOT_DATA):
        return Path(text)
    try:
        robots = example_robots_dir()
    except FileNotFoundError as exc:
        raise ModelError(f"{text}: {exc}", source=text) from None
    relative = text[len(EXAMPLE_ROBOT_DATA):].lstrip("/")
    path = robots / relative
    if not relative or not path.is_file():
        near = sorted(str(p.relative_to(robots)) for p in robots.rglob("*.urdf"))
        guess = closest(relative, near)
        if guess is None:  # often only the file name is right: suggest where it is
            by_name = {Path(n).name: n for n in reversed(near)}
            guess = by_name.get(closest(Path(relative).name, by_name) or "")
        hint = f" (did you mean '{guess}'?)" if guess else ""
        raise ModelError(f"{text}: no such file in example-robot-data's robots folder "
                         f"{robots}{hint}", source=text)
    return path


def load_models(source: str | os.PathLike,
                fictitious: Iterable[FictitiousRequest | str] = (), *,
                lock: Sequence[str] = (), keep: Sequence[str] = (),
                gravity: Sequence[float] | None = None,
                strict: bool = False) -> tuple[RobotModel, RobotModel]:
    """The extended and the original model of a DH table or URDF file.

    Args:
        source: A DH table (``.yaml``, ``.yml``, ``.json``), a ``.urdf`` file, or
            ``example-robot-data:<path under robots/>``.
        fictitious: Fictitious-joint requests, or their text ``"j3:fx,fy"``; none gives
            the model as it is (with the fictitious joints the file itself records).
        lock: URDF only: real joints to lock at 0 (become fixed joints).
        keep: URDF only: alternatively, the real joints to keep; all others locked.
        gravity: Gravity [m/s^2], shape (3,); ``None`` keeps the table's (URDF: -9.81 z).
        strict: DH tables only: reject inertias that break the triangle inequality.

    Returns:
        ``(extended, original)``. For a URDF the original has the requests' reporting
        frames (``sites``) so that its ``data.f`` wrenches can be read in the same frames.

    Raises:
        TableError, ConversionError, ExtensionError: The file or a request is invalid.
        ModelError: ``lock`` / ``keep`` on a DH table, or an unknown joint in them.
    """
    path = resolve_source(source)
    # Strings as on the command line ("j3:fx,fy") work for tables as for URDFs.
    requests = [parse_request(r) if isinstance(r, str) else r for r in fictitious]
    if path.suffix.lower() == ".urdf":
        from .urdf_fictitious import model_with_fictitious, model_with_sites

        reduce = {"lock": list(lock), "keep": list(keep) or None}
        models = (model_with_fictitious(path, requests, **reduce),
                  model_with_sites(path, requests, **reduce))
    else:
        if lock or keep:
            raise ModelError(f"{path}: only URDF models can be reduced with lock/keep")
        table = load_table(path, strict=strict)
        # An extended table's oracle is the table it was extended from.
        models = (model_from_table(table, requests),
                  model_from_table(table.without_fictitious()))
    if gravity is not None:
        for robot in models:
            robot.model.gravity = pin.Motion(np.array(gravity, dtype=float), np.zeros(3))
    return models
