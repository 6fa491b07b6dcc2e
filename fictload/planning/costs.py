"""The cost integrands: energy (eq. 11) and metabolic energy (eq. 12), written once.

The transcription integrates them over the samples (with their derivatives) and
:func:`fictload.planning.outputs.energy_rate` reports them along the motion.

Energy rate: ``sum_i tau_i^2`` [N^2 m^2] over the real joints. Metabolic rate [W]:
``sum_i |tau_i q'_i| + h_i |tau_i| + basal`` with each ``|.|`` smoothed
(:func:`smooth_abs`) and ``h_i`` the maintenance heat (:func:`maintenance_heat`).

Second order: with the task's small smoothing (0.01 W and N m) each smoothed ``|.|`` is a
parabola of curvature 1/s within ~s of its kink and a straight line beyond, so the exact
Hessian's quadratic model of the cost holds only for tiny steps (a Newton step on a term
far from its kink overshoots it by ~r^2/s^2). The SQP's convex Hessian part therefore
takes each term's majorizing parabola (:func:`smooth_abs_majorizer`, iteratively
reweighted least squares), and the rest of the exact Hessian comes separately
(:meth:`fictload.planning.transcription.Transcription.cost_factor` and ``second_order``).
"""

from __future__ import annotations

import numpy as np

from ..exceptions import TaskError
from .task import Task


def smooth_abs(x: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """``sqrt(x^2 + s^2) - s`` and its derivative: |x| without the kink at 0."""
    root = np.sqrt(x * x + s * s)
    return root - s, x / root


def smooth_abs_curvature(x: np.ndarray, s: float) -> np.ndarray:
    """Second derivative of :func:`smooth_abs`: ``s^2 / (x^2 + s^2)^1.5`` (1/s at 0)."""
    return s * s / (x * x + s * s) ** 1.5


def smooth_abs_majorizer(x: np.ndarray, s: float) -> np.ndarray:
    """Curvature ``1 / sqrt(x^2 + s^2)`` of the parabola that touches :func:`smooth_abs`
    at x (same value and slope) and lies above it everywhere.

    ``sqrt(y^2 + s^2) <= (y^2 + s^2) / (2 r) + r / 2`` with ``r = sqrt(x^2 + s^2)`` (the
    arithmetic-geometric mean inequality): the weight of iteratively reweighted least
    squares. It equals the exact curvature 1/s at 0 and exceeds it by ``(x^2 + s^2) / s^2``
    elsewhere, so a step that minimises this model lands at most at the kink instead of
    far beyond it (the exact curvature is ~0 away from the kink).
    """
    return 1.0 / np.sqrt(x * x + s * s)


def maintenance_heat(task: Task, effort: np.ndarray) -> np.ndarray:
    """h_i of eq. 12 per real joint: given in the task, or ``scale / effort_i``.

    The paper: h is inversely proportional to the joint's torque limit. Joints without a
    limit get h = 0.

    Args:
        task: The task (its ``metabolic`` settings).
        effort: Torque limits of the real joints [N m], ``inf`` for none, shape (n_real,).
    """
    spec = task.metabolic
    if spec.maintenance_heat is not None:
        if len(spec.maintenance_heat) != len(effort):
            raise TaskError(f"{task.source}: field 'cost.maintenance_heat': "
                            f"{len(spec.maintenance_heat)} values for {len(effort)} real joints")
        return np.array(spec.maintenance_heat)
    finite = np.isfinite(effort)
    return np.where(finite, spec.scale / np.where(finite, effort, 1.0), 0.0)


def metabolic_rate(tau: np.ndarray, v: np.ndarray, heat: np.ndarray, smoothing: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 12's rate per joint without the basal term, and its partial derivatives.

    Args:
        tau: Real joints' torques [N m], shape (N, n_real).
        v: Their velocities [rad/s], shape (N, n_real).
        heat: Maintenance heat h_i, shape (n_real,).
        smoothing: The smoothing s of :func:`smooth_abs`.

    Returns:
        ``|tau v| + h |tau|`` [W], d/d tau and d/d v, each (N, n_real).
    """
    power, dpower = smooth_abs(tau * v, smoothing)
    hold, dhold = smooth_abs(tau, smoothing)
    return power + heat * hold, dpower * v + heat * dhold, dpower * tau


def cost_rate(task: Task, heat: np.ndarray, tau: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The cost integrand at each sample, shape (N,): [N^2 m^2] energy, [W] metabolic.

    Args:
        task: The task (cost kind and metabolic settings).
        heat: Maintenance heat per real joint (:func:`maintenance_heat`), (n_real,).
        tau: Real joints' torques [N m], shape (N, n_real).
        v: Their velocities [rad/s], shape (N, n_real).
    """
    if task.cost == "metabolic":
        spec = task.metabolic
        return metabolic_rate(tau, v, heat, spec.smoothing)[0].sum(axis=1) + spec.basal
    return (tau**2).sum(axis=1)


def metabolic_curvature(tau: np.ndarray, v: np.ndarray, heat: np.ndarray, smoothing: float
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Second-order terms of :func:`metabolic_rate`, each (N, n_real).

    With ``p = tau v`` the rate per joint is ``phi(p) + h phi(tau)`` (``phi``:
    :func:`smooth_abs`), so its Hessian over any variables is
    ``phi''(p) dp dp' + phi'(p) (v d2tau + dtau dv' + dv dtau') + h phi''(tau) dtau dtau'
    + h phi'(tau) d2tau``.

    Returns:
        ``phi''(p)``, ``phi'(p)`` and ``h phi''(tau)``.
    """
    power = tau * v
    return (smooth_abs_curvature(power, smoothing), smooth_abs(power, smoothing)[1],
            heat * smooth_abs_curvature(tau, smoothing))


def metabolic_majorizer(tau: np.ndarray, v: np.ndarray, heat: np.ndarray, smoothing: float
                        ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`smooth_abs_majorizer` of both terms of :func:`metabolic_rate`, each
    (N, n_real): ``1 / r(tau v)`` and ``h / r(tau)`` in place of the exact ``phi''(p)``
    and ``h phi''(tau)`` of :func:`metabolic_curvature`."""
    return (smooth_abs_majorizer(tau * v, smoothing),
            heat * smooth_abs_majorizer(tau, smoothing))
