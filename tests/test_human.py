"""The 21-DOF human model (fictload.models.human, models/human21.yaml) and its lever task."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from helpers import ROOT, table_differences

from fictload import ExternalLoad, StaticAnalysis, load_task, model_from_table
from fictload.models.human import (
    BODY_SEGMENTS,
    DE_LEVA_MALE,
    JOINT_NAMES,
    JOINT_SPECS,
    PAPER_FOREARM_LENGTH,
    human_table,
)
from fictload.robot.dh_io import InertiaWarning, load_table, table_from_dict, table_to_dict
from fictload.robot.fictitious import FictitiousRequest, extend, reporting_frame

MODEL = ROOT / "fictload" / "models" / "human21.yaml"
TASKS = [ROOT / "fictload" / "tasks" / name
         for name in ("human_lever_pull.yaml", "human_lever_pull_energy.yaml")]
ELBOW = FictitiousRequest("elbow_flex", ("fx", "fy", "fz", "mx"), "child")
START, END = np.array([-0.30, 0.10, 0.60]), np.array([-0.30, 0.10, 0.20])


@pytest.fixture(scope="module")
def table():
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)  # real inertias: no triangle warning
        return load_table(MODEL, strict=True)


def _origin(table, name, q=None):
    """World position of DH frame {i} of joint ``name`` (where its link's frame sits)."""
    return table.frames(q)[table.index(name) + 1][:3, 3]


def test_bundled_file_is_the_function_output(table):
    assert table_differences(table, human_table(1.75, 75.0)) == [], \
        "human21.yaml drifted: run scripts/make_human.py"
    again = table_from_dict(table_to_dict(table), strict=True)
    assert table_differences(table, again) == []


def test_21_real_revolute_joints_with_limits_and_sources(table):
    assert table.convention == "standard"
    assert table.dof == 21 and len(table.real_joints) == 21
    assert tuple(table.names) == JOINT_NAMES
    assert np.allclose(table.gravity, [0, -9.81, 0])
    for joint in table.joints:
        spec = JOINT_SPECS[joint.name]
        assert joint.type == "revolute"
        assert joint.lower <= 0.0 <= joint.upper  # the zero posture is inside the ranges
        assert math.isclose(joint.lower, math.radians(spec.lower))
        assert math.isclose(joint.upper, math.radians(spec.upper))
        assert joint.effort == spec.effort > 0
        assert joint.source and "range" in joint.source and "effort" in joint.source
    # the paper's Fig. 14 numbering: q2 torso flexion, q15/q16 shoulder flex/abd, q18 elbow
    assert [table.names[i - 1] for i in (2, 3, 6, 9, 12, 14, 15, 16, 18, 21)] == [
        "spine1_flex", "spine1_rot", "spine2_rot", "spine3_rot", "spine4_rot",
        "clavicle_elev", "shoulder_flex", "shoulder_abd", "elbow_flex", "wrist_flex"]


def test_masses_are_de_leva_fractions(table):
    masses = {j.name: j.mass for j in table.joints}
    for row, segment in BODY_SEGMENTS.items():
        assert math.isclose(masses[row], DE_LEVA_MALE[segment].mass * 75.0, rel_tol=1e-12)
        assert "de Leva 1996" in table.joints[table.index(row)].source
    assert all(m == 0.0 for name, m in masses.items() if name not in BODY_SEGMENTS)
    # trunk (43.46 %) + head and neck (6.94 %) + right upper arm, forearm, hand (4.94 %)
    assert math.isclose(sum(masses.values()), 0.5534 * 75.0, rel_tol=1e-12)
    trunk = sum(DE_LEVA_MALE[k].mass for k in ("lower_trunk", "middle_trunk", "upper_trunk"))
    assert math.isclose(trunk, 0.4346)
    # de Leva forearm + hand = 2.23 % = 1.67 kg at 75 kg, not the paper's 2.2 kg ...
    assert math.isclose(masses["elbow_pron"] + masses["wrist_flex"], 1.6725, rel_tol=1e-12)
    # ... which the override reproduces, inertias scaled with the masses
    paper = human_table(forearm_hand_mass=2.2)
    fore, hand = paper.joints[paper.index("elbow_pron")], paper.joints[paper.index("wrist_flex")]
    assert math.isclose(fore.mass + hand.mass, 2.2)
    assert math.isclose(fore.mass / hand.mass, 1.62 / 0.61)
    ratio = fore.mass / masses["elbow_pron"]
    assert np.allclose(fore.inertia, ratio * table.joints[table.index("elbow_pron")].inertia)


def test_inertias_are_de_leva_radii_in_anatomical_axes(table):
    s = 1.75 / 1.741
    # upper arm at q = 0: world X mediolateral, Y long, Z anteroposterior
    row = table.index("shoulder_rot")
    rot = table.frames()[row + 1][:3, :3]
    world = rot @ table.joints[row].inertia @ rot.T
    seg, m, length = DE_LEVA_MALE["upper_arm"], 0.0271 * 75, 0.2817 * s
    assert np.allclose(world, np.diag([m * (seg.r_trans * length) ** 2,
                                       m * (seg.r_long * length) ** 2,
                                       m * (seg.r_sag * length) ** 2]), rtol=1e-12, atol=1e-15)
    # centre of mass 57.72 % of the upper arm below the shoulder joint centre
    com = table.frames()[row + 1] @ np.append(table.joints[row].com, 1.0)
    assert np.allclose(com[:3], _origin(table, "shoulder_abd") - [0, 0.5772 * length, 0])


def test_lengths_forearm_and_tool(table):
    s = 1.75 / 1.741
    pron = table.joints[table.index("elbow_pron")]
    assert pron.d == PAPER_FOREARM_LENGTH == 0.247  # the paper's "24.7 + q23" cm
    elbow, wrist = _origin(table, "elbow_flex"), _origin(table, "elbow_pron")
    assert math.isclose(np.linalg.norm(wrist - elbow), 0.247, rel_tol=1e-12)
    shoulder = _origin(table, "shoulder_abd")
    assert math.isclose(np.linalg.norm(elbow - shoulder), 0.2817 * s, rel_tol=1e-12)
    assert np.allclose(table.tool_pose()[:3, 3], wrist - [0, 0.08, 0], rtol=0, atol=1e-12)
    # de Leva's own forearm length on request
    de_leva = human_table(forearm_length=None)
    assert math.isclose(de_leva.joints[de_leva.index("elbow_pron")].d, 0.2689 * s)
    # stature scales the geometry
    tall = human_table(height=1.741 * 1.1)
    assert math.isclose(np.linalg.norm(_origin(tall, "shoulder_abd")), 1.1 * np.linalg.norm(
        _origin(human_table(height=1.741), "shoulder_abd")), rel_tol=1e-12)


def test_global_frame_and_zero_posture(table):
    frames = table.frames()
    assert np.allclose(frames[0][:3, 3], 0)  # frame {0} at L5/S1
    assert np.allclose(frames[0][:3, 2], [0, 0, 1])  # first axis: lateral bending about +Z
    spine_top, shoulder = _origin(table, "spine4_flex"), _origin(table, "shoulder_abd")
    assert spine_top[1] > 0.4 and abs(spine_top[0]) < 1e-12  # spine straight up (+Y)
    assert shoulder[1] > 0.35 and shoulder[0] < -0.15  # shoulder above and to the right
    hand = table.tool_pose()[:3, 3]
    assert hand[1] < shoulder[1] - 0.55 and np.allclose(hand[[0, 2]], shoulder[[0, 2]])
    # head and neck above the shoulders, its centre of mass on the midline
    row = table.index("spine4_rot")
    head = frames[row + 1] @ np.append(table.joints[row].com, 1.0)
    assert np.allclose(head[[0, 2]], 0, atol=1e-12) and head[1] > shoulder[1]


@pytest.mark.parametrize("name, direction", [
    ("spine1_flex", [0, 0, 1]),      # flexion: the top of the spine goes forward
    ("spine1_lat", [-1, 0, 0]),      # lateral bending to the right (-X)
    ("shoulder_flex", [0, 0, 1]),    # the hanging arm swings forward
    ("shoulder_abd", [-1, 0, 0]),    # ... or out to the right
    ("clavicle_elev", [0, 1, 0]),    # the shoulder goes up
    ("clavicle_prot", [0, 0, 1]),    # ... or forward
])
def test_positive_senses(table, name, direction):
    q = np.zeros(21)
    q[table.index(name)] = 0.1
    tip = "shoulder_abd" if name.startswith(("spine", "clavicle")) else "elbow_pron"
    moved = _origin(table, tip, q) - _origin(table, tip)
    assert moved @ np.array(direction) > 0.8 * np.linalg.norm(moved) > 0


def test_elbow_fictitious_request_is_table3_like(table):
    frames = table.frames()
    j_frame = reporting_frame(table, "elbow_flex")
    pronation_axis = frames[table.index("elbow_pron")][:3, 2]
    # mx is the one moment neither elbow DOF actuates (my lies along the forearm)
    free = [k for k in "xyz" if abs(j_frame[:3, "xyz".index(k)] @ j_frame[:3, 2]) < 1e-12
            and abs(j_frame[:3, "xyz".index(k)] @ pronation_axis) < 1e-12]
    assert free == ["x"]
    assert abs(abs(j_frame[:3, 1] @ pronation_axis) - 1) < 1e-12
    ext = extend(table, [ELBOW])  # not refused
    fict = ext.fictitious_joints
    assert sorted(j.type for j in fict) == ["prismatic"] * 3 + ["revolute"]
    assert {j.constraint.component for j in fict} == {"fx", "fy", "fz", "mx"}
    assert ext.dof == 25
    assert ext.index("elbow_pron") == ext.index("elbow_flex") + 5
    rng = np.random.default_rng(1)
    for q in (np.zeros(21), rng.uniform([j.lower for j in table.joints],
                                        [j.upper for j in table.joints])):
        qe = np.zeros(ext.dof)
        qe[[ext.index(n) for n in table.names]] = q
        body, ext_frames, orig = ext.body_rows(), ext.frames(qe), table.frames(q)
        assert np.allclose(ext_frames[0], orig[0], rtol=0, atol=1e-12)
        for i, name in enumerate(table.names):
            assert np.allclose(ext_frames[body[ext.index(name)] + 1], orig[i + 1], rtol=0,
                               atol=1e-12), name
        assert np.allclose(ext.tool_pose(qe), table.tool_pose(q), rtol=0, atol=1e-12)
    assert sum(j.mass for j in ext.joints) == pytest.approx(sum(j.mass for j in table.joints))


def test_hand_reaches_both_path_ends_against_the_pull(table):
    robot = model_from_table(table)
    loads = (ExternalLoad("tool", force=(0.0, 0.0, 500.0)),)
    statics = StaticAnalysis(robot, loads, "tool", np.zeros(3), robot.effort)
    seeds = statics.seeds(3)
    for target in (START, END):
        q = statics.ik(target, seeds)
        assert q is not None, f"no posture puts the hand at {target}"
        assert np.linalg.norm(statics.position(q)[0] - target) < 1e-6
        assert np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9)


def test_lever_tasks_load_and_match_the_model(table):
    for path in TASKS:
        task = load_task(path)
        assert task.model == MODEL.resolve()
        assert task.fictitious == (ELBOW,)
        assert task.end_effector == "tool" and task.duration == 2.0
        assert np.allclose(task.path.points, [START, END])
        (load,) = task.loads
        assert load.force == (0.0, 0.0, 500.0) and load.expressed_in == "world"
        assert task.torque_limits is None  # as in the paper's human example
    metabolic = load_task(TASKS[0])
    assert metabolic.cost == "metabolic"
    efforts = np.array([j.effort for j in table.joints])
    assert np.allclose(metabolic.metabolic.maintenance_heat, 1 / efforts, rtol=1e-5)
    assert load_task(TASKS[1]).cost == "energy"
    model_from_table(table, [ELBOW])  # the task's request builds


def test_bad_inputs_are_refused():
    for kwargs in ({"height": 0.0}, {"mass": -1.0}, {"forearm_length": 0.0},
                   {"forearm_hand_mass": float("nan")}):
        with pytest.raises(ValueError, match="positive"):
            human_table(**kwargs)
