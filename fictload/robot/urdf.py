"""DH table -> URDF conversion, built on yourdfpy's model classes.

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
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree

from ..exceptions import ConversionError
from ..files import write_text_atomic
from .dh import DHTable, rot_x, rot_z, row_transform, trans
from .fictitious import reporting_offset, site_parent_link
from .urdf_metadata import RecordedConstraint, add_constraint_elements
from .visuals import table_visuals

UNLIMITED = 1e9
"""Effort [N m or N] and velocity written when the table gives none: URDF requires both."""


def _inertial(mass: float, com: np.ndarray, inertia: np.ndarray) -> yourdfpy.Inertial | None:
    if mass == 0.0 and not np.any(inertia):
        return None
    origin = np.eye(4)
    origin[:3, 3] = com
    return yourdfpy.Inertial(origin=origin, mass=float(mass), inertia=np.array(inertia))


def _limit(lower: float, upper: float, effort: float | None, velocity: float | None):
    return yourdfpy.Limit(effort=float(effort) if effort is not None else UNLIMITED,
                          velocity=float(velocity) if velocity is not None else UNLIMITED,
                          lower=float(lower), upper=float(upper))


def _fixed(name: str, parent: str, child: str, origin: np.ndarray) -> yourdfpy.Joint:
    return yourdfpy.Joint(name=name, type="fixed", parent=parent, child=child, origin=origin)


def table_to_robot(table: DHTable) -> yourdfpy.Robot:
    """Build the yourdfpy ``Robot`` of a DH table (see module docstring for names)."""
    links = [yourdfpy.Link(name="world"), yourdfpy.Link(name="base_link")]
    joints = [_fixed("base_joint", "world", "base_link", np.array(table.base))]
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
        body = yourdfpy.Link(name=link, inertial=_inertial(joint.mass, joint.com,
                                                           joint.inertia))
        limit = _limit(joint.lower, joint.upper, joint.effort, joint.velocity)
        dynamics = (yourdfpy.Dynamics(damping=joint.damping, friction=joint.coulomb)
                    if joint.damping or joint.coulomb else None)
        if table.convention == "standard":
            axis_link = f"{joint.name}_axis"
            claim(used, axis_link, "link", joint.name)
            claim(used_joints, f"{joint.name}_dh", "joint", joint.name)
            links += [yourdfpy.Link(name=axis_link), body]
            joints += [
                yourdfpy.Joint(name=joint.name, type=joint.type, parent=parent,
                               child=axis_link, origin=rot_z(joint.theta) @ trans(z=joint.d),
                               axis=np.array([0.0, 0.0, 1.0]), limit=limit,
                               dynamics=dynamics),
                _fixed(f"{joint.name}_dh", axis_link, link,
                       trans(x=joint.a) @ rot_x(joint.alpha)),
            ]
        else:
            links.append(body)
            joints.append(yourdfpy.Joint(
                name=joint.name, type=joint.type, parent=parent, child=link,
                origin=row_transform("modified", joint.theta, joint.d, joint.a, joint.alpha),
                axis=np.array([0.0, 0.0, 1.0]), limit=limit, dynamics=dynamics))
        parent = link
    links.append(yourdfpy.Link(name="tool"))
    joints.append(_fixed("tool_joint", parent, "tool", np.array(table.tool)))
    visuals = table_visuals(table)
    for link in links:
        link.visuals = visuals.get(link.name, [])
    return yourdfpy.Robot(name=table.name, links=links, joints=joints)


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
    urdf = yourdfpy.URDF(robot=table_to_robot(table), build_scene_graph=False,
                         load_meshes=False)
    tree = urdf.write_xml()
    root = tree.getroot()
    for i, line in enumerate(_header(table)):
        root.insert(i, etree.Comment(line.replace("--", "- -")))
    add_constraint_elements(root, {
        j.name: RecordedConstraint(
            j.name, j.constraint.joint, j.constraint.component, j.constraint.frame,
            site_parent_link(table, j.constraint.joint),
            reporting_offset(table.convention, table.joints[table.index(j.constraint.joint)]))
        for j in table.joints if j.constraint is not None})
    text = etree.tostring(tree, pretty_print=True, xml_declaration=True,
                          encoding="utf-8").decode()
    return text


def write_urdf(table: DHTable, path: str | Path) -> Path:
    """Write the URDF of ``table`` to ``path`` (parent folders must exist).

    Raises:
        FileError: ``path`` cannot be written (nothing is left half-written).
    """
    return write_text_atomic(path, table_to_urdf_string(table))

