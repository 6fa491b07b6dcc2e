"""Run the zoo: every task planned by every solver through :func:`fictload.plan`, with a
wall-time deadline per plan.

The plans run in worker processes (``python -m fictload.benchmarks.zoo_run``), one plan
at a time each: a worker imports fictload (and CasADi) once, then for each job plans the
task with ``plan(task, solver=SOLVER)`` (the screen, the multi-start, the solve, the
phase-1 and restarts, exactly as ``fictload plan`` does) and writes what happened: the
status and message, the cost, iterations, the setup and solve times the result reports,
the largest violation found by the zoo's own re-check
(:mod:`fictload.benchmarks.zoo_check`), and the ProxSuite iterations of every QP the SQP
solved (counted by wrapping :meth:`fictload.solvers.qp.DenseQP.solve` in the worker: the
solvers' results report only their sum per major iteration). A worker still busy at the
deadline is killed (the plan is recorded as ``timeout``) and a fresh one started.
*process* estimates what one ``fictload plan`` process costs a user: the worker's start
(interpreter and imports, timed once per worker) plus the job's time in the worker.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

#: Wall-time deadline of one plan [s] (a worker past it is killed: ``timeout``).
DEADLINE = 60.0
SOLVERS = ("sqp", "slsqp", "ipopt")


def _count_qps() -> list[int]:
    """Record ProxSuite iterations of every top-level :meth:`DenseQP.solve` call (the
    reduced QP of a tied problem is the same QP: counted once, by its outer call); the
    list is emptied by the caller between jobs."""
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


def _plan_one(task_file: str, solver: str, counts: list[int],
              say: Callable[[str], None]) -> dict[str, Any]:
    """Plan one task with one solver; the record (see the module docstring)."""
    import numpy as np

    from ..exceptions import FictloadError
    from ..planning.planner import effort_limits, plan
    from ..planning.task import load_task
    from .zoo_check import recheck

    counts.clear()
    started = time.perf_counter()
    last = [started]

    def progress(line: str) -> None:
        now = time.perf_counter()
        if now - last[0] >= 1.0:  # at most a line a second
            last[0] = now
            say(f"{now - started:6.1f} s {line}")

    record: dict[str, Any] = {"solver": solver}
    try:
        task = load_task(task_file)
        result = plan(task, progress=progress, solver=solver)
    except FictloadError as exc:
        # Refused at setup (no solver iteration): the time to the refusal is setup.
        record.update(status="rejected", message=str(exc).splitlines()[0],
                      error=type(exc).__name__, setup_s=time.perf_counter() - started,
                      solve_s=0.0)
    else:
        effort = effort_limits(result.task, result.robot)
        check = recheck(result.task, result.robot, result.control_points, effort)
        history = result.solution.history if result.solution is not None else ()
        steps = [getattr(info, "qp_iterations", 0) for info in history]
        # What the solver itself reports per QP, where it does (the final solve only).
        reported = [info.qp_largest for info in history if hasattr(info, "qp_largest")]
        record.update(
            status=result.status, message=result.message,
            cost=float(result.cost) if np.isfinite(result.cost) else None,
            iterations=int(result.iterations), setup_s=float(result.setup_time),
            solve_s=float(result.wall_time), seed_solve_s=float(result.seed_solve_time),
            seed=result.seed, recheck=check, violation=check["max"],
            solver_violation=max((float(v["max"]) for v in result.violations.values()),
                                 default=0.0),
            largest_step_qp_iterations=max(steps, default=None),
            reported_largest_qp_iterations=max(reported, default=None))
    record.update(qps=len(counts), qp_iterations=sum(counts),
                  largest_qp_iterations=max(counts, default=None),
                  qps_over_1000=sum(c > 1000 for c in counts),
                  in_worker_s=time.perf_counter() - started)
    return record


def serve() -> None:
    """The worker: one JSON job per stdin line (``task``, ``solver``, ``out``); prints
    ``ready``, ``progress <line>`` and ``done`` lines."""
    started = time.perf_counter()
    import fictload.planning.planner  # noqa: F401  (what a plan process imports)

    with contextlib.suppress(ImportError):
        import casadi  # noqa: F401  (imported by the first IPOPT plan otherwise)
    counts = _count_qps()
    print(f"ready {time.perf_counter() - started:.6f}", flush=True)
    for line in sys.stdin:
        job = json.loads(line)
        record = _plan_one(job["task"], job["solver"], counts,
                           lambda text: print(f"progress {text}", flush=True))
        Path(job["out"]).write_text(json.dumps(record, indent=1) + "\n")
        print("done", flush=True)


class _Worker:
    """A worker process and the lines it prints."""

    def __init__(self) -> None:
        started = time.perf_counter()
        self.process = subprocess.Popen(
            [sys.executable, "-m", "fictload.benchmarks.zoo_run"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            start_new_session=True)
        self.lines: queue.Queue[str | None] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        self.tail: list[str] = []
        line = self._next(300.0)
        if line is None or not line.startswith("ready"):
            self.kill()
            raise RuntimeError(f"zoo worker did not start: {line!r} {self.tail[-3:]}")
        self.import_s = float(line.split()[1])
        self.startup_s = time.perf_counter() - started

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def _next(self, timeout: float) -> str | None:
        line = self.lines.get(timeout=max(timeout, 0.0))
        if line is not None:
            self.tail = [*self.tail, line][-20:]
        return line

    def kill(self) -> None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, 9)
        self.process.wait()

    def job(self, task_file: Path, solver: str, deadline: float,
            progress: Callable[[str], None] | None) -> dict[str, Any]:
        out = task_file.with_suffix(f".{solver}.json")
        out.unlink(missing_ok=True)
        self.process.stdin.write(json.dumps({"task": str(task_file), "solver": solver,
                                             "out": str(out)}) + "\n")
        self.process.stdin.flush()
        end = time.perf_counter() + deadline
        while True:
            try:
                line = self._next(end - time.perf_counter())
            except queue.Empty:
                raise TimeoutError from None
            if line is None:
                raise RuntimeError(" | ".join(self.tail[-3:]) or "the worker died")
            if line == "done":
                record = json.loads(out.read_text())
                record["process_s"] = self.startup_s + record["in_worker_s"]
                record["import_s"] = self.import_s
                return record
            if progress and line.startswith("progress "):
                progress(line[len("progress "):])


def run_one(worker: _Worker | None, task_file: Path, solver: str, deadline: float,
            progress: Callable[[str], None] | None = None
            ) -> tuple[_Worker | None, dict[str, Any]]:
    """One plan in ``worker`` (started if None); the worker to use next (None after a
    kill) and the record, or a ``timeout`` / ``crashed`` record."""
    worker = worker or _Worker()
    try:
        return worker, worker.job(task_file, solver, deadline, progress)
    except TimeoutError:
        worker.kill()
        return None, {"solver": solver, "status": "timeout", "process_s": deadline,
                      "message": f"killed at the {deadline:g} s deadline"}
    except RuntimeError as exc:
        worker.kill()
        return None, {"solver": solver, "status": "crashed", "message": str(exc)}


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

    local = threading.local()

    def one(task) -> None:
        for solver in solvers:
            def say(line: str, task=task, solver=solver) -> None:
                progress(f"  {task.name} {solver}: {line}")

            local.worker, record = run_one(getattr(local, "worker", None), task.task_file,
                                           solver, deadline, say)
            with lock:
                results[task.name][solver] = record
                done[0] += 1
                cost = record.get("cost")
                progress(f"[{done[0]}/{total}] {task.name} ({task.verdict}) {solver}: "
                         f"{record['status']}"
                         + (f", cost {cost:.8g}" if cost is not None else "")
                         + (f", solve {record['solve_s']:.2f} s" if "solve_s" in record else "")
                         + (f", process {record['process_s']:.2f} s"
                            if "process_s" in record else "")
                         + (f", re-checked violation {record['violation']:.2g}"
                            if record.get("violation") is not None else "")
                         + (f", largest QP {record['largest_qp_iterations']} it."
                            if record.get("largest_qp_iterations") else ""))
        workers.append(getattr(local, "worker", None))

    workers: list[_Worker | None] = []
    try:
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            list(pool.map(one, tasks))
    finally:
        for worker in workers:
            if worker is not None:
                worker.kill()
    return results


if __name__ == "__main__":
    serve()


def benchmark(solvers: Sequence[str] = SOLVERS, only: Sequence[int] | None = None,
              seed: int | None = None, count: int | None = None,
              deadline: float = DEADLINE, jobs: int = 1, folder: Path | None = None,
              reuse: bool = False,
              progress: Callable[[str], None] = print) -> dict[str, Any]:
    """Generate the set (into ``folder``, or a temporary folder), run it, judge it.

    With ``reuse``, the tasks ``folder``'s manifest lists are planned instead (checked
    against their digests; ``only`` still picks indices among them).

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
        if reuse:
            tasks = [t for t in zoo.read_manifest(where)
                     if only is None or int(t.name[1:3]) in only]
            progress(f"read {len(tasks)} tasks from {where}")
        else:
            tasks = list(zoo.generate(where, seed=seed, count=count, only=only,
                                      progress=progress))
            zoo.write_manifest(tasks, where)
            progress(f"generated {len(tasks)} tasks in {time.perf_counter() - started:.1f} "
                     f"s ({where})")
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


