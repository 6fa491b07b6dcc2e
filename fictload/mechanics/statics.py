"""Static analysis along a path: load-aware inverse kinematics and torque-limit margins.

Used for the planner's automatic initial guess and by ``fictload check``: at each path
point, over the configurations that put the end effector on it,

* :meth:`StaticAnalysis.ik` finds the one with the smallest static torques (gravity and
  external loads, relative to the actuator limits) — a load-effective posture;
* :meth:`StaticAnalysis.margin` finds the best achievable static torque-limit margin
  ``s = min_i (1 - |tau_i| / tau_max_i)``. A negative best margin means no posture on the
  path can *hold still* there within the limits. That is a screen, not a verdict on the
  motion: a moving arm's inertial torques can offset gravity and the loads (a redundant
  arm can accelerate along its self-motion without moving the end effector), so a
  flagged task may still have a dynamic solution; the planner decides on the transcribed
  dynamic problem (:mod:`fictload.planning.feasibility`).

Both are small smooth NLPs solved by scipy's SLSQP from several deterministic starts.

Whether a point is out of reach is claimed only with a proof: :meth:`StaticAnalysis.reach`
bounds the tool point's distance from the base over every posture (the triangle
inequality along the chain, through points on the joint axes, with the prismatic
ranges), and a point farther than that bound plus the path's tolerance is out of reach
(:meth:`StaticAnalysis.out_of_reach`). An inverse kinematics that fails from every start
proves nothing; :meth:`StaticAnalysis.nearest` is the most robust posture search there is
here (damped least squares from many starts), and what it does not reach is left to the
dynamic problem.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from ..exceptions import TaskError
from ..robot.model import RobotModel
from .dynamics import InverseDynamics
from .loads import ExternalLoad

COLD_ITERATIONS = 200
"""SLSQP iterations of an inverse-kinematics posture. On the redundant human arm, 13 of the
41 warm-started samples of the ``relative`` seed run into it (two thirds of that seed's
construction time; after 30 iterations the objective is within 2e-11 of its value at 200,
the posture within 3e-4 rad). A cap of 50 there would have cut the construction from 5.8 to
2.2 s, but the slightly different seed changed the human metabolic plan (which that seed
wins) from 219.99 to 241.03 after the task's 200 iterations, so every posture keeps 200."""


@dataclass(frozen=True)
class Margin:
    """Best static torque-limit margin at one path point.

    Attributes:
        margin: ``min_i (1 - |tau_i| / tau_max_i)`` at the best posture (negative:
            infeasible; -0.01 means 1 % over a limit).
        joint: The first (base-most) joint that binds at that posture.
        binding: Every joint within 1e-4 of the worst ratio there (the best posture
            usually balances several).
        q: The posture (real joints), shape (n,).
        tau: Its static torques (real joints) [N m], shape (n,).
        position_error: Distance of the end effector from the point [m].
    """

    margin: float
    joint: str
    binding: tuple[str, ...]
    q: np.ndarray
    tau: np.ndarray
    position_error: float


