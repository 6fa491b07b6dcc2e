"""PNG figures of motions and their loads (matplotlib, Agg backend).

Like the paper's Figs. 7-9, 11 and 16: joint profiles, torques with their limits,
constraint loads, and the motion (snapshots and end-effector path); plus the static
feasibility margins of ``fictload check``. They read at 3 and at 21 joints:

* many joints are split into panels by body part (the joint name without its last
  ``_<suffix>``: ``spine1``, ``shoulder``, ``right_elbow``...), each with a few distinct
  colours and its legend outside the axes; torques get one small panel per joint in a grid
  that fits a page;
* the motion is drawn in its plane when it is planar, else in 3-D, always with gravity up,
  each snapshot from the base to the tool point and labelled with its time;
* every axis has a unit; "dashed: limits" is only said where limits are drawn.

Every function takes a :class:`~fictload.planning.planner.PlanResult` or a recorded
motion's :class:`~fictload.planning.recorded.MotionLoads`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin

from .planner import effort_limits

PANEL_JOINTS = 8
"""Up to this many joints share one panel; more are split by body part."""


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _unit(robot, index: int, kind: str) -> str:
    prismatic = robot.model.joints[int(index) + 1].shortname().endswith(("PX", "PY", "PZ",
                                                                     "PrismaticUnaligned"))
    return {("q", False): "rad", ("q", True): "m", ("tau", False): "N m",
            ("tau", True): "N"}[(kind, prismatic)]


def _span(result: Any) -> tuple[float, float]:
    """First and last time of a result [s]."""
    if hasattr(result, "task"):
        return 0.0, float(result.task.duration)
    return float(result.times[0]), float(result.times[-1])


def _limits(result: Any) -> np.ndarray:
    if hasattr(result, "task"):
        return effort_limits(result.task, result.robot)
    return np.asarray(result.robot.effort, dtype=float)


def _end_effector(result: Any) -> tuple[str, tuple[float, ...]] | None:
    task = getattr(result, "task", None)
    if task is not None:
        return None if task.end_effector is None else (task.end_effector, task.point)
    return result.end_effector


def _path(result: Any, times: np.ndarray) -> np.ndarray | None:
    task = getattr(result, "task", None)
    if task is None or task.path is None:
        return None
    return task.path.at(times / task.duration)


def body_parts(names: list[str]) -> dict[str, list[int]]:
    """Joint indices grouped by body part (name without its last ``_suffix``), in order.

    Up to :data:`PANEL_JOINTS` joints, or names without parts, form one group ``""``.
    """
    if len(names) <= PANEL_JOINTS:
        return {"": list(range(len(names)))}
    groups: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        groups.setdefault(name.rsplit("_", 1)[0] if "_" in name else name, []).append(i)
    if len(groups) == len(names):  # no shared parts: chunks of PANEL_JOINTS
        return {f"joints {k + 1}-{min(k + PANEL_JOINTS, len(names))}":
                list(range(k, min(k + PANEL_JOINTS, len(names))))
                for k in range(0, len(names), PANEL_JOINTS)}
    return groups


def _grid(n: int) -> tuple[int, int]:
    """Rows and columns of a page-shaped grid of n panels."""
    cols = 1 if n <= 3 else 2 if n <= 8 else 3 if n <= 15 else 4
    return math.ceil(n / cols), cols


def _panels(n: int, width: float, height: float, sharex: bool = True):
    rows, cols = _grid(n)
    fig, axes = plt.subplots(rows, cols, figsize=(width, height * rows + 0.8),
                             sharex=sharex, squeeze=False, layout="constrained")
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes.flat[:n], axes


def plot_joint_profiles(result: Any, times: np.ndarray, path: Path) -> Path:
    """Joint values over time, one panel per body part, legends outside."""
    robot = result.robot
    real = list(robot.real_indices)
    names = [robot.names[i] for i in real]
    q = result.motion(times)[0]
    groups = body_parts(names)
    fig, panels, _ = _panels(len(groups), 11 if len(groups) > 1 else 8, 2.3)
    for ax, (part, members) in zip(panels, groups.items(), strict=True):
        colours = plt.cm.tab10(np.arange(len(members)) % 10)
        units = set()
        for colour, k in zip(colours, members, strict=True):
            i = real[k]
            unit = _unit(robot, i, "q")
            units.add(unit)
            ax.plot(times, q[:, i], color=colour, label=f"{names[k]} [{unit}]")
        ax.set_ylabel(f"{part or 'joint value'} [{' or '.join(sorted(units))}]")
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(f"Joint profiles ({len(names)} joints)")
    return _save(fig, path)


def plot_torques(result: Any, times: np.ndarray, path: Path) -> Path:
    """Actuator torque of each real joint in its own panel, with its limits if any."""
    robot = result.robot
    real = list(robot.real_indices)
    tau = result.torques(times)
    effort = _limits(result)
    limited = [i for i in real if np.isfinite(effort[i])]
    fig, panels, _ = _panels(len(real), 11 if len(real) > 3 else 7, 1.7)
    for ax, i in zip(panels, real, strict=True):
        ax.plot(times, tau[:, i], color="C0")
        if np.isfinite(effort[i]):
            for sign in (1, -1):
                ax.axhline(sign * effort[i], color="C3", ls="--", lw=1)
        ax.set_title(robot.names[i], fontsize=9, loc="left")
        ax.set_ylabel(f"torque [{_unit(robot, i, 'tau')}]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for ax in list(panels)[-_grid(len(real))[1]:]:
        ax.set_xlabel("time [s]", fontsize=8)
        ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(f"Actuator torques ({limits_note(len(limited), len(real))})")
    return _save(fig, path)


def limits_note(limited: int, joints: int) -> str:
    """What a torque figure's title says about limits: only what it draws."""
    if not limited:
        return "no torque limits in this task"
    if limited == joints:
        return "dashed: limits"
    return f"dashed: limits ({limited} of {joints} joints limited)"


