"""Parameter sweeps: plan one task many times with some of its fields changed.

``fictload sweep TASK.yaml --set PATH=VALUES [--set ...] -o OUTDIR`` plans every *case*
(every combination of the swept values) in parallel and writes, into ``OUTDIR``:

* ``case_000/``, ``case_001/``, ...: the usual ``fictload plan`` outputs of each case;
* ``cases.json``: the task, the swept parameters and each case's values and folder;
* ``summary.csv``: one row per case (see :data:`SUMMARY_HELP`);
* ``sweep.png``: cost, peak torques and peak constraint loads against the parameter.

**--set.** ``PATH`` addresses a field of the task's YAML mapping with dots and indices:
``duration``, ``loads[0].force[0]``, ``torque_limits.j1``, ``solver.max_iter``. Missing
mapping keys are created (so ``solver.name`` works on a task without ``solver``); a typo
is then rejected by the task validation, which names the case and the field. ``VALUES``
is a comma list (``-1,-1000,-5000``) whose items are numbers (int or float), ``true`` /
``false`` / ``null``, YAML flow lists or mappings (``[-1,0,0],[-2,0,0]``), or strings;
or an inclusive range ``start:stop:count`` (``numpy.linspace``; integers when start and
stop are integers and every step is whole). Ranges and plain items can be mixed.

**Cases.** Several ``--set`` give the Cartesian product, the first ``--set`` varying
slowest; ``--zip`` pairs them instead (all must have the same number of values). Cases
are numbered in that order from 0, deterministically. Every case's task is validated —
fields, and names against the model — before anything runs. Relative paths inside the
task (``model``) stay relative to the original task file.

**Running.** Cases run in local processes (``concurrent.futures.ProcessPoolExecutor``,
``spawn`` start method, ``--workers`` default ``os.cpu_count()``; ``--workers 1`` runs
in this process), or on a Dask cluster with ``--scheduler tcp://host:port``. Both call
the same top-level function :func:`run_case`. On a cluster every worker must have
fictload installed and see the model files and ``OUTDIR`` at the same absolute paths
(a shared file system); run workers with one thread each (``--nthreads 1``).

A case that raises, or whose status is not ``optimal``, is listed in the summary with
its status and message; the command then exits 1 (0 if every case is optimal, 2 on bad
input).
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import itertools
import json
import math
import os
import re
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .exceptions import FictloadError, SweepError, TableError, TaskError
from .files import write_text_atomic

SUMMARY_HELP = (
    "summary.csv columns: case, one column per swept parameter, status, cost, iterations, "
    "wall_time_s (solver), peak_tau:<joint> (max |tau| over the dense grid, real joints), "
    "peak_force:<joint> / peak_moment:<joint> (max magnitude of the fictitious force / "
    "moment components measured at that joint), margin (smallest best static margin of "
    "the feasibility check, fraction of the limit; empty if it did not run), error (why a "
    "case is not optimal)")

COMBINE = ("product", "zip")
_FORCES = ("fx", "fy", "fz")
_MOMENTS = ("mx", "my", "mz")
_PLOT_LOCK = threading.Lock()  # pyplot is not thread-safe (Dask workers with threads)


# ------------------------------------------------------------------ --set parsing


@dataclass(frozen=True)
class SweepParameter:
    """One ``--set PATH=VALUES``.

    Attributes:
        path: The path as written, e.g. ``loads[0].force[0]``.
        keys: Its parts: mapping keys (str) and list indices (int).
        values: The values to sweep, in order.
    """

    path: str
    keys: tuple[str | int, ...]
    values: tuple[Any, ...]

    @property
    def numeric(self) -> bool:
        """Whether every value is a real number (not a bool)."""
        return all(_is_number(v) for v in self.values)


_PATH_RE = re.compile(r"[^.\[\]\s=]+(\[\d+\])*(\.[^.\[\]\s=]+(\[\d+\])*)*")
_TOKEN_RE = re.compile(r"([^.\[\]\s=]+)|\[(\d+)\]")
_INT_RE = re.compile(r"[+-]?\d+")
_FLOAT_RE = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|nan)", re.IGNORECASE)
_WORDS = {"true": True, "false": False, "null": None, "~": None}


def parse_path(text: str) -> tuple[str | int, ...]:
    """Split ``a.b[0].c`` into ``("a", "b", 0, "c")``.

    Raises:
        TaskError: Not a path of names and ``[index]`` parts.
    """
    if not _PATH_RE.fullmatch(text):
        raise TaskError(f"--set {text!r}: bad path; expected names joined by '.' with "
                        "optional [index] parts, e.g. loads[0].force[0]")
    return tuple(name if name else int(index) for name, index in _TOKEN_RE.findall(text))


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside [] and {}."""
    items, depth, start = [], 0, 0
    for i, char in enumerate(text):
        if char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return [item.strip() for item in items]


