"""Tests of the exact shortcuts of fictload.solvers.qp.DenseQP: tied variables eliminated
(rest-to-rest rows) and the previous active set tried first."""

from __future__ import annotations

import numpy as np
import pytest

from fictload.solvers.qp import DenseQP, Ties


def tied_qp(rng: np.random.Generator, n: int, n_in: int):
    """A strictly convex QP whose equality rows tie variable pairs (as rest-to-rest does:
    x_1 = x_0 + b, x_{n-1} = x_{n-2} + b'), with bounds active on some tied variables."""
    m = rng.standard_normal((n, n))
    hessian = m @ m.T + 0.1 * np.eye(n)
    g = rng.standard_normal(n) * 5.0
    pairs = [(0, 1), (n - 2, n - 1), (2, 3), (3, 4)]  # 2-3-4: a chain of ties
    a = np.zeros((len(pairs), n))
    for k, (i, j) in enumerate(pairs):
        a[k, i], a[k, j] = -2.0, 2.0  # scaled rows: 2 (x_j - x_i) = b
    b = rng.uniform(-0.05, 0.05, len(pairs))
    c = rng.standard_normal((n_in, n))
    width = rng.uniform(0.05, 2.0, n_in)
    lower, upper = -width, width + 0.1
    lower[rng.random(n_in) < 0.3] = -np.inf
    lb, ub = -0.3 * np.ones(n), 0.3 * np.ones(n)
    ub[1] = 0.2  # tied to x_0 with a different bound: the tighter one binds
    return hessian, g, a, b, c, lower, upper, lb, ub


def test_ties_of_a_matrix():
    """Pairs and chains are ties; a cycle (an implied row) or a general row is not."""
    a = np.array([[-1.0, 1.0, 0.0, 0.0], [0.0, -3.0, 3.0, 0.0]])
    ties = Ties.of(a)
    assert ties is not None and ties.count == 2
    assert ties.group[0] == ties.group[1] == ties.group[2] != ties.group[3]
    np.testing.assert_allclose(a @ ties.offsets(np.array([0.5, 0.3])), [0.5, 0.3])
    assert Ties.of(np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [1.0, 0.0, -1.0]])) is None
    assert Ties.of(np.array([[1.0, 1.0, 0.0]])) is None
    assert Ties.of(np.array([[1.0, -1.0, 1.0]])) is None


@pytest.mark.parametrize("seed", range(6))
def test_eliminated_ties_give_the_full_qp_solution(seed):
    """Same x and multipliers (KKT of the original QP) with and without elimination, over
    a sequence of nearby QPs on one object (warm starts, active-set guesses)."""
    rng = np.random.default_rng(seed)
    base = tied_qp(rng, 14, 60)
    reduced = DenseQP(14, 4, 60, tol=1e-10)
    plain = DenseQP(14, 4, 60, tol=1e-10)
    plain.ELIMINATE = False
    for step in range(5):
        hessian, g, a, b, c, lower, upper, lb, ub = base
        data = (hessian, g + step * rng.standard_normal(14), a, b, c, lower, upper, lb, ub)
        got, want = reduced.solve(*data), plain.solve(*data)
        assert got.solved and want.solved
        np.testing.assert_allclose(a @ got.x, b, atol=1e-12)
        stationarity = hessian @ got.x + data[1] + a.T @ got.y + c.T @ got.z_in + got.z_box
        np.testing.assert_allclose(stationarity, 0.0, atol=1e-7)
        np.testing.assert_allclose(got.x, want.x, atol=1e-7)
        # Multipliers sit on the bounds that hold: z > 0 only at upper, z < 0 at lower.
        assert np.all(np.abs(got.z_box[got.z_box > 0] * (ub - got.x)[got.z_box > 0]) < 1e-7)
        assert np.all(np.abs(got.z_box[got.z_box < 0] * (got.x - lb)[got.z_box < 0]) < 1e-7)
        np.testing.assert_allclose(got.z_in, want.z_in, atol=1e-6)
    # The point of it: the reduced QP has 4 variables and 4 rows fewer.
    assert reduced._reduced is not None and reduced._reduced.n == 10


def test_active_set_guess_is_the_solution_when_it_holds():
    """Re-solving a QP with shifted constants but the same active set: the guess from the
    last active set is exact, and ProxSuite confirms it without iterating."""
    rng = np.random.default_rng(3)
    hessian, g, _, _, c, lower, upper, lb, ub = tied_qp(rng, 14, 60)
    qp = DenseQP(14, 0, 60, tol=1e-10)
    empty = (np.zeros((0, 14)), np.zeros(0))
    first = qp.solve(hessian, g, *empty, c, lower, upper, lb, ub)
    again = qp.solve(hessian, g * (1 + 1e-6), *empty, c, lower, upper, lb, ub)
    assert first.solved and again.solved
    fresh = DenseQP(14, 0, 60, tol=1e-10).solve(hessian, g * (1 + 1e-6), *empty, c, lower,
                                                upper, lb, ub)
    np.testing.assert_allclose(again.x, fresh.x, atol=1e-8)
    # The guess saves the work a cold solve of the same QP does (0 against 19 iterations,
    # measured; the exact count is ProxSuite's business).
    assert fresh.iterations > 0 and again.iterations < fresh.iterations
