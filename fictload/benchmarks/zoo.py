"""The zoo: a seeded set of generated planning tasks, and what is known about each.

The planner's counterpart of the Maros–Meszaros set that qpbenchmark runs QP solvers on.
:func:`generate` writes, from a fixed seed, DH tables and task files of random arms
(planar and spatial, standard and modified DH, revolute and prismatic joints, 3–9 joints,
links as aluminium or steel tubes with a motor at each joint, inertias from that geometry)
moving along paths inside their reach (lines and arcs, some with a fixed orientation),
with tool and link loads, torque limits set from the arm's own need, some velocity-
dependent torque curves, fictitious joints and constraint-load bounds. Each task comes
with its verdict as far as it is known by construction (:class:`ZooTask`):

* ``infeasible``: a proof that holds for every motion (never a static argument at one
  posture), stored with the numbers it rests on (:func:`certificate`):

  - ``force_bound``: at a joint, the constraint force's time average over a rest-to-rest
    motion is ``-(M g + F)`` (``M``: the mass beyond the joint, ``F``: the world-fixed
    loads on it; the momentum is zero at both ends), whatever the motion, so a bound on
    ``|F_J|`` below ``|M g + F|`` cannot hold at every instant;
  - ``base_torque``: about the fixed axis of a revolute base joint, ``tau_1`` averages to
    minus the time-averaged moment of gravity and the loads (the angular momentum is zero
    at both ends). The path fixes the tool load's moment to within ``eps |F x u|``; the
    gravity and link-load moments are zero about a vertical axis (or bounded by
    ``sum m_i g rho_i``, ``rho_i`` a reach bound, about a horizontal one), so a limit
    below the remainder is impossible;
  - ``base_force``: a vertical prismatic base joint averages ``u.(M g + F)`` over the
    whole arm;
  - ``out_of_reach``: the path's last point lies farther from the base than the sum of the
    rows' largest displacements (the triangle inequality bounds every posture's reach).

  The first three are proofs for the continuous-time problem; the transcription checks
  the torques at its time samples, where the averages hold up to the trapezoid rule's
  error on the integral of a momentum's derivative (O(h^2)); the bounds are therefore set
  at most at :data:`INFEASIBLE_FRACTIONS` of the proven minimum.

* ``feasible``: a known rest-to-rest motion (control points stored with the task) meets
  every constraint: the limits are set above that motion's own torques and loads with a
  margin, and :func:`verify_reference` checks it with fictload's evaluation
  (:func:`fictload.planning.planner.measure_violations`) and the zoo's re-check
  (:mod:`fictload.benchmarks.zoo_check`).

* ``unknown``: limits at 1.02–1.5x the static need along the path on one to three
  joints; judged against the best solver's result (:mod:`fictload.benchmarks.zoo_report`).

Tasks are kept small (21 samples, 8 control points, an iteration cap) so that the whole
set times three solvers runs in 15–25 minutes on two cores.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml
from scipy.optimize import least_squares

from ..exceptions import FictloadError
from ..mechanics.dynamics import InverseDynamics
from ..planning.bspline import BSplineBasis
from ..planning.planner import effort_limits, measure_violations
from ..planning.task import Task, load_task, task_models
from ..planning.transcription import Transcription
from ..robot.dh import DHJoint, DHTable, row_transform
from ..robot.dh_io import save_table
from ..robot.model import RobotModel
from .zoo_check import recheck

#: The seed of the committed record.
SEED = 20261218
#: Tasks in the set.
COUNT = 48
#: Time samples, control points, degree and iteration cap of every task (kept small).
SAMPLES, CONTROL_POINTS, DEGREE, MAX_ITER = 21, 8, 3, 150
#: Fractions of the proven minimum at which infeasible-by-construction bounds are set.
INFEASIBLE_FRACTIONS = (0.05, 0.3, 0.6, 0.85)
GRAVITY = 9.81
DENSITY = {"aluminium": 2700.0, "steel": 7850.0}  # [kg/m^3]

#: What each index of the set builds: (verdict, recipe, arm family). The list repeats.
RECIPES: tuple[tuple[str, str, str], ...] = (
    ("infeasible", "force_bound", "planar_vertical"),
    ("feasible", "reference", "planar_vertical"),
    ("unknown", "static_need", "planar_vertical"),
    ("unknown", "static_need", "spatial"),
    ("infeasible", "base_torque", "spatial"),
    ("feasible", "reference", "spatial"),
    ("unknown", "curves", "planar_horizontal"),
    ("unknown", "force_need", "spatial"),
    ("infeasible", "base_force", "prismatic_base"),
    ("feasible", "reference", "planar_horizontal"),
    ("unknown", "static_need", "prismatic_base"),
    ("unknown", "orientation", "spatial"),
    ("infeasible", "cycle", "spatial"),  # out_of_reach / base_torque planar / force_bound
    ("feasible", "reference", "prismatic_base"),
    ("unknown", "orientation", "planar_vertical"),
    ("unknown", "curves", "spatial"),
)
#: What the ``cycle`` recipe builds on each pass through :data:`RECIPES`.
CYCLE = (("out_of_reach", "spatial"), ("base_torque", "planar_vertical"),
         ("force_bound", "spatial"))


@dataclass(frozen=True)
class ZooTask:
    """One generated task and what is known about it.

    Attributes:
        name: ``zNN-<recipe>-<family>-<n>dof``.
        verdict: ``feasible`` | ``infeasible`` | ``unknown`` (by construction).
        recipe: How the limits were set (see the module docstring).
        family: Arm family (``planar_vertical``, ``planar_horizontal``, ``spatial``,
            ``prismatic_base``).
        dof: Real joints.
        convention: ``standard`` | ``modified``.
        task_file: The task YAML.
        model_file: The DH table YAML.
        proof: For ``infeasible``: the certificate's numbers (``kind``, ``bound``,
            ``minimum``, ...); for ``feasible``: the reference motion's measured largest
            violations; empty otherwise.
        reference: Control points of the known motion (nc, nv) as nested lists (the path
            tracked within its tolerance; for ``feasible`` tasks it meets every limit).
        digest: SHA-256 of the task and model files (to compare runs).
    """

    name: str
    verdict: str
    recipe: str
    family: str
    dof: int
    convention: str
    task_file: Path
    model_file: Path
    proof: dict[str, Any] = field(default_factory=dict)
    reference: list[list[float]] = field(default_factory=list)
    digest: str = ""

    def load(self) -> Task:
        """The task as fictload reads it."""
        return load_task(self.task_file)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (file names relative to the folder)."""
        out = dataclasses.asdict(self)
        out["task_file"], out["model_file"] = self.task_file.name, self.model_file.name
        return out


