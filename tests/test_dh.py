"""DH tables: the file format, its validation, and forward kinematics (eq. 3 / Craig)."""

from __future__ import annotations

import json
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import PLANAR3R, table_differences, valid_table_dict, write_table
from hypothesis import given
from hypothesis import strategies as st
from oracles import dh_matrix_modified, dh_matrix_standard, hand_frames
from scipy.spatial.transform import Rotation
from strategies import PROPERTY, dh_tables, joint_values, poses

from fictload import TableError
from fictload.models.bundled import bundled_table
from fictload.robot.dh_io import (
    InertiaWarning,
    dump_table,
    load_table,
    save_table,
    table_from_dict,
)

# --------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("read", [load_table, lambda _: bundled_table("planar3r")],
                         ids=["file", "bundled_table"])
def test_bundled_planar3r_loads_with_the_papers_numbers(read):
    table = read(PLANAR3R)
    assert table.name == "planar3r"
    assert table.convention == "standard"
    assert table.names == ["j1", "j2", "j3"]
    assert np.array_equal(table.gravity, [0.0, -9.81, 0.0])
    assert np.array_equal(table.base, np.eye(4)) and np.array_equal(table.tool, np.eye(4))
    assert table.path == PLANAR3R
    for joint, effort in zip(table.joints, (8500, 4300, 1500), strict=True):
        assert joint.type == "revolute"
        assert joint.params == (0.0, 0.0, 1.0, 0.0)
        assert (joint.lower, joint.upper) == (-math.pi, math.pi)
        assert joint.effort == effort
        assert joint.mass == 10.0
        assert np.array_equal(joint.com, [-0.5, 0, 0])
        # thin rod of 10 kg, 1 m: m l^2 / 12 about the axes across it
        assert np.allclose(joint.inertia, np.diag([0.0, 10 / 12, 10 / 12]), atol=1e-15)
        assert not joint.fictitious and joint.constraint is None
    # 1 m links at q = 0 stretch along x of the base.
    assert np.allclose(table.tool_pose([0, 0, 0])[:3, 3], [3, 0, 0], atol=1e-15)


def test_yaml_and_json_give_the_same_table(tmp_path):
    data = valid_table_dict()
    from_yaml = load_table(write_table(tmp_path, data, "t.yaml"))
    from_json = load_table(write_table(tmp_path, data, "t.json"))
    assert from_json.path.suffix == ".json"
    assert table_differences(from_yaml, from_json) == []
    # And the mapping is read as written: the inertia mapping is the full symmetric matrix.
    assert np.array_equal(from_yaml.joints[0].inertia, np.diag([0.01, 0.05, 0.05]))
    assert from_yaml.joints[1].type == "prismatic"


def test_inertia_mapping_with_products_equals_nested_list():
    mapping = valid_table_dict()
    mapping["joints"][0]["inertia"] = {"ixx": 0.3, "iyy": 0.4, "izz": 0.5, "ixy": -0.01,
                                       "ixz": 0.02, "iyz": 0.03}
    nested = valid_table_dict()
    nested["joints"][0]["inertia"] = [[0.3, -0.01, 0.02], [-0.01, 0.4, 0.03],
                                      [0.02, 0.03, 0.5]]
    a, b = table_from_dict(mapping), table_from_dict(nested)
    assert np.array_equal(a.joints[0].inertia, b.joints[0].inertia)
    assert a.joints[0].inertia[2, 1] == 0.03


def _urdf_rpy(rpy):
    # URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
    return Rotation.from_euler("xyz", rpy).as_matrix()


@pytest.mark.parametrize("rpy", [(0.1, -0.4, 2.0), (0.3, math.pi / 2, -1.0), (0, 0, 0)])
def test_base_and_tool_as_xyz_rpy(tmp_path, rpy):
    data = valid_table_dict()
    data["base"] = {"xyz": [1.0, -2.0, 0.5], "rpy": list(rpy)}
    data["tool"] = {"xyz": [0.0, 0.0, 0.1]}
    table = load_table(write_table(tmp_path, data))
    expected = np.eye(4)
    expected[:3, :3] = _urdf_rpy(rpy)
    expected[:3, 3] = [1.0, -2.0, 0.5]
    assert np.allclose(table.base, expected, atol=1e-15)
    tool = np.eye(4)
    tool[2, 3] = 0.1
    assert np.array_equal(table.tool, tool)
    # The tool is applied after frame {n}; the base before frame {0}'s chain.
    q = np.array([0.4, 0.1])
    assert np.allclose(table.frames(q)[0], expected, atol=1e-15)
    assert np.allclose(table.tool_pose(q), table.frames(q)[-1] @ table.tool, atol=1e-15)


