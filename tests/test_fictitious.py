"""Fictitious-joint extension (the paper's section 5, automated): properties and errors."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import yaml
from helpers import (
    PLANAR3R,
    expected_reporting_frame,
    extended_q,
    table_differences,
)
from hypothesis import assume, given
from hypothesis import strategies as st
from strategies import PROPERTY, dh_tables, free_components, joint_values, requests_for

from fictload import ExtensionError, FictloadError
from fictload.models.bundled import bundled_table
from fictload.robot.dh import DHJoint, DHTable
from fictload.robot.dh_io import dump_table, load_table, table_from_dict
from fictload.robot.fictitious import (
    FictitiousRequest,
    constraint_map,
    extend,
    parse_request,
    reporting_frame,
)

_AXIS = {"x": 0, "y": 1, "z": 2}


@st.composite
def extension_cases(draw, max_joints: int = 3, convention: str | None = None):
    """``(original, requests, extended)``; an unrealisable request is replaced by the full
    five-component request at the same joint and side (always realisable)."""
    table = draw(dh_tables(convention=convention))
    requests = []
    for request in draw(requests_for(table, max_joints=max_joints)):
        try:
            extend(table, [request])
        except ExtensionError:
            request = FictitiousRequest(request.at, (), request.frame)
        requests.append(request)
    return table, requests, extend(table, requests)


def _row_axis(table: DHTable, frames: np.ndarray, row: int) -> tuple[np.ndarray, np.ndarray]:
    """(direction, point) of a row's joint axis: z of its start frame (standard) or of its
    end frame (modified)."""
    frame = frames[row] if table.convention == "standard" else frames[row + 1]
    return frame[:3, 2], frame[:3, 3]


def _requested(request: FictitiousRequest, table: DHTable) -> set[str]:
    return set(request.components or free_components(table.joints[table.index(request.at)]))


# --------------------------------------------------------------------------------------
# Properties over random tables and requests
# --------------------------------------------------------------------------------------


@PROPERTY
@given(case=extension_cases())
def test_extended_table_is_a_valid_table_that_round_trips(case):
    original, _, ext = case
    for fmt, parse in (("yaml", yaml.safe_load), ("json", json.loads)):
        back = table_from_dict(parse(dump_table(ext, fmt)), source="<ext>", strict=True)
        assert table_differences(ext, back, atol=1e-15) == []
        assert np.allclose(back.frames(), ext.frames(), rtol=0, atol=1e-14)
    assert all(j.type in ("revolute", "prismatic") for j in ext.joints)
    assert ext.convention == original.convention
    assert ext.dof == original.dof + sum(j.fictitious for j in ext.joints)
    assert len(set(ext.names)) == ext.dof


@PROPERTY
@given(data=st.data())
def test_original_frames_and_tool_reproduced_with_fictitious_at_zero(data):
    original, _, ext = data.draw(extension_cases())
    q = data.draw(joint_values(original))
    qe = extended_q(original, ext, q)
    orig_frames, ext_frames = original.frames(q), ext.frames(qe)
    body_rows = ext.body_rows()
    assert np.allclose(ext_frames[0], orig_frames[0], rtol=0, atol=0)
    for i, joint in enumerate(original.joints):
        row = body_rows[ext.index(joint.name)]
        assert ext.group_owner()[row] == joint.name
        assert np.allclose(ext_frames[row + 1], orig_frames[i + 1], rtol=0, atol=1e-12), \
            f"frame {{{i + 1}}} of {joint.name} moved"
    assert np.allclose(ext.tool_pose(qe), original.tool_pose(q), rtol=0, atol=1e-12)


@PROPERTY
@given(data=st.data())
def test_fictitious_axes_follow_the_reporting_frame(data):
    original, requests, ext = data.draw(extension_cases())
    q = data.draw(joint_values(original))
    qe = extended_q(original, ext, q)
    frames = ext.frames(qe)
    sides = {r.at: r.frame for r in requests}
    for row, joint in enumerate(ext.joints):
        name = ext.group_owner()[row]
        side = sides.get(name, "child")
        j_pose = expected_reporting_frame(original, name, q, side)
        # The library's reporting frame agrees, on the original and on the extended table.
        assert np.allclose(reporting_frame(ext, name, qe, side), j_pose, rtol=0, atol=1e-12)
        assert np.allclose(reporting_frame(original, name, q, side), j_pose, rtol=0,
                           atol=1e-12)
        direction, point = _row_axis(ext, frames, row)
        if joint.fictitious:
            axis = j_pose[:3, _AXIS[joint.constraint.component[1]]]
        else:
            # the real joint still moves about / along the original axis line
            axis = _row_axis(original, original.frames(q), original.index(name))[0]
            point_orig = _row_axis(original, original.frames(q), original.index(name))[1]
            assert np.linalg.norm(np.cross(point - point_orig, direction)) < 1e-12
        assert np.allclose(direction, axis, rtol=0, atol=1e-12), \
            f"{joint.name}: axis {direction} != {axis}"
        if joint.fictitious and joint.type == "revolute":
            # moments are about J's origin: the axis line passes through it
            assert np.linalg.norm(np.cross(point - j_pose[:3, 3], direction)) < 1e-12


@PROPERTY
@given(case=extension_cases())
def test_rows_names_limits_and_inertia(case):
    original, requests, ext = case
    by_joint = {r.at: r for r in requests}
    assert [j.name for j in ext.real_joints] == original.names
    owner, body_rows = ext.group_owner(), ext.body_rows()
    for joint in original.joints:
        idx = ext.index(joint.name)
        real = ext.joints[idx]
        group = [r for r, o in enumerate(owner) if o == joint.name]
        assert group == list(range(group[0], group[-1] + 1)), "group not contiguous"
        # Real row: same name, type, limits, actuator and joint terms.
        for attr in ("type", "lower", "upper", "effort", "velocity", "damping", "stiffness",
                     "rest", "coulomb", "coulomb_velocity", "source"):
            assert getattr(real, attr) == getattr(joint, attr), attr
        assert not real.fictitious and real.constraint is None
        # Body: moved to the group's last row, unchanged; the other rows are massless.
        body = ext.joints[body_rows[idx]]
        assert body_rows[idx] == group[-1]
        assert body.mass == joint.mass
        assert np.array_equal(body.com, joint.com)
        assert np.array_equal(body.inertia, joint.inertia)
        for r in group[:-1]:
            assert ext.joints[r].mass == 0.0
            assert not np.any(ext.joints[r].inertia) and not np.any(ext.joints[r].com)
        request = by_joint.get(joint.name)
        if request is None:
            assert group == [idx]
            assert real.params == joint.params
            continue
        assert real.dh_original == joint.params
        assert idx == (group[0] if request.frame == "child" else group[-1])
        fict = [ext.joints[r] for r in group if r != idx]
        assert {f.constraint.component for f in fict} == _requested(request, original)
        for f in fict:
            comp = f.constraint.component
            assert f.fictitious
            assert f.name == f"{joint.name}_fict_{comp}"
            assert f.type == ("prismatic" if comp[0] == "f" else "revolute")
            assert (f.lower, f.upper) == (0.0, 0.0)
            assert (f.constraint.joint, f.constraint.frame) == (joint.name, request.frame)
    assert math.isclose(sum(j.mass for j in ext.joints), sum(j.mass for j in original.joints))
    cmap = constraint_map(ext)
    assert [c.row for c in cmap] == [i for i, j in enumerate(ext.joints) if j.fictitious]
    for c in cmap:
        j = ext.joints[c.row]
        assert (c.name, c.joint, c.component, c.frame) == (
            j.name, j.constraint.joint, j.constraint.component, j.constraint.frame)


def _assert_refusal_explains(table, request, message: str) -> None:
    """The refusal names the joint, side and convention, and every request it suggests
    instead holds the requested components and extends the table."""
    joint = table.joints[table.index(request.at)]
    assert "cannot be realised" in message
    assert f"joint {joint.name}" in message and request.frame in message
    assert f"{table.convention}-DH" in message
    match = re.search(r"requests that work: (.*)$", message)
    assert match, f"no working request suggested: {message}"
    for text in match.group(1).split("; "):
        suggestion = parse_request(text)
        assert suggestion.at == joint.name
        assert set(request.components) <= set(suggestion.components)
        extend(table, [suggestion])  # must not raise


@pytest.mark.parametrize(("components", "side"), [(("fx", "mx"), "child"),
                                                   (("fx", "fy"), "parent")])
def test_refusals_explain_and_their_suggestions_work_on_the_3r(components, side):
    """Two requests pure DH rows cannot realise on the planar 3R's joint 2."""
    table = bundled_table("planar3r")
    request = FictitiousRequest("j2", components, side)
    with pytest.raises(ExtensionError) as refused:
        extend(table, [request])
    _assert_refusal_explains(table, request, str(refused.value))
    if side == "child":  # the reason, in the words of the refusal
        assert ("in standard DH the last row of the group must end at DH frame {i}, whose x "
                "axis (x of the reporting frame) has to be perpendicular to that row's axis, "
                "so the set must include a component along y or z") in str(refused.value)


