"""One loader for every model source: DH table files, URDF files, example-robot-data.

:func:`load_models` returns the pair every consumer needs: the model *with* the requested
fictitious joints (what the planner optimises) and the *original* model (the oracle:
same bodies, no inserted joints, the same reporting frames). It is the only place that
decides between a DH table and a URDF, applies ``lock`` / ``keep`` and sets gravity.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence

import numpy as np
import pinocchio as pin

from ..exceptions import ModelError
from ..names import EXAMPLE_ROBOT_DATA, example_robots_dir, resolve_model
from .dh_io import load_table
from .fictitious import FictitiousRequest, parse_request
from .model import RobotModel, model_from_table

__all__ = ["EXAMPLE_ROBOT_DATA", "example_robots_dir", "load_models"]


def load_models(source: str | os.PathLike,
                fictitious: Iterable[FictitiousRequest | str] = (), *,
                lock: Sequence[str] = (), keep: Sequence[str] = (),
                gravity: Sequence[float] | None = None,
                strict: bool = False) -> tuple[RobotModel, RobotModel]:
    """The extended and the original model of a DH table or URDF file.

    Args:
        source: A DH table (``.yaml``, ``.yml``, ``.json``), a ``.urdf`` file, a bundled
            model's name (``planar3r``) or ``example-robot-data:<path under robots/>``
            (see :func:`fictload.names.resolve_model`).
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
        ModelError: ``lock`` / ``keep`` on a DH table, or an unknown joint in them; an
            example-robot-data file that does not exist.
        FileError: ``source`` is neither a file nor a bundled model's name.
    """
    path = resolve_model(source)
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
