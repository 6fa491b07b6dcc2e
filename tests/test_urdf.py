"""DH -> URDF conversion: yourdfpy and Pinocchio read it back with the table's kinematics,
inertias and dynamics; fictitious torques are the constraint wrenches of the original."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers import PLANAR3R, expected_reporting_frame, extended_q, motion
from hypothesis import given
from hypothesis import strategies as st
from lxml import etree
from oracles import newton_euler, newton_euler_wrenches, planar_gravity, wrench_in_frame
from scipy.spatial.transform import Rotation
from strategies import PROPERTY, dh_tables, joint_values, requests_for

from fictload import (
    ConversionError,
    DHJoint,
    DHTable,
    ExtensionError,
    FictitiousRequest,
    extend,
    load_table,
    model_from_table,
    parse_request,
)
from fictload.robot.urdf import UNLIMITED, table_to_urdf_string, write_urdf

_AXIS = {"x": 0, "y": 1, "z": 2}


def _realisable(table: DHTable, requests: list[FictitiousRequest]) -> list[FictitiousRequest]:
    out = []
    for request in requests:
        try:
            extend(table, [request])
        except ExtensionError:
            request = FictitiousRequest(request.at, (), request.frame)
        out.append(request)
    return out


@st.composite
def original_and_requests(draw):
    table = draw(dh_tables())
    return table, _realisable(table, draw(requests_for(table)))


@st.composite
def any_tables(draw):
    """Original tables half of the time, extended ones otherwise."""
    table, requests = draw(original_and_requests())
    return extend(table, requests) if draw(st.booleans()) else table


def _rand(data, n: int, scale: float = 1.0) -> np.ndarray:
    return np.array(data.draw(st.lists(st.floats(-scale, scale), min_size=n, max_size=n)))


def _se3(matrix: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(matrix, dtype=float))


def _chain_poses(robot: yourdfpy.URDF, cfg: dict[str, float]) -> dict[str, np.ndarray]:
    """World pose of every link from yourdfpy's parsed joints (origin, axis, type).

    Used besides ``get_transform`` because trimesh's scene graph snaps transforms within
    1e-8 of identity (and ignores updates smaller than 1e-8), so the scene graph alone can
    only be trusted to ~1e-8.
    """
    poses = {"world": np.eye(4)}
    pending = list(robot.robot.joints)
    while pending:
        joint = next(j for j in pending if j.parent in poses)
        pending.remove(joint)
        local = np.eye(4)
        q = cfg.get(joint.name, 0.0)
        if joint.type == "revolute":
            local[:3, :3] = Rotation.from_rotvec(np.asarray(joint.axis) * q).as_matrix()
        elif joint.type == "prismatic":
            local[:3, 3] = np.asarray(joint.axis) * q
        else:
            assert joint.type == "fixed", joint.type
        poses[joint.child] = poses[joint.parent] @ joint.origin @ local
    return poses


def _bodies(table: DHTable) -> list[tuple[str, np.ndarray]]:
    """(link name, frame index) of base_link and every ``<joint>_link``."""
    out = [("base_link", 0)]
    body_rows = table.body_rows()
    out += [(table.link_name(r), r + 1) for r in range(table.dof) if body_rows[r] == r]
    return out


# --------------------------------------------------------------------------------------
# Loading and kinematics
# --------------------------------------------------------------------------------------


@PROPERTY
@given(table=any_tables(), data=st.data())
def test_urdf_loads_and_both_readers_reproduce_the_dh_frames(table, data):
    q = data.draw(joint_values(table))
    frames = table.frames(q)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_urdf(table, Path(tmp) / "robot.urdf")
        text = path.read_text()
        robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    assert text == table_to_urdf_string(table)
    assert robot.actuated_joint_names == table.names
    cfg = dict(zip(table.names, q, strict=True))
    robot.update_cfg(cfg)
    parsed = _chain_poses(robot, cfg)

    model = pin.buildModelFromXML(text)
    assert model.nq == model.nv == table.dof  # no continuous joints (nq = 2 each)
    pdata = model.createData()
    pin.framesForwardKinematics(model, pdata, q)

    expected = [*_bodies(table), ("tool", None)]
    assert len({name for name, _ in expected}) == len(expected)
    for name, index in expected:
        pose = table.tool_pose(q) if index is None else frames[index]
        from_pin = pdata.oMf[model.getFrameId(name)].homogeneous
        assert np.allclose(parsed[name], pose, rtol=0, atol=1e-9), f"yourdfpy {name}"
        scene = robot.get_transform(name, "world")  # trimesh graph: ~1e-8 (see above)
        assert np.allclose(scene, pose, rtol=0, atol=1e-7), f"yourdfpy scene {name}"
        assert np.allclose(from_pin, pose, rtol=0, atol=1e-9), f"pinocchio {name}"


@PROPERTY
@given(table=any_tables())
def test_joint_types_limits_names_and_gravity_comment(table):
    text = table_to_urdf_string(table)
    root = etree.fromstring(text.encode())
    movable = [j for j in root.iter("joint") if j.get("type") != "fixed"]
    assert [j.get("name") for j in movable] == table.names
    for element, joint in zip(movable, table.joints, strict=True):
        assert element.get("type") == joint.type  # never "continuous"
        limit = element.find("limit")
        assert float(limit.get("lower")) == joint.lower
        assert float(limit.get("upper")) == joint.upper
        effort = float(limit.get("effort"))
        assert effort == (joint.effort if joint.effort is not None else UNLIMITED)
        if joint.fictitious:
            assert float(limit.get("lower")) == float(limit.get("upper")) == 0.0
    comments = " ".join(c.text for c in root.iter(etree.Comment))
    g = ", ".join(f"{v:g}" for v in table.gravity)
    assert "gravity" in comments and f"[{g}]" in comments
    assert root.find("gravity") is None
    rm = model_from_table(table)
    assert np.array_equal(rm.model.gravity.linear, table.gravity)
    assert np.allclose(rm.model.gravity.angular, 0)
    assert rm.model.nq == rm.model.nv == table.dof
    assert np.array_equal(rm.lower, [j.lower for j in table.joints])
    assert np.array_equal(rm.upper, [j.upper for j in table.joints])
    assert np.array_equal(rm.model.lowerPositionLimit, rm.lower)
    assert np.array_equal(rm.model.upperPositionLimit, rm.upper)
    fict = [i for i, j in enumerate(table.joints) if j.fictitious]
    assert rm.fictitious_indices.tolist() == fict
    assert rm.real_indices.tolist() == [i for i in range(table.dof) if i not in fict]


def test_planar3r_urdf_names_and_comment():
    table = load_table(PLANAR3R)
    text = table_to_urdf_string(extend(table, [parse_request("j3:fx,fy")]))
    assert "gravity: [0, -9.81, 0]" in text
    root = etree.fromstring(text.encode())
    links = {link.get("name") for link in root.iter("link")}
    assert {"world", "base_link", "j1_link", "j2_link", "j3_link", "tool"} <= links
    joints = {j.get("name"): j.get("type") for j in root.iter("joint")}
    assert joints["j3_fict_fx"] == joints["j3_fict_fy"] == "prismatic"
    assert joints["j1"] == "revolute"
    # the body of link 3 is on j3_link, which is the child of the last fictitious row
    j3_link = next(link for link in root.iter("link") if link.get("name") == "j3_link")
    assert float(j3_link.find("inertial/mass").get("value")) == 10.0


# --------------------------------------------------------------------------------------
# Inertial parameters
# --------------------------------------------------------------------------------------


@PROPERTY
@given(table=any_tables(), data=st.data())
def test_pinocchio_masses_coms_and_inertias_equal_the_table(table, data):
    model = pin.buildModelFromXML(table_to_urdf_string(table))
    total = sum(j.mass for j in table.joints)
    assert math.isclose(pin.computeTotalMass(model), total, rel_tol=1e-12, abs_tol=1e-12)
    for row, joint in enumerate(table.joints):
        jid = model.getJointId(joint.name)
        assert jid == row + 1
        # The URDF parser lumps the (fixed-joint) link onto joint `row`; express the
        # table's body, given in DH frame {row+1}, in that joint's frame.
        placement = model.frames[model.getFrameId(table.link_name(row))].placement
        assert model.frames[model.getFrameId(table.link_name(row))].parentJoint == jid
        expected = placement.act(pin.Inertia(joint.mass, joint.com, joint.inertia))
        actual = model.inertias[jid]
        assert math.isclose(actual.mass, joint.mass, rel_tol=1e-12, abs_tol=1e-15)
        if joint.mass > 0:
            assert np.allclose(actual.lever, expected.lever, rtol=0, atol=1e-12)
        assert np.allclose(actual.inertia, expected.inertia, rtol=0, atol=1e-12)
    q = data.draw(joint_values(table))
    if total > 0:
        frames = table.frames(q)
        com = sum(j.mass * (frames[i + 1][:3, :3] @ j.com + frames[i + 1][:3, 3])
                  for i, j in enumerate(table.joints)) / total
        pdata = model.createData()
        assert np.allclose(pin.centerOfMass(model, pdata, q), com, rtol=0, atol=1e-9)


# --------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------


@PROPERTY
@given(table=dh_tables(), data=st.data())
def test_rnea_equals_independent_newton_euler(table, data):
    q = data.draw(joint_values(table))
    v, a = _rand(data, table.dof, 2.0), _rand(data, table.dof, 3.0)
    rm = model_from_table(table)
    tau = pin.rnea(rm.model, rm.model.createData(), q, v, a)
    expected = newton_euler(table, q, v, a)
    scale = 1.0 + np.abs(expected).max()
    assert np.allclose(tau, expected, rtol=0, atol=1e-10 * scale)
    # gravity comes from the table: flipping it changes the static torques
    g_only = pin.rnea(rm.model, rm.model.createData(), q, np.zeros_like(q), np.zeros_like(q))
    assert np.allclose(g_only, newton_euler(table, q, 0 * v, 0 * a), rtol=0,
                       atol=1e-10 * scale)
    assert np.allclose(-g_only, newton_euler(table, q, 0 * v, 0 * a, -table.gravity),
                       rtol=0, atol=1e-10 * scale)


def _planar(lengths, masses, com_along) -> DHTable:
    joints = tuple(
        DHJoint(f"j{i + 1}", a=length, mass=m, com=np.array([c - length, 0, 0]),
                inertia=np.diag([0.0, m * length ** 2 / 12, m * length ** 2 / 12]))
        for i, (length, m, c) in enumerate(zip(lengths, masses, com_along, strict=True)))
    return DHTable(name="planar", convention="standard", joints=joints,
                   gravity=np.array([0.0, -9.81, 0.0]))


def test_planar3r_gravity_torques_closed_form():
    table = load_table(PLANAR3R)
    rm = model_from_table(table)
    for q in ([0, 0, 0], [0.3, -0.7, 1.1], [math.pi / 2, 0, 0], [-2.0, 2.5, -0.4]):
        q = np.array(q, dtype=float)
        tau = pin.rnea(rm.model, rm.model.createData(), q, np.zeros(3), np.zeros(3))
        expected = planar_gravity(q, [1, 1, 1], [10, 10, 10], [0.5, 0.5, 0.5])
        assert np.allclose(tau, expected, rtol=0, atol=1e-10)
    # stretched horizontally: m g (0.5 + 1.5 + 2.5), m g (0.5 + 1.5), m g 0.5
    assert np.allclose(planar_gravity([0, 0, 0], [1] * 3, [10] * 3, [0.5] * 3),
                       [441.45, 196.2, 49.05])


@PROPERTY
@given(n=st.sampled_from((2, 3)), data=st.data())
def test_planar_gravity_closed_form_random_arms(n, data):
    lengths = data.draw(st.lists(st.floats(0.1, 2.0), min_size=n, max_size=n))
    masses = data.draw(st.lists(st.floats(0.1, 20.0), min_size=n, max_size=n))
    fractions = data.draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n))
    com_along = [f * length for f, length in zip(fractions, lengths, strict=True)]
    table = _planar(lengths, masses, com_along)
    q = _rand(data, n, math.pi)
    rm = model_from_table(table)
    tau = pin.rnea(rm.model, rm.model.createData(), q, np.zeros(n), np.zeros(n))
    expected = planar_gravity(q, lengths, masses, com_along)
    assert np.allclose(tau, expected, rtol=0, atol=1e-9)
    assert np.allclose(newton_euler(table, q, np.zeros(n), np.zeros(n)), expected, atol=1e-9)


@PROPERTY
@given(case=original_and_requests(), data=st.data())
def test_fictitious_torques_are_the_constraint_wrenches(case, data):
    original, requests = case
    q = data.draw(joint_values(original))
    v, a = _rand(data, original.dof, 2.0), _rand(data, original.dof, 3.0)

    plain = model_from_table(original)
    pdata = plain.model.createData()
    tau = pin.rnea(plain.model, pdata, q, v, a)
    pin.forwardKinematics(plain.model, pdata, q)  # rnea leaves data.oMi alone; data.f stays
    wrenches = newton_euler_wrenches(original, q, v, a)

    rm = model_from_table(original, requests)
    ext = rm.table
    assert ext.names == extend(original, requests).names
    qe, ve, ae = (extended_q(original, ext, x) for x in (q, v, a))
    edata = rm.model.createData()
    tau_e = pin.rnea(rm.model, edata, qe, ve, ae)
    scale = 1.0 + np.abs(tau).max() + max(np.abs(w).max() for w in wrenches)
    atol = 1e-9 * scale

    assert np.allclose(tau_e[rm.real_indices], tau, rtol=0, atol=atol)
    assert np.allclose(tau_e, newton_euler(ext, qe, ve, ae), rtol=0, atol=atol)
    pin.framesForwardKinematics(rm.model, edata, qe)
    sides = {r.at: r.frame for r in requests}
    assert set(rm.sites) == set(sides)
    for row in rm.fictitious:
        i = original.index(row.joint)
        j_pose = expected_reporting_frame(original, row.joint, q, row.frame)
        # Pinocchio's transmitted wrench across the ORIGINAL joint, seen in J.
        jid = plain.model.getJointId(row.joint)
        f_world = pdata.oMi[jid].act(pdata.f[jid])
        f_j = _se3(j_pose).actInv(f_world)
        k = _AXIS[row.component[1]]
        pin_value = (f_j.linear if row.component[0] == "f" else f_j.angular)[k]
        assert math.isclose(tau_e[row.row], pin_value, rel_tol=0, abs_tol=atol), row
        # The same from the independent Newton–Euler oracle.
        force, moment = wrench_in_frame(wrenches[i], j_pose)
        oracle_value = (force if row.component[0] == "f" else moment)[k]
        assert math.isclose(tau_e[row.row], oracle_value, rel_tol=0, abs_tol=atol), row
        # The site tells where J is: oMf[parent_frame] * offset (* motion on the child side)
        site = rm.sites[row.joint]
        assert site.frame == row.frame and site.index == ext.index(row.joint)
        j_site = edata.oMf[rm.model.getFrameId(site.parent_frame)] * site.offset
        if site.frame == "child":
            j_site = j_site * _se3(motion(site.joint_type, qe[site.index]))
        assert np.allclose(j_site.homogeneous, j_pose, rtol=0, atol=1e-9)
    assert [c.row for c in rm.fictitious] == rm.fictitious_indices.tolist()
    # Any real joint, either side: RobotModel.site() locates J the same way.
    for name in original.names:
        for side in ("child", "parent"):
            site = rm.site(name, side)
            pose = edata.oMf[rm.model.getFrameId(site.parent_frame)] * site.offset
            if side == "child":
                pose = pose * _se3(motion(site.joint_type, qe[site.index]))
            assert np.allclose(pose.homogeneous, expected_reporting_frame(original, name, q, side),
                               rtol=0, atol=1e-9), (name, side)


def test_planar3r_fictitious_loads_static_by_hand():
    # Link 3 stretched horizontally at rest: the joint must hold m g up (fy = +m g in J,
    # whose x runs along link 3) and transmit no axial force.
    rm = model_from_table(load_table(PLANAR3R), [parse_request("j3:fx,fy")])
    tau = pin.rnea(rm.model, rm.model.createData(), np.zeros(5), np.zeros(5), np.zeros(5))
    assert np.allclose(tau[3:], [0.0, 98.1], atol=1e-10)
    assert np.allclose(tau[:3], [441.45, 196.2, 49.05], atol=1e-10)
    # Pointing straight up: link 3's weight is carried as compression along x_J.
    q = np.array([math.pi / 2, 0, 0, 0, 0])
    tau = pin.rnea(rm.model, rm.model.createData(), q, np.zeros(5), np.zeros(5))
    assert np.allclose(tau[3:], [98.1, 0.0], atol=1e-10)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_no_fictitious_rows_means_no_sites(convention):
    table = DHTable(name="one", convention=convention, joints=(
        DHJoint("j1", a=0.5, mass=1.0, com=np.array([-0.25, 0, 0]),
                inertia=np.diag([0.0, 0.02, 0.02])),))
    rm = model_from_table(table)
    assert rm.sites == {} and rm.fictitious == ()
    assert rm.real_indices.tolist() == [0]


@pytest.mark.parametrize(("convention", "names", "clash"), [
    ("standard", ("j", "j_dh"), "j_dh"),
    ("standard", ("base_joint", "k"), "base_joint"),
    ("modified", ("k", "tool_joint"), "tool_joint"),
])
def test_joint_name_collisions_are_reported(convention, names, clash):
    """A row named like a joint the converter adds (``<row>_dh``, ``base_joint``,
    ``tool_joint``) is refused, naming it; with the row renamed, every URDF joint name is
    unique and the model loads with the table's names."""
    table = DHTable(name="clash", convention=convention,
                    joints=tuple(DHJoint(n, a=0.3) for n in names))
    with pytest.raises(ConversionError, match=rf"URDF joint name '{clash}' of joint {clash} "
                       "collides with another joint; rename the row"):
        table_to_urdf_string(table)
    renamed = tuple("row" if n == clash else n for n in names)
    table = DHTable(name="clash", convention=convention,
                    joints=tuple(DHJoint(n, a=0.3) for n in renamed))
    root = etree.fromstring(table_to_urdf_string(table).encode())
    joint_names = [j.get("name") for j in root.iter("joint")]
    assert len(joint_names) == len(set(joint_names))
    assert model_from_table(table).names == renamed