# ------------------------------------------------------------------ arms


def tube_link(length: float, direction: np.ndarray, material: str, outer: float,
              wall: float, motor: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], centre of mass [m] (3,) and inertia about it [kg m^2] (3, 3) of a link
    made of a tube from the frame origin along ``direction`` (unit, (3,)) and a motor
    (a solid cylinder of radius 0.04 m, 0.08 m long, along z) at the origin."""
    inner = outer - wall
    tube = DENSITY[material] * math.pi * (outer**2 - inner**2) * length
    axial = 0.5 * tube * (outer**2 + inner**2)
    transverse = tube * (3 * (outer**2 + inner**2) + length**2) / 12.0
    u = direction / max(np.linalg.norm(direction), 1e-12)
    tube_inertia = transverse * (np.eye(3) - np.outer(u, u)) + axial * np.outer(u, u)
    radius, height = 0.04, 0.08
    motor_inertia = np.diag([motor * (3 * radius**2 + height**2) / 12.0] * 2
                            + [0.5 * motor * radius**2])
    mass = tube + motor
    centres = [0.5 * length * u, np.zeros(3)]
    com = (tube * centres[0] + motor * centres[1]) / mass
    inertia = np.zeros((3, 3))
    for m, c, inner_inertia in ((tube, centres[0], tube_inertia),
                                (motor, centres[1], motor_inertia)):
        d = c - com
        inertia += inner_inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def _link_vector(convention: str, rows: Sequence[tuple[float, float, float, float]],
                 i: int, tool: float) -> np.ndarray:
    """The link body's extent in frame {i}: standard DH, to the previous frame's origin;
    modified DH, to the next frame's origin (the tool for the last link)."""
    if convention == "standard":
        return np.linalg.inv(row_transform("standard", *rows[i]))[:3, 3]
    if i + 1 < len(rows):
        return row_transform("modified", *rows[i + 1])[:3, 3]
    return np.array([tool, 0.0, 0.0])