def _scalar(text: str) -> Any:
    if _INT_RE.fullmatch(text):
        return int(text)
    if _FLOAT_RE.fullmatch(text):
        return float(text)
    if text.lower() in _WORDS:
        return _WORDS[text.lower()]
    return text


def _range(text: str, where: str) -> list[Any] | None:
    parts = text.split(":")
    if len(parts) != 3 or not all(_FLOAT_RE.fullmatch(p.strip()) for p in parts):
        return None
    start, stop, count = (_scalar(p.strip()) for p in parts)
    if not isinstance(count, int) or count < 1:
        raise TaskError(f"{where}: range {text!r}: count must be an integer >= 1")
    if count == 1:
        return [start]
    step = (stop - start) / (count - 1)
    values = [start + k * step for k in range(count - 1)] + [stop]
    if isinstance(start, int) and isinstance(stop, int) and float(step).is_integer():
        return [round(v) for v in values]
    return [float(v) for v in values]


def parse_values(text: str, where: str = "--set") -> tuple[Any, ...]:
    """Parse ``VALUES``: a comma list and/or ``start:stop:count`` ranges.

    Raises:
        TaskError: Empty items, bad ranges or bad YAML flow values.
    """
    import yaml

    out: list[Any] = []
    for item in _split_top_level(text):
        if not item:
            raise TaskError(f"{where}: empty value in {text!r}")
        if item[0] in "[{":
            try:
                out.append(yaml.safe_load(item))
            except yaml.YAMLError as exc:
                raise TaskError(f"{where}: bad value {item!r} "
                                f"({' '.join(str(exc).split())})") from None
            continue
        values = _range(item, where)
        out.extend(values if values is not None else [_scalar(item)])
    return tuple(out)


def parse_set(text: str) -> SweepParameter:
    """Parse one ``PATH=VALUES`` argument.

    Raises:
        TaskError: No ``=``, a bad path or bad values.
    """
    path, sep, values = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise TaskError(f"--set {text!r}: expected PATH=VALUES, e.g. loads[0].force[0]=-1,-10")
    return SweepParameter(path, parse_path(path), parse_values(values, f"--set {path}"))


def _describe(keys: Sequence[str | int]) -> str:
    out = ""
    for key in keys:
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else key)
    return out


def set_path(mapping: Mapping[str, Any], param: SweepParameter, value: Any) -> dict[str, Any]:
    """A deep copy of ``mapping`` with the field at ``param.keys`` set to ``value``.

    Missing mapping keys are created; list indices must exist.

    Raises:
        TaskError: The path runs through a scalar, a missing list or an index out of range.
    """
    out = copy.deepcopy(dict(mapping))
    node: Any = out
    keys = param.keys
    for depth, key in enumerate(keys):
        where = _describe(keys[:depth]) or "the task"
        last = depth == len(keys) - 1
        if isinstance(key, int):
            if not isinstance(node, list):
                raise TaskError(f"--set {param.path}: {where} is {node!r}, not a list")
            if key >= len(node):
                raise TaskError(f"--set {param.path}: {where} has {len(node)} items, no "
                                f"index {key}")
        elif not isinstance(node, dict):
            raise TaskError(f"--set {param.path}: {where} is {node!r}, not a mapping")
        if last:
            node[key] = copy.deepcopy(value)
            break
        child = node[key] if isinstance(key, int) else node.get(key)
        if child is None:
            if isinstance(keys[depth + 1], int):
                raise TaskError(f"--set {param.path}: {_describe(keys[:depth + 1])} is "
                                "missing, cannot index it")
            child = node[key] = {}
        node = child
    return out


