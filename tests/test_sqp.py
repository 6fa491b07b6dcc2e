"""Tests of fictload.solvers.sqp.

Nonlinear programs with known solutions, comparisons with SLSQP and failure modes (the QP
subproblems and ProxSuite's conventions are tested in test_qp.py).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from scipy.optimize import least_squares

from fictload.planning.bspline import BSplineBasis, quadrature_weights
from fictload.solvers.problem import IterationInfo, NLPProblem, SQPOptions
from fictload.solvers.slsqp import solve_slsqp
from fictload.solvers.sqp import solve_sqp

NO_ROWS = (np.zeros(0), np.zeros((0, 2)))


# ----------------------------------------------------------------------------- problems


def hs071() -> tuple[NLPProblem, np.ndarray]:
    """Hock-Schittkowski 71: f* = 17.0140173 at x* = (1, 4.743, 3.8211, 1.3794)."""
    def objective(x):
        s = x[0] + x[1] + x[2]
        grad = np.array([x[3] * (x[0] + s), x[0] * x[3], x[0] * x[3] + 1.0, x[0] * s])
        return x[0] * x[3] * s + x[2], grad

    def constraints(x):
        product = np.prod(x)
        return (np.array([x @ x - 40.0]), 2.0 * x[None, :],
                np.array([product]), (product / x)[None, :])

    problem = NLPProblem(n=4, objective=objective, constraints=constraints, n_eq=1, n_in=1,
                         l_in=[25.0], lb=np.ones(4), ub=np.full(4, 5.0))
    return problem, np.array([1.0, 5.0, 5.0, 1.0])


def hs035() -> tuple[NLPProblem, np.ndarray]:
    """Hock-Schittkowski 35: f* = 1/9 at x* = (4/3, 7/9, 4/9), multiplier 2/9."""
    hessian = np.array([[4.0, 2.0, 2.0], [2.0, 4.0, 0.0], [2.0, 0.0, 2.0]])
    linear = np.array([-8.0, -6.0, -4.0])

    def objective(x):
        return 9.0 + linear @ x + 0.5 * x @ hessian @ x, linear + hessian @ x

    def constraints(x):
        row = np.array([[1.0, 1.0, 2.0]])
        return np.zeros(0), np.zeros((0, 3)), row @ x, row

    problem = NLPProblem(n=3, objective=objective, constraints=constraints, n_in=1,
                         u_in=[3.0], lb=np.zeros(3))
    return problem, np.full(3, 0.5)


def rosenbrock_in_disk() -> tuple[NLPProblem, np.ndarray]:
    """Rosenbrock's function in the unit disk: the disk constraint is active."""
    def objective(x):
        f = (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2
        grad = np.array([-2 * (1 - x[0]) - 400 * x[0] * (x[1] - x[0] ** 2),
                         200 * (x[1] - x[0] ** 2)])
        return f, grad

    def constraints(x):
        return *NO_ROWS, np.array([x @ x]), 2 * x[None, :]

    problem = NLPProblem(n=2, objective=objective, constraints=constraints, n_in=1, u_in=[1.0])
    return problem, np.array([-1.2, 1.0])


T_DATA = np.linspace(0.0, 2.0, 15)
Y_DATA = 2.0 * np.exp(-1.3 * T_DATA) + 0.02 * np.sin(7.0 * T_DATA)


def exponential_fit() -> tuple[NLPProblem, np.ndarray]:
    """Fit a exp(b t) to data decaying like exp(-1.3 t) with the bound b >= -1 active."""
    def residual(x):
        e = np.exp(x[1] * T_DATA)
        return x[0] * e - Y_DATA, np.column_stack([e, x[0] * T_DATA * e])

    problem = NLPProblem(n=2, residual=residual, lb=[-np.inf, -1.0], ub=[np.inf, 0.0])
    return problem, np.array([1.0, 0.0])


def quadratic(center: np.ndarray) -> tuple[float, np.ndarray]:
    return float(center @ center), 2.0 * center


def disk_and_half_plane() -> NLPProblem:
    """x^2 + y^2 <= 1 and x + y >= 3 have no common point."""
    def constraints(x):
        return *NO_ROWS, np.array([x @ x, x[0] + x[1]]), np.array([2 * x, [1.0, 1.0]])

    return NLPProblem(n=2, objective=lambda x: quadratic(x - np.array([2.0, 1.0])),
                      constraints=constraints, n_in=2, l_in=[-np.inf, 3.0], u_in=[1.0, np.inf])


def linear_rows(matrix, n_eq, **bounds) -> NLPProblem:
    """Minimise |x|^2 subject to linear rows; the first n_eq rows are ``row @ x = rhs``."""
    matrix = np.asarray(matrix, dtype=float)
    rhs = bounds.pop("rhs", np.zeros(n_eq))

    def constraints(x):
        values = matrix @ x
        return values[:n_eq] - rhs, matrix[:n_eq], values[n_eq:], matrix[n_eq:]

    return NLPProblem(n=matrix.shape[1], objective=quadratic, constraints=constraints,
                      n_eq=n_eq, n_in=matrix.shape[0] - n_eq, **bounds)


def planning_problem(tau_max: float, n_joints: int = 3,
                     n_samples: int = 21) -> tuple[NLPProblem, np.ndarray]:
    """Minimum-energy rest-to-rest motion of decoupled pendulum-like joints.

    Torques ``tau = I qdd + G sin(q)`` at the samples are both the residual (energy
    ``integral tau^2``) and the limited quantity ``|tau| <= tau_max``.
    """
    duration = 2.0
    basis = BSplineBasis(duration)
    b0, _, b2 = basis.matrices(basis.sample_times(n_samples))
    k0, k2 = np.kron(b0, np.eye(n_joints)), np.kron(b2, np.eye(n_joints))
    weights = quadrature_weights(n_samples, duration, "simpson")
    sqrt_w = np.repeat(np.sqrt(2.0 * weights), n_joints)
    inertia = np.tile(np.linspace(2.0, 0.5, n_joints), n_samples)
    gravity = np.tile(np.linspace(10.0, 1.0, n_joints), n_samples)
    q_start, q_end = np.zeros(n_joints), np.linspace(1.0, -1.0, n_joints)
    a, b = basis.rest_to_rest_constraints(n_joints, q_start, q_end)

    def torque(x):
        q = k0 @ x
        return (inertia * (k2 @ x) + gravity * np.sin(q),
                inertia[:, None] * k2 + (gravity * np.cos(q))[:, None] * k0)

    def residual(x):
        tau, jacobian = torque(x)
        return sqrt_w * tau, sqrt_w[:, None] * jacobian

    def constraints(x):
        tau, jacobian = torque(x)
        return a @ x - b, a, tau, jacobian

    problem = NLPProblem(n=13 * n_joints, residual=residual, constraints=constraints,
                         n_eq=len(b), n_in=n_samples * n_joints, l_in=-tau_max,
                         u_in=tau_max, lb=-2.0, ub=2.0)
    return problem, basis.rest_to_rest_guess(q_start, q_end).reshape(-1)


# ------------------------------------------------------------------- known solutions


def test_equality_constrained_quadratic_is_solved_in_one_step():
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((8, 5)), rng.standard_normal(8)
    e, d = rng.standard_normal((2, 5)), rng.standard_normal(2)
    problem = NLPProblem(n=5, residual=lambda x: (a @ x - b, a),
                         constraints=lambda x: (e @ x - d, e, np.zeros(0), np.zeros((0, 5))),
                         n_eq=2)
    options = SQPOptions(hessian="gauss_newton", gauss_newton_regularization=0.0)
    result = solve_sqp(problem, np.zeros(5), options)
    kkt = np.block([[a.T @ a, e.T], [e, np.zeros((2, 2))]])
    expected = np.linalg.solve(kkt, np.concatenate([a.T @ b, d]))
    assert result.status == "optimal"
    assert result.iterations == 1
    np.testing.assert_allclose(result.x, expected[:5], atol=1e-7)
    np.testing.assert_allclose(result.multipliers.eq, expected[5:], atol=1e-6)


def test_bfgs_takes_one_step_when_the_initial_hessian_is_exact():
    center = np.array([3.0, -1.0, 2.0])
    problem = linear_rows([[1.0, 1.0, 1.0]], 1, rhs=np.array([1.0]))
    problem = NLPProblem(n=3, objective=lambda x: (0.5 * np.sum((x - center) ** 2), x - center),
                         constraints=problem.constraints, n_eq=1)
    result = solve_sqp(problem, np.zeros(3))
    assert result.status == "optimal" and result.iterations == 1
    np.testing.assert_allclose(result.x, center - (center.sum() - 1.0) / 3.0, atol=1e-7)


def test_hs071_matches_reference_and_slsqp():
    problem, x0 = hs071()
    result = solve_sqp(problem, x0)
    assert result.status == "optimal"
    assert result.f == pytest.approx(17.0140173, abs=1e-6)
    np.testing.assert_allclose(result.x, [1.0, 4.7429994, 3.8211503, 1.3794082], atol=1e-5)
    assert result.iterations <= 10
    # Ipopt's reference multipliers, in our sign convention.
    assert result.multipliers.eq[0] == pytest.approx(0.1614686, abs=1e-5)
    assert result.multipliers.ineq[0] == pytest.approx(-0.5522937, abs=1e-5)  # lower active
    assert result.multipliers.box[0] == pytest.approx(-1.0878712, abs=1e-5)  # x1 at lb
    baseline = solve_slsqp(problem, x0)
    assert baseline.status == "optimal"
    assert baseline.f == pytest.approx(result.f, abs=1e-6)
    np.testing.assert_allclose(baseline.multipliers.ineq, result.multipliers.ineq, atol=1e-4)
    np.testing.assert_allclose(baseline.multipliers.box, result.multipliers.box, atol=1e-4)


def test_hs035_multiplier_of_an_upper_bound_is_positive():
    problem, x0 = hs035()
    result = solve_sqp(problem, x0)
    assert result.status == "optimal"
    assert result.f == pytest.approx(1.0 / 9.0, abs=1e-7)
    np.testing.assert_allclose(result.x, [4 / 3, 7 / 9, 4 / 9], atol=1e-5)
    assert result.multipliers.ineq[0] == pytest.approx(2.0 / 9.0, abs=1e-5)
    np.testing.assert_allclose(result.multipliers.box, 0.0, atol=1e-6)


def test_rosenbrock_in_disk_agrees_with_slsqp():
    problem, x0 = rosenbrock_in_disk()
    result = solve_sqp(problem, x0)
    baseline = solve_slsqp(problem, x0)
    assert result.status == baseline.status == "optimal"
    np.testing.assert_allclose(result.x, baseline.x, atol=1e-5)
    assert result.x @ result.x == pytest.approx(1.0, abs=1e-6)
    assert result.multipliers.ineq[0] > 0


@pytest.mark.parametrize("hessian", ["gauss_newton", "bfgs"])
def test_bounded_nonlinear_least_squares(hessian):
    problem, x0 = exponential_fit()
    result = solve_sqp(problem, x0, SQPOptions(hessian=hessian))
    reference = least_squares(lambda x: problem.residual(x)[0], x0,
                              jac=lambda x: problem.residual(x)[1],
                              bounds=([-np.inf, -1.0], [np.inf, 0.0]), xtol=1e-14, ftol=1e-14)
    assert result.status == "optimal"
    np.testing.assert_allclose(result.x, reference.x, atol=1e-6)
    assert result.x[1] == pytest.approx(-1.0)
    assert result.multipliers.box[1] < 0  # lower bound active
    if hessian == "gauss_newton":
        assert result.iterations <= 5


def test_active_bounds_by_hand():
    # min (x - 2)^2 + (y + 1)^2 on [0, 1]^2: x* = (1, 0), z_box = -grad f = (2, -2).
    center = np.array([2.0, -1.0])
    problem = NLPProblem(n=2, objective=lambda x: quadratic(x - center), lb=[0, 0], ub=[1, 1])
    result = solve_sqp(problem, np.array([0.5, 0.5]))
    assert result.status == "optimal"
    np.testing.assert_allclose(result.x, [1.0, 0.0], atol=1e-8)
    np.testing.assert_allclose(result.multipliers.box, [2.0, -2.0], atol=1e-6)
    baseline = solve_slsqp(problem, np.array([0.5, 0.5]))
    np.testing.assert_allclose(baseline.multipliers.box, [2.0, -2.0], atol=1e-6)


def test_multipliers_signs_by_hand():
    # min x1 + x2 s.t. x1^2 + x2^2 = 2: x* = (-1, -1), (1, 1) + y (-2, -2) = 0, y = 1/2.
    def circle(x):
        return np.array([x @ x - 2.0]), 2 * x[None, :], np.zeros(0), np.zeros((0, 2))

    problem = NLPProblem(n=2, objective=lambda x: (float(x.sum()), np.ones(2)),
                         constraints=circle, n_eq=1)
    result = solve_sqp(problem, np.array([-0.5, -1.5]))
    np.testing.assert_allclose(result.x, [-1.0, -1.0], atol=1e-6)
    assert result.multipliers.eq[0] == pytest.approx(0.5, abs=1e-6)

    # min x1 - x2 + small curvature s.t. x1 >= 1, x2 <= 2: z = (-1, +1).
    def objective(x):
        return float(x[0] - x[1] + 1e-3 * x @ x), np.array([1.0, -1.0]) + 2e-3 * x

    problem = NLPProblem(n=2, objective=objective,
                         constraints=lambda x: (*NO_ROWS, x.copy(), np.eye(2)), n_in=2,
                         l_in=[1.0, -np.inf], u_in=[np.inf, 2.0])
    result = solve_sqp(problem, np.zeros(2))
    assert result.status == "optimal"
    np.testing.assert_allclose(result.x, [1.0, 2.0], atol=1e-7)
    np.testing.assert_allclose(result.multipliers.ineq, [-1.002, 0.996], atol=1e-6)


def test_second_order_correction_avoids_maratos_effect():
    # Nocedal & Wright, example 15.4: the full SQP step increases the l1/linf merit.
    def objective(x):
        return float(2 * (x @ x - 1) - x[0]), 4 * x - np.array([1.0, 0.0])

    def circle(x):
        return np.array([x @ x - 1.0]), 2 * x[None, :], np.zeros(0), np.zeros((0, 2))

    problem = NLPProblem(n=2, objective=objective, constraints=circle, n_eq=1)
    x0 = np.array([np.cos(0.05), np.sin(0.05)])
    result = solve_sqp(problem, x0)
    assert result.status == "optimal"
    np.testing.assert_allclose(result.x, [1.0, 0.0], atol=1e-6)
    assert result.iterations <= 4
    assert all(info.alpha == 1.0 for info in result.history[:-1])


def test_inconsistent_linearisation_of_a_feasible_problem_uses_elastic_mode():
    # At x0 the linearised circle needs p1 + p2 = 4.9, beyond the box: the QP is infeasible.
    def circle(x):
        return np.array([x @ x - 1.0]), 2 * x[None, :], np.zeros(0), np.zeros((0, 2))

    direction = np.array([1.0, 2.0])
    problem = NLPProblem(n=2, objective=lambda x: (-float(direction @ x), -direction),
                         constraints=circle, n_eq=1, lb=[-2, -2], ub=[2, 2])
    result = solve_sqp(problem, np.array([0.1, 0.1]))
    assert result.status == "optimal"
    np.testing.assert_allclose(result.x, direction / np.sqrt(5.0), atol=1e-6)
    assert result.history[0].elastic


@pytest.mark.parametrize("hessian", ["gauss_newton", "bfgs"])
def test_planning_problem_with_active_torque_limits_matches_slsqp(hessian):
    problem, x0 = planning_problem(tau_max=4.0)
    result = solve_sqp(problem, x0, SQPOptions(hessian=hessian))
    baseline = solve_slsqp(problem, x0)
    assert result.status == baseline.status == "optimal"
    assert result.f == pytest.approx(baseline.f, rel=1e-6)
    assert np.sum(np.abs(result.multipliers.ineq) > 1e-6) > 0  # some limits are active


def test_planning_problem_with_too_small_torque_limits_is_infeasible():
    # Holding joint 1 at q = 1 rad needs 10 sin(1) = 8.4 N m more than the 3 N m limit
    # can give with the deceleration the boundary conditions allow.
    problem, x0 = planning_problem(tau_max=3.0)
    result = solve_sqp(problem, x0, SQPOptions(hessian="gauss_newton"))
    assert result.status == "infeasible"


# ----------------------------------------------------------------------- failure modes


def test_disk_and_half_plane_is_infeasible():
    result = solve_sqp(disk_and_half_plane(), np.zeros(2))
    assert result.status == "infeasible"
    # The largest violation max(x^2 + y^2 - 1, 3 - x - y) is smallest, 1, at (1, 1).
    np.testing.assert_allclose(result.x, [1.0, 1.0], atol=1e-3)
    assert result.max_violation == pytest.approx(1.0, abs=1e-3)
    assert solve_slsqp(disk_and_half_plane(), np.zeros(2)).status != "optimal"


def test_inconsistent_linear_equalities_are_infeasible():
    problem = linear_rows([[1.0, 1.0], [1.0, 1.0]], 2, rhs=np.array([1.0, 3.0]))
    result = solve_sqp(problem, np.array([0.3, -0.2]))
    assert result.status == "infeasible"
    assert result.max_violation == pytest.approx(1.0, abs=1e-6)


def test_constraint_conflicting_with_bounds_is_infeasible():
    problem = linear_rows([[1.0, 0.0]], 0, l_in=[2.0], lb=[0, 0], ub=[1, 1])
    result = solve_sqp(problem, np.array([0.5, 0.5]))
    assert result.status == "infeasible"
    assert result.x[0] == pytest.approx(1.0, abs=1e-5)


def test_iteration_limit():
    problem, x0 = hs071()
    result = solve_sqp(problem, x0, SQPOptions(max_iter=2))
    assert result.status == "iteration_limit"
    assert result.iterations == 2
    assert [info.iteration for info in result.history] == [0, 1, 2]
    assert solve_slsqp(problem, x0, SQPOptions(max_iter=2)).status == "iteration_limit"


# --------------------------------------------------------------------------- interface


def test_callback_verbose_and_history(capsys):
    problem, x0 = hs035()
    seen: list[IterationInfo] = []
    result = solve_sqp(problem, x0, SQPOptions(verbose=True, callback=seen.append))
    assert tuple(seen) == result.history
    assert [info.iteration for info in seen] == list(range(result.iterations + 1))
    assert seen[-1].kkt == pytest.approx(result.kkt_residual)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == IterationInfo.header()
    assert len(lines) == len(seen) + 1
    assert result.wall_time > 0 and result.n_evaluations >= result.iterations + 1


def test_solver_is_deterministic():
    problem, x0 = hs071()
    first, second = solve_sqp(problem, x0), solve_sqp(problem, x0)
    np.testing.assert_array_equal(first.x, second.x)
    assert [h.f for h in first.history] == [h.f for h in second.history]


def test_x0_is_clipped_into_the_bounds():
    problem = NLPProblem(n=2, objective=quadratic, lb=[1.0, -5.0], ub=[3.0, 5.0])
    result = solve_sqp(problem, np.array([10.0, 10.0]))
    np.testing.assert_allclose(result.x, [1.0, 0.0], atol=1e-8)


def test_inconsistent_sizes_raise_value_error():
    problem, _ = hs071()
    with pytest.raises(ValueError, match=r"x0 must have shape \(4,\)"):
        solve_sqp(problem, np.zeros(3))

    def bad_constraints(x):
        return np.zeros(2), np.zeros((2, 2)), np.zeros(0), np.zeros((0, 2))

    problem = NLPProblem(n=2, objective=quadratic, constraints=bad_constraints, n_eq=1)
    with pytest.raises(ValueError, match=r"c_eq must have shape \(1,\), got \(2,\)"):
        solve_sqp(problem, np.zeros(2))
    with pytest.raises(ValueError, match=r"lb must have shape \(2,\)"):
        NLPProblem(n=2, objective=quadratic, lb=np.zeros(3))
    with pytest.raises(ValueError, match="lb must be <= ub"):
        NLPProblem(n=2, objective=quadratic, lb=[1, 1], ub=[0, 0])
    with pytest.raises(ValueError, match="objective and residual"):
        NLPProblem(n=2)
    with pytest.raises(ValueError, match=r"needs problem\.residual"):
        solve_sqp(NLPProblem(n=2, objective=quadratic), np.zeros(2),
                  SQPOptions(hessian="gauss_newton"))


def large_residual_problem() -> NLPProblem:
    """r(x) = A x + b |x|^2 - c with x0 + x1 + x2 = 1 and its exact residual curvature
    ``sum r_i grad^2 r_i = 2 (r . b) I`` (what Gauss-Newton leaves out) as second_order."""
    rng = np.random.default_rng(3)
    a, b, c = rng.normal(size=(4, 3)), 0.3 * rng.normal(size=4), 3.0 + rng.normal(size=4)

    def residual(x):
        return a @ x + b * (x @ x) - c, a + 2.0 * np.outer(b, x)

    def constraints(x):
        return np.array([x.sum() - 1.0]), np.ones((1, 3)), np.zeros(0), np.zeros((0, 3))

    return NLPProblem(n=3, residual=residual, constraints=constraints, n_eq=1,
                      second_order=lambda x, y, z: 2.0 * float(residual(x)[0] @ b) * np.eye(3))


def test_exact_second_order_fixes_gauss_newton_on_large_residuals():
    """Large residuals at the optimum: with the exact reduced Hessian the SQP converges
    quadratically (each of the last steps at most the square of the one before; measured
    0.34, 1.1e-2, 6.1e-6), to the optimum Gauss-Newton also reaches, more slowly
    (20 iterations measured, against 4)."""
    options = SQPOptions(hessian="gauss_newton", tolerance=1e-9)
    exact = large_residual_problem()
    plain = dataclasses.replace(exact, second_order=None)
    slow, fast = solve_sqp(plain, np.zeros(3), options), solve_sqp(exact, np.zeros(3), options)
    assert slow.status == fast.status == "optimal"
    assert "N" in "".join(info.hessian for info in fast.history)
    steps = [info.step_norm for info in fast.history if info.step_norm > 0]
    assert len(steps) >= 3
    for before, after in itertools.pairwise(steps[-3:]):
        assert after <= before**2, steps
    reference = solve_slsqp(exact, np.zeros(3), SQPOptions(tolerance=1e-10))
    np.testing.assert_allclose(fast.x, reference.x, atol=1e-6)
    np.testing.assert_allclose(slow.x, fast.x, atol=1e-8)  # measured 2.7e-10


def test_reduced_newton_hessian_is_floored_relative_to_gauss_newton():
    """On the active constraints' null space Z, B has the exact Hessian's generalised
    eigenvalues against Gauss-Newton's, raised to ``newton_floor``; elsewhere it is G."""
    from scipy.linalg import eigh, null_space

    from fictload.solvers import problem as problems
    from fictload.solvers import sqp

    rng = np.random.default_rng(7)
    a = rng.normal(size=(6, 4))
    curvature = rng.normal(size=(4, 4))
    curvature = 10.0 * (curvature + curvature.T)  # indefinite, larger than Gauss-Newton

    def residual(x):
        return a @ x, a

    def constraints(x):
        return np.array([x.sum() - 1.0]), np.ones((1, 4)), np.zeros(0), np.zeros((0, 4))

    problem = NLPProblem(n=4, residual=residual, constraints=constraints, n_eq=1,
                         second_order=lambda x, y, z: curvature)
    solver = sqp._SQPSolver(problem, SQPOptions(hessian="gauss_newton", newton_floor=0.1))
    ev = problems.evaluate(problem, np.full(4, 0.25))
    gauss_newton = solver._gauss_newton(ev)
    mult = problems.Multipliers(np.zeros(1), np.zeros(0), np.zeros(4))
    B = solver._newton_hessian(ev, mult, np.zeros(0, dtype=int), gauss_newton, gauss_newton)

    Z = null_space(np.ones((1, 4)))
    exact = eigh(Z.T @ (gauss_newton + curvature) @ Z, Z.T @ gauss_newton @ Z, eigvals_only=True)
    assert exact.min() < 0.1 < exact.max()  # both floored and exact directions
    floored = eigh(Z.T @ B @ Z, Z.T @ gauss_newton @ Z, eigvals_only=True)
    np.testing.assert_allclose(floored, np.maximum(exact, 0.1), rtol=1e-10, atol=1e-12)
    Q = np.eye(4) - Z @ Z.T
    np.testing.assert_allclose(Q @ B @ Q, Q @ gauss_newton @ Q, atol=1e-12)
    np.testing.assert_allclose(B, B.T, atol=1e-14)


def test_elastic_steps_never_use_the_newton_hessian():
    """While infeasible (elastic mode) the active rows of an inconsistent linearisation
    give no reduced Hessian: on the 3R task with a constraint-load bound, from the
    `relative` seed, such an elastic QP once took ProxSuite 37,864 iterations."""
    from helpers import TASKS

    from fictload.planning.guess import seed_guess
    from fictload.planning.nlp import solve_transcription
    from fictload.planning.planner import effort_limits
    from fictload.planning.task import load_task, task_models
    from fictload.planning.transcription import Transcription

    task = load_task(TASKS / "planar3r_pull_1N_fict_limit.yaml")
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    transcription = Transcription(task, robot, effort)
    x0 = seed_guess("relative", task, robot, effort, transcription)
    transcription.cost_scale = 1.0 / transcription.objective(x0)[0]
    result, _ = solve_transcription(transcription, x0, "sqp",
                                    dataclasses.replace(task.solver, max_iter=10))
    assert any(info.elastic for info in result.history)
    assert not any(info.elastic and info.hessian == "N" for info in result.history)
    assert max(info.qp_iterations for info in result.history) < 2000
