"""Tests of fictload.robot.urdf_fictitious: fictitious joints in arbitrary URDFs, and locking.

Oracles are independent of the code under test: the reporting frame J is rebuilt here
from the original URDF (yourdfpy) with Eigen's two-vector quaternion, external loads are
turned into Pinocchio ``fext`` by hand, and the constraint wrench is Pinocchio's
``data.f`` of the ORIGINAL model, moved to J with SE3 algebra.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import PLANAR3R

from fictload import (
    ConversionError,
    ExtensionError,
    ExternalLoad,
    FictitiousRequest,
    ModelError,
    model_from_urdf,
)
from fictload.mechanics.constraints import COMPONENT_INDEX, ConstraintLoadSolver
from fictload.mechanics.verify import Verifier, embed, sine_motion
from fictload.robot.loading import example_robots_dir, load_models
from fictload.robot.urdf_fictitious import (
    add_fictitious,
    add_fictitious_file,
    axis_alignment,
    lock_all_but,
    model_with_fictitious,
    model_with_sites,
    reduce_model,
)

FIVE = {"revolute": ("fx", "fy", "fz", "mx", "my"), "prismatic": ("fx", "fy", "mx", "my", "mz")}
TORSO_RIGHT_ARM = (
    "middle_lumbar_Z", "middle_lumbar_X", "middle_thoracic_Z", "middle_thoracic_X",
    "middle_thoracic_Y", "right_clavicle_joint_X", "right_shoulder_Z", "right_shoulder_X",
    "right_shoulder_Y", "right_elbow_Z", "right_elbow_Y", "right_wrist_Z", "right_wrist_X",
)


def _robots_directory() -> Path:
    try:
        return example_robots_dir()
    except FileNotFoundError:
        pytest.skip("example-robot-data URDFs not found", allow_module_level=True)


ROBOTS = _robots_directory()
URDFS = {
    "panda": ROBOTS / "panda_description" / "urdf" / "panda.urdf",
    "ur5": ROBOTS / "ur_description" / "urdf" / "ur5_robot.urdf",
    "human": ROBOTS / "human_description" / "robots" / "human.urdf",
}

# A chain with a general origin and axis at every joint (axes tilted, -z, -x), a mesh.
_INERTIAL = ('<inertial><origin xyz="0.05 -0.02 0.1" rpy="0.2 0.1 -0.3"/><mass value="{m}"/>'
             '<inertia ixx="0.3" ixy="0.01" ixz="-0.02" iyy="0.25" iyz="0.03" izz="0.2"/>'
             '</inertial>')
_JOINT = ('<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
          '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
          '<limit lower="-1" upper="1" effort="50" velocity="2"/></joint>')


def _general_urdf(second_type: str = "prismatic") -> str:
    links = "".join(f'<link name="{n}">{_INERTIAL.format(m=m)}</link>'
                    for n, m in (("l1", 2.0), ("l2", 1.5), ("l3", 1.0)))
    joints = "".join([
        _JOINT.format(n="tilted", t="revolute", p="base", c="l1", xyz="0.1 -0.2 0.3",
                      rpy="0.4 -0.7 1.1", axis="0.3 -0.5 0.8"),
        _JOINT.format(n="minus_z", t=second_type, p="l1", c="l2", xyz="0.2 0.05 -0.1",
                      rpy="2.0 0.3 -1.2", axis="0 0 -1"),
        _JOINT.format(n="minus_x", t="revolute", p="l2", c="l3", xyz="-0.3 0.1 0.2",
                      rpy="-0.5 1.2 0.4", axis="-1 0 0"),
    ])
    mesh = ('<link name="base"><visual><geometry><mesh filename="package://demo/base.stl"/>'
            '</geometry></visual></link>')
    return f'<robot name="general">{mesh}{links}{joints}</robot>'


@pytest.fixture(scope="module")
def general_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("urdf") / "general.urdf"
    path.write_text(_general_urdf())
    return path


def _path(robot: str, general_path: Path) -> Path:
    return general_path if robot == "general" else URDFS[robot]


# (robot, joint, components, side, loaded link beyond the joint)
CASES = [
    ("general", "tilted", (), "child", "l3"),
    ("general", "tilted", ("my", "fx"), "parent", "l2"),
    ("general", "minus_z", (), "parent", "l3"),
    ("general", "minus_z", ("mz", "fy"), "child", "l2"),
    ("general", "minus_x", ("fz",), "child", "l3"),
    ("panda", "panda_joint4", (), "child", "panda_hand"),
    ("panda", "panda_joint7", ("mx", "fy"), "parent", "panda_link7"),
    ("panda", "panda_finger_joint2", (), "child", "panda_rightfinger"),
    ("panda", "panda_finger_joint1", ("fx", "mz"), "parent", "panda_leftfinger"),
    ("ur5", "elbow_joint", (), "child", "wrist_3_link"),
    ("ur5", "shoulder_lift_joint", ("fz", "mx"), "parent", "forearm_link"),
    ("human", "right_elbow_Z", (), "child", "right_hand"),
    ("human", "right_elbow_Z", (), "parent", "right_lowerarm"),
    ("human", "right_elbow_Y", ("fx", "my"), "child", "right_hand"),
    ("human", "right_elbow_Y", (), "parent", "right_hand"),
    ("human", "middle_lumbar_Z", ("fz", "my"), "child", "right_hand"),  # axis -z
]
CASE_IDS = [f"{r}-{j}-{','.join(c) or 'all'}-{s}" for r, j, c, s, _ in CASES]


def _random_state(nv: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, nv), rng.uniform(-2, 2, nv), rng.uniform(-3, 3, nv)


# --------------------------------------------------------------------------------------
# Independent oracle
# --------------------------------------------------------------------------------------


def _alignment(axis: np.ndarray) -> np.ndarray:
    """Smallest rotation z -> axis, by Eigen (pi about x for -z)."""
    axis = axis / np.linalg.norm(axis)
    if np.allclose(axis, [0, 0, -1]):
        return np.diag([1.0, -1.0, -1.0])
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0, 1]), axis).matrix()


def _direct(path: Path, joint: str, side: str, load: ExternalLoad, q: np.ndarray,
            v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Original model's torques and the wrench in J from its data.f, shapes (nv,), (6,)."""
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    fid = model.getFrameId(load.frame)
    jid_load = model.frames[fid].parentJoint
    point = data.oMf[fid].act(np.asarray(load.point))
    force, moment = np.asarray(load.force), np.asarray(load.moment)
    fext = pin.StdVec_Force([pin.Force.Zero() for _ in range(model.njoints)])
    # World-axis wrench about the world origin, acting ON the body, to the joint frame.
    fext[jid_load] = data.oMi[jid_load].actInv(pin.Force(force, np.cross(point, force)
                                                         + moment))
    tau = pin.rnea(model, data, q, v, a, fext).copy()

    spec = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    urdf_joint = spec.joint_map[joint]
    parent = data.oMf[model.getFrameId(urdf_joint.parent)]
    axis = np.asarray(urdf_joint.axis, float)
    j_frame = parent * pin.SE3(urdf_joint.origin) * pin.SE3(_alignment(axis), np.zeros(3))
    jid = model.getJointId(joint)
    if side == "child":
        value = q[model.idx_vs[jid]]
        motion = (pin.SE3(pin.utils.rotate("z", value), np.zeros(3))
                  if urdf_joint.type == "revolute"
                  else pin.SE3(np.eye(3), np.array([0.0, 0.0, value])))
        j_frame = j_frame * motion
    wrench = (j_frame.inverse() * data.oMi[jid]).act(data.f[jid]).vector
    return tau, wrench


