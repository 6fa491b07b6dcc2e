"""Planner benchmark: our SQP, SciPy's SLSQP and IPOPT on the same transcription.

Every solver solves the same transcription from the same start (:func:`common_start`)
with the same cost scaling, as :func:`fictload.plan` does it; the solvers of one case run
interleaved, ``repeats`` times, and the record keeps the medians. IPOPT (CasADi's
``nlpsol`` on our callbacks, :mod:`fictload.solvers.ipopt`) runs twice: with the exact
Lagrangian Hessian where the problem has one (energy costs) and with its limited-memory
Hessian, and gets ``ipopt_max_iter`` iterations (the reference should converge).
The strongest peer, the same problem written natively in CasADi
(:mod:`fictload.benchmarks.casadi_native`: a DH RNEA in SX, CasADi's exact derivatives),
runs with IPOPT's exact Hessian and its L-BFGS Hessian from the same start, with the
same iteration cap. The ratio columns are solve CPU time over that of the fastest IPOPT
run (callback or native) and of the fastest native run that ended ``optimal``.

The end-to-end part times ``fictload plan TASK --solver sqp -o DIR --no-plots`` as a
process, split into imports (``python -X importtime``, every top-level import over the
whole run), setup and solve (the run's ``summary.json``) and the rest (interpreter start,
task and model files, outputs).
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..models.bundled import planar_chain
from ..planning.guess import seed_guess
from ..planning.nlp import to_nlp
from ..planning.planner import _solve, check_task, effort_limits, measure_violations
from ..planning.task import Task, load_task, task_models
from ..planning.transcription import Transcription
from ..robot.dh_io import save_table
from ..robot.model import RobotModel
from ..solvers.problem import Multipliers, evaluate, kkt_residual
from ..solvers.threads import single_threaded
from . import record
from .casadi_native import CasadiTranscription, NativeSolution

TASKS = Path(__file__).resolve().parents[1] / "tasks"


@dataclass(frozen=True)
class Solver:
    """One solver configuration of the benchmark.

    Attributes:
        label: Column label.
        name: ``sqp`` | ``slsqp`` | ``ipopt``.
        hessian: Task-level Hessian choice, or None for the task's own.
        ipopt: Whether this is an IPOPT peer (its iteration cap is raised).
        native: Whether it solves the CasADi-native transcription
            (:mod:`~fictload.benchmarks.casadi_native`) instead of ours.
    """

    label: str
    name: str
    hessian: str | None = None
    ipopt: bool = False
    native: bool = False


SOLVERS = (Solver("sqp", "sqp"), Solver("slsqp", "slsqp"),
           Solver("ipopt", "ipopt", ipopt=True),
           Solver("ipopt L-BFGS", "ipopt", hessian="bfgs", ipopt=True),
           Solver("casadi ipopt", "ipopt", ipopt=True, native=True),
           Solver("casadi ipopt L-BFGS", "ipopt", hessian="bfgs", ipopt=True, native=True))

#: (label, bundled task file) of the benchmark tasks; planar chains are added by length.
PAPER_TASKS = (("3R 1 N", "planar3r_pull_1N.yaml"),
               ("3R 10 kN (j1 8700)", "planar3r_pull_10kN_j1_8700.yaml"),
               ("human energy", "human_lever_pull_energy.yaml"),
               ("human metabolic", "human_lever_pull.yaml"))


def planar_chain_task(links: int, folder: Path) -> Task:
    """The 3R 1 N task on a planar chain of ``links`` links (no torque limits)."""
    path = folder / f"planar{links}r.yaml"
    save_table(planar_chain(links), path)
    return load_task(TASKS / "planar3r_pull_1N.yaml").with_changes(
        model=path, end_effector=f"j{links}_link", torque_limits=None)


def _configured(task: Task, solver: Solver, ipopt_max_iter: int) -> Task:
    settings = dataclasses.replace(task.solver, name=solver.name)
    if solver.hessian is not None:
        settings = dataclasses.replace(settings, hessian=solver.hessian)
    if solver.ipopt:
        settings = dataclasses.replace(settings, max_iter=max(settings.max_iter,
                                                              ipopt_max_iter))
    return task.with_changes(solver=settings)


@single_threaded
def common_start(task: Task) -> tuple[RobotModel, np.ndarray, np.ndarray, float]:
    """The model, torque limits, start ``x0`` and its build time [s] shared by all solvers.

    The start is the multi-start's ``relative`` seed (load-aware inverse kinematics along
    the path, the planner's default guess before the multi-start), so that every solver
    does a whole solve from the same point; ``plan``'s own multi-start runs each solver's
    short solves from every seed, which the end-to-end part times.
    """
    robot, _ = task_models(task)
    check_task(task, robot)
    effort = effort_limits(task, robot)
    started = time.perf_counter()
    x0 = seed_guess("relative", task, robot, effort, Transcription(task, robot, effort))
    return robot, effort, x0, time.perf_counter() - started


def solve_case(task: Task, solvers: Sequence[Solver], repeats: int, ipopt_max_iter: int,
               progress: Callable[[str], None] = print) -> dict[str, dict[str, Any]]:
    """Solves ``task``'s transcription from :func:`common_start` with every solver,
    interleaved, ``repeats`` times."""
    if task.cost != "energy":
        # Without exact second derivatives "ipopt" already runs IPOPT's L-BFGS.
        solvers = [s for s in solvers
                   if not (s.ipopt and not s.native and s.hessian == "bfgs")]
    robot, effort, x0, guess_s = common_start(task)
    runs: dict[str, list[dict[str, Any]]] = {s.label: [] for s in solvers}
    native, native_build_s = None, 0.0
    if any(s.native for s in solvers):
        started = time.perf_counter()
        native = CasadiTranscription(Transcription(task, robot, effort))
        native_build_s = time.perf_counter() - started
    for repeat in range(repeats):
        for solver in solvers:
            configured = _configured(task, solver, ipopt_max_iter)
            transcription = Transcription(configured, robot, effort)
            build_s = None
            if solver.native:
                solution = _solve_native(native, x0, solver, transcription)
                violations = measure_violations(transcription, solution.x)
                build_s = native_build_s + solution.build_time
            else:
                solution, _, violations = _solve(transcription, x0, solver.name,
                                                 configured.solver, None)
            worst = max(v["max"] for v in violations.values())
            status = solution.status
            if status == "optimal" and worst > 10 * task.solver.feasibility:
                status = "error"  # the plan's verdict rule
            cost = float(transcription.objective(solution.x)[0])
            runs[solver.label].append({
                "status": status, "iterations": solution.iterations, "cost": cost,
                "solve_s": solution.wall_time, "solve_cpu_s": solution.cpu_time,
                "setup_s": guess_s, "n": int(solution.x.size), "build_s": build_s,
                "violation": worst, "message": solution.message,
                "peer": "native" if solver.native else "callback" if solver.ipopt else None})
            progress(f"  {solver.label:19s} run {repeat + 1}/{repeats}: {status}, "
                     f"{solution.iterations} it., cost {cost:.8g}, "
                     f"{solution.wall_time:.3f} s ({solution.cpu_time:.3f} s CPU)")
    out = {}
    for label, entries in runs.items():
        last = entries[-1]
        out[label] = {**last, "solve_s": statistics.median(e["solve_s"] for e in entries),
                      "solve_cpu_s": statistics.median(e["solve_cpu_s"] for e in entries),
                      "setup_s": statistics.median(e["setup_s"] for e in entries),
                      "build_s": None if last["build_s"] is None
                      else statistics.median(e["build_s"] for e in entries),
                      "solve_times_s": [e["solve_s"] for e in entries],
                      "repeatable": len({(e["status"], e["iterations"]) for e in entries}) == 1}
    # Ratios on CPU time: on a shared machine the wall clock also counts other processes.
    optimal = [e for e in out.values() if e["status"] == "optimal"]
    peers = [e["solve_cpu_s"] for e in optimal if e["peer"]]
    natives = [e for e in optimal if e["peer"] == "native"]
    fastest = min((e["solve_cpu_s"] for e in natives), default=None)
    best = min((e["cost"] for e in natives), default=None)
    for entry in out.values():
        entry["ratio_to_ipopt"] = entry["solve_cpu_s"] / min(peers) if peers else None
        entry["ratio_to_native"] = entry["solve_cpu_s"] / fastest if fastest else None
        entry["cost_gap_to_native"] = (entry["cost"] - best) / abs(best) if best else None
    return out


@single_threaded
def _solve_native(native: CasadiTranscription, x0: np.ndarray, solver: Solver,
                  transcription: Transcription) -> NativeSolution:
    """IPOPT on the CasADi-native transcription with the task's (raised) settings.

    ``optimal`` as for :func:`~fictload.solvers.ipopt.solve_ipopt`: IPOPT's success and
    our KKT and feasibility test with its multipliers, on our transcription (same scaling).
    """
    settings = transcription.task.solver
    result = native.solve(x0, hessian="bfgs" if solver.hessian == "bfgs" else "exact",
                          max_iter=settings.max_iter, tolerance=settings.tolerance,
                          feasibility=settings.feasibility)
    with transcription.unit_cost_at(x0):
        problem = to_nlp(transcription, restore=False)
        ev = evaluate(problem, result.x)
        n_eq = problem.n_eq
        kkt = kkt_residual(problem, ev, Multipliers(result.lam_g[:n_eq], result.lam_g[n_eq:],
                                                    result.lam_x))
    if result.status == "optimal" and (ev.max_violation > settings.feasibility
                                       or kkt > settings.tolerance):
        return dataclasses.replace(
            result, status="error",
            message=f"{result.message}, but the KKT residual {kkt:.1e} / violation "
                    f"{ev.max_violation:.1e} miss the tolerances")
    return result


def _import_seconds(stderr: str) -> float:
    """Total import time of a ``-X importtime`` run: its top-level imports' cumulative µs."""
    total = 0
    for line in stderr.splitlines():
        match = re.match(r"import time:\s+\d+ \|\s+(\d+) \| (\s*)\S", line)
        if match and not match.group(2):
            total += int(match.group(1))
    return total * 1e-6


