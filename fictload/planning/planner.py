"""Optimal dynamic motion planning (the paper's sections 4 and 5.2), end to end.

:func:`plan` takes a :class:`~fictload.planning.task.Task`, builds its model (with fictitious
joints if asked), screens the path statically (zero acceleration), builds a load-aware
initial guess, transcribes the problem (:mod:`fictload.planning.transcription`), solves it
with our SQP on ProxSuite QPs or with scipy's SLSQP, and evaluates the result:
trajectories, torques, constraint loads, and the worst violation of every constraint kind.

``infeasible`` needs a certificate for the transcribed dynamic problem: phase-1 solves
(:mod:`fictload.planning.feasibility`) from every start the planner has whose least
largest violation stays above tolerance, reported with the binding joint, constraint kind
and time (:mod:`fictload.planning.verdict`, the verdicts' one home). The static screen
never decides alone; see :func:`plan` for the four statuses.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ModelError, TaskError
from ..mechanics.constraints import ConstraintLoadSolver, JointLoads
from ..mechanics.statics import Margin, StaticAnalysis
from ..robot.model import RobotModel
from ..solvers.problem import SQPResult
from ..solvers.threads import single_threaded
from .bspline import BSplineBasis
from .feasibility import Phase1Result
from .guess import (
    SeedOutcome,
    Start,
    fit_control_points,
    fitted_guess,
    load_aware_postures,
    path_point,
    starting_point,
)
from .task import SolverOptions, Task, load_task, task_models
from .transcription import Transcription
from .verdict import Attempt, Evidence, Verdict, certified, judge, search


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """The static screen along the path (``fictload check``): zero velocity and
    acceleration at every sample.

    Fast, and a diagnosis of where the loads are hard to hold, but not a verdict: a
    rest-to-rest motion accelerates, and a redundant arm can use that inertia against
    gravity and the loads (:func:`plan` tries a flagged task dynamically).

    Attributes:
        feasible: Whether every sample has a non-negative best static margin.
        times: Sample times [s], shape (N,).
        margins: Best static margin per sample, shape (N,).
        joints: First binding joint per sample, length N.
        binding: All binding joints per sample (within 1e-4 of the worst ratio).
        worst: Index of the worst sample.
        postures: Best postures per sample (real joints), shape (N, n).
        unreached: Sample times [s] where no posture search reached the path point (the
            closest posture found stands in; the point is not proven out of reach).
        searched: Whether the margins are the best over the postures on the path (the
            search of :func:`analyse`); ``False`` for the quick screen of :func:`plan`,
            whose margins are those of the load-aware guess's postures: lower bounds on
            the best, all non-negative (else the search runs).
    """

    feasible: bool
    times: np.ndarray
    margins: np.ndarray
    joints: list[str]
    binding: list[tuple[str, ...]]
    worst: int
    postures: np.ndarray
    searched: bool = True
    unreached: tuple[float, ...] = ()

    def message(self) -> str:
        """One line for people (a screen's finding, not a verdict on the motion)."""
        text = self._finding()
        if self.unreached:
            stamps = ", ".join(f"{t:.3g}" for t in self.unreached[:4])
            text += (f"; the posture search did not reach the path at t = {stamps}"
                     f"{', ...' if len(self.unreached) > 4 else ''} s (the closest postures "
                     f"found stand in; not proven out of reach)")
        return text

    def _finding(self) -> str:
        k = self.worst
        m = self.margins[k]
        if not self.searched:
            return (f"static screen passed: the load-aware guess holds still within every "
                    f"torque limit, smallest margin {100 * m:.2f} % (joint {self.joints[k]} "
                    f"at t = {self.times[k]:.3g} s; a lower bound, the best static margins "
                    f"were not searched: fictload check does)")
        if self.feasible:
            return (f"static screen passed: smallest best static margin {100 * m:.2f} % "
                    f"(joint {self.joints[k]} at t = {self.times[k]:.3g} s)")
        bad = np.flatnonzero(self.margins < 0)
        others = [j for j in self.binding[k] if j != self.joints[k]]
        also = f" (as does {', '.join(others)}, balanced against it)" if others else ""
        return (f"static screen flags the task: holding still, no posture on the path keeps "
                f"the torques within their limits from t = {self.times[bad[0]]:.3g} s to "
                f"{self.times[bad[-1]]:.3g} s; worst at t = {self.times[k]:.3g} s, where "
                f"joint {self.joints[k]} needs {-100 * m:.2f} % more than its limit even in "
                f"the best posture{also} (accelerations can help or hurt: the screen is "
                f"not a verdict)")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of :func:`plan`.

    Attributes:
        status: ``optimal`` | ``infeasible`` | ``iteration_limit`` | ``error``.
        message: Why, in one line.
        task: The task.
        robot: The model the solve used.
        cost: Cost value (unscaled: [N^2 m^2 s] for energy, [J] for metabolic).
        iterations: Solver iterations.
        wall_time: Solver wall time [s]: the multi-start's short solves (solver
            iterations like any other; :attr:`seed_solve_time`), the full solve and any
            phase-1 after it (or before it, for a task the static screen flagged).
        setup_time: Wall time before any solver iteration [s]: the model, the static
            screen and the construction of the seeds (inverse kinematics, static optima).
        solver: ``sqp`` or ``slsqp``.
        control_points: B-spline control points of every joint, shape (nc, nv).
        violations: Per constraint kind: max scaled violation, joint and time of the worst.
        diagnosis: Static feasibility analysis.
        history: Per-iteration records of the solver.
        solution: What the solver returned (point, multipliers, KKT residual, violation),
            ``None`` when no solve ran.
        phase1: The phase-1 solve behind an ``infeasible`` verdict or an unclassified
            stop (:mod:`fictload.planning.feasibility`), ``None`` when none ran.
        seed: The initial guess the solve started from (the multi-start's winner,
            :mod:`fictload.planning.guess`).
        seeds: Every seed's short-solve outcome (empty for a given guess).
        seed_solve_time: The seeds' short solves [s], part of ``wall_time``.
        attempts: Every phase-1 solve of the verdict stage, by start
            (:mod:`fictload.planning.verdict`).
    """

    status: str
    message: str
    task: Task
    robot: RobotModel
    cost: float
    iterations: int
    wall_time: float
    setup_time: float
    solver: str
    control_points: np.ndarray
    violations: dict[str, dict[str, object]] = field(default_factory=dict)
    diagnosis: Diagnosis | None = None
    history: list[dict[str, float]] = field(default_factory=list)
    solution: SQPResult | None = None
    phase1: Phase1Result | None = None
    seed: str = ""
    seeds: tuple[SeedOutcome, ...] = ()
    seed_solve_time: float = 0.0
    attempts: tuple[Attempt, ...] = ()

    @property
    def basis(self) -> BSplineBasis:
        """The B-spline basis of the joint profiles."""
        t = self.task
        return BSplineBasis(degree=t.degree, n_control=t.control_points, duration=t.duration)

    def motion(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' of every joint at ``times`` [s], each (N, nv)."""
        B0, B1, B2 = self.basis.matrices(np.asarray(times, dtype=float))
        P = self.control_points
        return B0 @ P, B1 @ P, B2 @ P

    def torques(self, times: np.ndarray) -> np.ndarray:
        """Actuator torques (fictitious: constraint loads) at ``times``, (N, nv)."""
        from ..mechanics.dynamics import InverseDynamics

        dyn = InverseDynamics(self.robot.model, self.task.loads, self.robot.joint_terms)
        return dyn.torques(*self.motion(times))

    def constraint_loads(self, times: np.ndarray) -> dict[str, JointLoads]:
        """Constraint loads of the fictitious joints at ``times``."""
        return ConstraintLoadSolver(self.robot, self.task.loads).solve(*self.motion(times))


