"""The starting point of a plan: ``initial_guess`` of the task (:func:`initial_guess`).

``auto`` follows the path with load-aware inverse kinematics and fits the B-spline to it
(:func:`fit_control_points`); ``{start, end}`` blends two postures with a quintic
rest-to-rest profile.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import TaskError
from ..mechanics.statics import StaticAnalysis
from ..robot.model import RobotModel
from .task import Task
from .transcription import Transcription


def initial_guess(task: Task, robot: RobotModel, effort: np.ndarray,
                  transcription: Transcription) -> np.ndarray:
    """Starting control points (free vector x).

    ``auto``: load-aware inverse kinematics at every path sample (continuation from the
    best of several starts at t = 0), then a least-squares B-spline fit honouring
    rest-to-rest; without a path, the rest-to-rest spline between given postures.
    """
    real = robot.real_indices
    if isinstance(task.initial_guess, dict):
        start = np.array(task.initial_guess["start"])
        end = np.array(task.initial_guess["end"])
        q = np.outer(1 - _smooth(transcription.times / task.duration), start) + \
            np.outer(_smooth(transcription.times / task.duration), end)
    else:
        if task.path is None or task.end_effector is None:
            raise TaskError(f"{task.source}: initial_guess: auto needs a path; give "
                            "{start: [...], end: [...]}")
        statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point),
                                 effort)
        points = transcription.path_points
        q = np.empty((len(points), len(real)))
        previous = None
        for k, target in enumerate(points):
            seeds = statics.seeds(8) if previous is None else [previous]
            found = statics.ik(target, seeds, previous)
            if found is None and previous is not None:
                found = statics.ik(target, [statics.project(target, previous),
                                            *statics.seeds(8)], previous)
            if found is None:
                raise TaskError(f"{task.source}: path point {np.round(target, 4).tolist()} at "
                                f"t = {transcription.times[k]:.3g} s is out of reach of "
                                f"'{task.end_effector}'")
            q[k] = previous = found
    full = np.zeros((len(q), robot.nv))
    full[:, real] = q
    P = fit_control_points(transcription, full)
    lower, upper = transcription.bounds()
    return np.clip(transcription.vector(P), lower, upper)


def _smooth(u: np.ndarray) -> np.ndarray:
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def fit_control_points(transcription: Transcription, q: np.ndarray) -> np.ndarray:
    """Least-squares control points (nc, nv) for samples q (N, nv), rest-to-rest exact."""
    B0 = transcription.B0
    nc = B0.shape[1]
    if not transcription.task.rest_to_rest:
        return np.linalg.lstsq(B0, q, rcond=None)[0]
    # P1 = P0 and P_{nc-1} = P_{nc-2}: fit the reduced basis with merged columns.
    merge = np.zeros((nc, nc - 2))
    merge[0, 0] = merge[1, 0] = 1.0
    merge[2:nc - 2, 1:nc - 3] = np.eye(nc - 4)
    merge[nc - 2, nc - 3] = merge[nc - 1, nc - 3] = 1.0
    reduced = np.linalg.lstsq(B0 @ merge, q, rcond=None)[0]
    return merge @ reduced
