"""Smoothing continuation (homotopy) for the metabolic cost: solve with a large smoothing
first, then the task's, each stage warm-started from the last.

Eq. 12's absolute values are smoothed, ``|x| ~ sqrt(x^2 + s^2) - s``
(:func:`~fictload.planning.costs.smooth_abs`). With the task's small ``s`` (the bundled
human task: 0.01 W and N m) every term is a parabola of curvature 1/s within ~s of its kink
and a straight line beyond, so the SQP's quadratic models hold only for tiny steps and it
creeps towards the optimum. With a larger ``s`` the cost is smooth on the scale of the
steps: the SQP quickly finds where the kinks are wanted, and each later stage only has to
sharpen them. The stages are :data:`STAGES` times the task's smoothing; each gets a share
(:data:`SHARES`) of the iteration budget and stops early at a loose KKT tolerance
(:data:`STAGE_TOLERANCE`); the last stage solves the task as stated (its smoothing, its
tolerances) with whatever is left, so the verdict and the cost are the task's. The
iterations of every stage count towards the task's cap.

The stages bring the SQP near a low optimum sooner; they do not change how slowly it then
meets the KKT test at the task's smoothing (docs/solvers.md, "Metabolic cost and the SQP").
Only the ``sqp`` back end and the metabolic cost are continued; every other solve is
:func:`~fictload.planning.nlp.solve_transcription` unchanged.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..solvers.problem import SQPResult
from .nlp import solve_transcription
from .task import SolverOptions
from .transcription import Transcription

#: Smoothings of the stages before the task's own, as multiples of it (largest first).
STAGES = (100.0, 10.0)
#: Each stage's share of the iteration budget (at most; a stage stops when it converges).
SHARES = (0.2, 0.4)
#: KKT tolerance of the stages before the last: they only need to find the kinks.
STAGE_TOLERANCE = 1e-3
#: Below this budget the stages are skipped (too few iterations to share).
MIN_BUDGET = 20


def continued(transcription: Transcription, name: str, options: SolverOptions) -> bool:
    """Whether :func:`solve_continued` runs stages for this solve."""
    return (transcription.task.cost == "metabolic" and name == "sqp"
            and options.max_iter >= MIN_BUDGET)


def solve_continued(transcription: Transcription, x0: np.ndarray, name: str,
                    options: SolverOptions, progress: Callable[[str], None] | None = None
                    ) -> tuple[SQPResult, list[dict[str, float]]]:
    """Like :func:`~fictload.planning.nlp.solve_transcription`, with the continuation
    stages (module docstring) first when :func:`continued` says so.

    Returns:
        The last stage's result, with the iterations, times and evaluations of all stages
        and a message naming them, and the history of all stages (iterations numbered on).
    """
    if not continued(transcription, name, options):
        return solve_transcription(transcription, x0, name, options, progress)
    task = transcription.task
    spec = task.metabolic
    x, used, history = np.asarray(x0, dtype=float), 0, []
    wall = cpu = 0.0
    evaluations = 0
    done = []
    for factor, share in zip(STAGES, SHARES, strict=True):
        smoothing = factor * spec.smoothing
        stage = Transcription(task.with_changes(
            metabolic=dataclasses.replace(spec, smoothing=smoothing)),
            transcription.robot, transcription.effort)
        stage.cost_scale = transcription.cost_scale
        cap = int(share * options.max_iter)
        if progress:
            progress(f"continuation: smoothing {smoothing:g} (the task's x {factor:g}), "
                     f"at most {cap} iterations")
        result, records = solve_transcription(
            stage, x, name, dataclasses.replace(options, max_iter=cap,
                                                tolerance=max(options.tolerance,
                                                              STAGE_TOLERANCE)), progress)
        history += _renumbered(records, used)
        x, used = result.x, used + result.iterations
        wall, cpu = wall + result.wall_time, cpu + result.cpu_time
        evaluations += result.n_evaluations
        done.append(f"s = {smoothing:g}: {result.iterations} ({result.status})")
    if progress:
        progress(f"continuation: the task's smoothing {spec.smoothing:g}")
    result, records = solve_transcription(
        transcription, x, name, dataclasses.replace(options, max_iter=options.max_iter - used),
        progress)
    history += _renumbered(records, used)
    return dataclasses.replace(
        result, iterations=used + result.iterations, wall_time=wall + result.wall_time,
        cpu_time=cpu + result.cpu_time, n_evaluations=evaluations + result.n_evaluations,
        message=f"{result.message} (after smoothing continuation, iterations "
                f"{', '.join(done)})"), history


def _renumbered(records: list[dict[str, float]], offset: int) -> list[dict[str, float]]:
    return [{**record, "iteration": record["iteration"] + offset} for record in records]
