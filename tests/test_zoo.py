"""The zoo (fictload.benchmarks.zoo*): deterministic generation, proofs that re-check with
independent computations, known motions that meet every constraint, the statistics, and
the default solver's verdicts on a few small tasks."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from fictload.benchmarks import zoo, zoo_report
from fictload.benchmarks.zoo_check import recheck
from fictload.exceptions import TaskError
from fictload.planning.bspline import BSplineBasis
from fictload.planning.planner import effort_limits, plan
from fictload.planning.task import task_models

#: Tasks of the set used here (index: what the generator builds there). The first three
#: are 3-joint planar arms, quick to build and plan; the others are slow tests.
FEASIBLE = 9          # limits above a known motion's torques, planar horizontal
FORCE_BOUND = 16      # constraint-force bound below its rest-to-rest average, planar
BASE_TORQUE = 28      # base torque limit below the tool moment's average, planar vertical
OUT_OF_REACH = 12     # a path leaving the reach, spatial, 5 joints
BASE_FORCE = 8        # a vertical prismatic base below the arm's weight, 8 joints
PRISMATIC = 13        # limits above a known motion's torques, prismatic base, 4 joints
FAR_BOUND = 0         # constraint-force bound at 5 % of its proven minimum, 6 joints
SCREENED_REACH = 20   # base torque limit below its proof, spatial, 4 joints: the static
                      # screen's posture search failed on it ("out of reach", unproven)


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[int, zoo.ZooTask]:
    folder = tmp_path_factory.mktemp("zoo")
    return {int(t.name[1:3]): t for t in zoo.generate(
        folder, only=(FEASIBLE, FORCE_BOUND, BASE_TORQUE))}


@pytest.fixture(scope="module")
def built_slow(tmp_path_factory) -> dict[int, zoo.ZooTask]:
    folder = tmp_path_factory.mktemp("zoo_slow")
    return {int(t.name[1:3]): t for t in zoo.generate(
        folder, only=(OUT_OF_REACH, BASE_FORCE, PRISMATIC, FAR_BOUND, SCREENED_REACH))}


def _motion(task, P: np.ndarray, points: int = 2001):
    """q, v, a of control points P (nc, nv) on a fine grid, and the grid [s]."""
    times = np.linspace(0.0, task.duration, points)
    B0, B1, B2 = BSplineBasis(degree=task.degree, n_control=task.control_points,
                              duration=task.duration).matrices(times)
    return times, B0 @ P, B1 @ P, B2 @ P


def _random_rest_to_rest(task, robot, rng) -> np.ndarray:
    """Random control points (nc, nv) with zero end velocities, fictitious rows at 0."""
    P = np.zeros((task.control_points, robot.nv))
    real = robot.real_indices
    lo, hi = np.maximum(robot.lower[real], -1.5), np.minimum(robot.upper[real], 1.5)
    P[:, real] = rng.uniform(lo, hi, size=(task.control_points, len(real)))
    P[1], P[-2] = P[0], P[-1]
    return P


def _fext(model, data, loads):
    """The loads as rnea's joint-frame wrenches, computed here from the frames."""
    out = [pin.Force.Zero() for _ in range(model.njoints)]
    for load in loads:
        assert load.expressed_in == "world"
        fid = model.getFrameId(load.frame)
        joint = model.frames[fid].parentJoint
        point = data.oMf[fid].act(np.array(load.point))
        force = np.array(load.force)
        out[joint] += data.oMi[joint].actInv(pin.Force(force, np.cross(point, force)))
    return out


def _base_load(task, model, P: np.ndarray, points: int = 2001):
    """The grid [s] and joint 1's torque or force along control points P (nc, nv), by
    rnea with the loads of :func:`_fext`."""
    data = model.createData()
    times, q, v, a = _motion(task, P, points)
    tau = []
    for k in range(len(times)):
        pin.framesForwardKinematics(model, data, q[k])
        tau.append(pin.rnea(model, data, q[k], v[k], a[k], _fext(model, data, task.loads))[0])
    return times, np.array(tau)


def _average(times, values) -> np.ndarray:
    return np.trapezoid(values, times, axis=0) / (times[-1] - times[0])


# ------------------------------------------------------------------ generation