def test_base_and_tool_as_4x4(tmp_path):
    rot = Rotation.from_euler("zyx", [0.3, -0.2, 1.1]).as_matrix()
    base = np.eye(4)
    base[:3, :3], base[:3, 3] = rot, [0.1, 0.2, 0.3]
    tool = np.eye(4)
    tool[:3, 3] = [0, 0, 0.2]
    data = valid_table_dict()
    data["base"], data["tool"] = base.tolist(), tool.tolist()
    table = load_table(write_table(tmp_path, data))
    assert np.array_equal(table.base, base) and np.array_equal(table.tool, tool)


@pytest.mark.parametrize("bad", [
    [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]],  # bad last row
    [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],  # not orthonormal
    [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],  # reflection
    [[1, 0, 0], [0, 1, 0], [0, 0, 1]],  # 3x3
])
def test_bad_base_pose_rejected(tmp_path, bad):
    data = valid_table_dict()
    data["base"] = bad
    path = write_table(tmp_path, data)
    with pytest.raises(TableError) as info:
        load_table(path)
    assert str(path) in str(info.value) and "base" in str(info.value)


# --------------------------------------------------------------------------------------
# Round trip
# --------------------------------------------------------------------------------------


@PROPERTY
@given(table=dh_tables(), fmt=st.sampled_from(("yaml", "json")))
def test_save_load_round_trip_keeps_every_field(table, fmt):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"t.{fmt}"
        save_table(table, path)
        back = load_table(path)
        text = path.read_text()
    assert back.path == path
    # base/tool entries below 1e-15 are written as 0 (floating-point dust of rotations)
    assert table_differences(table, back, atol=1e-15) == []
    assert table_differences(table, back, skip=("path", "base", "tool")) == []
    if fmt == "json":
        json.loads(text)
    else:
        assert yaml.safe_load(text)["name"] == table.name


def test_round_trip_of_optional_fields(tmp_path):
    data = valid_table_dict()
    data["description"] = "two-link test arm"
    data["source"] = "made up"
    data["joints"][0].update(effort=12.5, velocity=3.0, damping=0.1, stiffness=2.0,
                             rest=0.2, coulomb=0.3, coulomb_velocity=0.05,
                             source="measured")
    table = load_table(write_table(tmp_path, data))
    save_table(table, tmp_path / "out.yaml")
    back = load_table(tmp_path / "out.yaml")
    assert table_differences(table, back) == []
    j = back.joints[0]
    assert (j.effort, j.velocity, j.damping, j.stiffness, j.rest, j.coulomb,
            j.coulomb_velocity, j.source) == (12.5, 3.0, 0.1, 2.0, 0.2, 0.3, 0.05, "measured")
    assert back.description == "two-link test arm" and back.source == "made up"


def test_dump_table_is_parseable_and_loads_back():
    table = load_table(PLANAR3R)
    for fmt, parse in (("yaml", yaml.safe_load), ("json", json.loads)):
        back = table_from_dict(parse(dump_table(table, fmt)))
        assert table_differences(table, back) == []


# --------------------------------------------------------------------------------------
# Rejections: each names the file, the joint and the field
# --------------------------------------------------------------------------------------


def _reject(tmp_path, data, *words, suffix="yaml", strict=False):
    path = write_table(tmp_path, data, f"bad.{suffix}")
    with pytest.raises(TableError) as info:
        load_table(path, strict=strict)
    message = str(info.value)
    assert str(path) in message, message
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    # One line that leads with the file; the error object carries the same context.
    assert "\n" not in message and message.startswith(f"{path}: "), message
    assert info.value.source == str(path)
    return info.value


@pytest.mark.parametrize("suffix", ["yaml", "json"])
@pytest.mark.parametrize("field", ["name", "type", "theta", "d", "a", "alpha", "lower",
                                   "upper"])
def test_missing_required_field(tmp_path, field, suffix):
    data = valid_table_dict()
    del data["joints"][1][field]
    joint = "elbow" if field != "name" else "#2"
    err = _reject(tmp_path, data, f"joint {joint}", f"'{field}'", "missing", suffix=suffix)
    assert err.joint == joint and err.field == field


