"""Passive joint torques T(q, q') of the paper's eq. 7: damping, stiffness, Coulomb.

These are model data (a DH row's ``damping``, ``stiffness``, ``rest``, ``coulomb`` and
``coulomb_velocity``), so they live with the model; :mod:`fictload.mechanics.dynamics` evaluates
them inside the inverse dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt

__all__ = ["JointTerms"]




def _per_dof(value: npt.ArrayLike, nv: int, field: str, minimum: float | None) -> np.ndarray:
    """Broadcast a scalar or an (nv,) array to a read-only float array of shape (nv,)."""
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (nv,)).copy()
    except ValueError as error:
        raise ValueError(
            f"JointTerms.{field} must be a scalar or have shape ({nv},), "
            f"got shape {np.shape(value)}"
        ) from error
    if not np.all(np.isfinite(array)):
        raise ValueError(f"JointTerms.{field} must be finite, got {array}")
    if minimum is not None and np.any(array < minimum):
        raise ValueError(f"JointTerms.{field} must be >= {minimum}, got {array}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class JointTerms:
    """Passive joint torques ``T(q, qd)`` of eq. 7, one independent term per dof.

    For each dof ``i``::

        T_i = damping_i * qd_i
              + stiffness_i * (q_i - q_rest_i)
              + coulomb_i * tanh(qd_i / coulomb_velocity_i)

    The Coulomb friction is smoothed with ``tanh`` so that ``T`` (and the optimisation using
    it) stays differentiable: it reaches 76 % of ``coulomb_i`` at ``qd_i = coulomb_velocity_i``
    and 96 % at twice that. Units are given for revolute dofs; for prismatic dofs read [N]
    for [N m] and [m] for [rad].

    Every field accepts a scalar (used for all dofs) or an array of shape (nv,). The
    default is no joint term at all (``T = 0``) with a smoothing velocity of 0.01 [rad/s].

    Attributes:
        nv: Number of velocity dofs of the model.
        damping: Viscous damping [N m s/rad], shape (nv,), >= 0.
        stiffness: Spring stiffness [N m/rad], shape (nv,), >= 0.
        q_rest: Spring rest position [rad], shape (nv,).
        coulomb: Coulomb friction level [N m], shape (nv,), >= 0.
        coulomb_velocity: Smoothing velocity ``v_s`` [rad/s], shape (nv,), > 0.

    Raises:
        ValueError: If a field has the wrong shape, is not finite or is out of range.
    """

    nv: int
    damping: np.ndarray | float = 0.0
    stiffness: np.ndarray | float = 0.0
    q_rest: np.ndarray | float = 0.0
    coulomb: np.ndarray | float = 0.0
    coulomb_velocity: np.ndarray | float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.nv, int | np.integer) or self.nv < 0:
            raise ValueError(f"JointTerms.nv must be a non-negative integer, got {self.nv!r}")
        object.__setattr__(self, "nv", int(self.nv))
        # Frozen dataclass: normalise the fields through object.__setattr__.
        for field, minimum in (
            ("damping", 0.0),
            ("stiffness", 0.0),
            ("q_rest", None),
            ("coulomb", 0.0),
        ):
            object.__setattr__(self, field, _per_dof(getattr(self, field), self.nv, field, minimum))
        velocity = _per_dof(self.coulomb_velocity, self.nv, "coulomb_velocity", None)
        if np.any(velocity <= 0.0):
            raise ValueError(f"JointTerms.coulomb_velocity must be > 0, got {velocity}")
        object.__setattr__(self, "coulomb_velocity", velocity)

    @cached_property  # asked at every dynamics evaluation; the fields are read-only
    def is_zero(self) -> bool:
        """True if ``T`` is identically zero."""
        return not (np.any(self.damping) or np.any(self.stiffness) or np.any(self.coulomb))

    @cached_property
    def has_stiffness(self) -> bool:
        """True if any dof has a spring (then ``q`` must have nq == nv)."""
        return bool(np.any(self.stiffness))

    def torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Evaluate ``T(q, qd)`` for a batch.

        Args:
            q: Positions [rad], shape (N, nv). Only read if some stiffness is non-zero.
            v: Velocities [rad/s], shape (N, nv).

        Returns:
            ``T`` [N m], shape (N, nv).
        """
        torque = self.damping * v + self.coulomb * np.tanh(v / self.coulomb_velocity)
        if self.has_stiffness:
            torque += self.stiffness * (q - self.q_rest)
        return torque

    def derivative_diagonals(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact partial derivatives of ``T``; both Jacobians are diagonal.

        Args:
            v: Velocities [rad/s], shape (N, nv).

        Returns:
            ``(dT_dq, dT_dv)``: the diagonals, shapes (nv,) [N m/rad] and (N, nv)
            [N m s/rad]. ``d tanh(x)/dx = 1 - tanh(x)^2``.
        """
        slope = 1.0 - np.tanh(v / self.coulomb_velocity) ** 2
        return self.stiffness, self.damping + self.coulomb / self.coulomb_velocity * slope
