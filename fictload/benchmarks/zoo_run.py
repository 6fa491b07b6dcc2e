"""Run the zoo: every task planned by every solver through :func:`fictload.plan`, each
solve in its own process with a wall-time deadline.

One process per (task, solver) is what a user waits for: ``python -m
fictload.benchmarks.zoo_run TASK SOLVER OUT`` imports fictload, plans the task with
``plan(task, solver=SOLVER)`` (the screen, the multi-start, the solve, the phase-1 and
restarts, exactly as ``fictload plan`` does) and writes what happened to ``OUT`` (JSON):
the status and message, the cost, iterations, the setup and solve times the result
reports, the imports and the whole process (measured here), the largest violation found
by the zoo's own re-check (:mod:`fictload.benchmarks.zoo_check`), and the ProxSuite
iterations of every QP the SQP solved (counted by wrapping
:meth:`fictload.solvers.qp.DenseQP.solve` in that process: the solvers do not report
per-QP counts in their results, only their sum per major iteration). A process still
running at the deadline is killed and recorded as ``timeout``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

#: Wall-time deadline of one plan [s] (a process past it is killed: ``timeout``).
DEADLINE = 60.0
SOLVERS = ("sqp", "slsqp", "ipopt")


def _count_qps() -> list[int]:
    """Record ProxSuite iterations of every top-level :meth:`DenseQP.solve` call (the
    reduced QP of a tied problem is the same QP: counted once, by its outer call)."""
    from ..solvers import qp

    counts: list[int] = []
    depth = [0]
    original = qp.DenseQP.solve

    def solve(self, *args, **kwargs):
        depth[0] += 1
        try:
            result = original(self, *args, **kwargs)
        finally:
            depth[0] -= 1
        if depth[0] == 0:
            counts.append(int(result.iterations))
        return result

    qp.DenseQP.solve = solve
    return counts


def worker(task_file: str, solver: str, out: str) -> None:
    """Plan one task with one solver and write the outcome (see the module docstring)."""
    started = time.perf_counter()
    import numpy as np

    from ..exceptions import FictloadError
    from ..planning.planner import effort_limits, plan
    from ..planning.task import load_task
    from .zoo_check import recheck

    imported = time.perf_counter() - started
    counts = _count_qps()
    last = [time.perf_counter()]

    def progress(line: str) -> None:
        now = time.perf_counter()
        if now - last[0] >= 1.0:  # at most a line a second
            last[0] = now
            print(f"{now - started:6.1f} s {line}", flush=True)

    record: dict[str, Any] = {"solver": solver, "import_s": imported}
    planning = time.perf_counter()
    try:
        task = load_task(task_file)
        result = plan(task, progress=progress, solver=solver)
    except FictloadError as exc:
        # Refused at setup (no solver iteration): the time to the refusal is setup.
        record.update(status="rejected", message=str(exc).splitlines()[0],
                      error=type(exc).__name__, setup_s=time.perf_counter() - planning,
                      solve_s=0.0)
    else:
        effort = effort_limits(result.task, result.robot)
        check = recheck(result.task, result.robot, result.control_points, effort)
        steps = [info.qp_iterations for info in result.solution.history] \
            if result.solution is not None and result.solution.history and \
            hasattr(result.solution.history[0], "qp_iterations") else []
        record.update(
            status=result.status, message=result.message,
            cost=float(result.cost) if np.isfinite(result.cost) else None,
            iterations=int(result.iterations), setup_s=float(result.setup_time),
            solve_s=float(result.wall_time), seed_solve_s=float(result.seed_solve_time),
            seed=result.seed, recheck=check, violation=check["max"],
            solver_violation=max((float(v["max"]) for v in result.violations.values()),
                                 default=0.0),
            largest_step_qp_iterations=max(steps, default=None))
    record.update(qps=len(counts), qp_iterations=sum(counts),
                  largest_qp_iterations=max(counts, default=None),
                  qps_over_1000=sum(c > 1000 for c in counts),
                  in_process_s=time.perf_counter() - started)
    Path(out).write_text(json.dumps(record, indent=1) + "\n")


def run_one(task_file: Path, solver: str, deadline: float = DEADLINE,
            progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """One worker process; its record plus ``process_s`` (the whole process's wall time,
    interpreter start and imports included), or a ``timeout`` / ``crashed`` record."""
    out = task_file.with_suffix(f".{solver}.json")
    out.unlink(missing_ok=True)
    command = [sys.executable, "-m", "fictload.benchmarks.zoo_run", str(task_file), solver,
               str(out)]
    started = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, start_new_session=True)
    tail: list[str] = []

    def relay() -> None:
        for line in process.stdout:
            tail[:] = ([*tail, line.rstrip()])[-20:]
            if progress:
                progress(line.rstrip())

    reader = threading.Thread(target=relay, daemon=True)
    reader.start()
    try:
        process.wait(timeout=deadline)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, 9)
        process.wait()
        reader.join(1.0)
        return {"solver": solver, "status": "timeout", "process_s": deadline,
                "message": f"killed at the {deadline:g} s deadline"}
    reader.join(1.0)
    elapsed = time.perf_counter() - started
    if process.returncode != 0 or not out.exists():
        return {"solver": solver, "status": "crashed", "process_s": elapsed,
                "message": " | ".join(tail[-3:]) or f"exit code {process.returncode}"}
    record = json.loads(out.read_text())
    record["process_s"] = elapsed
    return record


def run(tasks: Sequence[Any], solvers: Sequence[str] = SOLVERS, deadline: float = DEADLINE,
        jobs: int = 1, progress: Callable[[str], None] = print) -> dict[str, dict[str, Any]]:
    """Every task (:class:`~fictload.benchmarks.zoo.ZooTask`) with every solver, solvers
    interleaved per task; ``jobs`` tasks at a time (1: the times are not disturbed by
    each other; more only on an idle machine with that many cores).

    Returns:
        Task name -> solver -> record (:func:`run_one`).
    """
    from concurrent.futures import ThreadPoolExecutor

    results: dict[str, dict[str, Any]] = {t.name: {} for t in tasks}
    total = len(tasks) * len(solvers)
    done = [0]
    lock = threading.Lock()

    def one(task) -> None:
        for solver in solvers:
            def say(line: str, task=task, solver=solver) -> None:
                progress(f"  {task.name} {solver}: {line}")

            record = run_one(task.task_file, solver, deadline, say)
            with lock:
                results[task.name][solver] = record
                done[0] += 1
                cost = record.get("cost")
                progress(f"[{done[0]}/{total}] {task.name} ({task.verdict}) {solver}: "
                         f"{record['status']}"
                         + (f", cost {cost:.8g}" if cost is not None else "")
                         + (f", solve {record['solve_s']:.2f} s" if "solve_s" in record else "")
                         + f", process {record['process_s']:.2f} s"
                         + (f", re-checked violation {record['violation']:.2g}"
                            if record.get("violation") is not None else "")
                         + (f", largest QP {record['largest_qp_iterations']} it."
                            if record.get("largest_qp_iterations") else ""))

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        list(pool.map(one, tasks))
    return results


if __name__ == "__main__":
    worker(*sys.argv[1:4])


def benchmark(solvers: Sequence[str] = SOLVERS, only: Sequence[int] | None = None,
              seed: int | None = None, count: int | None = None,
              deadline: float = DEADLINE, jobs: int = 1, folder: Path | None = None,
              progress: Callable[[str], None] = print) -> dict[str, Any]:
    """Generate the set (into ``folder``, or a temporary folder), run it, judge it.

    Returns:
        The record: header (date, commit, machine, versions), the set's parameters,
        ``tasks`` (:meth:`ZooTask.as_dict`), ``results`` and ``summary``
        (:func:`fictload.benchmarks.zoo_report.summarise`).
    """
    import tempfile

    from . import record, zoo, zoo_report

    seed = zoo.SEED if seed is None else seed
    count = zoo.COUNT if count is None else count
    head = record.header()  # before the run: the load average it started in
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(folder) if folder is not None else Path(tmp)
        started = time.perf_counter()
        tasks = list(zoo.generate(where, seed=seed, count=count, only=only,
                                  progress=progress))
        zoo.write_manifest(tasks, where)
        progress(f"generated {len(tasks)} tasks in {time.perf_counter() - started:.1f} s "
                 f"({where})")
        results = run(tasks, solvers, deadline, jobs, progress)
    summaries = [t.as_dict() for t in tasks]
    data = {**head, "seed": seed, "count": count, "deadline_s": deadline,
            "max_iter": zoo.MAX_ITER, "jobs": jobs, "solvers": list(solvers),
            "tasks": summaries, "results": results}
    data["summary"] = zoo_report.summarise(summaries, results, solvers, deadline)
    return data


def _indices(text: str | None, count: int) -> list[int] | None:
    """``--only``: comma-separated indices or ranges (``0,3,10-12``)."""
    if not text:
        return None
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
    bad = [i for i in out if not 0 <= i < count]
    if bad:
        raise SystemExit(f"--only: task indices must be 0 to {count - 1}, got {bad}")
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Command line of ``scripts/bench_zoo.py``."""
    import argparse

    from . import record, zoo, zoo_report

    parser = argparse.ArgumentParser(
        description="The zoo: generated planning tasks, solved by every solver "
                    "(docs/benchmarks-zoo.md).")
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help="comma-separated: sqp, slsqp, ipopt (default: all three)")
    parser.add_argument("--only", default=None,
                        help="task indices, e.g. 0,3,10-12 (default: every task)")
    parser.add_argument("--subset", type=int, default=None,
                        help="only every k-th task (a quick look at the set)")
    parser.add_argument("--seed", type=int, default=zoo.SEED)
    parser.add_argument("--count", type=int, default=zoo.COUNT)
    parser.add_argument("--deadline", type=float, default=DEADLINE,
                        help="wall-time deadline of one plan [s]")
    parser.add_argument("--jobs", type=int, default=1,
                        help="tasks at a time (default 1: on a shared machine more "
                             "disturb the times)")
    parser.add_argument("--tasks-dir", default=None,
                        help="keep the generated DH tables and task files here")
    parser.add_argument("-o", "--output", default=None,
                        help="record folder (default benchmarks/)")
    parser.add_argument("--name", default="zoo", help="record name (default zoo)")
    parser.add_argument("--title", default="Zoo benchmark")
    parser.add_argument("--markdown-only", action="store_true",
                        help="only regenerate the .md from the record's .json")
    args = parser.parse_args(argv)
    folder = Path(args.output) if args.output else record.RECORDS
    if args.markdown_only:
        data = json.loads((folder / f"{args.name}.json").read_text())
        record.write(args.name, data, zoo_report.markdown(data, args.title), folder)
        return
    solvers = [s for s in args.solvers.split(",") if s]
    unknown = [s for s in solvers if s not in SOLVERS]
    if unknown:
        raise SystemExit(f"--solvers: unknown {unknown}; expected some of {SOLVERS}")
    only = _indices(args.only, args.count)
    if args.subset:
        only = [i for i in (only or range(args.count)) if i % args.subset == 0]
    data = benchmark(solvers, only, args.seed, args.count, args.deadline, args.jobs,
                     Path(args.tasks_dir) if args.tasks_dir else None)
    text = zoo_report.markdown(data, args.title)
    paths = record.write(args.name, data, text, folder)
    print(text.split("## Wrong verdicts")[0])
    print("wrote " + ", ".join(map(str, paths)))
