"""Dense line-search SQP with ProxSuite QP subproblems, plus a SciPy SLSQP baseline.

Problem solved::

    minimise    f(x) = objective(x) + 0.5 * ||residual(x)||^2
    subject to  c_eq(x) = 0,   l_in <= c_in(x) <= u_in,   lb <= x <= ub.

Either part of ``f`` may be omitted; weighted least squares ``sum_k w_k r_k^2`` are
expressed by returning ``sqrt(2 w_k) r_k`` from ``residual``. All constraint values and
Jacobians come from one callback because in the motion-planning application a single
dynamics pass produces all of them.

Algorithm (one major iteration at ``x_k``; ``v(x)`` is the largest constraint violation
and ``m(p)`` the largest violation of the constraints linearised at ``x_k``):

1. Solve the QP  ``min 0.5 p'Bp + g'p  s.t.  J_eq p = -c_eq,
   l_in - c_in <= J_in p <= u_in - c_in,  lb - x <= p <= ub - x``
   with ``B`` a damped-BFGS or Gauss-Newton approximation of the Lagrangian Hessian; with
   ``problem.second_order`` the Gauss-Newton variant switches to the exact Hessian on the
   null space of the active constraints (curvature floored relative to Gauss-Newton's)
   after every step the line search took whole (:meth:`_SQPSolver._newton_hessian`).
   QPs are solved by :class:`fictload.solvers.qp.DenseQP` (ProxSuite on a working set of rows,
   warm-started; exact).
2. Elastic mode (after SNOPT): if that QP is not solved (infeasible linearisation, or
   ProxSuite's iteration cap) or its multipliers explode (nearly inconsistent
   linearisation), switch to the relaxed QP  ``min 0.5 p'Bp + g'p + mu * m(p)`` with a
   single slack ``t >= m(p)``, and stay in elastic mode until ``x`` is feasible.
   ``mu`` is raised until the step removes a fair share of the linearised violation that
   a proximal feasibility step ``p_F = argmin m(p) + 0.5 v |p|^2`` removes (steering, after
   Byrd, Nocedal & Waltz). ``p_F = 0`` at an infeasible ``x`` means that ``x`` is a
   stationary point of ``v``: the problem is reported (locally) infeasible.
3. Armijo backtracking on the exact penalty merit ``phi(x) = f(x) + mu * v(x)``; ``mu`` is
   increased whenever needed to make the step a descent direction (Nocedal & Wright,
   eq. 18.36), and up to ``max_corrections`` successive second-order corrections are tried
   when the full step fails (avoids the Maratos effect).

The l-infinity (not l1) violation is used throughout because its elastic QP needs one
slack instead of two per constraint row, which matters with hundreds of torque-limit rows.
The solver stops on the KKT conditions, scaled by ``max(1, ||grad f||_inf)``, evaluated at
``x_k`` with the multipliers of the QP solved there.

Iterates always satisfy the bounds ``lb <= x <= ub`` (``x0`` is clipped).

Multiplier sign convention (ProxSuite's, verified on small QPs, used for all results)::

    grad f(x) + J_eq(x)' y + J_in(x)' z_in + z_box = 0,

``z_in[i] > 0`` when the upper bound ``u_in[i]`` is active and ``< 0`` when the lower bound
is active (same for ``z_box`` and ``lb``/``ub``); ``y`` has no sign restriction.
ProxSuite's dense QP with ``box_constraints=True`` returns ``results.z`` of length
``n_in + n``: general inequality duals first, box duals last.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.optimize import minimize

from .qp import BIG as _BIG
from .qp import DenseQP, QPSolution

ObjectiveFn = Callable[[np.ndarray], tuple[float, np.ndarray]]
ResidualFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
ConstraintsFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
Status = Literal["optimal", "infeasible", "iteration_limit", "error"]
HessianKind = Literal["bfgs", "gauss_newton"]


def _bound_array(value: np.ndarray | float | None, size: int, default: float,
                 name: str) -> np.ndarray:
    if value is None:
        return np.full(size, default)
    array = np.broadcast_to(np.asarray(value, dtype=float), (size,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {array.shape}")
    if np.any(np.isnan(array)):
        raise ValueError(f"{name} contains NaN")
    return array.copy()


@dataclass(frozen=True)
class NLPProblem:
    """Smooth nonlinear program ``min f(x) s.t. c_eq = 0, l_in <= c_in <= u_in, lb <= x <= ub``.

    Bounds may be infinite (``np.inf``); ``None`` means unbounded.

    Attributes:
        n: Number of variables.
        objective: ``x (n,) -> (f, grad (n,))`` or None.
        residual: ``x (n,) -> (r (n_r,), J_r (n_r, n))`` or None; contributes
            ``0.5 * ||r||^2`` to ``f`` and enables the Gauss-Newton Hessian.
        constraints: ``x (n,) -> (c_eq (n_eq,), J_eq (n_eq, n), c_in (n_in,), J_in (n_in, n))``
            or None when ``n_eq == n_in == 0``.
        n_eq: Number of equality constraints.
        n_in: Number of (two-sided) inequality constraints.
        l_in: Lower bounds of ``c_in``, shape ``(n_in,)``.
        u_in: Upper bounds of ``c_in``, shape ``(n_in,)``.
        lb: Lower variable bounds, shape ``(n,)``.
        ub: Upper variable bounds, shape ``(n,)``.
        curvature: Optional ``(x, y_eq, z_in) -> (n, n)``: the constraints' part of the
            Lagrangian Hessian, ``sum y_i grad^2 c_eq_i + sum z_i grad^2 c_in_i`` (or the
            part of it the caller knows), added to the Gauss-Newton Hessian.
        second_order: Optional ``(x, y_eq, z_in) -> (n, n)``: everything of the Lagrangian
            Hessian beyond ``J_r' J_r`` (``sum r_i grad^2 r_i`` and the constraints' part).
            With it the Gauss-Newton SQP takes Newton steps on the active constraints'
            null space after uncut steps (:meth:`_SQPSolver._newton_hessian`).
    """

    n: int
    objective: ObjectiveFn | None = None
    residual: ResidualFn | None = None
    constraints: ConstraintsFn | None = None
    n_eq: int = 0
    n_in: int = 0
    l_in: np.ndarray | None = None
    u_in: np.ndarray | None = None
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None
    curvature: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
    second_order: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.n < 1 or self.n_eq < 0 or self.n_in < 0:
            raise ValueError(f"need n >= 1, n_eq >= 0, n_in >= 0; got n={self.n}, "
                             f"n_eq={self.n_eq}, n_in={self.n_in}")
        if self.objective is None and self.residual is None:
            raise ValueError("give at least one of objective and residual")
        if self.constraints is None and self.n_eq + self.n_in > 0:
            raise ValueError("n_eq/n_in > 0 but no constraints callable given")
        bounds = {
            "l_in": _bound_array(self.l_in, self.n_in, -np.inf, "l_in"),
            "u_in": _bound_array(self.u_in, self.n_in, np.inf, "u_in"),
            "lb": _bound_array(self.lb, self.n, -np.inf, "lb"),
            "ub": _bound_array(self.ub, self.n, np.inf, "ub"),
        }
        for lower, upper in (("l_in", "u_in"), ("lb", "ub")):
            if np.any(bounds[lower] > bounds[upper]):
                raise ValueError(f"{lower} must be <= {upper} elementwise")
        for name, value in bounds.items():
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class IterationInfo:
    """Progress record of one major iteration (values at the iterate ``x_k``).

    Attributes:
        iteration: Major iteration index ``k`` (number of steps taken before it).
        f: Objective value.
        max_violation: Largest constraint or bound violation.
        step_norm: Max-norm of the step taken from ``x_k`` (0 if none was taken).
        kkt: Scaled KKT residual (stationarity and complementarity) with the QP multipliers.
        merit: Exact penalty merit ``f + penalty * v`` (``v``: largest violation).
        alpha: Accepted line-search step length (0 if no step was taken).
        penalty: Merit penalty parameter ``mu`` used for the step.
        elastic: Whether the step came from elastic mode (relaxed QP).
        qp_iterations: ProxSuite iterations spent in this major iteration.
        hessian: The QP Hessian of the step: "G" Gauss-Newton (+ known constraint
            curvature), "N" exact on the active constraints' null space, "B" BFGS.
    """

    iteration: int
    f: float
    max_violation: float
    step_norm: float
    kkt: float
    merit: float
    alpha: float
    penalty: float
    elastic: bool
    qp_iterations: int
    hessian: str = "G"

    def format(self) -> str:
        """One fixed-width progress line (see :meth:`header`)."""
        return (f"{self.iteration:5d} {self.f:14.7e} {self.max_violation:9.2e} "
                f"{self.step_norm:9.2e} {self.kkt:9.2e} {self.merit:14.7e} {self.alpha:8.2e} "
                f"{self.penalty:8.1e} {'E' if self.elastic else ' '}{self.hessian} "
                f"{self.qp_iterations:5d}")

    @staticmethod
    def header() -> str:
        """Column titles matching :meth:`format`."""
        return (" iter              f  max_viol      step       kkt          merit    alpha "
                "penalty  H qp_it")


@dataclass(frozen=True)
class SQPOptions:
    """Settings of :func:`solve_sqp` (and the applicable ones of :func:`solve_slsqp`).

    Attributes:
        max_iter: Maximum number of major iterations (steps).
        kkt_tol: Tolerance on the KKT residual, scaled by ``max(1, ||grad f||_inf)``.
        feas_tol: Tolerance on the largest absolute constraint violation.
        step_tol: Stop when ``||p||_inf <= step_tol * (1 + ||x||_inf)`` at a feasible point.
        infeasibility_tol: Declare the problem infeasible at an infeasible point when the
            proximal feasibility step ``p_F`` (module docstring), roughly
            ``|grad v| / v``, is shorter than this (max-norm).
        hessian: "bfgs" (damped BFGS of the Lagrangian) or "gauss_newton"
            (``J_r' J_r``, needs ``residual``; ignores curvature of ``objective`` and of
            the constraints).
        gauss_newton_regularization: Diagonal shift of ``J_r' J_r``, relative to its largest
            diagonal entry. It only changes the steps, not the solution, and keeps the QP
            conditioned well enough for ProxSuite (1e-8 cost ~20x more QP iterations than
            1e-6 on a motion-planning QP).
        initial_penalty: Initial merit penalty ``mu``.
        max_penalty: Upper limit of ``mu``.
        multiplier_limit: Enter elastic mode when QP multipliers exceed
            ``multiplier_limit * max(1, ||grad f||_inf)``.
        armijo: Sufficient-decrease constant of the line search.
        max_line_search: Maximum number of trial points per line search.
        second_order_correction: Try second-order corrections when the full step fails.
        max_corrections: Most successive corrections per step (each from the constraint
            values at the previous corrected point; they stop once the merit test passes
            or the violation stops falling). With 1, a 10-link planar chain stayed at the
            200-iteration cap and a 3R task from an on-path start crawled (200
            iterations); with 8 they converged in 130 and 35.
        newton_floor: With ``problem.second_order``: least curvature of the exact reduced
            Hessian relative to Gauss-Newton's (:meth:`_SQPSolver._newton_hessian`).
            Iterations on the 3R planning task / a planar 10-link chain: 1e-6 (about an
            absolute floor) 185 / cap, 0.01 13 / 165, 0.1 13 / 68, 0.5 27 / 128.
        qp_max_iter: Cap on ProxSuite's outer iterations per QP solve.
        qp_max_inner_iter: Cap on ProxSuite's inner iterations per outer iteration (at 50,
            an infeasible 260-variable QP of a 20-link chain ran into the cap, 10^4
            iterations and 100 s, where 200 let ProxSuite certify infeasibility in 291).
        qp_screening: Solve each QP on a working set of rows (exact; see
            :mod:`fictload.solvers.qp`) instead of all rows.
        qp_working_radius: Cap on the working set's radius [units of x]; a speed knob
            only (:class:`fictload.solvers.qp.DenseQP`).
        qp_tol: ProxSuite absolute tolerance ``eps_abs`` (at 1e-10 the dual residual of
            ill-conditioned planning QPs stalled above it until the iteration cap).
        verbose: Print one progress line per iteration.
        callback: Called with an :class:`IterationInfo` after every iteration.
    """

    max_iter: int = 200
    kkt_tol: float = 1e-6
    feas_tol: float = 1e-6
    step_tol: float = 1e-12
    infeasibility_tol: float = 1e-6
    hessian: HessianKind = "bfgs"
    gauss_newton_regularization: float = 1e-6
    initial_penalty: float = 1.0
    max_penalty: float = 1e10
    multiplier_limit: float = 1e4
    armijo: float = 1e-4
    max_line_search: int = 40
    second_order_correction: bool = True
    max_corrections: int = 8
    newton_floor: float = 0.1
    qp_max_iter: int = 200
    qp_max_inner_iter: int = 200
    qp_tol: float = 1e-8
    qp_screening: bool = True
    qp_working_radius: float = 0.1
    verbose: bool = False
    callback: Callable[[IterationInfo], None] | None = None

    def __post_init__(self) -> None:
        if self.hessian not in ("bfgs", "gauss_newton"):
            raise ValueError(f"hessian must be 'bfgs' or 'gauss_newton', got {self.hessian!r}")
        if (self.max_iter < 0 or self.max_line_search < 1 or self.qp_max_iter < 1
                or self.qp_max_inner_iter < 1):
            raise ValueError("max_iter must be >= 0; max_line_search and the qp caps >= 1")


@dataclass(frozen=True)
class Multipliers:
    """Lagrange multipliers (sign convention in the module docstring).

    Attributes:
        eq: Equality multipliers ``y``, shape ``(n_eq,)``.
        ineq: Inequality multipliers ``z_in``, shape ``(n_in,)``; > 0 at active upper bounds.
        box: Bound multipliers ``z_box``, shape ``(n,)``; > 0 at active upper bounds.
    """

    eq: np.ndarray
    ineq: np.ndarray
    box: np.ndarray


@dataclass(frozen=True)
class SQPResult:
    """Outcome of :func:`solve_sqp` or :func:`solve_slsqp`.

    Attributes:
        x: Final iterate, shape ``(n,)``.
        f: Objective at ``x``.
        status: "optimal", "infeasible" (locally: ``x`` minimises the violation),
            "iteration_limit" or "error".
        iterations: Number of major iterations (steps) taken.
        multipliers: Lagrange multipliers at ``x``.
        kkt_residual: Scaled KKT residual at ``x``.
        max_violation: Largest constraint or bound violation at ``x``.
        wall_time: Elapsed time [s].
        history: One record per major iteration.
        message: Human-readable reason for termination.
        n_evaluations: Number of problem evaluations (objective + constraints together).
    """

    x: np.ndarray
    f: float
    status: Status
    iterations: int
    multipliers: Multipliers
    kkt_residual: float
    max_violation: float
    wall_time: float
    history: tuple[IterationInfo, ...]
    message: str
    n_evaluations: int

    @property
    def success(self) -> bool:
        """True when ``status == "optimal"``."""
        return self.status == "optimal"


# --------------------------------------------------------------------------------------
# Problem evaluation and optimality measures
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Evaluation:
    """Everything the solver needs at one point."""

    x: np.ndarray
    f: float
    grad: np.ndarray
    c_eq: np.ndarray
    J_eq: np.ndarray
    c_in: np.ndarray
    J_in: np.ndarray
    J_r: np.ndarray | None
    violation: float  # largest constraint violation (bounds hold by construction)
    max_violation: float

    @property
    def finite(self) -> bool:
        arrays = (self.grad, self.c_eq, self.J_eq, self.c_in, self.J_in)
        return bool(np.isfinite(self.f) and all(np.all(np.isfinite(a)) for a in arrays))


def _checked(array: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    array = np.asarray(array, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array


def _constraint_violation(c_eq: np.ndarray, c_in: np.ndarray, l_in: np.ndarray,
                          u_in: np.ndarray) -> np.ndarray:
    """Elementwise violation of ``c_eq = 0`` and ``l_in <= c_in <= u_in``, shape (n_eq+n_in,)."""
    return np.concatenate([np.abs(c_eq), np.maximum(0.0, np.maximum(l_in - c_in, c_in - u_in))])


def _evaluate(problem: NLPProblem, x: np.ndarray) -> _Evaluation:
    """Evaluates objective, residual and constraints (with derivatives) at ``x``."""
    n = problem.n
    f, grad = 0.0, np.zeros(n)
    r, J_r = None, None
    if problem.objective is not None:
        f_obj, g_obj = problem.objective(x)
        f, grad = float(f_obj), _checked(g_obj, (n,), "objective gradient")
    if problem.residual is not None:
        r, J_r = problem.residual(x)
        r = np.atleast_1d(np.asarray(r, dtype=float))
        if r.ndim != 1:
            raise ValueError(f"residual must have shape (n_r,), got {r.shape}")
        J_r = _checked(J_r, (r.size, n), "residual Jacobian")
        f += 0.5 * float(r @ r)
        grad = grad + J_r.T @ r
    if problem.constraints is not None:
        c_eq, J_eq, c_in, J_in = problem.constraints(x)
        c_eq = _checked(np.atleast_1d(c_eq), (problem.n_eq,), "c_eq")
        J_eq = _checked(J_eq, (problem.n_eq, n), "J_eq")
        c_in = _checked(np.atleast_1d(c_in), (problem.n_in,), "c_in")
        J_in = _checked(J_in, (problem.n_in, n), "J_in")
    else:
        c_eq, J_eq, c_in, J_in = np.zeros(0), np.zeros((0, n)), np.zeros(0), np.zeros((0, n))
    violation = _constraint_violation(c_eq, c_in, problem.l_in, problem.u_in)
    bound_violation = np.maximum(0.0, np.maximum(problem.lb - x, x - problem.ub))
    max_violation = float(np.max(np.concatenate([violation, bound_violation]), initial=0.0))
    return _Evaluation(x=x, f=f, grad=grad, c_eq=c_eq, J_eq=J_eq, c_in=c_in, J_in=J_in, J_r=J_r,
                       violation=float(np.max(violation, initial=0.0)),
                       max_violation=max_violation)


def _complementarity(z: np.ndarray, value: np.ndarray, lower: np.ndarray,
                     upper: np.ndarray) -> float:
    """Largest ``|z| * distance`` to the bound that the sign of ``z`` points at.

    A multiplier on an infinite bound is an error of its own size.
    """
    def pairing(mask: np.ndarray, bound: np.ndarray) -> np.ndarray:
        distance = np.where(np.abs(bound) >= _BIG, 1.0, np.abs(bound - value))
        return np.where(mask, np.abs(z) * distance, 0.0)

    products = np.maximum(pairing(z > 0, upper), pairing(z < 0, lower))
    return float(np.max(products, initial=0.0))


def _kkt_residual(problem: NLPProblem, ev: _Evaluation, mult: Multipliers) -> float:
    """Max of Lagrangian stationarity and complementarity, over ``max(1, ||grad f||_inf)``."""
    grad_lagrangian = ev.grad + ev.J_eq.T @ mult.eq + ev.J_in.T @ mult.ineq + mult.box
    stationarity = float(np.max(np.abs(grad_lagrangian), initial=0.0))
    complementarity = max(
        _complementarity(mult.ineq, ev.c_in, problem.l_in, problem.u_in),
        _complementarity(mult.box, ev.x, problem.lb, problem.ub),
    )
    return max(stationarity, complementarity) / max(1.0, float(np.max(np.abs(ev.grad))))


# --------------------------------------------------------------------------------------
# QP subproblems
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Step:
    p: np.ndarray
    multipliers: Multipliers
    linear_violation: float  # largest violation of the linearised constraints at p
    elastic: bool
    penalty: float
    qp_iterations: int
    infeasible: bool = False


# --------------------------------------------------------------------------------------
# SQP driver
# --------------------------------------------------------------------------------------


def _positive_definite(B: np.ndarray, relative: float) -> np.ndarray:
    """Nearest symmetric matrix with eigenvalues >= relative * max(1, largest)."""
    B = 0.5 * (B + B.T)
    # Gershgorin's bound caps the largest eigenvalue, so a Cholesky factor of B - floor I
    # proves the floor holds without the eigendecomposition (10 ms at n = 260).
    bound = float(np.max(np.sum(np.abs(B), axis=1)))
    try:
        np.linalg.cholesky(B - relative * max(1.0, bound) * np.eye(len(B)))
        return B
    except np.linalg.LinAlgError:
        pass
    values, vectors = np.linalg.eigh(B)
    floor = relative * max(1.0, float(values.max()))
    if values.min() >= floor:
        return B
    return (vectors * np.maximum(values, floor)) @ vectors.T


def _damped_bfgs_update(B: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Powell-damped BFGS update; keeps ``B`` positive definite whatever ``s'y`` is."""
    Bs = B @ s
    sBs = float(s @ Bs)
    sy = float(s @ y)
    if sBs <= 1e-300:
        return B
    theta = 1.0 if sy >= 0.2 * sBs else 0.8 * sBs / (sBs - sy)
    r = theta * y + (1.0 - theta) * Bs
    B_new = B - np.outer(Bs, Bs) / sBs + np.outer(r, r) / float(s @ r)
    return 0.5 * (B_new + B_new.T)


