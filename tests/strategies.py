"""Hypothesis strategies for DH tables, poses, joint values and fictitious requests.

Values are drawn so that written files read back bit for bit: DH parameters are exact
special values (0, multiples of pi/2) or have magnitude >= 1e-3, and inertia entries below
1e-14 are zeroed, so the writer's dust-cleaning (|x| < 1e-15 -> 0) changes nothing but
rotation dust in base/tool poses.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from fictload import FictitiousRequest
from fictload.robot.dh import COMPONENTS, DHJoint, DHTable, rpy_matrix

PROPERTY = settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
"""Settings shared by every property test (fast: ~30 examples, no deadline)."""

SPECIAL_ANGLES = (0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi)


def _away_from_zero(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False).filter(
        lambda x: x == 0.0 or abs(x) >= 1e-3)


angles = st.one_of(st.sampled_from(SPECIAL_ANGLES), _away_from_zero(-math.pi, math.pi))
"""DH angles: exact multiples of pi/2 half of the time (parallel / perpendicular axes)."""

lengths = st.one_of(st.just(0.0), st.sampled_from((0.5, -0.3, 1.0)), _away_from_zero(-1.0, 1.0))
"""DH lengths [m]: zero often (intersecting axes), otherwise |x| >= 1e-3."""


@st.composite
def rotations(draw) -> np.ndarray:
    """Rotation matrices (3, 3): gimbal-lock rpy, axis-aligned, or uniformly random."""
    kind = draw(st.sampled_from(("rpy", "quat")))
    if kind == "rpy":
        rpy = [draw(angles) for _ in range(3)]
        return rpy_matrix(rpy)
    quat = np.array([draw(st.floats(-1, 1, allow_nan=False)) for _ in range(4)])
    if np.linalg.norm(quat) < 1e-3:
        return np.eye(3)
    w, x, y, z = quat / np.linalg.norm(quat)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@st.composite
def poses(draw) -> np.ndarray:
    """Homogeneous transforms (4, 4), identity a quarter of the time."""
    if draw(st.integers(0, 3)) == 0:
        return np.eye(4)
    out = np.eye(4)
    out[:3, :3] = draw(rotations())
    out[:3, 3] = [draw(lengths) for _ in range(3)]
    return out


@st.composite
def inertias(draw) -> tuple[float, np.ndarray, np.ndarray]:
    """``(mass, com, inertia)`` of a physically valid rigid body (or a massless link).

    The principal moments are ``(y + z, x + z, x + y)`` for second moments x, y, z >= 0,
    which satisfies the triangle inequality by construction (thin rods and plates too).
    """
    if draw(st.integers(0, 5)) == 0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    mass = draw(st.floats(0.1, 10.0))
    com = np.array([draw(lengths) for _ in range(3)]) * 0.5
    second = [draw(st.one_of(st.just(0.0), st.floats(1e-3, 1.0))) for _ in range(3)]
    x, y, z = second
    principal = np.array([y + z, x + z, x + y])
    rot = draw(rotations())
    inertia = rot @ np.diag(principal) @ rot.T
    inertia = 0.5 * (inertia + inertia.T)
    inertia[np.abs(inertia) < 1e-14] = 0.0
    return mass, com, inertia


@st.composite
def dh_joints(draw, name: str) -> DHJoint:
    """One random DH row (revolute or prismatic) with valid limits and inertia."""
    jtype = draw(st.sampled_from(("revolute", "prismatic")))
    mass, com, inertia = draw(inertias())
    if jtype == "revolute":
        lower, upper = -draw(st.floats(0.1, math.pi)), draw(st.floats(0.1, math.pi))
    else:
        lower, upper = -draw(st.floats(0.1, 1.0)), draw(st.floats(0.1, 1.0))
    effort = draw(st.one_of(st.none(), st.floats(1.0, 1000.0)))
    return DHJoint(
        name=name, type=jtype, theta=draw(angles), d=draw(lengths), a=draw(lengths),
        alpha=draw(angles), lower=lower, upper=upper, effort=effort, mass=mass, com=com,
        inertia=inertia)


@st.composite
def dh_tables(draw, min_rows: int = 1, max_rows: int = 6,
              convention: str | None = None) -> DHTable:
    """Random valid DH tables, both conventions, with random base, tool and gravity."""
    conv = convention or draw(st.sampled_from(("standard", "modified")))
    n = draw(st.integers(min_rows, max_rows))
    joints = tuple(draw(dh_joints(f"j{i + 1}")) for i in range(n))
    gravity = draw(st.sampled_from(((0.0, 0.0, -9.81), (0.0, -9.81, 0.0), (1.5, -2.0, 3.0))))
    return DHTable(name="random", convention=conv, joints=joints,
                   gravity=np.array(gravity), base=draw(poses()), tool=draw(poses()))


def joint_values(table: DHTable) -> st.SearchStrategy[np.ndarray]:
    """Joint values q for every row: real rows within [-pi, pi] / [-1, 1], fictitious 0."""
    parts = []
    for joint in table.joints:
        if joint.fictitious:
            parts.append(st.just(0.0))
        elif joint.type == "revolute":
            parts.append(st.one_of(st.sampled_from(SPECIAL_ANGLES),
                                   st.floats(-math.pi, math.pi)))
        else:
            parts.append(st.floats(-1.0, 1.0))
    return st.tuples(*parts).map(lambda xs: np.array(xs, dtype=float))


def free_components(joint: DHJoint) -> list[str]:
    """The five components a joint does not actuate."""
    actuated = "mz" if joint.type == "revolute" else "fz"
    return [c for c in COMPONENTS if c != actuated]


@st.composite
def requests_for(draw, table: DHTable, max_joints: int = 3) -> list[FictitiousRequest]:
    """Random requests: 1..max_joints distinct real joints, a non-empty subset (random
    order) of the non-actuated components of each, and a side. May be unrealisable."""
    names = [j.name for j in table.joints if not j.fictitious]
    chosen = draw(st.lists(st.sampled_from(names), min_size=1,
                           max_size=min(max_joints, len(names)), unique=True))
    out = []
    for name in chosen:
        joint = table.joints[table.index(name)]
        comps = draw(st.permutations(free_components(joint)))
        k = draw(st.integers(1, 5))
        side = draw(st.sampled_from(("child", "parent")))
        out.append(FictitiousRequest(name, tuple(comps[:k]), side))
    return out
