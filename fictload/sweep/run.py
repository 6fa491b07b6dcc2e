"""Running a sweep: validate every case, plan them (in this process, on a local Dask
cluster or a remote one), bring each case's outputs back as data and write OUTDIR here."""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import socket
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import FictloadError, FileError, SweepError, SweepStopped, TaskError
from ..files import check_writable, read_structured_file
from .cluster import (
    EXTRA,
    WAIT_WORKERS,
    check_address,
    connect,
    import_distributed,
    local_cluster,
    quiet_dask_logs,
    run_on_dask,
    start_fork_server,
    wait_for_workers,
)
from .grammar import SweepParameter, case_label, expand_cases, parse_sets
from .report import plot_sweep, summary_table
from .store import (
    case_folder,
    prepare_outdir,
    sweep_key,
    write_case,
    write_cases_json,
    write_summary,
)

_FORCES = ("fx", "fy", "fz")
_MOMENTS = ("mx", "my", "mz")
_PLOT_LOCK = threading.Lock()  # pyplot is not thread-safe (Dask workers with threads)
NOT_RUN = "not run"


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def empty_row(index: int, status: str = "error", message: str = "") -> dict[str, Any]:
    """The summary row of a case without a plan (an error, or ``not run``)."""
    return {"case": index, "status": status, "message": message, "error": message,
            "cost": None, "iterations": None, "wall_time_s": None, "setup_time_s": None,
            "peak_tau": {}, "peak_force": {}, "peak_moment": {}, "margin": None}


