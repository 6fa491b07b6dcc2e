"""DH table files (YAML or JSON): reading with validation, and writing.

The file format is documented in docs/formats.md ("DH table files"); :func:`load_table` validates
a file and raises :class:`~fictload.exceptions.TableError` naming the file, the joint and the
field; :func:`save_table` writes a table back in the same schema. The data model itself is
in :mod:`fictload.robot.dh`.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..exceptions import FileError, TableError, did_you_mean
from ..files import read_structured_file, write_text_atomic
from .dh import (
    COMPONENTS,
    CONVENTIONS,
    DEFAULT_COULOMB_VELOCITY,
    DEFAULT_GRAVITY,
    JOINT_TYPES,
    SIDES,
    Constraint,
    DHJoint,
    DHTable,
    rpy_matrix,
)


class InertiaWarning(UserWarning):
    """Inertia accepted although it breaks the triangle inequality (common in old tables)."""


_TABLE_KEYS = {"name", "convention", "gravity", "base", "tool", "joints", "description",
               "source"}
_JOINT_KEYS = {"name", "type", "theta", "d", "a", "alpha", "lower", "upper", "effort",
               "velocity", "mass", "com", "inertia", "damping", "stiffness", "rest", "coulomb",
               "coulomb_velocity", "fictitious", "constraint", "original", "source"}
_REQUIRED_JOINT_KEYS = ("name", "type", "theta", "d", "a", "alpha", "lower", "upper")
_INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
_POSE_KEYS = {"xyz", "rpy"}


class _Reader:
    """Validates one table mapping; every error names file, joint and field."""

    def __init__(self, source: str, strict: bool) -> None:
        self.source = source
        self.strict = strict

    def fail(self, reason: str, joint: str | None = None, fld: str | None = None) -> TableError:
        return TableError(self.source, reason, joint=joint, field=fld)

    def check_keys(self, data: Mapping[str, Any], allowed: set[str], joint: str | None,
                   what: str) -> None:
        for key in data:
            if not isinstance(key, str) or key not in allowed:
                hint = did_you_mean(str(key), sorted(allowed))
                raise self.fail(f"unknown key '{key}' in {what}{hint}", joint)

    def number(self, value: Any, joint: str | None, fld: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(f"expected a number, got {value!r}", joint, fld)
        if not math.isfinite(value):
            raise self.fail(f"expected a finite number, got {value!r}", joint, fld)
        return float(value)

    def vector(self, value: Any, n: int, joint: str | None, fld: str) -> np.ndarray:
        if not isinstance(value, list | tuple) or len(value) != n:
            raise self.fail(f"expected a list of {n} numbers, got {value!r}", joint, fld)
        return np.array([self.number(v, joint, fld) for v in value])

    def pose(self, value: Any, fld: str) -> np.ndarray:
        if value is None:
            return np.eye(4)
        if isinstance(value, Mapping):
            self.check_keys(value, _POSE_KEYS, None, f"'{fld}'")
            xyz = self.vector(value.get("xyz", [0, 0, 0]), 3, None, f"{fld}.xyz")
            rpy = self.vector(value.get("rpy", [0, 0, 0]), 3, None, f"{fld}.rpy")
            out = np.eye(4)
            out[:3, :3] = rpy_matrix(rpy)
            out[:3, 3] = xyz
            return out
        if isinstance(value, list) and len(value) == 4:
            rows = [self.vector(r, 4, None, fld) for r in value]
            out = np.array(rows)
            rot = out[:3, :3]
            if not np.allclose(out[3], [0, 0, 0, 1], atol=1e-12):
                raise self.fail("last row of a homogeneous matrix must be [0, 0, 0, 1]",
                                None, fld)
            if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
                raise self.fail("rotation part is not a proper rotation matrix", None, fld)
            return out
        raise self.fail("expected a 4x4 matrix or a mapping {xyz: [...], rpy: [...]}",
                        None, fld)

    def inertia(self, value: Any, joint: str) -> np.ndarray:
        if isinstance(value, Mapping):
            self.check_keys(value, set(_INERTIA_KEYS), joint, "'inertia'")
            missing = [k for k in _INERTIA_KEYS[:3] if k not in value]
            if missing:
                raise self.fail(f"inertia mapping lacks {', '.join(missing)}", joint, "inertia")
            v = {k: self.number(value.get(k, 0.0), joint, f"inertia.{k}") for k in _INERTIA_KEYS}
            mat = np.array([[v["ixx"], v["ixy"], v["ixz"]],
                            [v["ixy"], v["iyy"], v["iyz"]],
                            [v["ixz"], v["iyz"], v["izz"]]])
        elif isinstance(value, list) and len(value) == 3:
            mat = np.array([self.vector(r, 3, joint, "inertia") for r in value])
        else:
            raise self.fail("expected a 3x3 nested list or a mapping with ixx, iyy, izz, "
                            f"ixy, ixz, iyz, got {value!r}", joint, "inertia")
        scale = max(1.0, float(np.abs(mat).max()))
        if not np.allclose(mat, mat.T, atol=1e-12 * scale):
            raise self.fail("inertia matrix is not symmetric", joint, "inertia")
        principal = np.linalg.eigvalsh(mat)
        if principal.min() < -1e-12 * scale:
            raise self.fail(f"inertia has a negative principal moment ({principal.min():.6g})",
                            joint, "inertia")
        a, b, c = principal
        if a + b < c - 1e-9 * scale:
            msg = (f"{self.source}: joint {joint}: inertia principal moments {a:.6g}, {b:.6g}, "
                   f"{c:.6g} break the triangle inequality (no rigid body has them)")
            if self.strict:
                raise self.fail("principal moments break the triangle inequality "
                                f"({a:.6g} + {b:.6g} < {c:.6g}); rejected under --strict",
                                joint, "inertia")
            warnings.warn(msg, InertiaWarning, stacklevel=4)
        return mat

    def joint(self, data: Any, index: int, convention: str) -> DHJoint:
        label = f"#{index + 1}"
        if not isinstance(data, Mapping):
            raise self.fail(f"expected a mapping of joint fields, got {data!r}", label)
        if isinstance(data.get("name"), str):
            label = data["name"]
        self.check_keys(data, _JOINT_KEYS, label, "joint")
        for key in _REQUIRED_JOINT_KEYS:
            if key not in data:
                raise self.fail("missing required field", label, key)
        name = data["name"]
        if not isinstance(name, str) or not name.strip() or any(ch.isspace() for ch in name):
            raise self.fail(f"expected a non-empty name without spaces, got {name!r}",
                            label, "name")
        jtype = data["type"]
        if jtype not in JOINT_TYPES:
            raise self.fail(f"unknown type {jtype!r}; expected one of "
                            f"{', '.join(JOINT_TYPES)}{did_you_mean(str(jtype), JOINT_TYPES)}",
                            label, "type")
        values: dict[str, Any] = {"name": name, "type": jtype}
        for key in ("theta", "d", "a", "alpha", "lower", "upper", "damping", "stiffness",
                    "rest", "coulomb", "coulomb_velocity"):
            if key in data:
                values[key] = self.number(data[key], label, key)
        for key in ("effort", "velocity"):
            if data.get(key) is not None:
                values[key] = self.number(data[key], label, key)
                if values[key] <= 0:
                    raise self.fail(f"expected a positive limit, got {values[key]}", label, key)
        if values["lower"] > values["upper"]:
            raise self.fail(f"lower ({values['lower']}) > upper ({values['upper']})",
                            label, "lower")
        for key in ("damping", "stiffness", "coulomb"):
            if values.get(key, 0.0) < 0:
                raise self.fail(f"expected a non-negative value, got {values[key]}", label, key)
        if values.get("coulomb_velocity", 1.0) <= 0:
            raise self.fail("expected a positive smoothing velocity", label, "coulomb_velocity")
        mass = self.number(data.get("mass", 0.0), label, "mass")
        if mass < 0:
            raise self.fail(f"negative mass ({mass})", label, "mass")
        values["mass"] = mass
        if mass > 0:
            for key in ("com", "inertia"):
                if key not in data:
                    raise self.fail(f"required when mass > 0 (link {name} has mass {mass})",
                                    label, key)
        if "com" in data:
            values["com"] = self.vector(data["com"], 3, label, "com")
        if "inertia" in data:
            values["inertia"] = self.inertia(data["inertia"], label)
        fict = data.get("fictitious", False)
        if not isinstance(fict, bool):
            raise self.fail(f"expected true or false, got {fict!r}", label, "fictitious")
        values["fictitious"] = fict
        if "constraint" in data:
            values["constraint"] = self.constraint(data["constraint"], label)
        if fict and "constraint" not in values:
            raise self.fail("a fictitious row needs 'constraint: {joint, component, frame}'",
                            label, "constraint")
        if fict and (values["lower"] != 0 or values["upper"] != 0):
            raise self.fail("fictitious rows are held at zero: lower = upper = 0", label,
                            "lower" if values["lower"] != 0 else "upper")
        if not fict and "constraint" in values:
            raise self.fail("only fictitious rows carry 'constraint'", label, "constraint")
        if "original" in data:
            orig = data["original"]
            if not isinstance(orig, Mapping):
                raise self.fail("expected a mapping {theta, d, a, alpha}", label, "original")
            self.check_keys(orig, {"theta", "d", "a", "alpha"}, label, "'original'")
            values["original"] = tuple(
                self.number(orig.get(k, 0.0), label, f"original.{k}")
                for k in ("theta", "d", "a", "alpha"))
        if "source" in data:
            if not isinstance(data["source"], str):
                raise self.fail("expected text", label, "source")
            values["source"] = data["source"]
        return DHJoint(**values)

    def constraint(self, value: Any, joint: str) -> Constraint:
        if not isinstance(value, Mapping):
            raise self.fail("expected a mapping {joint, component, frame}", joint, "constraint")
        self.check_keys(value, {"joint", "component", "frame"}, joint, "'constraint'")
        for key in ("joint", "component", "frame"):
            if not isinstance(value.get(key), str):
                raise self.fail("missing or not text", joint, f"constraint.{key}")
        if value["component"] not in COMPONENTS:
            raise self.fail(f"expected one of {', '.join(COMPONENTS)}", joint,
                            "constraint.component")
        if value["frame"] not in SIDES:
            raise self.fail("expected parent or child", joint, "constraint.frame")
        return Constraint(value["joint"], value["component"], value["frame"])

    def groups(self, joints: Sequence[DHJoint], real: Mapping[str, DHJoint]) -> None:
        """Fictitious rows sit next to their real row: after it (child), before (parent).

        A real row and its fictitious rows form a contiguous group whose last row carries
        the link's body; every other row of the group is massless.
        """
        owner = [j.constraint.joint if j.constraint else j.name for j in joints]
        for i, joint in enumerate(joints):
            c = joint.constraint
            if c is not None:
                if c.component == real[c.joint].actuated_component:
                    raise self.fail(f"component {c.component} is what {real[c.joint].type} "
                                    f"joint {c.joint} actuates, not a constraint load",
                                    joint.name, "constraint.component")
                index = next(k for k, j in enumerate(joints) if j.name == c.joint)
                between = joints[min(i, index) + 1:max(i, index)]
                side_ok = (i > index) == (c.frame == "child")
                if not side_ok or any(o.constraint is None or o.constraint.joint != c.joint
                                      for o in between):
                    where = "after" if c.frame == "child" else "before"
                    raise self.fail(f"a {c.frame}-side fictitious row of {c.joint} must come "
                                    f"right {where} joint {c.joint} (with only {c.joint}'s "
                                    "other fictitious rows between)", joint.name, "constraint")
            ends_group = i + 1 == len(joints) or owner[i + 1] != owner[i]
            if not ends_group and (joint.mass > 0 or np.any(joint.com)
                                   or np.any(joint.inertia)):
                raise self.fail(f"link {owner[i]}'s body must sit on the last row of its group "
                                "(the row that ends at its DH frame); this row is inside the "
                                "group and must be massless", joint.name, "mass")

    def table(self, data: Any) -> DHTable:
        if not isinstance(data, Mapping):
            raise self.fail("expected a mapping with keys name, convention, joints, ...")
        self.check_keys(data, _TABLE_KEYS, None, "table")
        for key in ("name", "joints"):
            if key not in data:
                raise self.fail("missing required field", None, key)
        name = data["name"]
        if not isinstance(name, str) or not name.strip():
            raise self.fail(f"expected a non-empty name, got {name!r}", None, "name")
        convention = data.get("convention", "standard")
        if convention not in CONVENTIONS:
            raise self.fail(f"unknown convention {convention!r}; expected standard or modified"
                            f"{did_you_mean(str(convention), CONVENTIONS)}", None, "convention")
        gravity = self.vector(data.get("gravity", list(DEFAULT_GRAVITY)), 3, None, "gravity")
        rows = data["joints"]
        if not isinstance(rows, list) or not rows:
            raise self.fail("expected a non-empty list of joints", None, "joints")
        joints = tuple(self.joint(row, i, convention) for i, row in enumerate(rows))
        seen: set[str] = set()
        for joint in joints:
            if joint.name in seen:
                raise self.fail("duplicate joint name", joint.name, "name")
            seen.add(joint.name)
        real = {j.name: j for j in joints if not j.fictitious}
        for joint in joints:
            if joint.constraint is not None and joint.constraint.joint not in real:
                raise self.fail(f"constraint refers to unknown real joint "
                                f"'{joint.constraint.joint}'", joint.name, "constraint.joint")
        self.groups(joints, real)
        for key in ("description", "source"):
            if key in data and not isinstance(data[key], str):
                raise self.fail("expected text", None, key)
        return DHTable(
            name=name,
            convention=convention,
            joints=joints,
            gravity=gravity,
            base=self.pose(data.get("base"), "base"),
            tool=self.pose(data.get("tool"), "tool"),
            description=data.get("description"),
            source=data.get("source"),
        )


def table_from_dict(data: Mapping[str, Any], source: str = "<dict>",
                    strict: bool = False) -> DHTable:
    """Validate a table mapping (the parsed YAML/JSON) and build a :class:`DHTable`.

    Args:
        data: Parsed file contents.
        source: Name used in error messages.
        strict: Reject inertias that break the triangle inequality instead of warning.

    Raises:
        TableError: The mapping is not a valid table.
    """
    return _Reader(source, strict).table(data)


def load_table(path: str | Path, strict: bool = False) -> DHTable:
    """Load and validate a DH table file (YAML, or JSON by ``.json`` suffix).

    Raises:
        TableError: The file is missing, unparsable, or not a valid table.
    """
    path = Path(path)
    try:
        data = read_structured_file(path)
    except FileError as exc:
        raise TableError(exc.source, exc.reason) from None
    table = table_from_dict(data, str(path), strict)
    return replace(table, path=path)


# --------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------


def _clean(x: float) -> float:
    """Drop floating-point dust (|x| < 1e-15) so written tables read cleanly."""
    return 0.0 if abs(x) < 1e-15 else float(x)


def _pose_to_data(pose: np.ndarray) -> list[list[float]] | None:
    if np.array_equal(pose, np.eye(4)):
        return None
    return [[_clean(v) for v in row] for row in pose]


def joint_to_dict(joint: DHJoint) -> dict[str, Any]:
    """Mapping of one row in the file schema (defaults omitted where they are noise)."""
    out: dict[str, Any] = {
        "name": joint.name, "type": joint.type,
        "theta": _clean(joint.theta), "d": _clean(joint.d),
        "a": _clean(joint.a), "alpha": _clean(joint.alpha),
        "lower": joint.lower, "upper": joint.upper,
    }
    for key in ("effort", "velocity"):
        if getattr(joint, key) is not None:
            out[key] = getattr(joint, key)
    out["mass"] = joint.mass
    if joint.mass > 0 or np.any(joint.com) or np.any(joint.inertia):
        out["com"] = [_clean(v) for v in joint.com]
        out["inertia"] = [[_clean(v) for v in row] for row in joint.inertia]
    for key in ("damping", "stiffness", "rest", "coulomb"):
        if getattr(joint, key):
            out[key] = getattr(joint, key)
    if joint.coulomb and joint.coulomb_velocity != DEFAULT_COULOMB_VELOCITY:
        out["coulomb_velocity"] = joint.coulomb_velocity
    if joint.fictitious:
        out["fictitious"] = True
    if joint.constraint is not None:
        c = joint.constraint
        out["constraint"] = {"joint": c.joint, "component": c.component, "frame": c.frame}
    if joint.original is not None:
        out["original"] = dict(zip(("theta", "d", "a", "alpha"),
                                   (_clean(v) for v in joint.original), strict=True))
    if joint.source:
        out["source"] = joint.source
    return out


def table_to_dict(table: DHTable) -> dict[str, Any]:
    """Mapping of a table in the file schema; :func:`table_from_dict` reads it back."""
    out: dict[str, Any] = {"name": table.name}
    if table.description:
        out["description"] = table.description
    if table.source:
        out["source"] = table.source
    out["convention"] = table.convention
    out["gravity"] = [float(g) for g in table.gravity]
    for key in ("base", "tool"):
        pose = _pose_to_data(getattr(table, key))
        if pose is not None:
            out[key] = pose
    out["joints"] = [joint_to_dict(j) for j in table.joints]
    return out


def dump_table(table: DHTable, fmt: str = "yaml") -> str:
    """Text of a table file in YAML or JSON."""
    data = table_to_dict(table)
    if fmt == "json":
        return json.dumps(data, indent=2) + "\n"
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def save_table(table: DHTable, path: str | Path) -> None:
    """Write a table file; the format follows the suffix (``.json`` or YAML)."""
    path = Path(path)
    text = dump_table(table, "json" if path.suffix.lower() == ".json" else "yaml")
    write_text_atomic(path, text)