def test_the_set_has_its_share_of_each_verdict():
    kinds = [zoo.RECIPES[i % len(zoo.RECIPES)][0] for i in range(zoo.COUNT)]
    assert zoo.COUNT >= 40
    assert kinds.count("infeasible") == zoo.COUNT // 4
    assert kinds.count("feasible") >= 8


def test_the_generator_is_deterministic_for_a_seed(built, tmp_path):
    again = {int(t.name[1:3]): t for t in zoo.generate(tmp_path, only=[FEASIBLE])}
    assert again[FEASIBLE].digest == built[FEASIBLE].digest
    assert again[FEASIBLE].task_file.read_text() == built[FEASIBLE].task_file.read_text()
    other = next(zoo.generate(tmp_path / "other", seed=zoo.SEED + 1, only=[FEASIBLE]))
    assert other.digest != built[FEASIBLE].digest


def test_links_are_tubes_with_motors_of_real_proportions():
    rng = np.random.default_rng(3)
    table, _ = zoo.random_arm(rng, "spatial", 6, "standard", "arm")
    for joint in table.joints:
        length = math.hypot(joint.a, joint.d)
        assert 0.1 < joint.mass < 12.0
        eig = np.linalg.eigvalsh(joint.inertia)
        assert eig.min() > 0 and eig.max() <= eig.sum() - eig.max() + 1e-12  # triangle
        assert eig.max() < joint.mass * (length**2 + 0.1)
    # A 1 m aluminium tube, 40 mm across with a 3 mm wall, no motor: 0.94 kg, m L^2 / 12.
    mass, com, inertia = zoo.tube_link(1.0, np.array([1.0, 0, 0]), "aluminium", 0.02,
                                       0.003, 1e-9)
    assert mass == pytest.approx(2700 * math.pi * (0.02**2 - 0.017**2), rel=1e-6)
    assert com == pytest.approx([0.5, 0, 0], abs=1e-6)
    assert inertia[1, 1] == pytest.approx(mass * (3 * (0.02**2 + 0.017**2) + 1) / 12,
                                          rel=1e-6)


# ------------------------------------------------------------------ proofs


def test_force_bound_proof_rechecks(built):
    made = built[FORCE_BOUND]
    assert made.verdict == "infeasible" and made.proof["kind"] == "force_bound"
    task = made.load()
    _, original = task_models(task)
    model, data = original.model, original.model.createData()
    joint = model.getJointId(made.proof["joint"])
    subtree = [j for j in range(1, model.njoints) if joint in model.supports[j]]
    # Independently: the mass beyond the joint from Pinocchio's inertias, the loads on
    # that subtree from the task file, gravity from the model.
    mass = sum(model.inertias[j].mass for j in subtree)
    loads = sum((np.array(ld.force) for ld in task.loads
                 if model.frames[model.getFrameId(ld.frame)].parentJoint in subtree),
                np.zeros(3))
    expected = -(mass * model.gravity.linear + loads)
    assert np.linalg.norm(expected) == pytest.approx(made.proof["minimum"], rel=1e-9)
    assert task.constraint_load_limits[made.proof["joint"]]["force"] < \
        0.9 * made.proof["minimum"]
    # The time average of the constraint force (data.f of the model without fictitious
    # joints) over random rest-to-rest motions is that vector, whatever the motion: its
    # peak magnitude is at least |expected|.
    rng = np.random.default_rng(1)
    for _ in range(2):
        P = _random_rest_to_rest(task, original, rng)
        times, q, v, a = _motion(task, P)
        forces = []
        for k in range(len(times)):
            pin.framesForwardKinematics(model, data, q[k])
            pin.rnea(model, data, q[k], v[k], a[k], _fext(model, data, task.loads))
            forces.append(data.oMi[joint].act(data.f[joint]).linear)
        forces = np.array(forces)
        assert _average(times, forces) == pytest.approx(expected, abs=2e-3 * np.linalg.norm(
            expected))
        assert np.linalg.norm(forces, axis=1).max() >= made.proof["minimum"] * 0.999


