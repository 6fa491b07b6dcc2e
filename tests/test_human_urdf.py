"""The paper's lever pull on the Gepetto human URDF (fictload/tasks/human_urdf_lever_pull.yaml).

A cross-check of the bundled DH human's task (human_lever_pull_energy.yaml): the same path
and load mapped into the URDF's world frame, a model that builds, reachable endpoints,
gravity along the URDF's "up", and static elbow loads that carry the pull.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import ROOT

from fictload import ConstraintLoadSolver, StaticAnalysis
from fictload.planning import planner
from fictload.planning.task import load_task, task_models

TASK = ROOT / "fictload" / "tasks" / "human_urdf_lever_pull.yaml"
DH_TASK = ROOT / "fictload" / "tasks" / "human_lever_pull_energy.yaml"
KEEP = ("middle_lumbar_Z", "middle_lumbar_X", "middle_thoracic_Z", "middle_thoracic_X",
        "middle_thoracic_Y", "right_clavicle_joint_X", "right_shoulder_Z", "right_shoulder_X",
        "right_shoulder_Y", "right_elbow_Z", "right_elbow_Y", "right_wrist_Z", "right_wrist_X")
# Paper axes (X left, Y up, Z forward) as URDF vectors: the columns map paper -> URDF.
PAPER_TO_URDF = np.array([[0.0, 0.0, 1.0],     # URDF x = paper Z (forward)
                          [0.0, 1.0, 0.0],     # URDF y = paper Y (up)
                          [-1.0, 0.0, 0.0]])   # URDF z = -paper X (the subject's right)
G = 9.81


@pytest.fixture(scope="module")
def task():
    try:
        return load_task(TASK)
    except Exception as exc:  # example-robot-data missing
        if "example-robot-data" in str(exc):
            pytest.skip(str(exc))
        raise


@pytest.fixture(scope="module")
def robot(task):
    return task_models(task)[0]


@pytest.fixture(scope="module")
def postures(task, robot):
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point),
                             planner.effort_limits(task, robot))
    return statics, [statics.ik(p, statics.seeds(8)) for p in task.path.points]


def test_task_loads_and_model_builds(task, robot):
    assert task.model.name == "human.urdf"
    assert task.keep == KEEP
    assert task.cost == "energy" and task.torque_limits is None and task.samples == 41
    assert task.solver.name == "sqp" and task.solver.max_iter == 300
    assert robot.nv == 13 + 4
    assert [robot.names[i] for i in robot.real_indices] == list(KEEP)
    assert robot.sites["right_elbow_Z"].components == ("fx", "fy", "fz", "mx")
    planner.check_task(task, robot)


def test_urdf_axes_and_the_paper_mapping(task):
    """Up, forward and left of the URDF at q = 0, and the path and load mapped from the
    DH task (paper frame) with them."""
    model = pin.buildModelFromUrdf(str(task.model))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))

    def origin(name):
        return data.oMi[model.getJointId(name)].translation

    up = origin("middle_cervical_Z") - origin("right_ankle_Z")
    left = origin("left_hip_Z") - origin("right_hip_Z")
    ankle = model.getJointId("right_ankle_X")
    forward = data.oMi[ankle].act(model.inertias[ankle].lever) - origin("right_ankle_X")
    forward[1] = 0.0  # the foot's centre of mass, projected on the floor
    for vector, column in ((left, 0), (up, 1), (forward, 2)):
        unit = vector / np.linalg.norm(vector)
        assert unit @ PAPER_TO_URDF[:, column] > 0.99
    assert np.allclose(origin("middle_lumbar_Z"), 0.0)  # L5/S1 = the world origin
    dh = load_task(DH_TASK)
    assert np.allclose(task.path.points, dh.path.points @ PAPER_TO_URDF.T)
    assert np.allclose(task.loads[0].force, PAPER_TO_URDF @ np.array(dh.loads[0].force))
    assert task.loads[0].frame == task.end_effector == "right_hand"
    assert task.loads[0].point == task.point


def test_gravity_points_down(task, robot):
    """The task sets the URDF's gravity along -up (URDF -Y); the weight of the forearm and
    hand then loads the elbow vertically."""
    assert np.allclose(robot.model.gravity.linear, [0.0, -G, 0.0])
    assert task.gravity == (0.0, -G, 0.0)


def test_both_endpoints_reachable(task, postures):
    statics, qs = postures
    for q, target in zip(qs, task.path.points, strict=True):
        assert q is not None
        assert np.all(q >= statics.lower - 1e-9) and np.all(q <= statics.upper + 1e-9)
        assert np.linalg.norm(statics.position(q)[0] - target) < 1e-6


def test_static_elbow_loads_carry_the_pull(task, robot, postures):
    statics, qs = postures
    q = statics.full(qs[0])[None]
    zero = np.zeros_like(q)
    loads = ConstraintLoadSolver(robot, task.loads).solve(q, zero, zero)["right_elbow_Z"]
    force = loads.wrench_world[0, :3]
    assert 400.0 < np.linalg.norm(force) < 650.0
    # Statics of forearm + hand: the elbow holds the 500 N lever and their weight.
    weight = (1.28 + 0.45) * G  # right_lowerarm + right_hand <inertial> masses [kg]
    assert np.allclose(force, [-500.0, weight, 0.0], atol=1e-6)
    # The fictitious joints' forces are the reporting-frame components of that wrench.
    index = {"fx": 0, "fy": 1, "fz": 2, "mx": 3}
    assert np.allclose(loads.values[0], [loads.wrench[0, index[c]] for c in loads.components])
