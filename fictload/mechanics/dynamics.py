"""Inverse dynamics with external loads and joint terms, and its exact derivatives.

The torques follow the paper's eq. 7 with the sign convention of ``docs/conventions.md`` (external
loads act ON the manipulator)::

    tau = M(q) qdd + V(q, qd) + G(q) - sum_k J_k(q)^T [F_k; M_k] + T(q, qd)

The rigid-body part (everything but ``T``) comes from Pinocchio's RNEA, with the external
loads passed as ``fext``: one spatial force per joint, at the joint origin, with joint-frame
components (linear first), acting on the body of that joint. Pinocchio subtracts ``fext``,
which gives exactly the ``- J^T [F; M]`` term above.

All public methods work on batches of samples: ``q`` has shape (N, nq), ``v`` and ``a``
shape (N, nv). The loop over samples runs in Python, but each iteration only calls
Pinocchio's C++ and copies into preallocated NumPy outputs; everything that can be done for
all samples at once (rotating world-fixed loads, their derivative correction, the joint
terms) is vectorised.

The model's gravity (``model.gravity``) is read at every call: set it before calling, and
do not change the model's structure after binding it to :class:`InverseDynamics`.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from fictload.mechanics.loads import ExternalLoad, ResolvedLoad, resolve_loads
from fictload.robot.joint_terms import JointTerms

__all__ = [
    "InverseDynamics",
    "RNEADerivatives",
    "TorqueSplit",
]


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


class RNEADerivatives(NamedTuple):
    """Torques and their exact partial derivatives for a batch of N samples.

    Attributes:
        tau: Joint torques [N m], shape (N, nv).
        dtau_dq: d tau / d q, shape (N, nv, nv); ``dtau_dq[n, i, j] = d tau_i / d q_j``.
            Derivatives in ``q`` are along Pinocchio's tangent space (equal to the plain
            partial derivatives for revolute and prismatic joints).
        dtau_dv: d tau / d qd, shape (N, nv, nv).
        dtau_da: d tau / d qdd = M(q), symmetric, shape (N, nv, nv).
    """

    tau: np.ndarray
    dtau_dq: np.ndarray
    dtau_dv: np.ndarray
    dtau_da: np.ndarray


class TorqueSplit(NamedTuple):
    """The four terms of eq. 7, each of shape (N, nv) [N m].

    ``gravity + external + inertial + joint`` equals :meth:`InverseDynamics.torques` up to
    round-off (``inertial`` is obtained by a subtraction, so its absolute error is of the
    order of 1e-16 times ``|G|``).

    Attributes:
        gravity: ``G(q)`` = RNEA(q, 0, 0) with the model's gravity
            (``pinocchio.computeGeneralizedGravity``).
        external: ``- sum_k J_k^T [F_k; M_k]``, built from the joint Jacobians and the
            loads' joint-frame wrenches (no subtraction, so no cancellation).
        inertial: ``M(q) qdd + V(q, qd)`` = RNEA(q, qd, qdd) - G(q).
        joint: ``T(q, qd)`` of :class:`JointTerms`.
    """

    gravity: np.ndarray
    external: np.ndarray
    inertial: np.ndarray
    joint: np.ndarray


# --------------------------------------------------------------------------------------------
# Small vectorised helpers
# --------------------------------------------------------------------------------------------


def _skew(x: np.ndarray) -> np.ndarray:
    """Cross-product matrices: ``_skew(x) @ y == cross(x, y)``; (..., 3) -> (..., 3, 3)."""
    skew = np.zeros((*x.shape, 3))
    skew[..., 0, 1], skew[..., 0, 2] = -x[..., 2], x[..., 1]
    skew[..., 1, 0], skew[..., 1, 2] = x[..., 2], -x[..., 0]
    skew[..., 2, 0], skew[..., 2, 1] = -x[..., 1], x[..., 0]
    return skew


def _local_joint_jacobian(model: pin.Model, data: pin.Data, joint: int) -> np.ndarray:
    """Joint Jacobian in the joint's LOCAL frame from ``data.J``, shape (6, nv).

    ``data.J`` must be up to date (``computeJointJacobians`` or ``computeRNEADerivatives``).
    The reshape matters for nv == 1, where eigenpy returns a flat (6,) array.
    """
    jacobian = pin.getJointJacobian(model, data, int(joint), pin.ReferenceFrame.LOCAL)
    return jacobian.reshape(6, model.nv)


def _symmetrise_from_upper(matrices: np.ndarray) -> np.ndarray:
    """Rebuild symmetric matrices from their upper triangles, in place; shape (N, n, n).

    Pinocchio only guarantees the upper triangle of ``data.M``.
    """
    lower = _strict_lower(matrices.shape[-1])
    matrices[:, lower[0], lower[1]] = matrices[:, lower[1], lower[0]]
    return matrices


@functools.cache
def _strict_lower(n: int) -> tuple[np.ndarray, np.ndarray]:
    # np.tril_indices builds index grids every call (a fifth of a 3-joint RNEA batch).
    return np.tril_indices(n, -1)


# --------------------------------------------------------------------------------------------
# Inverse dynamics
# --------------------------------------------------------------------------------------------


class InverseDynamics:
    """Batched inverse dynamics of one Pinocchio model with fixed loads and joint terms.

    Args:
        model: The Pinocchio model. Its ``gravity`` is read at every call.
        loads: External loads acting ON the manipulator (see :mod:`fictload.mechanics.loads`).
        joint_terms: Passive joint torques ``T``; ``None`` means ``T = 0``.

    Raises:
        ValueError: If a load does not fit the model, if ``joint_terms.nv != model.nv``, or if
            springs are requested on a model whose configuration is not a plain vector
            (nq != nv).

    Example::

        dyn = InverseDynamics(model, [ExternalLoad("tool0", force=(0, 0, -20))])
        tau = dyn.torques(q, v, a)                   # (N, nv)
        tau, dq, dv, da = dyn.derivatives(q, v, a)   # (N, nv), (N, nv, nv) x 3
    """

    def __init__(
        self,
        model: pin.Model,
        loads: Iterable[ExternalLoad] = (),
        joint_terms: JointTerms | None = None,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.loads: tuple[ResolvedLoad, ...] = resolve_loads(model, loads)
        self.joint_terms = JointTerms(model.nv) if joint_terms is None else joint_terms
        if self.joint_terms.nv != model.nv:
            raise ValueError(
                f"joint_terms.nv = {self.joint_terms.nv} does not match model.nv = {model.nv}"
            )
        if self.joint_terms.has_stiffness and model.nq != model.nv:
            raise ValueError(
                "JointTerms.stiffness needs a model with nq == nv (revolute/prismatic joints "
                f"only); this model has nq = {model.nq}, nv = {model.nv}"
            )
        self._prepare_loads()
        self._bind_data_views()

    def _prepare_loads(self) -> None:
        """Turn the resolved loads into arrays and a reusable ``fext``, once."""
        # Loaded joints, in increasing order, and the constant (local-load) part of their fext.
        self._loaded_joints = sorted({load.joint_id for load in self.loads})
        slot_of_joint = {joint: slot for slot, joint in enumerate(self._loaded_joints)}
        self._constant_wrench = np.zeros((len(self._loaded_joints), 6))
        for load in self.loads:
            if not load.world_fixed:
                self._constant_wrench[slot_of_joint[load.joint_id]] += load.local_wrench()

        # World-fixed loads as arrays, so that all samples are rotated in one vectorised step.
        world = [load for load in self.loads if load.world_fixed]
        self._world_joints = sorted({load.joint_id for load in world})
        # Slot of each world-loaded joint among the loaded joints.
        self._world_slots = np.array([slot_of_joint[j] for j in self._world_joints], dtype=int)
        # Row of each world load's joint among the world-loaded joints.
        self._world_rows = np.array(
            [self._world_joints.index(load.joint_id) for load in world], dtype=int
        )
        # _world_sum[i, l] = 1 if world load l acts on world-loaded joint i: summing the loads
        # per joint becomes a matrix product.
        self._world_sum = np.zeros((len(self._world_joints), len(world)))
        self._world_sum[self._world_rows, np.arange(len(world))] = 1.0
        self._world_point = np.array([load.point_in_joint for load in world]).reshape(-1, 3)
        self._world_point_skew = _skew(self._world_point)
        self._world_force = np.array([load.force_local for load in world]).reshape(-1, 3)
        self._world_moment = np.array([load.moment_local for load in world]).reshape(-1, 3)

        # One fext entry per joint (entry 0, the universe, stays zero). Entries of joints with
        # only local loads are constant and written once; the world-loaded ones are rewritten
        # per sample through references into the vector, so no Force object is created.
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        for slot, joint in enumerate(self._loaded_joints):
            self._fext[joint].vector = self._constant_wrench[slot]
        self._world_fext = [self._fext[joint] for joint in self._world_joints]

    def _bind_data_views(self) -> None:
        """NumPy views on the Data members read in the hot loops.

        Data's Eigen members keep their storage for the life of Data (their sizes are fixed
        by the model), so views taken once stay valid; this saves one wrapper object per
        member and sample.
        """
        data = self.data
        self._tau_view = data.tau
        self._dtau_dq_view = data.dtau_dq
        self._dtau_dv_view = data.dtau_dv
        self._mass_view = data.M
        self._rotation_views = [data.oMi[joint].rotation for joint in self._world_joints]
        self._force_views = [data.f[joint].vector for joint in range(1, self.model.njoints)]

    # ----------------------------------------------------------------------------------------
    # Public API
    # ----------------------------------------------------------------------------------------

    def torques(self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike) -> np.ndarray:
        """Actuator torques of eq. 7 for a batch.

        Args:
            q: Configurations, shape (N, nq) [rad or m].
            v: Velocities, shape (N, nv) [rad/s or m/s].
            a: Accelerations, shape (N, nv) [rad/s^2 or m/s^2].

        Returns:
            ``tau`` [N m or N], shape (N, nv).
        """
        q, v, a = self._check_batch(q, v, a)
        model, data, fext = self.model, self.data, self._fext
        world_wrenches = self._world_wrenches(self._world_rotations(q))
        tau = np.empty((q.shape[0], model.nv))
        for n in range(q.shape[0]):
            for slot, reference in enumerate(self._world_fext):
                reference.vector = world_wrenches[n, slot]
            pin.rnea(model, data, q[n], v[n], a[n], fext)
            tau[n] = self._tau_view
        return self._add_joint_torque(tau, q, v)

    def split(self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike) -> TorqueSplit:
        """The four terms of eq. 7 separately (see :class:`TorqueSplit`).

        Args:
            q: Configurations, shape (N, nq).
            v: Velocities, shape (N, nv).
            a: Accelerations, shape (N, nv).

        Returns:
            :class:`TorqueSplit` of four (N, nv) arrays summing to :meth:`torques`.
        """
        q, v, a = self._check_batch(q, v, a)
        model, data = self.model, self.data
        count = q.shape[0]
        gravity = np.empty((count, model.nv))
        inertial = np.empty((count, model.nv))
        jacobians = np.empty((count, len(self._loaded_joints), 6, model.nv))
        for n in range(count):
            gravity[n] = pin.computeGeneralizedGravity(model, data, q[n])
            inertial[n] = pin.rnea(model, data, q[n], v[n], a[n])
            if self._loaded_joints:
                pin.computeJointJacobians(model, data, q[n])
                for slot, joint in enumerate(self._loaded_joints):
                    jacobians[n, slot] = _local_joint_jacobian(model, data, joint)
        inertial -= gravity
        # fext acts on the body: its generalized force is -J^T fext (J in the joint frame).
        wrenches = self._loaded_wrenches(q)
        external = -np.einsum("nscv,nsc->nv", jacobians, wrenches)
        joint = self.joint_terms.torque(q, v)
        return TorqueSplit(gravity=gravity, external=external, inertial=inertial, joint=joint)

    def derivatives(self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike) -> RNEADerivatives:
        """Torques and their exact partial derivatives for a batch.

        ``pinocchio.computeRNEADerivatives`` differentiates with ``fext`` held fixed in the
        joint frames, which is exact for loads with ``expressed_in="local"``. A world-fixed
        load has joint-frame components that rotate with q, and this method adds the missing
        term (derivation in :meth:`_world_load_correction`).

        Args:
            q: Configurations, shape (N, nq).
            v: Velocities, shape (N, nv).
            a: Accelerations, shape (N, nv).

        Returns:
            :class:`RNEADerivatives` ``(tau, dtau_dq, dtau_dv, dtau_da)``, shapes (N, nv) and
            (N, nv, nv) three times.
        """
        q, v, a = self._check_batch(q, v, a)
        model, data, fext = self.model, self.data, self._fext
        count, nv = q.shape[0], model.nv
        rotations = self._world_rotations(q)
        world_wrenches = self._world_wrenches(rotations)
        tau = np.empty((count, nv))
        dtau_dq = np.empty((count, nv, nv))
        dtau_dv = np.empty((count, nv, nv))
        dtau_da = np.empty((count, nv, nv))
        world_jacobians = np.empty((count, len(self._world_joints), 6, nv))
        for n in range(count):
            for slot, reference in enumerate(self._world_fext):
                reference.vector = world_wrenches[n, slot]
            pin.computeRNEADerivatives(model, data, q[n], v[n], a[n], fext)
            tau[n] = self._tau_view
            dtau_dq[n] = self._dtau_dq_view
            dtau_dv[n] = self._dtau_dv_view
            dtau_da[n] = self._mass_view
            # computeRNEADerivatives has filled data.J for this q: the joint Jacobians of the
            # world-loaded joints are a cheap read-out.
            for slot, joint in enumerate(self._world_joints):
                world_jacobians[n, slot] = _local_joint_jacobian(model, data, joint)
        _symmetrise_from_upper(dtau_da)
        if self._world_joints:
            dtau_dq += self._world_load_correction(rotations, world_jacobians)
        if not self.joint_terms.is_zero:
            self._add_joint_torque(tau, q, v)
            stiffness, damping = self.joint_terms.derivative_diagonals(v)
            diagonal = np.arange(nv)
            dtau_dq[:, diagonal, diagonal] += stiffness
            dtau_dv[:, diagonal, diagonal] += damping
        return RNEADerivatives(tau=tau, dtau_dq=dtau_dq, dtau_dv=dtau_dv, dtau_da=dtau_da)

    def joint_wrenches(self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike) -> np.ndarray:
        """Spatial force transmitted through every joint: Pinocchio's ``data.f`` after RNEA.

        Sign (verified on a hanging pendulum, see ``tests/test_dynamics.py``): row ``i - 1``
        is the wrench that the PARENT side exerts ON the child side of joint ``i``, i.e. on the
        whole subtree supported by joint ``i`` (what a force-torque sensor in the joint
        reads). Components are in joint ``i``'s local frame, moment about the joint origin,
        ``[fx, fy, fz, mx, my, mz]`` (linear first). For a single revolute joint holding a
        mass ``m`` at rest with gravity ``-g z``, the row reads ``fz = +m g``: the parent
        pushes up. For the last joint at rest it equals the weight plus the external loads on
        the last body, both with reversed sign (the parent balances them).

        The joint-axis component equals the rigid-body part of the torque (``tau - T``):
        the actuator and the passive joint term ``T`` together.

        Args:
            q: Configurations, shape (N, nq).
            v: Velocities, shape (N, nv).
            a: Accelerations, shape (N, nv).

        Returns:
            Wrenches [N, N m], shape (N, njoints - 1, 6); joint 0 (the universe) is left out.
        """
        q, v, a = self._check_batch(q, v, a)
        model, data, fext = self.model, self.data, self._fext
        world_wrenches = self._world_wrenches(self._world_rotations(q))
        out = np.empty((q.shape[0], model.njoints - 1, 6))
        for n in range(q.shape[0]):
            for slot, reference in enumerate(self._world_fext):
                reference.vector = world_wrenches[n, slot]
            pin.rnea(model, data, q[n], v[n], a[n], fext)
            for row, force in enumerate(self._force_views):
                out[n, row] = force
        return out

    # ----------------------------------------------------------------------------------------
    # Internals
    # ----------------------------------------------------------------------------------------

    def _check_batch(
        self, q: npt.ArrayLike, v: npt.ArrayLike, a: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return float64, C-contiguous copies-if-needed of the batch, with shape checks."""
        model = self.model
        arrays = []
        for name, value, width in (("q", q, model.nq), ("v", v, model.nv), ("a", a, model.nv)):
            array = np.ascontiguousarray(value, dtype=float)
            if array.ndim != 2 or array.shape[1] != width:
                raise ValueError(
                    f"{name} must have shape (N, {width}) for model {model.name!r}, "
                    f"got {array.shape}"
                )
            arrays.append(array)
        if not arrays[0].shape[0] == arrays[1].shape[0] == arrays[2].shape[0]:
            raise ValueError(
                "q, v, a must have the same number of samples, got "
                f"{arrays[0].shape[0]}, {arrays[1].shape[0]}, {arrays[2].shape[0]}"
            )
        return arrays[0], arrays[1], arrays[2]

    def _world_rotations(self, q: np.ndarray) -> np.ndarray:
        """World rotations ``oMi.R`` of the world-loaded joints, shape (N, n_world_joints, 3, 3).

        Only these rotations are needed before RNEA: one zero-order forward kinematics per
        sample, skipped entirely without world-fixed loads.
        """
        rotations = np.empty((q.shape[0], len(self._world_joints), 3, 3))
        if self._world_joints:
            model, data = self.model, self.data
            for n in range(q.shape[0]):
                pin.forwardKinematics(model, data, q[n])
                for slot, view in enumerate(self._rotation_views):
                    rotations[n, slot] = view
        return rotations

    def _rotated_world_loads(self, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint-frame components ``f = R^T F`` and ``m = R^T M`` of each world-fixed load.

        Args:
            rotations: From :meth:`_world_rotations`, shape (N, n_world_joints, 3, 3).

        Returns:
            ``(f, m)``, each of shape (N, n_world_loads, 3).
        """
        per_load = rotations[:, self._world_rows]
        force = np.einsum("nlji,lj->nli", per_load, self._world_force)
        moment = np.einsum("nlji,lj->nli", per_load, self._world_moment)
        return force, moment

    def _world_wrenches(self, rotations: np.ndarray) -> np.ndarray:
        """``fext`` entries of the world-loaded joints, shape (N, n_world_joints, 6).

        Each load contributes the spatial force at its joint's origin ``[f; p x f + m]``
        (joint-frame components); local loads on the same joint are in the constant part.
        """
        force, moment = self._rotated_world_loads(rotations)
        torque_about_origin = (self._world_point_skew @ force[..., None])[..., 0] + moment
        per_load = np.concatenate([force, torque_about_origin], axis=-1)
        return self._constant_wrench[self._world_slots] + self._world_sum @ per_load

    def _loaded_wrenches(self, q: np.ndarray) -> np.ndarray:
        """``fext`` entries of all loaded joints, shape (N, n_loaded_joints, 6)."""
        wrenches = np.repeat(self._constant_wrench[None], q.shape[0], axis=0)
        if self._world_joints:
            wrenches[:, self._world_slots] = self._world_wrenches(self._world_rotations(q))
        return wrenches

    def _world_load_correction(self, rotations: np.ndarray, jacobians: np.ndarray) -> np.ndarray:
        """The part of d tau / d q that RNEA derivatives miss for world-fixed loads.

        Derivation. A world-fixed load (F, M) at point p (fixed in joint j's frame) enters RNEA
        as the joint-frame wrench ``phi(q) = [f; p x f + m]`` with ``f = R^T F``, ``m = R^T M``
        and ``R = oMi[j].rotation``. Its torque is ``-J(q)^T phi(q)``, with ``J`` joint j's
        Jacobian in its LOCAL frame. ``computeRNEADerivatives`` returns
        ``-(dJ^T/dq) phi`` (phi held fixed); the missing piece is ``-J^T dphi/dq``.

        With ``dR/dq_k = R [w_k]x``, where ``w_k`` is column k of the angular (lower) rows of
        the LOCAL Jacobian, ``d(R^T F)/dq_k = -w_k x f = [f]x w_k``. Hence::

            dphi/dq = A @ J_ang,   A = [[f]x ; [m]x + [p]x [f]x]   (6 x 3)
            correction = -J^T @ A @ J_ang                           (nv x nv)

        ``A`` is linear in the load, so loads on the same joint are summed into one ``A``.
        Cost per sample: one Jacobian read-out per world-loaded joint and two small products.

        Args:
            rotations: From :meth:`_world_rotations`, shape (N, n_world_joints, 3, 3).
            jacobians: LOCAL joint Jacobians of the same joints, (N, n_world_joints, 6, nv).

        Returns:
            Correction to add to ``dtau_dq``, shape (N, nv, nv).
        """
        force, moment = self._rotated_world_loads(rotations)
        skew_force = _skew(force)
        blocks = np.concatenate(
            [skew_force, _skew(moment) + self._world_point_skew @ skew_force], axis=-2
        )  # A per load: (N, n_world_loads, 6, 3)
        per_joint = np.einsum("sl,nlcd->nscd", self._world_sum, blocks)  # (N, s, 6, 3)
        # Batched matmul is much faster than a 3-operand einsum for these small matrices.
        per_joint_correction = np.swapaxes(jacobians, -1, -2) @ per_joint @ jacobians[:, :, 3:]
        return -per_joint_correction.sum(axis=1)

    def _add_joint_torque(self, tau: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Add ``T(q, qd)`` to ``tau`` in place and return it."""
        if not self.joint_terms.is_zero:
            tau += self.joint_terms.torque(q, v)
        return tau
