"""Automated fictitious-joint extension of DH tables (the paper's section 5, automated).

A DH joint has one degree of freedom; the other five relative motions between its two
links are constrained, and their constraint loads are invisible to a DH model. The
paper adds *fictitious joints* (zero mass, held at zero displacement) at the joint of
interest; their actuator forces are the constraint loads. This module inserts those
rows automatically, as pure DH rows in the table's own convention.

Construction. For a request at real joint i with components C on side s:

* The reporting frame J (docs/conventions.md) is ``F_{i-1} Rz(theta_i) Tz(d_i)`` in standard DH and
  ``F_i`` in modified DH. Component ``fx`` is a prismatic row along x_J, ``mx`` a revolute
  row about the line through J's origin along x_J, and so on.
* The group of joint i is the real row plus one row per component: real row first on the
  child side (the fictitious axes then move with q_i), last on the parent side.
* Every intermediate frame sits at J's origin with its z axis along the next (standard)
  or its own (modified) joint axis; x axes are common normals. Each row's parameters
  come from inverting one DH transform, and the construction is accepted only if every
  row reproduces its frame to 1e-12 and the group ends exactly at the original F_i.
* The order of the fictitious rows is the order the user gave, or the first permutation
  of it that pure DH rows can realise. If none can, :class:`ExtensionError` says why and
  lists requests that would work.

The inertia of link i moves to the last row of its group, which ends at F_i. Real rows
keep their names and remember their ``original`` parameters; fictitious rows are named
``<joint>_fict_<component>``, have ``lower = upper = 0``, and carry
``constraint: {joint, component, frame}``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..exceptions import ExtensionError, did_you_mean
from .dh import (
    COMPONENTS,
    SIDES,
    Constraint,
    DHJoint,
    DHTable,
    joint_motion,
    rot_x,
    rot_z,
    row_transform,
    trans,
)

_TOL = 1e-12
_AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


@dataclass(frozen=True)
class FictitiousRequest:
    """Constraint-load components wanted at one real joint.

    Attributes:
        at: Name of the real joint.
        components: Subset of ``fx fy fz mx my mz`` (empty means all five constraint
            components, i.e. all but the one the joint actuates).
        frame: ``"child"`` (reporting frame moves with the joint) or ``"parent"``.
    """

    at: str
    components: tuple[str, ...] = ()
    frame: str = "child"


def parse_request(text: str) -> FictitiousRequest:
    """Parse ``JOINT[:c1,c2,...[:parent|child]]`` as used on the command line.

    ``j3`` means all five constraint components of j3 on the child side.

    Raises:
        ExtensionError: Malformed text or unknown component / frame.
    """
    parts = text.split(":")
    if not parts[0] or len(parts) > 3:
        raise ExtensionError(f"bad fictitious request '{text}': expected "
                             "JOINT[:components[:parent|child]], e.g. j3:fx,fy:child")
    components: tuple[str, ...] = ()
    frame = parts[2] if len(parts) == 3 else "child"
    if len(parts) == 2 and parts[1] in SIDES:  # "j3:parent": all five on that side
        frame = parts[1]
    elif len(parts) > 1 and parts[1]:
        components = tuple(c.strip() for c in parts[1].split(","))
    request = FictitiousRequest(parts[0], components, frame)
    _check_words(request)
    return request


def request_from_dict(data: object, where: str = "fictitious") -> FictitiousRequest:
    """Build a request from a task-file mapping ``{at, components, frame}``."""
    if not isinstance(data, dict) or "at" not in data:
        raise ExtensionError(f"{where}: expected a mapping {{at: JOINT, components: [...], "
                             f"frame: child|parent}}, got {data!r}")
    unknown = set(data) - {"at", "components", "frame"}
    if unknown:
        key = sorted(unknown)[0]
        raise ExtensionError(f"{where}: unknown key '{key}'"
                             f"{did_you_mean(key, ['at', 'components', 'frame'])}")
    comps = data.get("components") or ()
    if isinstance(comps, str):
        comps = [c.strip() for c in comps.split(",")]
    if not isinstance(comps, list | tuple) or not all(isinstance(c, str) for c in comps):
        raise ExtensionError(f"{where}: components: expected a list of fx fy fz mx my mz, "
                             f"got {comps!r}")
    if not isinstance(data["at"], str) or not isinstance(data.get("frame", "child"), str):
        raise ExtensionError(f"{where}: 'at' and 'frame' must be text, got {data!r}")
    request = FictitiousRequest(str(data["at"]), tuple(comps), str(data.get("frame", "child")))
    _check_words(request)
    return request


def _check_words(request: FictitiousRequest) -> None:
    for comp in request.components:
        if comp not in COMPONENTS:
            raise ExtensionError(f"unknown component '{comp}' at joint {request.at}; expected "
                                 f"some of {', '.join(COMPONENTS)}"
                                 f"{did_you_mean(comp, COMPONENTS)}")
    if len(set(request.components)) != len(request.components):
        dup = next(c for c in request.components if request.components.count(c) > 1)
        raise ExtensionError(f"component '{dup}' requested twice at joint {request.at}")
    if request.frame not in SIDES:
        raise ExtensionError(f"unknown frame '{request.frame}' at joint {request.at}; "
                             "expected parent or child")


# --------------------------------------------------------------------------------------
# Inverse of one DH row
# --------------------------------------------------------------------------------------


def solve_row(convention: str, start: np.ndarray, end: np.ndarray) -> tuple[float, ...] | None:
    """DH parameters ``(theta, d, a, alpha)`` of the row moving ``start`` to ``end``.

    Returns ``None`` when no single DH row does (the common-normal conditions fail).
    """
    rel = np.linalg.solve(start, end)
    rot, p = rel[:3, :3], rel[:3, 3]
    if convention == "standard":
        x_new = rot[:, 0]
        if abs(x_new[2]) > 1e-9:
            return None
        theta = math.atan2(x_new[1], x_new[0])
        after_z = rot_z(theta)[:3, :3].T @ rot
        alpha = math.atan2(after_z[2, 1], after_z[1, 1])
        d = p[2]
        a = p[0] * math.cos(theta) + p[1] * math.sin(theta)
    else:
        z_new = rot[:, 2]
        if abs(z_new[0]) > 1e-9:
            return None
        alpha = math.atan2(-z_new[1], z_new[2])
        after_x = rot_x(alpha)[:3, :3].T @ rot
        theta = math.atan2(after_x[1, 0], after_x[0, 0])
        a = p[0]
        d = float(p @ z_new)
    params = (_snap(theta), _snap(d), _snap(a), _snap(alpha))
    if not np.allclose(row_transform(convention, *params), rel, rtol=0, atol=_TOL):
        return None
    return params


def _snap(x: float) -> float:
    """Round floating-point dust away (|x| < 1e-15 -> 0, near ±pi/2 multiples kept exact)."""
    if abs(x) < 1e-15:
        return 0.0
    for k in (-2, -1, 1, 2):
        if abs(x - k * math.pi / 2) < 1e-15:
            return k * math.pi / 2
    return float(x)


# --------------------------------------------------------------------------------------
# One group
# --------------------------------------------------------------------------------------


def _perpendicular(v: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """Unit vector perpendicular to unit ``v``, as close to ``hint`` as possible."""
    w = hint - (hint @ v) * v
    if np.linalg.norm(w) < 1e-9:
        w = np.cross(v, [1.0, 0, 0] if abs(v[0]) < 0.9 else [0, 1.0, 0])
    return w / np.linalg.norm(w)


def _frame(origin: np.ndarray, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, origin
    return out


def _group_rows(convention: str, f_prev: np.ndarray, f_end: np.ndarray, j_frame: np.ndarray,
                axes: Sequence[np.ndarray]) -> list[tuple[float, ...]] | None:
    """DH rows from ``f_prev`` to ``f_end`` whose joint axes are ``axes`` (world, unit).

    All intermediate frames sit at the reporting frame's origin. Returns ``None`` if pure
    DH rows cannot realise this order.
    """
    origin = j_frame[:3, 3]
    m = len(axes) - 1  # number of intermediate frames
    frames = [f_prev]
    if convention == "standard":
        # Row k turns about z of its start frame: intermediate frame k has z = axes[k].
        if abs(f_prev[:3, 2] @ axes[0] - 1) > 1e-9:
            return None
        for k in range(1, m + 1):
            z_prev, z = frames[-1][:3, 2], axes[k]
            normal = np.cross(z_prev, z)
            x = (normal / np.linalg.norm(normal) if np.linalg.norm(normal) > 1e-9
                 else _perpendicular(z, frames[-1][:3, 0]))
            frames.append(_frame(origin, z, x))
    else:
        # Row k turns about z of its end frame: intermediate frame k has z = axes[k - 1].
        if abs(f_end[:3, 2] @ axes[-1] - 1) > 1e-9:
            return None
        for k in range(1, m + 1):
            z, z_next = axes[k - 1], axes[k]
            normal = np.cross(z, z_next)
            x = (normal / np.linalg.norm(normal) if np.linalg.norm(normal) > 1e-9
                 else _perpendicular(z, frames[-1][:3, 0]))
            frames.append(_frame(origin, z, x))
    frames.append(f_end)
    rows = []
    for start, end in itertools.pairwise(frames):
        params = solve_row(convention, start, end)
        if params is None:
            return None
        rows.append(params)
    return rows


def reporting_offset(convention: str, joint: DHJoint) -> np.ndarray:
    """Reporting frame J relative to DH frame {i-1}, at q_i = 0, shape (4, 4).

    Standard DH: ``Rz(theta_i) Tz(d_i)``; modified DH: the whole row (J = F_i). At joint
    value q, the child-side J is this times ``joint_motion(type, q)``.
    """
    theta, d, a, alpha = joint.dh_original
    if convention == "standard":
        return rot_z(theta) @ trans(z=d)
    return row_transform(convention, theta, d, a, alpha)


def site_parent_link(table: DHTable, joint_name: str) -> str:
    """URDF link on the parent side of real joint ``joint_name``'s group (J is fixed to it
    at q = 0): ``base_link`` for the first joint."""
    start = table.group_owner().index(joint_name)  # first row of the joint's group
    return "base_link" if start == 0 else table.link_name(start - 1)


def _axis_of(component: str) -> str:
    return component[1]


def default_components(joint: DHJoint) -> tuple[str, ...]:
    """All five constraint components of a joint (all but the actuated one)."""
    return tuple(c for c in COMPONENTS if c != joint.actuated_component)


def _why(convention: str, side: str, joint: DHJoint) -> str:
    free_z = "mz" if joint.type == "prismatic" else "fz"  # the z component not actuated
    if convention == "standard" and side == "parent":
        return (f"in standard DH the first inserted row turns about / slides along z_(i-1), "
                f"which is the joint axis itself, so on the parent side the set must include "
                f"{free_z}")
    if convention == "standard":
        return ("in standard DH the last row of the group must end at DH frame {i}, whose x "
                "axis (x of the reporting frame) has to be perpendicular to that row's axis, "
                "so the set must include a component along y or z")
    if side == "child":
        return (f"in modified DH the last row of the group ends at frame {{i}}, whose z axis "
                f"is the joint axis, so on the child side the set must include {free_z}")
    return ("in modified DH the first inserted row starts at frame {i-1}: its axis must be "
            "perpendicular to x_(i-1) and, unless d_i = 0, along the joint axis; "
            f"include {free_z}")


class _Extender:
    """Extends one table, joint by joint."""

    def __init__(self, table: DHTable) -> None:
        self.table = table

    def group(self, index: int, components: Sequence[str], side: str) -> list[DHJoint] | None:
        """Rows replacing row ``index`` for this request, or ``None`` if not realisable."""
        table, joint = self.table, self.table.joints[index]
        frames = table.frames()
        f_prev, f_end = frames[index], frames[index + 1]
        j_frame = f_prev @ reporting_offset(table.convention, joint)
        real_axis = j_frame[:3, 2]
        for order in _orders(components):
            axes = [j_frame[:3, :3] @ _AXES[_axis_of(c)] for c in order]
            axes = [real_axis, *axes] if side == "child" else [*axes, real_axis]
            rows = _group_rows(table.convention, f_prev, f_end, j_frame, axes)
            if rows is not None:
                return self._build(joint, order, side, rows)
        return None

    def _build(self, joint: DHJoint, order: Sequence[str], side: str,
               rows: list[tuple[float, ...]]) -> list[DHJoint]:
        fict = [
            DHJoint(
                name=f"{joint.name}_fict_{comp}",
                type="prismatic" if comp.startswith("f") else "revolute",
                lower=0.0, upper=0.0, fictitious=True,
                constraint=Constraint(joint.name, comp, side),
            )
            for comp in order
        ]
        real = replace(joint, original=joint.dh_original)
        group = [real, *fict] if side == "child" else [*fict, real]
        group = [replace(row, theta=p[0], d=p[1], a=p[2], alpha=p[3])
                 for row, p in zip(group, rows, strict=True)]
        if side == "child":
            # The link's body belongs at the group's last row, which ends at F_i.
            body = group[0]
            group[-1] = replace(group[-1], mass=body.mass, com=body.com, inertia=body.inertia)
            group[0] = replace(body, mass=0.0, com=np.zeros(3), inertia=np.zeros((3, 3)))
        return group

    def apply(self, request: FictitiousRequest) -> DHTable:
        table = self.table
        try:
            index = table.index(request.at)
        except KeyError as exc:
            raise ExtensionError(f"{_table_label(table)}: {exc.args[0]}") from None
        joint = table.joints[index]
        if joint.fictitious:
            raise ExtensionError(f"{_table_label(table)}: joint {joint.name} is itself "
                                 "fictitious; request loads at a real joint")
        if any(j.constraint is not None and j.constraint.joint == joint.name
               for j in table.joints):
            raise ExtensionError(f"{_table_label(table)}: joint {joint.name} already has "
                                 "fictitious rows; give all its components in one request")
        components = request.components or default_components(joint)
        if joint.actuated_component in components:
            raise ExtensionError(
                f"{_table_label(table)}: component {joint.actuated_component} at joint "
                f"{joint.name} is what the {joint.type} joint itself actuates (its torque / "
                f"force), not a constraint load; ask for some of "
                f"{', '.join(default_components(joint))}")
        clash = sorted({f"{joint.name}_fict_{c}" for c in components} & set(table.names))
        if clash:
            raise ExtensionError(f"{_table_label(table)}: cannot name the fictitious rows of "
                                 f"{joint.name}: row {clash[0]} already exists; rename it")
        group = self.group(index, components, request.frame)
        if group is None:
            raise ExtensionError(self._explain(index, components, request.frame))
        rows = list(table.joints)
        rows[index:index + 1] = group
        return table.with_joints(rows)

    def _explain(self, index: int, components: Sequence[str], side: str) -> str:
        joint = self.table.joints[index]
        other = "parent" if side == "child" else "child"
        works: list[str] = []
        if self.group(index, components, other) is not None:
            works.append(f"{joint.name}:{','.join(components)}:{other}")
        for extra in default_components(joint):
            if extra not in components and self.group(index, [*components, extra],
                                                      side) is not None:
                works.append(f"{joint.name}:{','.join([*components, extra])}:{side}")
        hint = f"; requests that work: {'; '.join(works[:4])}" if works else ""
        return (f"{_table_label(self.table)}: components {','.join(components)} cannot be "
                f"realised with pure DH rows on the {side} side of {self.table.convention}-DH "
                f"{joint.type} joint {joint.name}: {_why(self.table.convention, side, joint)}"
                f"{hint}")


def _orders(components: Sequence[str]) -> Iterable[tuple[str, ...]]:
    """The user's order first, then every other permutation (deterministic)."""
    yield tuple(components)
    for perm in itertools.permutations(components):
        if perm != tuple(components):
            yield perm