def random_arm(rng: np.random.Generator, family: str, dof: int, convention: str,
               name: str) -> tuple[DHTable, np.ndarray]:
    """A random DH arm of ``family`` and its tool point on the last link [m] (3,).

    Families: ``planar_vertical`` (revolute about z, gravity -y), ``planar_horizontal``
    (revolute about vertical axes, gravity -z: the joints carry no weight),
    ``spatial`` (vertical revolute base, random twists of 0 / +-90 deg, some prismatic
    joints), ``prismatic_base`` (a vertical prismatic base joint, then a spatial arm).
    """
    planar = family.startswith("planar")
    material = str(rng.choice(list(DENSITY)))
    rows, types, limits = [], [], []
    for i in range(dof):
        prismatic = (family == "prismatic_base" and i == 0) or (
            family in ("spatial", "prismatic_base") and 0 < i < dof - 1
            and rng.random() < 0.15)
        if planar:
            theta, d, a, alpha = 0.0, 0.0, float(rng.uniform(0.25, 0.6)), 0.0
        else:
            alpha = 0.0 if i == 0 and convention == "modified" else \
                float(rng.choice([0.0, math.pi / 2, -math.pi / 2]))
            a = 0.0 if rng.random() < 0.3 else float(rng.uniform(0.1, 0.45))
            d = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.05, 0.35))
            if prismatic:
                d = float(rng.uniform(0.1, 0.2))
            if a == 0.0 and d == 0.0:
                a = float(rng.uniform(0.1, 0.3))
            theta = 0.0
        rows.append((theta, d, a, alpha))
        types.append("prismatic" if prismatic else "revolute")
        limits.append((0.0, 0.4) if prismatic else (-math.pi, math.pi))
    tool = 0.0 if convention == "standard" else float(rng.uniform(0.08, 0.2))
    joints = []
    for i in range(dof):
        vector = _link_vector(convention, rows, i, tool)
        length = float(np.linalg.norm(vector))
        outer = float(rng.uniform(0.025, 0.05)) * (1.0 - 0.4 * i / dof)
        motor = float(rng.uniform(0.4, 2.5)) * (1.0 - 0.6 * i / dof)
        mass, com, inertia = tube_link(max(length, 1e-3), vector if length > 0
                                       else np.array([0.0, 0.0, 1.0]), material, outer,
                                       float(rng.uniform(0.002, 0.005)), motor)
        theta, d, a, alpha = rows[i]
        joints.append(DHJoint(f"j{i + 1}", type=types[i], theta=theta, d=d, a=a,
                              alpha=alpha, lower=limits[i][0], upper=limits[i][1],
                              mass=mass, com=com, inertia=inertia))
    gravity = np.array([0.0, -GRAVITY, 0.0]) if family == "planar_vertical" \
        else np.array([0.0, 0.0, -GRAVITY])
    table = DHTable(name=name, convention=convention, joints=tuple(joints), gravity=gravity,
                    description=f"zoo arm: {family}, {dof} joints, {material} tubes",
                    source="generated by fictload.benchmarks.zoo")
    point = np.array([tool, 0.0, 0.0]) if convention == "modified" else np.zeros(3)
    return table, point


def reach_bound(table: DHTable, point: np.ndarray) -> float:
    """An upper bound [m] on the distance from the base origin to the tool point, over
    every posture: the sum of the rows' largest displacements (triangle inequality)."""
    total = float(np.linalg.norm(point))
    for j in table.joints:
        d = max(abs(j.d + j.lower), abs(j.d + j.upper)) if j.type == "prismatic" else abs(j.d)
        total += math.hypot(j.a, d)
    return total


def base_axis(table: DHTable) -> tuple[np.ndarray, np.ndarray]:
    """A point on joint 1's axis and its direction (world = frame {0}), each (3,)."""
    if table.convention == "standard":
        return np.zeros(3), np.array([0.0, 0.0, 1.0])
    j = table.joints[0]
    frame = row_transform("modified", 0.0, 0.0, j.a, j.alpha)
    return frame[:3, 3], frame[:3, 2]


# ------------------------------------------------------------------ kinematics


class _Kinematics:
    """Tool point, its Jacobian and an end-effector axis of a model (real joints)."""

    def __init__(self, robot: RobotModel, link: str, point: np.ndarray) -> None:
        self.robot, self.model = robot, robot.model
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(link)
        self.point = point
        self.real = robot.real_indices

    def full(self, q: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nq)
        out[self.real] = q
        return out

    def evaluate(self, q: np.ndarray, axis: int | None = None):
        """Point (3,), its Jacobian (3, n), and (if ``axis``) the axis (3,) with its
        Jacobian (3, n)."""
        model, data = self.model, self.data
        qf = self.full(q)
        pin.computeJointJacobians(model, data, qf)
        pin.updateFramePlacements(model, data)
        pose = data.oMf[self.frame]
        J = pin.getFrameJacobian(model, data, self.frame, pin.LOCAL_WORLD_ALIGNED)
        arm = pose.rotation @ self.point
        jp = J[:3] - _skew(arm) @ J[3:]
        out = [pose.translation + arm, jp[:, self.real]]
        if axis is not None:
            ax = pose.rotation[:, axis]
            out += [ax, (-_skew(ax) @ J[3:])[:, self.real]]
        return out


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])


def _ik(kin: _Kinematics, q: np.ndarray, target: np.ndarray, axis: int | None,
        direction: np.ndarray | None, iterations: int = 60) -> tuple[np.ndarray, float]:
    """Damped least squares from q to the target (and axis direction); (q, error)."""
    lower, upper = kin.robot.lower[kin.real], kin.robot.upper[kin.real]
    error = np.inf
    for _ in range(iterations):
        parts = kin.evaluate(q, axis)
        r, J = parts[0] - target, parts[1]
        if axis is not None:
            r = np.concatenate([r, 0.3 * (parts[2] - direction)])
            J = np.vstack([J, 0.3 * parts[3]])
        error = float(np.linalg.norm(r))
        if error < 1e-10:
            break
        step = -J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(len(r)), r)
        scale = min(1.0, 0.3 / max(np.abs(step).max(), 1e-12))
        q = np.clip(q + scale * step, lower, upper)
    return q, error


# ------------------------------------------------------------------ paths and motions


