"""The verdict stage (issue 18): ``infeasible`` only on phase-1 from every start, with its
evidence; a feasible motion from any start rules it out; an impossible constraint-load
bound far below what rest-to-rest fixes is certified; a redundant arm the static screen
flags with tight limits at two joints is planned, not called infeasible."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import TASKS

from fictload import load_task, plan
from fictload.planning.guess import seed_guess
from fictload.planning.planner import analyse, effort_limits
from fictload.planning.task import task_models
from fictload.planning.transcription import Transcription
from fictload.planning.verdict import Evidence, judge
from fictload.solvers.problem import Multipliers, SQPResult


def _transcription(name: str, samples: int):
    task = load_task(TASKS / name).with_changes(samples=samples)
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    return task, robot, effort, Transcription(task, robot, effort)


def _stopped(x: np.ndarray) -> SQPResult:
    """A solver that broke down at x (what judge sees of a failed solve)."""
    zeros = Multipliers(np.zeros(0), np.zeros(0), np.zeros(len(x)))
    return SQPResult(x=x, f=0.0, status="error", iterations=1, multipliers=zeros,
                     kkt_residual=1.0, max_violation=1.0, wall_time=0.0, history=(),
                     message="sqp: line search failed", n_evaluations=1)


def test_infeasible_needs_every_start_and_reports_them():
    task, robot, effort, tr = _transcription("planar3r_pull_10kN.yaml", 11)
    starts = [(f"seed {name}", seed_guess(name, task, robot, effort, tr))
              for name in ("relative", "torque")]
    evidence = Evidence()
    verdict = judge(tr, _stopped(starts[0][1] + 0.05), 1.0, starts, 1e-5, evidence)
    assert verdict.status == "infeasible", verdict.message
    cert = verdict.certificate
    assert cert.starts == 3 and len(verdict.attempts) == 3
    assert all(a.result.converged and a.result.value > 1e-5 for a in verdict.attempts)
    assert cert.value == min(a.result.value for a in verdict.attempts)
    assert cert.binding[0].kind == "torque" and cert.binding[0].joint == "j1"
    assert "from each of 3 starts" in verdict.message
    assert "not a global proof" in verdict.message


def test_a_feasible_motion_from_any_start_rules_infeasible_out():
    task, robot, effort, tr = _transcription("planar3r_pull_1N.yaml", 11)
    good = seed_guess("relative", task, robot, effort, tr)
    lower, upper = tr.bounds()
    far = np.clip(good + 1.5, lower, upper)  # far off the path
    verdict = judge(tr, _stopped(far), tr.max_violation(far), [("seed relative", good)],
                    1e-5, Evidence())
    assert verdict.status == "error"
    assert verdict.restart is not None
    assert tr.max_violation(verdict.restart) <= 1e-5


@pytest.mark.slow
def test_a_bound_far_below_the_rest_to_rest_average_is_certified():
    # Rest to rest, the time-average of joint 3's vertical constraint force is m3 g =
    # 98.1 N; |F_j3| <= 5 N holds for no motion. On main the phase-1 traded the bound
    # against the path (385 half-widths off it) and ended 'iteration_limit',
    # "phase-1 (not converged)".
    task = load_task(TASKS / "planar3r_pull_1N_fict.yaml").with_changes(
        samples=21, constraint_load_limits={"j3": {"force": 5.0}})
    result = plan(task)
    assert result.status == "infeasible", result.message
    cert = result.phase1
    assert cert.certified and cert.starts >= 2
    assert all(a.result.converged for a in result.attempts)
    assert cert.binding[0].kind == "constraint_force" and cert.binding[0].joint == "j3"
    assert cert.excess["constraint_force j3"] > 98.1 / 5.0 - 1.0 - 0.1
    assert "not a global proof" in result.message and "starts" in result.message
    # Independently: the least violating motion still needs |F_j3| near m3 g somewhere, and
    # it stays on the path.
    times = np.linspace(0, task.duration, task.samples)
    peak = np.linalg.norm(result.constraint_loads(times)["j3"].values, axis=1).max()
    assert peak > 98.0
    assert result.violations["path"]["max"] <= 1e-5


# A redundant planar 4R arm (rods 0.9 / 0.7 / 0.5 / 0.3 m) carrying a tool load with an
# out-of-plane component along a line, with fictitious joints at joint 2 and torque limits
# at joints 1 and 2 just below the unlimited optimum's peaks (204.9 and 139.1 N m).
ARM4 = """\
name: arm4
convention: standard
gravity: [0, -9.81, 0]
joints:
  - {name: j1, type: revolute, theta: 0, d: 0, a: 0.9, alpha: 0, lower: -3.14159, upper: 3.14159, effort: 1000, mass: 9.0, com: [-0.45, 0, 0], inertia: {ixx: 0.001, iyy: 0.6075, izz: 0.6075}}
  - {name: j2, type: revolute, theta: 0, d: 0, a: 0.7, alpha: 0, lower: -3.14159, upper: 3.14159, effort: 1000, mass: 7.0, com: [-0.35, 0, 0], inertia: {ixx: 0.001, iyy: 0.2858, izz: 0.2858}}
  - {name: j3, type: revolute, theta: 0, d: 0, a: 0.5, alpha: 0, lower: -3.14159, upper: 3.14159, effort: 1000, mass: 5.0, com: [-0.25, 0, 0], inertia: {ixx: 0.001, iyy: 0.1042, izz: 0.1042}}
  - {name: j4, type: revolute, theta: 0, d: 0, a: 0.3, alpha: 0, lower: -3.14159, upper: 3.14159, effort: 1000, mass: 3.0, com: [-0.15, 0, 0], inertia: {ixx: 0.001, iyy: 0.0225, izz: 0.0225}}
