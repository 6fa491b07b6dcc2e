"""Independent reference computations (no Pinocchio, no fictload kinematics beyond frames).

* :func:`dh_matrix_standard` / :func:`dh_matrix_modified`: the paper's eq. (3) matrix and
  Craig's modified-DH matrix, written out element by element.
* :func:`newton_euler`: inverse dynamics of a DH table by a world-frame spatial-vector
  Newton–Euler recursion, taking only the frames ``table.frames(q)`` and the table's
  inertial parameters.
* :func:`planar_gravity`: closed-form gravity torques of a planar nR arm in a vertical
  plane.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from fictload import DHTable


def dh_matrix_standard(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """The paper's eq. (3), element by element."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([
        [ct, -ca * st, sa * st, a * ct],
        [st, ca * ct, -sa * ct, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def dh_matrix_modified(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Craig's modified DH ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``, element by element."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([
        [ct, -st, 0.0, a],
        [st * ca, ct * ca, -sa, -sa * d],
        [st * sa, ct * sa, ca, ca * d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def hand_frames(table: DHTable, q: np.ndarray) -> np.ndarray:
    """Frames {0}..{n} by multiplying the hand-written matrices, (n + 1, 4, 4)."""
    mat = dh_matrix_standard if table.convention == "standard" else dh_matrix_modified
    out = [np.array(table.base, dtype=float)]
    for joint, qi in zip(table.joints, q, strict=True):
        theta = joint.theta + (qi if joint.type == "revolute" else 0.0)
        d = joint.d + (qi if joint.type == "prismatic" else 0.0)
        out.append(out[-1] @ mat(theta, d, joint.a, joint.alpha))
    return np.array(out)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0.0]])


def _crm(v: np.ndarray) -> np.ndarray:
    """Spatial motion cross product matrix of v = [w; v_O]."""
    out = np.zeros((6, 6))
    out[:3, :3] = _skew(v[:3])
    out[3:, :3] = _skew(v[3:])
    out[3:, 3:] = _skew(v[:3])
    return out


def _crf(v: np.ndarray) -> np.ndarray:
    """Spatial force cross product matrix (dual of :func:`_crm`)."""
    return -_crm(v).T


def joint_axes(table: DHTable, frames: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """World ``(direction, point)`` of every row's joint axis.

    Standard DH: row i moves about / along z of its start frame {i-1}; modified DH: about /
    along z of its end frame {i}.
    """
    out = []
    for i in range(table.dof):
        frame = frames[i] if table.convention == "standard" else frames[i + 1]
        out.append((frame[:3, 2].copy(), frame[:3, 3].copy()))
    return out


def _spatial_inertia(mass: float, c: np.ndarray, ic: np.ndarray) -> np.ndarray:
    """6x6 spatial inertia about the world origin of a body with com c, inertia ic at c."""
    cx = _skew(c)
    out = np.zeros((6, 6))
    out[:3, :3] = ic + mass * cx @ cx.T
    out[:3, 3:] = mass * cx
    out[3:, :3] = mass * cx.T
    out[3:, 3:] = mass * np.eye(3)
    return out


def _recursion(table: DHTable, q: np.ndarray, v: np.ndarray, a: np.ndarray,
               gravity: Sequence[float] | None) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Motion subspaces S_i and transmitted wrenches (world, about the origin)."""
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    g = np.asarray(table.gravity if gravity is None else gravity, dtype=float)
    frames = table.frames(q)
    big_s = []
    for joint, (direction, point) in zip(table.joints, joint_axes(table, frames),
                                         strict=True):
        if joint.type == "revolute":
            big_s.append(np.concatenate([direction, np.cross(point, direction)]))
        else:
            big_s.append(np.concatenate([np.zeros(3), direction]))
    vel = np.zeros(6)
    acc = np.concatenate([np.zeros(3), -g])
    forces = []
    for i, joint in enumerate(table.joints):
        s = big_s[i]
        acc = acc + s * a[i] + _crm(vel) @ s * v[i]
        vel = vel + s * v[i]
        rot, origin = frames[i + 1][:3, :3], frames[i + 1][:3, 3]
        inertia = _spatial_inertia(joint.mass, origin + rot @ joint.com,
                                   rot @ joint.inertia @ rot.T)
        forces.append(inertia @ acc + _crf(vel) @ inertia @ vel)
    totals = list(np.cumsum(np.array(forces)[::-1], axis=0)[::-1])
    return big_s, totals


def newton_euler(table: DHTable, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                 gravity: Sequence[float] | None = None) -> np.ndarray:
    """Joint torques/forces of the table by a world-frame spatial Newton–Euler recursion.

    Spatial vectors are Featherstone's ``[angular; linear at the world origin]``. Link i's
    body (row i's mass, com, inertia in frame {i}) moves with joints 1..i. Gravity enters as
    a base acceleration ``-g``.
    """
    big_s, totals = _recursion(table, q, v, a, gravity)
    return np.array([s @ f for s, f in zip(big_s, totals, strict=True)])


def newton_euler_wrenches(table: DHTable, q: np.ndarray, v: np.ndarray,
                          a: np.ndarray) -> list[np.ndarray]:
    """World wrench ``[moment about the world origin; force]`` that the parent side exerts
    on the child side across each joint (sum of the body wrenches of links i..n)."""
    return _recursion(table, q, v, a, None)[1]


def wrench_in_frame(wrench_world: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(force, moment about pose's origin)`` of a world spatial force, along pose's axes."""
    moment_o, force = wrench_world[:3], wrench_world[3:]
    rot, p = pose[:3, :3], pose[:3, 3]
    moment_p = moment_o - np.cross(p, force)
    return rot.T @ force, rot.T @ moment_p


def planar_gravity(angles: Sequence[float], lengths: Sequence[float],
                   masses: Sequence[float], com_along: Sequence[float],
                   g: float = 9.81) -> np.ndarray:
    """Gravity torques of a planar nR arm, joints about z, gravity ``-g`` along y.

    Link k has length ``lengths[k]`` and its centre of mass at distance ``com_along[k]``
    from joint k along the link. Closed form: tau_i = g sum_{k>=i} m_k (x_ck - x_i).
    """
    phi = np.cumsum(angles)
    joint_x = np.concatenate([[0.0], np.cumsum(np.asarray(lengths) * np.cos(phi))])
    com_x = joint_x[:-1] + np.asarray(com_along) * np.cos(phi)
    n = len(angles)
    return np.array([g * sum(masses[k] * (com_x[k] - joint_x[i]) for k in range(i, n))
                     for i in range(n)])