def _parameters(sets: Iterable[str | SweepParameter]) -> list[SweepParameter]:
    params = [s if isinstance(s, SweepParameter) else parse_set(s) for s in sets]
    if not params:
        raise TaskError("sweep needs at least one --set PATH=VALUES")
    seen: set[tuple[str | int, ...]] = set()
    for p in params:
        if p.keys in seen:
            raise TaskError(f"--set {p.path}: given twice")
        seen.add(p.keys)
    return params


def expand_cases(task_mapping: Mapping[str, Any], sets: Sequence[str | SweepParameter],
                 combine: str = "product") -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Every case of a sweep: (swept values by path, task mapping), in case order.

    Args:
        task_mapping: The parsed task file.
        sets: ``PATH=VALUES`` strings or parsed :class:`SweepParameter`.
        combine: ``product`` (Cartesian, first set slowest) or ``zip`` (pairwise).

    Raises:
        TaskError: Bad --set syntax or paths, or zip lists of different lengths.
    """
    params = _parameters(sets)
    if combine not in COMBINE:
        raise TaskError(f"combine: expected one of {', '.join(COMBINE)}, got {combine!r}")
    if combine == "zip":
        lengths = {len(p.values) for p in params}
        if len(lengths) > 1:
            raise TaskError("--zip needs the same number of values in every --set; got "
                            + ", ".join(f"{p.path}: {len(p.values)}" for p in params))
        combos: Iterable[tuple[Any, ...]] = zip(*(p.values for p in params), strict=True)
    else:
        combos = itertools.product(*(p.values for p in params))
    cases = []
    for combo in combos:
        mapping: dict[str, Any] = dict(task_mapping)
        for param, value in zip(params, combo, strict=True):
            mapping = set_path(mapping, param, value)
        cases.append(({p.path: v for p, v in zip(params, combo, strict=True)}, mapping))
    return cases


def case_label(values: Mapping[str, Any]) -> str:
    """``path=value, ...`` of a case, for messages."""
    return ", ".join(f"{k}={_text(v)}" for k, v in values.items())


def _text(value: Any) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, float):
        return f"{value:.10g}"
    return json.dumps(value)


# ------------------------------------------------------------------ one case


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
        from .planning.outputs import report_times, write_outputs
        from .planning.planner import plan
        from .planning.task import task_from_dict

        task = task_from_dict(mapping, Path(base), str(options.get("source", "<task>")))
        result = plan(task, progress=None, check_first=bool(options.get("check_first", True)),
                      solver=options.get("solver"))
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


# ------------------------------------------------------------------ the sweep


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
    """Validate every case's task: fields, then names and sizes against its model.

    Raises:
        TaskError: One line naming the case, its values and the field.
    """
    from .planning.planner import check_task, effort_limits
    from .planning.task import task_from_dict, task_models

    models: dict[tuple[Any, ...], Any] = {}
    for index, (values, mapping) in enumerate(cases):
        try:
            task = task_from_dict(mapping, base, source)
            key = (task.model, task.fictitious, task.lock)
            if key not in models:
                models[key] = task_models(task)[0]
            check_task(task, models[key])
            effort_limits(task, models[key])
        except FictloadError as exc:
            raise TaskError(f"case {index} ({case_label(values)}): {exc}") from None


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


def _dask_rows(jobs: list[tuple[Any, ...]], scheduler: Any,
               done: Callable[[int, dict[str, Any]], None]) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dependency declared
        raise SweepError(f"--scheduler needs dask.distributed ({exc})") from None
    try:
        client = Client(scheduler, timeout=30, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"cannot connect to the Dask scheduler {scheduler}: {exc}") from None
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
    from .robot.dh_io import read_structured_file

    task_path = Path(task_path)
    try:
        data = read_structured_file(task_path)
    except TableError as exc:
        raise TaskError(str(exc)) from None
    if not isinstance(data, dict):
        raise TaskError(f"{task_path}: expected a mapping of task fields")
    if solver is not None and solver not in ("sqp", "slsqp"):
        raise SweepError(f"solver: expected sqp or slsqp, got {solver!r}")
    if workers is not None and workers < 1:
        raise SweepError(f"workers: expected an integer >= 1, got {workers}")
    params = tuple(_parameters(sets))
    cases = expand_cases(data, params, combine)
    base = task_path.parent.resolve()
    validate_cases(cases, base, str(task_path))

    outdir = Path(outdir)
    if outdir.exists() and not outdir.is_dir():
        raise SweepError(f"{outdir}: exists and is not a folder")
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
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

        if scheduler is not None:
            _dask_rows(jobs, scheduler, done)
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


def _union(rows: Sequence[Mapping[str, Any]], key: str) -> list[str]:
    out: list[str] = []
    for row in rows:
        out += [name for name in row.get(key, {}) if name not in out]
    return out


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}" if math.isfinite(value) else ""
    return _text(value)


def summary_table(rows: Sequence[Mapping[str, Any]],
                  params: Sequence[SweepParameter]) -> str:
    """The text of ``summary.csv`` (see :data:`SUMMARY_HELP`)."""
    peaks = [(key, name) for key in ("peak_tau", "peak_force", "peak_moment")
             for name in _union(rows, key)]
    header = ["case", *(p.path for p in params), "status", "cost", "iterations",
              "wall_time_s", *(f"{key}:{name}" for key, name in peaks), "margin", "error"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([
            row["case"], *(_cell(row["values"][p.path]) for p in params), row["status"],
            _cell(row.get("cost")), _cell(row.get("iterations")),
            _cell(row.get("wall_time_s")),
            *(_cell(row.get(key, {}).get(name)) for key, name in peaks),
            _cell(row.get("margin")), " ".join(str(row.get("error", "")).split())])
    return buffer.getvalue()


# ------------------------------------------------------------------ figure


def plot_sweep(rows: Sequence[Mapping[str, Any]], params: Sequence[SweepParameter],
               path: Path) -> Path:
    """``sweep.png``: cost, peak |tau| and peak constraint force against the parameter.

    The x axis is the first numeric swept parameter (the case number if none is); each
    combination of the other parameters gets its own line. Optimal cases are filled
    markers, other cases with a trajectory hollow red-edged ones, cases without one
    (infeasible by the static check, errors) red crosses on the x axis.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xparam = next((p for p in params if p.numeric), None)
    others = [p for p in params if p is not xparam]

    def xof(row: Mapping[str, Any]) -> float:
        return float(row["values"][xparam.path]) if xparam else float(row["case"])

    groups: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        label = ", ".join(f"{p.path}={_text(row['values'][p.path])}" for p in others)
        groups.setdefault(label, []).append(row)
    panels = [("cost", "cost", lambda r: {"": r.get("cost")})]
    panels.append(("peak |tau| [N m]", "tau", lambda r: r.get("peak_tau", {})))
    if any(r.get("peak_force") for r in rows):
        panels.append(("peak constraint force [N]", "F", lambda r: r.get("peak_force", {})))
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.6 * len(panels)), sharex=True,
                             squeeze=False)
    failed_label = "not optimal, no trajectory"
    for ax, (ylabel, _, get) in zip(axes[:, 0], panels, strict=True):
        names = _union([{"v": get(r)} for r in rows], "v") if rows else []
        for (glabel, grows), name in itertools.product(groups.items(), names):
            grows = sorted(grows, key=xof)
            pts = [(xof(r), get(r).get(name), r["status"] == "optimal") for r in grows
                   if get(r).get(name) is not None]
            if not pts:
                continue
            label = ", ".join(s for s in (name, glabel) if s) or None
            line = ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=4,
                           label=label)[0]
            bad = [p for p in pts if not p[2]]
            if bad:
                ax.plot([p[0] for p in bad], [p[1] for p in bad], "o", ms=8, mfc="none",
                        mec="red", color=line.get_color())
        missing = [xof(r) for r in rows
                   if all(v is None for v in get(r).values()) or not get(r)]
        if missing:
            ax.plot(missing, [0.0] * len(missing), "x", color="red", ms=8, clip_on=False,
                    transform=ax.get_xaxis_transform(), label=failed_label)
        values = [v for r in rows for v in get(r).values() if v is not None and v > 0]
        if values and max(values) / min(values) > 100:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel(xparam.path if xparam else "case")
    if xparam is None:
        axes[-1, 0].set_xticks([float(r["case"]) for r in rows])
    fig.suptitle(f"sweep: {len(rows)} cases, "
                 f"{sum(r['status'] != 'optimal' for r in rows)} not optimal", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ------------------------------------------------------------------ command line


def add_sweep_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` command to the ``fictload`` subparsers; returns its parser."""
    sw = sub.add_parser(
        "sweep", help="plan a task for many parameter values, in parallel",
        description="Plan TASK once per case (combination of --set values) in parallel "
                    "processes or on a Dask cluster. Writes OUTDIR/case_XXX/ (the plan "
                    "outputs), cases.json, summary.csv and sweep.png. Exit 0 if every "
                    "case is optimal, 1 otherwise, 2 on bad input.",
        epilog=SUMMARY_HELP)
    sw.add_argument("task", help="task file (YAML)")
    sw.add_argument("--set", "-s", action="append", required=True, metavar="PATH=VALUES",
                    help="sweep a task field: PATH like loads[0].force[0], duration, "
                         "torque_limits.j1; VALUES a comma list (-1,-1000) or an inclusive "
                         "range start:stop:count; repeatable (Cartesian product)")
    sw.add_argument("--zip", action="store_true",
                    help="pair the --set lists element by element instead of the product")
    sw.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    sw.add_argument("--workers", "-j", type=int, metavar="N",
                    help="local worker processes (default: CPU count; 1: in this process)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on a Dask cluster (tcp://host:port); workers need fictload "
                         "and the same file system paths")
    sw.add_argument("--solver", choices=("sqp", "slsqp"), help="override the task's solver")
    sw.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    sw.add_argument("--no-check", action="store_true",
                    help="optimise even if the static feasibility check fails")
    sw.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    sw.set_defaults(func=cmd_sweep)
    return sw


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``fictload sweep``; returns 0 (all optimal) or 1 (some not).

    Raises:
        FictloadError: Bad input (the CLI maps it to exit code 2).
    """
    result = run_sweep(args.task, args.set, args.output, workers=args.workers,
                       scheduler=args.scheduler, solver=args.solver,
                       plots=not args.no_plots, progress=not args.quiet,
                       combine="zip" if args.zip else "product",
                       check_first=not args.no_check)
    for row in result.failed:
        error = " ".join(str(row["error"]).split())
        if not error.startswith(row["status"]):
            error = f"{row['status']}: {error}"
        print(f"{row['folder']} ({case_label(row['values'])}): {error}")
    counts: dict[str, int] = {}
    for row in result.rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    print(f"{len(result.rows)} cases: " + ", ".join(f"{n} {s}" for s, n in counts.items())
          + f"; wrote {result.summary_csv}, {result.cases_json}"
          + (f", {result.plot}" if result.plot else "") + f" and {len(result.rows)} case "
          f"folders in {result.outdir}")
    return result.exit_code