def test_unknown_components_list_the_known_ones():
    with pytest.raises(ExtensionError, match=r"unknown component 'fw' at joint j3; expected "
                       r"some of fx, fy, fz, mx, my, mz"):
        extend(bundled_table("planar3r"), [FictitiousRequest("j3", ("fw",))])


@PROPERTY
@given(data=st.data())
def test_refusals_explain_and_their_suggestions_work(data):
    table = data.draw(dh_tables())
    request = data.draw(requests_for(table, max_joints=1))[0]
    try:
        extend(table, [request])
    except ExtensionError as exc:
        _assert_refusal_explains(table, request, str(exc))
    else:
        assume(False)  # realisable (about 2 draws in 3): no refusal to judge here


@PROPERTY
@given(table=dh_tables(), side=st.sampled_from(("child", "parent")))
def test_all_five_components_at_every_joint(table, side):
    requests = [FictitiousRequest(j.name, (), side) for j in table.joints]
    ext = extend(table, requests)
    assert ext.dof == 6 * table.dof
    assert len(ext.fictitious_joints) == 5 * table.dof
    for joint in table.joints:
        comps = {j.constraint.component for j in ext.fictitious_joints
                 if j.constraint.joint == joint.name}
        assert comps == set(free_components(joint))
        kinds = sorted(j.type for j in ext.fictitious_joints if j.constraint.joint == joint.name)
        # revolute real joint: 2 revolute + 3 prismatic fictitious; prismatic: 3 + 2
        n_rev = 2 if joint.type == "revolute" else 3
        assert kinds.count("revolute") == n_rev and kinds.count("prismatic") == 5 - n_rev
    q = np.linspace(-1, 1, table.dof)
    qe = extended_q(table, ext, q)
    assert np.allclose(ext.tool_pose(qe), table.tool_pose(q), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------------------
# The paper's examples
# --------------------------------------------------------------------------------------


def test_paper_planar3r_j3_fx_fy_child():
    table = load_table(PLANAR3R)
    ext = extend(table, [parse_request("j3:fx,fy")])
    assert ext.names == ["j1", "j2", "j3", "j3_fict_fx", "j3_fict_fy"]
    assert [j.fictitious for j in ext.joints] == [False, False, False, True, True]
    assert [j.type for j in ext.joints[3:]] == ["prismatic", "prismatic"]
    assert [j.constraint.component for j in ext.joints[3:]] == ["fx", "fy"]
    assert ext.body_rows() == [0, 1, 4, 4, 4]
    assert ext.link_name(4) == "j3_link" and ext.link_name(1) == "j2_link"
    assert ext.joints[4].mass == 10.0 and ext.joints[2].mass == 0.0
    q = np.array([0.4, -1.2, 0.7])
    qe = np.array([0.4, -1.2, 0.7, 0.0, 0.0])
    frames = ext.frames(qe)
    assert np.allclose(frames[[1, 2, 5]], table.frames(q)[1:], rtol=0, atol=1e-12)
    # fx along link 3 (direction at angle q1+q2+q3), fy across it, both in the plane.
    phi = q.sum()  # child side: the axes turn with q3
    fx_axis = frames[3][:3, 2]  # standard DH: row 3 slides along z of its start frame
    fy_axis = frames[4][:3, 2]
    assert np.allclose(fx_axis, [math.cos(phi), math.sin(phi), 0], atol=1e-12)
    assert np.allclose(fy_axis, [-math.sin(phi), math.cos(phi), 0], atol=1e-12)
    # nudging a fictitious variable moves link 3 along that axis
    nudged = ext.frames(qe + np.array([0, 0, 0, 0.01, 0]))[5]
    assert np.allclose(nudged[:3, 3] - frames[5][:3, 3], 0.01 * fx_axis, atol=1e-12)


def _elbow_arm() -> DHTable:
    """Shoulder, elbow flexion, pronation along a 0.247 m forearm (like Table 3), wrist."""
    inertia = np.diag([0.01, 0.012, 0.004])
    return DHTable(
        name="elbow", convention="standard", gravity=np.array([0, 0, -9.81]),
        joints=(
            DHJoint("shoulder", theta=0.0, d=0.0, a=0.30, alpha=0.0, mass=2.0,
                    com=np.array([-0.15, 0, 0]), inertia=inertia),
            DHJoint("flexion", theta=-math.pi / 2, d=0.0, a=0.0, alpha=-math.pi / 2, mass=0.3,
                    com=np.array([0, 0, 0.02]), inertia=inertia / 10),
            DHJoint("pronation", theta=math.pi / 2, d=0.247, a=0.0, alpha=math.pi / 2,
                    mass=1.2, com=np.array([0, 0.12, 0]), inertia=inertia),
            DHJoint("wrist", theta=0.0, d=0.0, a=0.08, alpha=0.0, mass=0.4,
                    com=np.array([-0.04, 0, 0]), inertia=inertia / 4),
        ))


def test_table3_like_elbow_four_components_at_flexion():
    arm = _elbow_arm()
    frames = arm.frames()
    j_frame = reporting_frame(arm, "flexion")
    pronation_axis = frames[2][:3, 2]  # standard: z of the pronation row's start frame
    # The pronation axis runs along the forearm, from the elbow to the wrist origin.
    forearm = frames[3][:3, 3] - frames[2][:3, 3]
    assert math.isclose(np.linalg.norm(forearm), 0.247)
    assert np.allclose(np.cross(forearm, pronation_axis), 0, atol=1e-15)
    # The one moment neither elbow DOF actuates: perpendicular to flexion and pronation.
    free = [k for k in "xyz" if abs(j_frame[:3, _AXIS[k]] @ j_frame[:3, 2]) < 1e-12
            and abs(j_frame[:3, _AXIS[k]] @ pronation_axis) < 1e-12]
    assert len(free) == 1
    comps = ("fx", "fy", "fz", f"m{free[0]}")
    ext = extend(arm, [FictitiousRequest("flexion", comps, "child")])
    fict = ext.fictitious_joints
    assert sorted(j.type for j in fict) == ["prismatic"] * 3 + ["revolute"]
    assert {j.constraint.component for j in fict} == set(comps)
    assert ext.dof == 8
    assert ext.index("flexion") == 1 and ext.index("pronation") == 6
    q = np.array([0.3, 1.1, -0.6, 0.2])
    qe = extended_q(arm, ext, q)
    body = ext.body_rows()
    for i, name in enumerate(arm.names):
        assert np.allclose(ext.frames(qe)[body[ext.index(name)] + 1], arm.frames(q)[i + 1],
                           rtol=0, atol=1e-12)
    assert ext.joints[5].mass == 0.3 and ext.joints[1].mass == 0.0


def test_several_joints_last_joint_and_prismatic_both_conventions():
    for convention in ("standard", "modified"):
        arm = DHTable(name="mixed", convention=convention, joints=(
            DHJoint("j1", theta=0.2, d=0.1, a=0.3, alpha=math.pi / 2, mass=1.0,
                    com=np.array([0.1, 0, 0]), inertia=np.diag([0.01, 0.02, 0.02])),
            DHJoint("slide", type="prismatic", theta=math.pi / 2, d=0.2, a=0.0,
                    alpha=-math.pi / 2, lower=-0.5, upper=0.5, mass=0.5,
                    com=np.array([0, 0, -0.1]), inertia=np.diag([0.01, 0.01, 0.001])),
            DHJoint("j3", theta=0.0, d=0.0, a=0.2, alpha=0.0, mass=0.3,
                    com=np.array([-0.1, 0, 0]), inertia=np.diag([0.0, 0.001, 0.001])),
        ))
        requests = [FictitiousRequest("slide", (), "child"),
                    FictitiousRequest("j3", (), "parent"), FictitiousRequest("j1", ("fz",))]
        ext = extend(arm, requests)
        assert ext.dof == 3 + 5 + 5 + 1
        slide = [j for j in ext.fictitious_joints if j.constraint.joint == "slide"]
        assert {j.constraint.component for j in slide} == {"fx", "fy", "mx", "my", "mz"}
        assert sorted(j.type for j in slide) == ["prismatic"] * 2 + ["revolute"] * 3
        assert ext.names[-1] == "j3"  # parent side: real row last
        assert ext.body_rows()[-1] == ext.dof - 1
        q = np.array([0.5, 0.15, -0.8])
        qe = extended_q(arm, ext, q)
        assert np.allclose(ext.tool_pose(qe), arm.tool_pose(q), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


def test_actuated_component_is_refused():
    table = load_table(PLANAR3R)
    with pytest.raises(ExtensionError, match="mz") as info:
        extend(table, [parse_request("j2:fx,mz")])
    assert "j2" in str(info.value) and "revolute" in str(info.value)
    slide = DHTable(name="s", convention="standard", joints=(
        DHJoint("s1", type="prismatic", lower=-1, upper=1),))
    with pytest.raises(ExtensionError, match="fz") as info:
        extend(slide, [FictitiousRequest("s1", ("fz",))])
    assert "prismatic" in str(info.value)


def test_unknown_joint_suggests():
    table = load_table(PLANAR3R)
    with pytest.raises(ExtensionError, match=r"j33.*did you mean 'j3'"):
        extend(table, [parse_request("j33:fx")])
    assert issubclass(ExtensionError, FictloadError)


def test_duplicate_component_and_joint_requested_twice():
    table = load_table(PLANAR3R)
    with pytest.raises(ExtensionError, match=r"fx.*twice"):
        extend(table, [FictitiousRequest("j3", ("fx", "fy", "fx"))])
    with pytest.raises(ExtensionError, match=r"j3.*twice"):
        extend(table, [parse_request("j3:fx"), parse_request("j3:fy")])


def test_extending_an_extended_joint_or_a_fictitious_row():
    ext = extend(load_table(PLANAR3R), [parse_request("j3:fx,fy")])
    with pytest.raises(ExtensionError, match="already has"):
        extend(ext, [parse_request("j3:fz")])
    with pytest.raises(ExtensionError, match="fictitious"):
        extend(ext, [parse_request("j3_fict_fx:fy")])
    # another joint of an extended table can still be extended, and j3's rows stay put
    twice = extend(ext, [parse_request("j2:fy")])
    assert twice.names[-3:] == ["j3", "j3_fict_fx", "j3_fict_fy"]
    assert np.allclose(twice.tool_pose(), ext.tool_pose(), atol=1e-12)


def test_fx_fy_on_parent_side_of_standard_revolute_needs_fz():
    table = load_table(PLANAR3R)
    with pytest.raises(ExtensionError) as info:
        extend(table, [parse_request("j3:fx,fy:parent")])
    message = str(info.value)
    assert "fz" in message and "parent" in message and "j3" in message
    working = re.search(r"requests that work: (.*)$", message).group(1).split("; ")
    assert "j3:fx,fy,fz:parent" in working or "j3:fx,fy:child" in working
    for text in working:
        extend(table, [parse_request(text)])


def test_modified_child_side_needs_the_free_z_component():
    table = DHTable(name="m", convention="modified", joints=(
        DHJoint("r", a=0.5, alpha=0.3), DHJoint("p", type="prismatic", d=0.2, a=0.1,
                                                lower=-1, upper=1)))
    with pytest.raises(ExtensionError, match="fz"):
        extend(table, [FictitiousRequest("r", ("fx",), "child")])
    with pytest.raises(ExtensionError, match="mz"):
        extend(table, [FictitiousRequest("p", ("fx",), "child")])
    extend(table, [FictitiousRequest("r", ("fx", "fz")), FictitiousRequest("p", ("fx", "mz"))])


# --------------------------------------------------------------------------------------
# parse_request
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize(("text", "at", "components", "frame"), [
    ("j3", "j3", (), "child"),
    ("j3:fx,fy", "j3", ("fx", "fy"), "child"),
    ("j3:fx,fy:parent", "j3", ("fx", "fy"), "parent"),
    ("j3:my:child", "j3", ("my",), "child"),
    ("j3::parent", "j3", (), "parent"),
    ("elbow_flex:mx,fz,fx", "elbow_flex", ("mx", "fz", "fx"), "child"),
])
def test_parse_request_forms(text, at, components, frame):
    assert parse_request(text) == FictitiousRequest(at, components, frame)


@pytest.mark.parametrize(("text", "pattern"), [
    ("", "expected JOINT"),
    (":fx", "expected JOINT"),
    ("j3:fx:child:more", "expected JOINT"),
    ("j3:fxx", r"unknown component 'fxx'.*did you mean 'fx'"),
    ("j3:fx,fx", "twice"),
    ("j3:fx:side", "unknown frame 'side'"),
    ("j3:fx,", "unknown component ''"),
])
def test_parse_request_rejects(text, pattern):
    with pytest.raises(ExtensionError, match=pattern):
        parse_request(text)


def test_fictitious_names_never_clash_with_existing_rows():
    """A row already named like a fictitious row is refused, naming it; renamed, the table
    extends with unique names that survive a round trip through the file format."""
    table = DHTable(name="clash", convention="standard",
                    joints=(DHJoint("j1", a=0.5), DHJoint("j1_fict_fx", a=0.3)))
    with pytest.raises(ExtensionError, match=r"row j1_fict_fx already exists; rename it"):
        extend(table, [FictitiousRequest("j1", ("fx", "fy"))])
    renamed = DHTable(name="clash", convention="standard",
                      joints=(DHJoint("j1", a=0.5), DHJoint("j2", a=0.3)))
    ext = extend(renamed, [FictitiousRequest("j1", ("fx", "fy"))])
    assert len(set(ext.names)) == ext.dof == 4
    assert table_from_dict(yaml.safe_load(dump_table(ext))).names == ext.names