def test_base_torque_proof_rechecks(built):
    made = built[BASE_TORQUE]
    assert made.proof["kind"] == "base_torque"
    task = made.load()
    robot, _ = task_models(task)
    model, data = robot.model, robot.model.createData()
    limit = task.torque_limits["j1"]
    assert limit == pytest.approx(made.proof["bound"]) and limit < made.proof["minimum"]
    # The known motion tracks the path within its tolerance: its base torque averages
    # at least the proven minimum in magnitude (fine-grid rnea), so it exceeds the limit.
    times, tau = _base_load(task, model, np.array(made.reference))
    assert abs(_average(times, tau)) >= made.proof["minimum"]
    # The identity the proof rests on, for a random rest-to-rest motion that ignores the
    # path: mean tau_1 = -(mean moment of gravity and loads about the base axis).
    P = _random_rest_to_rest(task, robot, np.random.default_rng(2))
    times, tau = _base_load(task, model, P)
    q = _motion(task, P)[1]
    origin, axis = np.array(made.proof["origin"]), np.array(made.proof["axis"])
    moments = []
    for k in range(len(times)):
        pin.framesForwardKinematics(model, data, q[k])
        pin.centerOfMass(model, data, q[k])
        weight = data.mass[0] * model.gravity.linear
        moment = np.cross(data.com[0] - origin, weight) @ axis
        for ld in task.loads:
            point = data.oMf[model.getFrameId(ld.frame)].act(np.array(ld.point))
            moment += np.cross(point - origin, ld.force) @ axis
        moments.append(moment)
    assert _average(times, tau) == pytest.approx(
        -_average(times, np.array(moments)), abs=1e-3 * np.abs(moments).max())


@pytest.mark.slow
def test_base_force_proof_rechecks(built_slow):
    made = built_slow[BASE_FORCE]
    assert made.proof["kind"] == "base_force"
    task = made.load()
    robot, _ = task_models(task)
    model = robot.model
    assert task.torque_limits["j1"] < made.proof["minimum"]
    P = _random_rest_to_rest(task, robot, np.random.default_rng(4))
    P[:, 0] = np.clip(P[:, 0], 0.0, 0.4)
    times, force = _base_load(task, model, P, 801)
    assert abs(_average(times, force)) == pytest.approx(made.proof["minimum"], rel=2e-3)


@pytest.mark.slow
def test_out_of_reach_proof_rechecks(built_slow):
    made = built_slow[OUT_OF_REACH]
    task = made.load()
    robot, _ = task_models(task)
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(task.end_effector)
    rng = np.random.default_rng(5)
    farthest = 0.0
    for _ in range(2000):
        q = rng.uniform(robot.lower, robot.upper)
        pin.framesForwardKinematics(model, data, q)
        farthest = max(farthest, np.linalg.norm(data.oMf[fid].act(np.array(task.point))))
    assert farthest <= made.proof["minimum"]
    assert np.linalg.norm(task.path.points[-1]) > made.proof["minimum"] + task.path.tolerance


def _meets_every_constraint(made: zoo.ZooTask) -> None:
    assert made.verdict == "feasible"
    task = made.load()
    robot, _ = task_models(task)
    checked = recheck(task, robot, np.array(made.reference), effort_limits(task, robot))
    assert checked["max"] <= 1e-9, checked
    assert zoo.verify_reference(task, np.array(made.reference))["max"] <= 1e-9


def test_feasible_by_construction_motion_meets_every_constraint(built):
    _meets_every_constraint(built[FEASIBLE])


@pytest.mark.slow
def test_feasible_by_construction_motion_meets_every_constraint_prismatic(built_slow):
    _meets_every_constraint(built_slow[PRISMATIC])


def test_the_recheck_catches_a_violation(built):
    made = built[FEASIBLE]
    task = made.load()
    robot, _ = task_models(task)
    P = np.array(made.reference)
    P[3:5] += 0.05  # off the path
    assert recheck(task, robot, P, effort_limits(task, robot))["path"] > 1.0


# ------------------------------------------------------------------ statistics


def test_shifted_geometric_mean_by_hand():
    assert zoo_report.shifted_geometric_mean([1.0, 2.0, 4.0]) == pytest.approx(
        (1.01 * 2.01 * 4.01) ** (1 / 3) - 0.01, rel=1e-12)
    assert zoo_report.shifted_geometric_mean([0.0, 0.0]) == pytest.approx(0.0, abs=1e-15)
    assert zoo_report.shifted_geometric_mean([3.0], shift=1.0) == pytest.approx(3.0)


