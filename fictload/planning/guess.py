"""The starting point of a plan: the task's ``initial_guess`` (:func:`starting_point`).

``{start, end}`` blends two postures with a quintic rest-to-rest profile. ``auto`` is a
deterministic multi-start: several seeds, each a posture at every path sample fitted by
the B-spline (:func:`fit_control_points`), of which some do not depend on the torque
limits, because one seed alone lands in whichever local optimum its basin holds (the 3R
1 N task has several):

``relative``
    Load-aware IK: the smallest static torques *relative to their limits* (the single
    seed of earlier versions).
``torque``
    The smallest plain static torques ``sum tau_i^2`` (what the energy cost weighs);
    independent of the limits.
``unloaded``
    Homotopy: the ``torque`` seed after a short solve of the task without external loads;
    independent of the limits where they do not bind.
``given:<name>``
    Control points handed to :func:`~fictload.planning.planner.plan` (e.g. the plan of
    a tighter task).

Kinematic IK branches (postures nearest a reference bent by +/-0.5 rad, elbow-down and
elbow-up) were seeds too and never won: after their short solves they stood 46 % and 9 %
above the winner on the 3R 1 N task, 100 % and 33 % on the human energy task, and on the
3R 10 kN task (joint-1 limit 8700) the elbow-down branch's full solve stopped at its cap
4.1 times costlier; the elbow-up one was the slowest seed to construct on the 3R tasks.

Every seed's start is evaluated first (cost and largest violation); a start that meets
every constraint to the solver's tolerance and costs :data:`DOMINATED` less than an
infeasible one dominates it, and the dominated seed gets no short solve (reported as
``skipped``, with its start's cost). The others get a short solve (a twentieth of the
iteration cap, at least 5, at most half of it); the best of them (the cheapest of those
within ten tolerances of every bound, else the least violating) is where the full solve
starts, and its short solve's iterations count toward the task's cap.

Time: constructing the seeds (inverse kinematics, static optima) is setup; every short
solve, including the ``unloaded`` seed's solve of the task without loads, is solver time
(:attr:`SeedOutcome.build_time` / :attr:`SeedOutcome.solve_time`). Postures are followed
along the path by continuation (each sample starts from the previous one).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..exceptions import TaskError
from ..mechanics.statics import COLD_ITERATIONS, StaticAnalysis
from ..robot.model import RobotModel
from .nlp import solve_transcription
from .task import SolverOptions, Task
from .transcription import Transcription

# Largest scaled violation (1 = one tolerance beyond a bound) for a short solve to rank by
# its cost. After 10 iterations on the human metabolic task every SLSQP seed is 1.1-7.7
# tolerances off the 1 mm path tube; ranking by violation there (as with a threshold of
# 1e-3 or 1) let an expensive seed win: 224.9 instead of 210.1 after 200 iterations.
FEASIBLE = 10.0
# A start that meets every constraint (to the solver's tolerance) and costs this fraction less
# than an infeasible start dominates it: that seed gets no short solve.
DOMINATED = 0.01
SMOOTHNESS = 1e-3  # weight of |q - previous|^2 in the torque seed's postures [1/rad^2]


@dataclass(frozen=True)
class SeedOutcome:
    """One seed of the multi-start and where its short solve ended.

    Attributes:
        name: The seed (module docstring).
        cost: Cost after the short solve (unscaled, as :attr:`PlanResult.cost`); at the
            start for a skipped seed.
        violation: Largest scaled constraint violation there.
        iterations: Iterations of the short solve (0: skipped).
        status: The short solve's status, or ``skipped: ...`` (a dominated start).
        build_time: Wall time to construct the seed [s]: inverse kinematics and static
            optima along the path (setup).
        solve_time: Wall time of its solver iterations [s]: the short solve, and for
            ``unloaded`` also the short solve of the unloaded task (solve, not setup).
        presolve_iterations: Iterations of the solve that made the seed (``unloaded``:
            the task without loads), besides :attr:`iterations`.
    """

    name: str
    cost: float
    violation: float
    iterations: int
    status: str
    build_time: float
    solve_time: float
    presolve_iterations: int = 0

    def as_dict(self) -> dict[str, object]:
        """For ``summary.json``."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Start:
    """The starting point of the full solve.

    Attributes:
        x: Free vector, shape (n,).
        seed: Name of the winning seed.
        seeds: Every seed's outcome, in the order tried.
        iterations: Iterations the winner's short solve took to reach x.
        build_time: Construction of every seed [s] (setup).
        solve_time: Every seed's short solve(s) [s] (solver iterations, reported with the
            solve).
        points: Every seed's start by name (free vectors), for the verdict stage
            (:mod:`fictload.planning.verdict`).
        settled: The verdict was settled before any short solve (no solve is needed).
    """

    x: np.ndarray
    seed: str
    seeds: tuple[SeedOutcome, ...] = ()
    iterations: int = 0
    build_time: float = 0.0
    solve_time: float = 0.0
    points: tuple[tuple[str, np.ndarray], ...] = ()
    settled: bool = False

    def budget(self, options: SolverOptions) -> SolverOptions:
        """The full solve's options: the task's cap less the winner's short solve, so
        that the plan's iterations (both together) stay within the cap."""
        return dataclasses.replace(options, max_iter=max(options.max_iter - self.iterations,
                                                         0))


