"""Verdicts are claims: ``infeasible`` on a phase-1 certificate of the dynamic problem, the
static screen only a screen, and four statuses whatever the solver."""

import json

import numpy as np
import pinocchio as pin
import pytest
from helpers import TASKS

from fictload import load_task, plan, planar_chain
from fictload.cli import main
from fictload.planning.feasibility import phase1
from fictload.planning.guess import initial_guess
from fictload.planning.planner import analyse, effort_limits
from fictload.planning.task import task_models
from fictload.planning.transcription import Transcription
from fictload.robot.dh_io import dump_table

# A redundant planar 4R arm (0.5 m, 5 kg rods) carrying itself from nearly stretched out
# (1.9 m along +X) inwards and up, rest to rest; only joint 1 is limited, at 172 N m. Held
# still, the best posture at the start needs 5.1 % more than that (the static screen flags
# it), but a motion exists: the arm accelerates along its self-motion at the start, and
# that inertial torque offsets part of gravity's at joint 1.
COUNTER_TASK = """\
model: planar4r.yaml
duration: 2.0
samples: 41
spline: {degree: 3, control_points: 13}
rest_to_rest: true
cost: energy
end_effector: {link: j4_link, point: [0, 0, 0]}
path: {type: line, from: [1.9, 0.0, 0], to: [0.6, 0.9, 0], timing: quintic, tolerance: 0.001}
torque_limits: {j1: 172.0, j2: 1.0e+9, j3: 1.0e+9, j4: 1.0e+9}
initial_guess: auto
"""


@pytest.fixture(scope="module")
def counter_task(tmp_path_factory):
    folder = tmp_path_factory.mktemp("planar4r")
    (folder / "planar4r.yaml").write_text(dump_table(planar_chain(4, length=2.0, mass=20.0),
                                                     "yaml"))
    (folder / "task.yaml").write_text(COUNTER_TASK)
    return load_task(folder / "task.yaml")


def independent_torques(robot, P: np.ndarray, task, times: np.ndarray) -> np.ndarray:
    """Joint torques of the planned spline by Pinocchio called directly (N, nv): RNEA minus
    J' F for each world-frame point load at a link origin."""
    from fictload.planning.bspline import BSplineBasis

    B = BSplineBasis(degree=task.degree, n_control=task.control_points,
                     duration=task.duration).matrices(times)
    q, v, a = (M @ P for M in B)
    model, data = robot.model, robot.model.createData()
    out = []
    for state in zip(q, v, a, strict=True):
        tau = pin.rnea(model, data, *state)
        for load in task.loads:
            assert np.allclose(load.point, 0) and load.expressed_in == "world"
            frame = model.getFrameId(load.frame)
            jac = pin.computeFrameJacobian(model, data, state[0], frame,
                                           pin.LOCAL_WORLD_ALIGNED)
            tau = tau - jac[:3].T @ np.asarray(load.force) - jac[3:].T @ np.asarray(
                load.moment)
        out.append(tau)
    return np.array(out)


@pytest.fixture(scope="module")
def stated_10kn():
    """The paper's 10 kN task as stated, planned once for the API and the CLI tests."""
    return plan(load_task(TASKS / "planar3r_pull_10kN.yaml"))


@pytest.mark.parametrize("name", ["planar3r_pull_10kN.yaml", pytest.param(
    "planar3r_pull_10kN_fict.yaml", marks=pytest.mark.slow)])
