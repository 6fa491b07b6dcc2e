"""DH table -> URDF conversion: the URDF XML written directly (lxml), no URDF object model.

Naming (docs/conventions.md):

* each DH row ``N`` becomes a movable URDF joint ``N`` (``revolute`` with limits, never
  ``continuous``, or ``prismatic``); fictitious rows keep their ``N_fict_<component>``
  names and get ``lower = upper = 0``;
* the link that carries link i's body is ``<joint>_link`` and sits exactly at DH frame {i};
  frame {0} is ``base_link``; a fixed joint ``base_joint`` places it in ``world`` by the
  table's ``base``, and ``tool_joint`` places the link ``tool`` by the table's ``tool``;
* helper links (all massless) are ours: in standard DH the joint moves about z_{i-1}, so
  joint ``N`` carries a link ``N_axis`` at ``F_{i-1} Rz(theta) Tz(d)`` and a fixed joint
  ``N_dh`` adds ``Tx(a) Rx(alpha)``; rows inside a fictitious group end at ``N_helper``.

Links carry visual geometry only (:mod:`fictload.robot.visuals`: capsules along the DH legs,
joint markers), no collision geometry. The URDF carries no gravity; the table's gravity is
written in a comment and applied to the Pinocchio model by :mod:`fictload.robot.model`.

The text is what yourdfpy's writer gave for the same model, element for element and number
for number (``str`` of each float; roll-pitch-yaw by the static-xyz Euler extraction), so
files written by earlier versions stay byte-identical; it is written here because building
yourdfpy's classes imports its mesh stack (trimesh, networkx), about half a second at the
start of every ``fictload plan`` of a DH model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lxml import etree

from ..exceptions import ConversionError
from ..files import write_text_atomic
from .dh import DHJoint, DHTable, rot_x, rot_z, row_transform, trans
from .fictitious import reporting_offset, site_parent_link
from .urdf_metadata import RecordedConstraint, add_constraint_elements
from .visuals import Visual, table_visuals

UNLIMITED = 1e9
"""Effort [N m or N] and velocity written when the table gives none: URDF requires both."""

_EPS = np.finfo(float).eps * 4.0  # below it, the pitch is +/-90 degrees (gimbal lock)
_Z = np.array([0.0, 0.0, 1.0])


def _numbers(values) -> str:
    return " ".join(map(str, values))


def rpy(pose: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw [rad] of a pose (4, 4): ``R = Rz(yaw) Ry(pitch) Rx(roll)``;
    at gimbal lock the yaw is 0."""
    M = np.asarray(pose, dtype=np.float64)[:3, :3]
    cy = np.sqrt(M[0, 0] * M[0, 0] + M[1, 0] * M[1, 0])
    if cy > _EPS:
        return np.arctan2(M[2, 1], M[2, 2]), np.arctan2(-M[2, 0], cy), np.arctan2(M[1, 0],
                                                                                M[0, 0])
    return np.arctan2(-M[1, 2], M[1, 1]), np.arctan2(-M[2, 0], cy), 0.0


def _origin(parent: etree._Element, pose: np.ndarray) -> None:
    etree.SubElement(parent, "origin", attrib={"xyz": _numbers(np.asarray(pose)[:3, 3]),
                                               "rpy": _numbers(rpy(pose))})


