"""Transcription of a planning task into a finite nonlinear program (paper sections 4, 5.2).

Variables are the B-spline control points ``P`` (nc, nv) of every joint, fictitious
ones included. As in the paper, fictitious control points are bounded to zero; a
variable whose bounds coincide cannot move, so it is removed before the solver sees the
problem (presolve). The solver's vector is ``x = P[:, free].reshape(-1)``
(control-point-major: entry ``c * n_free + j`` is control point c of free joint j).

At the N time samples ``t_k`` (endpoints included): ``q = B0 P``, ``q' = B1 P``,
``q'' = B2 P``; torques and their exact derivatives come from
:class:`~fictload.mechanics.dynamics.InverseDynamics` and are chained through the basis matrices:
``d tau_k / d P[c, j] = dtau/dq[:, j] B0[k, c] + dtau/dq'[:, j] B1[k, c] +
dtau/dq''[:, j] B2[k, c]``.

Cost (real joints only, integrands in :mod:`fictload.planning.costs`): ``energy`` =
integral of sum tau_i^2 (trapezoid or Simpson weights), or ``metabolic`` (eq. 12,
smoothed absolute values). Constraints, all scaled to be O(1), one object per kind
(:mod:`fictload.planning.constraint_kinds`): torque limits ``|tau_i| / tau_max_i <= 1``
(or torque–speed curves, eq. 14), the path tube (eq. 16), orientation, constraint-load
bounds, rest-to-rest as linear equalities on the first and last two control points; joint
limits are control-point bounds (convex hull).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pinocchio as pin

from ..exceptions import TaskError
from ..mechanics.dynamics import InverseDynamics
from ..robot.model import RobotModel
from .bspline import BSplineBasis, quadrature_weights
from .constraint_kinds import (
    BIG,
    ConstraintKind,
    ConstraintLoadBounds,
    Orientation,
    PathTube,
    RestToRest,
    RowName,
    Rows,
    TorqueLimits,
    TorqueSpeedCurves,
)
from .costs import (
    maintenance_heat,
    metabolic_curvature,
    metabolic_majorizer,
    metabolic_rate,
)
from .evaluation import Evaluation
from .kinematics import ancestry, cross
from .task import Task


class Transcription:
    """The finite NLP of a task on a model.

    Args:
        task: The validated task.
        robot: Its model (with the task's fictitious joints, if any).
        effort: Torque limits per joint [N m], ``inf`` for none, shape (nv,).
    """

    def __init__(self, task: Task, robot: RobotModel, effort: np.ndarray) -> None:
        self.task, self.robot = task, robot
        model = robot.model
        self.nv = model.nv
        self.nc = task.control_points
        self.basis = BSplineBasis(degree=task.degree, n_control=self.nc,
                                  duration=task.duration)
        self.times = np.linspace(0.0, task.duration, task.samples)
        self.B0, self.B1, self.B2 = self.basis.matrices(self.times)
        self.weights = quadrature_weights(task.samples, task.duration, task.quadrature)
        self.real = robot.real_indices
        self.free = self.real  # fictitious control points are fixed at zero (presolve)
        self.n = self.nc * len(self.free)
        self.effort = np.asarray(effort, dtype=float)
        self.dynamics = InverseDynamics(model, task.loads, robot.joint_terms)
        self._data = model.createData()
        self._ancestors = ancestry(model)
        self.ee_frame = robot.frame_id(task.end_effector) if task.end_effector else None
        self.ee_point = np.asarray(task.point, dtype=float)
        self.curve_rows = [robot.velocity_index(j) for j in task.torque_curves]
        self.limited = np.array([i for i in self.real if np.isfinite(self.effort[i])
                                 and i not in self.curve_rows], dtype=int)
        self.load_rows = self._constraint_load_rows()
        self.rows = np.array(sorted({*self.real.tolist(),
                                     *(r for rows in self.load_rows.values() for r in rows)}),
                             dtype=int)
        self._cache: Evaluation | None = None
        # d q'_j(t_k) / dx of every real joint j, (N, n_real, n): B1 on the joint's column.
        velocity = np.zeros((len(self.times), len(self.real), self.nc, len(self.free)))
        for j, index in enumerate(self.real):
            velocity[:, j, :, int(np.flatnonzero(self.free == index)[0])] = self.B1
        self._real_velocity_jacobian = velocity.reshape(len(self.times), len(self.real), -1)
        self.cost_scale = 1.0
        if task.path is not None:
            self.path_points = task.path.at(self.times / task.duration)
            self.path_basis, self.path_half_width = self._path_basis()
        if task.orientation is not None:
            self.orientation_basis = self._orientation_basis()
        self.kinds = self._constraint_kinds()
        self.rest_to_rest = RestToRest([robot.names[i] for i in self.free], self.nc) \
            if task.rest_to_rest else None
        # Each kind's rows, from its own names: the one description of the layout.
        self._names: list[RowName] = []
        self._slices: list[slice] = []
        for kind in self.kinds:
            names = kind.names()
            self._slices.append(slice(len(self._names), len(self._names) + len(names)))
            self._names += names

    def _constraint_kinds(self) -> list[ConstraintKind]:
        """The inequality kinds in row order: torques, torque–speed curves, path,
        orientation, constraint-load bounds (those the task has)."""
        task, robot, N = self.task, self.robot, len(self.times)
        kinds: list[ConstraintKind] = []
        if len(self.limited):
            kinds.append(TorqueLimits([robot.names[i] for i in self.limited], self.limited,
                                      self.effort[self.limited], N))
        if self.curve_rows:
            kinds.append(TorqueSpeedCurves(
                [(robot.names[i], i, curve) for i, curve in
                 zip(self.curve_rows, task.torque_curves.values(), strict=True)],
                self.B1, self.free))
        if task.path is not None:
            kinds.append(PathTube(task.path, self.path_points, self.path_basis,
                                  self.path_half_width, self.B0, self.free, self._ancestors))
        if task.orientation is not None:
            kinds.append(Orientation(np.array(task.orientation.direction),
                                     task.orientation.tolerance, self.orientation_basis, N))
        bounds = [(joint, kind, self._load_component_rows(joint, kind), limit)
                  for joint, spec in task.constraint_load_limits.items()
                  for kind, limit in spec.items()]
        if bounds:
            kinds.append(ConstraintLoadBounds(bounds, N))
        return kinds

    # ---------------------------------------------------------------- variables

    def control_points(self, x: np.ndarray) -> np.ndarray:
        """Full control points (nc, nv) from the free vector x (n,)."""
        full = np.zeros((self.nc, self.nv))
        full[:, self.free] = np.asarray(x).reshape(self.nc, len(self.free))
        return full

    def vector(self, control_points: np.ndarray) -> np.ndarray:
        """Free vector x (n,) from full control points (nc, nv)."""
        return np.ascontiguousarray(control_points[:, self.free]).reshape(-1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint limits on every control point (convex-hull property), each (n,)."""
        lower = np.tile(self.robot.lower[self.free], self.nc)
        upper = np.tile(self.robot.upper[self.free], self.nc)
        return np.maximum(lower, -BIG), np.minimum(upper, BIG)

    def linear_equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """Rest-to-rest rows ``A x = 0`` (:class:`RestToRest`); A (m, n)."""
        if self.rest_to_rest is None:
            return np.zeros((0, self.n)), np.zeros(0)
        return self.rest_to_rest.matrix()

    # ---------------------------------------------------------------- evaluation

    def evaluate(self, x: np.ndarray) -> Evaluation:
        """Trajectories, torques and kinematics at x, with derivatives (cached)."""
        x = np.asarray(x, dtype=float)
        if self._cache is not None and np.array_equal(self._cache.x, x):
            return self._cache
        P = self.control_points(x)
        q, v, a = self.B0 @ P, self.B1 @ P, self.B2 @ P
        d = self.dynamics.derivatives(q, v, a)
        rows, cols = self.rows, self.free
        chain = (np.einsum("krj,kc->krcj", d.dtau_dq[:, rows][:, :, cols], self.B0)
                 + np.einsum("krj,kc->krcj", d.dtau_dv[:, rows][:, :, cols], self.B1)
                 + np.einsum("krj,kc->krcj", d.dtau_da[:, rows][:, :, cols], self.B2))
        dtau = chain.reshape(len(q), len(rows), self.n)
        position = dposition = axis = daxis = twists = None
        if self.ee_frame is not None:
            position, jac_p, axis, jac_w, twists = self._kinematics(q)
            # d/dP[c, j] of a function of q_k: its q-Jacobian column j times B0[k, c].
            dposition = np.einsum("kij,kc->kicj", jac_p[:, :, cols], self.B0).reshape(
                len(q), 3, self.n)
            daxis = np.einsum("kij,kc->kicj", jac_w[:, :, cols], self.B0).reshape(
                len(q), 3, self.n)
        self._cache = Evaluation(x=x.copy(), q=q, v=v, a=a, tau=d.tau, dtau=dtau, rows=rows,
                                 position=position, dposition=dposition, axis=axis,
                                 daxis=daxis, twists=twists)
        return self._cache

    def _kinematics(self, q: np.ndarray):
        """End-effector point, its Jacobian, the oriented axis, its Jacobian, and the world
        joint Jacobians (for :meth:`constraint_curvature`)."""
        model, data, fid = self.robot.model, self._data, self.ee_frame
        n = len(q)
        twists = np.empty((n, 6, self.nv))
        local_axis = np.eye(3)["xyz".index(self.task.orientation.axis)] \
            if self.task.orientation else np.array([0.0, 0.0, 1.0])
        rotation, origin, jac = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6, self.nv))
        for k in range(n):  # Pinocchio calls only; the algebra is batched below
            twists[k] = pin.computeJointJacobians(model, data, q[k])
            pin.updateFramePlacement(model, data, fid)
            pose = data.oMf[fid]
            rotation[k], origin[k] = pose.rotation, pose.translation
            jac[k] = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED).reshape(
                6, self.nv)
        lever = rotation @ self.ee_point
        pos = origin + lever
        linear, angular = np.swapaxes(jac[:, :3], 1, 2), np.swapaxes(jac[:, 3:], 1, 2)
        # Velocity of a point offset by `lever` from the frame origin: v + w x lever.
        jac_p = np.swapaxes(linear + cross(angular, lever[:, None]), 1, 2)
        axis = rotation @ local_axis
        jac_w = np.swapaxes(cross(angular, axis[:, None]), 1, 2)  # d(R a) = w x (R a)
        return pos, jac_p, axis, jac_w, twists

    # ---------------------------------------------------------------- cost

    def residuals(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals r of the sum-of-squares part of the cost (cost = sum r^2), and dr/dx.

        Energy: ``sqrt(w_k) tau_ki`` over real joints; plus, for every weighted joint,
        ``sqrt(w_k weight) F_k`` over its fictitious force components.
        """
        e = self.evaluate(x)
        root_w = np.sqrt(self.weights * self.cost_scale)[:, None]
        r, jr = [], []
        if self.task.cost == "energy":
            idx = e.positions(self.real)
            r.append((root_w * e.tau[:, self.real]).reshape(-1))
            jr.append((root_w[:, :, None] * e.dtau[:, idx]).reshape(-1, self.n))
        for joint, weight in self.task.constraint_load_weight.items():
            force_rows = self.load_rows[joint]
            ridx = e.positions(force_rows)
            scale = root_w * np.sqrt(weight)
            r.append((scale * e.tau[:, force_rows]).reshape(-1))
            jr.append((scale[:, :, None] * e.dtau[:, ridx]).reshape(-1, self.n))
        if not r:
            return np.zeros(0), np.zeros((0, self.n))
        return np.concatenate(r), np.concatenate(jr)

    def cost_factor(self, x: np.ndarray) -> np.ndarray:
        """L (m, n) with ``L'L`` the convex part of the cost's Hessian (its Gauss–Newton
        matrix): for a sum of squares ``sqrt(2) dr/dx``; for the metabolic cost also the
        rows ``sqrt(w c_p) dp`` and ``sqrt(w c_tau) dtau`` of every real joint and sample,
        with ``p = tau q'`` and ``c`` the curvature of each smoothed ``|.|``'s majorizing
        parabola (:func:`~fictload.planning.costs.metabolic_majorizer`; the exact
        curvature is ~0 away from the kink, and a step on it overshoots the kink). The
        rest of the Hessian, the difference to the exact curvature included, is in
        :meth:`second_order`.
        """
        factor = [np.sqrt(2.0) * self.residuals(x)[1]]
        if self.task.cost == "metabolic":
            e, w = self.evaluate(x), self.weights[:, None] * self.cost_scale
            dpower, dtau = self._metabolic_jacobians(e)
            bend_p, bend_tau = metabolic_majorizer(e.tau[:, self.real], e.v[:, self.real],
                                                   self.maintenance_heat(),
                                                   self.task.metabolic.smoothing)
            factor += [(np.sqrt(w * bend_p)[:, :, None] * dpower).reshape(-1, self.n),
                       (np.sqrt(w * bend_tau)[:, :, None] * dtau).reshape(-1, self.n)]
        return np.concatenate(factor)

    def _metabolic_jacobians(self, e: Evaluation) -> tuple[np.ndarray, np.ndarray]:
        """d(tau_i q'_i)/dx and d tau_i/dx of the real joints at every sample, (N, n_real, n)."""
        real = self.real
        dtau = e.dtau[:, e.positions(real)]
        dpower = (e.v[:, real, None] * dtau
                  + e.tau[:, real, None] * self._real_velocity_jacobian)
        return dpower, dtau

    @contextmanager
    def unit_cost_at(self, x0: np.ndarray) -> Iterator[None]:
        """Within the block the cost is scaled to 1 at ``x0`` (:attr:`cost_scale`), so that
        the solvers' tolerances are relative whatever the loads (1 N or 10 kN differ by
        1e3 in energy); afterwards it is unscaled again."""
        self.cost_scale = 1.0
        self.cost_scale = 1.0 / max(self.objective(x0)[0], 1e-12)
        try:
            yield
        finally:
            self.cost_scale = 1.0

    @property
    def least_squares(self) -> bool:
        """True if the whole cost is a sum of squares (Gauss–Newton applies)."""
        return self.task.cost == "energy"

    def objective(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Scaled cost and its gradient."""
        r, jr = self.residuals(x)
        value, grad = float(r @ r), 2.0 * jr.T @ r
        if self.task.cost == "metabolic":
            extra, extra_grad = self._metabolic(x)
            value, grad = value + extra, grad + extra_grad
        return value, grad

    def _metabolic(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        e, spec = self.evaluate(x), self.task.metabolic
        real = self.real
        idx = e.positions(real)
        rate, drate_tau, drate_v = metabolic_rate(e.tau[:, real], e.v[:, real],
                                                  self.maintenance_heat(), spec.smoothing)
        w = self.weights[:, None] * self.cost_scale
        value = float(np.sum(w * rate)) + spec.basal * self.task.duration * self.cost_scale
        # d/dx: through tau (dtau) and through q' (B1 on the joint's own columns).
        grad = np.einsum("ki,kin->n", w * drate_tau, e.dtau[:, idx])
        nf = len(self.free)
        dv = np.einsum("ki,kc->ci", w * drate_v, self.B1)  # (nc, n_real) on own columns
        grad += dv.reshape(-1) if nf == len(real) else _scatter(dv, real, self.free)
        return value, grad

    def maintenance_heat(self) -> np.ndarray:
        """h_i of eq. 12 per real joint."""
        return maintenance_heat(self.task, self.effort[self.real])

    # ---------------------------------------------------------------- constraints

    def constraint_names(self) -> list[RowName]:
        """(kind, joint or '', sample index) of every inequality row, in order."""
        return list(self._names)

    def inequalities(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                   np.ndarray]:
        """Scaled inequality constraints ``l <= c(x) <= u``: (c, J, l, u)."""
        e = self.evaluate(x)
        rows = Rows.stack([kind.rows(e) for kind in self.kinds], self.n)
        return rows.value, rows.jacobian, rows.lower, rows.upper

    def max_violation(self, x: np.ndarray) -> float:
        """Largest violation of any row, bound or equality at x (scaled units)."""
        c, _, lower, upper = self.inequalities(x)
        lb, ub = self.bounds()
        A, b = self.linear_equalities()
        return float(max(np.max(np.maximum(c - upper, lower - c), initial=0.0),
                         np.max(np.maximum(x - ub, lb - x), initial=0.0),
                         np.max(np.abs(A @ x - b), initial=0.0)))

    def _moving_directions(self, candidates: np.ndarray, jacobian: str) -> np.ndarray:
        """The candidate unit directions (rows) along which the end effector can move.

        A planar arm cannot move out of its plane: that row would be constant, with a zero
        gradient, and is dropped (checked at a few deterministic configurations).
        """
        rng = np.random.default_rng(0)
        lower = np.maximum(self.robot.lower, -np.pi)
        upper = np.minimum(self.robot.upper, np.pi)
        q = np.zeros((5, self.nv))
        q[:, self.real] = rng.uniform(lower[self.real], upper[self.real], (5, len(self.real)))
        _, jac_p, _, jac_w, _ = self._kinematics(q)
        jac = jac_p if jacobian == "position" else jac_w
        motion = np.abs(np.einsum("mi,kij->mkj", candidates, jac)).sum(axis=(1, 2))
        return candidates[motion > 1e-9]

    def _path_basis(self) -> tuple[np.ndarray, float]:
        """Directions constrained by the path and the box half-width [m]."""
        path = self.task.path
        if path.timing == "free":
            axis = path.points[-1] - path.points[0]
            axis /= np.linalg.norm(axis)
            # Two unit vectors across the line.
            helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
            first = np.cross(axis, helper)
            first /= np.linalg.norm(first)
            candidates = np.array([first, np.cross(axis, first)])
        else:
            candidates = np.eye(3)
        basis = self._moving_directions(candidates, "position")
        fixed = [c for c in candidates if not any(np.allclose(c, b) for b in basis)]
        if fixed:
            q = np.zeros((1, self.nv))
            reach = self._kinematics(q)[0][0]
            for direction in fixed:
                offset = (self.path_points - reach) @ direction
                if np.abs(offset).max() > path.tolerance:
                    raise TaskError(f"{self.task.source}: field 'path': the end effector "
                                    f"cannot move along {np.round(direction, 6).tolist()}, "
                                    f"but the path leaves its reach by "
                                    f"{np.abs(offset).max():.4g} m in that direction")
        if len(basis) == 0:
            raise TaskError(f"{self.task.source}: field 'end_effector': the end effector "
                            "cannot move at all")
        return basis, path.tolerance / np.sqrt(len(basis))

    def _orientation_basis(self) -> np.ndarray:
        """Unit vectors across the orientation direction the axis can move along."""
        d = np.array(self.task.orientation.direction)
        helper = np.eye(3)[int(np.argmin(np.abs(d)))]
        first = np.cross(d, helper)
        first /= np.linalg.norm(first)
        return self._moving_directions(np.array([first, np.cross(d, first)]), "axis")

    def constraint_curvature(self, x: np.ndarray, z_in: np.ndarray) -> np.ndarray:
        """``sum_i z_i grad^2 c_i`` over the kinds whose curvature needs no dynamics second
        derivatives (:attr:`ConstraintKind.gauss_newton`: the path rows), (n, n): what
        Gauss–Newton misses along the path tube. The curvature of the torques is
        :meth:`second_order`'s business (it costs N (1 + 2 n_free) RNEA derivatives).
        """
        out = np.zeros((self.n, self.n))
        if not len(z_in):
            return out
        e = self.evaluate(x)
        for kind, rows in zip(self.kinds, self._slices, strict=True):
            if kind.gauss_newton:
                matrix = kind.curvature(e, z_in[rows]).matrix
                if matrix is not None:
                    out += matrix
        return out

    def second_order(self, x: np.ndarray, z_in: np.ndarray) -> np.ndarray:
        """The Lagrangian Hessian beyond the cost's Gauss–Newton matrix, (n, n).

        The Hessian of the scaled cost minus ``L'L`` (:meth:`cost_factor`) plus
        ``sum_i z_i grad^2 c_i`` over the rows ``c`` of :meth:`inequalities`, each kind's
        from its :meth:`ConstraintKind.curvature`. For a sum of squares ``sum r^2`` the
        cost part is ``2 sum r grad^2 r``; for the metabolic cost see
        :func:`~fictload.planning.costs.metabolic_curvature`. Everything that is a
        function of the torques enters through one :meth:`torque_curvature` call.
        """
        e = self.evaluate(x)
        w = (self.weights * self.cost_scale)[:, None]
        weights = np.zeros((len(self.times), self.nv))  # on d^2 tau_ki / dx^2
        out = np.zeros((self.n, self.n))
        if self.task.cost == "energy":
            weights[:, self.real] += 2.0 * w * e.tau[:, self.real]
        else:
            # Metabolic: phi'(p) (v d2tau + dtau dv' + dv dtau') + h phi'(tau) d2tau
            # (:func:`~fictload.planning.costs.metabolic_curvature`).
            tau, vel = e.tau[:, self.real], e.v[:, self.real]
            heat, smoothing = self.maintenance_heat(), self.task.metabolic.smoothing
            _, drate_tau, _ = metabolic_rate(tau, vel, heat, smoothing)
            exact_p, slope_p, exact_tau = metabolic_curvature(tau, vel, heat, smoothing)
            weights[:, self.real] += w * drate_tau
            cross_terms = np.einsum("kj,kjn,kjm->nm", w * slope_p,
                                    e.dtau[:, e.positions(self.real)],
                                    self._real_velocity_jacobian)
            out += cross_terms + cross_terms.T
            # The exact curvature of the smoothed |.| terms minus the majorizer's that
            # cost_factor put into L'L (negative: the majorizer lies above).
            major_p, major_tau = metabolic_majorizer(tau, vel, heat, smoothing)
            for jac, excess in zip(self._metabolic_jacobians(e),
                                   (major_p - exact_p, major_tau - exact_tau), strict=True):
                rows = (np.sqrt(w * excess)[:, :, None] * jac).reshape(-1, self.n)
                out -= rows.T @ rows
        for joint, weight in self.task.constraint_load_weight.items():
            rows = self.load_rows[joint]
            weights[:, rows] += 2.0 * weight * w * e.tau[:, rows]
        for kind, rows in zip(self.kinds, self._slices, strict=True):
            curvature = kind.curvature(e, z_in[rows]) if not kind.gauss_newton else None
            if curvature is not None and curvature.torque is not None:
                weights += curvature.torque
            if curvature is not None and curvature.matrix is not None:
                out += curvature.matrix
        out += self.torque_curvature(x, weights)
        out += self.constraint_curvature(x, z_in)
        return 0.5 * (out + out.T)

    def torque_curvature(self, x: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """``sum_k sum_i weights[k, i] grad^2_x tau_i(t_k)``, (n, n).

        Pinocchio's Python bindings have no second-order RNEA derivatives, so the per-sample
        Hessian of ``phi_k = weights_k . tau(q, v, a)`` over (q, v, a) comes from forward
        differences of the exact first derivatives (one batched call over ``N (1 + 2 n_free)``
        states, relative error ~1e-7): ``d^2 tau / da^2 = 0`` and ``d^2 tau / dv da = 0``
        (``d tau / da = M(q)``), the rest by perturbing q and v. It is then chained
        through the basis matrices.

        Args:
            x: The point, shape (n,).
            weights: Coefficients per sample and velocity row, shape (N, nv).
        """
        e = self.evaluate(x)
        N, nv = e.q.shape
        cols = self.free
        nf = len(cols)
        # Only the free coordinates are perturbed (the fictitious ones stay at zero), so
        # a call costs N (1 + 2 n_free) states.
        step = 1e-6
        eye = step * np.eye(nv)[cols]  # (nf, nv)
        q = np.concatenate([e.q, (e.q[:, None] + eye).reshape(-1, nv),
                            np.repeat(e.q, nf, axis=0)])
        v = np.concatenate([e.v, np.repeat(e.v, nf, axis=0),
                            (e.v[:, None] + eye).reshape(-1, nv)])
        a = np.concatenate([e.a, np.repeat(e.a, nf, axis=0), np.repeat(e.a, nf, axis=0)])
        d = self.dynamics.derivatives(q, v, a)
        lam = np.concatenate([weights, np.repeat(weights, nf, axis=0),
                              np.repeat(weights, nf, axis=0)])
        # Gradients of phi over the free q, v, a at every state: (3, states, nf).
        grads = np.stack([np.einsum("si,sij->sj", lam, m)[:, cols]
                          for m in (d.dtau_dq, d.dtau_dv, d.dtau_da)])
        base = grads[:, :N]
        by_q = (grads[:, N:N + N * nf].reshape(3, N, nf, nf) - base[:, :, None]) / step
        by_v = (grads[:, N + N * nf:].reshape(3, N, nf, nf) - base[:, :, None]) / step
        # by_q[b, k, j, i] = d(grad_b phi)_i / d q_j.  Blocks H[k, b, i, c, j] (b, c: q v a).
        hess = np.zeros((N, 3, nf, 3, nf))
        hess[:, 0, :, 0] = 0.5 * (by_q[0] + np.swapaxes(by_q[0], 1, 2))
        hess[:, 1, :, 1] = 0.5 * (by_v[1] + np.swapaxes(by_v[1], 1, 2))
        qv = 0.5 * (np.swapaxes(by_v[0], 1, 2) + by_q[1])  # d^2 phi / dq_i dv_j
        hess[:, 0, :, 1] = qv
        hess[:, 1, :, 0] = np.swapaxes(qv, 1, 2)
        hess[:, 2, :, 0] = np.swapaxes(by_q[2], 1, 2)  # d^2 phi / da_i dq_j
        hess[:, 0, :, 2] = by_q[2]
        return _chained_through_support(np.stack([self.B0, self.B1, self.B2]), hess,
                                        self.nc).reshape(self.n, self.n)

    def _constraint_load_rows(self) -> dict[str, list[int]]:
        """Fictitious force rows per joint used by constraint-load limits or costs."""
        out: dict[str, list[int]] = {}
        wanted = {*self.task.constraint_load_limits, *self.task.constraint_load_weight}
        for joint in wanted:
            out[joint] = self._load_component_rows(joint, "force")
        for joint, spec in self.task.constraint_load_limits.items():
            if "moment" in spec:
                out[joint] = out[joint] + self._load_component_rows(joint, "moment")
        return out

    def _load_component_rows(self, joint: str, kind: str) -> list[int]:
        site = self.robot.sites.get(joint)
        prefix = "f" if kind == "force" else "m"
        rows = [r.row for r in (site.rows if site else ()) if r.component.startswith(prefix)]
        if not rows:
            raise TaskError(f"constraint-load {kind} at joint {joint} needs fictitious joints "
                            f"with {prefix}x/{prefix}y/{prefix}z components at {joint} "
                            "(add them under 'fictitious')")
        return rows


def _chained_through_support(basis: np.ndarray, hess: np.ndarray, nc: int) -> np.ndarray:
    """``sum_k sum_{b,e} basis[b, k, c] hess[k, b, i, e, j] basis[e, k, d]``, (nc, m, nc, m).

    Each sample's basis rows are nonzero on a window of degree + 1 control points only
    (a B-spline's support), so each sample adds one dense (window x window) block: on
    the human task this is ~10x cheaper than contracting over every control point.

    Args:
        basis: B0, B1, B2 stacked, shape (3, N, nc).
        hess: Per-sample Hessian blocks over (q, q', q'') x joints, shape (N, 3, m, 3, m).
        nc: Number of control points.
    """
    N, m = hess.shape[0], hess.shape[2]
    nonzero = np.any(basis != 0.0, axis=0)  # (N, nc)
    first = np.argmax(nonzero, axis=1)
    last = nc - 1 - np.argmax(nonzero[:, ::-1], axis=1)
    width = int(np.max(last - first)) + 1
    start = np.minimum(first, nc - width)
    window = start[:, None] + np.arange(width)  # (N, width)
    local = np.take_along_axis(basis, window[None], axis=2)  # (3, N, width)
    local = np.ascontiguousarray(np.transpose(local, (1, 0, 2)))  # (N, 3, width)
    # [k, c, i, e, j] then [k, c, i, j, d]
    left = np.matmul(np.swapaxes(local, 1, 2), hess.reshape(N, 3, -1)).reshape(
        N, width, m, 3, m)
    blocks = np.matmul(np.swapaxes(left, 3, 4), local[:, None, None])
    out = np.zeros((nc, m, nc, m))
    for k in range(N):
        rows = slice(start[k], start[k] + width)
        out[rows, :, rows, :] += np.transpose(blocks[k], (0, 1, 3, 2))
    return out


def _scatter(values: np.ndarray, real: np.ndarray, free: np.ndarray) -> np.ndarray:
    """(nc, n_real) gradient block -> (nc * n_free,) with real joints in their columns."""
    out = np.zeros((values.shape[0], len(free)))
    position = {int(j): k for k, j in enumerate(free)}
    for col, j in enumerate(real):
        out[:, position[int(j)]] = values[:, col]
    return out.reshape(-1)