@dataclass
class _SQPState:
    ev: _Evaluation
    B: np.ndarray
    penalty: float
    elastic: bool = False
    bfgs_scaled: bool = False
    damping: float = 0.0
    newton: bool = False  # the current B is the exact reduced Hessian
    full_step: bool = False  # the last line search accepted (nearly) the full step
    recent: list[tuple[float, float]] = field(default_factory=list)  # (f, v) of past iterates
    n_evaluations: int = 1
    history: list[IterationInfo] = field(default_factory=list)


class _SQPSolver:
    """Holds the problem, options and QP objects of one :func:`solve_sqp` run."""

    def __init__(self, problem: NLPProblem, options: SQPOptions):
        self.problem = problem
        self.options = options
        self._qps: dict[tuple[int, int, int, bool], DenseQP] = {}

    # ---- QP plumbing -----------------------------------------------------------------

    def _qp(self, n: int, n_eq: int, n_in: int, detect_infeasibility: bool) -> DenseQP:
        key = (n, n_eq, n_in, detect_infeasibility)
        if key not in self._qps:
            opts = self.options
            self._qps[key] = DenseQP(n, n_eq, n_in, tol=opts.qp_tol, max_iter=opts.qp_max_iter,
                                     max_iter_in=opts.qp_max_inner_iter,
                                     detect_infeasibility=detect_infeasibility,
                                     screening=opts.qp_screening,
                                     max_radius=opts.qp_working_radius)
        return self._qps[key]

    def _linear_violation(self, ev: _Evaluation, p: np.ndarray) -> float:
        pb = self.problem
        return float(np.max(_constraint_violation(ev.c_eq + ev.J_eq @ p, ev.c_in + ev.J_in @ p,
                                                  pb.l_in, pb.u_in), initial=0.0))

    def _regular_qp(self, ev: _Evaluation, B: np.ndarray, c_eq: np.ndarray, c_in: np.ndarray,
                    detect_infeasibility: bool = True) -> QPSolution:
        """QP with the constraints linearised at ``ev`` but constant terms ``c_eq, c_in``."""
        pb = self.problem
        return self._qp(pb.n, pb.n_eq, pb.n_in, detect_infeasibility).solve(
            B, ev.grad, ev.J_eq, -c_eq, ev.J_in, pb.l_in - c_in, pb.u_in - c_in,
            pb.lb - ev.x, pb.ub - ev.x)

    def _elastic_qp(self, ev: _Evaluation, H: np.ndarray, g: np.ndarray,
                    weight: float) -> QPSolution:
        """``min 0.5 p'Hp + g'p + weight * m(p)`` over ``lb - x <= p <= ub - x``.

        ``m(p)``, the largest violation of the linearised constraints, is modelled by one
        slack ``t >= 0`` with ``|c_eq + J_eq p| <= t`` and
        ``l_in - t <= c_in + J_in p <= u_in + t``, i.e. ``2 (n_eq + n_in)`` one-sided rows
        on ``w = [p, t]``. (An l1 model needs two slacks per row: 721 instead of 92 QP
        variables in a 7-joint planning test, and seconds per dense solve.) The returned
        ``x`` is ``p`` only, and each constraint's multiplier is the sum over its two rows.
        """
        pb = self.problem
        n, me, mi = pb.n, pb.n_eq, pb.n_in
        # Dividing the objective by a large weight keeps ProxSuite converging (measured:
        # weight 3e7 hit the iteration cap unscaled, 9 iterations scaled). The slack gets a
        # little curvature, relative to H so as not to spoil its conditioning, because
        # ProxSuite stalls on degenerate LP-like subproblems.
        scale = max(1.0, weight)
        H_w = np.zeros((n + 1, n + 1))
        H_w[:n, :n] = H / scale
        H_w[n, n] = 1e-6 * max(1.0, float(np.max(np.diag(H_w))))
        g_w = np.append(g / scale, weight / scale)
        J = np.vstack([ev.J_eq, ev.J_in])
        slack = np.ones((me + mi, 1))
        C_w = np.block([[J, -slack], [J, slack]])
        big = np.full(me + mi, _BIG)
        # Rows [J, -1]: c + Jp - t <= upper; rows [J, +1]: c + Jp + t >= lower.
        upper = np.concatenate([-ev.c_eq, pb.u_in - ev.c_in])
        lower = np.concatenate([-ev.c_eq, pb.l_in - ev.c_in])
        lb_w = np.append(pb.lb - ev.x, 0.0)
        ub_w = np.append(pb.ub - ev.x, _BIG)
        # Feasible by construction: never let ProxSuite claim otherwise.
        sol = self._qp(n + 1, 0, 2 * (me + mi), detect_infeasibility=False).solve(
            H_w, g_w, np.zeros((0, n + 1)), np.zeros(0), C_w,
            np.concatenate([-big, lower]), np.concatenate([upper, big]), lb_w, ub_w)
        rows = scale * (sol.z_in[: me + mi] + sol.z_in[me + mi:])
        return QPSolution(solved=sol.solved, status=sol.status, iterations=sol.iterations,
                          x=sol.x[:n], y=rows[:me], z_in=rows[me:],
                          z_box=scale * sol.z_box[:n], rows=sol.rows)

    # ---- search direction ------------------------------------------------------------

    def _acceptable(self, ev: _Evaluation, sol: QPSolution) -> bool:
        """Whether a regular QP step can be used: solved, with multipliers of sane size."""
        cap = self.options.multiplier_limit * max(1.0, float(np.max(np.abs(ev.grad))))
        largest = max(np.max(np.abs(sol.y), initial=0.0), np.max(np.abs(sol.z_in), initial=0.0))
        return sol.solved and largest <= cap

    def _qp_step(self, ev: _Evaluation, sol: QPSolution, elastic: bool, penalty: float,
                 qp_iterations: int, infeasible: bool = False) -> _Step:
        return _Step(p=sol.x, multipliers=Multipliers(sol.y, sol.z_in, sol.z_box),
                     linear_violation=self._linear_violation(ev, sol.x), elastic=elastic,
                     penalty=penalty, qp_iterations=qp_iterations, infeasible=infeasible)

    def _step(self, state: _SQPState) -> _Step | None:
        """Search direction at the current iterate, or None if no QP could be solved."""
        ev, opts = state.ev, self.options
        qp_iterations = 0
        if ev.max_violation <= opts.feas_tol:
            state.elastic = False
        multipliers_exploded = False
        if not state.elastic:
            sol = self._regular_qp(ev, state.B, ev.c_eq, ev.c_in)
            qp_iterations += sol.iterations
            if self._acceptable(ev, sol):
                return self._qp_step(ev, sol, False, state.penalty, qp_iterations)
            # Stay elastic until feasible: near an infeasible point the regular QP is
            # (nearly) inconsistent every time and only burns ProxSuite iterations.
            state.elastic = True
            multipliers_exploded = sol.solved

        # Proximal feasibility step p_F = argmin m(p) + 0.5 v |p|^2 over the box: p_F = 0
        # exactly when x is a stationary point of the violation v, and |p_F| ~ |grad v| / v
        # is invariant to the scale of the constraints. (The unit-box LP usually used for
        # this made ProxSuite hit its iteration cap.)
        n = self.problem.n
        # The proximal weight is floored: with v -> 0 the subproblem turns into a degenerate
        # LP on which ProxSuite was seen to hit its iteration cap.
        feasibility = self._elastic_qp(ev, max(ev.violation, 1e-3) * np.eye(n), np.zeros(n),
                                       1.0)
        qp_iterations += feasibility.iterations
        if feasibility.solved:
            feasibility_length = float(np.max(np.abs(feasibility.x)))
            achievable = max(0.0, ev.violation - self._linear_violation(ev, feasibility.x))
        else:
            # No certificate either way: steer on the elastic QP alone.
            feasibility_length, achievable = np.inf, 0.0
        if (feasibility.solved and ev.max_violation > opts.feas_tol
                and feasibility_length <= opts.infeasibility_tol):
            # The feasibility QP's multipliers certify it: J' lambda + z_box ~ 0.
            return self._qp_step(ev, feasibility, True, state.penalty, qp_iterations,
                                 infeasible=True)

        if not multipliers_exploded and ev.violation - achievable <= 0.1 * opts.feas_tol:
            # The linearisation is consistent after all (ProxSuite's infeasibility verdict
            # can be wrong, or we got here by staying elastic): re-solve the regular QP
            # without infeasibility detection.
            sol = self._regular_qp(ev, state.B, ev.c_eq, ev.c_in, detect_infeasibility=False)
            qp_iterations += sol.iterations
            if self._acceptable(ev, sol):
                state.elastic = False
                return self._qp_step(ev, sol, False, state.penalty, qp_iterations)

        # Steering: raise the penalty until the step removes a fair share of the violation
        # that a step of its length could remove (m is convex, so the step t * p_F,
        # 0 <= t <= 1, removes at least t * achievable).
        penalty = state.penalty
        step = None
        for _ in range(8):
            sol = self._elastic_qp(ev, state.B, ev.grad, penalty)
            qp_iterations += sol.iterations
            if not sol.solved:
                break
            step = self._qp_step(ev, sol, True, penalty, qp_iterations)
            ratio = min(1.0, float(np.max(np.abs(sol.x))) / max(feasibility_length, 1e-300))
            if (penalty >= opts.max_penalty
                    or ev.violation - step.linear_violation >= 0.1 * ratio * achievable):
                break
            penalty = min(10.0 * penalty, opts.max_penalty)
        if step is None:
            if not feasibility.solved:
                return None
            # Fall back on the feasibility step, a descent direction of the violation.
            step = self._qp_step(ev, feasibility, True, penalty, qp_iterations)
        return dataclasses.replace(step, qp_iterations=qp_iterations)

    def _updated_penalty(self, ev: _Evaluation, step: _Step, B: np.ndarray) -> float:
        """Smallest increase of ``mu`` making the step a descent direction of the merit.

        Nocedal & Wright (18.36): ``mu >= (g'p + 0.5 p'Bp) / ((1 - 0.1) (v - m(p)))``
        guarantees ``D phi <= -0.1 mu (v - m(p)) - 0.5 p'Bp``.
        """
        p = step.p
        decrease = ev.violation - step.linear_violation
        model = float(ev.grad @ p + 0.5 * p @ B @ p)
        penalty = step.penalty
        # The exact-penalty threshold of the l-infinity merit is the l1 norm of the
        # multipliers (its dual norm); beyond it the merit only gets harder to decrease.
        dual = float(np.abs(step.multipliers.eq).sum() + np.abs(step.multipliers.ineq).sum())
        penalty = min(max(penalty, 1.1 * dual), self.options.max_penalty)
        # The model-based rule only while clearly infeasible: at v ~ 1e-9 it divides by
        # round-off and was seen to push mu to 1e5, which stalls the line search.
        if (ev.max_violation > self.options.feas_tol
                and decrease > 1e-14 * max(1.0, ev.violation) and model > 0.0):
            required = model / (0.9 * decrease)
            if required > penalty:
                penalty = min(1.1 * required, self.options.max_penalty)
        return penalty

    # ---- line search -----------------------------------------------------------------

    def _trial(self, state: _SQPState, x: np.ndarray) -> _Evaluation | None:
        pb = self.problem
        ev = _evaluate(pb, np.clip(x, pb.lb, pb.ub))
        state.n_evaluations += 1
        return ev if ev.finite else None

    def _second_order_correction(self, state: _SQPState, trial: _Evaluation,
                                 p: np.ndarray) -> np.ndarray | None:
        """Step whose linearised constraints match the curvature seen at ``x + p``."""
        ev = state.ev
        sol = self._regular_qp(ev, state.B, trial.c_eq - ev.J_eq @ p, trial.c_in - ev.J_in @ p)
        return sol.x if sol.solved else None

    def _line_search(self, state: _SQPState, step: _Step,
                     penalty: float) -> tuple[_Evaluation, float] | None:
        """Armijo backtracking on ``f + penalty * v``; returns the new point and ``alpha``."""
        ev, opts = state.ev, self.options
        p = step.p
        merit0 = ev.f + penalty * ev.violation
        slope = float(ev.grad @ p) - penalty * (ev.violation - step.linear_violation)
        slope = min(slope, 0.0)
        # Allowance for round-off in the merit and, for regular steps, for the QP's own
        # constraint residual (m(p) is exactly 0 in exact arithmetic). Without the latter,
        # steps of size ~sqrt(qp_tol) near the solution fail the test and SQP stalls.
        noise = 10.0 * np.finfo(float).eps * max(1.0, abs(merit0))
        if not step.elastic:
            noise += penalty * step.linear_violation
        # Non-monotone acceptance (Grippo, Lampariello & Lucidi): compare with the worst of
        # the last few merits, so that a step along curved constraints that raises the
        # violation a little (the Maratos effect) is not cut to a few per mille.
        reference = max([merit0, *(f + penalty * v for f, v in state.recent[-4:])])
        alpha = 1.0
        for attempt in range(opts.max_line_search):
            trial = self._trial(state, ev.x + alpha * p)
            if trial is not None:
                merit = trial.f + penalty * trial.violation
                if merit <= reference + opts.armijo * alpha * slope + noise:
                    state.recent.append((ev.f, ev.violation))
                    return trial, alpha
                if (attempt == 0 and opts.second_order_correction and not step.elastic
                        and trial.violation > ev.violation):
                    # Successive corrections, each from the constraint values at the last
                    # corrected point: along the curved path rows one correction often
                    # leaves a violation that the penalty prices above the cost decrease.
                    current, shift = trial, p
                    for _ in range(opts.max_corrections):
                        corrected = self._second_order_correction(state, current, shift)
                        if corrected is None:
                            break
                        soc_trial = self._trial(state, ev.x + corrected)
                        if soc_trial is None:
                            break
                        if (soc_trial.f + penalty * soc_trial.violation
                                <= reference + opts.armijo * slope + noise):
                            state.recent.append((ev.f, ev.violation))
                            return soc_trial, 1.0
                        if soc_trial.violation >= current.violation:
                            break
                        current, shift = soc_trial, corrected
                # Safeguarded minimiser of the quadratic through merit0, slope and merit.
                curvature = merit - merit0 - slope * alpha
                shrink = -slope * alpha / (2.0 * curvature) if curvature > 0.0 else 0.5
                alpha *= min(0.5, max(0.1, shrink))
            else:
                alpha *= 0.5
        return None

    # ---- Hessian ---------------------------------------------------------------------

    def _gauss_newton(self, ev: _Evaluation) -> np.ndarray:
        if ev.J_r is None:
            raise ValueError("hessian='gauss_newton' needs problem.residual")
        gn = ev.J_r.T @ ev.J_r
        shift = self.options.gauss_newton_regularization * max(1.0, float(np.max(np.diag(gn))))
        return gn + shift * np.eye(self.problem.n)

    def _updated_hessian(self, state: _SQPState, new: _Evaluation, mult: Multipliers) -> None:
        if self.options.hessian == "gauss_newton":
            gauss_newton = self._gauss_newton(new)
            B = gauss_newton
            if self.problem.curvature is not None:
                B = B + self.problem.curvature(new.x, mult.eq, mult.ineq)
            # Levenberg-Marquardt damping: Gauss-Newton is nearly flat along redundant
            # directions, where the QP then slides far along linearised (curved)
            # constraints; the damping grows while the line search has to cut steps.
            scale = max(1.0, float(np.max(np.abs(np.diag(B)))))
            state.B = _positive_definite(B + state.damping * scale * np.eye(len(B)),
                                         self.options.gauss_newton_regularization)
            state.newton = self.problem.second_order is not None and state.full_step
            if state.newton:
                state.B = self._newton_hessian(new, mult, self._active_rows(mult),
                                               gauss_newton, state.B)
            return
        old = state.ev
        s = new.x - old.x
        # Box multipliers are constant terms of the Lagrangian gradient and cancel.
        y = (new.grad - old.grad + (new.J_eq - old.J_eq).T @ mult.eq
             + (new.J_in - old.J_in).T @ mult.ineq)
        sy = float(s @ y)
        if not state.bfgs_scaled and sy > 0.0:
            # Give the initial identity the curvature s'y / s's seen along the first step
            # (Shanno-Phua's larger y'y / s'y took 3x more iterations on a planning problem).
            state.B = (sy / float(s @ s)) * np.eye(self.problem.n)
            state.bfgs_scaled = True
        state.B = _damped_bfgs_update(state.B, s, y)

    def _active_rows(self, mult: Multipliers) -> np.ndarray:
        """Indices of the inequality rows and bounds (offset by n_in) with a multiplier."""
        floor = 1e-12 * max(1.0, float(np.max(np.abs(mult.ineq), initial=0.0)),
                            float(np.max(np.abs(mult.box), initial=0.0)))
        return np.concatenate([np.flatnonzero(np.abs(mult.ineq) > floor),
                               self.problem.n_in + np.flatnonzero(np.abs(mult.box) > floor)])

    def _newton_hessian(self, ev: _Evaluation, mult: Multipliers, active: np.ndarray,
                        gauss_newton: np.ndarray, fallback: np.ndarray) -> np.ndarray:
        """Exact Lagrangian Hessian on the null space Z of the active constraints.

        ``B = Z M Z' + Q G Q`` with ``G`` the Gauss-Newton matrix in use (``fallback``),
        ``Q = I - ZZ'`` and ``M`` the reduced exact Hessian ``Z'HZ`` with its curvature
        floored *relative to Gauss-Newton's*: the generalised eigenvalues of
        ``(Z'HZ, Z'GZ)`` are raised to at least ``options.newton_floor``. The reduced
        Hessian is what decides convergence: with Gauss-Newton alone it converged linearly
        (ratio ~0.8 per iteration on a planning problem, whose torques are large residuals).
        An absolute eigenvalue floor let directions of small or negative exact curvature
        produce steps of several radians that the line search cut to 1 % (so it was used
        only once the active set had settled: 28 iterations on the 3R task, 185 when used
        after every uncut step); floored at 0.1 of Gauss-Newton's curvature the steps stay
        sensible from the start (13).
        Unlike the usual ``H + rho J_a'J_a`` convexification, this needs no large ``rho``
        (seen at 1e5-1e6, which made the QPs ill-conditioned and ProxSuite fail). The cross
        terms ``Z'HY`` are dropped, as in reduced-Hessian SQP.
        """
        pb, n = self.problem, self.problem.n
        exact = gauss_newton + pb.second_order(ev.x, mult.eq, mult.ineq)
        rows = active[active < pb.n_in]
        bounds = active[active >= pb.n_in] - pb.n_in
        J = np.vstack([ev.J_eq, ev.J_in[rows], np.eye(n)[bounds]])
        if len(J):
            _, singular, vt = np.linalg.svd(J)
            rank = int(np.sum(singular > 1e-10 * max(singular[0], 1e-300)))
            Z = vt[rank:].T
        else:
            Z = np.eye(n)
        if Z.shape[1] == 0:
            return fallback
        # Generalised eigenvalues of (Z'HZ, Z'GZ) through G's Cholesky factor: M = L T L'.
        factor = np.linalg.cholesky(Z.T @ fallback @ Z)
        scaled = np.linalg.solve(factor, np.linalg.solve(factor, Z.T @ exact @ Z).T)
        values, vectors = np.linalg.eigh(0.5 * (scaled + scaled.T))
        lifted = factor @ vectors
        reduced = (lifted * np.maximum(values, self.options.newton_floor)) @ lifted.T
        Q = np.eye(n) - Z @ Z.T
        B = Z @ reduced @ Z.T + Q @ fallback @ Q
        return 0.5 * (B + B.T)

    # ---- main loop -------------------------------------------------------------------

    def run(self, x0: np.ndarray) -> SQPResult:
        start = time.perf_counter()
        pb, opts = self.problem, self.options
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (pb.n,):
            raise ValueError(f"x0 must have shape ({pb.n},), got {x0.shape}")
        ev = _evaluate(pb, np.clip(x0, pb.lb, pb.ub))
        if not ev.finite:
            raise ValueError("objective, gradient or constraints are not finite at x0")
        B = self._gauss_newton(ev) if opts.hessian == "gauss_newton" else np.eye(pb.n)
        state = _SQPState(ev=ev, B=B, penalty=opts.initial_penalty)
        if opts.verbose:
            print(IterationInfo.header())

        mult = Multipliers(np.zeros(pb.n_eq), np.zeros(pb.n_in), np.zeros(pb.n))
        kkt = np.inf
        for k in range(opts.max_iter + 1):
            ev = state.ev
            step = self._step(state)
            if step is None:
                return self._result(state, k, mult, kkt, "error",
                                    "QP subproblem could not be solved", start)
            mult = step.multipliers
            kkt = _kkt_residual(pb, ev, mult)
            penalty = self._updated_penalty(ev, step, state.B)
            p_norm = float(np.max(np.abs(step.p)))

            status, message = None, ""
            if ev.max_violation <= opts.feas_tol and kkt <= opts.kkt_tol:
                status, message = "optimal", "KKT conditions satisfied"
            elif step.infeasible:
                status, message = "infeasible", (
                    "constraints cannot be satisfied: x is a stationary point of the "
                    "constraint violation")
            elif p_norm <= opts.step_tol * (1.0 + float(np.max(np.abs(ev.x)))):
                if ev.max_violation <= opts.feas_tol:
                    status, message = "optimal", "step below tolerance at a feasible point"
                else:
                    status, message = "error", "step below tolerance at an infeasible point"
            elif k == opts.max_iter:
                status, message = "iteration_limit", f"reached max_iter={opts.max_iter}"
            if status is not None:
                self._record(state, k, 0.0, kkt, penalty, 0.0, step)
                return self._result(state, k, mult, kkt, status, message, start)

            searched = self._line_search(state, step, penalty)
            if searched is None:
                self._record(state, k, 0.0, kkt, penalty, 0.0, step)
                return self._result(state, k, mult, kkt, "error",
                                    f"line search failed (kkt residual {kkt:.1e})", start)
            new, alpha = searched
            self._record(state, k, float(np.max(np.abs(new.x - ev.x))), kkt, penalty, alpha,
                         step)
            if self.options.hessian == "gauss_newton":
                state.damping = (min(max(10.0 * state.damping, 1e-6), 1.0) if alpha < 0.5
                                 else 0.3 * state.damping if state.damping > 1e-9 else 0.0)
                # Newton steps only after a step the line search did not cut: far from the
                # solution (cut steps) the exact curvature misguides, Gauss-Newton does not.
                state.full_step = alpha >= 0.5
            self._updated_hessian(state, new, mult)
            state.ev, state.penalty = new, penalty
        raise AssertionError("unreachable: the loop returns at k == max_iter")

    def _record(self, state: _SQPState, k: int, step_norm: float, kkt: float, penalty: float,
                alpha: float, step: _Step) -> None:
        ev = state.ev
        info = IterationInfo(iteration=k, f=ev.f, max_violation=ev.max_violation,
                             step_norm=step_norm, kkt=kkt, merit=ev.f + penalty * ev.violation,
                             alpha=alpha, penalty=penalty, elastic=step.elastic,
                             qp_iterations=step.qp_iterations,
                             hessian="B" if self.options.hessian == "bfgs"
                             else "N" if state.newton else "G")
        state.history.append(info)
        if self.options.verbose:
            print(info.format())
        if self.options.callback is not None:
            self.options.callback(info)

    def _result(self, state: _SQPState, k: int, mult: Multipliers, kkt: float, status: Status,
                message: str, start: float) -> SQPResult:
        ev = state.ev
        return SQPResult(x=ev.x.copy(), f=ev.f, status=status, iterations=k, multipliers=mult,
                         kkt_residual=float(kkt), max_violation=ev.max_violation,
                         wall_time=time.perf_counter() - start, history=tuple(state.history),
                         message=message, n_evaluations=state.n_evaluations)


