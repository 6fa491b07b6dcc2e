"""Transcription: exact derivatives of cost and constraints vs central finite differences."""


import numpy as np
import pytest
from helpers import ROOT

from fictload.planning.guess import fit_control_points
from fictload.planning.planner import effort_limits, measure_violations
from fictload.planning.task import task_from_dict, task_models
from fictload.planning.transcription import Transcription

BASE = {
    "model": "fictload/models/planar3r.yaml", "duration": 2.0, "samples": 9,
    "end_effector": {"link": "j3_link", "point": [0.1, 0.0, 0.0]},
    "path": {"type": "line", "from": [2.6, 0.866, 0], "to": [1.5, 0.866, 0],
             "tolerance": 1e-3},
    "loads": [{"link": "j3_link", "force": [-1000, 0, 0]},
              {"link": "j2_link", "point": [-0.5, 0, 0], "force": [0, -20, 0],
               "moment": [0, 0, 3], "frame": "local"}],
}
VARIANTS = {
    "energy": {},
    "metabolic": {"cost": {"type": "metabolic", "scale": 100.0, "smoothing": 0.1}},
    "curves_fictitious": {
        "fictitious": [{"at": "j3", "components": ["fx", "fy"]}],
        "torque_limits": {"curves": {"j2": {"stall": 4300, "speed": 3.0}}},
        "constraint_load_limits": {"j3": {"force": 900.0}},
        "constraint_load_weight": {"j3": 1e-3}},
    "free_orientation_simpson": {
        "path": {"type": "line", "from": [2.6, 0.866, 0], "to": [1.5, 0.866, 0],
                 "timing": "free", "tolerance": 1e-3},
        "orientation": {"axis": "x", "direction": [1, 0, 0], "tolerance": 0.2},
        "quadrature": "simpson"},
    "waypoints_cubic": {
        "path": {"type": "waypoints", "points": [[2.6, 0.866, 0], [2.0, 1.0, 0],
                                                 [1.5, 0.866, 0]], "timing": "cubic"}},
}


def transcription(variant: str) -> Transcription:
    task = task_from_dict({**BASE, **VARIANTS[variant]}, ROOT)
    robot, _ = task_models(task)
    return Transcription(task, robot, effort_limits(task, robot))


def central_difference(fun, x, h=1e-6):
    cols = []
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((fun(x + e) - fun(x - e)) / (2 * h))
    return np.array(cols).T


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_gradients_match_finite_differences(variant):
    tr = transcription(variant)
    rng = np.random.default_rng(0)
    x = rng.normal(size=tr.n) * 0.5
    value, grad = tr.objective(x)
    c, jac, lower, upper = tr.inequalities(x)
    fd_grad = central_difference(lambda y: np.array([tr.objective(y)[0]]), x)[0]
    fd_jac = central_difference(lambda y: tr.inequalities(y)[0], x)
    assert np.abs(fd_grad - grad).max() <= 1e-6 * np.abs(grad).max()
    assert np.abs(fd_jac - jac).max() <= 1e-6 * np.abs(jac).max()
    assert len(c) == len(tr.constraint_names()) == len(lower) == len(upper)
    if tr.least_squares:
        r, jr = tr.residuals(x)
        assert value == pytest.approx(float(r @ r))
        fd_jr = central_difference(lambda y: tr.residuals(y)[0], x)
        assert np.abs(fd_jr - jr).max() <= 1e-6 * np.abs(jr).max()


@pytest.mark.parametrize("variant", ["energy", "curves_fictitious", "waypoints_cubic",
                                     "free_orientation_simpson", "metabolic"])
def test_lagrangian_hessian_matches_finite_differences(variant):
    """L'L + second_order(x, z) is the Hessian of f + z'c (orientation rows left out), with
    L = cost_factor(x) (sqrt(2) J_r for a sum of squares)."""
    tr = transcription(variant)
    rng = np.random.default_rng(1)
    x = rng.normal(size=tr.n) * 0.3
    names = tr.constraint_names()
    z = rng.normal(size=len(names)) * np.array([kind != "orientation" for kind, _, _ in names])

    def lagrangian_gradient(y):
        _, grad = tr.objective(y)
        return grad + tr.inequalities(y)[1].T @ z

    fd = central_difference(lagrangian_gradient, x, h=1e-5)
    fd = 0.5 * (fd + fd.T)
    factor = tr.cost_factor(x)
    if tr.least_squares:
        assert np.allclose(factor, np.sqrt(2.0) * tr.residuals(x)[1])
    exact = factor.T @ factor + tr.second_order(x, z)
    assert np.abs(exact - fd).max() <= 1e-6 * np.abs(fd).max()  # measured 1.2e-7
    # Without the torque part (Gauss–Newton + path curvature) it is far off.
    approx = factor.T @ factor + tr.constraint_curvature(x, z)
    assert np.abs(approx - fd).max() > 1e-3 * np.abs(fd).max()


def test_fictitious_control_points_are_presolved_and_torques_invariant():
    plain, fict = transcription("energy"), transcription("curves_fictitious")
    assert plain.n == fict.n == 13 * 3  # fictitious control points fixed at 0: not variables
    x = np.random.default_rng(1).normal(size=plain.n)
    t_plain = plain.evaluate(x).tau
    t_fict = fict.evaluate(x).tau[:, fict.real]
    assert np.allclose(t_plain, t_fict, rtol=0, atol=1e-9 * np.abs(t_plain).max())


def test_rest_to_rest_and_bounds():
    tr = transcription("energy")
    A, b = tr.linear_equalities()
    assert A.shape == (2 * 3, tr.n)
    P = fit_control_points(tr, np.tile(np.linspace(0, 1, tr.B0.shape[0])[:, None], (1, 3)))
    x = tr.vector(P)
    assert np.allclose(A @ x, b)
    e = tr.evaluate(x)
    assert np.allclose(e.v[[0, -1]], 0.0, atol=1e-12)
    lower, upper = tr.bounds()
    assert np.all(lower == -np.pi) and np.all(upper == np.pi)
    violations = measure_violations(tr, x)
    assert violations["rest_to_rest"]["max"] < 1e-12
    assert violations["path"]["max"] > 0  # a joint-space ramp is far off the path
