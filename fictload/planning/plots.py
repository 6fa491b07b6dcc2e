"""PNG figures of planning results (matplotlib, Agg backend).

Like the paper's Figs. 7–9, 11 and 16: motion snapshots, joint profiles, torques with
their limits, constraint loads, and the end-effector path; plus the static feasibility
margins of ``fictload check``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin

from .planner import PlanResult, effort_limits


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def chain_points(result: PlanResult, q: np.ndarray) -> np.ndarray:
    """World positions of the joint origins and the end effector, (N, m, 3)."""
    robot = result.robot
    model, data = robot.model, robot.model.createData()
    frames = [f"{n}_link" for n in robot.names if model.existFrame(f"{n}_link")]
    if robot.table is None:
        frames = [model.frames[i].name for i in range(len(model.frames))
                  if model.frames[i].type == pin.FrameType.BODY]
    ids = [model.getFrameId("base_link")] if model.existFrame("base_link") else []
    ids += [model.getFrameId(f) for f in frames]
    out = np.empty((len(q), len(ids), 3))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = [data.oMf[i].translation for i in ids]
    return out


def _plane(points: np.ndarray) -> tuple[int, int]:
    """The two world axes with the largest spread (a planar arm's plane)."""
    spread = np.ptp(points.reshape(-1, 3), axis=0)
    first, second = np.argsort(spread)[::-1][:2]
    return int(min(first, second)), int(max(first, second))


def plot_result(result: PlanResult, outdir: Path, times: np.ndarray) -> list[Path]:
    """All figures of a result; returns the files written."""
    outdir = Path(outdir)
    robot, task = result.robot, result.task
    real = robot.real_indices
    names = [robot.names[i] for i in real]
    q, _, _ = result.motion(times)
    tau = result.torques(times)
    written = []

    fig, ax = plt.subplots(figsize=(7, 4))
    for i, name in zip(real, names, strict=True):
        ax.plot(times, q[:, i], label=name)
    ax.set(xlabel="time [s]", ylabel="joint value [rad or m]", title="Joint profiles")
    ax.legend(ncol=3, fontsize=8)
    ax.grid(alpha=0.3)
    written.append(_save(fig, outdir / "joint_profiles.png"))

    effort = effort_limits(task, robot)
    fig, axes = plt.subplots(len(real), 1, figsize=(7, 1.8 * len(real) + 0.6), sharex=True,
                             squeeze=False)
    for ax, i, name in zip(axes[:, 0], real, names, strict=True):
        ax.plot(times, tau[:, i], color="C0")
        if np.isfinite(effort[i]):
            for sign in (1, -1):
                ax.axhline(sign * effort[i], color="C3", ls="--", lw=1)
        ax.set_ylabel(f"{name} [N m]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_title("Actuator torques (dashed: limits)")
    axes[-1, 0].set_xlabel("time [s]")
    written.append(_save(fig, outdir / "torques.png"))

    if robot.fictitious:
        loads = result.constraint_loads(times)
        fig, ax = plt.subplots(figsize=(7, 4))
        for joint, jl in loads.items():
            for k, comp in enumerate(jl.components):
                unit = "N" if comp.startswith("f") else "N m"
                ax.plot(times, jl.values[:, k], label=f"{joint} {comp} [{unit}] ({jl.frame})")
        ax.set(xlabel="time [s]", ylabel="constraint load", title="Joint constraint loads "
               "(fictitious-joint forces)")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        written.append(_save(fig, outdir / "constraint_loads.png"))

    points = chain_points(result, q)
    if task.path is not None:
        fig, ax = plt.subplots(figsize=(6, 5))
        i, j = _plane(points)
        snaps = np.linspace(0, len(times) - 1, 9).astype(int)
        for n, k in enumerate(snaps):
            shade = 0.25 + 0.75 * n / (len(snaps) - 1)
            ax.plot(points[k, :, i], points[k, :, j], "-o", color=(0.1, 0.3, shade), ms=3,
                    lw=1.5, alpha=0.8)
        tip = result_tip(result, q)
        ax.plot(tip[:, i], tip[:, j], color="C1", lw=2, label="end effector")
        path = task.path.at(times / task.duration)
        ax.plot(path[:, i], path[:, j], "k--", lw=1, label="path")
        ax.set(xlabel=f"{'xyz'[i]} [m]", ylabel=f"{'xyz'[j]} [m]", aspect="equal",
               title="Motion snapshots and end-effector path")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        written.append(_save(fig, outdir / "motion.png"))
    return written


def result_tip(result: PlanResult, q: np.ndarray) -> np.ndarray:
    """End-effector point over time [m], (N, 3)."""
    task, robot = result.task, result.robot
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(task.end_effector)
    out = np.empty((len(q), 3))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = data.oMf[fid].act(np.asarray(task.point, dtype=float))
    return out


def plot_feasibility(result: PlanResult, path: Path) -> Path:
    """Best static torque-limit margin along the path."""
    d = result.diagnosis
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(d.times, 100 * d.margins, "-o", ms=3)
    ax.axhline(0, color="C3", ls="--", lw=1)
    k = d.worst
    ax.annotate(f"{d.joints[k]}: {100 * d.margins[k]:.2f} %", (d.times[k], 100 * d.margins[k]),
                textcoords="offset points", xytext=(-80, 10))
    ax.set(xlabel="time [s]", ylabel="best static margin [%]",
           title="Static torque-limit margin along the path (< 0: infeasible)")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def plot_constraint_component(result: PlanResult, joint: str, component: str,
                              path: Path) -> Path:
    """One constraint-load component over time (like the paper's Fig. 16)."""
    t = np.linspace(0.0, result.task.duration, 201)
    loads = result.constraint_loads(t)[joint]
    k = loads.components.index(component)
    unit = "N" if component.startswith("f") else "N m"
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, loads.values[:, k])
    ax.set(xlabel="time [s]", ylabel=f"{joint} {component} [{unit}]",
           title=f"Constraint load {component} at {joint} ({loads.frame} frame)")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def plot_stick_figure(result: PlanResult, path: Path, snapshots: int = 6) -> Path:
    """3-D posture sequence: the chain's joint origins at a few instants."""
    t = np.linspace(0.0, result.task.duration, snapshots)
    points = chain_points(result, result.motion(t)[0])
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    for n in range(snapshots):
        shade = 0.2 + 0.8 * n / max(snapshots - 1, 1)
        p = points[n]
        ax.plot(p[:, 0], p[:, 2], p[:, 1], "-o", ms=2, color=(0.1, 0.3, shade),
                label=f"t = {t[n]:.2f} s")
    if result.task.path is not None:
        line = result.task.path.at(np.linspace(0, 1, 50))
        ax.plot(line[:, 0], line[:, 2], line[:, 1], "k--", lw=1, label="path")
    ax.set(xlabel="x [m]", ylabel="z [m]", zlabel="y (up) [m]", title="Posture sequence")
    ax.legend(fontsize=7)
    return _save(fig, Path(path))