def test_paper_10kN_as_stated_is_infeasible_on_the_dynamic_certificate(name, request):
    task = load_task(TASKS / name)
    result = (request.getfixturevalue("stated_10kn") if name == "planar3r_pull_10kN.yaml"
              else plan(task))
    assert result.status == "infeasible"
    cert = result.phase1
    assert cert is not None and cert.converged and cert.certified
    # About 1 % over joint 1's limit for every motion near the one found.
    assert 0.009 < cert.value < 0.0105
    assert cert.binding[0].kind == "torque" and cert.binding[0].joint == "j1"
    assert cert.excess["torque j1"] == pytest.approx(cert.value, rel=1e-3)
    for text in ("phase-1", "torque j1", "not a global proof", "static screen flags"):
        assert text in result.message
    # The static screen's diagnosis rides along: joint 1, 0.97 % short at t = 2 s.
    screen = result.diagnosis
    assert screen is not None and not screen.feasible
    assert screen.joints[screen.worst] == "j1" and "j1" in screen.binding[screen.worst]
    assert screen.margins[screen.worst] == pytest.approx(-0.009713, abs=2e-6)
    assert "joint j1" in result.message
    # Independently: the phase-1 motion's torques by RNEA at the samples exceed joint 1's
    # limit by t* and no other limit by more.
    times = np.linspace(0, task.duration, task.samples)
    tau = independent_torques(result.robot, result.control_points, task, times)
    real = result.robot.real_indices
    ratio = np.abs(tau[:, real]).max(axis=0) / result.robot.effort[real]
    assert ratio[0] - 1 == pytest.approx(cert.value, rel=1e-3)
    assert ratio.max() <= 1 + cert.value * (1 + 1e-6)


def test_impossible_constraint_load_bound_is_infeasible_naming_the_bound():
    # Rest to rest, the time-average of joint 3's vertical constraint force is m3 g =
    # 98.1 N (the centre-of-mass acceleration integrates to zero), so |F_j3| <= 95 N holds
    # for no motion.
    task = load_task(TASKS / "planar3r_pull_1N_fict.yaml").with_changes(
        constraint_load_limits={"j3": {"force": 95.0}})
    result = plan(task, solver="slsqp")
    assert result.status == "infeasible"
    assert result.phase1.certified
    assert result.phase1.binding[0].kind == "constraint_force"
    assert result.phase1.binding[0].joint == "j3"
    assert result.phase1.excess["constraint_force j3"] > 98.1 / 95 - 1 - 0.01
    assert "constraint_force j3" in result.message
    # Independently: the least violating motion still has a peak |F_j3| above 95 N.
    peak = np.linalg.norm(result.constraint_loads(np.linspace(0, 2, 41))["j3"].values,
                          axis=1).max()
    assert peak > 98.0


@pytest.mark.slow
def test_impossible_constraint_load_bound_is_infeasible_with_sqp_too():
    task = load_task(TASKS / "planar3r_pull_1N_fict.yaml").with_changes(
        constraint_load_limits={"j3": {"force": 95.0}})
    result = plan(task, solver="sqp")
    assert result.status == "infeasible" and result.phase1.certified
    assert result.phase1.binding[0].joint == "j3"


def test_fictitious_joints_do_not_change_the_static_screen():
    screens = []
    for name in ("planar3r_pull_10kN.yaml", "planar3r_pull_10kN_fict.yaml"):
        task = load_task(TASKS / name)
        robot, _ = task_models(task)
        screens.append(analyse(task, robot, effort_limits(task, robot)))
    plain, fict = screens
    assert np.abs(plain.margins - fict.margins).max() < 1e-9
    assert plain.margins.min() == pytest.approx(-0.009713, abs=2e-6)  # t = 2 s, joint j1
    assert plain.worst == fict.worst == len(plain.times) - 1


def test_out_of_reach_path_is_a_task_error_naming_the_point(tmp_path):
    from fictload.exceptions import TaskError
    from fictload.planning.task import Path3D

    task = load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(
        samples=5, path=Path3D(points=np.array([[2.6, 0.866, 0.0], [3.5, 0.866, 0.0]])))
    robot, _ = task_models(task)
    with pytest.raises(TaskError, match="out of reach of 'j3_link'"):
        analyse(task, robot, effort_limits(task, robot))


