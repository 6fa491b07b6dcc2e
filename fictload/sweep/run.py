"""Running a sweep: validate every case, plan them in processes or on Dask, collect rows."""

from __future__ import annotations

import json
import math
import os
import re
import sys
import threading
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import FictloadError, FileError, SweepError, TaskError
from ..files import check_writable, read_structured_file, write_text_atomic
from .grammar import SweepParameter, case_label, expand_cases, parse_sets
from .report import plot_sweep, summary_table

_FORCES = ("fx", "fy", "fz")
_MOMENTS = ("mx", "my", "mz")
CONNECT_TIMEOUT = 10.0  # [s] to reach a Dask scheduler
_PLOT_LOCK = threading.Lock()  # pyplot is not thread-safe (Dask workers with threads)


def case_folder(index: int, count: int) -> str:
    """Folder name of case ``index`` of ``count``: ``case_007`` (wider for > 1000)."""
    return f"case_{index:0{max(3, len(str(count - 1)))}d}"


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def run_case(index: int, mapping: Mapping[str, Any], base: str, outdir: str,
             options: Mapping[str, Any]) -> dict[str, Any]:
    """Plan one case and write its outputs into ``outdir`` (the case folder).

    Top-level and picklable: the process pool and Dask workers both call it.

    Args:
        index: Case number.
        mapping: The case's task mapping.
        base: Folder that relative paths in the task are relative to.
        outdir: The case's output folder (created).
        options: ``solver`` (``None`` or a name), ``plots`` (bool), ``check_first``
            (bool), ``source`` (the task file, for messages).

    Returns:
        A small summary: ``case``, ``status``, ``message``, ``cost``, ``iterations``,
        ``wall_time_s``, ``setup_time_s``, ``peak_tau``, ``peak_force``, ``peak_moment``
        (dicts by joint), ``margin``, ``error``, ``elapsed_s``. Never raises for a failing
        plan: the exception becomes ``status = "error"``.
    """
    started = time.perf_counter()
    row: dict[str, Any] = {"case": index, "status": "error", "message": "", "cost": None,
                           "iterations": None, "wall_time_s": None, "setup_time_s": None,
                           "peak_tau": {}, "peak_force": {}, "peak_moment": {},
                           "margin": None, "error": ""}
    folder = Path(outdir)
    try:
        from ..planning.outputs import report_times, write_outputs
        from ..planning.planner import plan
        from ..planning.task import task_from_dict

        task = task_from_dict(mapping, Path(base), str(options.get("source", "<task>")))
        # The margin column is the best static margin: the searching screen.
        result = plan(task, progress=None, check_first=bool(options.get("check_first", True)),
                      solver=options.get("solver"), screen="full")
        row.update(status=result.status, message=result.message,
                   cost=_finite(result.cost), iterations=int(result.iterations),
                   wall_time_s=float(result.wall_time), setup_time_s=float(result.setup_time))
        if result.diagnosis is not None:
            row["margin"] = float(result.diagnosis.margins[result.diagnosis.worst])
        if not (result.status == "infeasible" and result.iterations == 0):
            row.update(_peaks(result, report_times(result)[0]))
        plots = bool(options.get("plots", True))
        if plots:
            with _PLOT_LOCK:
                write_outputs(result, folder, plots=True)
        else:
            write_outputs(result, folder, plots=False)
        if result.status != "optimal":
            row["error"] = result.message
    except Exception as exc:  # a failing case is reported, never fatal to the sweep
        row.update(status="error", message=f"{type(exc).__name__}: {exc}")
        row["error"] = row["message"]
        folder.mkdir(parents=True, exist_ok=True)
        write_text_atomic(folder / "error.txt", traceback.format_exc())
    row["elapsed_s"] = time.perf_counter() - started
    return row


def _peaks(result: Any, times: Any) -> dict[str, dict[str, float]]:
    import numpy as np

    robot = result.robot
    tau = result.torques(times)
    peak_tau = {robot.names[i]: float(np.abs(tau[:, i]).max()) for i in robot.real_indices}
    force: dict[str, float] = {}
    moment: dict[str, float] = {}
    if robot.fictitious:
        for joint, loads in result.constraint_loads(times).items():
            for names, out in ((_FORCES, force), (_MOMENTS, moment)):
                cols = [k for k, c in enumerate(loads.components) if c in names]
                if cols:
                    out[joint] = float(np.linalg.norm(loads.values[:, cols], axis=1).max())
    return {"peak_tau": peak_tau, "peak_force": force, "peak_moment": moment}