def end_to_end(task_file: Path, repeats: int) -> dict[str, Any]:
    """``fictload plan TASK -o DIR --no-plots`` as a process: total and its split [s]."""
    script = Path(sys.executable).with_name("fictload")
    command = [sys.executable, str(script), "plan", str(task_file), "--solver", "sqp",
               "--no-plots", "-o"]
    totals, setups, solves, seeds, status = [], [], [], [], None
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([*command, out], capture_output=True, text=True, check=False)
            totals.append(time.perf_counter() - start)
            summary = json.loads((Path(out) / "summary.json").read_text())
            setups.append(summary["setup_time_s"])
            solves.append(summary["wall_time_s"])
            seeds.append(summary.get("seed_solve_time_s") or 0.0)
            status = summary["status"]
    # The imports are the same in every run: one run under ``-X importtime`` tells them.
    with tempfile.TemporaryDirectory() as out:
        run = subprocess.run([sys.executable, "-X", "importtime", *command[1:], out],
                             capture_output=True, text=True, check=False)
        imports = [_import_seconds(run.stderr)]
    total, imported = statistics.median(totals), statistics.median(imports)
    setup, solve = statistics.median(setups), statistics.median(solves)
    return {"status": status, "total_s": total, "import_s": imported, "setup_s": setup,
            "solve_s": solve, "seed_solve_s": statistics.median(seeds),
            "rest_s": total - imported - setup - solve,
            "totals_s": totals}