# --------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("axis", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (0, -1, 0),
                                  (0.3, -0.5, 0.8), (1e-9, 0, -1)])
def test_alignment_is_the_smallest_rotation_onto_the_axis(axis: tuple[float, ...]) -> None:
    rot = axis_alignment(axis)
    unit = np.asarray(axis, float) / np.linalg.norm(axis)
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-15)
    assert np.isclose(np.linalg.det(rot), 1.0)
    assert np.allclose(rot[:, 2], unit, atol=1e-15)
    angle = np.linalg.norm(pin.log3(rot))
    assert np.isclose(angle, np.arccos(np.clip(unit[2], -1, 1)), atol=1e-7)
    if axis == (0, 0, -1):  # the angle-pi case: about x by convention
        assert np.array_equal(rot, np.diag([1.0, -1.0, -1.0]))


# --------------------------------------------------------------------------------------
# The extended model
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize(("robot", "joint", "components", "side", "link"), CASES, ids=CASE_IDS)
def test_extended_model_keeps_every_original_link_pose(
        robot: str, joint: str, components: tuple[str, ...], side: str, link: str,
        general_path: Path) -> None:
    path = _path(robot, general_path)
    request = FictitiousRequest(joint, components, side)
    text, (site,) = add_fictitious(path, [request])
    # yourdfpy reads it back (scene graph too) and finds nothing wrong.
    reread = yourdfpy.URDF.load(io.BytesIO(text.encode()), load_meshes=False)
    assert reread.validate()
    original = model_from_urdf(path)
    extended = model_with_fictitious(path, [request])
    joint_type = original.model.joints[original.model.getJointId(joint)].shortname()
    assert site.joint_type == ("prismatic" if "P" in joint_type[10:] else "revolute")
    wanted = components or FIVE[site.joint_type]
    assert extended.sites[joint].components == tuple(wanted)
    assert extended.nv == original.nv + len(wanted)
    assert [extended.names[i] for i in extended.real_indices] == list(original.names)
    assert [r.name for r in extended.fictitious] == [f"{joint}_fict_{c}" for c in wanted]
    assert np.all(extended.lower[extended.fictitious_indices] == 0)
    assert np.all(extended.upper[extended.fictitious_indices] == 0)
    # Same mass, and every original link where it was.
    data0, data1 = original.model.createData(), extended.model.createData()
    links = [f.name for f in original.model.frames if f.type == pin.FrameType.BODY]
    assert np.isclose(pin.computeTotalMass(original.model), pin.computeTotalMass(extended.model),
                      rtol=1e-14)
    for seed in range(4):
        q, _, _ = _random_state(original.nv, seed)
        pin.framesForwardKinematics(original.model, data0, q)
        pin.framesForwardKinematics(extended.model, data1, embed(extended, q[None])[0])
        for name in links:
            before = data0.oMf[original.model.getFrameId(name)].homogeneous
            after = data1.oMf[extended.model.getFrameId(name)].homogeneous
            np.testing.assert_allclose(after, before, rtol=0, atol=1e-12, err_msg=name)