# ------------------------------------------------------------------ model and checks


def effort_limits(task: Task, robot: RobotModel) -> np.ndarray:
    """Torque limits per joint [N m] from the task (``inf`` where none), shape (nv,)."""
    limits = task.torque_limits
    out = np.full(robot.nv, np.inf)
    real = robot.real_indices
    if limits == "model":
        out[real] = robot.effort[real]
    elif isinstance(limits, list):
        if len(limits) != len(real):
            raise TaskError(f"{task.source}: field 'torque_limits': {len(limits)} values for "
                            f"{len(real)} real joints")
        out[real] = limits
    elif isinstance(limits, dict):
        for name, value in limits.items():
            out[_joint_index(task, robot, name, "torque_limits")] = value
    for name in task.torque_curves:
        _joint_index(task, robot, name, "torque_limits.curves")
    return out


def _joint_index(task: Task, robot: RobotModel, name: str, fld: str) -> int:
    try:
        index = robot.velocity_index(name)
    except ModelError as exc:
        raise TaskError(f"{task.source}: field '{fld}': {exc}") from None
    if index not in robot.real_indices:
        raise TaskError(f"{task.source}: field '{fld}': joint {name} is fictitious")
    return index


def check_task(task: Task, robot: RobotModel) -> None:
    """Names in the task exist in the model; sizes agree (raises TaskError)."""
    where = str(task.source)
    for fld, name in [("end_effector.link", task.end_effector),
                      *((f"loads[{i}].link", ld.frame) for i, ld in enumerate(task.loads))]:
        if name is None:
            continue
        try:
            robot.frame_id(name)
        except ModelError as exc:
            raise TaskError(f"{where}: field '{fld}': {exc}") from None
    for joint in {*task.constraint_load_limits, *task.constraint_load_weight}:
        _joint_index(task, robot, joint, "constraint_load_limits")
    if isinstance(task.initial_guess, dict):
        for key, values in task.initial_guess.items():
            if len(values) != len(robot.real_indices):
                raise TaskError(f"{where}: field 'initial_guess.{key}': {len(values)} values "
                                f"for {len(robot.real_indices)} real joints")