def _table_label(table: DHTable) -> str:
    return str(table.path) if table.path is not None else f"table '{table.name}'"


def extend(table: DHTable, requests: Iterable[FictitiousRequest]) -> DHTable:
    """Insert fictitious rows for every request; returns a new, valid DH table.

    With all fictitious variables at zero, every original DH frame {i} is reproduced at
    the row that carries link i's body, and the tool frame too.

    Raises:
        ExtensionError: Unknown joint, actuated or duplicate component, a joint requested
            twice, or a subset that pure DH rows cannot realise on the requested side.
    """
    requests = list(requests)
    seen: set[str] = set()
    for request in requests:
        _check_words(request)
        if request.at in seen:
            raise ExtensionError(f"joint {request.at} requested twice; give all its "
                                 "components in one request")
        seen.add(request.at)
    out = table
    for request in requests:
        out = _Extender(out).apply(request)
    return replace(out, path=None)


@dataclass(frozen=True)
class ConstraintRow:
    """One fictitious row of an extended table and what it measures.

    Attributes:
        row: Row index in the extended table (= velocity index in its model).
        name: Row name, ``<joint>_fict_<component>``.
        joint: Real joint measured.
        component: ``fx`` ... ``mz`` in the joint's reporting frame.
        frame: ``"child"`` or ``"parent"``.
    """

    row: int
    name: str
    joint: str
    component: str
    frame: str