@pytest.mark.slow
def test_static_screen_false_alarm_plans_optimal(counter_task):
    # SLSQP reaches the same cost but was seen to stop at its 200-iteration cap with the
    # default BLAS threads (then: iteration_limit, "the last iterate meets every
    # constraint"), so the verdict is checked with the SQP.
    # The verdict is the point, not the iteration count: the multi-start's short solve takes
    # 10 of the default cap of 200, and the SQP was measured to need ~195 here.
    task = counter_task.with_changes(solver=counter_task.solver.__class__(max_iter=400))
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    screen = analyse(task, robot, effort)
    assert not screen.feasible and -0.08 < screen.margins.min() < -0.03
    assert screen.joints[screen.worst] == "j1"
    result = plan(task, solver="sqp")
    assert result.status == "optimal", result.message
    times = np.linspace(0, task.duration, task.samples)
    tau = independent_torques(robot, result.control_points, task, times)
    assert np.abs(tau[:, 0]).max() <= 172.0 * (1 + 1e-5)
    # It does use the dynamics: holding the planned start posture still would need more.
    q0 = result.motion(np.zeros(1))[0][0]
    still = pin.rnea(robot.model, robot.model.createData(), q0, np.zeros(4), np.zeros(4))
    assert abs(still[0]) > 172.0 * 1.03
    # Path met (within its tolerance) at every sample, independently of the transcription.
    data = robot.model.createData()
    frame = robot.model.getFrameId("j4_link")
    target = task.path.at(times / task.duration)
    for q, point in zip(result.motion(times)[0], target, strict=True):
        pin.framesForwardKinematics(robot.model, data, q)
        assert np.linalg.norm(data.oMf[frame].translation - point) <= 1e-3 * (1 + 1e-6)


def test_phase1_of_a_feasible_task_finds_a_feasible_motion():
    task = load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(samples=21)
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)
    tr = Transcription(task, robot, effort)
    found = phase1(tr, initial_guess(task, robot, effort, tr), tolerance=1e-5)
    assert found.feasible and not found.certified and not found.binding
    c, _, lower, upper = tr.inequalities(found.x)
    assert np.maximum(c - upper, lower - c).max() <= 1e-5


# A fixed guess far off the path (no multi-start) and one iteration: no solver meets the
# KKT conditions and the path from there in one step.
FAR_GUESS = {"start": (0.0, 0.5, 0.5), "end": (1.0, 0.5, 0.5)}


@pytest.mark.parametrize("solver", ["sqp", "slsqp"])
def test_a_capped_solve_is_iteration_limit_not_a_verdict(solver):
    task = load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(samples=21,
                                                                   initial_guess=FAR_GUESS)
    task = task.with_changes(solver=task.solver.__class__(max_iter=1))
    result = plan(task, solver=solver)
    assert result.status == "iteration_limit", result.message
    assert "max_iter" in result.message or "Iteration limit" in result.message


def test_cli_exit_codes_tell_the_verdict(tmp_path, capsys, monkeypatch, stated_10kn):
    capped = tmp_path / "capped.yaml"
    text = (TASKS / "planar3r_pull_1N.yaml").read_text().replace(
        "../models/planar3r.yaml", str(TASKS.parent / "models" / "planar3r.yaml"))
    capped.write_text(text.replace("samples: 41", "samples: 21").replace(
        "initial_guess: auto", "initial_guess: {start: [0.0, 0.5, 0.5], end: [1.0, 0.5, 0.5]}")
        + "solver: {max_iter: 1}\n")
    assert main(["plan", str(capped), "-o", str(tmp_path / "capped"), "-q",
                 "--no-plots"]) == 3
    summary = json.loads((tmp_path / "capped" / "summary.json").read_text())
    assert summary["status"] == "iteration_limit"
    # The infeasible verdict through the CLI, on the plan solved once for this module.
    import fictload.planning.planner as planner

    monkeypatch.setattr(planner, "plan", lambda *args, **kwargs: stated_10kn)
    stated = TASKS / "planar3r_pull_10kN.yaml"
    assert main(["plan", str(stated), "-o", str(tmp_path / "inf"), "-q", "--no-plots"]) == 1
    summary = json.loads((tmp_path / "inf" / "summary.json").read_text())
    assert summary["status"] == "infeasible" and summary["phase1"]["certified"]
    assert summary["phase1"]["binding"][0]["joint"] == "j1"
    # The certificate (0.00984 measured at 41 samples), and independently: the phase-1
    # motion in summary.json needs that much over joint 1's limit (RNEA).
    value = summary["phase1"]["value"]
    assert value == pytest.approx(0.00984, rel=2e-3)
    task = load_task(stated)
    robot, _ = task_models(task)
    times = np.linspace(0, task.duration, task.samples)
    tau = independent_torques(robot, np.array(summary["spline"]["values"]), task, times)
    assert np.abs(tau[:, 0]).max() / 8500.0 - 1 == pytest.approx(value, rel=1e-3)
    capsys.readouterr()
