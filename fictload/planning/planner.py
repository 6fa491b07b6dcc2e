"""Optimal dynamic motion planning (the paper's sections 4 and 5.2), end to end.

:func:`plan` takes a :class:`~fictload.planning.task.Task`, builds its model (with fictitious
joints if asked), checks static feasibility along the path, builds a load-aware initial
guess, transcribes the problem (:mod:`fictload.planning.transcription`), solves it with our SQP on
ProxSuite QPs or with scipy's SLSQP, and evaluates the result: trajectories, torques,
constraint loads, and the worst violation of every constraint kind.

An infeasible task comes back with ``status = "infeasible"`` and a diagnosis naming the
joint and time where it cannot be met — never as ``"optimal"``.
"""

from __future__ import annotations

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
from .bspline import BSplineBasis
from .guess import SeedOutcome, starting_point
from .task import Task, load_task, task_models
from .transcription import Transcription


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Static feasibility along the path (``fictload check``).

    Attributes:
        feasible: Whether every sample has a non-negative best static margin.
        times: Sample times [s], shape (N,).
        margins: Best static margin per sample, shape (N,).
        joints: First binding joint per sample, length N.
        binding: All binding joints per sample (within 1e-4 of the worst ratio).
        worst: Index of the worst sample.
        postures: Best postures per sample (real joints), shape (N, n).
    """

    feasible: bool
    times: np.ndarray
    margins: np.ndarray
    joints: list[str]
    binding: list[tuple[str, ...]]
    worst: int
    postures: np.ndarray

    def message(self) -> str:
        """One line for people."""
        k = self.worst
        m = self.margins[k]
        if self.feasible:
            return (f"statically feasible: smallest best margin {100 * m:.2f} % "
                    f"(joint {self.joints[k]} at t = {self.times[k]:.3g} s)")
        bad = np.flatnonzero(self.margins < 0)
        others = [j for j in self.binding[k] if j != self.joints[k]]
        also = f" (as does {', '.join(others)}, balanced against it)" if others else ""
        return (f"infeasible: no posture on the path holds the loads within the torque "
                f"limits from t = {self.times[bad[0]]:.3g} s to {self.times[bad[-1]]:.3g} s; "
                f"worst at t = {self.times[k]:.3g} s, where joint {self.joints[k]} needs "
                f"{-100 * m:.2f} % more than its limit even in the best posture{also}")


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
        wall_time: Solver wall time [s] (initial guess and check excluded).
        setup_time: Check + initial guess wall time [s].
        solver: ``sqp`` or ``slsqp``.
        control_points: B-spline control points of every joint, shape (nc, nv).
        violations: Per constraint kind: max scaled violation, joint and time of the worst.
        diagnosis: Static feasibility analysis.
        history: Per-iteration records of the solver.
        solution: What the solver returned (point, multipliers, KKT residual, violation),
            ``None`` when no solve ran.
        seed: The initial guess the solve started from (the multi-start's winner,
            :mod:`fictload.planning.guess`).
        seeds: Every seed's short-solve outcome (empty for a given guess).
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
    seed: str = ""
    seeds: tuple[SeedOutcome, ...] = ()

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


def analyse(task: Task, robot: RobotModel, effort: np.ndarray,
            progress: Callable[[str], None] | None = None) -> Diagnosis:
    """Best static torque-limit margin at every path sample (see :mod:`statics`)."""
    if task.path is None or task.end_effector is None:
        raise TaskError(f"{task.source}: a feasibility check needs an end effector and a path")
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point), effort)
    times = np.linspace(0.0, task.duration, task.samples)
    points = task.path.at(times / task.duration)
    seeds = statics.seeds(8)
    margins, joints, binding, postures = [], [], [], []
    previous: Margin | None = None
    for k, target in enumerate(points):
        try:
            found = statics.margin(target, seeds if previous is None
                                   else [previous.q, *seeds[:3]])
        except ValueError:
            raise TaskError(f"{task.source}: path point {np.round(target, 4).tolist()} at "
                            f"t = {times[k]:.3g} s is out of reach of '{task.end_effector}'"
                            ) from None
        margins.append(found.margin)
        joints.append(found.joint)
        binding.append(found.binding)
        postures.append(found.q)
        previous = found
        if progress:
            progress(f"check {k + 1}/{len(points)}: t = {times[k]:.3g} s, best margin "
                     f"{100 * found.margin:6.2f} % ({found.joint})")
    margins_arr = np.array(margins)
    worst = int(margins_arr.argmin())
    return Diagnosis(feasible=bool(margins_arr.min() >= -1e-9), times=times,
                     margins=margins_arr, joints=joints, binding=binding, worst=worst,
                     postures=np.array(postures))


# ------------------------------------------------------------------ planning


def plan(task: Task | str | os.PathLike, progress: Callable[[str], None] | None = None,
         check_first: bool = True, solver: str | None = None,
         seeds: Mapping[str, np.ndarray] | None = None) -> PlanResult:
    """Plan the optimal motion of a task.

    Args:
        task: The validated task, or the path of a task file.
        progress: Called with one line per stage / iteration (``None``: silent).
        check_first: Run the static feasibility check before optimising; an infeasible
            task is then reported without optimising.
        solver: Override ``task.solver.name`` (``sqp`` or ``slsqp``).
        seeds: Extra initial guesses for the multi-start, full control points (nc, nv)
            by name (e.g. the plan of a tighter task).

    Returns:
        The :class:`PlanResult`.
    """
    from .nlp import solve_transcription

    if not isinstance(task, Task):
        task = load_task(task)
    started = time.perf_counter()
    robot, _ = task_models(task)
    check_task(task, robot)
    effort = effort_limits(task, robot)
    name = solver or task.solver.name
    transcription = Transcription(task, robot, effort)
    diagnosis = None
    if check_first and task.path is not None and np.isfinite(effort).any():
        diagnosis = analyse(task, robot, effort, progress)
        if progress:
            progress(diagnosis.message())
        if not diagnosis.feasible:
            P = np.zeros((task.control_points, robot.nv))
            return PlanResult(status="infeasible", message=diagnosis.message(), task=task,
                              robot=robot, cost=float("nan"), iterations=0, wall_time=0.0,
                              setup_time=time.perf_counter() - started, solver=name,
                              control_points=P, diagnosis=diagnosis)
    start = starting_point(task, robot, effort, transcription, name, seeds, progress)
    x0 = start.x
    setup = time.perf_counter() - started
    # The solvers see the cost scaled to 1 at the initial guess, so that their tolerances
    # are relative whatever the loads (1 N or 10 kN differ by 1e3 in energy).
    transcription.cost_scale = 1.0
    value0 = transcription.objective(x0)[0]
    transcription.cost_scale = 1.0 / max(value0, 1e-12)
    solution, history = solve_transcription(transcription, x0, name, start.budget(task.solver),
                                            progress)
    P = transcription.control_points(solution.x)
    transcription.cost_scale = 1.0
    cost = transcription.objective(solution.x)[0]
    violations = measure_violations(transcription, solution.x)
    status, message = solution.status, solution.message
    worst = max((v["max"] for v in violations.values()), default=0.0)
    if status == "optimal" and worst > 10 * task.solver.feasibility:
        status, message = "infeasible", f"solver stopped with violation {worst:.3g}"
    if status == "infeasible" and diagnosis is None and task.path is not None:
        diagnosis = analyse(task, robot, effort, None)
    if status == "infeasible" and diagnosis is not None:
        message = f"{message}; {diagnosis.message()}"
    return PlanResult(status=status, message=message, task=task, robot=robot, cost=cost,
                      iterations=start.iterations + solution.iterations,
                      wall_time=solution.wall_time,
                      setup_time=setup, solver=name, control_points=P,
                      violations=violations, diagnosis=diagnosis, history=history,
                      solution=solution, seed=start.seed, seeds=start.seeds)


def measure_violations(transcription: Transcription, x: np.ndarray
                       ) -> dict[str, dict[str, object]]:
    """Worst violation of each constraint kind at the samples, with joint and time.

    Values are in the constraints' scaled units: torque in fractions of the limit, path
    in (distance / tolerance)^2 - 1, etc.; 0 means satisfied.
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