def check_reach(task: Task, robot: RobotModel, effort: np.ndarray) -> None:
    """Every path sample is within reach of the end effector (raises TaskError).

    Run before any progress line, so that an unreachable path is one error line and
    nothing else. Kinematic projections (damped Gauss-Newton within the joint limits,
    milliseconds a sample) by continuation along the path, from 8 seeds where the warm
    start falls off. A sample none of them reaches gets the load-aware inverse kinematics
    the planner's first seed uses (:meth:`StaticAnalysis.ik`) before it is called out of
    reach, so this check rejects no more than that seed would, only sooner.

    A sample none of these reaches is rejected only if it is *proven* out of reach (farther
    from the base than :meth:`StaticAnalysis.reach` allows, beyond the path's tolerance);
    otherwise the closest posture found stands in for it, and the dynamic problem and the
    verdict stage decide.

    Raises:
        TaskError: A path point proven out of reach (file, point, time and the bound).
    """
    if task.path is None or task.end_effector is None:
        return
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point), effort)
    times = np.linspace(0.0, task.duration, task.samples)
    seeds = statics.seeds(8)

    def onto(target: np.ndarray, starts: list[np.ndarray]) -> np.ndarray | None:
        for start in starts:
            q = statics.project(target, start)
            if np.linalg.norm(statics.position(q)[0] - target) < 1e-6:
                return q
        return None

    points = task.path.at(times / task.duration)
    for t, target in zip(times, points, strict=True):
        # A proof costs a norm: the first point proven out of reach, before any search.
        statics.posture_on(target, [], task.path.tolerance, path_point(task, target, t),
                           search=False)
    previous = None
    for t, target in zip(times, points, strict=True):
        found = onto(target, seeds if previous is None else [previous, *seeds])
        if found is None:
            found = statics.ik(target, seeds if previous is None else [previous, *seeds],
                               previous)
        if found is None:
            # Called out of reach only with a proof (the chain's reach bound); a posture
            # search that fails proves nothing, and the dynamic problem decides.
            found = statics.posture_on(target, [] if previous is None else [previous],
                                       task.path.tolerance, path_point(task, target, t))
        previous = found