def starting_point(task: Task, robot: RobotModel, effort: np.ndarray,
                   transcription: Transcription, solver: str,
                   given: Mapping[str, np.ndarray] | None = None,
                   progress: Callable[[str], None] | None = None,
                   prebuilt: Mapping[str, tuple[np.ndarray, float]] | None = None,
                   settle: Callable[[tuple[tuple[str, np.ndarray], ...]], bool] | None = None
                   ) -> Start:
    """Where the full solve starts: the given postures, or the best seed of ``auto``.

    Args:
        task, robot, effort: As for the transcription.
        transcription: The task's transcription (its ``cost_scale`` is left at 1).
        solver: Back end of the short solves (``sqp`` or ``slsqp``).
        given: Extra seeds: full control points (nc, nv) by name.
        progress: Called with one line per seed (and per stage of a long construction).
        prebuilt: Seeds of :data:`SEEDS` already constructed, by name: (free vector,
            construction time [s]), e.g. the ``relative`` one the quick static screen
            needed.
        settle: Called with every seed's start (by name) once they are built, before any
            short solve; True means the verdict is settled without a solve (every start
            certified infeasible) and the multi-start stops there (:attr:`Start.settled`).
    """
    if isinstance(task.initial_guess, dict) and not given:
        started = time.perf_counter()
        x = initial_guess(task, robot, effort, transcription)
        return Start(x, "given", build_time=time.perf_counter() - started,
                     points=(("given", x),))
    names = ["start_end"] if isinstance(task.initial_guess, dict) else list(SEEDS)
    lower, upper = transcription.bounds()
    extra = {f"given:{name}": np.clip(transcription.vector(np.asarray(P, dtype=float)),
                                      lower, upper) for name, P in (given or {}).items()}
    seeds = _built(task, robot, effort, transcription, solver, names, extra, prebuilt or {},
                   progress)
    points = tuple((f"seed {seed.name}", seed.x) for seed in seeds)
    if settle is not None and settle(points):
        return Start(seeds[0].x, "", build_time=sum(s.build_time for s in seeds),
                     solve_time=sum(s.solve_time for s in seeds), points=points, settled=True)
    return _best(task, transcription, solver, seeds, progress)


@dataclass(frozen=True, eq=False)
class _Seed:
    """A constructed seed: its start, and the time spent constructing it [s] (setup) and in
    the solve that made it (``unloaded``'s homotopy; solver time)."""

    name: str
    x: np.ndarray
    build_time: float
    solve_time: float
    iterations: int


def _prefixed(progress: Callable[[str], None] | None, prefix: str
              ) -> Callable[[str], None] | None:
    return (lambda line: progress(f"{prefix}{line}")) if progress else None


def _built(task: Task, robot: RobotModel, effort: np.ndarray, transcription: Transcription,
           solver: str, names: list[str], extra: Mapping[str, np.ndarray],
           prebuilt: Mapping[str, tuple[np.ndarray, float]],
           progress: Callable[[str], None] | None) -> list[_Seed]:
    """The seeds' starts in order, each once (a start equal to an earlier one is dropped)."""
    built = {name: x for name, (x, _) in prebuilt.items()}
    seeds: list[_Seed] = []
    for name in [*names, *extra]:
        say = _prefixed(progress, f"seed {name}: ")
        started = time.perf_counter()
        homotopy, presolve = 0.0, 0
        try:
            if name in extra:
                x0 = extra[name]
            elif name in built:
                x0 = built[name]
            elif name == "start_end":
                x0 = initial_guess(task, robot, effort, transcription)
            elif name == "unloaded":
                torque = built.get("torque")
                if torque is None:
                    torque = seed_guess("torque", task, robot, effort, transcription,
                                        progress=say)
                solving = time.perf_counter()
                x0, presolve = _unloaded(task, robot, effort, torque, solver, say)
                homotopy = time.perf_counter() - solving
            else:
                x0 = seed_guess(name, task, robot, effort, transcription, solver, built,
                                progress=say)
        except TaskError:
            if name == "relative":
                raise  # the one seed earlier versions had: its error names the point
            continue
        built[name] = x0
        build = time.perf_counter() - started - homotopy + prebuilt.get(name, (x0, 0.0))[1]
        if not any(np.allclose(x0, other.x, rtol=0, atol=1e-9) for other in seeds):
            seeds.append(_Seed(name, x0, build, homotopy, presolve))
    return seeds


