"""What each fictitious joint of a fictload-written URDF measures, recorded in the file.

A URDF written by fictload (``add-fictitious``, ``dh2urdf`` of an extended table) carries,
inside every fictitious ``<joint>``, one element in fictload's own XML namespace::

    <robot name="planar3r" xmlns:fictload="urn:fictload:constraint-loads:1">
      <joint name="j3_fict_fx" type="prismatic">
        ...
        <fictload:constraint joint="j3" component="fx" frame="child" parent_link="j2_link"
                             xyz="1 0 0" rpy="0 0 0"/>
      </joint>

``joint``, ``component`` and ``frame`` say what the joint's effort is (the constraint load
component of real joint ``joint``, in the child- or parent-side reporting frame J);
``parent_link``, ``xyz`` and ``rpy`` give J at q = 0 in that link's frame (URDF
roll-pitch-yaw). URDF parsers skip elements they do not know: urdfdom (Pinocchio) and
yourdfpy load such a file unchanged, so the file stays a plain URDF while being as
self-contained as an extended DH table. Comments in the header say the same for people.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from lxml import etree

from ..exceptions import ConversionError
from .dh import COMPONENTS, SIDES, rpy_matrix

NAMESPACE = "urn:fictload:constraint-loads:1"
PREFIX = "fictload"
TAG = f"{{{NAMESPACE}}}constraint"


@dataclass(frozen=True, eq=False)
class RecordedConstraint:
    """One fictitious joint as recorded in a URDF.

    Attributes:
        name: The fictitious joint.
        joint: The real joint whose constraint load it carries.
        component: ``fx fy fz mx my mz`` along J's axes.
        frame: ``"child"`` or ``"parent"``.
        parent_link: Link on the parent side of the real joint (J is fixed to it at q = 0).
        offset: J at q = 0 in ``parent_link``'s frame, shape (4, 4).
    """

    name: str
    joint: str
    component: str
    frame: str
    parent_link: str
    offset: np.ndarray


def _numbers(values: Iterable[float]) -> str:
    return " ".join(repr(float(v)) if abs(v) >= 1e-15 else "0" for v in values)


def add_constraint_elements(root: etree._Element,
                            records: Mapping[str, RecordedConstraint]) -> None:
    """Put a ``<fictload:constraint>`` into each fictitious ``<joint>`` of ``root``.

    Args:
        root: The ``<robot>`` element (changed in place; the namespace is declared on it).
        records: By fictitious joint name.
    """
    for element in root.findall("joint"):
        record = records.get(element.get("name"))
        if record is None:
            continue
        for old in element.findall(TAG):
            element.remove(old)
        offset = np.asarray(record.offset, dtype=float)
        etree.SubElement(element, TAG, attrib={
            "joint": record.joint, "component": record.component, "frame": record.frame,
            "parent_link": record.parent_link,
            "xyz": _numbers(offset[:3, 3]),
            "rpy": _numbers(pin.rpy.matrixToRpy(offset[:3, :3]))})
    if records:
        etree.cleanup_namespaces(root, top_nsmap={PREFIX: NAMESPACE})


def _vector(element: etree._Element, key: str, source: str, joint: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (element.get(key) or "0 0 0").split()])
    except ValueError:
        values = np.zeros(0)
    if values.shape != (3,) or not np.isfinite(values).all():
        raise ConversionError(f"{source}: joint {joint}: <{PREFIX}:constraint> {key}="
                              f"{element.get(key)!r}: expected three finite numbers",
                              source=source, field=f"{joint}.{key}")
    return values


def read_constraint_elements(root: etree._Element, source: str) -> list[RecordedConstraint]:
    """The recorded fictitious joints of a parsed URDF, in file order.

    Raises:
        ConversionError: A ``<fictload:constraint>`` with missing or bad attributes.
    """
    out = []
    for element in root.findall("joint"):
        tags = element.findall(TAG)
        if not tags:
            continue
        name = element.get("name")
        if len(tags) > 1:
            raise ConversionError(f"{source}: joint {name}: {len(tags)} <{PREFIX}:constraint> "
                                  "elements, expected one", source=source, field=name)
        tag = tags[0]
        values = {k: tag.get(k) for k in ("joint", "component", "frame", "parent_link")}
        missing = [k for k, v in values.items() if not v]
        if missing:
            raise ConversionError(f"{source}: joint {name}: <{PREFIX}:constraint> lacks "
                                  f"{', '.join(missing)}", source=source, field=name)
        if values["component"] not in COMPONENTS or values["frame"] not in SIDES:
            raise ConversionError(f"{source}: joint {name}: <{PREFIX}:constraint> component "
                                  f"{values['component']!r} / frame {values['frame']!r}: "
                                  f"expected one of {' '.join(COMPONENTS)} / parent or child",
                                  source=source, field=name)
        offset = np.eye(4)
        offset[:3, :3] = rpy_matrix(_vector(tag, "rpy", source, name))
        offset[:3, 3] = _vector(tag, "xyz", source, name)
        out.append(RecordedConstraint(name, values["joint"], values["component"],
                                      values["frame"], values["parent_link"], offset))
    return out


def records_by_joint(records: Iterable[RecordedConstraint]
                     ) -> dict[str, list[RecordedConstraint]]:
    """Recorded fictitious joints grouped by the real joint they measure, in file order."""
    out: dict[str, list[RecordedConstraint]] = {}
    for record in records:
        out.setdefault(record.joint, []).append(record)
    return out