def analyse(task: Task, robot: RobotModel, effort: np.ndarray,
            progress: Callable[[str], None] | None = None) -> Diagnosis:
    """Best static torque-limit margin at every path sample (see :mod:`statics`)."""
    if task.path is None or task.end_effector is None:
        raise TaskError(f"{task.source}: a feasibility check needs an end effector and a path")
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point), effort)
    times = np.linspace(0.0, task.duration, task.samples)
    points = task.path.at(times / task.duration)
    seeds = statics.seeds(8)
    found: list[Margin | None] = [None] * len(points)

    def search(k: int, starts: list[np.ndarray]) -> None:
        best = statics.margin(points[k], starts)
        if best is None and len(starts) < len(seeds):
            best = statics.margin(points[k], seeds)  # the warm start fell off the point
        if best is None:
            # No margin search ended on the point: the closest posture found (raises only
            # for a point proven out of reach).
            q = statics.posture_on(points[k], starts, task.path.tolerance,
                                   path_point(task, points[k], times[k]))
            best = statics.margin_at(q, points[k])
        def rank(m: Margin) -> tuple[bool, float]:
            return m.position_error < 1e-6, m.margin  # on the point first

        if found[k] is None or rank(best) > rank(found[k]):
            found[k] = best

    # Continuation forwards, then backwards, each sample warm-started from its neighbour's
    # best posture and the better of the two kept: one pass alone follows whichever
    # branch round-off picked (the 10 kN task's worst margin was -0.98 % without
    # fictitious joints and -0.97 % with them); 8 seeds only at both ends.
    last = len(points) - 1
    for k in range(len(points)):
        search(k, seeds if k == 0 else [found[k - 1].q])
        if progress and (k % 10 == 0 or k == last):
            progress(f"static screen (forward) {k + 1}/{len(points)}: t = {times[k]:.3g} s, "
                     f"best margin {100 * found[k].margin:6.2f} % ({found[k].joint})")
    for k in range(last, -1, -1):
        search(k, [found[k].q, *seeds] if k == last else [found[k + 1].q])
        if progress and (k % 10 == 0 or k == 0):
            progress(f"static screen (backward) {k + 1}/{len(points)}: t = {times[k]:.3g} s, "
                     f"best margin {100 * found[k].margin:6.2f} % ({found[k].joint})")
    margins_arr = np.array([f.margin for f in found])
    worst = int(margins_arr.argmin())
    return Diagnosis(feasible=bool(margins_arr.min() >= -1e-9), times=times,
                     margins=margins_arr, joints=[f.joint for f in found],
                     binding=[f.binding for f in found], worst=worst,
                     postures=np.array([f.q for f in found]),
                     unreached=tuple(float(t) for t, f in zip(times, found, strict=True)
                                     if f.position_error >= 1e-6))


def quick_screen(task: Task, robot: RobotModel, effort: np.ndarray, postures: np.ndarray
                 ) -> Diagnosis | None:
    """The static screen passed without a search, if the load-aware guess's postures
    (:func:`~fictload.planning.guess.load_aware_postures`, (N, n)) already hold still within
    every torque limit at every sample; ``None`` if one does not (then :func:`analyse`
    searches for better postures)."""
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point), effort)
    times = np.linspace(0.0, task.duration, task.samples)
    points = task.path.at(times / task.duration)
    found = [statics.margin_at(q, p) for q, p in zip(postures, points, strict=True)]
    margins = np.array([f.margin for f in found])
    if margins.min() < 0 or max(f.position_error for f in found) >= 1e-6:
        return None
    return Diagnosis(feasible=True, times=times, margins=margins,
                     joints=[f.joint for f in found], binding=[f.binding for f in found],
                     worst=int(margins.argmin()), postures=np.array(postures), searched=False)


