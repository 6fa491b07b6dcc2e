"""The SQP's elastic mode and its bookkeeping (issue 18): no penalty ratchet on elastic
steps, no infeasibility claim where one step would remove the violation, the per-QP
ProxSuite counts in the history, and a near-infeasible plan that reaches its verdict
within the iteration cap."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import TASKS

from fictload import load_task, plan
from fictload.mechanics.loads import ExternalLoad
from fictload.solvers.problem import Multipliers, NLPProblem, SQPOptions, evaluate
from fictload.solvers.sqp import _SQPSolver, _SQPState, _Step, solve_sqp


def _problem(scale: float = 1.0) -> NLPProblem:
    """min (x0 - 1)^2 + (x1 - 2)^2  s.t.  scale * (x0 + x1) <= 0."""
    def objective(x):
        return float((x[0] - 1) ** 2 + (x[1] - 2) ** 2), np.array([2 * (x[0] - 1),
                                                                   2 * (x[1] - 2)])

    def constraints(x):
        return (np.zeros(0), np.zeros((0, 2)), np.array([scale * (x[0] + x[1])]),
                np.array([[scale, scale]]))

    return NLPProblem(n=2, objective=objective, constraints=constraints, n_in=1,
                      u_in=np.array([0.0]))


def test_elastic_steps_leave_the_penalty_to_the_steering_rule():
    pb = _problem()
    solver = _SQPSolver(pb, SQPOptions())
    ev = evaluate(pb, np.array([0.5, 0.5]))  # violated: x0 + x1 = 1 > 0
    # An elastic step's multipliers sum to its penalty by construction; a zero step has no
    # model decrease, so only the multiplier rule could move the penalty.
    mult = Multipliers(np.zeros(0), np.array([10.0]), np.zeros(2))
    elastic = _Step(p=np.zeros(2), multipliers=mult, linear_violation=ev.violation,
                    elastic=True, penalty=10.0)
    assert solver._updated_penalty(ev, elastic, np.eye(2)) == 10.0
    regular = _Step(p=np.zeros(2), multipliers=mult, linear_violation=ev.violation,
                    elastic=False, penalty=10.0)
    assert solver._updated_penalty(ev, regular, np.eye(2)) == pytest.approx(11.0)


def test_a_point_just_above_the_tolerance_is_not_called_infeasible():
    # 2e-6 over a steep row: the feasibility step is 2e-8 long (below infeasibility_tol)
    # but removes the whole violation, so it certifies nothing.
    pb = _problem(scale=100.0)
    solver = _SQPSolver(pb, SQPOptions())
    ev = evaluate(pb, np.array([1e-8, 1e-8]))
    assert 1e-6 < ev.violation < 1e-5
    state = _SQPState(ev=ev, B=np.eye(2), penalty=1.0, elastic=True)
    step = solver._step(state)
    assert step is not None and not step.infeasible
    result = solve_sqp(pb, np.array([1e-8, 1e-8]))
    assert result.status == "optimal"
    assert result.x == pytest.approx([-0.5, 0.5], abs=1e-6)


def test_the_history_holds_each_major_iterations_qps():
    result = solve_sqp(_problem(), np.array([3.0, 3.0]))
    assert result.status == "optimal"
    for info in result.history:
        assert info.qp_count >= 1
        assert info.qp_largest <= info.qp_iterations
        assert info.qp_largest * info.qp_count >= info.qp_iterations


def _pull(force: float):
    task = load_task(TASKS / "planar3r_pull_10kN_fict.yaml")
    load = task.loads[0]
    return task.with_changes(loads=(ExternalLoad(load.frame, point=load.point,
                                                 force=(-force, 0.0, 0.0),
                                                 expressed_in=load.expressed_in),))


@pytest.mark.slow
def test_the_largest_static_pull_plans_to_a_verdict_within_its_cap():
    # 9,903 N, the static bisection's largest pull (the demo's step), 1.2 % below the
    # infeasible 10 kN: the linearisation at the start is inconsistent and the feasible
    # set thin. Main's SQP spent 108 s here (QPs of up to 32,847 ProxSuite iterations) and
    # ended without an optimum; a cap of 60 iterations (the task's is 200) must do now.
    task = _pull(9903.0)
    task = task.with_changes(solver=task.solver.__class__(max_iter=60))
    result = plan(task)
    assert result.status == "optimal", result.message
    assert result.iterations <= 60
    assert max(info.qp_largest for info in result.solution.history) <= 1000
    # Independently: RNEA of the planned motion with the pull, within every limit.
    times = np.linspace(0, task.duration, task.samples)
    q, v, a = result.motion(times)
    model, data = result.robot.model, result.robot.model.createData()
    frame = model.getFrameId("j3_link")
    real = result.robot.real_indices
    for state in zip(q, v, a, strict=True):
        tau = pin.rnea(model, data, *state)
        jac = pin.computeFrameJacobian(model, data, state[0], frame, pin.LOCAL_WORLD_ALIGNED)
        tau = tau - jac[:3].T @ np.array([-9903.0, 0.0, 0.0])
        assert np.all(np.abs(tau[real]) <= result.robot.effort[real] * (1 + 1e-5))
