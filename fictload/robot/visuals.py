"""Visual geometry of a DH table's URDF, so any URDF viewer (meshcat, RViz, yourdfpy) shows it.

Visuals only: masses, inertias and collisions are untouched. The rule is one for every table:

* **links** are capsules (a cylinder plus a sphere at each end) along the two legs of each
  row -- ``d`` along the joint axis and ``a`` along the common normal -- and from the last
  frame to the tool point. A leg's radius follows its row's mass as a solid cylinder of body
  density (:data:`DENSITY`): ``r = sqrt(m / (rho pi L))``, clamped between :data:`MIN_RADIUS`
  and :data:`MAX_RADIUS` of the chain's reach, so a human's trunk is wide and its forearm
  thin, and a massless link is a thin rod;
* **real revolute joints** are cylinders along their axis, or spheres where several joint
  axes meet in one point (a spine level, a shoulder: a ball joint drawn as such); real
  prismatic joints are boxes along their axis; their size is 1.3 times the thinner link
  they join, at most 1.3 :data:`JOINT_RADIUS` of the reach. Fictitious rows get no joint
  marker.

Each visual lives on the link whose frame it is fixed in: in standard DH both legs of row i
are fixed in the helper link ``<joint>_axis`` (frame ``F_{i-1} Rz(theta + q) Tz(d)``); in
modified DH the ``a`` leg is fixed in the parent link and the ``d`` leg in the row's link.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dh import DHTable

DENSITY = 1050.0
"""Body density used to size link radii from masses [kg/m^3] (soft tissue, about water)."""

MIN_RADIUS = 0.01
"""Smallest link radius, as a fraction of the chain's reach (sum of |a| + |d|)."""

MAX_RADIUS = 0.1
"""Largest link radius, as a fraction of the chain's reach."""

JOINT_RADIUS = 0.03
"""Joint markers are at most 1.3 times this fraction of the chain's reach in radius."""

LINK_RGBA = (0.62, 0.68, 0.78, 1.0)
JOINT_RGBA = (0.93, 0.55, 0.16, 1.0)
_EPS = 1e-9


@dataclass(frozen=True)
class Material:
    """A named colour (URDF ``<material>``).

    Attributes:
        name: Material name.
        rgba: Red, green, blue, alpha in [0, 1].
    """

    name: str
    rgba: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class Visual:
    """One URDF ``<visual>``: a primitive shape at a pose in its link's frame.

    Attributes:
        name: Visual name.
        origin: Pose of the shape in the link frame, shape (4, 4).
        shape: ``"cylinder"`` (along its z), ``"sphere"`` or ``"box"``.
        size: ``(radius, length)``, ``(radius,)`` or ``(x, y, z)`` [m] by shape.
        material: Its colour.
    """

    name: str
    origin: np.ndarray
    shape: str
    size: tuple[float, ...]
    material: Material