# ------------------------------------------------------------------ planning


#: ``fictload plan``'s exit code per status (2 is bad input, before any planning).
EXIT_CODES = {"optimal": 0, "infeasible": 1, "iteration_limit": 3, "error": 4}


@dataclass(frozen=True, eq=False)
class _Setup:
    """What every stage of :func:`plan` reads: the task, its model and transcription."""

    task: Task
    robot: RobotModel
    effort: np.ndarray
    transcription: Transcription
    solver: str
    tolerance: float  # largest scaled violation that counts as met
    started: float  # perf_counter at the start of the plan


@single_threaded
def plan(task: Task | str | os.PathLike, progress: Callable[[str], None] | None = None,
         check_first: bool = True, solver: str | None = None,
         seeds: Mapping[str, np.ndarray] | None = None, screen: str = "quick") -> PlanResult:
    """Plan the optimal motion of a task: setup -> screen -> starts -> solve -> verdict.

    Verdicts (``PlanResult.status``; :mod:`fictload.planning.verdict`):

    * ``optimal``: the solver met its KKT conditions and every constraint holds within
      the task's feasibility tolerance;
    * ``infeasible``: a phase-1 solve of the same transcription
      (:mod:`fictload.planning.feasibility`) from every start the planner has (the
      seeds, the screen's postures, the solver's end point) converged above the
      tolerance — a local certificate, named in the message with the smallest violation
      reached, its binding constraints and the number of starts;
    * ``iteration_limit``: the solver hit ``solver.max_iter`` (the message says whether a
      feasible motion is known);
    * ``error``: the solver broke down and no phase-1 could classify the task.

    Args:
        task: The validated task, a task file, or a bundled task's name
            (``"planar3r_pull_1N_fict"``; see :func:`fictload.names.resolve_task`).
        progress: Called with one line per stage / iteration (``None``: silent).
        check_first: Run the static screen (zero acceleration) first; a task it flags is
            tried dynamically (phase-1 from the screen's postures) before the multi-start.
        screen: ``quick``: the screen passes at once when the load-aware guess's postures
            hold still within the limits (:func:`quick_screen`; the diagnosis then has
            lower bounds on the best margins), else it searches; ``full``: always search
            (:func:`analyse`, as ``fictload check``). The verdict is the same.
        solver: Override ``task.solver.name`` (``sqp``, ``slsqp`` or ``ipopt``).
        seeds: Extra initial guesses for the multi-start, full control points (nc, nv)
            by name (e.g. the plan of a tighter task).

    Returns:
        The :class:`PlanResult`.
    """
    if screen not in ("quick", "full"):
        raise ValueError(f"screen must be 'quick' or 'full', got {screen!r}")
    setup = _setup(task, solver)
    diagnosis, prebuilt = _screen(setup, check_first, screen, progress)
    evidence = Evidence()
    start = _starts(setup, diagnosis, seeds, prebuilt, evidence, progress)
    # The seeds' short solves and the phase-1 solves are solver iterations (the short
    # solves count toward the cap): solve time, not setup.
    setup_time = (time.perf_counter() - setup.started - start.solve_time
                  - sum(a.result.wall_time for a in evidence.attempts))
    if start.settled:
        # Every start's phase-1 certified infeasibility before any solve (a task the
        # screen flags, certified from its postures and then from every seed).
        return _result(setup, diagnosis, start, None, [], 0, certified(evidence),
                       setup_time)
    solution, history, violations = _solve(setup.transcription, start.x, setup.solver,
                                           start.budget(setup.task.solver), progress)
    iterations = start.iterations + solution.iterations
    verdict = _verdict(setup, solution, violations, start, evidence, True, progress)
    if verdict.restart is not None:
        if progress:
            progress(f"{solution.message}; restarting from the phase-1 motion")
        # A fresh start from a feasible motion gets the task's whole cap again (the first
        # solve was spent getting nowhere; the total iterations are reported).
        solution, history, violations = _solve(setup.transcription, verdict.restart,
                                               setup.solver, setup.task.solver, progress)
        iterations += solution.iterations
        verdict = _verdict(setup, solution, violations, start, evidence, False, progress)
    return _result(setup, diagnosis, start, solution, history, iterations, verdict,
                   setup_time)


