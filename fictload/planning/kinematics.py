"""Second-order kinematics of a world point moving with a serial chain (path-tube curvature)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def ancestry(model: pin.Model) -> np.ndarray:
    """``A[k, j]``: velocity k belongs to joint j or one of its ancestors, (nv, nv)."""
    out = np.zeros((model.nv, model.nv), dtype=bool)
    for joint in range(1, model.njoints):
        for support in model.supports[joint]:
            if support > 0:
                out[model.idx_vs[support], model.idx_vs[joint]] = True
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis, broadcasting (np.cross is ~10x slower here)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def point_hessian(twists: np.ndarray, point: np.ndarray, ancestors: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian (..., 3, nv) and Hessian (..., 3, nv, nv) of a world point moving with the
    chain, for one sample or a batch.

    Args:
        twists: WORLD joint Jacobians ``data.J`` (linear rows first), (..., 6, nv);
            one-DOF joints.
        point: The point in world coordinates [m], (..., 3).
        ancestors: :func:`ancestry` of the model.

    The point's column is ``Jp_j = v_j + w_j x p``. Moving joint k at or before j turns
    twist j by the bracket ``[t_k, t_j] = (w_k x v_j + v_k x w_j, w_k x w_j)`` and moves
    p by ``Jp_k``; moving a joint after j only moves p. (Tested against finite
    differences.)
    """
    v = np.swapaxes(twists[..., :3, :], -1, -2)  # (..., nv, 3)
    w = np.swapaxes(twists[..., 3:, :], -1, -2)
    p = point[..., None, :]
    jp = v + cross(w, p)
    wk, wj = w[..., None, :, :], w[..., :, None, :]  # axis -3: j, axis -2: k
    turn = (cross(wk, v[..., :, None, :]) + cross(v[..., None, :, :], wj)
            + cross(cross(wk, wj), p[..., None, :]))
    hess = ancestors.T[..., None] * turn + cross(wj, jp[..., None, :, :])
    return np.swapaxes(jp, -1, -2), np.moveaxis(hess, -1, -3)