def test_judge_applies_the_verdict_rules():
    tasks = [{"name": "a", "verdict": "feasible", "recipe": "reference"},
             {"name": "b", "verdict": "unknown", "recipe": "static_need"},
             {"name": "c", "verdict": "infeasible", "recipe": "force_bound"},
             {"name": "d", "verdict": "unknown", "recipe": "static_need"}]
    ok = {"status": "optimal", "cost": 100.0, "violation": 0.0}
    results = {
        "a": {"sqp": ok, "slsqp": {**ok, "cost": 100.2}, "ipopt": {"status": "infeasible"}},
        "b": {"sqp": {"status": "infeasible"}, "slsqp": ok,
              "ipopt": {**ok, "violation": 0.5}},
        "c": {"sqp": {"status": "infeasible"}, "slsqp": {**ok, "violation": 0.0},
              "ipopt": {"status": "iteration_limit", "cost": 5.0, "violation": 1.0}},
        "d": {"sqp": {"status": "infeasible"}, "slsqp": {"status": "timeout"},
              "ipopt": {"status": "iteration_limit", "violation": 2.0, "cost": 1.0}},
    }
    v = zoo_report.judge(tasks, results)
    a, b, c, d = (v[k]["solvers"] for k in "abcd")
    assert a["sqp"]["success"] and not a["slsqp"]["success"] and not a["slsqp"]["wrong"]
    assert a["ipopt"]["wrong"].startswith("infeasible on a task feasible")
    assert v["b"]["expected"] == "feasible" and b["slsqp"]["success"]
    assert b["sqp"]["wrong"] and "re-check" in b["ipopt"]["wrong"]
    assert c["sqp"]["success"] and "infeasible by construction" in c["slsqp"]["wrong"]
    assert not c["ipopt"]["success"] and not c["ipopt"]["wrong"]
    assert v["d"]["expected"] == "infeasible" and d["sqp"]["success"]
    table = zoo_report.summarise(tasks, results, ["sqp", "slsqp", "ipopt"], 60.0)
    assert table["solvers"]["sqp"]["successes"] == 3


# ------------------------------------------------------------------ verdicts


def _plans_optimal(made: zoo.ZooTask) -> None:
    result = plan(made.load())
    assert result.status == "optimal", result.message
    check = recheck(result.task, result.robot, result.control_points,
                    effort_limits(result.task, result.robot))
    assert check["max"] <= 1e-5, check


def test_default_solver_plans_a_feasible_zoo_task(built):
    _plans_optimal(built[FEASIBLE])


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 18, item 3: on main the static screen flags "
                   "this feasible-by-construction task and the phase-1 from its postures "
                   "stops at a local minimum (9.6 % over at j4): 'infeasible'")
def test_default_solver_plans_a_feasible_task_the_screen_flags(built_slow):
    _plans_optimal(built_slow[PRISMATIC])


@pytest.mark.slow
def test_default_solver_rejects_a_path_out_of_reach(built_slow):
    made = built_slow[OUT_OF_REACH]
    with pytest.raises(TaskError, match=r"out of reach .* beyond the .* m the chain can "
                       r"reach") as caught:
        plan(made.load())
    # The planner's bound is at most the zoo's (both triangle inequalities).
    bound = float(str(caught.value).split("beyond the ")[1].split(" m")[0])
    assert bound <= made.proof["minimum"] + 1e-3


@pytest.mark.slow
def test_a_task_the_screen_could_not_reach_is_classified_not_rejected(built_slow):
    """On main the static screen's margin search ended off the first path point (a base
    limit far below the need) and the task was rejected as out of reach, though its known
    motion tracks the path; unproven, it now goes to the dynamic problem."""
    made = built_slow[SCREENED_REACH]
    assert made.proof["kind"] == "base_torque"
    result = plan(made.load())
    assert result.status == "infeasible", result.message


def test_default_solver_calls_the_base_torque_task_infeasible(built):
    result = plan(built[BASE_TORQUE].load())
    assert result.status == "infeasible", result.message


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 18, item 3: on main a bound far below the "
                   "proven minimum (like the 3R's 5 N) ends iteration_limit, its phase-1 "
                   "not converged")
def test_default_solver_calls_a_far_too_low_force_bound_infeasible(built_slow):
    made = built_slow[FAR_BOUND]
    assert made.proof["kind"] == "force_bound" and made.proof["fraction"] == 0.05
    result = plan(made.load())
    assert result.status == "infeasible", result.message
