"""What a 3-D view of a motion shows, gathered from a result or from its output folder.

A :class:`Scene` is plain arrays: the robot's URDF (with visual geometry), its configuration
over time, the arrows to draw (external loads; constraint force and moment at each measured
joint), the end-effector trace and path, and the readout values. :func:`scene_from_result`
builds it in memory from a :class:`~fictload.planning.planner.PlanResult` or a recorded
motion's loads; :func:`scene_from_outdir` from the files ``fictload plan`` / ``fictload
loads`` write (``summary.json``'s ``scene`` entry, ``model.urdf``, the dense CSVs), so both
give the same picture.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import UsageError
from ..mechanics.constraints import COMPONENT_INDEX
from ..mechanics.loads import ExternalLoad
from ..names import mesh_package_dirs

FRAMES = 101
"""Animation frames of a scene built from a result (times evenly spaced)."""


@dataclass(frozen=True, eq=False)
class ArrowTrack:
    """One arrow over time: a force [N] or a moment [N m] acting at a moving point.

    Attributes:
        name: Node name in the viewer (unique).
        kind: ``"force"`` or ``"moment"`` (drawn double-headed).
        group: ``"external"`` or ``"constraint"``.
        origins: Points of action in the world [m], shape (N, 3).
        vectors: World components [N or N m], shape (N, 3).
    """

    name: str
    kind: str
    group: str
    origins: np.ndarray
    vectors: np.ndarray


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything a view draws.

    Attributes:
        title: One line shown above the view.
        urdf: URDF text of the model (visual geometry included).
        times: Animation times [s], shape (N,).
        q: Joint configurations in the URDF model's order, shape (N, nq).
        gravity: World gravity [m/s^2], shape (3,); the view turns it to point down.
        arrows: Arrows to draw.
        readouts: Per measured joint, ``(labels, values (N, k))`` shown as text.
        tip: End-effector point over time [m], shape (N, 3), or ``None``.
        path: Planned end-effector path [m], shape (N, 3), or ``None``.
        tolerance: Path tolerance (tube radius) [m], or ``None``.
        package_dirs: Folders that ``package://`` mesh paths of the URDF resolve against.
    """

    title: str
    urdf: str
    times: np.ndarray
    q: np.ndarray
    gravity: np.ndarray
    arrows: tuple[ArrowTrack, ...]
    readouts: dict[str, tuple[list[str], np.ndarray]]
    tip: np.ndarray | None = None
    path: np.ndarray | None = None
    tolerance: float | None = None
    package_dirs: tuple[str, ...] = ()


def external_tracks(model: pin.Model, loads: tuple[ExternalLoad, ...],
                    q: np.ndarray) -> list[ArrowTrack]:
    """World point and force / moment of each external load over time."""
    data = model.createData()
    out = []
    for i, load in enumerate(loads):
        if not model.existFrame(load.frame):
            raise UsageError(f"external load {i}: no link '{load.frame}' in the model")
        fid = model.getFrameId(load.frame)
        points, forces, moments = (np.empty((len(q), 3)) for _ in range(3))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(model, data, qk)
            pose = data.oMf[fid]
            points[k] = pose.act(np.asarray(load.point))
            rot = pose.rotation if load.expressed_in == "local" else np.eye(3)
            forces[k], moments[k] = rot @ load.force, rot @ load.moment
        if np.any(forces):
            out.append(ArrowTrack(f"load{i}_force", "force", "external", points, forces))
        if np.any(moments):
            out.append(ArrowTrack(f"load{i}_moment", "moment", "external", points, moments))
    return out


