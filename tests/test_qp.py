"""Tests of fictload.solvers.qp: ProxSuite's conventions, exactness of constraint generation."""

from __future__ import annotations

import numpy as np
import pytest

from fictload.solvers.qp import DenseQP


def test_proxsuite_multiplier_conventions():
    """H x + g + A'y + C'z_in + z_box = 0; z > 0 at upper, z < 0 at lower bounds."""
    qp = DenseQP(3, 1, 1, tol=1e-10)
    # min 0.5|x|^2 + g'x, x1 + x2 + x3 = 1, -10 <= x1 - x2 <= 0.5, -1 <= x <= 1.
    hessian, g = np.eye(3), np.array([-3.0, 3.0, 0.0])
    a, c = np.array([[1.0, 1.0, 1.0]]), np.array([[1.0, -1.0, 0.0]])
    sol = qp.solve(hessian, g, a, np.array([1.0]), c, np.array([-10.0]), np.array([0.5]),
                   -np.ones(3), np.ones(3))
    assert sol.solved
    np.testing.assert_allclose(hessian @ sol.x + g + a.T @ sol.y + c.T @ sol.z_in + sol.z_box,
                               0.0, atol=1e-8)
    assert sol.z_in[0] > 0  # the upper bound 0.5 is active
    # Bounds only: the unconstrained minimiser (2, -2) is clipped to (1, -1).
    box = DenseQP(2, 0, 0, tol=1e-10)
    args = (np.eye(2), np.array([-2.0, 2.0]), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)),
            np.zeros(0), np.zeros(0), -np.ones(2), np.ones(2))
    sol = box.solve(*args)
    np.testing.assert_allclose(sol.z_box, [1.0, -1.0], atol=1e-6)
    # A repeated solve on the same object (warm, screened) gives the same answer.
    again = box.solve(*args)
    np.testing.assert_allclose(again.z_box, sol.z_box, atol=1e-8)


def random_qp(rng: np.random.Generator, n: int, n_eq: int, n_in: int):
    """A feasible strictly convex QP with many rows, a few of them near active."""
    m = rng.standard_normal((n, n))
    hessian = m @ m.T + 0.1 * np.eye(n)
    g = rng.standard_normal(n) * 5.0
    a = rng.standard_normal((n_eq, n))
    b = a @ rng.uniform(-0.1, 0.1, n)
    c = rng.standard_normal((n_in, n))
    centre = c @ rng.uniform(-0.1, 0.1, n)
    width = rng.uniform(5.0, 50.0, n_in)
    width[:10] = rng.uniform(0.01, 0.2, 10)
    lower, upper = centre - width, centre + width
    lower[rng.random(n_in) < 0.2] = -np.inf  # one-sided rows
    return hessian, g, a, b, c, lower, upper, -np.ones(n), np.ones(n)


@pytest.mark.parametrize("seed", range(6))
def test_screened_solves_match_full_solves(seed):
    """A sequence of nearby QPs: the working-set solver gives the full QP's solution."""
    rng = np.random.default_rng(seed)
    base = random_qp(rng, 12, 2, 150)
    screened = DenseQP(12, 2, 150, tol=1e-10)
    full = DenseQP(12, 2, 150, tol=1e-10, screening=False)
    worked = []
    for step in range(6):
        # Perturb g and the row bounds as successive SQP iterations do.
        hessian, g, a, b, c, lower, upper, lb, ub = base
        # Shifting by C d keeps the rows consistent (the feasible point moves by d).
        shift = c @ rng.uniform(-0.05, 0.05, 12) * step
        data = (hessian, g + step * rng.standard_normal(12), a, b, c, lower + shift,
                upper + shift, lb, ub)
        got, want = screened.solve(*data), full.solve(*data)
        assert got.solved and want.solved
        np.testing.assert_allclose(got.x, want.x, atol=1e-7)
        np.testing.assert_allclose(got.z_in, want.z_in, atol=1e-6)
        np.testing.assert_allclose(got.z_box, want.z_box, atol=1e-6)
        worked.append(got.rows)
    # The point of it: after the first (full) solve, far fewer rows reach ProxSuite.
    assert worked[0] == 150 + 12 - np.sum(np.isinf(base[5]) & np.isinf(base[6]))
    assert max(worked[1:]) < worked[0]


def test_infeasible_working_set_is_reported_not_solved():
    """x1 >= 1 and x1 <= -1 cannot both hold: the result says so (also when warm)."""
    qp = DenseQP(2, 0, 2, tol=1e-10)
    c = np.array([[1.0, 0.0], [1.0, 0.0]])
    feasible = qp.solve(np.eye(2), np.zeros(2), np.zeros((0, 2)), np.zeros(0), c,
                        np.array([0.5, -np.inf]), np.array([np.inf, 2.0]), -5 * np.ones(2),
                        5 * np.ones(2))
    assert feasible.solved
    infeasible = qp.solve(np.eye(2), np.zeros(2), np.zeros((0, 2)), np.zeros(0), c,
                          np.array([1.0, -np.inf]), np.array([np.inf, -1.0]),
                          -5 * np.ones(2), 5 * np.ones(2))
    assert not infeasible.solved


@pytest.mark.xfail(strict=True, reason="ProxSuite does not certify this primal infeasibility: "
                   "it stops at PROXQP_MAX_ITER_REACHED after 200 iterations (measured)")
def test_contradictory_rows_are_certified_primal_infeasible():
    qp = DenseQP(2, 0, 2, tol=1e-10)
    c = np.array([[1.0, 0.0], [1.0, 0.0]])
    infeasible = qp.solve(np.eye(2), np.zeros(2), np.zeros((0, 2)), np.zeros(0), c,
                          np.array([1.0, -np.inf]), np.array([np.inf, -1.0]),
                          -5 * np.ones(2), 5 * np.ones(2))
    assert "PRIMAL_INFEASIBLE" in infeasible.status


def test_repeatable_to_the_last_bit():
    """The same QP from fresh copies in fresh objects: identical bits (the AVX builds of
    ProxSuite were not; fictload.solvers.qp loads the portable one)."""
    rng = np.random.default_rng(7)
    data = random_qp(rng, 39, 6, 205)
    answers = set()
    for _ in range(6):
        copies = [np.array(item, copy=True) for item in data]
        sol = DenseQP(39, 6, 205, tol=1e-10, screening=False).solve(*copies)
        assert sol.solved
        answers.add(sol.x.tobytes())
    assert len(answers) == 1
