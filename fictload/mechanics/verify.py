"""Verification of constraint loads against independent oracles (``fictload verify``).

For a motion of the real joints, five checks, each returning a :class:`Check` with the
measured error and its tolerance:

(a) ``torques``: inverse dynamics of the original model gives the same real-joint torques
    as the extended model (fictitious joints at zero);
(b) ``oracle``: the fictitious joints' forces equal the projection of Pinocchio's
    ``data.f`` of the *original* model (the wrench the parent exerts on the child) onto
    the fictitious axes, to 1e-9 relative;
(c) ``replay``: integrating the original model's forward dynamics (ABA, scipy's adaptive
    integrator) under the computed torques and loads reproduces q(t) from the initial
    state;
(d) ``balance``: the constraint wrench balances the subtree beyond the joint — gravity,
    external loads and the rate of change of the subtree's momentum, summed body by body;
(e) ``dae``: the paper's index-1 DAE (eq. 24) solved directly on the extended model —
    mass matrix bordered by the fictitious constraint Jacobian ``[0 I]`` — returns the
    motion's accelerations and multipliers ``lambda = -tau_fict``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from ..robot.model import RobotModel
from .constraints import COMPONENT_INDEX, ConstraintLoadSolver
from .dynamics import InverseDynamics
from .loads import ExternalLoad

MotionFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""Motion of the real joints: times (N,) [s] -> q, q', q'' each (N, n)."""


@dataclass(frozen=True)
class Check:
    """Outcome of one verification check.

    Attributes:
        name: Short name (``torques``, ``oracle``, ``replay``, ``balance``, ``dae``).
        passed: Whether ``error <= tolerance``.
        error: Measured error (relative unless ``unit`` says otherwise).
        tolerance: Threshold.
        unit: What ``error`` measures.
        detail: One line for people.
    """

    name: str
    passed: bool
    error: float
    tolerance: float
    unit: str
    detail: str

    def line(self) -> str:
        """``PASS oracle   1.2e-14 <= 1e-09 relative ...``."""
        flag = "PASS" if self.passed else "FAIL"
        return (f"{flag} {self.name:<8} {self.error:9.2e} <= {self.tolerance:.0e} "
                f"{self.unit}: {self.detail}")


def _relative(err: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(err).max() / max(1.0, float(np.abs(ref).max())))


def embed(robot: RobotModel, x: np.ndarray) -> np.ndarray:
    """Real-joint values (N, n) -> full vectors (N, nv) with fictitious entries zero."""
    out = np.zeros((x.shape[0], robot.nv))
    out[:, robot.real_indices] = x
    return out


REPLAY_EVALUATIONS = 100_000
"""Budget of right-hand-side evaluations for the forward-dynamics replay: about 15 times
what a 2 s replay of the paper's 10 kN pull takes; beyond it the check fails instead of
integrating a stiff (absurdly loaded) system for hours."""


REPLAY_REFINEMENTS = 3
"""Times a replay interval may be halved when its error exceeds a tenth of the tolerance
(0.1 s -> 0.0125 s on a 2 s motion)."""


class _ReplayBudget(Exception):
    """Raised inside the replay's right-hand side when the budget is spent."""


class _ReplayFailure(Exception):
    """A replay interval failed (message: where and why; ``error`` [rad], inf if none)."""

    def __init__(self, message: str, error: float) -> None:
        super().__init__(message)
        self.error = error