class BusyProcess:
    """A competing CPU-bound process for the duration of a ``with`` block."""

    def __enter__(self) -> BusyProcess:
        self._process = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        time.sleep(0.2)
        return self

    def __exit__(self, *exc: object) -> None:
        self._process.kill()
        self._process.wait()


def under_load(task: Task, solvers: Sequence[Solver], repeats: int,
               ipopt_max_iter: int) -> dict[str, dict[str, Any]]:
    """Median solve time of each solver alone and beside one busy process, with the thread
    pools pinned to one thread (the default) and left to BLAS (``FICTLOAD_THREADS=0``)."""
    out: dict[str, dict[str, Any]] = {label: {} for label in (s.label for s in solvers)}
    previous = os.environ.get("FICTLOAD_THREADS")
    try:
        for threads, name in (("1", "pinned"), ("0", "unpinned")):
            os.environ["FICTLOAD_THREADS"] = threads
            quiet = solve_case(task, solvers, repeats, ipopt_max_iter, progress=lambda _: None)
            with BusyProcess():
                busy = solve_case(task, solvers, repeats, ipopt_max_iter,
                                  progress=lambda _: None)
            for label in quiet:
                out[label][name] = {
                    "quiet_s": quiet[label]["solve_s"], "busy_s": busy[label]["solve_s"],
                    "same_result": (quiet[label]["iterations"], quiet[label]["cost"])
                    == (busy[label]["iterations"], busy[label]["cost"])}
    finally:
        if previous is None:
            os.environ.pop("FICTLOAD_THREADS", None)
        else:
            os.environ["FICTLOAD_THREADS"] = previous
    return out


