"""The zoo's own re-check of a planned motion: every constraint of the task, recomputed
from the control points with Pinocchio directly (not the transcription's rows).

A solver's ``optimal`` is only counted when this re-check finds the motion feasible. The
checks are the task's constraints as a user states them, at the task's time samples:

* torque limits ``|tau_i| <= limit_i`` and torque–speed curves
  ``+-tau_i / stall + max(+-q'_i, 0) / speed <= 1`` (eq. 14, the exact max, not the
  smoothed one the transcription uses, which is stricter);
* the path ball ``|x(q) - path(t)| <= eps`` (eq. 16; the transcription's inscribed box is
  stricter);
* the orientation cone: the angle between the end-effector axis and its direction
  ``<= tolerance``;
* constraint-load bounds ``|F_J| <= bound`` from the fictitious joints' generalised forces;
* joint limits at the samples and zero velocity at both ends (rest to rest).

Every value is a scaled excess (0: met; 0.01: 1 % over the bound; path: in units of eps).
Torques are ``pinocchio.rnea`` with the external loads turned into joint-frame wrenches
here, independently of :mod:`fictload.mechanics.dynamics`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..planning.bspline import BSplineBasis
from ..planning.task import Task
from ..robot.model import RobotModel

#: Largest scaled excess that counts as feasible (the planner's 10 x feasibility).
FEASIBLE = 1e-5


def _external_forces(model: pin.Model, data: pin.Data, task: Task) -> list[pin.Force]:
    """The task's loads as ``rnea``'s ``fext``: one wrench per joint, in its local frame
    (after ``framesForwardKinematics``)."""
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    for load in task.loads:
        fid = model.getFrameId(load.frame)
        frame = model.frames[fid]
        pose = data.oMf[fid]
        force, moment = np.array(load.force), np.array(load.moment)
        if load.expressed_in == "local":
            force, moment = pose.rotation @ force, pose.rotation @ moment
        point = pose.act(np.array(load.point))
        about_origin = pin.Force(force, np.cross(point, force) + moment)
        fext[frame.parentJoint] += data.oMi[frame.parentJoint].actInv(about_origin)
    return fext


def recheck(task: Task, robot: RobotModel, control_points: np.ndarray,
            effort: np.ndarray) -> dict[str, float]:
    """Largest scaled excess of every constraint kind of ``task`` for a motion.

    Args:
        task: The task.
        robot: Its model (with the fictitious joints), as :func:`plan` built it.
        control_points: B-spline control points, shape (nc, nv).
        effort: Torque limits per joint [N m or N] (``inf``: none), shape (nv,).

    Returns:
        Kind -> largest scaled excess (0 when met), and ``"max"`` over all kinds.
    """
    model = robot.model
    data = model.createData()
    basis = BSplineBasis(degree=task.degree, n_control=task.control_points,
                         duration=task.duration)
    times = np.linspace(0.0, task.duration, task.samples)
    B0, B1, B2 = basis.matrices(times)
    q, v, a = B0 @ control_points, B1 @ control_points, B2 @ control_points
    out: dict[str, float] = {}

    def worst(kind: str, values) -> None:
        out[kind] = max(out.get(kind, 0.0), float(np.max(values, initial=0.0)), 0.0)

    ee = model.getFrameId(task.end_effector) if task.end_effector else None
    curves = {robot.velocity_index(name): curve for name, curve in task.torque_curves.items()}
    for k in range(len(times)):
        pin.framesForwardKinematics(model, data, q[k])
        tau = pin.rnea(model, data, q[k], v[k], a[k], _external_forces(model, data, task))
        for i in robot.real_indices:
            if i in curves:
                c = curves[i]
                worst("torque_speed", [tau[i] / c.stall + max(v[k, i], 0.0) / c.speed - 1,
                                       -tau[i] / c.stall + max(-v[k, i], 0.0) / c.speed - 1])
            elif np.isfinite(effort[i]):
                worst("torque", [abs(tau[i]) / effort[i] - 1])
        if task.path is not None and ee is not None:
            pin.updateFramePlacements(model, data)
            point = data.oMf[ee].act(np.array(task.point))
            target = task.path.at(np.array([times[k] / task.duration]))[0]
            worst("path", [np.linalg.norm(point - target) / task.path.tolerance - 1])
            if task.orientation is not None:
                o = task.orientation
                axis = data.oMf[ee].rotation[:, "xyz".index(o.axis)]
                angle = np.arccos(np.clip(axis @ np.array(o.direction), -1.0, 1.0))
                worst("orientation", [angle / o.tolerance - 1])
        for joint, spec in task.constraint_load_limits.items():
            rows = {r.component: r.row for r in robot.sites[joint].rows}
            for kind, bound in spec.items():
                prefix = kind[0]
                value = np.linalg.norm([tau[i] for c, i in rows.items() if c[0] == prefix])
                worst(f"constraint_{kind}", [value / bound - 1])
    real = robot.real_indices
    span = np.maximum(robot.upper[real] - robot.lower[real], 1e-9)
    worst("joint_limits", np.concatenate([(robot.lower[real] - q[:, real]) / span,
                                          (q[:, real] - robot.upper[real]) / span]).ravel())
    if task.rest_to_rest:
        worst("rest_to_rest", np.abs(v[[0, -1]][:, real]).ravel())
    out["max"] = max(out.values(), default=0.0)
    return out