def _setup(task: Task | str | os.PathLike, solver: str | None) -> _Setup:
    """The task (loaded if a path), its model, torque limits and transcription."""
    started = time.perf_counter()
    if not isinstance(task, Task):
        task = load_task(task)
    robot, _ = task_models(task)
    check_task(task, robot)
    effort = effort_limits(task, robot)
    check_reach(task, robot, effort)  # bad input is one error line, before any progress
    return _Setup(task=task, robot=robot, effort=effort,
                  transcription=Transcription(task, robot, effort),
                  solver=solver or task.solver.name,
                  tolerance=10 * task.solver.feasibility, started=started)


def _screen(setup: _Setup, check_first: bool, screen: str,
            progress: Callable[[str], None] | None
            ) -> tuple[Diagnosis | None, dict[str, tuple[np.ndarray, float]]]:
    """The static screen (None when skipped) and the seeds it built on the way (the
    quick screen's load-aware postures are the ``relative`` seed)."""
    task, robot, effort = setup.task, setup.robot, setup.effort
    prebuilt: dict[str, tuple[np.ndarray, float]] = {}
    if not (check_first and task.path is not None and np.isfinite(effort).any()):
        return None, prebuilt
    diagnosis = None
    if screen == "quick" and task.initial_guess == "auto":
        say = (lambda line: progress(f"seed relative: {line}")) if progress else None
        building = time.perf_counter()
        postures = load_aware_postures(task, robot, effort, setup.transcription, say)
        prebuilt["relative"] = (fitted_guess(setup.transcription, robot, postures),
                                time.perf_counter() - building)
        diagnosis = quick_screen(task, robot, effort, postures)
    if diagnosis is None:
        diagnosis = analyse(task, robot, effort, progress)
    if progress:
        progress(diagnosis.message())
    return diagnosis, prebuilt


def _starts(setup: _Setup, diagnosis: Diagnosis | None,
            seeds: Mapping[str, np.ndarray] | None,
            prebuilt: Mapping[str, tuple[np.ndarray, float]], evidence: Evidence,
            progress: Callable[[str], None] | None) -> Start:
    """The multi-start (:func:`~fictload.planning.guess.starting_point`). For a task the
    static screen flags, a phase-1 from the screen's best postures comes first: a
    feasible motion it finds joins the seeds (10 kN as stated: 80 phase-1 iterations
    from there, 106-120 from the guess), and the postures join the verdict's starts."""
    tr = setup.transcription
    screened: tuple[tuple[str, np.ndarray], ...] = ()
    if diagnosis is not None and not diagnosis.feasible:
        if progress:
            progress("the static screen flags the task; trying the dynamic problem")
        screened = (("screen", _screen_start(diagnosis, tr)),)
        found = search(tr, screened, setup.tolerance, evidence, progress)
        if found is not None:
            seeds = {**(seeds or {}), "phase1": tr.control_points(found.result.x)}

    def settle(points: tuple[tuple[str, np.ndarray], ...]) -> bool:
        # Certified from the screen's postures: phase-1 from every seed too, before any
        # short solve; if each certifies, no solve is needed (the paper's 10 kN pull
        # as stated: 5 phase-1 solves, no multi-start, no SQP on an infeasible task).
        return (certified(evidence) is not None
                and search(tr, points, setup.tolerance, evidence, progress) is None
                and certified(evidence) is not None)

    start = starting_point(setup.task, setup.robot, setup.effort, tr, setup.solver, seeds,
                           progress, prebuilt, settle if screened else None)
    return dataclasses.replace(start, points=(*screened, *start.points))