class StaticAnalysis:
    """Static torques and end-effector kinematics of the real joints of a model.

    Args:
        robot: The model (fictitious joints are held at zero).
        loads: External loads.
        frame: End-effector link.
        point: Point on it [m], shape (3,).
        effort: Torque limits per joint, ``inf`` for none, shape (nv,).
    """

    def __init__(self, robot: RobotModel, loads: tuple[ExternalLoad, ...], frame: str,
                 point: np.ndarray, effort: np.ndarray) -> None:
        self.robot = robot
        self.real = robot.real_indices
        self._real_block = np.ix_(self.real, self.real)
        self._zero = np.zeros((1, robot.nv))
        self.dynamics = InverseDynamics(robot.model, loads, robot.joint_terms)
        self.frame = robot.frame_id(frame)
        self.point = np.asarray(point, dtype=float)
        self.data = robot.model.createData()
        effort = np.asarray(effort, dtype=float)[self.real]
        self.limited = np.isfinite(effort)
        # Torques are compared relative to a strength: the task's limit, else the model's
        # own, else the largest known one (or 1 N m); this keeps the IK cost O(1).
        model_effort = np.asarray(robot.effort, dtype=float)[self.real]
        known = np.where(self.limited, effort, model_effort)
        finite = known[np.isfinite(known)]
        self.scale = np.where(np.isfinite(known), known, finite.max() if finite.size else 1.0)
        self.lower = np.maximum(robot.lower[self.real], -10 * np.pi)
        self.upper = np.minimum(robot.upper[self.real], 10 * np.pi)
        # SLSQP asks for the objective, the constraints and their Jacobians separately at
        # the same point: each is computed once per point.
        self._memo: dict[str, tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]] = {}
        self.axes = self._task_axes()
        self._reach: float | None = None

    def _cached(self, key: str, q_real: np.ndarray, compute):
        hit = self._memo.get(key)
        if hit is not None and np.array_equal(hit[0], q_real):
            return hit[1]
        value = compute(np.array(q_real, dtype=float))
        self._memo[key] = (np.array(q_real, dtype=float), value)
        return value

    def full(self, q_real: np.ndarray) -> np.ndarray:
        """Real-joint values -> full configuration with fictitious joints at zero."""
        out = np.zeros(self.robot.nv)
        out[self.real] = q_real
        return out

    def position(self, q_real: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector point [m] (3,) and its Jacobian w.r.t. the real joints (3, n)."""
        return self._cached("position", q_real, self._position)

    def _position(self, q_real: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        model, data = self.robot.model, self.data
        q = self.full(q_real)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, self.frame)
        pose = data.oMf[self.frame]
        lever = pose.rotation @ self.point
        jac = pin.getFrameJacobian(model, data, self.frame, pin.LOCAL_WORLD_ALIGNED)
        jac = jac.reshape(6, model.nv)
        cross = np.array([[0, -lever[2], lever[1]], [lever[2], 0, -lever[0]],
                          [-lever[1], lever[0], 0]])
        jp = jac[:3] - cross @ jac[3:]
        return pose.translation + lever, jp[:, self.real]

    def _task_axes(self) -> np.ndarray:
        """World axes along which the end effector can move at all (planar arms: 2)."""
        rng = np.random.default_rng(0)
        rows = np.zeros(3)
        for _ in range(5):
            q = rng.uniform(np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi))
            rows += np.abs(self.position(q)[1]).sum(axis=1)
        return np.flatnonzero(rows > 1e-9)

    def static_torque(self, q_real: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Static torques (real joints) [N m] (n,) and d tau / d q_real (n, n)."""
        return self._cached("torque", q_real, self._static_torque)

    def _static_torque(self, q_real: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = self.dynamics.derivatives(self.full(q_real)[None], self._zero, self._zero)
        return d.tau[0, self.real], d.dtau_dq[0][self._real_block]

    def _equality(self, target: np.ndarray):
        axes = self.axes

        def fun(z: np.ndarray) -> np.ndarray:
            return (self.position(z[:len(self.real)])[0] - target)[axes]

        def jac(z: np.ndarray) -> np.ndarray:
            out = np.zeros((len(axes), len(z)))
            out[:, :len(self.real)] = self.position(z[:len(self.real)])[1][axes]
            return out

        return {"type": "eq", "fun": fun, "jac": jac}

    def ik(self, target: np.ndarray, seeds: list[np.ndarray],
           previous: np.ndarray | None = None, smoothness: float = 1e-3) -> np.ndarray:
        """Posture on ``target`` with the smallest relative static torques.

        Minimises ``sum (tau_i / tau_max_i)^2 + smoothness * |q - previous|^2``.
        """
        def objective(q: np.ndarray) -> tuple[float, np.ndarray]:
            tau, dtau = self.static_torque(q)
            rel = tau / self.scale
            value = float(rel @ rel)
            grad = 2 * (rel / self.scale) @ dtau
            if previous is not None:
                diff = q - previous
                value += smoothness * float(diff @ diff)
                grad = grad + 2 * smoothness * diff
            return value, grad

        best, best_value, stopped = None, np.inf, []
        for seed in seeds:
            res = minimize(objective, np.clip(seed, self.lower, self.upper), jac=True,
                           method="SLSQP", bounds=list(zip(self.lower, self.upper, strict=True)),
                           constraints=[self._equality(target)],
                           options={"maxiter": COLD_ITERATIONS, "ftol": 1e-12})
            error = np.linalg.norm(self.position(res.x)[0] - target)
            if error < 1e-6 and res.fun < best_value:
                best, best_value = res.x, res.fun
            stopped.append(res.x)
        if best is None:
            # SLSQP may stop (iteration cap) a little off the point on long chains (seen at
            # 30 links): rescue with a kinematic projection, which keeps the posture.
            for q in (self.project(target, x) for x in stopped):
                value = objective(q)[0]
                if np.linalg.norm(self.position(q)[0] - target) < 1e-6 and value < best_value:
                    best, best_value = q, value
        if best is None:
            return None
        return best

    def project(self, target: np.ndarray, q: np.ndarray, iterations: int = 30) -> np.ndarray:
        """The posture nearest ``q`` (to first order) that puts the point on ``target``.

        Damped Gauss–Newton on the position error along the movable axes
        (``dq = -J'(JJ' + lambda I)^-1 e``), clipped to the joint limits; stops below 1e-12 m.
        """
        q = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        for _ in range(iterations):
            point, jac = self.position(q)
            error = (point - target)[self.axes]
            if np.linalg.norm(error) < 1e-12:
                break
            jac = jac[self.axes]
            damping = 1e-9 * max(1.0, float(np.trace(jac @ jac.T)))
            step = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(len(error)), error)
            q = np.clip(q - step, self.lower, self.upper)
        return q

    def reach(self) -> float:
        """An upper bound [m] on the tool point's distance from the world origin over every
        posture within the joint limits (fictitious joints at zero): ``inf`` if a joint is
        not a one-axis revolute or prismatic joint, or a prismatic range is unbounded.

        Each revolute joint's axis is fixed in its parent, so the distance between a point
        on one joint's axis and a point on the next one's is a constant of the chain (for a
        prismatic joint, the largest over its range, reached at an end: the distance is
        convex in the stroke). Their sum, with the world origin first and the tool point
        last, bounds the distance by the triangle inequality, for any choice of the points
        along the axes; the points are chosen to make it small (a convex minimisation;
        any choice is a valid bound, so its convergence does not matter).
        """
        model = self.robot.model
        joint = model.frames[self.frame].parentJoint
        chain = []
        while joint > 0:
            chain.append(joint)
            joint = model.parents[joint]
        chain.reverse()
        data = model.createData()
        q0 = pin.neutral(model)
        pin.computeJointJacobians(model, data, q0)
        real = set(self.robot.real_indices.tolist())
        segments = []  # (offset, axis of the joint's own point, axis of the parent's, strokes)
        previous_axis = np.zeros(3)
        for j in chain:
            if model.joints[j].nv != 1:
                return float("inf")
            iv = model.joints[j].idx_v
            motion = pin.getJointJacobian(model, data, j, pin.LOCAL)[:, iv]
            linear, angular = motion[:3], motion[3:]
            placement = model.jointPlacements[j]
            if np.linalg.norm(angular) > 1e-12 and np.linalg.norm(linear) < 1e-12:
                axis, strokes = angular / np.linalg.norm(angular), (0.0,)
            elif np.linalg.norm(angular) < 1e-12:
                axis = linear / np.linalg.norm(linear)
                iq = model.joints[j].idx_q
                lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
                if iv not in real:
                    strokes = (0.0,)
                elif not (np.isfinite(lo) and np.isfinite(hi)) or max(abs(lo), abs(hi)) > 1e6:
                    return float("inf")
                else:
                    strokes = (float(lo), float(hi))
            else:
                return float("inf")  # a helical joint
            segments.append((placement.translation.copy(), placement.rotation @ axis,
                             previous_axis, strokes))
            previous_axis = axis
        tip_frame = model.frames[self.frame].placement
        tip = tip_frame.translation + tip_frame.rotation @ self.point

        def bound(lam: np.ndarray) -> float:
            total, before = 0.0, 0.0
            for (offset, axis, parent_axis, strokes), own in zip(segments, lam, strict=True):
                total += max(float(np.linalg.norm(offset + (own + q) * axis
                                                  - before * parent_axis)) for q in strokes)
                before = own
            return total + float(np.linalg.norm(tip - before * previous_axis))

        if not segments:
            return float(np.linalg.norm(tip))
        zero = np.zeros(len(segments))
        best = minimize(bound, zero, method="Powell", options={"xtol": 1e-6, "maxiter": 50})
        return float(min(bound(zero), bound(np.asarray(best.x, dtype=float))))

    def out_of_reach(self, target: np.ndarray, tolerance: float) -> str | None:
        """Why ``target`` [m] is proven out of reach (farther from the base than
        :meth:`reach` plus ``tolerance`` [m], how far the path may stray), else None."""
        if self._reach is None:
            self._reach = self.reach()
        distance = float(np.linalg.norm(target))
        if distance > self._reach + tolerance:
            return (f"{distance:.4g} m from the base, beyond the {self._reach:.4g} m the "
                    f"chain can reach in any posture (+ the path's tolerance "
                    f"{tolerance:.3g} m)")
        return None

    def nearest(self, target: np.ndarray, starts: list[np.ndarray], restarts: int = 32,
                iterations: int = 100) -> np.ndarray:
        """The posture (real joints), shape (n,), that brings the point closest to
        ``target`` [m] found from ``starts`` and then ``restarts`` random postures:
        Levenberg–Marquardt on the position error, clipped to the joint limits (the
        damping grows where a step does not reduce the error, e.g. at a joint limit or a
        singularity). Stops at the first posture within 1e-9 m."""
        best, best_error = None, np.inf
        candidates = [*starts, *self.seeds(restarts + 1, rng_seed=1)[1:]]
        for start in candidates:
            q = self._levenberg_marquardt(target, start, iterations)
            error = float(np.linalg.norm(self.position(q)[0] - target))
            if error < best_error:
                best, best_error = q, error
            if best_error < 1e-9:
                break
        return best

    def _levenberg_marquardt(self, target: np.ndarray, q: np.ndarray, iterations: int
                             ) -> np.ndarray:
        q = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        point, jac = self.position(q)
        error = (point - target)[self.axes]
        damping = 1e-6
        for _ in range(iterations):
            norm = float(np.linalg.norm(error))
            if norm < 1e-12:
                break
            J = jac[self.axes]
            step = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(len(error)), error)
            trial = np.clip(q - step, self.lower, self.upper)
            trial_point, trial_jac = self.position(trial)
            trial_error = (trial_point - target)[self.axes]
            if np.linalg.norm(trial_error) < norm:
                q, jac, error = trial, trial_jac, trial_error
                damping = max(damping / 10.0, 1e-12)
            else:
                damping *= 10.0
                if damping > 1e6:
                    break
        return q

    def posture_on(self, target: np.ndarray, starts: list[np.ndarray], tolerance: float,
                   where: str, search: bool = True) -> np.ndarray | None:
        """A posture on ``target`` (within 1e-6 m) if :meth:`nearest` finds one, else the
        closest one found; raises only if the point is proven out of reach.

        Args:
            target: The point [m], shape (3,).
            starts: Postures to start from first.
            tolerance: How far the path may stray [m] (the proof's allowance).
            where: ``file: path point [...] at t = ... s`` for the error.
            search: False: only the proof (returns None when there is none).

        Raises:
            TaskError: ``target`` is farther than :meth:`reach` allows.
        """
        proof = self.out_of_reach(target, tolerance)
        if proof is not None:
            link = self.robot.model.frames[self.frame].name
            raise TaskError(f"{where} is out of reach of '{link}': {proof}")
        return self.nearest(target, starts) if search else None

    def margin(self, target: np.ndarray, seeds: list[np.ndarray]) -> Margin | None:
        """Best static torque-limit margin over postures on ``target`` from ``seeds``;
        ``None`` if no start leads onto the point (out of reach)."""
        n = len(self.real)
        limited = np.flatnonzero(self.limited)

        def neg_margin(z: np.ndarray) -> tuple[float, np.ndarray]:
            grad = np.zeros_like(z)
            grad[-1] = -1.0
            return -z[-1], grad

        def limits(z: np.ndarray) -> np.ndarray:
            tau = self.static_torque(z[:n])[0][limited] / self.scale[limited]
            return np.concatenate([1 - z[-1] - tau, 1 - z[-1] + tau])

        def limits_jac(z: np.ndarray) -> np.ndarray:
            dtau = self.static_torque(z[:n])[1][limited] / self.scale[limited, None]
            ones = np.ones((len(limited), 1))
            return np.vstack([np.hstack([-dtau, -ones]), np.hstack([dtau, -ones])])

        best: Margin | None = None
        for seed in seeds:
            q0 = np.clip(seed, self.lower, self.upper)
            tau0 = self.static_torque(q0)[0][limited] / self.scale[limited]
            z0 = np.append(q0, 1 - np.abs(tau0).max(initial=0.0))
            res = minimize(neg_margin, z0, jac=True, method="SLSQP",
                           bounds=[*zip(self.lower, self.upper, strict=True), (-10, 1)],
                           constraints=[self._equality(target),
                                        {"type": "ineq", "fun": limits, "jac": limits_jac}],
                           options={"maxiter": 300, "ftol": 1e-12})
            found = self.margin_at(res.x[:n], target)
            if found.position_error >= 1e-6:
                # SLSQP can stop off the point when the margin is far below zero (a limit
                # far below the need): the projection keeps the posture's torques.
                found = self.margin_at(self.project(target, res.x[:n]), target)
            if found.position_error < 1e-6 and (best is None or found.margin > best.margin):
                best = found
        return best

    def margin_at(self, q: np.ndarray, target: np.ndarray) -> Margin:
        """The static torque-limit margin of posture ``q`` (real joints), shape (n,), whose
        end effector should be on ``target`` [m] (its distance is ``position_error``)."""
        q = np.asarray(q, dtype=float)
        tau = self.static_torque(q)[0]
        ratio = np.where(self.limited, np.abs(tau) / self.scale, 0.0)
        error = float(np.linalg.norm(self.position(q)[0] - target))
        names = [self.robot.names[i] for i in self.real[ratio >= ratio.max() - 1e-4]]
        return Margin(margin=float(1 - ratio.max()), joint=names[0], binding=tuple(names),
                      q=q, tau=tau, position_error=error)

    def seeds(self, count: int = 8, rng_seed: int = 0) -> list[np.ndarray]:
        """Deterministic starting postures inside the joint limits."""
        rng = np.random.default_rng(rng_seed)
        lo, hi = np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi)
        mid = np.clip(np.zeros(len(lo)), lo, hi)
        return [mid, *(rng.uniform(lo, hi) for _ in range(count - 1))]