@pytest.mark.parametrize("field", ["theta", "d", "a", "alpha", "lower", "upper", "mass"])
def test_string_instead_of_number(tmp_path, field):
    data = valid_table_dict()
    data["joints"][0][field] = "0.5"
    err = _reject(tmp_path, data, "joint shoulder", f"field '{field}'", "number", "'0.5'")
    assert err.field == field


@pytest.mark.parametrize("value", [True, None, [1.0], float("nan")])
def test_other_non_numbers_rejected(tmp_path, value):
    data = valid_table_dict()
    data["joints"][0]["d"] = value
    _reject(tmp_path, data, "joint shoulder", "field 'd'")


def test_string_in_com_vector(tmp_path):
    data = valid_table_dict()
    data["joints"][1]["com"] = [0, "x", 0]
    _reject(tmp_path, data, "joint elbow", "field 'com'")


@pytest.mark.parametrize(("typo", "right"), [("thetta", "theta"), ("alpah", "alpha"),
                                             ("masss", "mass"), ("uper", "upper")])
def test_unknown_joint_key_suggests_the_right_one(tmp_path, typo, right):
    data = valid_table_dict()
    data["joints"][1][typo] = data["joints"][1].get(right, 0.0)
    _reject(tmp_path, data, "joint elbow", f"'{typo}'", f"did you mean '{right}'")


def test_unknown_table_key_suggests(tmp_path):
    data = valid_table_dict()
    data["gravty"] = data.pop("gravity")
    _reject(tmp_path, data, "'gravty'", "did you mean 'gravity'")


def test_unknown_inertia_key_suggests(tmp_path):
    data = valid_table_dict()
    data["joints"][0]["inertia"]["ixxx"] = 0.0
    _reject(tmp_path, data, "joint shoulder", "'ixxx'", "inertia", "did you mean 'ixx'")


def test_negative_mass(tmp_path):
    data = valid_table_dict()
    data["joints"][0]["mass"] = -1.0
    err = _reject(tmp_path, data, "joint shoulder", "field 'mass'", "negative")
    assert err.field == "mass"


def test_mass_without_com_or_inertia(tmp_path):
    for key in ("com", "inertia"):
        data = valid_table_dict()
        del data["joints"][1][key]
        _reject(tmp_path, data, "joint elbow", f"field '{key}'")


def test_non_symmetric_inertia(tmp_path):
    data = valid_table_dict()
    data["joints"][1]["inertia"] = [[0.02, 0.001, 0], [0, 0.02, 0], [0, 0, 0.01]]
    _reject(tmp_path, data, "joint elbow", "field 'inertia'", "symmetric")


def test_negative_principal_moment_with_positive_diagonal(tmp_path):
    # Diagonal all positive, but eigenvalues are -1, 1, 3.
    data = valid_table_dict()
    data["joints"][1]["inertia"] = [[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]]
    _reject(tmp_path, data, "joint elbow", "field 'inertia'", "negative principal")


def test_lower_above_upper(tmp_path):
    data = valid_table_dict()
    data["joints"][0]["lower"], data["joints"][0]["upper"] = 1.0, -1.0
    _reject(tmp_path, data, "joint shoulder", "field 'lower'", "upper")


def test_duplicate_joint_names(tmp_path):
    data = valid_table_dict()
    data["joints"][1]["name"] = "shoulder"
    _reject(tmp_path, data, "joint shoulder", "field 'name'", "duplicate")


def test_unknown_convention(tmp_path):
    data = valid_table_dict()
    data["convention"] = "modifed"
    _reject(tmp_path, data, "field 'convention'", "'modifed'", "did you mean 'modified'")


def test_unknown_type(tmp_path):
    data = valid_table_dict()
    data["joints"][0]["type"] = "revolut"
    _reject(tmp_path, data, "joint shoulder", "field 'type'", "'revolut'",
            "did you mean 'revolute'")


@pytest.mark.parametrize("text", ["name: [unclosed\n", "joints: {a: 1\n"])
def test_unparsable_file(tmp_path, text):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(TableError, match=r"broken\.yaml"):
        load_table(path)


def test_missing_file(tmp_path):
    with pytest.raises(TableError, match=r"nope\.yaml"):
        load_table(tmp_path / "nope.yaml")


