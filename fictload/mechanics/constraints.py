"""Joint constraint loads: the fictitious joints' generalised forces (the paper's eq. 25).

On an extended model, the generalised force of each fictitious joint *is* one component
of the constraint load (= -lambda). This module reports, per real joint:

* the requested components, read from the fictitious joints' torques (the method);
* the full 6-D wrench in the joint's reporting frame J and in world axes, read from the
  wrench transmitted through the joint's group (Pinocchio's ``data.f``), which on the
  original model is also the independent oracle of :mod:`fictload.mechanics.verify`;
* the split by source — gravity, external loads, inertia/velocity — which RNEA's
  linearity makes exact (compare the paper's Table 4).

Wrenches are ``[fx, fy, fz, mx, my, mz]`` [N, N m]: the load the parent side exerts on the
child side, moments about J's origin. "World" wrenches have world-axis components, still
about J's origin.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..robot.model import ConstraintSite, RobotModel
from .dynamics import InverseDynamics
from .loads import ExternalLoad

COMPONENT_INDEX = {"fx": 0, "fy": 1, "fz": 2, "mx": 3, "my": 4, "mz": 5}
SOURCES = ("gravity", "external", "inertial")


@dataclass(frozen=True, eq=False)
class JointLoads:
    """Constraint loads of one real joint over N samples.

    Attributes:
        joint: Real joint name.
        frame: ``"child"`` or ``"parent"`` reporting frame.
        components: Names of the fictitious components, shape (k,).
        values: Fictitious-joint generalised forces [N or N m], shape (N, k); empty (N, 0)
            on a model without fictitious joints at this joint.
        wrench: Full transmitted wrench in J, shape (N, 6).
        wrench_world: Same wrench with world-axis components (moment about J's origin),
            shape (N, 6).
        by_source: Wrench in J due to ``gravity``, ``external`` loads and ``inertial``
            (inertia and velocity) effects, each (N, 6), summing to ``wrench``.
        frames: World poses of J, shape (N, 4, 4).
    """

    joint: str
    frame: str
    components: tuple[str, ...]
    values: np.ndarray
    wrench: np.ndarray
    wrench_world: np.ndarray
    by_source: dict[str, np.ndarray]
    frames: np.ndarray

    def component(self, name: str) -> np.ndarray:
        """One component of the full wrench, shape (N,)."""
        return self.wrench[:, COMPONENT_INDEX[name]]


def _reporting_poses(robot: RobotModel, data: pin.Data, site: ConstraintSite,
                     q: np.ndarray) -> pin.SE3:
    model = robot.model
    pin.framesForwardKinematics(model, data, q)
    pose = data.oMf[model.getFrameId(site.parent_frame)] * site.offset
    if site.frame == "child":
        value = float(q[site.index])
        motion = (pin.SE3(pin.utils.rotate("z", value), np.zeros(3))
                  if site.joint_type == "revolute"
                  else pin.SE3(np.eye(3), np.array([0.0, 0.0, value])))
        pose = pose * motion
    return pose


def _group_joint_id(robot: RobotModel, site: ConstraintSite) -> int:
    """Pinocchio joint id of the first joint of the site's group (the cut)."""
    first = min([site.index, *(r.row for r in site.rows)])
    return robot.model.getJointId(robot.names[first])


class ConstraintLoadSolver:
    """Constraint loads of a model under fixed external loads, for batches of samples.

    Args:
        robot: Model (extended or not).
        loads: External loads acting on the manipulator.
    """

    def __init__(self, robot: RobotModel, loads: Iterable[ExternalLoad] = ()) -> None:
        self.robot = robot
        self.loads = tuple(loads)
        self.dynamics = InverseDynamics(robot.model, self.loads)
        zero_g = pin.Model(robot.model)
        zero_g.gravity = pin.Motion.Zero()
        # RNEA is linear in gravity, loads and (inertia, velocity) terms: one instance each.
        self._parts = {
            "gravity": InverseDynamics(robot.model, ()),
            "external": InverseDynamics(zero_g, self.loads),
            "inertial": InverseDynamics(zero_g, ()),
        }
        self._data = robot.model.createData()

    def solve(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
              joints: Iterable[str] | None = None, frame: str | None = None
              ) -> dict[str, JointLoads]:
        """Constraint loads at every sample.

        Args:
            q: Configurations, shape (N, nv), fictitious entries zero.
            v: Velocities, shape (N, nv).
            a: Accelerations, shape (N, nv).
            joints: Real joints to report; default: those with fictitious joints.
            frame: Reporting frame for joints without fictitious rows (default child).

        Returns:
            Per joint name, its :class:`JointLoads`.
        """
        q, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
        robot = self.robot
        names = list(robot.sites) if joints is None else list(joints)
        zeros = np.zeros_like(v)
        tau = self.dynamics.torques(q, v, a)
        wrenches = self.dynamics.joint_wrenches(q, v, a)
        parts = {
            "gravity": self._parts["gravity"].joint_wrenches(q, zeros, zeros),
            "external": self._parts["external"].joint_wrenches(q, zeros, zeros),
            "inertial": self._parts["inertial"].joint_wrenches(q, v, a),
        }
        out: dict[str, JointLoads] = {}
        for name in names:
            own = robot.sites[name].frame if name in robot.sites else "child"
            site = robot.site(name, frame or own)
            jid = _group_joint_id(robot, site)
            n = q.shape[0]
            frames = np.empty((n, 4, 4))
            to_j = np.empty((n, 6, 6))
            for k in range(n):
                pose_j = _reporting_poses(robot, self._data, site, q[k])
                frames[k] = pose_j.homogeneous
                # data.oMi is up to date after framesForwardKinematics in _reporting_poses.
                to_j[k] = (pose_j.inverse() * self._data.oMi[jid]).toDualActionMatrix()
            in_j = np.einsum("nij,nj->ni", to_j, wrenches[:, jid - 1])
            rot = frames[:, :3, :3]
            world = np.concatenate([np.einsum("nij,nj->ni", rot, in_j[:, :3]),
                                    np.einsum("nij,nj->ni", rot, in_j[:, 3:])], axis=1)
            rows = [r.row for r in site.rows]
            out[name] = JointLoads(
                joint=name, frame=site.frame, components=site.components,
                values=tau[:, rows] if rows else np.zeros((n, 0)),
                wrench=in_j, wrench_world=world,
                by_source={s: np.einsum("nij,nj->ni", to_j, parts[s][:, jid - 1])
                           for s in SOURCES},
                frames=frames)
        return out