def measured_wrench(components: tuple[str, ...] | list[str], values: np.ndarray,
                    rotations: np.ndarray) -> np.ndarray:
    """World-axis wrench of the measured components only (the others are not known).

    Args:
        components: Measured component names (``fx`` ... ``mz``), shape (k,).
        values: Their values in the reporting frame J [N or N m], shape (N, k).
        rotations: J's orientation in the world, shape (N, 3, 3).

    Returns:
        ``[fx, fy, fz, mx, my, mz]`` in world axes (moment about J's origin), shape (N, 6):
        the measured components rotated to the world, every other component zero.
    """
    local = np.zeros((len(values), 6))
    for k, name in enumerate(components):
        local[:, COMPONENT_INDEX[name]] = values[:, k]
    return np.concatenate([np.einsum("nij,nj->ni", rotations, local[:, :3]),
                           np.einsum("nij,nj->ni", rotations, local[:, 3:])], axis=1)


def constraint_tracks(joint: str, components: tuple[str, ...] | list[str],
                      origins: np.ndarray, wrench_world: np.ndarray) -> list[ArrowTrack]:
    """Force and moment arrows of one joint's measured constraint components.

    Args:
        joint: Joint name.
        components: Measured components; a force arrow needs one of ``fx fy fz``, a moment
            arrow one of ``mx my mz`` (a joint's motor torque is not a constraint moment).
        origins: J's origin in the world [m], shape (N, 3).
        wrench_world: Measured wrench in world axes (:func:`measured_wrench`), shape (N, 6).
    """
    out = []
    if any(c.startswith("f") for c in components):
        out.append(ArrowTrack(f"{joint}_force", "force", "constraint", origins,
                              wrench_world[:, :3]))
    if any(c.startswith("m") for c in components):
        out.append(ArrowTrack(f"{joint}_moment", "moment", "constraint", origins,
                              wrench_world[:, 3:]))
    return out