def _verdict(setup: _Setup, solution: SQPResult, violations: dict[str, dict[str, object]],
             start: Start, evidence: Evidence, restart: bool,
             progress: Callable[[str], None] | None) -> Verdict:
    """:func:`~fictload.planning.verdict.judge` on the solve, with every start."""
    worst = max(v["max"] for v in violations.values())
    return judge(setup.transcription, solution, worst, start.points, setup.tolerance,
                 evidence, restart=restart, progress=progress)


def _result(setup: _Setup, diagnosis: Diagnosis | None, start: Start,
            solution: SQPResult | None, history: list[dict[str, float]], iterations: int,
            verdict: Verdict, setup_time: float) -> PlanResult:
    """The :class:`PlanResult` of the verdict: for ``infeasible`` the motion is the least
    violating phase-1 point, else the solver's."""
    tr = setup.transcription
    message = verdict.message
    if verdict.status == "infeasible":
        cost = float("nan")
        violations = measure_violations(tr, verdict.x)
        if diagnosis is not None:
            message += f"; {diagnosis.message()}"
    else:
        cost = tr.objective(verdict.x)[0]
        violations = measure_violations(tr, verdict.x)
    return PlanResult(status=verdict.status, message=message, task=setup.task,
                      robot=setup.robot, cost=cost, iterations=iterations,
                      wall_time=time.perf_counter() - setup.started - setup_time,
                      setup_time=setup_time, solver=setup.solver,
                      control_points=tr.control_points(verdict.x), violations=violations,
                      diagnosis=diagnosis, history=history, solution=solution,
                      phase1=verdict.certificate, seed=start.seed, seeds=start.seeds,
                      seed_solve_time=start.solve_time, attempts=verdict.attempts)


def _solve(transcription: Transcription, x0: np.ndarray, name: str, options: SolverOptions,
           progress: Callable[[str], None] | None
           ) -> tuple[SQPResult, list[dict[str, float]], dict[str, dict[str, object]]]:
    """One optimisation from x0 within ``options`` (its cap is what is left of the
    task's): the solver's result, its history and the violations."""
    from .continuation import solve_continued

    with transcription.unit_cost_at(x0):
        solution, history = solve_continued(transcription, x0, name, options, progress)
    return solution, history, measure_violations(transcription, solution.x)


def _screen_start(diagnosis: Diagnosis, transcription: Transcription) -> np.ndarray:
    """The screen's best postures (one per sample) as control points (free vector)."""
    robot = transcription.robot
    full = np.zeros((len(diagnosis.postures), robot.nv))
    full[:, robot.real_indices] = diagnosis.postures
    return transcription.vector(fit_control_points(transcription, full))


def measure_violations(transcription: Transcription, x: np.ndarray
                       ) -> dict[str, dict[str, object]]:
    """Worst violation of each constraint kind at the samples, with joint and time.

    Values are in the constraints' scaled units: torque in fractions of the limit, path
    in half-widths of the inscribed box beyond 1 (a component's deviation / (eps / sqrt(m))
    - 1), constraint loads in fractions of their bound, etc.; 0 means satisfied.
    """
    c, _, lower, upper = transcription.inequalities(x)
    names = transcription.constraint_names()
    excess = np.maximum(c - upper, lower - c)
    out: dict[str, dict[str, object]] = {}
    for (kind, joint, k), value in zip(names, excess, strict=True):
        entry = out.setdefault(kind, {"max": 0.0, "joint": joint or None,
                                      "time": float(transcription.times[k])})
        if value > entry["max"]:
            entry.update({"max": float(value), "joint": joint or None,
                          "time": float(transcription.times[k])})
    lb, ub = transcription.bounds()
    bound_excess = np.maximum(x - ub, lb - x).max(initial=0.0)
    out["joint_limits"] = {"max": float(max(bound_excess, 0.0)), "joint": None, "time": None}
    if transcription.task.rest_to_rest:
        A, b = transcription.linear_equalities()
        out["rest_to_rest"] = {"max": float(np.abs(A @ x - b).max(initial=0.0)),
                               "joint": None, "time": None}
    return out