def _best(task: Task, transcription: Transcription, solver: str, seeds: list[_Seed],
          progress: Callable[[str], None] | None) -> Start:
    """The short solves of the seeds whose start no other dominates, and the best end."""
    short = dataclasses.replace(task.solver, max_iter=short_iterations(task))
    tolerance = 10 * task.solver.feasibility
    at_start = [(float(transcription.objective(s.x)[0]), transcription.max_violation(s.x))
                for s in seeds]
    outcomes, ends = [], []
    for k, (seed, (cost, violation)) in enumerate(zip(seeds, at_start, strict=True)):
        better = [other.name for other, (c, v) in zip(seeds, at_start, strict=True)
                  if v <= tolerance < violation and c < (1 - DOMINATED) * cost]
        if better:
            outcome = SeedOutcome(seed.name, cost, violation, 0,
                                  f"skipped: start dominated by {better[0]}'s",
                                  seed.build_time, seed.solve_time, seed.iterations)
            end = seed.x
        else:
            solving = time.perf_counter()
            say = _throttled(_prefixed(progress, f"seed {seed.name}: "))
            end, cost, violation, iterations, status = _short_solve(transcription, seed.x,
                                                                    solver, short, say)
            outcome = SeedOutcome(seed.name, cost, violation, iterations, status,
                                  seed.build_time,
                                  time.perf_counter() - solving + seed.solve_time,
                                  seed.iterations)
        outcomes.append(outcome)
        ends.append(end)
        if progress:
            progress(f"seed {k + 1}/{len(seeds)} {seed.name}: cost {outcome.cost:.6g}, "
                     f"violation {outcome.violation:.1e} after {outcome.iterations} {solver} "
                     f"iterations ({outcome.status}; built in {outcome.build_time:.2g} s, "
                     f"solved in {outcome.solve_time:.2g} s)")
    best = min((i for i, o in enumerate(outcomes) if not o.status.startswith("skipped")),
               key=lambda i: _rank(outcomes[i]))
    if progress:
        progress(f"multi-start: continuing from seed {outcomes[best].name}")
    return Start(ends[best], outcomes[best].name, tuple(outcomes), outcomes[best].iterations,
                 build_time=sum(o.build_time for o in outcomes),
                 solve_time=sum(o.solve_time for o in outcomes),
                 points=tuple((f"seed {seed.name}", seed.x) for seed in seeds))


def _throttled(progress: Callable[[str], None] | None, interval: float = 1.0
               ) -> Callable[[str], None] | None:
    """``progress`` for a short solve's iteration lines: at most one a second (and the
    column header before the first), so that a quick solve stays quiet."""
    if progress is None:
        return None
    state = {"header": None, "sent": False, "last": time.perf_counter()}

    def forward(line: str) -> None:
        if "iter" in line.split()[:2]:
            state["header"], state["sent"] = line, False
            return
        now = time.perf_counter()
        if now - state["last"] < interval:
            return
        if not state["sent"] and state["header"] is not None:
            progress(state["header"])
            state["sent"] = True
        progress(line)
        state["last"] = now
    return forward