@dataclass(frozen=True)
class _Motion:
    path: dict[str, Any]
    orientation: dict[str, Any] | None
    control_points: np.ndarray  # (nc, n_real)


def _path_points(rng: np.random.Generator, start: np.ndarray, planar: bool, size: float
                 ) -> tuple[str, np.ndarray]:
    """A line or an arc (7 waypoints) from ``start``, ``size`` [m] across."""
    def unit(v):
        return v / np.linalg.norm(v)

    e1 = unit(np.array([*rng.normal(size=2), 0.0]) if planar else rng.normal(size=3))
    if rng.random() < 0.5:
        return "line", np.array([start, start + size * e1])
    normal = np.array([0.0, 0.0, 1.0]) if planar else unit(np.cross(e1, rng.normal(size=3)))
    e2 = np.cross(normal, e1)
    radius, sweep = 0.5 * size, float(rng.uniform(0.33, 0.67)) * math.pi
    centre = start + radius * e1
    angles = np.linspace(0.0, sweep, 7)
    return "arc", np.array([centre - radius * (np.cos(t) * e1 - np.sin(t) * e2)
                            for t in angles])


def _spread(weights: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """``np.kron(weights, jacobian)`` (m, len(weights) * n) for a vector of weights:
    d f(q_k) / d Y of ``q_k = weights @ Y`` (the same products, without kron's cost)."""
    return (weights[:, None, None] * jacobian[None]).transpose(1, 0, 2).reshape(
        jacobian.shape[0], -1)


def _rest_to_rest_expansion(nc: int) -> np.ndarray:
    """E (nc, nc - 2) with P = E Y meeting P1 = P0 and P_{nc-2} = P_{nc-1}."""
    E = np.zeros((nc, nc - 2))
    E[0, 0] = E[1, 0] = 1.0
    for i in range(2, nc - 2):
        E[i, i - 1] = 1.0
    E[nc - 2, nc - 3] = E[nc - 1, nc - 3] = 1.0
    return E


def tracked_motion(rng: np.random.Generator, robot: RobotModel, link: str,
                   point: np.ndarray, task_base: dict[str, Any], planar: bool,
                   orientation_axis: str | None, attempts: int = 40) -> _Motion | None:
    """A path inside the reach and a rest-to-rest B-spline that tracks it within a third
    of its tolerance (and the orientation, if asked), or None if none was found.

    The path starts where a random posture puts the tool; the tracking postures come
    from damped-least-squares continuation along the samples, the control points from a
    least-squares fit refined on the tracking error (scipy's ``least_squares``).
    """
    kin = _Kinematics(robot, link, point)
    n = len(kin.real)
    lower, upper = robot.lower[kin.real], robot.upper[kin.real]
    duration, tol = task_base["duration"], task_base["path_tolerance"]
    times = np.linspace(0.0, duration, SAMPLES)
    basis = BSplineBasis(degree=DEGREE, n_control=CONTROL_POINTS, duration=duration)
    B0 = basis.matrices(times)[0]
    E = _rest_to_rest_expansion(CONTROL_POINTS)
    axis = "xyz".index(orientation_axis) if orientation_axis else None
    reach = reach_bound(robot.table, point) if robot.table is not None else 1.0
    for _ in range(attempts):
        q0 = np.array([rng.uniform(0.0, 0.3) if lo == 0.0 else rng.uniform(-2.0, 2.0)
                       for lo in lower])
        parts = kin.evaluate(q0, axis)
        start = parts[0]
        if np.linalg.svd(parts[1], compute_uv=False)[1 if planar else 2] < 0.05 * reach:
            continue
        direction = parts[2] if axis is not None else None
        kind, points = _path_points(rng, start, planar, float(rng.uniform(0.15, 0.35)) * reach)
        from ..planning.task import Path3D

        path = Path3D(points=points, timing=task_base["timing"], tolerance=tol)
        targets = path.at(times / duration)
        postures, q, ok = [], q0, True
        for target in targets:
            q, error = _ik(kin, q, target, axis, direction)
            parts = kin.evaluate(q, axis)
            sv = np.linalg.svd(parts[1], compute_uv=False)
            if error > 1e-8 or sv[1 if planar else 2] < 0.03 * reach or \
                    (postures and np.abs(q - postures[-1]).max() > 0.4):
                ok = False
                break
            postures.append(q)
        if not ok:
            continue
        Q = np.array(postures)
        Y0 = np.linalg.lstsq(B0 @ E, Q, rcond=None)[0]

        weights = B0 @ E  # (N, nc - 2): q_k = weights[k] @ Y
        cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

        def residual(y, Y0=Y0, targets=targets, direction=direction, weights=weights,
                     cache=cache):
            # least_squares asks for the value and the Jacobian at the same y: one pass.
            key = y.tobytes()
            if key in cache:
                return cache[key]
            Y = y.reshape(CONTROL_POINTS - 2, n)
            res, jac = [], []
            for k, qk in enumerate(weights @ Y):
                parts = kin.evaluate(qk, axis)
                res.append((parts[0] - targets[k]) / tol)
                jac.append(_spread(weights[k], parts[1]) / tol)
                if axis is not None:
                    res.append((parts[2] - direction) / 0.005)
                    jac.append(_spread(weights[k], parts[3]) / 0.005)
            res.append(1e-2 * (y - Y0.ravel()))
            jac.append(1e-2 * np.eye(y.size))
            cache.clear()
            cache[key] = (np.concatenate(res), np.vstack(jac))
            return cache[key]

        solved = least_squares(lambda y: residual(y)[0], Y0.ravel(),
                               jac=lambda y: residual(y)[1], method="lm", max_nfev=200)
        P = E @ solved.x.reshape(CONTROL_POINTS - 2, n)
        if np.any(lower[None] + 1e-6 > P) or np.any(upper[None] - 1e-6 < P):
            continue
        qs = B0 @ P
        errors = [np.linalg.norm(kin.evaluate(qk)[0] - targets[k]) for k, qk in enumerate(qs)]
        if max(errors) > tol / 3:
            continue
        spec: dict[str, Any] = {"points": points.tolist()} if kind == "arc" else \
            {"from": points[0].tolist(), "to": points[1].tolist()}
        path_dict = {"type": "waypoints" if kind == "arc" else "line", **spec,
                     "timing": task_base["timing"], "tolerance": tol}
        orient = None
        if axis is not None:
            angles = [np.arccos(np.clip(kin.evaluate(qk, axis)[2] @ direction, -1, 1))
                      for qk in qs]
            orient = {"axis": orientation_axis, "direction": direction.tolist(),
                      "tolerance": float(max(0.02, 3 * max(angles)))}
        return _Motion(path=path_dict, orientation=orient, control_points=P)
    return None


# ------------------------------------------------------------------ certificates


def subtree_force(table: DHTable, joint: str, loads: Sequence[dict[str, Any]]) -> np.ndarray:
    """``M g + F`` beyond ``joint`` [N] (3,): the mass of links from ``joint`` on times
    gravity plus the world-fixed forces on them; the time average of the constraint force
    at ``joint`` over any rest-to-rest motion is its negative."""
    names = [j.name for j in table.joints]
    first = names.index(joint)
    mass = sum(j.mass for j in table.joints[first:])
    force = mass * np.asarray(table.gravity, dtype=float)
    for load in loads:
        if names.index(load["link"].removesuffix("_link")) >= first:
            force = force + np.asarray(load["force"], dtype=float)
    return force


def average_path_moment(task: Task, force: np.ndarray, origin: np.ndarray,
                        axis: np.ndarray, samples: int = 4001) -> float:
    """Time average [N m] of ``axis . ((p(t) - origin) x force)`` along the timed path
    (trapezoid rule on ``samples`` points)."""
    u = np.linspace(0.0, 1.0, samples)
    points = task.path.at(u)
    moments = np.cross(points - origin, force) @ axis
    return float(np.trapezoid(moments, u))


def certificate(kind: str, task: Task, table: DHTable, loads: Sequence[dict[str, Any]],
                fraction: float, joint: str = "j1") -> dict[str, Any]:
    """The proven minimum of a bound for ``kind`` and the bound set at ``fraction`` of it.

    Returns:
        ``kind``, ``joint``, ``minimum`` (the proven lower bound on the peak |load| of
        every rest-to-rest motion) [N or N m], ``bound`` (what the task sets), and the
        terms of the proof.
    """
    out: dict[str, Any] = {"kind": kind, "joint": joint, "fraction": fraction}
    if kind == "force_bound":
        vector = subtree_force(table, joint, loads)
        out.update(minimum=float(np.linalg.norm(vector)), average_force=vector.tolist(),
                   subtree_mass=float(sum(j.mass for j in table.joints[
                       [j.name for j in table.joints].index(joint):])))
    elif kind == "base_force":
        origin, axis = base_axis(table)
        vector = subtree_force(table, "j1", loads)
        out.update(minimum=float(abs(vector @ axis)), axis=axis.tolist(),
                   average_force=vector.tolist())
    elif kind == "base_torque":
        origin, axis = base_axis(table)
        tool = [ld for ld in loads if ld["link"] == task.end_effector]
        path_moment = sum(average_path_moment(task, np.asarray(ld["force"]), origin, axis)
                          for ld in tool)
        slack = sum(task.path.tolerance * np.linalg.norm(np.cross(ld["force"], axis))
                    for ld in tool)
        gravity = np.asarray(table.gravity, dtype=float)
        # Moments of gravity and the link loads about the axis: zero when they are
        # parallel to it, else at most |F x u| times a reach bound of their point.
        other = 0.0
        reach = float(np.linalg.norm(origin))  # from the axis point, through the base
        for j in table.joints:
            d = max(abs(j.d + j.lower), abs(j.d + j.upper)) if j.type == "prismatic" \
                else abs(j.d)
            reach_to_com = reach + float(np.linalg.norm(j.com)) + math.hypot(j.a, d)
            other += float(np.linalg.norm(np.cross(j.mass * gravity, axis))) * reach_to_com
            reach += math.hypot(j.a, d)
        for ld in loads:
            if ld["link"] != task.end_effector:
                other += float(np.linalg.norm(np.cross(ld["force"], axis))) * reach
        out.update(minimum=float(abs(path_moment) - slack - other),
                   average_tool_moment=path_moment, path_slack=float(slack),
                   gravity_and_link_load_bound=other, axis=axis.tolist(),
                   origin=origin.tolist())
    elif kind == "out_of_reach":
        out.update(minimum=reach_bound(table, np.asarray(task.point)),
                   farthest=float(np.linalg.norm(task.path.points[-1])),
                   tolerance=task.path.tolerance)
        return out
    else:
        raise ValueError(f"unknown certificate kind {kind!r}")
    out["bound"] = fraction * out["minimum"]
    return out


# ------------------------------------------------------------------ the set


def _dump(data: dict[str, Any], path: Path) -> None:
    data = json.loads(json.dumps(data, default=float))  # numpy scalars as plain numbers
    path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))