def run(repeats: int = 3, slow_repeats: int = 1, chains: Sequence[int] = (10,),
        tasks: Sequence[str] | None = None, ipopt_max_iter: int = 3000,
        e2e_tasks: Sequence[str] = ("3R 1 N", "human energy"), e2e_repeats: int = 3,
        e2e_slow_repeats: int = 1,
        load: bool = True, progress: Callable[[str], None] = print) -> dict[str, Any]:
    """Runs the whole benchmark and returns the record (see :func:`markdown`).

    Args:
        repeats: Interleaved repeats of the 3R and planar-chain cases.
        slow_repeats: Repeats of the human cases.
        chains: Planar chain lengths.
        tasks: Labels of :data:`PAPER_TASKS` to run (default: all).
        ipopt_max_iter: IPOPT's iteration cap.
        e2e_tasks: Labels of the tasks timed end to end.
        e2e_repeats: Process runs per end-to-end 3R task.
        e2e_slow_repeats: Process runs per end-to-end human task.
        load: Also time the 3R 1 N solves beside a busy process.
    """
    data: dict[str, Any] = {**record.header(), "solvers": [s.label for s in SOLVERS],
                            "ipopt_max_iter": ipopt_max_iter, "cases": {},
                            "end_to_end": {}, "under_load": {}}
    files = {label: TASKS / file for label, file in PAPER_TASKS}
    chosen = [label for label, _ in PAPER_TASKS if tasks is None or label in tasks]
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(label, load_task(files[label])) for label in chosen]
        cases += [(f"planar {k}R", planar_chain_task(k, Path(tmp))) for k in chains]
        for label, task in cases:
            progress(f"{label}:")
            count = slow_repeats if label.startswith("human") else repeats
            data["cases"][label] = solve_case(task, SOLVERS, count, ipopt_max_iter, progress)
    for label in e2e_tasks:
        progress(f"end to end: {label}")
        data["end_to_end"][label] = end_to_end(
            files[label], e2e_slow_repeats if label.startswith("human") else e2e_repeats)
    if load:
        progress("3R 1 N beside a busy process")
        data["under_load"]["3R 1 N"] = under_load(load_task(files["3R 1 N"]), SOLVERS,
                                                  repeats, ipopt_max_iter)
    return data


def _number(value: float | None, digits: str = ".3f") -> str:
    return "–" if value is None else format(value, digits)