def test_fictitious_row_needs_constraint_and_inner_rows_are_massless(tmp_path):
    data = valid_table_dict()
    data["joints"][1]["fictitious"] = True
    _reject(tmp_path, data, "joint elbow", "field 'constraint'")
    data["joints"][1]["constraint"] = {"joint": "shoulder", "component": "fx",
                                       "frame": "child"}
    _reject(tmp_path, data, "joint elbow", "field 'lower'", "lower = upper = 0")
    data["joints"][1]["lower"] = data["joints"][1]["upper"] = 0.0
    # elbow now measures shoulder on the child side: the group is [shoulder, elbow], so
    # the body of link shoulder must sit on elbow, and shoulder's row must be massless.
    data["joints"][1]["constraint"] = {"joint": "shoulder", "component": "fx",
                                       "frame": "child"}
    _reject(tmp_path, data, "joint shoulder", "field 'mass'", "massless")
    data["joints"][0]["mass"] = 0.0
    _reject(tmp_path, data, "joint shoulder", "field 'mass'", "massless")  # com, inertia left
    for key in ("com", "inertia"):
        data["joints"][0].pop(key)
    table = load_table(write_table(tmp_path, data, "ok.yaml"))
    assert table.body_rows() == [1, 1] and table.group_owner() == ["shoulder", "shoulder"]
    assert table.link_name(0) == "shoulder_helper" and table.link_name(1) == "shoulder_link"
    data["joints"][1]["constraint"]["joint"] = "shouldr"
    _reject(tmp_path, data, "joint elbow", "constraint.joint", "shouldr")
    data["joints"][1]["constraint"] = {"joint": "shoulder", "component": "fw",
                                       "frame": "child"}
    _reject(tmp_path, data, "joint elbow", "constraint.component")
    data["joints"][1]["constraint"] = {"joint": "shoulder", "component": "fx",
                                       "frame": "middle"}
    _reject(tmp_path, data, "joint elbow", "constraint.frame")
    data["joints"][1]["fictitious"] = False
    data["joints"][1]["constraint"]["frame"] = "child"
    _reject(tmp_path, data, "joint elbow", "field 'constraint'", "only fictitious")
    data["joints"][1]["fictitious"] = True
    data["joints"][1]["constraint"]["component"] = "mz"  # what the revolute joint actuates
    _reject(tmp_path, data, "joint elbow", "constraint.component", "actuates")


# --------------------------------------------------------------------------------------
# Triangle inequality
# --------------------------------------------------------------------------------------


def _rod_breaking_triangle():
    data = valid_table_dict()
    data["joints"][1]["inertia"] = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 1.0]]
    return data


def test_triangle_violation_warns_naming_file_and_link(tmp_path):
    path = write_table(tmp_path, _rod_breaking_triangle())
    with pytest.warns(InertiaWarning) as record:
        table = load_table(path)
    message = str(record[0].message)
    assert "elbow" in message and str(path) in message and "triangle" in message
    assert "shoulder" not in message
    assert np.array_equal(table.joints[1].inertia, np.diag([0.1, 0.1, 1.0]))


def test_triangle_violation_rejected_when_strict(tmp_path):
    _reject(tmp_path, _rod_breaking_triangle(), "joint elbow", "field 'inertia'", "triangle",
            strict=True)


def test_valid_inertia_gives_no_warning(tmp_path):
    path = write_table(tmp_path, valid_table_dict())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_table(path, strict=True)


# --------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------


def test_hand_written_matrices_are_the_elementary_products():
    # Guards the oracle itself: eq. (3) is Rz Tz Tx Rx; Craig is Rx Tx Rz Tz.
    th, d, a, al = 0.7, -0.2, 0.4, 1.1

    def rz(x):
        return np.block([[Rotation.from_euler("z", x).as_matrix(), np.zeros((3, 1))],
                         [np.zeros((1, 3)), np.ones((1, 1))]])

    def rx(x):
        return np.block([[Rotation.from_euler("x", x).as_matrix(), np.zeros((3, 1))],
                         [np.zeros((1, 3)), np.ones((1, 1))]])

    def tr(v):
        out = np.eye(4)
        out[:3, 3] = v
        return out

    assert np.allclose(dh_matrix_standard(th, d, a, al),
                       rz(th) @ tr([0, 0, d]) @ tr([a, 0, 0]) @ rx(al), atol=1e-15)
    assert np.allclose(dh_matrix_modified(th, d, a, al),
                       rx(al) @ tr([a, 0, 0]) @ rz(th) @ tr([0, 0, d]), atol=1e-15)