def _random_loads(rng: np.random.Generator, family: str, dof: int, weight: float,
                  link: str, point: np.ndarray, recipe: str) -> list[dict[str, Any]]:
    """A tool load (always) and a hanging link load (sometimes), world-fixed."""
    planar = family.startswith("planar")
    size = float(rng.uniform(0.2, 1.0)) * weight
    if recipe == "base_torque":
        size = float(rng.uniform(2.0, 4.0)) * weight * (6.0 if planar else 1.0)
    direction = np.array([*rng.normal(size=2), 0.0])
    if not planar and recipe != "base_torque":
        direction[2] = rng.normal()
    direction /= np.linalg.norm(direction)
    loads = [{"link": link, "point": point.tolist(), "force": (size * direction).tolist(),
              "moment": [0.0, 0.0, 0.0], "frame": "world"}]
    if dof >= 4 and rng.random() < 0.5:
        hanging = float(rng.uniform(1.0, 5.0))
        down = [0.0, -GRAVITY * hanging, 0.0] if family == "planar_vertical" \
            else [0.0, 0.0, -GRAVITY * hanging]
        loads.append({"link": f"j{int(rng.integers(2, dof))}_link", "point": [0.0, 0.0, 0.0],
                      "force": down, "moment": [0.0, 0.0, 0.0], "frame": "world"})
    return loads