@pytest.mark.parametrize(("robot", "joint", "components", "side", "link"), CASES, ids=CASE_IDS)
def test_fictitious_torques_equal_the_original_transmitted_wrench(
        robot: str, joint: str, components: tuple[str, ...], side: str, link: str,
        general_path: Path) -> None:
    path = _path(robot, general_path)
    extended = model_with_fictitious(path, [FictitiousRequest(joint, components, side)])
    load = ExternalLoad(link, point=(0.02, -0.03, 0.05), force=(12.0, -7.0, 25.0),
                        moment=(1.5, 0.4, -2.0), expressed_in="world")
    solver = ConstraintLoadSolver(extended, [load])
    n_real = len(extended.real_indices)
    for seed in range(3):
        q, v, a = _random_state(n_real, 10 + seed)
        tau0, wrench0 = _direct(path, joint, side, load, q, v, a)
        big = [embed(extended, x[None]) for x in (q, v, a)]
        tau1 = solver.dynamics.torques(*big)[0]
        got = solver.solve(*big)[joint]
        scale = max(1.0, np.abs(tau0).max(), np.abs(wrench0).max())
        cols = [COMPONENT_INDEX[c] for c in got.components]
        assert np.abs(tau1[extended.real_indices] - tau0).max() / scale < 1e-9
        assert np.abs(got.values[0] - wrench0[cols]).max() / scale < 1e-9
        assert np.abs(got.wrench[0] - wrench0).max() / scale < 1e-9