class Verifier:
    """Runs the checks for one original model and its extension.

    Args:
        original: Model without fictitious joints.
        extended: The same chain with fictitious joints.
        loads: External loads (link names common to both models).
    """

    def __init__(self, original: RobotModel, extended: RobotModel,
                 loads: Iterable[ExternalLoad] = ()) -> None:
        if len(original.real_indices) != len(extended.real_indices):
            raise ValueError("original and extended models have different real joints")
        self.original, self.extended = original, extended
        self.loads = tuple(loads)
        self.dyn0 = InverseDynamics(original.model, self.loads, original.joint_terms)
        self.dyn1 = InverseDynamics(extended.model, self.loads, extended.joint_terms)
        # Built once: each copies the model and holds four dynamics instances.
        self.loads1 = ConstraintLoadSolver(extended, self.loads)
        self.loads0 = ConstraintLoadSolver(original, self.loads)

    def run(self, motion: MotionFn, duration: float, samples: int = 41,
            replay: bool = True) -> list[Check]:
        """All checks on ``samples`` uniform times over ``[0, duration]``."""
        t = np.linspace(0.0, duration, samples)
        q, v, a = motion(t)
        checks = [self.torques(q, v, a), self.oracle(q, v, a), self.balance(q, v, a),
                  self.dae(q, v, a)]
        if replay:
            checks.insert(2, self.replay(motion, duration))
        return checks

    def _embedded(self, q: np.ndarray, v: np.ndarray,
                  a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The original model's (q, v, a) on the extended one (fictitious joints at zero)."""
        return embed(self.extended, q), embed(self.extended, v), embed(self.extended, a)

    def torques(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> Check:
        """(a) Real-joint torques of the original and the extended model agree."""
        tau0 = self.dyn0.torques(q, v, a)
        tau1 = self.dyn1.torques(*self._embedded(q, v, a))[:, self.extended.real_indices]
        err = _relative(tau1 - tau0, tau0)
        return Check("torques", err <= 1e-9, err, 1e-9, "relative",
                     f"max |tau| {np.abs(tau0).max():.6g} N m over {len(q)} samples")

    def oracle(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> Check:
        """(b) Fictitious forces equal the original model's ``data.f`` projected on J."""
        got = self.loads1.solve(*self._embedded(q, v, a))
        worst, scale = 0.0, 1.0
        for name, loads in got.items():
            ref_w = self.loads0.solve(q, v, a, joints=[name], frame=loads.frame)[name].wrench
            cols = [COMPONENT_INDEX[c] for c in loads.components]
            worst = max(worst, float(np.abs(loads.values - ref_w[:, cols]).max()))
            scale = max(scale, float(np.abs(ref_w).max()))
        err = worst / scale
        return Check("oracle", err <= 1e-9, err, 1e-9, "relative",
                     f"{sum(len(g.components) for g in got.values())} components at "
                     f"{', '.join(got)}; largest load {scale:.6g}")

    def replay(self, motion: MotionFn, duration: float, segments: int = 20) -> Check:
        """(c) Forward dynamics of the original model under the computed torques."""
        robot, dyn = self.original, self.dyn0
        model, data = robot.model, robot.model.createData()
        n = robot.nv

        def torque_at(t: float) -> np.ndarray:
            q, v, a = motion(np.array([t]))
            return dyn.torques(q, v, a)[0]

        evaluations = 0

        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            nonlocal evaluations
            evaluations += 1
            if evaluations > REPLAY_EVALUATIONS:
                raise _ReplayBudget
            q, v = x[:n], x[n:]
            # tau = M a + b + G - J^T F + T  =>  M a + b + G = tau - external - T.
            passive = dyn.split(q[None], v[None], np.zeros((1, n)))
            drive = torque_at(t) - passive.external[0] - passive.joint[0]
            return np.concatenate([v, pin.aba(model, data, q, v, drive)])

        # Open-loop forward dynamics is unstable (a large world-fixed pull acts as a negative
        # stiffness: growth rates of tens per second; a light segment adds hundreds), so a
        # single 2 s replay amplifies round-off by e^60. Replay each interval from the
        # reference state instead (multiple shooting) and report the worst end-of-interval
        # error. An interval whose error exceeds 10% of the tolerance is halved, at most
        # REPLAY_REFINEMENTS times: where round-off grows fastest (measured on the human
        # model: 9 rad after 0.1 s, 3e-9 rad after 0.02 s) the check then measures the
        # loads, not the instability. The shortest interval used is reported.
        def shoot(t0: float, t1: float) -> float:
            (q0, q1), (v0, _), _ = motion(np.array([t0, t1]))
            sol = solve_ivp(rhs, (t0, t1), np.concatenate([q0, v0]), method="DOP853",
                            rtol=1e-11, atol=1e-11)
            if not sol.success:
                raise _ReplayFailure(f"integrator failed on [{t0:g}, {t1:g}] s: "
                                     f"{sol.message}", float("inf"))
            return float(np.abs(sol.y[:n, -1] - q1).max())

        def replayed(t0: float, t1: float, depth: int) -> tuple[float, float]:
            error = shoot(t0, t1)
            # Refined until 10x inside the tolerance, so that a pass is not one by a hair;
            # a failure at the finest level ends the check (no point in spending the budget).
            if error <= 1e-7 or depth == REPLAY_REFINEMENTS:
                if error > 1e-6:
                    raise _ReplayFailure(f"max |q_replay - q| {error:.3g} rad on "
                                         f"[{t0:g}, {t1:g}] s, the shortest interval tried",
                                         error)
                return error, t1 - t0
            middle = 0.5 * (t0 + t1)
            (e0, h0), (e1, h1) = replayed(t0, middle, depth + 1), replayed(middle, t1, depth + 1)
            return max(e0, e1), min(h0, h1)

        edges = np.linspace(0.0, duration, segments + 1)
        worst, shortest = 0.0, duration
        for k in range(segments):
            try:
                error, length = replayed(edges[k], edges[k + 1], 0)
            except _ReplayBudget:
                return Check("replay", False, float("inf"), 1e-6, "rad",
                             f"stopped after {REPLAY_EVALUATIONS} evaluations on "
                             f"[{edges[k]:g}, {edges[k + 1]:g}] s: the forward dynamics are "
                             "too stiff to integrate at rtol 1e-11 (extreme loads or a "
                             "near-singular mass matrix?)")
            except _ReplayFailure as failure:
                return Check("replay", False, failure.error, 1e-6, "rad", str(failure))
            worst, shortest = max(worst, error), min(shortest, length)
        refined = (f", refined down to {shortest:.3g} s where round-off grew fastest"
                   if shortest < duration / segments * 0.99 else "")
        return Check("replay", worst <= 1e-6, worst, 1e-6, "rad (max |q_replay - q|)",
                     f"ABA + DOP853 (rtol 1e-11) over {segments} intervals of "
                     f"{duration / segments:.3g} s{refined}, each from the reference state; "
                     f"{evaluations} evaluations")

    def balance(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> Check:
        """(d) Constraint wrench = subtree momentum rate - gravity - external loads."""
        states = self._embedded(q, v, a)
        got = self.loads1.solve(*states)
        worst, scale = 0.0, 1.0
        for name, loads in got.items():
            expected = self._subtree_wrench(name, *states, loads.frames)
            worst = max(worst, float(np.abs(loads.wrench_world - expected).max()))
            scale = max(scale, float(np.abs(expected).max()))
        err = worst / scale
        return Check("balance", err <= 1e-9, err, 1e-9, "relative",
                     "Newton-Euler of the subtree, body by body, in world axes")

    def _subtree_wrench(self, joint: str, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                        frames: np.ndarray) -> np.ndarray:
        """World-axis wrench at J's origin that the parent must apply to the subtree."""
        robot = self.extended
        model, data = robot.model, robot.model.createData()
        site = robot.sites[joint]
        first = min([site.index, *(r.row for r in site.rows)])
        root = model.getJointId(robot.names[first])
        bodies = [j for j in range(1, model.njoints) if root in _ancestors(model, j)]
        gravity = model.gravity.linear
        out = np.empty((len(q), 6))
        for k in range(len(q)):
            pin.forwardKinematics(model, data, q[k], v[k], a[k])
            pin.updateFramePlacements(model, data)
            origin = frames[k, :3, 3]
            total = np.zeros(6)
            for j in bodies:
                inertia, pose = model.inertias[j], data.oMi[j]
                vel, acc = data.v[j], data.a[j]
                # Momentum rate of body j in its joint frame, minus its weight.
                rate = inertia * acc + vel.cross(inertia * vel)
                weight = pin.Force(pose.rotation.T @ (inertia.mass * gravity),
                                   np.zeros(3))
                weight = pin.Force(weight.linear,
                                   np.cross(inertia.lever, weight.linear))
                total += _world_at(pose, rate - weight, origin)
            for load in self.dyn1.loads:
                if load.joint_id in bodies:
                    pose = data.oMi[load.joint_id]
                    if load.world_fixed:
                        f_local = pose.rotation.T @ load.force_local
                        m_local = pose.rotation.T @ load.moment_local
                    else:
                        f_local, m_local = load.force_local, load.moment_local
                    wrench = pin.Force(f_local, np.cross(load.point_in_joint, f_local) + m_local)
                    total -= _world_at(pose, wrench, origin)
            out[k] = total
        return out

    def dae(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> Check:
        """(e) Index-1 DAE (eq. 24) on the extended model returns q'' and lambda.

        The DAE's accelerations are a forward solve with the mass matrix, so near a
        singular configuration (a light segment whose axes line up, cond(M) ~ 1e11 on the
        human model's sine test motion) round-off alone moves them by ~cond(M) eps. Each
        sample's acceleration error is therefore judged against
        ``max(1e-8, 100 eps cond(M_real))`` (relative), the bound that floating point can
        certify once the DAE's residual is at round-off; the message names the
        worst-conditioned sample.
        """
        ext = self.extended
        model, data = ext.model, ext.model.createData()
        fict, real = ext.fictitious_indices, ext.real_indices
        Q, V, A = self._embedded(q, v, a)
        tau = self.dyn1.torques(Q, V, A)
        passive = self.dyn1.split(Q, V, np.zeros_like(A))
        phi = np.zeros((len(fict), ext.nv))
        phi[np.arange(len(fict)), fict] = 1.0
        scale_a = max(1.0, float(np.abs(A).max()))
        scale_l = max(1.0, float(np.abs(tau[:, fict]).max()))
        worst, worst_a, worst_l, worst_cond, worst_k = 0.0, 0.0, 0.0, 1.0, 0
        for k in range(len(q)):
            mass = _mass_matrix(model, data, Q[k])
            bias = passive.gravity[k] + passive.external[k] + passive.joint[k] + \
                (pin.nonLinearEffects(model, data, Q[k], V[k]) - passive.gravity[k])
            actuated = np.zeros(ext.nv)
            actuated[real] = tau[k, real]  # no actuator at the fictitious joints
            real_mass = mass[np.ix_(real, real)]
            cond = float(np.linalg.cond(real_mass))
            if not np.isfinite(cond) or cond * np.finfo(float).eps >= 1e-3:
                return Check("dae", False, float("inf"), 1e-8, "relative",
                             f"mass matrix singular in the real joints at sample {k} "
                             f"(cond {cond:.1e}): forward dynamics is undefined (a joint "
                             "moves no inertia)")
            kkt = np.block([[mass, phi.T], [phi, np.zeros((len(fict), len(fict)))]])
            # Phi is constant, so d/dt(Phi) q' = 0: the lower right-hand side is zero.
            sol = np.linalg.solve(kkt, np.concatenate([actuated - bias, np.zeros(len(fict))]))
            err_a = float(np.abs(sol[:ext.nv] - A[k]).max())
            err_l = float(np.abs(sol[ext.nv:] + tau[k, fict]).max())
            allowed = max(1e-8, 100.0 * np.finfo(float).eps * cond)
            # The accelerations scaled so that every sample is measured against the
            # reported 1e-8; the multipliers are well conditioned (measured 3e-12 relative
            # at the cond 3e11 sample) and keep the plain 1e-8.
            err = max(err_a / scale_a * 1e-8 / allowed, err_l / scale_l)
            worst_a, worst_l = max(worst_a, err_a), max(worst_l, err_l)
            if cond > worst_cond:
                worst_cond, worst_k = cond, k
            worst = max(worst, err)
        return Check("dae", worst <= 1e-8, worst, 1e-8, "relative",
                     f"KKT solve: max |q'' error| {worst_a:.2e}, max |lambda + tau_fict| "
                     f"{worst_l:.2e}; q'' per sample against max(1e-8, 100 eps cond(M)), "
                     f"worst cond(M) {worst_cond:.1e} at sample {worst_k}")


def _mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The joint-space mass matrix at q, (nv, nv): CRBA fills only its upper triangle."""
    mass = pin.crba(model, data, q)
    return np.triu(mass) + np.triu(mass, 1).T


def _ancestors(model: pin.Model, joint: int) -> set[int]:
    out = set()
    while joint > 0:
        out.add(joint)
        joint = model.parents[joint]
    return out


def _world_at(pose: pin.SE3, wrench: pin.Force, origin: np.ndarray) -> np.ndarray:
    """A local wrench as world-axis components with the moment about ``origin``."""
    world = pose.act(wrench)  # world frame, moment about the world origin
    return np.concatenate([world.linear, world.angular - np.cross(origin, world.linear)])


def sine_motion(lower: np.ndarray, upper: np.ndarray, duration: float,
                seed: int = 0) -> MotionFn:
    """A smooth test motion inside the joint limits: ``q = c + A sin(w t + p)``."""
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    centre = (lo + hi) / 2 + rng.uniform(-0.1, 0.1, len(lo)) * (hi - lo)
    amp = 0.25 * (hi - lo) * rng.uniform(0.3, 1.0, len(lo))
    omega = 2 * np.pi / duration * rng.uniform(0.5, 1.5, len(lo))
    phase = rng.uniform(0, 2 * np.pi, len(lo))

    def motion(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        arg = omega * np.asarray(t)[:, None] + phase
        return (centre + amp * np.sin(arg), amp * omega * np.cos(arg),
                -amp * omega**2 * np.sin(arg))

    return motion


def regular_sine_motion(robot: RobotModel, duration: float, max_condition: float = 1e7,
                        attempts: int = 40, samples: int = 201
                        ) -> tuple[MotionFn, int, float]:
    """The first :func:`sine_motion` (seeds 0, 1, ...) that keeps clear of singular poses.

    A sine motion over the whole joint ranges can pass a pose where two joint axes line up
    (the human model's shoulder at 90 degrees of abduction: cond(M) ~ 3e11). There the
    mass matrix is singular and forward dynamics stiff, so the replay check cannot be
    integrated although the loads are right; a test motion should not go there.

    Args:
        robot: The model without fictitious joints.
        duration: Length of the motion [s].
        max_condition: Largest condition number of the mass matrix allowed at any of
            ``samples`` uniform times.
        attempts: Seeds tried.
        samples: Times checked over ``[0, duration]``.

    Returns:
        The motion, its seed and its largest cond(M); when no seed keeps below
        ``max_condition``, the best-conditioned one tried.
    """
    model, data = robot.model, robot.model.createData()
    times = np.linspace(0.0, duration, samples)
    best: tuple[float, int] | None = None
    for seed in range(attempts):
        q = sine_motion(robot.lower, robot.upper, duration, seed)(times)[0]
        worst = 0.0
        for qk in q:
            worst = max(worst, float(np.linalg.cond(_mass_matrix(model, data, qk))))
            if worst > max_condition and best is not None and worst >= best[0]:
                break
        if best is None or worst < best[0]:
            best = (worst, seed)
        if worst <= max_condition:
            break
    assert best is not None
    return sine_motion(robot.lower, robot.upper, duration, best[1]), best[1], best[0]