def short_iterations(task: Task) -> int:
    """Iterations of a seed's short solve: a twentieth of the task's cap, at least 5, but
    never more than half the cap (a tiny cap stays a cap)."""
    cap = task.solver.max_iter
    return min(max(5, cap // 20), max(1, cap // 2))


def _rank(outcome: SeedOutcome) -> tuple[bool, float]:
    feasible = outcome.violation <= FEASIBLE and np.isfinite(outcome.cost)
    return (not feasible, outcome.cost if feasible else outcome.violation)


def _short_solve(transcription: Transcription, x0: np.ndarray, solver: str,
                 options: SolverOptions, progress: Callable[[str], None] | None = None
                 ) -> tuple[np.ndarray, float, float, int, str]:
    """A few iterations from x0: (end point, unscaled cost, violation, iterations, status)."""
    with transcription.unit_cost_at(x0):
        # No feasibility restoration in a short solve: its phase-1 would cost more than the
        # short solve (an infeasible 8-joint zoo task: 33 s for 5 iterations), and the
        # verdict stage runs phase-1 from every seed if it comes to that.
        solution, _ = solve_transcription(transcription, x0, solver, options, progress,
                                          restore=False)
    x = solution.x
    return (x, float(transcription.objective(x)[0]), transcription.max_violation(x),
            solution.iterations, solution.status)


SEEDS = ("relative", "torque", "unloaded")


def seed_guess(name: str, task: Task, robot: RobotModel, effort: np.ndarray,
               transcription: Transcription, solver: str = "sqp",
               built: Mapping[str, np.ndarray] | None = None,
               progress: Callable[[str], None] | None = None) -> np.ndarray:
    """The free vector x of one ``auto`` seed (module docstring).

    Args:
        name: The seed.
        task, robot, effort, transcription: The task's.
        solver: Back end of the ``unloaded`` seed's short solve.
        built: Seeds already built (``unloaded`` starts from ``torque``'s).
        progress: Called with a line every few path samples.

    Raises:
        TaskError: A path point proven out of reach.
        ValueError: An unknown seed name.
    """
    if name not in SEEDS:
        raise ValueError(f"unknown seed {name!r}; the seeds are {', '.join(SEEDS)}")
    if task.path is None or task.end_effector is None:
        raise TaskError(f"{task.source}: initial_guess: auto needs a path; give "
                        "{start: [...], end: [...]}")
    if name == "relative":
        return initial_guess(task, robot, effort, transcription, progress)
    if name == "unloaded":
        start = (built or {}).get("torque")
        if start is None:
            start = seed_guess("torque", task, robot, effort, transcription,
                               progress=progress)
        return _unloaded(task, robot, effort, start, solver, progress)[0]
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point),
                             effort)
    tau0 = np.abs(statics.static_torque(statics.seeds(1)[0])[0])
    scale = max(float(tau0.max()), 1.0)

    def cost(q):
        tau, dtau = statics.static_torque(q)
        return float(tau @ tau) / scale**2, 2.0 * (tau / scale**2) @ dtau
    starts = statics.seeds(8)

    def posture(target: np.ndarray, previous: np.ndarray | None) -> np.ndarray | None:
        return _posture(statics, target, cost, starts if previous is None else [previous],
                        previous, SMOOTHNESS)
    return fitted_guess(transcription, robot, _follow_path(task, transcription, posture,
                                                           statics, progress))


def path_point(task: Task, point: np.ndarray, t: float) -> str:
    """``file: path point [...] at t = ... s``: where an out-of-reach error points."""
    return f"{task.source}: path point {np.round(point, 4).tolist()} at t = {t:.3g} s"


def _follow_path(task: Task, transcription: Transcription,
                 posture: Callable[[np.ndarray, np.ndarray | None], np.ndarray | None],
                 statics: StaticAnalysis,
                 progress: Callable[[str], None] | None = None) -> np.ndarray:
    """Postures (N, n_real) along the path by continuation: ``posture(target, previous)``
    at each sample, ``previous`` being the sample before's (``None`` at the first). A
    sample it does not reach gets the closest posture found
    (:meth:`StaticAnalysis.posture_on`, which raises only for a point proven out of
    reach): the seed is then off the path there, and the solve and the verdict decide."""
    points = transcription.path_points
    out: list[np.ndarray] = []
    for k, target in enumerate(points):
        found = posture(target, out[-1] if out else None)
        if found is None:
            found = statics.posture_on(target, out[-1:], task.path.tolerance,
                                       path_point(task, target, transcription.times[k]))
        out.append(found)
        _report(progress, k, transcription)
    return np.array(out)


def _report(progress: Callable[[str], None] | None, k: int,
            transcription: Transcription) -> None:
    """A progress line every tenth path sample of an inverse-kinematics sweep."""
    last = len(transcription.times) - 1
    if progress and (k % 10 == 0 or k == last):
        progress(f"inverse kinematics {k + 1}/{last + 1} (t = {transcription.times[k]:.3g} s)")