def plot_constraint_loads(result: Any, times: np.ndarray, path: Path) -> Path:
    """Measured constraint-load components per joint: forces [N] and moments [N m] apart."""
    loads = result.constraint_loads(times)
    kinds = [(joint, kind) for joint, jl in loads.items() for kind in ("f", "m")
             if any(c.startswith(kind) for c in jl.components)]
    fig, panels, _ = _panels(len(kinds), 8 if len(kinds) <= 3 else 11, 2.6)
    for ax, (joint, kind) in zip(panels, kinds, strict=True):
        jl = loads[joint]
        for k, comp in enumerate(jl.components):
            if comp.startswith(kind):
                ax.plot(times, jl.values[:, k], label=comp)
        _load_axes(ax, jl, kind)
    fig.suptitle("Joint constraint loads (fictitious-joint forces)")
    return _save(fig, path)


def _load_axes(ax, loads: Any, kind: str) -> None:
    """Labels of a constraint-load panel: forces (``kind`` "f") [N] or moments [N m]."""
    unit = "N" if kind == "f" else "N m"
    ax.set(xlabel="time [s]", ylabel=f"{'force' if kind == 'f' else 'moment'} [{unit}]",
           title=f"{loads.joint} ({loads.frame} frame J)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)


def plot_result(result: Any, outdir: Path, times: np.ndarray) -> list[Path]:
    """All figures of a result; returns the files written."""
    outdir = Path(outdir)
    written = [plot_joint_profiles(result, times, outdir / "joint_profiles.png"),
               plot_torques(result, times, outdir / "torques.png")]
    if result.robot.fictitious:
        written.append(plot_constraint_loads(result, times, outdir / "constraint_loads.png"))
    written.append(plot_motion(result, outdir / "motion.png"))
    return written


def chain_points(result: Any, q: np.ndarray) -> np.ndarray:
    """World positions of the joint origins and the tool point, (N, m, 3).

    The chain runs from the base through every joint frame (in order, fictitious frames
    included: they sit on the chain) to the end-effector point (a result without one ends
    at the last link).
    """
    robot = result.robot
    model, data = robot.model, robot.model.createData()
    tool = _end_effector(result)
    fid = robot.frame_id(tool[0]) if tool else None
    point = np.asarray(tool[1] if tool else (0.0, 0.0, 0.0), dtype=float)
    base = model.getFrameId("base_link") if model.existFrame("base_link") else None
    out = []
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        pts = [data.oMf[base].translation] if base is not None else [np.zeros(3)]
        pts += [data.oMi[j].translation for j in range(1, model.njoints)]
        pts.append(data.oMf[fid].act(point) if fid is not None else data.oMi[-1].translation)
        out.append(_drop_repeats(np.array(pts)))
    width = max(len(p) for p in out)
    return np.array([np.vstack([p, np.repeat(p[-1:], width - len(p), axis=0)]) for p in out])


def _drop_repeats(points: np.ndarray) -> np.ndarray:
    keep = [0] + [k for k in range(1, len(points))
                  if np.linalg.norm(points[k] - points[k - 1]) > 1e-9]
    return points[keep]


def _up_axes(gravity: np.ndarray) -> tuple[np.ndarray, int]:
    """World axis order (horizontal, horizontal, up) and the up axis index, from gravity."""
    up = int(np.argmax(np.abs(gravity))) if np.any(gravity) else 2
    return np.array([a for a in range(3) if a != up] + [up]), up


def plot_motion(result: Any, path: Path, snapshots: int | None = None) -> Path:
    """Snapshots of the chain (base to tool point) with their times, the end-effector trace
    and the path: in the plane of the motion if it is planar, else in 3-D; gravity up."""
    t0, t1 = _span(result)
    times = np.linspace(t0, t1, 101)
    q = result.motion(times)[0]
    points = chain_points(result, q)
    gravity = np.asarray(result.robot.model.gravity.linear)
    order, up = _up_axes(gravity)
    sign = -np.sign(gravity[up]) if np.any(gravity) else 1.0
    flat = points.reshape(-1, 3)
    spread = np.ptp(flat, axis=0)
    planar_axis = [a for a in order[:2] if spread[a] < 1e-6 * max(spread.max(), 1e-9)]
    snapshots = snapshots or (9 if planar_axis else 6)
    snaps = np.linspace(0, len(times) - 1, snapshots).round().astype(int)
    colours = plt.cm.viridis(np.linspace(0.05, 0.9, snapshots))
    tip = points[:, -1]
    plan = _path(result, times)
    # Time labels go on the chain point that moves most between snapshots (the tips of a
    # path-following motion bunch up where the timing law is slow).
    label = int(np.argmax(points[snaps].var(axis=0).sum(axis=1)))
    names = "xyz"
    if planar_axis:
        horizontal = next(a for a in order[:2] if a != planar_axis[0])
        fig, ax = plt.subplots(figsize=(7.5, 6), layout="constrained")

        def xy(p):
            return p[..., horizontal], sign * p[..., up]

        for colour, k in zip(colours, snaps, strict=True):
            ax.plot(*xy(points[k]), "-o", color=colour, ms=3, lw=1.8)
            ax.annotate(f"{times[k] - t0:.2f} s", xy(points[k, label]), fontsize=7,
                        color=colour, textcoords="offset points", xytext=(4, 4))
        ax.plot(*xy(tip), color="C1", lw=2, label="end effector")
        if plan is not None:
            ax.plot(*xy(plan), "k--", lw=1, label="path")
        ax.plot(*xy(points[0, 0]), "ks", ms=7, label="base")
        ax.set(xlabel=f"{names[horizontal]} [m]",
               ylabel=f"{'' if sign > 0 else '-'}{names[up]} (up) [m]", aspect="equal")
    else:
        fig = plt.figure(figsize=(7.5, 7), layout="constrained")
        ax = fig.add_subplot(projection="3d")
        a, b = order[0], order[1]

        def xyz(p):
            return p[..., a], p[..., b], sign * p[..., up]

        for colour, k in zip(colours, snaps, strict=True):
            ax.plot(*xyz(points[k]), "-o", color=colour, ms=2, lw=1.5)
            ax.text(*xyz(points[k, label]), f" {times[k] - t0:.2f} s", fontsize=7,
                    color=colour)
        ax.plot(*xyz(tip), color="C1", lw=2, label="end effector")
        if plan is not None:
            ax.plot(*xyz(plan), "k--", lw=1, label="path")
        ax.plot(*xyz(points[0, 0]), "ks", ms=6, label="base")
        ax.set(xlabel=f"{names[a]} [m]", ylabel=f"{names[b]} [m]",
               zlabel=f"{'' if sign > 0 else '-'}{names[up]} (up) [m]")
        box = np.ptp(np.column_stack(xyz(flat)), axis=0)
        ax.set_box_aspect(np.maximum(box, 0.05 * box.max()))
        ax.locator_params(nbins=4)
        ax.view_init(elev=18, azim=_side_azimuth(flat[:, [a, b]], tip[:, [a, b]]))
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    ax.set_title(f"Motion: {snapshots} snapshots, base to tool point (times from start)")
    if planar_axis:
        ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def _side_azimuth(horizontal: np.ndarray, tip: np.ndarray) -> float:
    """Camera azimuth [deg] across the motion's main horizontal direction, from the side
    the tool is on, turned 25 deg to show depth."""
    spread = horizontal - horizontal.mean(axis=0)
    minor = np.linalg.svd(spread, full_matrices=False)[2][-1]
    if minor @ (tip.mean(axis=0) - horizontal[0]) < 0:
        minor = -minor
    return float(np.degrees(np.arctan2(minor[1], minor[0]))) + 25.0


def plot_feasibility(result: Any, path: Path) -> Path:
    """Best static torque-limit margin along the path."""
    d = result.diagnosis
    fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    ax.plot(d.times, 100 * d.margins, "-o", ms=3)
    ax.axhline(0, color="C3", ls="--", lw=1)
    k = d.worst
    ax.annotate(f"{d.joints[k]}: {100 * d.margins[k]:.2f} %", (d.times[k], 100 * d.margins[k]),
                textcoords="offset points", xytext=(-80, 10))
    ax.set(xlabel="time [s]", ylabel="best static margin [%]" if d.searched else
           "static margin of the guess [%]",
           title="Static torque-limit margin along the path (< 0: infeasible)")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def plot_constraint_component(result: Any, joint: str, component: str, path: Path) -> Path:
    """One constraint-load component over time (like the paper's Fig. 16)."""
    t0, t1 = _span(result)
    t = np.linspace(t0, t1, 201)
    loads = result.constraint_loads(t)[joint]
    k = loads.components.index(component)
    unit = "N" if component.startswith("f") else "N m"
    fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    ax.plot(t, loads.values[:, k])
    ax.set(xlabel="time [s]", ylabel=f"{joint} {component} [{unit}]",
           title=f"Constraint load {component} at {joint} ({loads.frame} frame)")
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def plot_stick_figure(result: Any, path: Path, snapshots: int = 6) -> Path:
    """Posture sequence (the motion figure with fewer snapshots)."""
    return plot_motion(result, path, snapshots=snapshots)


def plot_load_comparison(times: np.ndarray, reference: Any, estimate: Any, path: Path,
                         labels: tuple[str, str] = ("planned", "from the recording")) -> Path:
    """Measured components of two :class:`JointLoads` of one joint over the same times
    (e.g. the planned loads and those recovered from a noisy recording)."""
    kinds = [k for k in ("f", "m") if any(c.startswith(k) for c in reference.components)]
    fig, panels, _ = _panels(len(kinds), 8, 2.8)
    for ax, kind in zip(panels, kinds, strict=True):
        for k, comp in enumerate(reference.components):
            if comp.startswith(kind):
                line, = ax.plot(times, reference.values[:, k], lw=2.5, alpha=0.45,
                                label=f"{comp} {labels[0]}")
                ax.plot(times, estimate.values[:, k], color=line.get_color(), lw=1,
                        label=f"{comp} {labels[1]}")
        _load_axes(ax, reference, kind)
    fig.suptitle("Constraint loads: planned vs. recovered from the noisy recording")
    return _save(fig, Path(path))
