"""The paper's examples, reproduced: the 3R pulls of section 6 and what they show.

:func:`reproduce_3r` plans the bundled 3R tasks (1 N and 10000 N, with and without the
fictitious joints between links 2 and 3), reports the stated 10000 N case as infeasible
with its diagnosis, solves the nearest feasible variants (joint-1 limit raised to
8700 N m; the largest pull feasible under the stated limits, found by bisection), and
checks the central claims: the planned motion does not change with fictitious joints,
the constraint force carries the pull, and the planned result passes inverse-dynamics
and forward-dynamics verification.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .mechanics.loads import ExternalLoad
from .mechanics.verify import Check, Verifier
from .planning.outputs import write_outputs
from .planning.planner import PlanResult, analyse, effort_limits, plan
from .planning.task import Task, load_task, task_models

TASKS = Path(__file__).parent / "tasks"
CASES = (
    ("pull 1 N", "planar3r_pull_1N.yaml"),
    ("pull 1 N + fict", "planar3r_pull_1N_fict.yaml"),
    ("pull 10 kN as stated", "planar3r_pull_10kN.yaml"),
    ("pull 10 kN as stated + fict", "planar3r_pull_10kN_fict.yaml"),
    ("pull 10 kN, j1 8700 N m", "planar3r_pull_10kN_j1_8700.yaml"),
    ("pull 10 kN, j1 8700 N m + fict", "planar3r_pull_10kN_j1_8700_fict.yaml"),
)


@dataclass(frozen=True, eq=False)
class Case:
    """One planned case.

    Attributes:
        name: Short label.
        result: The planning result.
        outdir: Where its files went.
        checks: Verification of the planned motion (fictitious cases only).
    """

    name: str
    result: PlanResult
    outdir: Path
    checks: tuple[Check, ...] = ()


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Everything :func:`reproduce_3r` found.

    Attributes:
        cases: The planned cases, in :data:`CASES` order, then the largest feasible pull.
        invariance: Per pair (plain, fict): max |q difference| [rad], max |tau
            difference| [N m], time ratio fict / plain.
        largest_pull: Largest pull [N] under the stated limits with an optimal plan: the
            static bisection's, stepped down by 0.5 % until a plan within
            :data:`PULL_ITERATIONS` iterations is optimal.
        static_pull: The static bisection's largest pull [N] (holding still at 21 samples).
        link3_force: Range of the constraint force along link 3 [N] while it carries the
            10 kN pull (joint-1 8700 N m case, t in [0.25, 1.75] s).
    """

    cases: list[Case]
    invariance: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    largest_pull: float = float("nan")
    static_pull: float = float("nan")
    link3_force: tuple[float, float] = (float("nan"), float("nan"))


#: Iteration cap of each plan of the largest-pull search. Next to the static bisection's
#: pull (9,903 N, 1 % below the infeasible 10 kN) the feasible set is thin: a plan there
#: spent its whole cap of 200 (27 s CPU) with a feasible last iterate but no optimum,
#: while 0.5 % lower the plan is optimal in 3 iterations.
PULL_ITERATIONS = 60


def _with_pull(task: Task, force: float) -> Task:
    load = task.loads[0]
    return task.with_changes(loads=(ExternalLoad(load.frame, point=load.point,
                                                 force=(-force, 0.0, 0.0),
                                                 expressed_in=load.expressed_in),))


def largest_feasible_pull(task: Task, low: float = 1000.0, high: float = 10000.0,
                          tolerance: float = 5.0,
                          progress: Callable[[str], None] | None = None) -> float:
    """Largest pull [N] along -X whose static best margin stays >= 0 (bisection)."""
    robot, _ = task_models(task)
    effort = effort_limits(task, robot)

    def feasible(force: float) -> bool:
        diagnosis = analyse(_with_pull(task, force), robot, effort)
        if progress:
            progress(f"bisection: {force:8.1f} N -> worst margin "
                     f"{100 * diagnosis.margins.min():+.3f} %")
        return diagnosis.feasible

    if not feasible(low):
        return float("nan")
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if feasible(middle) else (low, middle)
    return low


