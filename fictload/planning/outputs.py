"""Files of a planning result: ``summary.json``, CSVs, the URDF used, and PNG figures.

``trajectory.csv`` columns: ``t``, ``grid`` (``sample`` for the optimisation samples,
``dense`` for the evenly spaced reporting grid), then ``q:<joint>``, ``qd:<joint>``,
``qdd:<joint>``, ``tau:<joint>`` for every joint in model order (fictitious included:
their ``tau`` is the constraint-load component), and ``energy_rate`` = sum over real
joints of tau_i^2 [N^2 m^2] (the integrand of eq. 11) or of the metabolic rate [W].

``constraint_loads.csv``: ``t``, ``grid``, ``<joint>:<component>`` for every requested
component (reporting frame J), then ``<joint>:world_<c>`` for the six world-axis
components of the full wrench (moments about the joint origin).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ..files import write_text_atomic
from .costs import cost_rate, maintenance_heat
from .planner import PlanResult, effort_limits

DENSE_POINTS = 201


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
                              "binding_joints": d.joints}
    else:  # the key is always there: null says no static check ran (--no-check, no path)
        out["feasibility"] = None
    return out


def write_outputs(result: PlanResult, outdir: str | Path, plots: bool = True) -> list[Path]:
    """Write every output file into ``outdir`` (created); returns the paths written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    path = outdir / "summary.json"
    write_text_atomic(path, json.dumps(summary(result), indent=2) + "\n")
    written.append(path)
    path = outdir / "model.urdf"
    write_text_atomic(path, result.robot.urdf)
    written.append(path)
    if result.status == "infeasible" and result.iterations == 0:
        if plots and result.diagnosis is not None:
            from .plots import plot_feasibility

            written.append(plot_feasibility(result, outdir / "feasibility.png"))
        return written
    times, grid = report_times(result)
    q, qd, qdd = result.motion(times)
    tau = result.torques(times)
    names = result.robot.names
    header = ["t", "grid", *(f"{k}:{n}" for k in ("q", "qd", "qdd", "tau") for n in names),
              "energy_rate"]
    rate = energy_rate(result, tau, qd)
    rows = [[f"{t:.6f}", g, *(f"{v:.10g}" for v in np.concatenate([a, b, c, d])), f"{r:.10g}"]
            for t, g, a, b, c, d, r in zip(times, grid, q, qd, qdd, tau, rate, strict=True)]
    path = outdir / "trajectory.csv"
    write_text_atomic(path, _csv(header, rows))
    written.append(path)
    loads = result.constraint_loads(times) if result.robot.fictitious else {}
    if loads:
        header = ["t", "grid"]
        columns = []
        for joint, jl in loads.items():
            header += [f"{joint}:{c}" for c in jl.components]
            header += [f"{joint}:world_{c}" for c in ("fx", "fy", "fz", "mx", "my", "mz")]
            columns += [jl.values, jl.wrench_world]
        data = np.hstack(columns)
        rows = [[f"{t:.6f}", g, *(f"{v:.10g}" for v in row)]
                for t, g, row in zip(times, grid, data, strict=True)]
        path = outdir / "constraint_loads.csv"
        write_text_atomic(path, _csv(header, rows))
        written.append(path)
    if plots:
        from .plots import plot_result

        written += plot_result(result, outdir, times=times[len(times) - DENSE_POINTS:])
    return written


def _csv(header: list[str], rows: list[list[str]]) -> str:
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buffer.getvalue()