def _build(index: int, seed: int, folder: Path,
           progress: Callable[[str], None] | None = None) -> ZooTask:
    """Task ``index`` of the set (deterministic in ``(seed, index)``); ``progress`` hears
    of every attempt that is drawn again."""
    rng = np.random.default_rng([seed, index])
    verdict, recipe, family = RECIPES[index % len(RECIPES)]
    if recipe == "cycle":
        recipe, family = CYCLE[(index // len(RECIPES)) % len(CYCLE)]
    low = 3 if family.startswith("planar") else 4
    high = {"planar_vertical": 6, "planar_horizontal": 5}.get(family, 9)
    if recipe == "orientation" and family == "spatial":
        low = 6
    for attempt in range(20):
        dof = int(rng.integers(low, high + 1))
        convention = str(rng.choice(["standard", "modified"]))
        name = f"z{index:02d}-{recipe}-{family}-{dof}dof"
        table, point = random_arm(rng, family, dof, convention, name)
        model_file = folder / f"{name}.arm.yaml"
        save_table(table, model_file)
        link = f"j{dof}_link"
        weight = GRAVITY * sum(j.mass for j in table.joints)
        loads = _random_loads(rng, family, dof, weight, link, point, recipe)
        fictitious = []
        cl_joint = None
        if recipe in ("force_bound", "force_need") or (recipe == "reference" and
                                                       rng.random() < 0.5):
            revolute = [j.name for j in table.joints[1:] if j.type == "revolute"]
            if not revolute:
                continue
            cl_joint = str(rng.choice(revolute))
            fictitious = [{"at": cl_joint, "components": ["fx", "fy", "fz"], "frame": "child"}]
        base = {
            "description": f"zoo task {index}: {verdict} by construction ({recipe}), {family} "
                           f"arm, {dof} joints, {convention} DH",
            "model": model_file.name, "fictitious": fictitious,
            "duration": float(np.round(rng.uniform(1.0, 2.0), 2)), "samples": SAMPLES,
            "spline": {"degree": DEGREE, "control_points": CONTROL_POINTS},
            "rest_to_rest": True, "cost": "energy",
            "end_effector": {"link": link, "point": point.tolist()},
            "path_tolerance": 1e-3, "timing": str(rng.choice(["quintic", "quintic", "cubic"])),
            "loads": loads, "torque_limits": "none",
            "solver": {"max_iter": MAX_ITER},
        }
        robot, _ = task_models(_as_task(base, None, None, folder, name))
        orientation = None
        planar = family.startswith("planar")
        if recipe == "orientation" or (verdict == "feasible" and dof >= (3 if planar else 6)
                                       and rng.random() < 0.4):
            orientation = "x" if planar else "z"
        motion = tracked_motion(rng, robot, link, point, base, family.startswith("planar"),
                                orientation)
        if motion is None:
            if progress:
                progress(f"zoo task {index}, attempt {attempt + 1}: no path tracked on a "
                         f"{dof}-joint arm; drawing again")
            continue
        made = _finish(rng, index, name, verdict, recipe, family, dof, convention, table,
                       base, motion, robot, cl_joint, folder, model_file)
        if made is not None:
            return made
        if progress:
            progress(f"zoo task {index}, attempt {attempt + 1}: its limits or proof did not "
                     "hold up; drawing again")
    raise FictloadError(f"zoo task {index}: no valid arm and path after 20 attempts")


def _as_task(base: dict[str, Any], motion: _Motion | None, extra: dict[str, Any] | None,
             folder: Path, name: str) -> Task:
    """Write the task file and load it (the loaded task is what the planner sees)."""
    data = {k: v for k, v in base.items() if k not in ("path_tolerance", "timing")}
    if motion is not None:
        data["path"] = motion.path
        if motion.orientation is not None:
            data["orientation"] = motion.orientation
    data.update(extra or {})
    path = folder / f"{name}.task.yaml"
    _dump(data, path)
    return load_task(path)


def _reference_torques(task: Task, robot: RobotModel, P_real: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Full control points (nc, nv), and the reference motion's torques, velocities and
    static torques at the samples, each (N, nv)."""
    P = np.zeros((CONTROL_POINTS, robot.nv))
    P[:, robot.real_indices] = P_real
    times = np.linspace(0.0, task.duration, task.samples)
    B0, B1, B2 = BSplineBasis(degree=task.degree, n_control=task.control_points,
                              duration=task.duration).matrices(times)
    q, v, a = B0 @ P, B1 @ P, B2 @ P
    dyn = InverseDynamics(robot.model, task.loads, robot.joint_terms)
    return P, dyn.torques(q, v, a), v, dyn.torques(q, 0 * v, 0 * a)


def _finish(rng, index, name, verdict, recipe, family, dof, convention, table, base,
            motion, robot, cl_joint, folder, model_file) -> ZooTask | None:
    task = _as_task(base, motion, None, folder, name)
    P, tau, vel, static = _reference_torques(task, robot, motion.control_points)
    real = robot.real_indices
    names = [robot.names[i] for i in real]
    peak = np.abs(tau[:, real]).max(axis=0)
    need = np.abs(static[:, real]).max(axis=0)
    generous = {n: float(np.round(3.0 * max(p, s) + 1.0, 3))
                for n, p, s in zip(names, peak, need, strict=True)}
    extra: dict[str, Any] = {}
    proof: dict[str, Any] = {}
    if verdict == "infeasible":
        fraction = INFEASIBLE_FRACTIONS[(index // len(RECIPES) + index) %
                                        len(INFEASIBLE_FRACTIONS)]
        if recipe == "out_of_reach":
            bound = reach_bound(table, np.asarray(task.point))
            direction = np.asarray(motion.path.get("to", motion.path.get("points", [[0] * 3])
                                              [-1]), dtype=float)
            direction = direction / np.linalg.norm(direction)
            start = np.asarray(motion.path.get("from", motion.path.get("points",
                                                                        [[0] * 3])[0]))
            end = direction * bound * float(rng.uniform(1.05, 1.2))
            extra["path"] = {"type": "line", "from": start.tolist(), "to": end.tolist(),
                             "timing": motion.path["timing"],
                             "tolerance": motion.path["tolerance"]}
            extra["torque_limits"] = generous
            task = _as_task(base, motion, extra, folder, name)
            proof = certificate("out_of_reach", task, table, base["loads"], 1.0)
            if proof["farthest"] <= proof["minimum"] + proof["tolerance"]:
                return None
        else:
            joint = cl_joint if recipe == "force_bound" else "j1"
            proof = certificate(recipe, task, table, base["loads"], fraction, joint)
            if proof["minimum"] <= 1.0:
                return None  # nothing worth proving (e.g. the tool moment averages out)
            limits = dict(generous)
            if recipe == "force_bound":
                extra["constraint_load_limits"] = {joint: {"force": round(proof["bound"], 6)}}
            else:
                limits["j1"] = round(proof["bound"], 6)
                proof["bound"] = limits["j1"]
            extra["torque_limits"] = limits
    elif verdict == "feasible":
        margin = rng.uniform(1.05, 1.5, size=len(names))
        limits = {n: float(np.round(m * p + 1e-3, 6)) for n, m, p in zip(names, margin, peak,
                                                                       strict=True)}
        if rng.random() < 0.4:
            j = int(rng.integers(len(names)))
            speed = float(rng.uniform(2.0, 4.0)) * max(np.abs(vel[:, real[j]]).max(), 1e-3)
            stall = float(rng.uniform(1.05, 1.3)) * np.max(
                np.abs(tau[:, real[j]]) / (1.0 - np.abs(vel[:, real[j]]) / speed))
            limits.pop(names[j])
            extra["torque_limits"] = {"curves": {names[j]: {"stall": round(stall + 1e-3, 6),
                                                            "speed": round(speed, 6)}},
                                      "others": limits}
        else:
            extra["torque_limits"] = limits
        if cl_joint is not None:
            rows = [r.row for r in robot.sites[cl_joint].rows]
            peak_force = float(np.linalg.norm(tau[:, rows], axis=1).max())
            extra["constraint_load_limits"] = {cl_joint: {"force": round(
                float(rng.uniform(1.05, 1.3)) * peak_force + 1e-3, 6)}}
    else:
        limits = dict(generous)
        tight = rng.choice(len(names), size=min(len(names), int(rng.integers(1, 4))),
                           replace=False)
        for j in tight:
            limits[names[j]] = float(np.round(rng.uniform(1.02, 1.5) * need[j] + 1e-3, 6))
        if recipe == "curves":
            j = int(tight[0])
            speed = float(rng.uniform(1.5, 4.0)) * max(np.abs(vel[:, real[j]]).max(), 1e-3)
            curve = {"stall": limits.pop(names[j]), "speed": round(speed, 6)}
            extra["torque_limits"] = {"curves": {names[j]: curve}, "others": limits}
        else:
            extra["torque_limits"] = limits
        if recipe == "force_need":
            minimum = float(np.linalg.norm(subtree_force(table, cl_joint, base["loads"])))
            extra["constraint_load_limits"] = {cl_joint: {"force": round(
                float(rng.uniform(1.02, 1.3)) * minimum, 6)}}
    task = _as_task(base, motion, extra, folder, name)
    if verdict == "feasible":
        proof = verify_reference(task, P)
        if proof["max"] > 1e-9:  # round-off (the end velocities: 1e-16)
            return None
    digest = hashlib.sha256((folder / f"{name}.task.yaml").read_bytes()
                            + model_file.read_bytes()).hexdigest()
    return ZooTask(name=name, verdict=verdict, recipe=recipe, family=family, dof=dof,
                   convention=convention, task_file=folder / f"{name}.task.yaml",
                   model_file=model_file, proof=proof, reference=P.tolist(), digest=digest)


def verify_reference(task: Task, control_points: np.ndarray) -> dict[str, float]:
    """Largest violations of a motion (nc, nv) by fictload's evaluation (the
    transcription's scaled rows, :func:`~fictload.planning.planner.measure_violations`) and
    by the zoo's re-check; ``max`` is the larger of the two largest."""
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    transcription = Transcription(task, robot, effort)
    measured = measure_violations(transcription, transcription.vector(control_points))
    ours = recheck(task, robot, np.asarray(control_points), effort)
    fictload_max = max(float(v["max"]) for v in measured.values())
    return {"fictload_max": fictload_max, "recheck_max": ours["max"],
            "max": max(fictload_max, ours["max"]),
            **{f"fictload_{k}": float(v["max"]) for k, v in measured.items()}}


def generate(folder: str | Path, seed: int = SEED, count: int = COUNT,
             only: Sequence[int] | None = None,
             progress: Callable[[str], None] | None = None) -> Iterator[ZooTask]:
    """Write the set's files into ``folder`` and yield its tasks (deterministic in the
    seed: task ``i`` depends only on ``(seed, i)``, so a subset is the same tasks).

    Args:
        folder: Where the DH tables and task files go (created).
        seed: The set's seed.
        count: Number of tasks.
        only: Indices to build (default: all).
        progress: Called with one line per task.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for index in range(count) if only is None else only:
        made = _build(index, seed, folder, progress)
        if progress:
            progress(f"generated {made.name}: {made.verdict}")
        yield made


def write_manifest(tasks: Sequence[ZooTask], folder: str | Path) -> Path:
    """``zoo-tasks.json`` next to the files: every task's verdict, proof and reference."""
    path = Path(folder) / "zoo-tasks.json"
    path.write_text(json.dumps([t.as_dict() for t in tasks], indent=1) + "\n")
    return path


def read_manifest(folder: str | Path) -> list[ZooTask]:
    """The tasks of a folder :func:`write_manifest` wrote, each file checked against its
    digest (a changed file is an error: regenerate instead).

    Raises:
        FictloadError: A file is missing or differs from when it was generated.
    """
    folder = Path(folder)
    tasks = []
    for entry in json.loads((folder / "zoo-tasks.json").read_text()):
        made = ZooTask(**{**entry, "task_file": folder / entry["task_file"],
                          "model_file": folder / entry["model_file"]})
        try:
            digest = hashlib.sha256(made.task_file.read_bytes()
                                    + made.model_file.read_bytes()).hexdigest()
        except OSError as exc:
            raise FictloadError(f"{folder}: zoo task {made.name}: {exc}") from None
        if digest != made.digest:
            raise FictloadError(f"{folder}: zoo task {made.name} changed since it was "
                                "generated (digest mismatch): regenerate the set")
        tasks.append(made)
    return tasks
