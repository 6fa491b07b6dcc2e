"""The strongest IPOPT peer: the planning problem written natively in CasADi.

:mod:`fictload.solvers.ipopt` hands IPOPT our own callbacks (Pinocchio derivatives,
finite-difference second derivatives). A skilled user would instead write the model in
CasADi and let its algorithmic differentiation give IPOPT exact first and second
derivatives. This module is that user's code, for the benchmark (``scripts/bench_planner.py``):

* the dynamics: a recursive Newton–Euler algorithm over the task's DH table (standard or
  modified convention, base and tool transforms, masses, centres of mass and inertias, the
  model's gravity, the task's external loads, passive joint terms), written in CasADi
  ``SX`` for one sample and mapped over the samples;
* the constraint loads at fictitious joints without fictitious joints: the wrench the
  parent side exerts on the child subtree, from the backward pass, in the joint's
  reporting frame (``docs/conventions.md``), moment about its origin;
* the transcription of :class:`~fictload.planning.transcription.Transcription` row for row:
  the same B-spline basis matrices and quadrature weights (our numbers, used as constants),
  the same cost (energy or metabolic, scaled to 1 at the start), the same scaled rows
  (torque limits, torque–speed curves, path tube, orientation, constraint-load bounds),
  rest-to-rest equalities and joint-limit bounds;
* IPOPT through ``casadi.nlpsol`` with CasADi's exact Lagrangian Hessian, or IPOPT's
  limited-memory one.

Only the constants are shared with our transcription (basis matrices, weights, path points
and directions, row bounds): the kinematics, dynamics and derivatives are independent, so
the tests compare the two at random points (``tests/test_casadi_native.py``).

CasADi is imported lazily (``fictload[bench]``): OpenSim and CasADi cannot share a process.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..exceptions import ModelError, SolverError
from ..extras import require_extra
from ..planning.constraint_kinds import BIG
from ..planning.transcription import Transcription
from ..robot.dh import DHTable, row_transform
from ..robot.fictitious import reporting_offset
from ..solvers.ipopt import _STATUSES  # IPOPT's return statuses, read as solve_ipopt does

_COMPONENT = {"fx": (0, 0), "fy": (0, 1), "fz": (0, 2), "mx": (1, 0), "my": (1, 1),
              "mz": (1, 2)}


def _casadi():
    require_extra("bench", "the CasADi-native peer")
    import casadi

    return casadi


@dataclass(frozen=True)
class NativeSolution:
    """One IPOPT solve of the CasADi-native transcription.

    Attributes:
        x: The solution, shape (n,).
        status: ``optimal`` | ``iteration_limit`` | ``infeasible`` | ``error`` (IPOPT's
            own verdict; the benchmark re-checks feasibility on our transcription).
        iterations: IPOPT iterations.
        cost: The unscaled cost at x (CasADi's value) [N^2 m^2 s or J].
        wall_time: ``nlpsol`` call [s].
        cpu_time: Its CPU time [s].
        build_time: Building this solver's ``nlpsol`` (CasADi generates the derivative
            functions; once per Hessian choice and settings, reused by later solves) [s].
        message: IPOPT's return status.
        lam_g: IPOPT's multipliers of the rows (equalities first), shape (m,).
        lam_x: Its multipliers of the bounds, shape (n,).
    """

    x: np.ndarray
    status: str
    iterations: int
    cost: float
    wall_time: float
    cpu_time: float
    build_time: float
    message: str
    lam_g: np.ndarray
    lam_x: np.ndarray


def _rz(casadi, angle):
    c, s = casadi.cos(angle), casadi.sin(angle)
    return casadi.vertcat(casadi.horzcat(c, -s, 0), casadi.horzcat(s, c, 0),
                          casadi.horzcat(0, 0, 1))


class _Chain:
    """The real chain of a DH table as constant transforms around each joint's motion.

    Joint i's frame after its motion, F_i, is ``F_(i-1) X_i M(q_i)`` (F_(-1): the world,
    ``M``: rotation about / translation along z); its DH frame {i} is ``F_i post_i``.
    Standard DH: ``{i} = {i-1} M(q) row(theta, d, a, alpha)`` (M commutes with Rz(theta)
    Tz(d)); modified: ``{i} = {i-1} row(...) M(q)``.
    """

    def __init__(self, table: DHTable) -> None:
        self.table = table
        joints = table.joints
        self.n = len(joints)
        self.revolute = [j.type == "revolute" for j in joints]
        rows = [row_transform(table.convention, *j.params) for j in joints]
        eye = np.eye(4)
        pre = [eye if table.convention == "standard" else r for r in rows]
        self.post = [r if table.convention == "standard" else eye for r in rows]
        self.before = [np.asarray(table.base) @ pre[0]] + [
            self.post[i - 1] @ pre[i] for i in range(1, self.n)]
        # Reporting frame J of joint i in F_i (child side at q = 0; docs/conventions.md).
        self.report = [np.linalg.inv(pre[i]) @ reporting_offset(table.convention, j)
                       for i, j in enumerate(joints)]
        self.mass = [float(j.mass) for j in joints]
        self.com = [self.post[i][:3, :3] @ np.asarray(j.com) + self.post[i][:3, 3]
                    for i, j in enumerate(joints)]
        self.inertia = [self.post[i][:3, :3] @ np.asarray(j.inertia) @ self.post[i][:3, :3].T
                        for i, j in enumerate(joints)]
        self.names = [j.name for j in joints]
        self.damping = np.array([j.damping for j in joints])
        self.stiffness = np.array([j.stiffness for j in joints])
        self.rest = np.array([j.rest for j in joints])
        self.coulomb = np.array([j.coulomb for j in joints])
        self.coulomb_velocity = np.array([j.coulomb_velocity for j in joints])

    def link(self, name: str) -> tuple[int, np.ndarray]:
        """(joint index i, placement of link ``name`` in F_i (4, 4)) of a URDF link name:
        ``<joint>_link`` is DH frame {i}, ``tool`` is {n} times the table's tool."""
        if name == "tool":
            return self.n - 1, self.post[-1] @ np.asarray(self.table.tool)
        for i, joint in enumerate(self.names):
            if name == f"{joint}_link":
                return i, self.post[i]
        raise ModelError(f"CasADi-native model of '{self.table.name}': no moving link "
                         f"'{name}' (links: {', '.join(f'{j}_link' for j in self.names)}, tool)")