@PROPERTY
@given(data=st.data())
def test_frames_equal_hand_multiplied_dh_matrices(data):
    table = data.draw(dh_tables())
    q = data.draw(joint_values(table))
    frames = table.frames(q)
    assert frames.shape == (table.dof + 1, 4, 4)
    assert np.allclose(frames, hand_frames(table, q), rtol=0, atol=1e-12)
    assert np.allclose(table.tool_pose(q), frames[-1] @ table.tool, rtol=0, atol=1e-12)
    # q is added to theta (revolute) or d (prismatic): moving one joint leaves the earlier
    # frames untouched.
    q2 = q.copy()
    q2[-1] += 0.3
    assert np.array_equal(table.frames(q2)[:-1], frames[:-1])
    assert not np.allclose(table.frames(q2)[-1], frames[-1])


def test_frames_default_and_bad_shape():
    table = load_table(PLANAR3R)
    assert np.array_equal(table.frames(), table.frames(np.zeros(3)))
    with pytest.raises(ValueError, match="shape"):
        table.frames([0.0, 0.0])


def test_planar3r_frames_by_hand():
    table = load_table(PLANAR3R)
    q = np.array([math.pi / 2, -math.pi / 2, 0.3])
    frames = table.frames(q)
    assert np.allclose(frames[1][:3, 3], [0, 1, 0], atol=1e-15)
    assert np.allclose(frames[2][:3, 3], [1, 1, 0], atol=1e-15)
    assert np.allclose(frames[3][:3, 3], [1 + math.cos(0.3), 1 + math.sin(0.3), 0],
                       atol=1e-15)


@PROPERTY
@given(pose=poses())
def test_pose_strategy_gives_rigid_transforms(pose):
    # Guards the strategies used everywhere else.
    rot = pose[:3, :3]
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) > 0
    assert np.array_equal(pose[3], [0, 0, 0, 1])


def test_table_is_immutable():
    table = load_table(PLANAR3R)
    with pytest.raises(AttributeError):
        table.name = "other"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        table.joints[0].theta = 1.0  # type: ignore[misc]
    assert table.name == "planar3r" and table.joints[0].theta == 0.0


# --------------------------------------------------------------------------------------
# Hand-written extended tables: the group structure is part of the format
# --------------------------------------------------------------------------------------


def _row(name, **changes):
    out = {"name": name, "type": "revolute", "theta": 0.0, "d": 0.0, "a": 0.5, "alpha": 0.0,
           "lower": -1.0, "upper": 1.0}
    out.update(changes)
    return out


def _fict(joint, component, frame="child", **changes):
    kind = "prismatic" if component[0] == "f" else "revolute"
    fields = {"type": kind, "a": 0.0, "lower": 0.0, "upper": 0.0, "fictitious": True,
              "constraint": {"joint": joint, "component": component, "frame": frame}}
    fields.update(changes)
    return _row(f"{joint}_fict_{component}", **fields)


def test_hand_written_extended_table_loads():
    data = {"name": "x", "joints": [_row("j1"), _fict("j1", "fx"), _fict("j2", "fy", "parent"),
                                    _row("j2")]}
    table = table_from_dict(data)
    assert table.group_owner() == ["j1", "j1", "j2", "j2"]
    assert table.body_rows() == [1, 1, 3, 3]
    assert [table.link_name(i) for i in range(4)] == ["j1_helper", "j1_link",
                                                      "j2_fict_fy_helper", "j2_link"]


@pytest.mark.parametrize("rows", [
    # j1's fictitious row after j2: j1_link would end after j2, j1's body on 'j1_helper'
    [_row("j1", mass=1.0, com=[0, 0, 0], inertia=[[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 1e-3]]),
     _row("j2"), _fict("j1", "fx")],
    # a parent-side row placed after its real joint
    [_row("j1"), _fict("j1", "fx", "parent")],
    # a child-side row placed before its real joint
    [_fict("j1", "fx", "child"), _row("j1")],
])
def test_misplaced_fictitious_rows_rejected(rows):
    with pytest.raises(TableError, match="j1_fict_fx"):
        table_from_dict({"name": "x", "joints": rows})


def test_fictitious_row_for_actuated_component_rejected():
    with pytest.raises(TableError, match="mz"):
        table_from_dict({"name": "x", "joints": [_row("j1"), _fict("j1", "mz")]})


def test_fictitious_row_with_nonzero_limits_rejected():
    with pytest.raises(TableError, match=r"lower|upper"):
        table_from_dict({"name": "x", "joints": [_row("j1"),
                                                 _fict("j1", "fx", lower=-1.0, upper=1.0)]})
