"""Files of a planning result: ``summary.json``, CSVs, the URDF used, and PNG figures.

Two grids, two files each, so no table mixes them:

* ``trajectory.csv`` holds the optimisation samples (``task.samples`` points, where the
  constraints are imposed), ``trajectory_dense.csv`` an evenly spaced reporting grid of
  :data:`DENSE_POINTS` points. Columns: ``t`` [s], then ``q:<joint>``, ``qd:<joint>``,
  ``qdd:<joint>``, ``tau:<joint>`` for every joint in model order (fictitious included:
  their ``tau`` is the constraint-load component), ``energy_rate`` = sum over real joints
  of tau_i^2 [N^2 m^2] (the integrand of eq. 11) or the metabolic rate [W], and with an
  end effector ``ee:x``, ``ee:y``, ``ee:z`` [m] (its point in the world) and, with a path,
  ``path:x``, ``path:y``, ``path:z`` [m] (where the path puts it at that time).
* ``constraint_loads.csv`` / ``constraint_loads_dense.csv``: ``t``,
  ``<joint>:<component>`` for every requested component (reporting frame J), then
  ``<joint>:world_<c>`` for the six world-axis components of the full wrench (moments
  about the joint origin), ``<joint>:origin_x|y|z`` [m], J's origin in the world,
  ``<joint>:quat_x|y|z|w``, J's orientation in the world (unit quaternion; the view turns
  the measured components to world axes with it), and
  ``<joint>:<source>:<component>`` for source ``gravity``, ``external`` and ``inertial``
  (inertia and velocity terms): the split of each requested component, which sums to it.

Both grids are also written as OpenSim Storage files, every digit kept
(:mod:`fictload.planning.storage`): ``motion<suffix>.sto`` (``time`` and one column per real
joint, named as the joint, which is the coordinate's name in the model ``fictload
export-osim`` writes; radians or metres) and ``constraint_loads<suffix>.sto`` (the columns
of ``constraint_loads<suffix>.csv``).

``summary.json`` also has a ``scene`` entry (gravity, external loads, end effector, path
tolerance) that :mod:`fictload.view` reads with the dense files to draw the motion.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..files import write_text_atomic
from ..mechanics.constraints import COMPONENT_INDEX
from ..mechanics.loads import ExternalLoad
from ..robot.model import RobotModel
from .costs import cost_rate, maintenance_heat
from .planner import PlanResult, effort_limits
from .storage import write_storage

DENSE_POINTS = 201
TIME_NOTE = ("wall_time_s: solver time, i.e. the multi-start's short solves "
             "(seed_solve_time_s; their iterations are solver iterations) + the full solve + "
             "any phase-1; setup_time_s: the model, the static screen and the seeds' "
             "construction (inverse kinematics, static optima)")


def report_times(result: PlanResult, dense: int = DENSE_POINTS) -> tuple[np.ndarray, list[str]]:
    """Sample times then dense-grid times [s], and which grid each belongs to."""
    task = result.task
    samples = np.linspace(0.0, task.duration, task.samples)
    grid = np.linspace(0.0, task.duration, dense)
    return np.concatenate([samples, grid]), ["sample"] * len(samples) + ["dense"] * len(grid)


def energy_rate(result: PlanResult, tau: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The cost integrand over real joints at each time, shape (N,)."""
    real = result.robot.real_indices
    heat = maintenance_heat(result.task, effort_limits(result.task, result.robot)[real])
    return cost_rate(result.task, heat, tau[:, real], qd[:, real])


def summary(result: PlanResult) -> dict:
    """The content of ``summary.json``."""
    out = {
        "status": result.status,
        "message": result.message,
        "cost": None if not np.isfinite(result.cost) else result.cost,
        "cost_kind": result.task.cost,
        "iterations": result.iterations,
        "wall_time_s": result.wall_time,
        "setup_time_s": result.setup_time,
        "seed_solve_time_s": result.seed_solve_time,
        "time_note": TIME_NOTE,
        "solver": result.solver,
        "model": str(result.task.model),
        "joints": list(result.robot.names),
        "fictitious": [{"joint": r.name, "measures": r.joint, "component": r.component,
                        "frame": r.frame} for r in result.robot.fictitious],
        "violations": result.violations,
        "seed": result.seed,
        "seeds": [s.as_dict() for s in result.seeds],
        "spline": {"degree": result.task.degree,
                   "control_points": result.task.control_points,
                   "duration": result.task.duration,
                   "values": result.control_points.tolist()},
    }
    if result.phase1 is not None:
        out["phase1"] = result.phase1.as_dict()
    if result.diagnosis is not None:
        d = result.diagnosis
        out["feasibility"] = {"feasible": d.feasible, "message": d.message(),
                              "worst_time": float(d.times[d.worst]),
                              "worst_joint": d.joints[d.worst],
                              "worst_margin": float(d.margins[d.worst]),
                              "margins": d.margins.tolist(), "times": d.times.tolist(),
                              "margins_searched": d.searched,
                              "binding_joints": d.joints}
    else:  # the key is always there: null says no static check ran (--no-check, no path)
        out["feasibility"] = None
    return out