class CasadiTranscription:
    """Our transcription's NLP, rebuilt in CasADi from the task's DH table.

    Args:
        transcription: Our transcription of the task (its constants are reused: basis
            matrices, weights, path and orientation rows' directions, row bounds).
        graph: ``SX``: the whole NLP as one scalar expression graph (every sample's
            RNEA inlined); ``MX``: the per-sample SX function mapped over the samples
            (CasADi differentiates the map, not N copies).

    Raises:
        ModelError: The model has no DH table (a URDF model), or a load or the end
            effector is on a link the DH chain does not have.
        MissingExtraError: CasADi is not installed.
    """

    def __init__(self, transcription: Transcription, graph: str = "SX") -> None:
        casadi = self._ca = _casadi()
        tr = self.transcription = transcription
        task, robot = tr.task, tr.robot
        if robot.table is None:
            raise ModelError(f"{task.source}: the CasADi-native peer needs a DH model, "
                             f"not a URDF ('{task.model.name}')")
        if not np.array_equal(tr.free, tr.real):
            raise ModelError("the CasADi-native peer expects the real joints as variables")
        self.chain = _Chain(robot.table.without_fictitious())
        self.n, self.nc, self.nf = tr.n, tr.nc, len(tr.real)
        self.samples = len(tr.times)
        self.graph = graph
        self.x = getattr(casadi, graph).sym("x", self.n)
        # x is control-point-major; CasADi reshapes column-major.
        P = casadi.reshape(self.x, self.nf, self.nc).T
        dm = casadi.sparsify
        q, v, a = (dm(casadi.DM(B)) @ P for B in (tr.B0, tr.B1, tr.B2))  # (N, nf) each
        self._q, self._v = q, v
        per_sample = self._sample_function()
        outputs = per_sample.map(self.samples)(q.T, v.T, a.T)
        self._tau, self._fict, self._pos, self._axis = outputs  # (., N) each
        self.cost_unscaled = self._cost()
        rows, self.lbg, self.ubg = self._constraints()
        self.g = rows
        self.functions = casadi.Function("native", [self.x],
                                         [self.cost_unscaled, self.g, self._tau, self._fict])
        lb, ub = tr.bounds()
        self.lbx = np.where(lb <= -BIG, -np.inf, lb)
        self.ubx = np.where(ub >= BIG, np.inf, ub)
        self._solvers: dict[tuple, tuple[object, float]] = {}

    # ------------------------------------------------------------------ dynamics

    def _sample_function(self):
        """The RNEA of one sample: (q, q', q'') -> (tau, fictitious rows' loads,
        end-effector point, end-effector axis)."""
        ca, chain, tr = self._ca, self.chain, self.transcription
        robot, task = tr.robot, tr.task
        nf = self.nf
        q, v, a = ca.SX.sym("q", nf), ca.SX.sym("v", nf), ca.SX.sym("a", nf)
        z = ca.DM([0.0, 0.0, 1.0])
        gravity = np.asarray(robot.model.gravity.linear, dtype=float)
        # Forward pass in F_i coordinates; world poses for world-fixed loads and the tool.
        omega, alpha, accel = ca.DM.zeros(3), ca.DM.zeros(3), ca.DM(-gravity)
        world_r, world_p = ca.DM.eye(3), ca.DM.zeros(3)
        steps, frames, bodies = [], [], []
        for i in range(chain.n):
            before = chain.before[i]
            rotation, offset = ca.DM(before[:3, :3]), ca.DM(before[:3, 3])
            if chain.revolute[i]:
                rotation = rotation @ _rz(ca, q[i])
            else:
                offset = offset + rotation @ z * q[i]
            back = rotation.T
            omega_in = back @ omega
            accel = back @ (accel + ca.cross(alpha, offset)
                            + ca.cross(omega, ca.cross(omega, offset)))
            alpha = back @ alpha
            if chain.revolute[i]:
                alpha = alpha + z * a[i] + ca.cross(omega_in, z * v[i])
                omega = omega_in + z * v[i]
            else:
                accel = accel + 2 * ca.cross(omega_in, z * v[i]) + z * a[i]
                omega = omega_in
            world_p = world_p + world_r @ offset
            world_r = world_r @ rotation
            steps.append((rotation, offset))
            frames.append((world_r, world_p))
            com, inertia = ca.DM(chain.com[i]), ca.DM(chain.inertia[i])
            force = chain.mass[i] * (accel + ca.cross(alpha, com)
                                     + ca.cross(omega, ca.cross(omega, com)))
            moment = inertia @ alpha + ca.cross(omega, inertia @ omega) + ca.cross(com, force)
            bodies.append([force, moment])  # about F_i's origin
        for load in task.loads:  # loads act ON the manipulator: they relieve the parent
            i, placement = chain.link(load.frame)
            point = placement[:3, :3] @ np.asarray(load.point) + placement[:3, 3]
            if load.expressed_in == "world":
                force = frames[i][0].T @ ca.DM(load.force)
                moment = frames[i][0].T @ ca.DM(load.moment)
            else:
                force = ca.DM(placement[:3, :3] @ np.asarray(load.force))
                moment = ca.DM(placement[:3, :3] @ np.asarray(load.moment))
            bodies[i][0] = bodies[i][0] - force
            bodies[i][1] = bodies[i][1] - ca.cross(ca.DM(point), force) - moment
        # Backward pass: wrench of the parent on the subtree of joint i, about F_i's origin.
        wrench = [None] * chain.n
        child = None
        for i in reversed(range(chain.n)):
            force, moment = bodies[i]
            if child is not None:
                rotation, offset = steps[i + 1]
                moved = rotation @ child[0]
                force = force + moved
                moment = moment + rotation @ child[1] + ca.cross(offset, moved)
            wrench[i] = child = (force, moment)
        tau = ca.vertcat(*(wrench[i][1][2] if chain.revolute[i] else wrench[i][0][2]
                           for i in range(chain.n)))
        if np.any(chain.damping) or np.any(chain.coulomb) or np.any(chain.stiffness):
            dm = ca.DM
            tau = tau + dm(chain.damping) * v + dm(chain.stiffness) * (q - dm(chain.rest)) \
                + dm(chain.coulomb) * ca.tanh(v / dm(chain.coulomb_velocity))
        fict = [self._reported(wrench, row, q) for row in robot.fictitious]
        outputs = [tau, ca.vertcat(*fict) if fict else ca.SX.zeros(0)]
        if tr.ee_frame is not None:
            i, placement = chain.link(task.end_effector)
            world_r, world_p = frames[i]
            point = placement[:3, :3] @ tr.ee_point + placement[:3, 3]
            local_axis = np.eye(3)["xyz".index(task.orientation.axis)] \
                if task.orientation else np.array([0.0, 0.0, 1.0])
            outputs += [world_p + world_r @ ca.DM(point),
                        world_r @ ca.DM(placement[:3, :3] @ local_axis)]
        else:
            outputs += [ca.SX.zeros(3), ca.SX.zeros(3)]
        return ca.Function("sample", [q, v, a], outputs)

    def _reported(self, wrench, row, q):
        """One fictitious row's value: a component of joint ``row.joint``'s wrench in its
        reporting frame J (child side: fixed in F_i; parent side: before the motion)."""
        ca, chain = self._ca, self.chain
        i = chain.names.index(row.joint)
        report = chain.report[i]
        rotation, offset = ca.DM(report[:3, :3]), ca.DM(report[:3, 3])
        if row.frame == "parent":  # J = F_i M(q_i)^-1 report
            if chain.revolute[i]:
                rotation, offset = _rz(ca, -q[i]) @ rotation, _rz(ca, -q[i]) @ offset
            else:
                offset = offset - ca.DM([0.0, 0.0, 1.0]) * q[i]
        force, moment = wrench[i]
        kind, axis = _COMPONENT[row.component]
        value = (rotation.T @ force if kind == 0
                 else rotation.T @ (moment - ca.cross(offset, force)))
        return value[axis]

    def _rows_of(self, indices) -> list[int]:
        """Positions of velocity indices among the real joints (torques) or among the
        fictitious rows (constraint loads)."""
        tr = self.transcription
        real = tr.real.tolist()
        fict = tr.robot.fictitious_indices.tolist()
        return [real.index(i) if i in real else fict.index(i) for i in indices]

    # ------------------------------------------------------------------ cost, rows

    def _cost(self):
        """The unscaled cost (:meth:`Transcription.objective` at cost_scale 1)."""
        ca, tr = self._ca, self.transcription
        task = tr.task
        w = ca.DM(tr.weights).T  # (1, N)
        tau = self._tau
        cost = 0.0
        if task.cost == "energy":
            cost = cost + ca.sum2(w * ca.sum1(tau**2))
        else:
            spec = task.metabolic
            heat = ca.DM(tr.maintenance_heat())
            s = spec.smoothing
            velocity = self._v.T

            def smooth_abs(value):
                return ca.sqrt(value**2 + s**2) - s

            rate = ca.sum1(smooth_abs(tau * velocity)) + ca.sum1(
                ca.repmat(heat, 1, self.samples) * smooth_abs(tau))
            cost = cost + ca.sum2(w * rate) + spec.basal * task.duration
        for joint, weight in task.constraint_load_weight.items():
            rows = self._rows_of(tr.load_rows[joint])
            loads = self._fict[rows, :]
            cost = cost + weight * ca.sum2(w * ca.sum1(loads**2))
        return cost

    def _constraints(self):
        """Rest-to-rest equalities, then our inequality rows in our order, with bounds."""
        ca, tr = self._ca, self.transcription
        blocks = []
        for kind in tr.kinds:
            blocks.append(getattr(self, f"_{type(kind).__name__}")(kind))
        inequalities = ca.vertcat(*blocks) if blocks else ca.DM.zeros(0)
        A, b = tr.linear_equalities()
        equalities = ca.DM(A) @ self.x - ca.DM(b) if len(b) else ca.DM.zeros(0)
        # Row bounds are constants: take ours (they are checked row for row in the tests).
        _, _, lower, upper = tr.inequalities(np.zeros(self.n)) if blocks else (0, 0, [], [])
        lower = np.where(np.asarray(lower) <= -BIG, -np.inf, lower)
        upper = np.where(np.asarray(upper) >= BIG, np.inf, upper)
        return (ca.vertcat(equalities, inequalities),
                np.concatenate([b, lower]), np.concatenate([b, upper]))

    def _TorqueLimits(self, kind):
        ca = self._ca
        rows = self._rows_of(kind.indices)
        return ca.vertcat(*(self._tau[r, :].T / limit
                            for r, limit in zip(rows, kind.effort, strict=True)))

    def _TorqueSpeedCurves(self, kind):
        ca = self._ca
        out = []
        for _, i, curve in kind.curves:
            r = self._rows_of([i])[0]
            tau, vel = self._tau[r, :].T, self._v[:, r]
            smooth = 1e-3 * curve.speed

            def pos(value, smooth=smooth):
                return 0.5 * (value + ca.sqrt(value**2 + smooth**2))

            out += [tau / curve.stall + pos(vel) / curve.speed,
                    -tau / curve.stall + pos(-vel) / curve.speed]
        return ca.vertcat(*out)

    def _PathTube(self, kind):
        ca = self._ca
        basis = ca.DM(kind.basis)
        if not kind.free_timing:
            across = basis @ (self._pos - ca.DM(kind.points).T)  # (m, N)
            return ca.vec(across) / kind.half
        start, end = kind.path.points[0], kind.path.points[-1]
        length = float(np.linalg.norm(end - start))
        rel = self._pos - ca.repmat(ca.DM(start), 1, self.samples)
        along = ca.DM((end - start) / length).T @ rel / length
        return ca.vertcat(ca.vec(basis @ rel) / kind.half, along.T)

    def _Orientation(self, kind):
        ca = self._ca
        return ca.vertcat(ca.vec(ca.DM(kind.basis) @ self._axis) / kind.half,
                          (ca.DM(kind.direction).T @ self._axis).T)

    def _ConstraintLoadBounds(self, kind):
        ca = self._ca
        return ca.vertcat(*(ca.sum1(self._fict[self._rows_of(rows), :]**2).T / limit**2
                            for _, _, rows, limit in kind.bounds))

    # ------------------------------------------------------------------ evaluation, solve

    def _nlpsol(self, hessian: str, max_iter: int, tolerance: float, feasibility: float,
                scaling: str):
        """IPOPT on this NLP, the cost times a parameter (the scale), and its build time
        [s]: CasADi generates the derivative functions here."""
        ca = self._ca
        started = time.perf_counter()
        options = {"print_time": False, "ipopt": {
            "max_iter": max_iter, "tol": tolerance, "constr_viol_tol": feasibility,
            "nlp_scaling_method": scaling, "print_level": 0, "sb": "yes"}}
        if hessian == "bfgs":
            options["ipopt"]["hessian_approximation"] = "limited-memory"
        scale = getattr(ca, self.graph).sym("scale")
        solver = ca.nlpsol("native", "ipopt", {"x": self.x, "p": scale,
                                               "f": scale * self.cost_unscaled, "g": self.g},
                           options)
        return solver, time.perf_counter() - started

    def evaluate(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Unscaled cost, constraint rows (equalities first), real torques (N, n_real)
        and fictitious rows' loads (N, n_fict) at x (n,)."""
        cost, g, tau, fict = self.functions(np.asarray(x, dtype=float))
        return (float(cost), np.asarray(g).ravel(), np.asarray(tau).T.reshape(self.samples, -1),
                np.asarray(fict).T.reshape(self.samples, -1))

    def solve(self, x0: np.ndarray, hessian: str = "exact", max_iter: int | None = None,
              tolerance: float | None = None, feasibility: float | None = None,
              scaling: str = "gradient-based") -> NativeSolution:
        """IPOPT on this NLP from x0 (clipped into the bounds), the cost scaled to 1 there.

        Args:
            x0: Start, shape (n,) (clipped into the bounds).
            hessian: ``exact`` (CasADi's Lagrangian Hessian) or ``bfgs`` (IPOPT's
                limited-memory quasi-Newton).
            max_iter, tolerance, feasibility: IPOPT's ``max_iter``, ``tol`` and
                ``constr_viol_tol``; default the task's.
            scaling: IPOPT's ``nlp_scaling_method`` (its default, as for
                :func:`~fictload.solvers.ipopt.solve_ipopt`).

        The solution is IPOPT's x as it returns it, not clipped into the bounds: IPOPT
        relaxes them by ~1e-8 (``bound_relax_factor``), and clipping a control point of
        a long chain by 3e-8 moves its tip out of the path tube (3e-5 of the tube's
        half-width on the planar 10R); the verdict checks the bounds like every row.

        Raises:
            SolverError: An unknown ``hessian``.
        """
        if hessian not in ("exact", "bfgs"):
            raise SolverError(f"CasADi-native peer: hessian must be 'exact' or 'bfgs', "
                              f"got {hessian!r}")
        settings = self.transcription.task.solver
        key = (hessian, int(max_iter or settings.max_iter),
               float(tolerance or settings.tolerance),
               float(feasibility or settings.feasibility), scaling)
        if key not in self._solvers:
            self._solvers[key] = self._nlpsol(*key)
        solver, build = self._solvers[key]
        x0 = np.clip(np.asarray(x0, dtype=float), self.lbx, self.ubx)
        scale = 1.0 / max(self.evaluate(x0)[0], 1e-12)
        start, cpu = time.perf_counter(), time.process_time()
        raw = solver(x0=x0, p=scale, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        stats = solver.stats()
        reason = str(stats.get("return_status", "unknown"))
        x = np.asarray(raw["x"]).ravel()
        return NativeSolution(x=x, status=_STATUSES.get(reason, "error"),
                              iterations=int(stats.get("iter_count", 0)),
                              cost=self.evaluate(x)[0], wall_time=wall, cpu_time=cpu,
                              build_time=build, message=reason,
                              lam_g=np.asarray(raw["lam_g"]).ravel(),
                              lam_x=np.asarray(raw["lam_x"]).ravel())