def markdown(data: dict[str, Any]) -> str:
    """The record as Markdown tables."""
    lines = ["# Planner benchmark", "",
             "Generated by `scripts/bench_planner.py` (do not edit by hand).", "",
             record.describe(data), "",
             "## Solve (the solver's wall and CPU time, median of interleaved repeats)", "",
             "Same transcription, start (the `relative` seed: load-aware inverse kinematics "
             "along the path) and cost scaling for every solver, one BLAS thread; *guess*: "
             "the time to build that start. "
             "*ipopt*: IPOPT on our transcription's callbacks; *casadi ipopt*: IPOPT on the "
             "same problem written natively in CasADi (a DH RNEA in SX; CasADi's exact "
             "Hessian, or IPOPT's L-BFGS), the strongest peer. "
             "*vs IPOPT*: solve CPU time over that of the fastest IPOPT run (callback or "
             "native) that ended optimal; *vs native*: over the fastest native one (< 1: "
             "faster; CPU time because the machine is shared, and every solver runs on one "
             "thread); *cost gap*: relative to the lowest cost of a native run that ended "
             f"optimal. IPOPT's iteration cap: {data['ipopt_max_iter']}; the callback "
             "runs' time leaves out our sparsity-pattern detection, the native runs' leaves "
             "out *build*: CasADi's expressions and `nlpsol` with its derivative code.",
             "",
             "| task | n | solver | status | iterations | cost | cost gap | solve [s] | "
             "solve CPU [s] | vs IPOPT | vs native | guess [s] | build [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for task, solvers in data["cases"].items():
        for label, e in solvers.items():
            lines.append(f"| {task} | {e['n']} | {label} | {e['status']} | {e['iterations']} "
                         f"| {e['cost']:.8g} | {_number(e.get('cost_gap_to_native'), '.1e')} "
                         f"| {e['solve_s']:.3f} | {e['solve_cpu_s']:.3f} | "
                         f"{_number(e['ratio_to_ipopt'], '.2f')} | "
                         f"{_number(e.get('ratio_to_native'), '.2f')} | {e['setup_s']:.2f} | "
                         f"{_number(e.get('build_s'), '.2f')} |")
    if data["end_to_end"]:
        lines += ["", "## End to end: `fictload plan TASK --solver sqp -o DIR --no-plots`", "",
                  "Wall time of the process (median of runs); imports from one run under "
                  "`-X importtime`, setup and solve from the runs' `summary.json`: *setup* = "
                  "the model, the static screen and building the seeds; *solve* = every "
                  "solver iteration, of which *short solves* are the multi-start's (they "
                  "count toward the task's iteration cap); *rest* is what remains "
                  "(interpreter start, files, outputs; on a busy machine the noise of the "
                  "parts can make it negative).", "",
                  "| task | status | total [s] | imports [s] | setup [s] | solve [s] "
                  "| of which short solves [s] | rest [s] |",
                  "|---|---|---|---|---|---|---|---|"]
        for task, e in data["end_to_end"].items():
            lines.append(f"| {task} | {e['status']} | {e['total_s']:.2f} | {e['import_s']:.2f} "
                         f"| {e['setup_s']:.2f} | {e['solve_s']:.2f} "
                         f"| {e.get('seed_solve_s', float('nan')):.2f} | {e['rest_s']:.2f} |")
    if data["under_load"]:
        lines += ["", "## Beside one busy process (solve [s], median)", "",
                  "BLAS/OpenMP pools pinned to one thread (the default) or left to BLAS "
                  "(`FICTLOAD_THREADS=0`).", "",
                  "| task | solver | threads | alone | beside a busy process | slow-down | "
                  "same iterations and cost |", "|---|---|---|---|---|---|---|"]
        for task, solvers in data["under_load"].items():
            for label, modes in solvers.items():
                for mode, e in modes.items():
                    lines.append(f"| {task} | {label} | {mode} | {e['quiet_s']:.3f} | "
                                 f"{e['busy_s']:.3f} | {e['busy_s'] / e['quiet_s']:.2f}x | "
                                 f"{'yes' if e['same_result'] else 'no'} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Command line of ``scripts/bench_planner.py``."""
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--slow-repeats", type=int, default=1,
                        help="repeats of the human cases")
    parser.add_argument("--chains", default="10", help="planar chain lengths, e.g. 5,10")
    parser.add_argument("--tasks", default=None,
                        help="comma-separated task labels (default: all): "
                        + ", ".join(label for label, _ in PAPER_TASKS))
    parser.add_argument("--e2e", default="3R 1 N,human energy",
                        help="tasks timed end to end ('' for none)")
    parser.add_argument("--e2e-repeats", type=int, default=3)
    parser.add_argument("--no-load", action="store_true", help="skip the busy-process pass")
    parser.add_argument("--ipopt-max-iter", type=int, default=3000)
    parser.add_argument("--output", default=None, help="record folder (default benchmarks/)")
    parser.add_argument("--name", default="planner", help="record name")
    parser.add_argument("--markdown-only", action="store_true",
                        help="only regenerate the .md from the record's .json")
    args = parser.parse_args(argv)
    folder = Path(args.output) if args.output else record.RECORDS
    if args.markdown_only:
        data = json.loads((folder / f"{args.name}.json").read_text())
        record.write(args.name, data, markdown(data), folder)
        print(markdown(data))
        return
    data = run(repeats=args.repeats, slow_repeats=args.slow_repeats,
               chains=[int(c) for c in args.chains.split(",") if c],
               tasks=args.tasks.split(",") if args.tasks else None,
               ipopt_max_iter=args.ipopt_max_iter,
               e2e_tasks=[t for t in args.e2e.split(",") if t], e2e_repeats=args.e2e_repeats,
               e2e_slow_repeats=args.slow_repeats, load=not args.no_load)
    text = markdown(data)
    paths = record.write(args.name, data, text, folder)
    print(text)
    print("wrote " + ", ".join(map(str, paths)))
