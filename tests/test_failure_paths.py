"""The solvers' failure paths, on small problems built to fail.

Each test builds the failure on purpose (a capped QP solver, an inconsistent linearisation,
an objective undefined off the start, a NaN start) and checks the status and the reason
the solver reports; a verdict that is wrong today is an ``xfail(strict=True)`` naming it.
Everything goes through the public entry points (``solve_sqp``, ``solve_slsqp``,
``DenseQP.solve``), so that the tests hold across a restructuring of the solvers.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import OptimizeResult

from fictload import SQPOptions, solve_slsqp, solve_sqp
from fictload.exceptions import SolverError
from fictload.solvers import slsqp as slsqp_module
from fictload.solvers.problem import NLPProblem
from fictload.solvers.qp import DenseQP

X0 = np.array([1.0, 0.5])


def bowl(x: np.ndarray) -> tuple[float, np.ndarray]:
    """|x|^2 and its gradient: minimum 0 at the origin."""
    return float(x @ x), 2.0 * x


def equalities(value, jacobian):
    """Constraint callback with fixed equality rows ``c(x) = value(x)``, ``J = jacobian``."""
    def constraints(x):
        return value(x), np.asarray(jacobian, dtype=float), np.zeros(0), np.zeros((0, 2))
    return constraints


def test_unsolvable_qp_subproblem_is_an_error_not_a_verdict():
    """Every QP capped at one ProxSuite iteration from an infeasible start: no step exists,
    and the SQP says so instead of guessing."""
    problem = NLPProblem(n=2, objective=bowl, n_eq=2, constraints=equalities(
        lambda x: np.array([x[0] - 3.0, x[0] + x[1]]), [[1.0, 0.0], [1.0, 1.0]]))
    result = solve_sqp(problem, np.zeros(2), SQPOptions(qp_max_iter=1, qp_max_inner_iter=1))
    assert result.status == "error"
    assert result.message == "QP subproblem could not be solved"
    assert result.max_violation == pytest.approx(3.0)


def test_vanishing_step_at_an_infeasible_point_is_an_error():
    """An inconsistent linearisation: c(x) = x_0 - 1e-3 reported with a Jacobian of 1e12,
    so the QP's step (1e-15) vanishes while the point stays 1e-3 off the constraint."""
    problem = NLPProblem(n=2, objective=bowl, n_eq=1, constraints=equalities(
        lambda x: np.array([x[0] - 1e-3]), [[1e12, 0.0]]))
    result = solve_sqp(problem, np.zeros(2))
    assert result.status == "error"
    assert result.message == "step below tolerance at an infeasible point"
    assert result.max_violation == pytest.approx(1e-3)
    np.testing.assert_array_equal(result.x, np.zeros(2))


def test_failed_line_search_is_an_error_naming_the_kkt_residual():
    """An objective defined at the start only (NaN anywhere else): every trial point of
    the line search is rejected."""
    def start_only(x):
        f, grad = bowl(x)
        return (f if np.array_equal(x, X0) else float("nan")), grad

    result = solve_sqp(NLPProblem(n=2, objective=start_only), X0.copy())
    assert result.status == "error"
    assert result.message == "line search failed (kkt residual 1.0e+00)"
    np.testing.assert_array_equal(result.x, X0)


@pytest.mark.parametrize("x0", [np.array([np.nan, 0.0]), np.array([0.0, np.inf])])
def test_non_finite_start_is_refused(x0):
    with pytest.raises(ValueError, match="not finite at x0"):
        solve_sqp(NLPProblem(n=2, objective=bowl), x0)


def test_a_stalled_step_at_a_feasible_point_is_not_called_optimal_without_kkt():
    wrong_sign = NLPProblem(n=2, objective=lambda x: (float(x @ x), -2.0 * x))
    result = solve_sqp(wrong_sign, X0.copy())
    assert result.status != "optimal" or result.kkt_residual <= 1e-6, result.message
    assert result.status == "error" and "not a KKT point" in result.message


# ------------------------------------------------------------------ SLSQP's verdicts


def _scipy_returns(monkeypatch, status: int, x: np.ndarray, message: str) -> None:
    """SciPy's SLSQP ending with ``status`` at ``x`` (its exits 8 and 0 cannot be provoked
    at will on small problems)."""
    def minimize(fun, x0, jac, **_):
        fun(x), jac(x)
        return OptimizeResult(x=np.array(x, dtype=float), status=status, nit=3,
                              message=message, multipliers=np.zeros(0), success=status == 0)
    monkeypatch.setattr(slsqp_module, "minimize", minimize)


def test_slsqp_line_search_failure_at_the_optimum_is_rescued(monkeypatch):
    """SciPy's exit 8 at a point that passes our KKT test: optimal (the rescue)."""
    _scipy_returns(monkeypatch, 8, np.zeros(2), "Positive directional derivative for linesearch")
    result = solve_slsqp(NLPProblem(n=2, objective=bowl), X0.copy())
    assert result.status == "optimal" and result.kkt_residual == 0.0


def test_slsqp_line_search_failure_away_from_the_optimum_is_an_error(monkeypatch):
    _scipy_returns(monkeypatch, 8, X0, "Positive directional derivative for linesearch")
    result = solve_slsqp(NLPProblem(n=2, objective=bowl), X0.copy())
    assert result.status == "error" and result.kkt_residual > 1e-6
    assert "directional derivative" in result.message


