"""Plain-text reports of DH tables and fictitious-joint mappings (for the CLI and users)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .dh import DHTable
from .fictitious import constraint_map

if TYPE_CHECKING:  # the CLI imports this module at start-up: no Pinocchio/URDF stack here
    from .model import RobotModel


def format_angle(value: float) -> str:
    """An angle [rad] as a multiple of pi when it is one (``-π/2``), else a number."""
    for den in (1, 2, 3, 4, 6):
        k = value * den / math.pi
        if abs(k - round(k)) < 1e-12 and round(k) != 0:
            num = round(k)
            sign = "-" if num < 0 else ""
            num = abs(num)
            top = "π" if num == 1 else f"{num}π"
            return f"{sign}{top}" if den == 1 else f"{sign}{top}/{den}"
    return _num(value)


def _num(value: float) -> str:
    if abs(value) < 1e-15:
        return "0"
    return f"{value:.6g}"


def _with_variable(text: str, var: str) -> str:
    return var if text == "0" else f"{text} + {var}"


def _grid(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    def line(cells: Sequence[str]) -> str:
        return "  ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip()

    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def format_dh_table(table: DHTable) -> str:
    """The DH parameters like the paper's Table 3: ``theta = -π/2 + q19`` etc."""
    rows = []
    for k, joint in enumerate(table.joints, start=1):
        var = f"q{k}"
        theta, d = format_angle(joint.theta), _num(joint.d)
        if joint.type == "revolute":
            theta = _with_variable(theta, var)
        else:
            d = _with_variable(d, var)
        role = "real"
        if joint.constraint is not None:
            c = joint.constraint
            role = f"fictitious: {c.joint} {c.component} ({c.frame})"
        rows.append([str(k), joint.name, joint.type[0].upper(), theta, d,
                     format_angle(joint.alpha), _num(joint.a), role])
    head = f"{table.name} ({table.convention} DH, {table.dof} rows)"
    return head + "\n" + _grid(["#", "joint", "R/P", "θ [rad]", "d [m]", "α [rad]", "a [m]",
                                "role"], rows)


def format_limits(table: DHTable) -> str:
    """Masses, centres of mass and limits of every row."""
    rows = []
    for joint in table.joints:
        unit = "rad" if joint.type == "revolute" else "m"
        effort = "-" if joint.effort is None else f"{joint.effort:g}"
        rows.append([joint.name, f"{joint.mass:g}",
                     "[" + ", ".join(_num(c) for c in joint.com) + "]",
                     f"[{_num(joint.lower)}, {_num(joint.upper)}] {unit}", effort])
    g = ", ".join(f"{v:g}" for v in table.gravity)
    return (_grid(["joint", "mass [kg]", "com in {i} [m]", "limits", "effort [N m|N]"], rows)
            + f"\ngravity [{g}] m/s^2, total mass {sum(j.mass for j in table.joints):g} kg")


def format_mapping(table: DHTable) -> str:
    """Which extended row measures which (real joint, component)."""
    rows = [[str(r.row + 1), r.name, r.joint, r.component, r.frame]
            for r in constraint_map(table)]
    if not rows:
        return "no fictitious joints"
    return _grid(["#", "fictitious joint", "measures joint", "component", "frame"], rows)


_AXES = {"X": "x", "Y": "y", "Z": "z"}


def joint_type(model: Any, name: str) -> str:
    """A Pinocchio joint's type in URDF words: ``revolute (z)``, ``continuous``,
    ``prismatic (x)``, ... (the axis in the joint's frame when Pinocchio aligned it)."""
    short = model.joints[model.getJointId(name)].shortname().removeprefix("JointModel")
    for prefix, kind in (("RUB", "continuous"), ("R", "revolute"), ("P", "prismatic")):
        axis = short.removeprefix(prefix)
        if short.startswith(prefix) and axis in _AXES:
            return f"{kind} ({_AXES[axis]})"
    words = {"RevoluteUnboundedUnaligned": "continuous", "RevoluteUnaligned": "revolute",
             "PrismaticUnaligned": "prismatic", "FreeFlyer": "floating"}
    return words.get(short, short.lower())


def joint_unit(model: Any, name: str) -> str:
    """The unit of a joint's position: ``m`` for a prismatic joint, else ``rad``."""
    return "m" if joint_type(model, name).startswith("prismatic") else "rad"


def format_model(robot: RobotModel, source: str) -> str:
    """Joints of a Pinocchio model (from a URDF): type, limits, effort, moved mass, and
    which joints are fictitious and what they measure, with units."""
    model = robot.model
    fictitious = {r.name: r for r in robot.fictitious}
    rows = []
    for i, name in enumerate(robot.names):
        jid = model.getJointId(name)
        unit = joint_unit(model, name)
        row = fictitious.get(name)
        role = "real" if row is None else f"fictitious: {row.joint} {row.component} ({row.frame})"
        effort = ("-" if not math.isfinite(robot.effort[i])
                  else f"{robot.effort[i]:g} {'N' if unit == 'm' else 'N m'}")
        rows.append([str(i + 1), name, joint_type(model, name),
                     f"[{_num(robot.lower[i])}, {_num(robot.upper[i])}] {unit}", effort,
                     f"{model.inertias[jid].mass:g}", role])
    head = (f"{model.name} ({source}: {robot.nv} joints, {len(robot.fictitious)} fictitious, "
            f"total mass {sum(i.mass for i in model.inertias):g} kg)")
    return head + "\n" + _grid(["#", "joint", "type", "limits", "effort", "body mass [kg]",
                                "role"], rows)