def test_model_with_sites_reports_the_same_wrench_as_the_fictitious_joints() -> None:
    request = "elbow_joint:fx,fy,mx:parent"
    original = model_with_sites(URDFS["ur5"], [request])
    extended = model_with_fictitious(URDFS["ur5"], [request])
    assert original.nv == 6 and not original.fictitious
    assert original.sites["elbow_joint"].index == 2
    load = ExternalLoad("tool0", force=(0.0, 30.0, -40.0))
    q, v, a = _random_state(6, 3)
    ref = ConstraintLoadSolver(original, [load]).solve(q, v, a)["elbow_joint"]
    got = ConstraintLoadSolver(extended, [load]).solve(
        *(embed(extended, x[None]) for x in (q, v, a)))["elbow_joint"]
    np.testing.assert_allclose(got.values[0], ref.wrench[0, [0, 1, 3]], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(got.frames, ref.frames, atol=1e-13)


def test_verifier_passes_on_ur5_child_side() -> None:
    request = "wrist_1_joint"
    original = model_with_sites(URDFS["ur5"], [request])
    extended = model_with_fictitious(URDFS["ur5"], [request])
    loads = [ExternalLoad("wrist_3_link", point=(0, 0.05, 0), force=(5.0, 0.0, -20.0))]
    motion = sine_motion(original.lower, original.upper, 0.5, seed=1)
    checks = Verifier(original, extended, loads).run(motion, 0.5, samples=9, replay=False)
    assert all(c.passed for c in checks), [c.line() for c in checks]


def test_written_urdf_keeps_meshes_mimic_and_transmissions() -> None:
    panda, _ = add_fictitious(URDFS["panda"], ["panda_finger_joint2"])
    ur5, _ = add_fictitious(URDFS["ur5"], ["elbow_joint::parent"])
    for text, path in ((panda, URDFS["panda"]), (ur5, URDFS["ur5"])):
        before = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                    filename_handler=lambda name: name)
        after = yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False,
                                   load_meshes=False, filename_handler=lambda name: name)

        def meshes(urdf: yourdfpy.URDF) -> list[str]:
            return sorted(g.geometry.mesh.filename for link in urdf.robot.links
                          for g in link.visuals + link.collisions if g.geometry.mesh)

        assert meshes(after) == meshes(before) and meshes(before)
        assert all(m.startswith("package://") for m in meshes(after))
    assert '<mimic joint="panda_finger_joint1"' in panda
    assert ur5.count("<transmission") == 6 and "<gazebo>" in ur5


def test_add_fictitious_accepts_text_and_objects_without_changing_them() -> None:
    text = URDFS["ur5"].read_text()
    urdf = yourdfpy.URDF.load(str(URDFS["ur5"]), build_scene_graph=False, load_meshes=False)
    n_joints = len(urdf.robot.joints)
    from_text, _ = add_fictitious(text, ["elbow_joint:fx"])
    from_object, sites = add_fictitious(urdf, ["elbow_joint:fx"])
    from_name, _ = add_fictitious(str(URDFS["ur5"]), ["elbow_joint:fx"])
    assert from_name == from_text
    assert len(urdf.robot.joints) == n_joints  # the caller's robot is untouched
    assert 'name="elbow_joint_fict_fx"' in from_text and 'name="elbow_joint_fict_fx"' in from_object
    assert sites[0].parent_link == "upper_arm_link"
    np.testing.assert_allclose(sites[0].offset[:3, 2], [0, 1, 0], atol=1e-15)  # J's z = axis


# --------------------------------------------------------------------------------------
# Locking
# --------------------------------------------------------------------------------------


def test_human_reduced_to_torso_and_right_arm() -> None:
    lock = lock_all_but(model_from_urdf(URDFS["human"]), TORSO_RIGHT_ARM)
    assert len(lock) == 36 - 13
    reduced = model_with_fictitious(URDFS["human"], ["right_elbow_Z"], keep=TORSO_RIGHT_ARM)
    assert [reduced.names[i] for i in reduced.real_indices] == list(TORSO_RIGHT_ARM)
    assert reduced.nv == 13 + 5
    site = reduced.sites["right_elbow_Z"]
    assert site.index == reduced.names.index("right_elbow_Z") == 9
    assert [r.row for r in site.rows] == [10, 11, 12, 13, 14]
    assert reduced.effort[reduced.names.index("right_wrist_X")] == 100.0
    assert np.isinf(reduced.effort[10])
    # The reduced URDF text (locked joints fixed) builds the same model.
    rebuilt = pin.buildModelFromXML(reduced.urdf)
    assert list(rebuilt.names)[1:] == list(reduced.names)
    q, v, a = _random_state(reduced.nv, 5)
    q[reduced.fictitious_indices] = 0
    np.testing.assert_allclose(pin.rnea(rebuilt, rebuilt.createData(), q, v, a),
                               pin.rnea(reduced.model, reduced.model.createData(), q, v, a),
                               rtol=1e-12, atol=1e-10)


