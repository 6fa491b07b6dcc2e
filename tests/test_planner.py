"""Planning end to end on the paper's 3R tasks: optimality, invariance, loads (the
infeasible 10 kN task: test_verdicts.py)."""

import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import TASKS, read_columns

from fictload import bundled_table, load_task, model_from_table, plan, write_outputs
from fictload.planning.kinematics import ancestry, point_hessian


def small(name: str, **changes):
    """A bundled task (41 samples, as in the paper's setting)."""
    return load_task(TASKS / name).with_changes(**changes)


def scaled_problem(task):
    """The task's NLP and initial guess as :func:`fictload.planning.planner.plan` hands them to the
    solvers (cost scaled to 1 at the initial guess)."""
    from fictload.planning.guess import initial_guess
    from fictload.planning.nlp import to_nlp
    from fictload.planning.planner import effort_limits
    from fictload.planning.task import task_models
    from fictload.planning.transcription import Transcription

    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    tr = Transcription(task, robot, effort)
    x0 = initial_guess(task, robot, effort, tr)
    tr.cost_scale = 1.0 / tr.objective(x0)[0]
    return to_nlp(tr), x0


@pytest.fixture(scope="module")
def pull_1n():
    return {solver: plan(small("planar3r_pull_1N.yaml"), solver=solver, check_first=False)
            for solver in ("sqp", "slsqp")}


def test_sqp_reaches_slsqp_optimum(pull_1n):
    sqp, slsqp = pull_1n["sqp"], pull_1n["slsqp"]
    assert sqp.status == slsqp.status == "optimal"
    # Two solves converged to the KKT tolerance agree to it (1.5e-9 measured), not to 1e-16.
    assert sqp.cost == pytest.approx(slsqp.cost, rel=1e-8)
    for result in (sqp, slsqp):
        assert all(v["max"] <= 1e-5 for v in result.violations.values()), result.violations


def test_planned_motion_is_invariant_to_fictitious_joints(pull_1n):
    plain = pull_1n["sqp"]
    fict = plan(small("planar3r_pull_1N_fict.yaml"), solver="sqp", check_first=False)
    assert fict.status == "optimal"
    t = np.linspace(0, 2, 31)
    real = fict.robot.real_indices
    q0, q1 = plain.motion(t)[0], fict.motion(t)[0][:, real]
    assert np.abs(q0 - q1).max() < 1e-8
    tau0, tau1 = plain.torques(t), fict.torques(t)[:, real]
    assert np.abs(tau0 - tau1).max() < 1e-6 * np.abs(tau0).max()
    assert np.allclose(fict.motion(t)[0][:, fict.robot.fictitious_indices], 0.0)
    assert fict.cost == pytest.approx(plain.cost, rel=1e-9)


def test_raised_joint1_limit_is_feasible_and_pull_is_carried_by_joint3(tmp_path):
    result = plan(small("planar3r_pull_10kN_j1_8700_fict.yaml"), solver="sqp")
    assert result.status == "optimal"
    t = np.linspace(0.5, 1.5, 11)
    loads = result.constraint_loads(t)["j3"]
    # links 2 and 3 align with the pull: the constraint force along link 3 ~ 10 kN
    assert np.all(np.abs(loads.values[:, 0]) > 9000)
    files = {p.name for p in write_outputs(result, tmp_path, plots=False)}
    assert {"summary.json", "trajectory.csv", "constraint_loads.csv", "model.urdf"} <= files
    # The files hold the result: the samples' motion and the loads at the written times.
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "optimal" and summary["cost"] == pytest.approx(result.cost)
    motion = read_columns(tmp_path / "trajectory.csv")
    np.testing.assert_allclose(motion["t"], np.linspace(0, result.task.duration,
                                                        result.task.samples), atol=1e-6)
    q = result.motion(motion["t"])[0]
    for k, name in enumerate(result.robot.names):
        np.testing.assert_allclose(motion[f"q:{name}"], q[:, k], rtol=1e-9, atol=1e-12)
    written = read_columns(tmp_path / "constraint_loads.csv")
    want = result.constraint_loads(written["t"])["j3"]
    for k, component in enumerate(want.components):
        np.testing.assert_allclose(written[f"j3:{component}"], want.values[:, k], rtol=1e-9,
                                   atol=1e-9 * np.abs(want.values).max())
    assert pin.buildModelFromUrdf(str(tmp_path / "model.urdf")).nv == result.robot.nv