@dataclass(frozen=True)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes:
        parameters: The swept parameters.
        rows: One summary per case, in case order: :func:`run_case`'s dict plus
            ``values`` (swept values by path) and ``folder``.
        failed: The rows whose status is not ``optimal``.
        outdir: The output folder.
        summary_csv: ``OUTDIR/summary.csv``.
        cases_json: ``OUTDIR/cases.json``.
        plot: ``OUTDIR/sweep.png``, or ``None`` without plots.
        files: The sweep-level files written (not the case folders' contents).
    """

    parameters: tuple[SweepParameter, ...]
    rows: tuple[dict[str, Any], ...]
    failed: tuple[dict[str, Any], ...]
    outdir: Path
    summary_csv: Path
    cases_json: Path
    plot: Path | None = None
    files: tuple[Path, ...] = field(default=())

    @property
    def exit_code(self) -> int:
        """0 if every case is optimal, else 1."""
        return 1 if self.failed else 0


def validate_cases(cases: Sequence[tuple[dict[str, Any], dict[str, Any]]], base: Path,
                   source: str) -> None:
    """Validate every case as ``plan`` would before it solves: fields, names and sizes
    against the model, the transcription, and that the path is within reach.

    The reach check (the initial guess's inverse kinematics along the path) runs once per
    distinct geometry (model, end effector, path, samples, guess), not once per case: a
    sweep over loads or limits pays for it once.

    Raises:
        TaskError: One line naming the case, its values and the field.
    """
    from ..planning.guess import initial_guess
    from ..planning.planner import check_task, effort_limits
    from ..planning.task import check_constraint_load_fields, task_from_dict, task_models
    from ..planning.transcription import Transcription

    models: dict[tuple[Any, ...], Any] = {}
    reached: set[tuple[Any, ...]] = set()
    for index, (values, mapping) in enumerate(cases):
        try:
            task = task_from_dict(mapping, base, source)
            key = (task.model, task.fictitious, task.lock, task.keep, task.gravity)
            if key not in models:
                models[key] = task_models(task)[0]
            robot = models[key]
            check_constraint_load_fields(task, robot)
            check_task(task, robot)
            # What plan() builds before it solves: the transcription checks the rest
            # (constraint-load rows, maintenance heat sizes, ...).
            effort = effort_limits(task, robot)
            transcription = Transcription(task, robot, effort)
            geometry = (key, task.end_effector, task.point, task.samples, task.quadrature,
                        task.degree, task.control_points, task.rest_to_rest,
                        None if task.path is None else (task.path.points.tobytes(),
                                                        task.path.timing),
                        json.dumps(task.initial_guess, sort_keys=True))
            if geometry not in reached:
                initial_guess(task, robot, effort, transcription)
                reached.add(geometry)
        except FictloadError as exc:
            raise TaskError(f"case {index} ({case_label(values)}): {exc}",
                            source=exc.source, field=exc.field) from None


def _executor_rows(jobs: list[tuple[Any, ...]], workers: int,
                   done: Callable[[int, dict[str, Any]], None]) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if workers == 1:
        for job in jobs:
            done(job[0], run_case(*job))
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(run_case, *job): job[0] for job in jobs}
        try:
            for future in as_completed(futures):
                done(futures[future], _future_row(futures[future], future))
        except BaseException:
            for future in futures:
                future.cancel()
            raise


_ADDRESS = re.compile(r"((tcp|tls|ws|wss|ucx)://)?(\[[0-9a-fA-F:.]+\]|[^:/\[\]\s]+):(\d+)")


def connect(scheduler: Any, timeout: float | None = None) -> Any:
    """A ``dask.distributed.Client`` for ``scheduler``, checked before anything runs.

    Args:
        scheduler: ``tcp://host:port`` (or tls, ws, wss, ucx; ``host:port`` means tcp),
            or anything ``Client`` accepts (a ``LocalCluster``).
        timeout: Seconds to wait for the scheduler [s] (default ``CONNECT_TIMEOUT``).

    Raises:
        SweepError: A malformed address (at once) or an unreachable scheduler.
    """
    if isinstance(scheduler, str):
        match = _ADDRESS.fullmatch(scheduler.strip())
        if match is None or not 0 < int(match.group(4)) < 65536:
            raise SweepError(f"--scheduler {scheduler!r}: expected an address like "
                             "tcp://host:8786 or host:8786 (scheme tcp, tls, ws, wss or "
                             "ucx; port 1-65535)")
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dependency declared
        raise SweepError(f"--scheduler needs dask.distributed ({exc})") from None
    try:
        return Client(scheduler, timeout=timeout or CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"cannot connect to the Dask scheduler {scheduler}: "
                         f"{' '.join(str(exc).split())}") from None


def _dask_rows(jobs: list[tuple[Any, ...]], client: Any,
               done: Callable[[int, dict[str, Any]], None]) -> None:
    from dask.distributed import as_completed

    with client:
        token = f"{os.getpid()}-{time.time_ns()}"
        futures = {client.submit(run_case, *job, key=f"fictload-case-{job[0]}-{token}",
                                 pure=False): job[0] for job in jobs}
        try:
            for future in as_completed(list(futures), loop=client.loop):
                done(futures[future], _future_row(futures[future], future))
        except BaseException:
            client.cancel(list(futures))
            raise


def _future_row(index: int, future: Any) -> dict[str, Any]:
    try:
        return future.result()
    except Exception as exc:  # worker crash, lost worker, unpicklable result ...
        message = f"{type(exc).__name__}: {exc}"
        if type(exc).__name__ == "BrokenProcessPool":
            message += (" (a worker died; from a script, call run_sweep under "
                        "if __name__ == '__main__':)")
        return {"case": index, "status": "error", "message": message, "error": message,
                "cost": None, "iterations": None, "wall_time_s": None, "setup_time_s": None,
                "peak_tau": {}, "peak_force": {}, "peak_moment": {}, "margin": None}


def run_sweep(task_path: str | Path, sets: Sequence[str | SweepParameter],
              outdir: str | Path, workers: int | None = None, scheduler: Any = None,
              solver: str | None = None, plots: bool = True, progress: bool = True,
              combine: str = "product", check_first: bool = True) -> SweepResult:
    """Plan every case of a sweep and write the outputs.

    Args:
        task_path: The task file (YAML or JSON).
        sets: ``PATH=VALUES`` strings or :class:`SweepParameter`.
        outdir: Output folder (created).
        workers: Local processes (default ``os.cpu_count()``; 1 runs in this process).
            Ignored with ``scheduler``.
        scheduler: Dask scheduler address (``tcp://host:port``) or anything
            ``dask.distributed.Client`` accepts (e.g. a ``LocalCluster``).
        solver: Override every case's solver (``sqp`` or ``slsqp``).
        plots: Write per-case PNGs and ``sweep.png``.
        progress: Show a tqdm bar on stderr.
        combine: ``product`` or ``zip``.
        check_first: Run the static feasibility check before optimising.

    Returns:
        The :class:`SweepResult` (failed cases included, never dropped).

    Raises:
        TaskError: Bad --set or an invalid case (nothing is run).
        SweepError: Bad output folder or scheduler.
    """
    task_path = Path(task_path)
    try:
        data = read_structured_file(task_path)
    except FileError as exc:
        raise TaskError(str(exc), source=exc.source) from None
    if not isinstance(data, dict):
        raise TaskError(f"{task_path}: expected a mapping of task fields",
                        source=str(task_path))
    if solver is not None and solver not in ("sqp", "slsqp"):
        raise SweepError(f"solver: expected sqp or slsqp, got {solver!r}")
    if workers is not None and workers < 1:
        raise SweepError(f"workers: expected an integer >= 1, got {workers}")
    params = tuple(parse_sets(sets))
    cases = expand_cases(data, params, combine)
    base = task_path.parent.resolve()
    if progress:  # the reach check can take seconds on large models
        print(f"sweep: validating {len(cases)} cases (fields, model, transcription, reach)",
              file=sys.stderr, flush=True)
    validate_cases(cases, base, str(task_path))

    outdir = Path(outdir)
    try:
        check_writable(outdir, folder=True)
    except FileError as exc:
        raise SweepError(str(exc), source=exc.source) from None
    # Connected before OUTDIR is touched: an unreachable cluster leaves nothing behind.
    client = connect(scheduler) if scheduler is not None else None
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        if client is not None:
            client.close()
        raise SweepError(f"{outdir}: cannot create the folder ({exc.strerror})") from None
    root = outdir.resolve()
    folders = [case_folder(i, len(cases)) for i in range(len(cases))]
    cases_json = outdir / "cases.json"
    write_text_atomic(cases_json, json.dumps({
        "task": str(task_path.resolve()), "combine": combine,
        "parameters": [p.path for p in params],
        "cases": [{"case": i, "folder": folders[i], "values": values}
                  for i, (values, _) in enumerate(cases)]}, indent=2) + "\n")

    options = {"solver": solver, "plots": plots, "check_first": check_first,
               "source": str(task_path)}
    jobs = [(i, mapping, str(base), str(root / folders[i]), options)
            for i, (_, mapping) in enumerate(cases)]
    rows: dict[int, dict[str, Any]] = {}
    from tqdm import tqdm

    with tqdm(total=len(jobs), desc="sweep", unit="case", file=sys.stderr,
              disable=not progress, dynamic_ncols=True) as bar:
        def done(index: int, row: dict[str, Any]) -> None:
            rows[index] = row
            bar.update(1)
            bad = sum(r["status"] != "optimal" for r in rows.values())
            bar.set_postfix_str(f"{bad} not optimal" if bad else "all optimal")

        if client is not None:
            _dask_rows(jobs, client, done)
        else:
            count = min(workers or os.cpu_count() or 1, len(jobs))
            _executor_rows(jobs, count, done)

    ordered = []
    for i, (values, _) in enumerate(cases):
        row = dict(rows[i])
        row.update(values=values, folder=folders[i])
        ordered.append(row)
    summary_csv = outdir / "summary.csv"
    write_text_atomic(summary_csv, summary_table(ordered, params))
    files = [cases_json, summary_csv]
    plot = None
    if plots:
        plot = plot_sweep(ordered, params, outdir / "sweep.png")
        files.append(plot)
    return SweepResult(parameters=params, rows=tuple(ordered),
                       failed=tuple(r for r in ordered if r["status"] != "optimal"),
                       outdir=outdir, summary_csv=summary_csv, cases_json=cases_json,
                       plot=plot, files=tuple(files))