def readout(components: tuple[str, ...] | list[str],
            values: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Readout rows of one joint: the measured components, then the magnitude of the
    measured force and of the measured moment (``|F|`` with all three force components,
    else e.g. ``|(fx, fy)|``)."""
    labels = [f"{c} [{'N' if c.startswith('f') else 'N m'}]" for c in components]
    columns = [values]
    for kind, unit in (("f", "N"), ("m", "N m")):
        part = [k for k, c in enumerate(components) if c.startswith(kind)]
        if not part:
            continue
        names = [components[k] for k in part]
        label = (kind.upper() if len(part) == 3 else f"({', '.join(names)})")
        labels.append(f"|{label}| [{unit}]")
        columns.append(np.linalg.norm(values[:, part], axis=1)[:, None])
    return labels, np.hstack(columns)


def scene_from_result(result: Any, frames: int = FRAMES, title: str | None = None) -> Scene:
    """Scene of a :class:`PlanResult` or a recorded motion's loads, in memory."""
    robot = result.robot
    task = getattr(result, "task", None)
    start, stop = ((0.0, float(task.duration)) if task is not None
                   else (float(result.times[0]), float(result.times[-1])))
    times = np.linspace(start, stop, frames)
    q = result.motion(times)[0]
    loads = tuple(task.loads if task is not None else result.loads)
    arrows = external_tracks(robot.model, loads, q)
    readouts = {}
    for joint, jl in (result.constraint_loads(times) if robot.fictitious else {}).items():
        world = measured_wrench(jl.components, jl.values, jl.frames[:, :3, :3])
        arrows += constraint_tracks(joint, jl.components, jl.frames[:, :3, 3], world)
        readouts[joint] = readout(jl.components, jl.values)
    tip = path = tolerance = None
    tool = ((task.end_effector, task.point) if task is not None and task.end_effector
            else getattr(result, "end_effector", None))
    if tool is not None:
        from ..planning.outputs import end_effector_points

        tip = end_effector_points(robot, tool[0], tool[1], q)
    if task is not None and task.path is not None:
        path, tolerance = task.path.at(times / task.duration), task.path.tolerance
    status = getattr(result, "status", "recorded motion")
    return Scene(title=title or f"{robot.model.name}: {status}", urdf=robot.urdf,
                 times=times, q=q, gravity=np.asarray(robot.model.gravity.linear),
                 arrows=tuple(arrows), readouts=readouts, tip=tip, path=path,
                 tolerance=tolerance, package_dirs=mesh_package_dirs())


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    try:
        with path.open(newline="") as handle:
            rows = list(csv.reader(handle))
        return rows[0], np.array(rows[1:], dtype=float)
    except (OSError, IndexError, ValueError) as exc:
        raise UsageError(f"{path}: cannot read the table ({exc})") from None


def _rotations(quaternions: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions ``(x, y, z, w)``, shape (N, 4)."""
    return np.array([pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
                     for x, y, z, w in quaternions])


def scene_from_outdir(outdir: str | Path, title: str | None = None) -> Scene:
    """Scene of an output folder of ``fictload plan`` or ``fictload loads``.

    Raises:
        UsageError: A file is missing or does not have the expected columns.
    """
    outdir = Path(outdir)
    summary_path = outdir / "summary.json"
    try:
        summary = json.loads(summary_path.read_text())
        entry = summary["scene"]
        urdf = (outdir / "model.urdf").read_text()
    except (OSError, KeyError, json.JSONDecodeError) as exc:
        raise UsageError(f"{outdir}: not a fictload result folder with a scene (missing "
                         f"{exc}); rerun fictload plan or fictload loads") from None
    model = pin.buildModelFromXML(urdf)
    header, table = _read_csv(outdir / "trajectory_dense.csv")
    column = {name: i for i, name in enumerate(header)}
    names = [model.names[j] for j in range(1, model.njoints)]
    try:
        q = table[:, [column[f"q:{n}"] for n in names]]
    except KeyError as exc:
        raise UsageError(f"{outdir / 'trajectory_dense.csv'}: no column {exc} of the "
                         "model's joints") from None
    times = table[:, column["t"]]
    loads = tuple(ExternalLoad(d["link"], d["point"], d["force"], d["moment"], d["frame"])
                  for d in entry["loads"])
    arrows = external_tracks(model, loads, q)
    readouts = {}
    loads_path = outdir / "constraint_loads_dense.csv"
    if loads_path.exists():
        lheader, ltable = _read_csv(loads_path)
        joints = dict.fromkeys(h.split(":")[0] for h in lheader[1:])
        for joint in joints:
            def cols(keys: list[str], joint: str = joint) -> np.ndarray:
                missing = [k for k in keys if f"{joint}:{k}" not in lheader]
                if missing:
                    raise UsageError(f"{loads_path}: no column {joint}:{missing[0]} (an "
                                     "older fictload wrote it); rerun fictload plan or "
                                     "fictload loads")
                return ltable[:, [lheader.index(f"{joint}:{k}") for k in keys]]

            measured = [h.split(":", 1)[1] for h in lheader[1:] if h.startswith(f"{joint}:")
                        and h.split(":", 1)[1] in COMPONENT_INDEX]
            origins = cols(["origin_x", "origin_y", "origin_z"])
            rotations = _rotations(cols(["quat_x", "quat_y", "quat_z", "quat_w"]))
            world = measured_wrench(measured, cols(measured), rotations)
            arrows += constraint_tracks(joint, measured, origins, world)
            readouts[joint] = readout(measured, cols(measured))
    tip = path = None
    if "ee:x" in column:
        tip = table[:, [column[f"ee:{c}"] for c in "xyz"]]
    if "path:x" in column:
        path = table[:, [column[f"path:{c}"] for c in "xyz"]]
    return Scene(title=title or f"{model.name}: {summary.get('status', 'result')}",
                 urdf=urdf, times=times, q=q, gravity=np.asarray(entry["gravity"]),
                 arrows=tuple(arrows), readouts=readouts, tip=tip, path=path,
                 tolerance=entry.get("path_tolerance"), package_dirs=mesh_package_dirs())