def reproduce_3r(outdir: str | Path, solver: str | None = None, plots: bool = True,
                 progress: Callable[[str], None] | None = None) -> Reproduction:
    """Plan, verify and compare the paper's 3R cases; files go to ``outdir/<case>``."""
    outdir = Path(outdir)
    cases: list[Case] = []
    for name, file in CASES:
        task = load_task(TASKS / file)
        if progress:
            progress(f"== {name} ({file})")
        result = plan(task, solver=solver)
        folder = outdir / file.removesuffix(".yaml")
        write_outputs(result, folder, plots=plots)
        checks: tuple[Check, ...] = ()
        if result.status == "optimal" and result.robot.fictitious:
            checks = tuple(verify_result(result))
        cases.append(Case(name, result, folder, checks))
    by_name = {c.name: c for c in cases}
    invariance = {}
    for name in ("pull 1 N", "pull 10 kN, j1 8700 N m"):
        plain, fict = by_name[name].result, by_name[f"{name} + fict"].result
        if plain.status == fict.status == "optimal":
            t = np.linspace(0.0, plain.task.duration, 201)
            real = fict.robot.real_indices
            invariance[name] = (
                float(np.abs(plain.motion(t)[0] - fict.motion(t)[0][:, real]).max()),
                float(np.abs(plain.torques(t) - fict.torques(t)[:, real]).max()),
                fict.wall_time / max(plain.wall_time, 1e-12))
    base = load_task(TASKS / "planar3r_pull_10kN.yaml").with_changes(samples=21)
    if progress:
        progress("== largest pull feasible under the stated limits")
    largest = static = largest_feasible_pull(base, progress=progress)
    if np.isfinite(largest):
        task = _with_pull(load_task(TASKS / "planar3r_pull_10kN_fict.yaml"), largest)
        task = task.with_changes(solver=replace(task.solver, max_iter=PULL_ITERATIONS))
        result = plan(task, solver=solver)
        while result.status != "optimal" and largest > 1000.0:
            largest = float(np.floor(0.995 * largest))  # dynamic effects cost a little more
            result = plan(_with_pull(task, largest), solver=solver)
        folder = outdir / "planar3r_pull_largest_feasible"
        write_outputs(result, folder, plots=plots)
        cases.append(Case(f"pull {largest:.0f} N (largest optimal) + fict", result, folder,
                          tuple(verify_result(result)) if result.status == "optimal" else ()))
    link3 = by_name["pull 10 kN, j1 8700 N m + fict"].result
    force = (float("nan"), float("nan"))
    if link3.status == "optimal":
        fx = link3.constraint_loads(np.linspace(0.25, 1.75, 61))["j3"].values[:, 0]
        force = (float(fx.min()), float(fx.max()))
    return Reproduction(cases=cases, invariance=invariance, largest_pull=largest,
                        static_pull=static, link3_force=force)


def verify_result(result: PlanResult) -> list[Check]:
    """Inverse-dynamics, oracle, forward-replay, balance and DAE checks of a planned result."""
    task = result.task
    extended, original = task_models(task)
    real = extended.real_indices
    P = result.control_points[:, real]

    def motion(t: np.ndarray):
        B0, B1, B2 = result.basis.matrices(np.asarray(t, dtype=float))
        return B0 @ P, B1 @ P, B2 @ P

    return Verifier(original, extended, task.loads).run(motion, task.duration, task.samples)


def summary_table(reproduction: Reproduction) -> str:
    """Markdown table: status, cost, iterations, time per case."""
    lines = ["| case | status | cost | iterations | solve time [s] | checks |",
             "|---|---|---|---|---|---|"]
    for case in reproduction.cases:
        r = case.result
        cost = "-" if not np.isfinite(r.cost) else f"{r.cost:.6g}"
        checks = ("-" if not case.checks else
                  "all pass" if all(c.passed for c in case.checks) else
                  "FAIL: " + ", ".join(c.name for c in case.checks if not c.passed))
        lines.append(f"| {case.name} | {r.status} | {cost} | {r.iterations} | "
                     f"{r.wall_time:.2f} | {checks} |")
    return "\n".join(lines)



def table4(result: PlanResult, joint: str, t: float = 0.0) -> str:
    """The paper's Table 4 for our model: constraint loads at ``joint`` at time ``t``,
    split into due to the applied force, gravity and inertia (reporting frame J)."""
    loads = result.constraint_loads(np.array([t]))[joint]
    lines = [f"constraint loads at {joint} ({loads.frame} frame), t = {t:g} s",
             "| component | total | due to applied force | due to gravity | due to inertia |",
             "|---|---|---|---|---|"]
    index = {"fx": 0, "fy": 1, "fz": 2, "mx": 3, "my": 4, "mz": 5}
    for k, comp in enumerate(loads.components):
        i = index[comp]
        unit = "N" if comp.startswith("f") else "N m"
        parts = [loads.by_source[s][0, i] for s in ("external", "gravity", "inertial")]
        lines.append(f"| {comp} [{unit}] | {loads.values[0, k]:.2f} | " +
                     " | ".join(f"{p:.2f}" for p in parts) + " |")
    return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class HumanReproduction:
    """The lever pull of the paper's human example (section 6, Tables 3–4, Fig. 16).

    Attributes:
        cases: Planned cases (metabolic and energy cost).
        tables: Table-4-like report at t = 0 per case.
    """

    cases: list[Case]
    tables: dict[str, str]


def reproduce_human(outdir: str | Path, solver: str | None = None,
                    max_iter: int | None = None, plots: bool = True,
                    progress: Callable[[str], None] | None = None) -> HumanReproduction:
    """Plan the lever pull with metabolic and with energy cost; write files, figures and the
    Table-4-like elbow report (constraint loads at t = 0 split by source).

    ``solver`` and ``max_iter`` override the task files' (``None``: as the files state)."""
    from .planning.plots import plot_constraint_component, plot_stick_figure

    outdir = Path(outdir)
    cases, tables = [], {}
    for name, file in (("lever pull, metabolic", "human_lever_pull.yaml"),
                       ("lever pull, energy", "human_lever_pull_energy.yaml")):
        task = load_task(TASKS / file)
        if max_iter is not None:
            task = task.with_changes(solver=replace(task.solver, max_iter=max_iter))
        if progress:
            progress(f"== {name} ({file})")
        result = plan(task, solver=solver)
        folder = outdir / file.removesuffix(".yaml")
        write_outputs(result, folder, plots=plots)
        if plots and result.iterations:
            plot_stick_figure(result, folder / "posture.png")
            plot_constraint_component(result, "elbow_flex", "fy",
                                      folder / "elbow_force_along_forearm.png")
        if result.iterations:
            tables[name] = table4(result, "elbow_flex", 0.0)
        cases.append(Case(name, result, folder))
    return HumanReproduction(cases=cases, tables=tables)
