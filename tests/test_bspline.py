"""Tests of fictload.planning.bspline.

Basis values against an independent recursion and SciPy, derivatives against finite
differences, B-spline properties, the helpers and quadrature.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.interpolate import BSpline

from fictload.planning.bspline import (
    BSplineBasis,
    flatten_control_points,
    quadrature_weights,
    unflatten_control_points,
)

DURATION = 2.5


@pytest.fixture
def basis() -> BSplineBasis:
    return BSplineBasis(DURATION)


def cox_de_boor(knots: np.ndarray, degree: int, i: int, t: float) -> float:
    """N_{i,p}(t) by the paper's recursion (eq. 9), right-continuous except at the end."""
    if degree == 0:
        if knots[i] <= t < knots[i + 1]:
            return 1.0
        # Closed last non-empty span, so that the curve is defined at t = T.
        last = np.flatnonzero(knots < knots[-1])[-1]
        return 1.0 if (i == last and t == knots[-1]) else 0.0
    value = 0.0
    if knots[i + degree] > knots[i]:
        value += ((t - knots[i]) / (knots[i + degree] - knots[i])
                  * cox_de_boor(knots, degree - 1, i, t))
    if knots[i + degree + 1] > knots[i + 1]:
        value += ((knots[i + degree + 1] - t) / (knots[i + degree + 1] - knots[i + 1])
                  * cox_de_boor(knots, degree - 1, i + 1, t))
    return value


def test_knots_match_the_paper(basis):
    knots = basis.knots
    assert knots.shape == (17,)
    np.testing.assert_allclose(np.unique(knots), np.linspace(0.0, DURATION, 11))
    np.testing.assert_array_equal(knots[:4], 0.0)
    np.testing.assert_array_equal(knots[-4:], DURATION)


def test_values_match_cox_de_boor_recursion(basis):
    t = np.concatenate([np.linspace(0.0, DURATION, 23), basis.knots[4:-4], [DURATION]])
    b0, _, _ = basis.matrices(t)
    expected = np.array([[cox_de_boor(basis.knots, 3, i, tk) for i in range(13)] for tk in t])
    np.testing.assert_allclose(b0, expected, atol=1e-14)


@pytest.mark.parametrize("degree, n_control", [(3, 13), (2, 7), (5, 9)])
def test_matrices_match_scipy_pointwise(degree, n_control):
    basis = BSplineBasis(1.7, n_control=n_control, degree=degree)
    t = np.linspace(0.0, 1.7, 41)
    coefficients = np.random.default_rng(0).standard_normal((n_control, 2))
    spline = BSpline(basis.knots, coefficients, degree)
    b0, b1, b2 = basis.matrices(t)
    np.testing.assert_allclose(b0 @ coefficients, spline(t), atol=1e-12)
    np.testing.assert_allclose(b1 @ coefficients, spline.derivative(1)(t), atol=1e-10)
    np.testing.assert_allclose(b2 @ coefficients, spline.derivative(2)(t), atol=1e-8)
    design = BSpline.design_matrix(t, basis.knots, degree).toarray()
    np.testing.assert_allclose(b0, design, atol=1e-14)


def test_derivatives_match_central_differences(basis):
    t = np.linspace(0.05, DURATION - 0.05, 31)
    h = 1e-6
    b0_plus, b1_plus, _ = basis.matrices(t + h)
    b0_minus, b1_minus, _ = basis.matrices(t - h)
    _, b1, b2 = basis.matrices(t)
    np.testing.assert_allclose(b1, (b0_plus - b0_minus) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(b2, (b1_plus - b1_minus) / (2 * h), atol=1e-4)


def test_partition_of_unity_and_nonnegativity(basis):
    t = np.linspace(0.0, DURATION, 101)
    b0, b1, b2 = basis.matrices(t)
    np.testing.assert_allclose(b0.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(b1.sum(axis=1), 0.0, atol=1e-11)
    np.testing.assert_allclose(b2.sum(axis=1), 0.0, atol=1e-9)
    assert np.all(b0 >= -1e-15)


@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, (13, 3), elements=st.floats(-10, 10)))
def test_convex_hull_property(control_points):
    basis = BSplineBasis(DURATION)
    q, _, _ = basis.evaluate(control_points, np.linspace(0.0, DURATION, 57))
    assert np.all(q >= control_points.min(axis=0) - 1e-9)
    assert np.all(q <= control_points.max(axis=0) + 1e-9)


def test_endpoints_interpolate_first_and_last_control_points(basis):
    control_points = np.random.default_rng(1).standard_normal((13, 4))
    q, _, _ = basis.evaluate(control_points, np.array([0.0, DURATION]))
    np.testing.assert_array_equal(q[0], control_points[0])
    np.testing.assert_allclose(q[1], control_points[-1], atol=1e-14)


def test_end_time_with_round_off_is_accepted(basis):
    t = np.array([DURATION * (1 + 1e-15)])
    q, _, _ = basis.evaluate(np.arange(13.0)[:, None], t)
    assert q[0, 0] == pytest.approx(12.0)