def solve_sqp(problem: NLPProblem, x0: np.ndarray,
              options: SQPOptions | None = None) -> SQPResult:
    """Solves ``problem`` with the SQP method described in the module docstring.

    Args:
        problem: The nonlinear program.
        x0: Starting point, shape ``(n,)``; clipped into the bounds.
        options: Solver settings; defaults to ``SQPOptions()``.

    Returns:
        The result; check ``status`` (never raises for numerical failures).

    Raises:
        ValueError: On inconsistent array sizes, returned either by the problem callbacks
            or passed in ``x0``, or when ``x0`` gives non-finite values.
    """
    return _SQPSolver(problem, options or SQPOptions()).run(x0)


# --------------------------------------------------------------------------------------
# SciPy SLSQP baseline
# --------------------------------------------------------------------------------------


def solve_slsqp(problem: NLPProblem, x0: np.ndarray,
                options: SQPOptions | None = None) -> SQPResult:
    """Solves ``problem`` with ``scipy.optimize.minimize(method="SLSQP")`` for comparison.

    Uses ``options.max_iter`` and ``ftol = 1e-4 * options.kkt_tol``; the Hessian, penalty and
    QP settings do not apply. Two-sided inequalities are split into their finite sides.
    Box multipliers, which SciPy does not return, are recovered from the stationarity
    residual at active bounds, so ``kkt_residual`` is comparable to :func:`solve_sqp`'s.
    SciPy's exit 8 (line search failed) counts as optimal when that KKT residual and the
    violation are within the tolerances.

    Args:
        problem: The nonlinear program.
        x0: Starting point, shape ``(n,)``.
        options: Solver settings; defaults to ``SQPOptions()``.

    Returns:
        The result with SciPy's multipliers converted to this module's sign convention.
    """
    start = time.perf_counter()
    opts = options or SQPOptions()
    pb = problem
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (pb.n,):
        raise ValueError(f"x0 must have shape ({pb.n},), got {x0.shape}")

    cache: dict[str, _Evaluation] = {}
    n_evaluations = 0

    def at(x: np.ndarray) -> _Evaluation:
        # SLSQP asks for f, grad and every constraint separately; evaluate once per x.
        nonlocal n_evaluations
        if "last" not in cache or not np.array_equal(cache["last"].x, x):
            cache["last"] = _evaluate(pb, np.array(x, dtype=float))
            n_evaluations += 1
        return cache["last"]

    lower_rows = np.flatnonzero(np.isfinite(pb.l_in))
    upper_rows = np.flatnonzero(np.isfinite(pb.u_in))
    constraints = []
    if pb.n_eq:
        constraints.append({"type": "eq", "fun": lambda x: at(x).c_eq,
                            "jac": lambda x: at(x).J_eq})
    if lower_rows.size:
        constraints.append({"type": "ineq", "fun": lambda x: at(x).c_in[lower_rows]
                            - pb.l_in[lower_rows], "jac": lambda x: at(x).J_in[lower_rows]})
    if upper_rows.size:
        constraints.append({"type": "ineq", "fun": lambda x: pb.u_in[upper_rows]
                            - at(x).c_in[upper_rows], "jac": lambda x: -at(x).J_in[upper_rows]})
    bounds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
              for lo, hi in zip(pb.lb, pb.ub, strict=True)]
    raw = minimize(lambda x: at(x).f, x0, jac=lambda x: at(x).grad, method="SLSQP",
                   bounds=bounds, constraints=constraints,
                   options={"maxiter": max(opts.max_iter, 1), "ftol": 1e-4 * opts.kkt_tol})

    ev = at(raw.x)
    # SciPy: grad f = sum lambda_i grad g_i with g_i >= 0, i.e. the opposite sign of ours.
    lam = np.asarray(getattr(raw, "multipliers", np.zeros(0)), dtype=float)
    y = np.zeros(pb.n_eq)
    z_in = np.zeros(pb.n_in)
    if lam.size == pb.n_eq + lower_rows.size + upper_rows.size:
        y = -lam[:pb.n_eq]
        z_in[lower_rows] -= lam[pb.n_eq:pb.n_eq + lower_rows.size]
        z_in[upper_rows] += lam[pb.n_eq + lower_rows.size:]
    remainder = -(ev.grad + ev.J_eq.T @ y + ev.J_in.T @ z_in)
    tol = 1e-8 * (1.0 + np.abs(ev.x))
    at_upper = np.abs(ev.x - pb.ub) <= tol
    at_lower = np.abs(ev.x - pb.lb) <= tol
    z_box = np.where(at_upper & (remainder > 0), remainder, 0.0)
    z_box = np.where(at_lower & (remainder < 0), remainder, z_box)
    mult = Multipliers(y, z_in, z_box)

    statuses: dict[int, Status] = {0: "optimal", 4: "infeasible", 9: "iteration_limit"}
    status = statuses.get(int(raw.status), "error")
    kkt = _kkt_residual(pb, ev, mult)
    if (int(raw.status) == 8 and ev.max_violation <= opts.feas_tol
            and kkt <= opts.kkt_tol):
        # "Positive directional derivative for linesearch": SLSQP's line search fails at
        # round-off level at the optimum; seen on a planning test with one BLAS thread
        # only (KKT residual 7e-8). Our own KKT test decides.
        status = "optimal"
    if status == "optimal" and ev.max_violation > opts.feas_tol:
        status = "error"
    return SQPResult(x=ev.x.copy(), f=ev.f, status=status, iterations=int(raw.nit),
                     multipliers=mult, kkt_residual=kkt,
                     max_violation=ev.max_violation, wall_time=time.perf_counter() - start,
                     history=(), message=str(raw.message), n_evaluations=n_evaluations)
