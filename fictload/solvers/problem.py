"""The nonlinear program both back ends solve, their options, results and KKT measures.

Problem solved::

    minimise    f(x) = objective(x) + 0.5 * ||residual(x)||^2
    subject to  c_eq(x) = 0,   l_in <= c_in(x) <= u_in,   lb <= x <= ub.

Either part of ``f`` may be omitted; weighted least squares ``sum_k w_k r_k^2`` are
expressed by returning ``sqrt(2 w_k) r_k`` from ``residual``. All constraint values and
Jacobians come from one callback because in the motion-planning application a single
dynamics pass produces all of them.

Multiplier sign convention (ProxSuite's, verified on small QPs, used for all results)::

    grad f(x) + J_eq(x)' y + J_in(x)' z_in + z_box = 0,

``z_in[i] > 0`` when the upper bound ``u_in[i]`` is active and ``< 0`` when the lower bound
is active (same for ``z_box`` and ``lb``/``ub``); ``y`` has no sign restriction.
ProxSuite's dense QP with ``box_constraints=True`` returns ``results.z`` of length
``n_in + n``: general inequality duals first, box duals last.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .qp import BIG as _BIG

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
        restoration: Optional ``x (n,) -> x (n,) or None``: a point near ``x`` that meets
            the constraints (a feasibility restoration, e.g. a phase-1 solve), or None if
            none was found. The SQP calls it when elastic mode stalls
            (``SQPOptions.elastic_stall``).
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
    restoration: Callable[[np.ndarray], np.ndarray | None] | None = None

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
        qp_iterations: ProxSuite iterations spent in this major iteration (every QP: the
            step's, the feasibility and elastic QPs, the line search's corrections).
        hessian: The QP Hessian of the step: "G" Gauss-Newton (+ known constraint
            curvature), "N" exact on the active constraints' null space, "B" BFGS.
        qp_largest: ProxSuite iterations of the largest single QP of this major iteration.
        qp_count: Number of QPs solved in this major iteration.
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
    qp_largest: int = 0
    qp_count: int = 0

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

    The measurements behind the defaults are in ``benchmarks/solver-tuning.md``.

    Attributes:
        max_iter: Maximum number of major iterations (steps).
        tolerance: Tolerance on the KKT residual, scaled by ``max(1, ||grad f||_inf)``.
        feasibility: Tolerance on the largest absolute constraint violation.
        step_tol: Stop when ``||p||_inf <= step_tol * (1 + ||x||_inf)`` at a feasible point.
        infeasibility_tol: Declare the problem infeasible at an infeasible point when the
            proximal feasibility step ``p_F`` (module docstring), roughly
            ``|grad v| / v``, is shorter than this (max-norm).
        hessian: "bfgs" (damped BFGS of the Lagrangian) or "gauss_newton"
            (``J_r' J_r``, needs ``residual``; ignores curvature of ``objective`` and of
            the constraints).
        gauss_newton_regularization: Diagonal shift of ``J_r' J_r``, relative to its largest
            diagonal entry. It only changes the steps, not the solution, and keeps the QP
            conditioned well enough for ProxSuite.
        initial_penalty: Initial merit penalty ``mu``.
        max_penalty: Upper limit of ``mu``.
        multiplier_limit: Enter elastic mode when QP multipliers exceed
            ``multiplier_limit * max(1, ||grad f||_inf, ||B p||_inf)`` (stationarity of
            the QP ties them to ``g + B p``).
        elastic_stall: With ``problem.restoration``: after this many elastic steps in a
            row that did not halve the violation, restore feasibility and go on from there
            (at most ``max_restorations`` times per solve).
        max_restorations: See ``elastic_stall``.
        max_damping: Cap on the Levenberg-Marquardt damping of the Gauss-Newton Hessian
            (relative to its largest diagonal entry); it grows tenfold per cut step.
        consistency_iterations: Proximal-point refinements of the feasibility step that
            test whether a linearisation met in elastic mode is consistent (leave elastic
            mode) or not.
        armijo: Sufficient-decrease constant of the line search.
        max_line_search: Maximum number of trial points per line search.
        second_order_correction: Try second-order corrections when the full step fails.
        max_corrections: Most successive corrections per step (each from the constraint
            values at the previous corrected point; they stop once the merit test passes
            or the violation stops falling); a single one leaves curved path rows
            violated on redundant chains.
        newton_floor: With ``problem.second_order``: least curvature of the exact reduced
            Hessian relative to Gauss-Newton's (:meth:`_SQPSolver._newton_hessian`).
        newton_floor_decay: Factor on the floor after each whole Newton step that did not
            halve the KKT residual (linear convergence: the floor shortens steps along
            flat directions); a cut step restores ``newton_floor``.
        newton_floor_min: Least floor the decay reaches (capped by ``newton_floor``); lower
            ones made the QPs so ill-conditioned that ProxSuite iterations grew fourfold on
            a planar chain.
        qp_max_iter: Cap on ProxSuite's outer iterations per QP solve.
        qp_max_inner_iter: Cap on ProxSuite's inner iterations per outer iteration (too
            low a cap keeps ProxSuite from certifying infeasible QPs).
        qp_step_max_iter: Cap on ProxSuite's outer iterations per step QP (the regular QP
            and its second-order corrections): a step QP that ProxSuite cannot solve
            within ``qp_step_max_iter * qp_step_max_inner_iter`` iterations is treated as
            unsolved (elastic mode takes over); infeasible linearisations otherwise ran
            to 8,000-14,000 iterations without a certificate (zoo z30, z27). At 25 x 20
            the bundled human energy task took another path (189436.07, +1.2e-5); at
            25 x 40 it keeps its cost (6e-11).
        qp_step_max_inner_iter: Cap on the inner iterations per outer one of a step QP.
        qp_screening: Solve each QP on a working set of rows (exact; see
            :mod:`fictload.solvers.qp`) instead of all rows.
        qp_working_radius: Cap on the working set's radius [units of x]; a speed knob
            only (:class:`fictload.solvers.qp.DenseQP`).
        qp_row_scaling: A step QP that ProxSuite fails to solve as it is (not certified
            infeasible) is repeated with every constraint row divided by its norm (at
            least 1), the solution polished on its active set
            (:class:`fictload.solvers.qp.DenseQP`); the elastic and feasibility QPs are
            scaled by the SQP itself.
        qp_tol: ProxSuite absolute tolerance ``eps_abs`` (much tighter and the dual
            residual of ill-conditioned planning QPs stalls above it).
        verbose: Print one progress line per iteration.
        callback: Called with an :class:`IterationInfo` after every iteration.
    """

    max_iter: int = 200
    tolerance: float = 1e-6
    feasibility: float = 1e-6
    step_tol: float = 1e-12
    infeasibility_tol: float = 1e-6
    hessian: HessianKind = "bfgs"
    gauss_newton_regularization: float = 1e-6
    initial_penalty: float = 1.0
    max_penalty: float = 1e10
    multiplier_limit: float = 1e4
    max_damping: float = 1.0
    elastic_stall: int = 5
    max_restorations: int = 2
    consistency_iterations: int = 3
    armijo: float = 1e-4
    max_line_search: int = 40
    second_order_correction: bool = True
    max_corrections: int = 8
    newton_floor: float = 0.1
    newton_floor_decay: float = 0.3
    newton_floor_min: float = 0.01
    qp_max_iter: int = 200
    qp_max_inner_iter: int = 200
    qp_tol: float = 1e-8
    qp_step_max_iter: int = 25
    qp_step_max_inner_iter: int = 40
    qp_screening: bool = True
    qp_working_radius: float = 0.1
    qp_row_scaling: bool = True
    verbose: bool = False
    callback: Callable[[IterationInfo], None] | None = None

    def __post_init__(self) -> None:
        if self.hessian not in ("bfgs", "gauss_newton"):
            raise ValueError(f"hessian must be 'bfgs' or 'gauss_newton', got {self.hessian!r}")
        if (self.max_iter < 0 or self.max_line_search < 1 or self.qp_max_iter < 1
                or self.qp_max_inner_iter < 1 or self.qp_step_max_iter < 1
                or self.qp_step_max_inner_iter < 1):
            raise ValueError("max_iter must be >= 0; max_line_search and the qp caps >= 1")
        if not (0.0 < self.newton_floor_decay <= 1.0 and self.newton_floor_min > 0.0):
            raise ValueError("need 0 < newton_floor_decay <= 1 and newton_floor_min > 0")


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
        cpu_time: CPU time of this process over the solve [s]; on a busy machine a fairer
            yardstick than ``wall_time`` (the solvers run on one thread).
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
    cpu_time: float = float("nan")

    @property
    def success(self) -> bool:
        """True when ``status == "optimal"``."""
        return self.status == "optimal"