def _judged(path: Path) -> dict[str, Any]:
    """A record read back, its summary recomputed by today's rules (the same for every
    record a report compares)."""
    from . import zoo_report

    data = json.loads(path.read_text())
    data["summary"] = zoo_report.summarise(data["tasks"], data["results"], data["solvers"],
                                           data["deadline_s"])
    return data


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
    parser.add_argument("--reuse", action="store_true",
                        help="plan the tasks already in --tasks-dir (its manifest) instead "
                             "of generating them again")
    parser.add_argument("-o", "--output", default=None,
                        help="record folder (default benchmarks/)")
    parser.add_argument("--name", default="zoo", help="record name (default zoo)")
    parser.add_argument("--title", default="Zoo benchmark")
    parser.add_argument("--before", default=None,
                        help="name of an earlier record in the same folder (e.g. "
                             "zoo-before) whose per-solver table the report repeats")
    parser.add_argument("--markdown-only", action="store_true",
                        help="only regenerate the .md from the record's .json")
    args = parser.parse_args(argv)
    folder = Path(args.output) if args.output else record.RECORDS
    before = _judged(folder / f"{args.before}.json") if args.before else None
    if args.markdown_only:
        data = _judged(folder / f"{args.name}.json")
        record.write(args.name, data, zoo_report.markdown(data, args.title, before), folder)
        return
    solvers = [s for s in args.solvers.split(",") if s]
    unknown = [s for s in solvers if s not in SOLVERS]
    if unknown:
        raise SystemExit(f"--solvers: unknown {unknown}; expected some of {SOLVERS}")
    only = _indices(args.only, args.count)
    if args.subset:
        only = [i for i in (only or range(args.count)) if i % args.subset == 0]
    if args.reuse and not args.tasks_dir:
        raise SystemExit("--reuse needs --tasks-dir")
    data = benchmark(solvers, only, args.seed, args.count, args.deadline, args.jobs,
                     Path(args.tasks_dir) if args.tasks_dir else None, args.reuse)
    text = zoo_report.markdown(data, args.title, before)
    paths = record.write(args.name, data, text, folder)
    print(text.split("## Wrong verdicts")[0])
    print("wrote " + ", ".join(map(str, paths)))