def _collect(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def run_case(index: int, mapping: Mapping[str, Any], model: tuple[str, bytes] | None,
             options: Mapping[str, Any]) -> dict[str, Any]:
    """Plan one case in a temporary folder of this process and return its outputs as data.

    Top-level and picklable: Dask workers call it. It writes nothing outside its own
    temporary folder (removed before it returns), and needs no path of the client's:
    the model file's content travels with the case.

    Args:
        index: Case number.
        mapping: The case's task mapping.
        model: ``(file name, content)`` of the model file, written into the temporary
            folder and used instead of the mapping's ``model``; ``None`` keeps it.
        options: ``solver`` (``None`` or a name), ``plots`` (bool), ``check_first``
            (bool), ``source`` (the task file, for messages), ``version`` (the client's
            fictload version; a worker with another one reports an error).

    Returns:
        The summary row: ``case``, ``status``, ``message``, ``cost``, ``iterations``,
        ``wall_time_s``, ``setup_time_s``, ``plan_s`` (the whole ``plan`` call [s]),
        ``peak_tau``, ``peak_force``, ``peak_moment`` (dicts by joint), ``margin``,
        ``error``, ``elapsed_s``, ``started_at`` and ``ended_at`` (Unix times of the
        call's start and end [s], for the sweep benchmark's start-up and tail times),
        ``worker`` (host:pid) and ``files`` (relative path ->
        bytes: ``fictload plan``'s outputs, or ``error.txt``). Never raises for a
        failing plan: the exception becomes ``status = "error"``.
    """
    from .. import __version__

    started = time.perf_counter()
    row = empty_row(index)
    row["started_at"] = time.time()
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    files: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix=f"fictload-case-{index}-") as tmp:
        folder = Path(tmp) / "out"
        try:
            expected = options.get("version")
            if expected is not None and expected != __version__:
                raise SweepError(f"this worker runs fictload {__version__}, the client "
                                 f"{expected}")
            from ..planning.outputs import report_times, write_outputs
            from ..planning.planner import plan
            from ..planning.task import task_from_dict

            data = dict(mapping)
            if model is not None:
                name = Path(model[0]).name
                (Path(tmp) / name).write_bytes(model[1])
                data["model"] = name
            task = task_from_dict(data, Path(tmp), str(options.get("source", "<task>")))
            # The margin column is the best static margin: the searching screen.
            planned = time.perf_counter()
            result = plan(task, progress=None,
                          check_first=bool(options.get("check_first", True)),
                          solver=options.get("solver"), screen="full")
            row["plan_s"] = time.perf_counter() - planned
            row.update(status=result.status, message=result.message,
                       cost=_finite(result.cost), iterations=int(result.iterations),
                       wall_time_s=float(result.wall_time),
                       setup_time_s=float(result.setup_time))
            if result.diagnosis is not None:
                row["margin"] = float(result.diagnosis.margins[result.diagnosis.worst])
            if not (result.status == "infeasible" and result.iterations == 0):
                row.update(_peaks(result, report_times(result)[0]))
            plots = bool(options.get("plots", True))
            with _PLOT_LOCK if plots else contextlib.nullcontext():
                write_outputs(result, folder, plots=plots)
            if result.status != "optimal":
                row["error"] = result.message
            files = _collect(folder)
        except Exception as exc:  # a failing case is reported, never fatal to the sweep
            row.update(status="error", message=f"{type(exc).__name__}: {exc}")
            row["error"] = row["message"]
            files = {"error.txt": traceback.format_exc().encode()}
    row["files"] = files
    row["elapsed_s"] = time.perf_counter() - started
    row["ended_at"] = time.time()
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
        rows: One summary per case, in case order: :func:`run_case`'s row (without
            ``files``) plus ``values`` (swept values by path) and ``folder``.
        failed: The rows whose status is not ``optimal``.
        outdir: The output folder.
        summary_csv: ``OUTDIR/summary.csv``.
        cases_json: ``OUTDIR/cases.json``.
        plot: ``OUTDIR/sweep.png``, or ``None`` without plots.
        files: The sweep-level files written (not the case folders' contents).
        resumed: Cases finished by an earlier run into OUTDIR, skipped.
        removed: Stale folders removed from OUTDIR (see
            :func:`fictload.sweep.store.prepare_outdir`).
        elapsed_s: The sweep's wall time from validation to the last file [s].
    """

    parameters: tuple[SweepParameter, ...]
    rows: tuple[dict[str, Any], ...]
    failed: tuple[dict[str, Any], ...]
    outdir: Path
    summary_csv: Path
    cases_json: Path
    plot: Path | None = None
    files: tuple[Path, ...] = field(default=())
    resumed: tuple[int, ...] = field(default=())
    removed: tuple[str, ...] = field(default=())
    elapsed_s: float = 0.0

    @property
    def exit_code(self) -> int:
        """0 if every case is optimal, else 1."""
        return 1 if self.failed else 0

    @property
    def folders(self) -> tuple[Path, ...]:
        """The case folders that exist in OUTDIR (counted, not assumed)."""
        return tuple(p for r in self.rows if (p := self.outdir / r["folder"]).is_dir())


def validate_cases(cases: Sequence[tuple[dict[str, Any], dict[str, Any]]], base: Path,
                   source: str) -> list[Any]:
    """Validate every case as ``plan`` would before it solves: fields, names and sizes
    against the model, the transcription, and that the path is within reach.

    The reach check (the initial guess's inverse kinematics along the path) runs once per
    distinct geometry (model, end effector, path, samples, guess), not once per case: a
    sweep over loads or limits pays for it once.

    Returns:
        The cases' :class:`~fictload.planning.task.Task` objects, in case order.

    Raises:
        TaskError: One line naming the case, its values and the field.
    """
    from ..planning.guess import initial_guess
    from ..planning.planner import check_task, effort_limits
    from ..planning.task import check_constraint_load_fields, task_from_dict, task_models
    from ..planning.transcription import Transcription

    models: dict[tuple[Any, ...], Any] = {}
    reached: set[tuple[Any, ...]] = set()
    tasks = []
    for index, (values, mapping) in enumerate(cases):
        try:
            task = task_from_dict(mapping, base, source)
            tasks.append(task)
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
    return tasks


def _read_models(tasks: Sequence[Any]) -> list[tuple[str, bytes]]:
    """Each case's model file as ``(name, content)``, read once per distinct file."""
    cache: dict[Path, tuple[str, bytes]] = {}
    out = []
    for task in tasks:
        path = Path(task.model)
        if path not in cache:
            try:
                cache[path] = (path.name, path.read_bytes())
            except OSError as exc:
                raise SweepError(f"{path}: cannot read the model file ({exc.strerror})",
                                 source=str(path)) from None
        out.append(cache[path])
    return out


def _dask_installed() -> bool:
    import importlib.util

    # Found, not imported: the fork server starts at once and imports it on its side.
    return importlib.util.find_spec("distributed") is not None


def _run_serially(jobs: Sequence[tuple[Any, ...]],
                  done: Callable[[int, dict[str, Any]], None]) -> None:
    for job in jobs:
        done(job[0], run_case(*job))


def run_sweep(task_path: str | Path, sets: Sequence[str | SweepParameter],
              outdir: str | Path, workers: int | None = None, scheduler: Any = None,
              solver: str | None = None, plots: bool = True, progress: bool = True,
              combine: str = "product", check_first: bool = True, force: bool = False,
              wait_workers: float = WAIT_WORKERS, connect_timeout: float | None = None,
              log: Callable[[str], None] | None = None) -> SweepResult:
    """Plan every case of a sweep and write the outputs; resume an earlier run.

    Every case runs through :func:`run_case`, which returns its outputs as bytes; only
    this process writes OUTDIR, one case folder at a time, atomically, as each case
    finishes (see :mod:`fictload.sweep.store`). A rerun of the same sweep into the same
    OUTDIR skips the finished cases.

    Args:
        task_path: The task file (YAML or JSON).
        sets: ``PATH=VALUES`` strings or :class:`SweepParameter`.
        outdir: Output folder (created).
        workers: Local worker processes, a Dask ``LocalCluster`` (default
            ``os.cpu_count()``; 1 runs in this process, without Dask). Not with
            ``scheduler``.
        scheduler: Dask scheduler address (``tcp://host:port``) or anything
            ``distributed.Client`` accepts (e.g. a ``LocalCluster``).
        solver: Override every case's solver (``sqp`` or ``slsqp``).
        plots: Write per-case PNGs and ``sweep.png``.
        progress: Show a tqdm bar on stderr.
        combine: ``product`` or ``zip``.
        check_first: Run the static feasibility check before optimising.
        force: Replace the case folders of a different sweep in OUTDIR.
        wait_workers: Deadline [s] for a first worker of ``scheduler``, and to get one
            back when all are lost.
        connect_timeout: Deadline [s] to reach the scheduler (default
            :data:`~fictload.sweep.cluster.CONNECT_TIMEOUT`).
        log: Receives the informational lines (workers connected, resumption, stale
            folders, partial summary); default: stderr when ``progress``.

    Returns:
        The :class:`SweepResult` (failed cases included, never dropped).

    Raises:
        TaskError: Bad --set or an invalid case (nothing is run or written).
        SweepError: Bad options, output folder, scheduler, workers; a missing Dask.
        SweepStopped: Every worker or the scheduler lost part way (finished cases kept,
            a partial summary.csv written).
        KeyboardInterrupt: After writing the partial summary.csv.
    """
    started = time.perf_counter()
    say = log or ((lambda line: print(line, file=sys.stderr, flush=True)) if progress
                  else (lambda line: None))
    # Options first, before the seconds of case validation.
    if workers is not None and scheduler is not None:
        raise SweepError("--workers and --scheduler exclude each other: --workers N starts "
                         "a local cluster, --scheduler uses an existing one")
    if isinstance(scheduler, str):
        check_address(scheduler)
    if solver is not None and solver not in ("sqp", "slsqp"):
        raise SweepError(f"solver: expected sqp or slsqp, got {solver!r}")
    if workers is not None and workers < 1:
        raise SweepError(f"workers: expected an integer >= 1, got {workers}")
    for name, seconds in (("--wait-workers", wait_workers),
                          ("--connect-timeout", connect_timeout)):
        if seconds is not None and not seconds > 0:
            raise SweepError(f"{name}: expected seconds > 0, got {seconds}")
    # The local workers' fork server starts first: it imports Dask and fictload while
    # this process does the same and validates the cases.
    forked = (scheduler is None and (workers or os.cpu_count() or 1) > 1
              and _dask_installed() and start_fork_server(plots))
    if (workers or 1) > 1 or scheduler is not None:
        import_distributed()
    # Dask's reconnect attempts and shutdown tracebacks would bury the one-line reports.
    with quiet_dask_logs():
        # The cluster next, so that its problems show in seconds (and before OUTDIR exists).
        client = connect(scheduler, connect_timeout) if scheduler is not None else None
        cluster = None
        try:
            if client is not None:
                say(f"sweep: {wait_for_workers(client, wait_workers)}")
            sweep = _prepare(task_path, sets, outdir, solver, plots, progress, combine,
                             check_first, force)
            if sweep.todo and client is None:
                count = min(workers or os.cpu_count() or 1, len(sweep.todo))
                if count > 1 and workers is None:
                    try:
                        import_distributed()
                    except SweepError:
                        say(f"sweep: Dask is not installed, running the cases one by one in "
                            f"this process ({EXTRA} for parallel workers)")
                        count = 1
                if count > 1:
                    say(f"sweep: starting {count} local worker processes")
                    cluster = local_cluster(count, fork_server=forked)
                    client = connect(cluster)
                    say(f"sweep: {wait_for_workers(client, wait_workers)}")
            return _execute(sweep, client, wait_workers, say, started)
        finally:
            _close(client, cluster)


@dataclass(frozen=True)
class _Sweep:
    """A validated sweep, ready to run: what :func:`run_sweep` passes on."""

    task_path: Path
    params: tuple[SweepParameter, ...]
    cases: list[tuple[dict[str, Any], dict[str, Any]]]
    models: list[tuple[str, bytes]]
    outdir: Path
    folders: list[str]
    key: str
    options: dict[str, Any]
    combine: str
    force: bool
    plots: bool
    progress: bool
    finished: Mapping[int, dict[str, Any]]
    todo: list[int]


def _prepare(task_path: str | Path, sets: Sequence[str | SweepParameter],
             outdir: str | Path, solver: str | None, plots: bool, progress: bool,
             combine: str, check_first: bool, force: bool) -> _Sweep:
    """Read, expand and validate the cases; check OUTDIR (changing nothing)."""
    from .. import __version__

    task_path = Path(task_path)
    try:
        data = read_structured_file(task_path)
    except FileError as exc:
        raise TaskError(str(exc), source=exc.source) from None
    if not isinstance(data, dict):
        raise TaskError(f"{task_path}: expected a mapping of task fields",
                        source=str(task_path))
    params = tuple(parse_sets(sets))
    cases = expand_cases(data, params, combine)
    base = task_path.parent.resolve()
    if progress:  # the reach check can take seconds on large models
        print(f"sweep: validating {len(cases)} cases (fields, model, transcription, reach)",
              file=sys.stderr, flush=True)
    models = _read_models(validate_cases(cases, base, str(task_path)))
    outdir = Path(outdir)
    try:
        check_writable(outdir, folder=True)
    except FileError as exc:
        raise SweepError(str(exc), source=exc.source) from None
    folders = [case_folder(i, len(cases)) for i in range(len(cases))]
    options = {"solver": solver, "plots": plots, "check_first": check_first,
               "source": str(task_path), "version": __version__}
    key = sweep_key({"task": data, "combine": combine, "options": {
        k: options[k] for k in ("solver", "plots", "check_first")},
        "parameters": [[p.path, list(p.values)] for p in params],
        "models": [hashlib.sha256(content).hexdigest() for _, content in models]})
    # Refuse another sweep's OUTDIR now; change nothing until the workers are there.
    found = prepare_outdir(outdir, key, folders, force, apply=False)
    return _Sweep(task_path=task_path, params=params, cases=cases, models=models,
                  outdir=outdir, folders=folders, key=key, options=options,
                  combine=combine, force=force, plots=plots, progress=progress,
                  finished=found.finished,
                  todo=[i for i in range(len(cases)) if i not in found.finished])


def _execute(sweep: _Sweep, client: Any, wait_workers: float, say: Callable[[str], None],
             started: float) -> SweepResult:
    """Clean OUTDIR, run the unfinished cases, write each as it comes back, summarise."""
    from .. import __version__

    outdir, cases, folders, params = sweep.outdir, sweep.cases, sweep.folders, sweep.params
    found = prepare_outdir(outdir, sweep.key, folders, sweep.force)
    rows: dict[int, dict[str, Any]] = dict(found.finished)
    todo = [i for i in range(len(cases)) if i not in found.finished]
    if found.replaced:
        say(f"sweep: --force: replaced the case folders of another sweep in {outdir}")
    if found.removed:
        say(f"sweep: removed {len(found.removed)} stale folders from {outdir}: "
            f"{', '.join(found.removed[:5])}{' ...' if len(found.removed) > 5 else ''}")
    if found.finished:
        say(f"sweep: resuming: {len(found.finished)} of {len(cases)} cases already "
            f"finished in {outdir}, skipped; "
            + (f"running the other {len(todo)}" if todo else "nothing left to run"))
    cases_json = write_cases_json(outdir, {
        "task": str(sweep.task_path.resolve()), "key": sweep.key, "fictload": __version__,
        "combine": sweep.combine, "parameters": [p.path for p in params],
        "cases": [{"case": i, "folder": folders[i], "values": values}
                  for i, (values, _) in enumerate(cases)]})
    jobs = [(i, cases[i][1], sweep.models[i], sweep.options) for i in todo]
    from tqdm import tqdm

    try:
        with tqdm(total=len(cases), initial=len(found.finished), desc="sweep", unit="case",
                  file=sys.stderr, disable=not sweep.progress, dynamic_ncols=True) as bar:
            def done(index: int, row: dict[str, Any]) -> None:
                files = row.pop("files", None) or {}
                write_case(outdir, folders[index], sweep.key, row, files)
                rows[index] = row
                bar.update(1)
                bad = sum(r["status"] != "optimal" for r in rows.values())
                bar.set_postfix_str(f"{bad} not optimal" if bad else "all optimal")

            if client is not None:
                run_on_dask(jobs, client, run_case, done, empty_row, wait_workers)
            else:
                _run_serially(jobs, done)
    except (KeyboardInterrupt, SweepStopped) as exc:
        write_summary(outdir / "summary.csv", summary_table(_ordered(cases, folders, rows),
                                                            params))
        where = (f"{outdir / 'summary.csv'} ({len(rows)} finished, "
                 f"{len(cases) - len(rows)} {NOT_RUN}); rerun the same command to resume")
        if isinstance(exc, SweepStopped):
            raise SweepStopped(f"{exc}; kept the {len(rows)} of {len(cases)} finished "
                               f"cases, partial summary {where}", finished=len(rows),
                               total=len(cases)) from None
        say(f"sweep: interrupted; partial summary {where}")
        raise

    ordered = _ordered(cases, folders, rows)
    summary_csv = write_summary(outdir / "summary.csv", summary_table(ordered, params))
    files = [cases_json, summary_csv]
    plot = None
    if sweep.plots:
        plot = plot_sweep(ordered, params, outdir / "sweep.png")
        files.append(plot)
    return SweepResult(parameters=params, rows=tuple(ordered),
                       failed=tuple(r for r in ordered if r["status"] != "optimal"),
                       outdir=outdir, summary_csv=summary_csv, cases_json=cases_json,
                       plot=plot, files=tuple(files), resumed=tuple(sorted(found.finished)),
                       removed=found.removed, elapsed_s=time.perf_counter() - started)


def _ordered(cases: Sequence[tuple[dict[str, Any], dict[str, Any]]], folders: Sequence[str],
             rows: Mapping[int, dict[str, Any]]) -> list[dict[str, Any]]:
    ordered = []
    for i, (values, _) in enumerate(cases):
        row = dict(rows.get(i) or empty_row(i, NOT_RUN))
        row.update(values=values, folder=folders[i])
        ordered.append(row)
    return ordered


def _close(client: Any, cluster: Any) -> None:
    for thing in (client, cluster):
        if thing is not None:
            with contextlib.suppress(Exception):
                thing.close()