def test_slsqp_success_on_an_infeasible_point_is_an_error(monkeypatch):
    problem = NLPProblem(n=2, objective=bowl, n_eq=1, constraints=equalities(
        lambda x: np.array([x[0] - 1.0]), [[1.0, 0.0]]))
    _scipy_returns(monkeypatch, 0, np.zeros(2), "Optimization terminated successfully")
    assert solve_slsqp(problem, np.zeros(2)).status == "error"


def test_slsqp_success_short_of_the_kkt_test_is_not_called_optimal():
    """|x|_1 (a kink at the optimum): SciPy's exit 0 with a KKT residual of 1.0."""
    kinked = NLPProblem(n=2, objective=lambda x: (float(np.abs(x).sum()), np.sign(x)))
    result = solve_slsqp(kinked, X0.copy())
    assert result.status != "optimal" or result.kkt_residual <= 1e-6, result.kkt_residual


# ------------------------------------------------------------------ ProxSuite


class _Breakdown:
    """A real ProxSuite QP whose solution comes back NaN while it reports success (the
    breakdown the guard in :mod:`fictload.solvers.qp` is there for)."""

    def __init__(self, qp):
        self._qp = qp

    def __getattr__(self, name):
        return getattr(self._qp, name)

    @property
    def results(self):
        real = self._qp.results

        class Results:
            info = real.info
            x = np.full(len(real.x), np.nan)
            y, z = real.y, real.z
        return Results()


def test_proxsuite_success_with_a_non_finite_solution_raises(monkeypatch):
    qp = DenseQP(2, 0, 1, tol=1e-10)
    make = qp._new_qp
    monkeypatch.setattr(qp, "_new_qp", lambda rows: _Breakdown(make(rows)))
    with pytest.raises(SolverError, match=r"non-finite solution .*breakdown of the QP solver"):
        qp.solve(np.eye(2), np.zeros(2), np.zeros((0, 2)), np.zeros(0),
                 np.array([[1.0, 1.0]]), np.array([-1.0]), np.array([1.0]),
                 -5 * np.ones(2), 5 * np.ones(2))


def _rows(c_eq, J_eq, c_in, J_in):
    """A constraint callback returning fixed arrays (of whatever shape)."""
    return lambda x: (np.asarray(c_eq, float), np.asarray(J_eq, float),
                      np.asarray(c_in, float), np.asarray(J_in, float))


WRONG_SHAPES = {
    "objective gradient": NLPProblem(n=2, objective=lambda x: (float(x @ x), np.zeros(3))),
    "residual Jacobian": NLPProblem(n=2, residual=lambda x: (x, np.zeros((2, 3)))),
    "c_eq": NLPProblem(n=2, objective=bowl, n_eq=1, n_in=1,
                       constraints=_rows(np.zeros(2), np.zeros((1, 2)), [0.0], [[0.0, 0.0]])),
    "J_eq": NLPProblem(n=2, objective=bowl, n_eq=1, n_in=1,
                       constraints=_rows([0.0], np.zeros((2, 2)), [0.0], [[0.0, 0.0]])),
    "c_in": NLPProblem(n=2, objective=bowl, n_eq=1, n_in=1,
                       constraints=_rows([0.0], [[0.0, 0.0]], np.zeros(2), [[0.0, 0.0]])),
    "J_in": NLPProblem(n=2, objective=bowl, n_eq=1, n_in=1,
                       constraints=_rows([0.0], [[0.0, 0.0]], [0.0], np.zeros((1, 3)))),
}


@pytest.mark.parametrize("name", list(WRONG_SHAPES))
def test_callbacks_of_the_wrong_shape_are_named(name):
    """A callback returning the wrong shape is refused naming the array and its shape."""
    with pytest.raises(ValueError, match=rf"^{name} must have shape \("):
        solve_sqp(WRONG_SHAPES[name], X0.copy())


def test_slsqp_progress_records_have_no_sqp_only_fields():
    """SLSQP's progress records: the fields SciPy does not report are NaN, and every record
    formats as a progress line."""
    from test_sqp import hs071

    problem, x0 = hs071()
    seen = []
    solve_slsqp(problem, x0, SQPOptions(callback=seen.append))
    assert seen and all(np.isnan(info.penalty) for info in seen)
    assert all(isinstance(info.format(), str) for info in seen)


def test_a_tied_group_at_its_lower_bound_puts_the_multiplier_on_its_tightest_member():
    """x0 = x1 (an equality row that only ties them), pulled below both lower bounds
    (-1 and -0.5): the group stops at -0.5, and only x1's bound carries a multiplier."""
    qp = DenseQP(2, 1, 0, tol=1e-10)
    sol = qp.solve(np.eye(2), np.array([4.0, 4.0]), np.array([[1.0, -1.0]]), np.zeros(1),
                   np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.array([-1.0, -0.5]),
                   np.array([5.0, 5.0]))
    assert sol.solved
    np.testing.assert_allclose(sol.x, [-0.5, -0.5], atol=1e-9)
    assert sol.z_box[0] == 0.0 and sol.z_box[1] < 0.0
    # Stationarity with the multipliers as returned: H x + g + A'y + z_box = 0.
    np.testing.assert_allclose(sol.x + 4.0 + np.array([1.0, -1.0]) * sol.y[0] + sol.z_box,
                               0.0, atol=1e-8)
