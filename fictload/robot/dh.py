"""Denavit–Hartenberg tables: the data model and its kinematics.

A :class:`DHTable` is an immutable description of a serial chain: one :class:`DHJoint`
row per single-DOF joint, in one convention (see ``docs/conventions.md``):

* ``standard`` (the paper's eq. 3): row i is ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``, moving
  frame {i-1} to frame {i}; joint i moves about / along z_{i-1}.
* ``modified`` (Craig): row i is ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``; joint i moves about /
  along z_i.

The joint variable adds to its parameter: revolute ``theta = theta_row + q``, prismatic
``d = d_row + q``. Inertial parameters of row i belong to link i and are expressed in DH
frame {i} (mass [kg], centre of mass [m], inertia about the centre of mass [kg m^2]).

The YAML/JSON file format (reading, validation, writing) is in :mod:`fictload.robot.dh_io`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..exceptions import did_you_mean

Convention = Literal["standard", "modified"]
JointType = Literal["revolute", "prismatic"]
Side = Literal["parent", "child"]

CONVENTIONS: tuple[str, ...] = ("standard", "modified")
JOINT_TYPES: tuple[str, ...] = ("revolute", "prismatic")
COMPONENTS: tuple[str, ...] = ("fx", "fy", "fz", "mx", "my", "mz")
SIDES: tuple[str, ...] = ("parent", "child")
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
DEFAULT_COULOMB_VELOCITY = 0.01  # [rad/s or m/s] smoothing velocity of tanh friction


# --------------------------------------------------------------------------------------
# Elementary transforms
# --------------------------------------------------------------------------------------


def rot_x(angle: float) -> np.ndarray:
    """Homogeneous rotation about x by ``angle`` [rad], shape (4, 4)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(angle: float) -> np.ndarray:
    """Homogeneous rotation about z by ``angle`` [rad], shape (4, 4)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    """Homogeneous translation [m], shape (4, 4)."""
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """Rotation matrix of URDF roll-pitch-yaw angles: ``Rz(yaw) Ry(pitch) Rx(roll)``, (3, 3)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def row_transform(convention: str, theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Transform of one DH row from frame {i-1} to frame {i}, shape (4, 4).

    Args:
        convention: ``"standard"`` or ``"modified"``.
        theta: Joint angle [rad] (row value plus the variable for a revolute joint).
        d: Joint offset [m] (row value plus the variable for a prismatic joint).
        a: Link length [m].
        alpha: Link twist [rad].
    """
    if convention == "standard":
        return rot_z(theta) @ trans(z=d) @ trans(x=a) @ rot_x(alpha)
    return rot_x(alpha) @ trans(x=a) @ rot_z(theta) @ trans(z=d)


def joint_motion(joint_type: str, q: float) -> np.ndarray:
    """Motion of a DH joint about / along its local z axis, shape (4, 4)."""
    return rot_z(q) if joint_type == "revolute" else trans(z=q)


# --------------------------------------------------------------------------------------
# Data model
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Constraint:
    """What a fictitious row measures.

    Attributes:
        joint: Name of the real joint whose constraint load this row carries.
        component: One of ``fx fy fz mx my mz`` in the joint's reporting frame.
        frame: ``"child"`` (reporting frame moves with the real joint) or ``"parent"``.
    """

    joint: str
    component: str
    frame: str


@dataclass(frozen=True, eq=False)
class DHJoint:
    """One DH row: a single-DOF joint and the link it moves.

    Attributes:
        name: Unique row name (also the URDF joint name).
        type: ``"revolute"`` or ``"prismatic"``.
        theta: Joint angle offset [rad].
        d: Joint offset [m].
        a: Link length [m].
        alpha: Link twist [rad].
        lower: Lower joint limit [rad or m].
        upper: Upper joint limit [rad or m].
        effort: Actuator limit |tau| [N m or N], or ``None`` for no limit.
        velocity: Velocity limit [rad/s or m/s], or ``None``.
        mass: Link mass [kg].
        com: Centre of mass in DH frame {i} [m], shape (3,).
        inertia: Inertia about the centre of mass along frame {i}'s axes [kg m^2], (3, 3).
        damping: Viscous damping [N m s/rad or N s/m].
        stiffness: Joint stiffness [N m/rad or N/m] about ``rest``.
        rest: Rest position of the stiffness [rad or m].
        coulomb: Coulomb friction level [N m or N], smoothed as ``coulomb * tanh(q'/v_s)``.
        coulomb_velocity: Smoothing velocity v_s of the Coulomb friction [rad/s or m/s].
        fictitious: True on rows inserted by a fictitious-joint extension.
        constraint: For fictitious rows, what they measure.
        original: For real rows changed by an extension, their original
            ``(theta, d, a, alpha)``; this fixes the joint's reporting frame.
        source: Free-text citation of where the row's numbers come from.
    """

    name: str
    type: str = "revolute"
    theta: float = 0.0
    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    lower: float = -math.pi
    upper: float = math.pi
    effort: float | None = None
    velocity: float | None = None
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    damping: float = 0.0
    stiffness: float = 0.0
    rest: float = 0.0
    coulomb: float = 0.0
    coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY
    fictitious: bool = False
    constraint: Constraint | None = None
    original: tuple[float, float, float, float] | None = None
    source: str | None = None

    @property
    def params(self) -> tuple[float, float, float, float]:
        """The row's ``(theta, d, a, alpha)``."""
        return (self.theta, self.d, self.a, self.alpha)

    @property
    def dh_original(self) -> tuple[float, float, float, float]:
        """``(theta, d, a, alpha)`` of the row before any extension."""
        return self.original if self.original is not None else self.params

    def transform(self, convention: str, q: float = 0.0) -> np.ndarray:
        """Row transform {i-1} -> {i} at joint value ``q``, shape (4, 4)."""
        theta, d = self.theta, self.d
        if self.type == "revolute":
            theta += q
        else:
            d += q
        return row_transform(convention, theta, d, self.a, self.alpha)

    @property
    def actuated_component(self) -> str:
        """The load component the joint itself carries: ``mz`` (revolute) or ``fz``."""
        return "mz" if self.type == "revolute" else "fz"


@dataclass(frozen=True, eq=False)
class DHTable:
    """A serial chain in DH notation.

    Attributes:
        name: Model name (also the URDF robot name).
        convention: ``"standard"`` or ``"modified"``.
        joints: The rows, base to tip.
        gravity: Gravity vector in the world frame [m/s^2], shape (3,).
        base: World -> frame {0}, shape (4, 4).
        tool: Frame {n} -> tool, shape (4, 4).
        description: Free text.
        source: Citation of where the table comes from.
        path: File the table was loaded from, if any.
    """

    name: str
    convention: str
    joints: tuple[DHJoint, ...]
    gravity: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_GRAVITY))
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    description: str | None = None
    source: str | None = None
    path: Path | None = None

    @property
    def dof(self) -> int:
        """Number of rows (real and fictitious)."""
        return len(self.joints)

    @property
    def names(self) -> list[str]:
        """Row names in chain order."""
        return [j.name for j in self.joints]

    @property
    def real_joints(self) -> list[DHJoint]:
        """Rows that are not fictitious."""
        return [j for j in self.joints if not j.fictitious]

    @property
    def fictitious_joints(self) -> list[DHJoint]:
        """Rows inserted by an extension."""
        return [j for j in self.joints if j.fictitious]

    def index(self, name: str) -> int:
        """Row index of joint ``name``; raises :class:`KeyError` with a suggestion."""
        for i, joint in enumerate(self.joints):
            if joint.name == name:
                return i
        raise KeyError(f"no joint '{name}' in table '{self.name}'{did_you_mean(name, self.names)}")

    def body_rows(self) -> list[int]:
        """For each row, the row that carries the body of the link it belongs to.

        A real joint and the fictitious rows that measure it form a *group*; the group's
        last row ends at the real link's DH frame and carries its inertia.
        """
        owner = self.group_owner()
        last: dict[str, int] = {}
        for i, name in enumerate(owner):
            last[name] = i
        return [last[name] for name in owner]

    def group_owner(self) -> list[str]:
        """For each row, the name of the real joint whose group it belongs to."""
        return [j.constraint.joint if j.constraint is not None else j.name for j in self.joints]

    def link_name(self, row: int) -> str:
        """URDF link at the end of ``row``: ``<real>_link`` if it ends its group."""
        owner = self.group_owner()[row]
        ends_group = self.body_rows()[row] == row
        return f"{owner}_link" if ends_group else f"{self.joints[row].name}_helper"

    def frames(self, q: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
        """World poses of DH frames {0} .. {n}, shape (n + 1, 4, 4), at joint values q (n,).

        Frame {0} is ``base``; the tool frame is ``frames(q)[-1] @ tool``.
        """
        q = np.zeros(self.dof) if q is None else np.asarray(q, dtype=float)
        if q.shape != (self.dof,):
            raise ValueError(f"q must have shape ({self.dof},), got {q.shape}")
        out = np.empty((self.dof + 1, 4, 4))
        out[0] = self.base
        for i, joint in enumerate(self.joints):
            out[i + 1] = out[i] @ joint.transform(self.convention, float(q[i]))
        return out

    def tool_pose(self, q: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
        """World pose of the tool frame, shape (4, 4)."""
        return self.frames(q)[-1] @ self.tool

    def without_fictitious(self) -> DHTable:
        """The table before its extension: fictitious rows dropped, real rows back at
        their original parameters with their link's body (which the extension moved to
        the last row of the group, ending at the same DH frame)."""
        if not self.fictitious_joints:
            return self
        body = self.body_rows()
        rows = []
        for i, joint in enumerate(self.joints):
            if joint.fictitious:
                continue
            carrier = self.joints[body[i]]
            theta, d, a, alpha = joint.dh_original
            rows.append(replace(joint, theta=theta, d=d, a=a, alpha=alpha, original=None,
                                mass=carrier.mass, com=carrier.com, inertia=carrier.inertia))
        return self.with_joints(rows)

    def with_joints(self, joints: Sequence[DHJoint], **changes: Any) -> DHTable:
        """Copy of the table with other rows (and optionally other fields)."""
        return replace(self, joints=tuple(joints), **changes)