def constraint_map(table: DHTable) -> list[ConstraintRow]:
    """The mapping from extended rows to (real joint, component), in row order."""
    return [ConstraintRow(i, j.name, j.constraint.joint, j.constraint.component,
                          j.constraint.frame)
            for i, j in enumerate(table.joints) if j.constraint is not None]


def reporting_frame(table: DHTable, joint_name: str, q: np.ndarray | None = None,
                    frame: str = "child") -> np.ndarray:
    """World pose of the reporting frame J of a real joint at joint values q, (4, 4).

    Works on original and extended tables alike (``original`` parameters are used).
    """
    index = table.index(joint_name)
    q = np.zeros(table.dof) if q is None else np.asarray(q, dtype=float)
    joint = table.joints[index]
    pose = table.frames(q)[index] @ reporting_offset(table.convention, joint)
    group_start = index
    while group_start > 0 and table.joints[group_start - 1].constraint is not None and \
            table.joints[group_start - 1].constraint.joint == joint_name:
        group_start -= 1
    if group_start != index:
        # Parent side: fictitious rows sit before the real row; J hangs off F_(group start).
        pose = table.frames(q)[group_start] @ reporting_offset(table.convention, joint)
    if frame == "child":
        pose = pose @ joint_motion(joint.type, float(q[index]))
    return pose