def test_reduction_matches_the_full_model_at_the_reference() -> None:
    full = model_with_fictitious(URDFS["human"], ["right_elbow_Y::parent"])
    lock = lock_all_but(full, TORSO_RIGHT_ARM)
    reference = {"right_hip_X": 0.4, "left_shoulder_Z": -0.7, "middle_cervical_Y": 0.3}
    reduced = reduce_model(full, lock, reference=reference)
    load = ExternalLoad("right_hand", force=(0.0, 10.0, -30.0))
    q, v, a = _random_state(reduced.nv, 7)
    for x in (q, v, a):
        x[reduced.fictitious_indices] = 0
    q_full, v_full, a_full = np.zeros(full.nv), np.zeros(full.nv), np.zeros(full.nv)
    kept = [full.names.index(n) for n in reduced.names]
    q_full[kept], v_full[kept], a_full[kept] = q, v, a
    for name, value in reference.items():
        q_full[full.names.index(name)] = value
    got = ConstraintLoadSolver(reduced, [load]).solve(q, v, a)["right_elbow_Y"]
    ref = ConstraintLoadSolver(full, [load]).solve(q_full, v_full, a_full)["right_elbow_Y"]
    np.testing.assert_allclose(got.values, ref.values, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(got.frames, ref.frames, atol=1e-12)
    tau = ConstraintLoadSolver(reduced, [load]).dynamics.torques(q[None], v[None], a[None])
    tau_full = ConstraintLoadSolver(full, [load]).dynamics.torques(
        q_full[None], v_full[None], a_full[None])
    np.testing.assert_allclose(tau[0], tau_full[0, kept], rtol=1e-10, atol=1e-9)
    # A locked link sits where the full model puts it at the reference.
    data_r, data_f = reduced.model.createData(), full.model.createData()
    pin.framesForwardKinematics(reduced.model, data_r, q)
    pin.framesForwardKinematics(full.model, data_f, q_full)
    for link in ("left_hand", "right_foot", "middle_head"):
        np.testing.assert_allclose(data_r.oMf[reduced.model.getFrameId(link)].homogeneous,
                                   data_f.oMf[full.model.getFrameId(link)].homogeneous,
                                   atol=1e-12)


def test_verifier_passes_on_human_torso_and_right_arm() -> None:
    request = "right_elbow_Z"
    original = model_with_sites(URDFS["human"], [request], keep=TORSO_RIGHT_ARM)
    extended = model_with_fictitious(URDFS["human"], [request], keep=TORSO_RIGHT_ARM)
    assert original.nv == 13 and extended.nv == 18
    loads = [ExternalLoad("right_hand", point=(0.0, -0.05, 0.0), force=(0.0, 0.0, -50.0))]
    motion = sine_motion(original.lower, original.upper, 0.5, seed=2)
    checks = Verifier(original, extended, loads).run(motion, 0.5, samples=11)
    assert {c.name for c in checks} == {"torques", "oracle", "replay", "balance", "dae"}
    assert all(c.passed for c in checks), [c.line() for c in checks]


def test_reduce_model_works_on_dh_table_models() -> None:
    table = PLANAR3R
    full, _ = load_models(table, [FictitiousRequest("j3", ("fx", "fy"), "child")])
    reduced = reduce_model(full, ["j1"], reference={"j1": 0.3})
    assert reduced.table is None
    assert [reduced.names[i] for i in reduced.real_indices] == ["j2", "j3"]
    assert reduced.sites["j3"].index == full.sites["j3"].index - 1
    q_full = np.array([0.3, 0.5, -0.4, 0.0, 0.0])[: full.nv]
    v_full = np.array([0.0, 0.7, 0.2, 0.0, 0.0])[: full.nv]
    keep = [full.names.index(n) for n in reduced.names]
    ref = ConstraintLoadSolver(full).solve(q_full, v_full, v_full)["j3"]
    got = ConstraintLoadSolver(reduced).solve(q_full[keep], v_full[keep], v_full[keep])["j3"]
    np.testing.assert_allclose(got.values, ref.values, rtol=1e-10, atol=1e-10)
    assert np.allclose(reduced.model.gravity.linear, [0, -9.81, 0])


# --------------------------------------------------------------------------------------
# Files and errors
# --------------------------------------------------------------------------------------


def test_add_fictitious_file_writes_a_loadable_urdf(tmp_path: Path) -> None:
    out = tmp_path / "human_fict.urdf"
    text = add_fictitious_file(URDFS["human"], ["right_elbow_Z:fx,fy"], out,
                               keep=TORSO_RIGHT_ARM)
    assert out.read_text() == text
    written = model_from_urdf(out)
    assert written.nv == 15 and "right_elbow_Z_fict_fy" in written.names


@pytest.mark.parametrize(("request_text", "error", "words"), [
    ("elbow_jont", ExtensionError, ["no joint 'elbow_jont'", "did you mean 'elbow_joint'"]),
    ("elbow_joint:fq", ExtensionError, ["unknown component 'fq'"]),
    ("elbow_joint:mz", ExtensionError, ["mz", "itself actuates", "not a constraint load"]),
    ("ee_fixed_joint", ExtensionError, ["ee_fixed_joint is fixed"]),
    ("elbow_joint:fx:sideways", ExtensionError, ["unknown frame 'sideways'"]),
])
def test_bad_requests_are_refused(request_text: str, error: type, words: list[str]) -> None:
    with pytest.raises(error) as info:
        add_fictitious(URDFS["ur5"], [request_text])
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_prismatic_actuated_component_and_duplicates_are_refused() -> None:
    with pytest.raises(ExtensionError, match="fz at joint panda_finger_joint1 is what the "
                                              "prismatic joint itself actuates"):
        add_fictitious(URDFS["panda"], ["panda_finger_joint1:fz"])
    with pytest.raises(ExtensionError, match="requested twice"):
        add_fictitious(URDFS["panda"], ["panda_joint1:fx", "panda_joint1:fy"])


def test_continuous_joint_is_refused_by_name() -> None:
    text = _general_urdf().replace('name="tilted" type="revolute"',
                                   'name="tilted" type="continuous"')
    with pytest.raises(ExtensionError, match="joint tilted is continuous"):
        add_fictitious(text, ["tilted"], source="general.urdf")


def test_unparsable_urdf_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ConversionError, match=r"broken\.urdf: not a valid URDF"):
        model_with_fictitious(bad, ["j"])
    not_robot = tmp_path / "other.urdf"
    not_robot.write_text("<sdf/>")
    with pytest.raises(ConversionError, match=r"other\.urdf: .*<sdf>"):
        add_fictitious_file(not_robot, ["j"])
    with pytest.raises(ConversionError, match=r"missing\.urdf: cannot read"):
        model_with_fictitious(tmp_path / "missing.urdf", ["j"])
    with pytest.raises(ConversionError, match="neither URDF text nor an existing file"):
        add_fictitious("no/such/file.urdf", ["j"])


def test_lock_errors(tmp_path: Path) -> None:
    out = tmp_path / "never.urdf"
    with pytest.raises(ExtensionError, match="right_elbow_Z, which is locked"):
        add_fictitious_file(URDFS["human"], ["right_elbow_Z"], out, lock=["right_elbow_Z"])
    assert not out.exists()
    with pytest.raises(ModelError, match=r"no such joint.*did you mean 'right_elbow_"):
        model_with_fictitious(URDFS["human"], [], lock=["right_elbow_X"])
    with pytest.raises(ModelError, match="cannot keep joint 'right_wrist'"):
        model_with_fictitious(URDFS["human"], [], keep=["right_wrist"])
    full = model_with_fictitious(URDFS["human"], ["right_elbow_Z:fx"])
    with pytest.raises(ModelError, match="is fictitious"):
        reduce_model(full, ["right_elbow_Z_fict_fx"])
    with pytest.raises(ModelError, match="not locked"):
        reduce_model(full, ["left_knee_Z"], reference={"right_knee_Z": 0.1})
    with pytest.raises(ModelError, match="not both"):
        reduce_model(full, ["left_knee_Z"], keep=TORSO_RIGHT_ARM)