def _posture(statics: StaticAnalysis, target: np.ndarray, cost, starts, previous,
             smoothness: float) -> np.ndarray | None:
    """The posture on ``target`` minimising ``cost + smoothness |q - previous|^2``."""
    axes = statics.axes

    def objective(q):
        value, grad = cost(q)
        if previous is not None:
            diff = q - previous
            value, grad = value + smoothness * float(diff @ diff), grad + 2 * smoothness * diff
        return value, grad

    constraint = {"type": "eq", "fun": lambda q: (statics.position(q)[0] - target)[axes],
                  "jac": lambda q: statics.position(q)[1][axes]}
    best, best_value = None, np.inf
    for start in starts:
        res = minimize(objective, np.clip(start, statics.lower, statics.upper), jac=True,
                       method="SLSQP", constraints=[constraint],
                       bounds=list(zip(statics.lower, statics.upper, strict=True)),
                       options={"maxiter": COLD_ITERATIONS, "ftol": 1e-12})
        q = res.x
        if np.linalg.norm(statics.position(q)[0] - target) >= 1e-6:
            q = statics.project(target, q)  # SLSQP can stop a little off the point
        if np.linalg.norm(statics.position(q)[0] - target) < 1e-6 and objective(q)[0] < best_value:
            best, best_value = q, objective(q)[0]
    return best


def fitted_guess(transcription: Transcription, robot: RobotModel, q: np.ndarray
                 ) -> np.ndarray:
    """Free vector of the B-spline fitted to real-joint postures q (N, n_real), clipped to
    the bounds."""
    full = np.zeros((len(q), robot.nv))
    full[:, robot.real_indices] = q
    lower, upper = transcription.bounds()
    return np.clip(transcription.vector(fit_control_points(transcription, full)), lower, upper)


def _unloaded(task: Task, robot: RobotModel, effort: np.ndarray, x0: np.ndarray,
              solver: str, progress: Callable[[str], None] | None = None
              ) -> tuple[np.ndarray, int]:
    """x0 after a short solve of the task without external loads (a homotopy start), and
    that solve's iterations."""
    unloaded = Transcription(task.with_changes(loads=()), robot, effort)
    short = dataclasses.replace(task.solver, max_iter=short_iterations(task))
    end, _, _, iterations, _ = _short_solve(unloaded, x0, solver, short,
                                            _throttled(_prefixed(progress, "without loads: ")))
    return end, iterations


def initial_guess(task: Task, robot: RobotModel, effort: np.ndarray,
                  transcription: Transcription,
                  progress: Callable[[str], None] | None = None) -> np.ndarray:
    """Starting control points (free vector x).

    ``auto``: the :func:`load_aware_postures` at every path sample, then a least-squares
    B-spline fit honouring rest-to-rest; without a path, the rest-to-rest spline between
    given postures. ``progress`` is called every tenth sample.
    """
    if isinstance(task.initial_guess, dict):
        start = np.array(task.initial_guess["start"])
        end = np.array(task.initial_guess["end"])
        q = np.outer(1 - _smooth(transcription.times / task.duration), start) + \
            np.outer(_smooth(transcription.times / task.duration), end)
    else:
        q = load_aware_postures(task, robot, effort, transcription, progress)
    return fitted_guess(transcription, robot, q)


def load_aware_postures(task: Task, robot: RobotModel, effort: np.ndarray,
                        transcription: Transcription,
                        progress: Callable[[str], None] | None = None) -> np.ndarray:
    """The ``relative`` seed's postures (real joints) at the path samples, shape (N, n).

    Load-aware inverse kinematics (:meth:`StaticAnalysis.ik`) by continuation from the
    best of several starts at t = 0.

    Raises:
        TaskError: No path, or a path point proven out of reach.
    """
    if task.path is None or task.end_effector is None:
        raise TaskError(f"{task.source}: initial_guess: auto needs a path; give "
                        "{start: [...], end: [...]}")
    statics = StaticAnalysis(robot, task.loads, task.end_effector, np.array(task.point),
                             effort)

    def posture(target: np.ndarray, previous: np.ndarray | None) -> np.ndarray | None:
        found = statics.ik(target, statics.seeds(8) if previous is None else [previous],
                           previous)
        if found is None and previous is not None:
            found = statics.ik(target, [statics.project(target, previous),
                                        *statics.seeds(8)], previous)
        return found
    return _follow_path(task, transcription, posture, statics, progress)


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