def test_rest_to_rest_rows_are_zero_end_velocity(basis):
    n_joints = 3
    a, b = basis.rest_to_rest_constraints(n_joints)
    assert a.shape == (2 * n_joints, 13 * n_joints)
    np.testing.assert_array_equal(b, 0.0)
    control_points = np.random.default_rng(2).standard_normal((13, n_joints))
    _, qd, _ = basis.evaluate(control_points, np.array([0.0, DURATION]))
    # The rows are the end velocities up to the positive factors p / knot span.
    span = DURATION / 10
    x = flatten_control_points(control_points)
    np.testing.assert_allclose(a @ x, np.concatenate([qd[0], qd[1]]) * span / 3, atol=1e-12)


def test_rest_to_rest_rows_with_end_configurations(basis):
    q_start, q_end = np.array([0.1, -0.2]), np.array([1.0, 0.5])
    a, b = basis.rest_to_rest_constraints(2, q_start, q_end)
    x = flatten_control_points(basis.rest_to_rest_guess(q_start, q_end))
    np.testing.assert_allclose(a @ x, b, atol=1e-15)
    assert a.shape == (8, 26)
    with pytest.raises(ValueError, match="q_end must have shape"):
        basis.rest_to_rest_constraints(2, q_start, np.zeros(3))


def test_rest_to_rest_guess_is_a_smooth_rest_to_rest_motion(basis):
    q_start, q_end = np.array([0.0, 1.0, -0.5]), np.array([1.5, 1.0, 0.5])
    control_points = basis.rest_to_rest_guess(q_start, q_end)
    t = np.linspace(0.0, DURATION, 201)
    q, qd, _ = basis.evaluate(control_points, t)
    np.testing.assert_allclose(q[0], q_start)
    np.testing.assert_allclose(q[-1], q_end)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-12)
    direction = np.sign(q_end - q_start)
    assert np.all(np.diff(q, axis=0) * direction >= -1e-12)


def test_fit_recovers_a_spline_exactly(basis):
    control_points = np.random.default_rng(3).standard_normal((13, 2))
    t = np.linspace(0.0, DURATION, 40)
    q, _, _ = basis.evaluate(control_points, t)
    np.testing.assert_allclose(basis.fit(t, q), control_points, atol=1e-10)


def test_fit_rest_to_rest_satisfies_the_rows(basis):
    t = np.linspace(0.0, DURATION, 60)
    phase = np.pi * t / DURATION
    q = np.column_stack([1.0 - np.cos(phase), np.sin(phase) ** 2])  # at rest at both ends
    control_points = basis.fit(t, q, rest_to_rest=True)
    a, b = basis.rest_to_rest_constraints(2)
    np.testing.assert_allclose(a @ flatten_control_points(control_points), b, atol=1e-14)
    fitted, _, _ = basis.evaluate(control_points, t)
    assert np.max(np.abs(fitted - q)) < 1e-3


def test_flattening_is_control_point_major():
    control_points = np.arange(6.0).reshape(3, 2)
    x = flatten_control_points(control_points)
    np.testing.assert_array_equal(x, [0, 1, 2, 3, 4, 5])
    assert x[1 * 2 + 0] == control_points[1, 0]
    np.testing.assert_array_equal(unflatten_control_points(x, 2), control_points)


def test_kron_maps_flat_vector_to_time_major_samples(basis):
    control_points = np.random.default_rng(4).standard_normal((13, 3))
    t = np.linspace(0.0, DURATION, 9)
    b0, _, _ = basis.matrices(t)
    q, _, _ = basis.evaluate(control_points, t)
    x = flatten_control_points(control_points)
    np.testing.assert_allclose(np.kron(b0, np.eye(3)) @ x, q.reshape(-1), atol=1e-14)


@pytest.mark.parametrize("n_samples", [2, 3, 10])
def test_trapezoid_is_exact_for_linear(n_samples):
    t = np.linspace(0.0, DURATION, n_samples)
    weights = quadrature_weights(n_samples, DURATION, "trapezoid")
    assert weights @ (3.0 - 2.0 * t) == pytest.approx(3.0 * DURATION - DURATION**2)


@pytest.mark.parametrize("n_samples", [3, 5, 21])
def test_simpson_is_exact_for_cubic(n_samples):
    t = np.linspace(0.0, DURATION, n_samples)
    weights = quadrature_weights(n_samples, DURATION, "simpson")
    integral = DURATION**4 / 4 - DURATION**3 + DURATION
    assert weights @ (t**3 - 3 * t**2 + 1) == pytest.approx(integral, rel=1e-13)


def test_quadrature_rejects_bad_arguments():
    with pytest.raises(ValueError, match="odd number of samples"):
        quadrature_weights(4, 1.0, "simpson")
    with pytest.raises(ValueError, match="unknown quadrature rule"):
        quadrature_weights(5, 1.0, "gauss")
    with pytest.raises(ValueError, match="n_samples >= 2"):
        quadrature_weights(1, 1.0, "trapezoid")


def test_invalid_inputs_raise_clear_errors(basis):
    with pytest.raises(ValueError, match=r"\(13, n_joints\)"):
        basis.evaluate(np.zeros((12, 2)), np.array([0.0]))
    with pytest.raises(ValueError, match=r"t must lie in \[0, duration\]"):
        basis.matrices(np.array([-0.1]))
    with pytest.raises(ValueError, match="n_control must be >= degree"):
        BSplineBasis(1.0, n_control=3, degree=3)
    with pytest.raises(ValueError, match="duration must be positive"):
        BSplineBasis(0.0)