# --------------------------------------------------------------------------------------
# Problem evaluation and optimality measures
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Evaluation:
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


def constraint_violation(c_eq: np.ndarray, c_in: np.ndarray, l_in: np.ndarray,
                          u_in: np.ndarray) -> np.ndarray:
    """Elementwise violation of ``c_eq = 0`` and ``l_in <= c_in <= u_in``, shape (n_eq+n_in,)."""
    return np.concatenate([np.abs(c_eq), np.maximum(0.0, np.maximum(l_in - c_in, c_in - u_in))])


def evaluate(problem: NLPProblem, x: np.ndarray) -> Evaluation:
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
    violation = constraint_violation(c_eq, c_in, problem.l_in, problem.u_in)
    bound_violation = np.maximum(0.0, np.maximum(problem.lb - x, x - problem.ub))
    max_violation = float(np.max(np.concatenate([violation, bound_violation]), initial=0.0))
    return Evaluation(x=x, f=f, grad=grad, c_eq=c_eq, J_eq=J_eq, c_in=c_in, J_in=J_in, J_r=J_r,
                       violation=float(np.max(violation, initial=0.0)),
                       max_violation=max_violation)


def complementarity(z: np.ndarray, value: np.ndarray, lower: np.ndarray,
                     upper: np.ndarray) -> float:
    """Largest ``|z| * distance`` to the bound that the sign of ``z`` points at.

    A multiplier on an infinite bound is an error of its own size.
    """
    def pairing(mask: np.ndarray, bound: np.ndarray) -> np.ndarray:
        distance = np.where(np.abs(bound) >= _BIG, 1.0, np.abs(bound - value))
        return np.where(mask, np.abs(z) * distance, 0.0)

    products = np.maximum(pairing(z > 0, upper), pairing(z < 0, lower))
    return float(np.max(products, initial=0.0))


def kkt_residual(problem: NLPProblem, ev: Evaluation, mult: Multipliers) -> float:
    """Max of Lagrangian stationarity and complementarity, over ``max(1, ||grad f||_inf)``."""
    grad_lagrangian = ev.grad + ev.J_eq.T @ mult.eq + ev.J_in.T @ mult.ineq + mult.box
    stationarity = float(np.max(np.abs(grad_lagrangian), initial=0.0))
    worst_pairing = max(
        complementarity(mult.ineq, ev.c_in, problem.l_in, problem.u_in),
        complementarity(mult.box, ev.x, problem.lb, problem.ub),
    )
    return max(stationarity, worst_pairing) / max(1.0, float(np.max(np.abs(ev.grad))))