def test_point_hessian_matches_finite_differences():
    robot = model_from_table(bundled_table("planar3r"))
    model, data = robot.model, robot.model.createData()
    fid, point = model.getFrameId("j3_link"), np.array([0.1, -0.2, 0.0])
    ancestors = ancestry(model)

    def jacobian(q):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacement(model, data, fid)
        pose = data.oMf[fid]
        return point_hessian(data.J, pose.translation + pose.rotation @ point, ancestors)

    q = np.array([0.3, -0.7, 1.1])
    h = 1e-6
    fd = np.stack([(jacobian(q + h * e)[0] - jacobian(q - h * e)[0]) / (2 * h)
                   for e in np.eye(3)], axis=2)
    assert np.abs(jacobian(q)[1] - fd).max() < 1e-8


def test_constraint_load_limit_lowers_the_peak_at_an_energy_cost(pull_1n):
    result = plan(load_task(TASKS / "planar3r_pull_1N_fict_limit.yaml"))
    assert result.status == "optimal"
    t = np.linspace(0, 2, 201)
    peak = np.linalg.norm(result.constraint_loads(t)["j3"].values, axis=1).max()
    assert peak <= 100.0 * (1 + 1e-3)
    assert result.cost > pull_1n["slsqp"].cost * 1.01


def test_kinematic_projection_lands_on_the_point_near_the_start():
    """StaticAnalysis.project (the IK rescue for long chains) puts the tip on the target
    and moves the posture little."""
    from fictload import StaticAnalysis, planar_chain

    robot = model_from_table(planar_chain(12))
    statics = StaticAnalysis(robot, (), "j12_link", np.zeros(3), np.full(robot.nv, np.inf))
    rng = np.random.default_rng(4)
    q_true = rng.uniform(-1.0, 1.0, robot.nv)
    target = statics.position(q_true)[0]
    start = q_true + rng.normal(scale=0.05, size=robot.nv)
    q = statics.project(target, start)
    assert np.linalg.norm(statics.position(q)[0] - target) < 1e-10
    assert np.abs(q - start).max() < 0.1


def test_successive_corrections_let_a_redundant_chain_converge(tmp_path):
    """Planar 5R (2 redundant joints, 1 mm path): with up to 8 second-order corrections per
    step the SQP converges well within a cap of 40 iterations (16 measured; with one
    correction 181), at least as low as the SLSQP optimum (7.8e-6 lower, measured)."""
    from fictload import SQPOptions, planar_chain, save_table, solve_slsqp, solve_sqp

    save_table(planar_chain(5), tmp_path / "planar5r.yaml")
    problem, x0 = scaled_problem(small("planar3r_pull_1N.yaml", model=tmp_path / "planar5r.yaml",
                                       end_effector="j5_link", torque_limits=None))
    corrected = solve_sqp(problem, x0, SQPOptions(hessian="gauss_newton", max_corrections=8,
                                                  max_iter=40))
    reference = solve_slsqp(problem, x0, SQPOptions(max_iter=300))
    assert corrected.status == "optimal" and reference.status == "optimal"
    assert corrected.max_violation <= 1e-6
    assert corrected.f <= reference.f * (1 + 1e-9)
    assert corrected.f == pytest.approx(reference.f, rel=2e-5)


def test_reduced_newton_floor_relative_to_gauss_newton_converges_fast():
    """3R 1 N: the exact reduced Hessian with its curvature floored at 0.1 of Gauss-Newton's
    converges in a few iterations (with a near-absolute floor of 1e-6 the steps along
    directions of small exact curvature are cut and the SQP crawls: 185 iterations measured,
    still short of the KKT test after 60)."""
    from fictload import SQPOptions, solve_sqp

    problem, x0 = scaled_problem(small("planar3r_pull_1N.yaml"))
    relative = solve_sqp(problem, x0, SQPOptions(hessian="gauss_newton", newton_floor=0.1,
                                                 max_iter=20))
    assert relative.status == "optimal"
    assert "N" in "".join(info.hessian for info in relative.history)