def _along(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Pose (4, 4) centred between two points with z along ``end - start``."""
    axis = (end - start) / np.linalg.norm(end - start)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(axis, x), axis])
    pose[:3, 3] = (start + end) / 2
    return pose


def _at(point: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = point
    return pose


def _capsule(name: str, start: np.ndarray, end: np.ndarray, radius: float,
             material: Material) -> list[Visual]:
    length = float(np.linalg.norm(end - start))
    return [Visual(f"{name}_body", _along(start, end), "cylinder", (radius, length), material),
            Visual(f"{name}_end0", _at(start), "sphere", (radius,), material),
            Visual(f"{name}_end1", _at(end), "sphere", (radius,), material)]


def reach(table: DHTable) -> float:
    """Sum of the legs |a| + |d| of every row and the tool offset [m] (at least 1e-3)."""
    legs = sum(abs(j.a) + abs(j.d) for j in table.joints)
    return max(legs + float(np.linalg.norm(np.asarray(table.tool)[:3, 3])), 1e-3)


def leg_radius(mass: float, length: float, scale: float) -> float:
    """Radius [m] of a solid cylinder of :data:`DENSITY`, clamped to the chain's ``scale``."""
    radius = np.sqrt(mass / (DENSITY * np.pi * length)) if mass > 0 and length > 0 else 0.0
    return float(np.clip(radius, MIN_RADIUS * scale, MAX_RADIUS * scale))


def _axis_origins(table: DHTable) -> np.ndarray:
    """World point on each row's joint axis at q = 0 (the axis frame's origin), (n, 3)."""
    frames = table.frames()
    index = np.arange(len(table.joints)) + (0 if table.convention == "standard" else 1)
    return frames[index, :3, 3]


def _touching(table: DHTable, radii: list[float], row: int) -> list[float]:
    """Radii of the nearest legs before and after a joint (the segments it connects)."""
    def has_leg(k: int) -> bool:
        return abs(table.joints[k].a) + abs(table.joints[k].d) > _EPS

    before = [radii[k] for k in range(row - 1, -1, -1) if has_leg(k)][:1]
    after = [radii[k] for k in range(row, len(table.joints)) if has_leg(k)][:1]
    return before + after or [radii[row]]


def table_visuals(table: DHTable) -> dict[str, list[Visual]]:
    """Visuals per URDF link name of :func:`fictload.robot.urdf.table_to_urdf_string`."""
    scale = reach(table)
    link_mat = Material("fictload_link", LINK_RGBA)
    joint_mat = Material("fictload_joint", JOINT_RGBA)
    out: dict[str, list[Visual]] = {}
    standard = table.convention == "standard"
    origins = _axis_origins(table)
    radii = []
    for row, joint in enumerate(table.joints):
        length = abs(joint.a) + abs(joint.d)
        radius = leg_radius(joint.mass, length, scale)
        radii.append(radius)
        own = f"{joint.name}_axis" if standard else table.link_name(row)
        parent = "base_link" if row == 0 else table.link_name(row - 1)
        legs = [("d", own, np.array([0.0, 0.0, -joint.d]), np.zeros(3)),
                ("a", own if standard else parent, np.zeros(3), np.array([joint.a, 0.0, 0.0]))]
        for leg, link, start, end in legs:
            if np.linalg.norm(end - start) > _EPS:
                out.setdefault(link, []).extend(
                    _capsule(f"{joint.name}_leg_{leg}", start, end, radius, link_mat))
    tool = np.asarray(table.tool)[:3, 3]
    if np.linalg.norm(tool) > _EPS:
        last = table.joints[-1]
        out.setdefault(table.link_name(len(table.joints) - 1), []).extend(
            _capsule("tool_leg", np.zeros(3), tool,
                     leg_radius(last.mass, float(np.linalg.norm(tool)), scale), link_mat))
    for row, joint in enumerate(table.joints):
        if joint.constraint is not None:
            continue
        # Slightly wider than the thinner segment it joins, but never a ball wider than a
        # limb (inside a trunk the spine's joints stay hidden, as a real spine's do).
        size = 1.3 * min(*_touching(table, radii, row), JOINT_RADIUS * scale)
        shared = any(np.linalg.norm(origins[row] - origins[k]) < _EPS
                     for k in (row - 1, row + 1) if 0 <= k < len(table.joints)
                     and table.joints[k].constraint is None)
        # The marker sits where the axis frame's origin is: standard DH's axis link starts
        # d along the axis, modified DH's row link is on the axis.
        pose = _at(np.array([0.0, 0.0, -joint.d]) if standard else np.zeros(3))
        link = f"{joint.name}_axis" if standard else table.link_name(row)
        if joint.type == "prismatic":
            shape, dims = "box", (size, size, 3 * size)
        elif shared:
            shape, dims = "sphere", (size,)
        else:
            shape, dims = "cylinder", (size, 2.2 * size)
        out.setdefault(link, []).append(Visual(f"{joint.name}_joint", pose, shape, dims,
                                               joint_mat))
    return out