"""  # noqa: E501
ARM4_TASK = """\
model: arm4.yaml
fictitious: [{at: j2, components: [fx, fy, fz, mx, my], frame: child}]
duration: 2.0
samples: 21
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: j4_link, point: [0, 0, 0]}
path: {type: line, from: [1.7, 0.5, 0], to: [0.9, 1.1, 0], timing: quintic, tolerance: 0.001}
loads: [{link: j4_link, point: [0, 0, 0], force: [-15, -25, 20], moment: [0, 0, 0], frame: world}]
torque_limits: {j1: 190.0, j2: 130.0, j3: 1.0e+4, j4: 1.0e+4}
initial_guess: auto
"""


@pytest.mark.slow
def test_a_redundant_arm_the_screen_flags_with_two_tight_limits_is_planned(tmp_path):
    (tmp_path / "arm4.yaml").write_text(ARM4)
    (tmp_path / "task.yaml").write_text(ARM4_TASK)
    task = load_task(tmp_path / "task.yaml")
    robot, _ = task_models(task)
    screen = analyse(task, robot, effort_limits(task, robot))
    assert not screen.feasible and screen.joints[screen.worst] == "j1"
    result = plan(task)
    assert result.status != "infeasible", result.message
    assert result.status == "optimal", result.message
    # Independently (RNEA minus J' F of the tool load): both limits met, both reached.
    times = np.linspace(0, task.duration, task.samples)
    q, v, a = result.motion(times)
    model, data = robot.model, robot.model.createData()
    frame = model.getFrameId("j4_link")
    peaks = np.zeros(2)
    for state in zip(q, v, a, strict=True):
        tau = pin.rnea(model, data, *state)
        jac = pin.computeFrameJacobian(model, data, state[0], frame, pin.LOCAL_WORLD_ALIGNED)
        tau = tau - jac[:3].T @ np.array([-15.0, -25.0, 20.0])
        j1, j2 = robot.velocity_index("j1"), robot.velocity_index("j2")
        peaks = np.maximum(peaks, np.abs(tau[[j1, j2]]))
    assert np.all(peaks <= np.array([190.0, 130.0]) * (1 + 1e-5))
    assert np.all(peaks >= np.array([190.0, 130.0]) * (1 - 1e-3))