@dataclass(frozen=True, eq=False)
class _Joint:
    """One URDF joint as written: fixed (no axis, limit or dynamics) or movable."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    limit: dict[str, float] | None = None
    dynamics: dict[str, float] | None = None

    def write(self, robot: etree._Element) -> None:
        element = etree.SubElement(robot, "joint", attrib={"name": self.name, "type": self.type})
        etree.SubElement(element, "parent", attrib={"link": self.parent})
        etree.SubElement(element, "child", attrib={"link": self.child})
        _origin(element, self.origin)
        if self.type == "fixed":
            return
        etree.SubElement(element, "axis", attrib={"xyz": _numbers(_Z)})
        etree.SubElement(element, "limit", attrib={k: str(v) for k, v in self.limit.items()})
        if self.dynamics is not None:
            etree.SubElement(element, "dynamics",
                             attrib={k: str(v) for k, v in self.dynamics.items()})


def _write_link(robot: etree._Element, name: str, visuals: list[Visual],
                body: DHJoint | None = None) -> None:
    """A ``<link>``: the inertial of DH row ``body`` (if it has mass), then its visuals."""
    element = etree.SubElement(robot, "link", attrib={"name": name})
    if body is not None and (body.mass != 0.0 or np.any(body.inertia)):
        inertial = etree.SubElement(element, "inertial")
        _origin(inertial, trans(*body.com))
        etree.SubElement(inertial, "mass", attrib={"value": str(float(body.mass))})
        inertia = np.array(body.inertia)
        etree.SubElement(inertial, "inertia", attrib={
            key: str(inertia[i, j]) for key, (i, j) in
            (("ixx", (0, 0)), ("ixy", (0, 1)), ("ixz", (0, 2)), ("iyy", (1, 1)),
             ("iyz", (1, 2)), ("izz", (2, 2)))})
    for visual in visuals:
        tag = etree.SubElement(element, "visual", attrib={"name": visual.name})
        geometry = etree.SubElement(tag, "geometry")
        if visual.shape == "box":
            etree.SubElement(geometry, "box", attrib={"size": _numbers(visual.size)})
        else:
            keys = ("radius", "length")[:len(visual.size)]
            etree.SubElement(geometry, visual.shape,
                             attrib={k: str(v) for k, v in zip(keys, visual.size, strict=True)})
        _origin(tag, visual.origin)
        material = etree.SubElement(tag, "material", attrib={"name": visual.material.name})
        etree.SubElement(material, "color", attrib={"rgba": _numbers(visual.material.rgba)})


def table_to_xml(table: DHTable) -> etree._Element:
    """The ``<robot>`` element of a DH table (see module docstring for names)."""
    links: list[tuple[str, DHJoint | None]] = [("world", None), ("base_link", None)]
    joints = [_Joint("base_joint", "fixed", "world", "base_link", np.array(table.base))]
    parent = "base_link"
    used = {"world", "base_link", "tool"}
    used_joints = {"base_joint", "tool_joint"}

    def claim(names: set[str], name: str, kind: str, joint: str) -> None:
        if name in names:
            raise ConversionError(f"table '{table.name}': URDF {kind} name '{name}' of joint "
                                  f"{joint} collides with another {kind}; rename the row")
        names.add(name)

    for row, joint in enumerate(table.joints):
        link = table.link_name(row)
        claim(used, link, "link", joint.name)
        claim(used_joints, joint.name, "joint", joint.name)
        limit = {"effort": float(joint.effort) if joint.effort is not None else UNLIMITED,
                 "velocity": float(joint.velocity) if joint.velocity is not None else UNLIMITED,
                 "lower": float(joint.lower), "upper": float(joint.upper)}
        dynamics = ({"damping": joint.damping, "friction": joint.coulomb}
                    if joint.damping or joint.coulomb else None)
        if table.convention == "standard":
            axis_link = f"{joint.name}_axis"
            claim(used, axis_link, "link", joint.name)
            claim(used_joints, f"{joint.name}_dh", "joint", joint.name)
            links += [(axis_link, None), (link, joint)]
            joints += [
                _Joint(joint.name, joint.type, parent, axis_link,
                       rot_z(joint.theta) @ trans(z=joint.d), limit, dynamics),
                _Joint(f"{joint.name}_dh", "fixed", axis_link, link,
                       trans(x=joint.a) @ rot_x(joint.alpha)),
            ]
        else:
            links.append((link, joint))
            joints.append(_Joint(joint.name, joint.type, parent, link,
                                 row_transform("modified", joint.theta, joint.d, joint.a,
                                               joint.alpha), limit, dynamics))
        parent = link
    links.append(("tool", None))
    joints.append(_Joint("tool_joint", "fixed", parent, "tool", np.array(table.tool)))
    visuals = table_visuals(table)
    robot = etree.Element("robot", attrib={"name": table.name})
    for name, body in links:
        _write_link(robot, name, visuals.get(name, []), body)
    for joint in joints:
        joint.write(robot)
    return robot


def _header(table: DHTable) -> list[str]:
    g = ", ".join(f"{v:.15g}" for v in table.gravity)
    lines = [
        f" Generated by fictload from DH table '{table.name}' ({table.convention} DH). ",
        f" gravity: [{g}] m/s^2 in the world frame. URDF has no gravity element: "
        "fictload applies it to the Pinocchio model. ",
        f" effort/velocity {UNLIMITED:g} means: not limited in the DH table. ",
    ]
    fict = [j for j in table.joints if j.constraint is not None]
    if fict:
        lines.append(" fictitious joints (zero mass, held at 0; their efforts are constraint "
                     "loads): " + ", ".join(f"{j.name} = {j.constraint.joint} "
                                            f"{j.constraint.component} ({j.constraint.frame})"
                                            for j in fict) + " ")
    return lines


def table_to_urdf_string(table: DHTable) -> str:
    """URDF text of a DH table, with the gravity and fictitious map in comments."""
    root = table_to_xml(table)
    for i, line in enumerate(_header(table)):
        root.insert(i, etree.Comment(line.replace("--", "- -")))
    add_constraint_elements(root, {
        j.name: RecordedConstraint(
            j.name, j.constraint.joint, j.constraint.component, j.constraint.frame,
            site_parent_link(table, j.constraint.joint),
            reporting_offset(table.convention, table.joints[table.index(j.constraint.joint)]))
        for j in table.joints if j.constraint is not None})
    return etree.tostring(etree.ElementTree(root), pretty_print=True, xml_declaration=True,
                          encoding="utf-8").decode()


def write_urdf(table: DHTable, path: str | Path) -> Path:
    """Write the URDF of ``table`` to ``path`` (parent folders must exist).

    Raises:
        FileError: ``path`` cannot be written (nothing is left half-written).
    """
    return write_text_atomic(path, table_to_urdf_string(table))

