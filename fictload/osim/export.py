"""``fictload export-osim``: a model, or a task's model and loads, as OpenSim files.

The command line decides by content whether its argument is a model or a task (as
``fictload verify`` does): a DH table, extended table
or URDF (file, bundled name or ``example-robot-data:<path>``) is exported as
``OUT.osim``; a task file also gives its external loads, written next to it as
``OUT_loads.xml`` (OpenSim ``ExternalLoads``) and ``OUT_loads.mot`` (their data over the
task's duration). ``loads`` (a YAML file with ``loads:`` as in a task) does the same for a
model.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import UsageError
from ..files import check_writable
from .external_loads import write_external_loads
from .model import OsimExport, write_osim

LOADS_SPAN = 1000.0
"""Duration [s] of the loads' data rows when no task says one (the loads are constant)."""


@dataclass(frozen=True)
class ExportedFiles:
    """What :func:`export_osim` wrote.

    Attributes:
        model: The ``.osim`` file.
        export: Its content and structure.
        loads: ``(xml, mot)`` of the external loads, or ``None``.
    """

    model: Path
    export: OsimExport
    loads: tuple[Path, Path] | None = None


def _source(path: Path, task: bool):
    """``(original model, loads, duration or None)`` of a model or task file."""
    from ..planning.task import load_task, task_models
    from ..robot.loading import load_models

    if task:
        loaded = load_task(path)
        return task_models(loaded)[1], tuple(loaded.loads), float(loaded.duration)
    return load_models(path)[1], (), None


def export_osim(source: str | os.PathLike, output: str | os.PathLike, *, task: bool = False,
                loads_file: str | os.PathLike | None = None, actuators: bool = True,
                gravity: tuple[float, float, float] | None = None) -> ExportedFiles:
    """Write ``output`` (``.osim``) and, with loads, ``<output stem>_loads.xml|.mot``.

    Args:
        source: Model file (or ``example-robot-data:<path>``), or a task file.
        output: The ``.osim`` file to write.
        task: ``source`` is a task: export its model and its loads.
        loads_file: YAML with ``loads:``, for a model (a task brings its own).
        actuators: Add a ``CoordinateActuator`` per coordinate.
        gravity: Override the model's gravity [m/s^2].

    Raises:
        UsageError: Loads given twice, or the output is not writable.
        ConversionError: The model cannot be expressed in OpenSim.
    """
    import numpy as np
    import pinocchio as pin

    from ..names import mesh_package_dirs
    from ..planning.recorded import read_loads

    output = Path(output)
    if output.suffix.lower() != ".osim":
        raise UsageError(f"{output}: the model file must end in .osim")
    check_writable(output)
    from ..names import resolve_model, resolve_task

    path = resolve_task(source) if task else resolve_model(source)
    robot, loads, duration = _source(path, task)
    if loads_file is not None:
        if loads:
            raise UsageError(f"{path}: the task has its own loads; --loads is for a model")
        loads = read_loads(loads_file)
    if gravity is not None:
        robot.model.gravity = pin.Motion(np.array(gravity, dtype=float), np.zeros(3))
    loads_path = output.with_name(f"{output.stem}_loads.xml") if loads else None
    if loads_path is not None:
        check_writable(loads_path)
    base = path.parent if Path(path).suffix.lower() == ".urdf" else None
    export = write_osim(robot, output, source=str(path), actuators=actuators,
                        package_dirs=mesh_package_dirs(), base_dir=base)
    written = None
    if loads_path is not None:
        span = (0.0, duration if duration is not None else LOADS_SPAN)
        written = write_external_loads(tuple(loads), export.bodies, loads_path, span,
                                       source=str(path))
    return ExportedFiles(output, export, written)