def scene_entry(robot: RobotModel, loads: tuple[ExternalLoad, ...],
                end_effector: tuple[str, tuple[float, ...]] | None = None,
                tolerance: float | None = None) -> dict:
    """The ``scene`` entry of ``summary.json``: what a viewer needs besides the CSVs."""
    return {"gravity": np.asarray(robot.model.gravity.linear).tolist(),
            "loads": [{"link": ld.frame, "point": list(ld.point), "force": list(ld.force),
                       "moment": list(ld.moment), "frame": ld.expressed_in} for ld in loads],
            "end_effector": None if end_effector is None else
            {"link": end_effector[0], "point": list(end_effector[1])},
            "path_tolerance": tolerance}


def write_outputs(result: PlanResult, outdir: str | Path, plots: bool = True) -> list[Path]:
    """Write every output file into ``outdir`` (created); returns the paths written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    task = result.task
    info = summary(result)
    info["scene"] = scene_entry(
        result.robot, task.loads,
        None if task.end_effector is None else (task.end_effector, task.point),
        None if task.path is None else task.path.tolerance)
    written = [write_text_atomic(outdir / "summary.json", json.dumps(info, indent=2) + "\n"),
               write_text_atomic(outdir / "model.urdf", result.robot.urdf)]
    if result.status == "infeasible" and result.iterations == 0:
        if plots and result.diagnosis is not None:
            from .plots import plot_feasibility

            written.append(plot_feasibility(result, outdir / "feasibility.png"))
        return written
    times, grid = report_times(result)
    dense = times[np.array(grid) == "dense"]
    path = task.path

    def extra(t: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
        out = {}
        if task.end_effector is not None:
            out["ee"] = end_effector_points(result.robot, task.end_effector, task.point, q)
        if path is not None:
            out["path"] = path.at(t / task.duration)
        return out

    for suffix, t in (("", times[np.array(grid) == "sample"]), ("_dense", dense)):
        written += write_motion_tables(
            outdir, suffix, result, t, lambda tau, qd: energy_rate(result, tau, qd), extra)
    if plots:
        from .plots import plot_result

        written += plot_result(result, outdir, times=dense)
    return written


def write_loads_outputs(result: Any, outdir: str | Path, plots: bool = True,
                        dense: int = DENSE_POINTS) -> list[Path]:
    """The output folder of a recorded motion's loads (:mod:`fictload.planning.recorded`):
    the same files as a plan's, ``trajectory.csv`` at the recorded times."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    robot, rec = result.robot, result.recording
    info = {"status": "recorded motion", "motion": rec.source, "method": result.profiles.method,
            "samples": len(rec.times), "model": robot.model.name, "joints": list(robot.names),
            "fictitious": [{"joint": r.name, "measures": r.joint, "component": r.component,
                            "frame": r.frame} for r in robot.fictitious],
            "scene": scene_entry(robot, result.loads, result.end_effector)}
    written = [write_text_atomic(outdir / "summary.json", json.dumps(info, indent=2) + "\n"),
               write_text_atomic(outdir / "model.urdf", robot.urdf)]
    tool = result.end_effector

    def extra(t: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
        return {"ee": end_effector_points(robot, tool[0], tool[1], q)} if tool else {}

    grid = np.linspace(rec.times[0], rec.times[-1], dense)
    for suffix, t in (("", rec.times), ("_dense", grid)):
        written += write_motion_tables(outdir, suffix, result, t, None, extra)
    if plots:
        from .plots import plot_result

        written += plot_result(result, outdir, times=grid)
    return written


def end_effector_points(robot: RobotModel, frame: str, point: tuple[float, ...],
                        q: np.ndarray) -> np.ndarray:
    """World position of a point on a link over time [m], (N, 3)."""
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(frame)
    out = np.empty((len(q), 3))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = data.oMf[fid].act(np.asarray(point, dtype=float))
    return out


def write_motion_tables(outdir: Path, suffix: str, source: Any, times: np.ndarray,
                        rate: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                        extra: Callable[[np.ndarray, np.ndarray], dict[str, np.ndarray]]
                        | None = None) -> list[Path]:
    """``trajectory<suffix>.csv`` and ``constraint_loads<suffix>.csv`` at ``times``.

    Args:
        outdir: Existing folder.
        suffix: ``""`` or ``"_dense"``.
        source: A result with ``robot``, ``motion(t)``, ``torques(t)`` and
            ``constraint_loads(t)`` (a :class:`PlanResult` or a recorded motion's loads).
        times: Times [s], shape (N,).
        rate: ``(tau, qd) -> energy_rate`` (N,), or ``None`` for no such column.
        extra: ``(t, q) -> {prefix: (N, 3) points}`` written as ``prefix:x|y|z``.
    """
    columns = motion_columns(source, times, rate, extra)
    written = [_write_columns(outdir / f"trajectory{suffix}.csv", columns)]
    robot = source.robot
    real = [robot.names[i] for i in robot.real_indices]
    written.append(write_storage(outdir / f"motion{suffix}.sto",
                                 {"time": times, **{n: columns[f"q:{n}"] for n in real}},
                                 "Coordinates"))
    if robot.fictitious:
        loads = load_columns(source, times)
        written.append(_write_columns(outdir / f"constraint_loads{suffix}.csv",
                                      {"t": times[:, None], **loads}))
        written.append(write_storage(outdir / f"constraint_loads{suffix}.sto",
                                     {"time": times, **loads}, "ConstraintLoads"))
    return written


def motion_columns(source: Any, times: np.ndarray,
                   rate: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                   extra: Callable[[np.ndarray, np.ndarray], dict[str, np.ndarray]]
                   | None = None) -> dict[str, np.ndarray]:
    """Columns of ``trajectory*.csv`` (name -> (N, 1) values); see the module docstring."""
    q, qd, qdd = source.motion(times)
    tau = source.torques(times)
    columns = {"t": times[:, None]}
    for key, values in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        columns.update({f"{key}:{n}": values[:, [i]] for i, n in enumerate(source.robot.names)})
    if rate is not None:
        columns["energy_rate"] = rate(tau, qd)[:, None]
    for prefix, points in (extra(times, q) if extra else {}).items():
        columns.update({f"{prefix}:{c}": points[:, [i]] for i, c in enumerate("xyz")})
    return columns


def load_columns(source: Any, times: np.ndarray) -> dict[str, np.ndarray]:
    """Columns of ``constraint_loads*.csv`` without ``t``; see the module docstring."""
    columns = {}
    for joint, jl in source.constraint_loads(times).items():
        columns.update({f"{joint}:{c}": jl.values[:, [k]] for k, c in enumerate(jl.components)})
        columns.update({f"{joint}:world_{c}": jl.wrench_world[:, [k]]
                        for k, c in enumerate(("fx", "fy", "fz", "mx", "my", "mz"))})
        columns.update({f"{joint}:origin_{c}": jl.frames[:, k, 3:4] for k, c in enumerate("xyz")})
        quaternions = np.array([pin.Quaternion(frame[:3, :3]).coeffs() for frame in jl.frames])
        columns.update({f"{joint}:quat_{c}": quaternions[:, [k]] for k, c in enumerate("xyzw")})
        columns.update({f"{joint}:{source_name}:{c}": part[:, [COMPONENT_INDEX[c]]]
                        for source_name, part in jl.by_source.items() for c in jl.components})
    return columns


def write_loads_csv(source: Any, path: str | Path) -> Path:
    """One table at the recorded times: ``t``, ``tau:<joint>`` for every joint, then the
    columns of ``constraint_loads.csv``."""
    times = source.times
    tau = source.torques(times)
    columns = {"t": times[:, None],
               **{f"tau:{n}": tau[:, [i]] for i, n in enumerate(source.robot.names)},
               **load_columns(source, times)}
    return _write_columns(Path(path), columns)


def _write_columns(path: Path, columns: dict[str, np.ndarray]) -> Path:
    data = np.hstack(list(columns.values()))
    rows = [[f"{row[0]:.6f}", *(f"{v:.10g}" for v in row[1:])] for row in data]
    return write_text_atomic(path, _csv(list(columns), rows))


def _csv(header: list[str], rows: list[list[str]]) -> str:
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buffer.getvalue()
