"""IPOPT (through CasADi) on NLPProblem: the benchmark peer and the ``ipopt`` solver."""

from __future__ import annotations

import numpy as np
import pytest
from test_sqp import hs035, hs071, large_residual_problem

from fictload.solvers.ipopt import solve_ipopt
from fictload.solvers.problem import SQPOptions
from fictload.solvers.sqp import solve_sqp

pytest.importorskip("casadi")


def test_hs071_reference_value_and_our_kkt_test():
    problem, x0 = hs071()
    result = solve_ipopt(problem, x0, SQPOptions(tolerance=1e-8))
    assert result.status == "optimal"
    assert result.f == pytest.approx(17.0140173, rel=1e-7)
    # IPOPT's multipliers in this package's sign convention pass its own KKT test.
    assert result.kkt_residual <= 1e-8 and result.max_violation <= 1e-6


def test_hs035_upper_bound_multiplier_is_positive_like_ours():
    problem, x0 = hs035()
    ipopt = solve_ipopt(problem, x0, SQPOptions(tolerance=1e-8))
    ours = solve_sqp(problem, x0, SQPOptions(tolerance=1e-8))
    assert ipopt.status == ours.status == "optimal"
    np.testing.assert_allclose(ipopt.multipliers.ineq, [2.0 / 9.0], rtol=1e-5)
    np.testing.assert_allclose(ipopt.multipliers.ineq, ours.multipliers.ineq, rtol=1e-5)
    np.testing.assert_allclose(ipopt.x, ours.x, atol=1e-6)


def test_ipopt_success_short_of_our_kkt_test_is_not_called_optimal():
    # IPOPT's own (scaled) test stops at interior box multipliers ~1e-11 and a violation
    # of 3e-8: our KKT residual 7e-9 misses a 1e-9 tolerance, so this is no 'optimal'.
    problem, x0 = hs035()
    result = solve_ipopt(problem, x0, SQPOptions(tolerance=1e-9))
    assert result.status != "optimal"
    assert result.kkt_residual > 1e-9 or result.max_violation > 1e-9
    assert "miss the tolerances" in result.message


@pytest.mark.parametrize("hessian", ["gauss_newton", "bfgs"])
def test_exact_and_limited_memory_hessians_reach_the_sqp_optimum(hessian):
    problem = large_residual_problem()
    options = SQPOptions(hessian=hessian, tolerance=1e-9)
    ipopt = solve_ipopt(problem, np.zeros(3), options)
    ours = solve_sqp(problem, np.zeros(3), SQPOptions(hessian="gauss_newton", tolerance=1e-9))
    assert ipopt.status == ours.status == "optimal"
    np.testing.assert_allclose(ipopt.x, ours.x, atol=1e-6)
    if hessian == "gauss_newton":  # exact Hessian: Newton's few iterations
        assert ipopt.iterations <= 15


def test_iteration_cap_is_reported():
    problem, x0 = hs071()
    result = solve_ipopt(problem, x0, SQPOptions(max_iter=2))
    assert result.status == "iteration_limit" and result.iterations == 2


def test_progress_callback_sees_every_iteration():
    problem, x0 = hs071()
    seen = []
    result = solve_ipopt(problem, x0, SQPOptions(callback=seen.append))
    assert len(seen) == result.iterations + 1  # IPOPT reports the starting point too
    assert seen[-1].f == pytest.approx(result.f, rel=1e-8)
