"""The cost integrands: energy (eq. 11) and metabolic energy (eq. 12), written once.

The transcription integrates them over the samples (with their derivatives) and
:func:`fictload.planning.outputs.energy_rate` reports them along the motion.

Energy rate: ``sum_i tau_i^2`` [N^2 m^2] over the real joints. Metabolic rate [W]:
``sum_i |tau_i q'_i| + h_i |tau_i| + basal`` with each ``|.|`` smoothed
(:func:`smooth_abs`) and ``h_i`` the maintenance heat (:func:`maintenance_heat`).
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
