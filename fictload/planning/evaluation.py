"""What the transcription computes at one point x, shared by the cost and every constraint
kind (:mod:`fictload.planning.constraint_kinds`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Everything computed at one x (shared by cost and constraints).

    Attributes:
        x: The point, shape (n,).
        q, v, a: Joint trajectories at the samples, each (N, nv).
        tau: Torques at the samples, (N, nv).
        dtau: d tau / d x for the rows the problem uses, (N, n_rows, n).
        rows: Velocity indices of those rows, (n_rows,).
        position: End-effector point at the samples [m], (N, 3), or None.
        dposition: Its Jacobian w.r.t. x, (N, 3, n), or None.
        axis: End-effector orientation axis in world, (N, 3), or None.
        daxis: Its Jacobian w.r.t. x, (N, 3, n), or None.
        twists: World joint Jacobians ``data.J`` at the samples, (N, 6, nv), or None.
    """

    x: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    dtau: np.ndarray
    rows: np.ndarray
    position: np.ndarray | None
    dposition: np.ndarray | None
    axis: np.ndarray | None
    daxis: np.ndarray | None
    twists: np.ndarray | None = None

    def positions(self, indices) -> list[int]:
        """Where velocity indices sit among ``rows`` (i.e. along ``dtau``'s axis 1)."""
        return [int(np.flatnonzero(self.rows == i)[0]) for i in indices]

    def torque_jacobian(self, index: int) -> np.ndarray:
        """d tau_index / d x at every sample, (N, n)."""
        return self.dtau[:, self.positions([index])[0]]
