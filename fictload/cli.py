"""The ``fictload`` command line: a thin layer over the Python API.

Exit codes: 0 on success, 2 on bad input (one line on stderr, no output file written),
130 on Ctrl-C, 141 when the reader of the output goes away (``fictload show ... | head``).
``fictload plan`` also tells its verdict: 0 ``optimal``, 1 ``infeasible`` (a phase-1
certificate), 3 ``iteration_limit``, 4 ``error`` (the solver broke down and no phase-1 could
classify the task); ``fictload check`` exits 1 when the static screen flags the task;
``fictload sweep`` exits 1 when any case is not optimal, 3 when it stopped part way.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import __version__
from .exceptions import FictloadError, UsageError
from .extras import require_extra
from .files import check_writable, read_structured_file, write_text_atomic
from .names import EXAMPLE_ROBOT_DATA, bundled_models, bundled_tasks, resolve_model, resolve_task
from .robot.dh import DHTable
from .robot.dh_io import dump_table, load_table
from .robot.fictitious import FictitiousRequest, extend, parse_request
from .robot.report import format_dh_table, format_limits, format_mapping
from .sweep.report import SUMMARY_HELP


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file, so nothing is left half-written."""
    write_text_atomic(path, text)


def _requests(values: Sequence[str] | None) -> list[FictitiousRequest]:
    return [parse_request(v) for v in values or ()]


def _is_urdf(path: Path) -> bool:
    return path.suffix.lower() in (".urdf", ".xml")


def _table(args: argparse.Namespace) -> DHTable:
    path = resolve_model(args.model)
    if _is_urdf(path):
        raise UsageError(f"{path}: {args.command} works on DH tables (YAML or JSON); for a "
                         "URDF use add-fictitious")
    return load_table(path, strict=args.strict)


def cmd_show(args: argparse.Namespace) -> int:
    path = resolve_model(args.model)
    if _is_urdf(path):
        from .robot.loading import load_models
        from .robot.report import format_model

        print(format_model(load_models(path)[0], str(path)))
        return 0
    table = load_table(path, strict=args.strict)
    print(format_dh_table(table))
    print()
    print(format_limits(table))
    if table.fictitious_joints:
        print()
        print(format_mapping(table))
    return 0


def cmd_extend(args: argparse.Namespace) -> int:
    if args.output:
        check_writable(args.output)
    table = _table(args)
    extended = extend(table, _requests(args.fictitious))
    if args.output:
        out = Path(args.output)
        write_atomic(out, dump_table(extended, "json" if out.suffix == ".json" else "yaml"))
        print(f"wrote {out} ({extended.dof} rows, {len(extended.fictitious_joints)} fictitious)")
    else:
        print(format_dh_table(extended))
        print()
        print(format_mapping(extended))
    return 0


def cmd_dh2urdf(args: argparse.Namespace) -> int:
    check_writable(args.output)
    table = _table(args)
    requests = _requests(args.fictitious)
    if requests:
        table = extend(table, requests)
    # Built into a Pinocchio model before writing: a file that does not load is never left.
    from .robot.model import model_from_table

    write_atomic(Path(args.output), model_from_table(table).urdf)
    print(f"wrote {args.output} ({table.dof} joints, {len(table.fictitious_joints)} fictitious)")
    return 0


def _progress(args: argparse.Namespace):
    if getattr(args, "quiet", False):
        return None
    return lambda line: print(line, file=sys.stderr, flush=True)


def _verify_kind(text: str) -> tuple[str, Path]:
    """("model" or "task", path) of verify's argument, decided by content, not by hope."""
    if text.startswith(EXAMPLE_ROBOT_DATA):
        return "model", resolve_model(text)
    path = Path(text)
    if not path.exists():
        if text in bundled_models():
            return "model", bundled_models()[text]
        if text in bundled_tasks():
            return "task", bundled_tasks()[text]
        resolve_model(text)  # raises: neither a file nor a bundled name
    if _is_urdf(path):
        return "model", path
    data = read_structured_file(path)
    return ("model" if isinstance(data, dict) and "joints" in data else "task"), path


def cmd_verify(args: argparse.Namespace) -> int:
    from .mechanics.verify import Verifier, regular_sine_motion
    from .planning.task import load_task, task_models
    from .robot.loading import load_models

    kind, path = _verify_kind(args.file)
    if kind == "model":
        if args.result:
            raise UsageError("--result needs the task file the result was planned from")
        extended, original = load_models(path, _requests(args.fictitious), strict=args.strict)
        if not extended.fictitious:
            raise UsageError(f"{path}: no fictitious joints to verify; give --fictitious "
                             "JOINT[:components[:side]] (or a task file)")
        loads, duration, motion = (), args.duration, None
        samples = args.samples or DEFAULT_SAMPLES
    else:
        task = load_task(path)
        if args.fictitious:
            raise UsageError("--fictitious comes from the task file; edit its 'fictitious'")
        extended, original = task_models(task)
        if not extended.fictitious:
            raise UsageError(f"{path}: the task has no fictitious joints to verify")
        loads, duration, motion = task.loads, task.duration, None
        samples = args.samples or task.samples
        if args.result:
            motion = _planned_motion(Path(args.result), extended, original)
    if motion is None:
        motion, seed, condition = regular_sine_motion(original, duration)
        print(f"motion: smooth test motion inside the joint limits, {duration:g} s "
              f"(sine seed {seed}, cond(M) <= {condition:.1e})")
    else:
        print(f"motion: planned result in {args.result}")
    checks = Verifier(original, extended, loads).run(motion, duration, samples)
    for check in checks:
        print(check.line())
    failed = [c.name for c in checks if not c.passed]
    print(f"all checks passed ({samples} samples)" if not failed
          else f"FAILED: {', '.join(failed)}")
    return 1 if failed else 0


def _planned_motion(outdir: Path, extended, original):
    import numpy as np

    from .planning.bspline import BSplineBasis

    summary = outdir / "summary.json"
    try:
        data = read_structured_file(summary)
        spline = data["spline"]
        P = np.array(spline["values"], dtype=float)
        basis = BSplineBasis(degree=int(spline["degree"]),
                             n_control=int(spline["control_points"]),
                             duration=float(spline["duration"]))
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise UsageError(f"{summary}: not a planning result ({type(exc).__name__}: {exc})"
                         ) from None
    if P.ndim != 2 or P.shape[1] != extended.nv:
        raise UsageError(f"{summary}: {P.shape[-1] if P.ndim else 0} joints in the result, "
                         f"the task's model has {extended.nv}")
    real = extended.real_indices

    def motion(t):
        B0, B1, B2 = basis.matrices(np.asarray(t, dtype=float))
        return B0 @ P[:, real], B1 @ P[:, real], B2 @ P[:, real]

    return motion


def cmd_plan(args: argparse.Namespace) -> int:
    from .planning.outputs import write_outputs
    from .planning.planner import EXIT_CODES, plan
    from .planning.task import load_task

    outdir = check_writable(args.output, folder=True)  # before minutes of work
    if args.view:
        require_extra("view", "fictload plan --view")
    task = load_task(resolve_task(args.task))
    result = plan(task, progress=_progress(args), check_first=not args.no_check,
                  solver=args.solver)
    files = write_outputs(result, outdir, plots=not args.no_plots)
    if args.view and (outdir / "trajectory_dense.csv").exists():
        from .view import write_view

        files.append(write_view(outdir, outdir / "view.html"))
    cost = "-" if result.cost != result.cost else f"{result.cost:.6g}"
    print(f"{result.status}: cost {cost}, {result.iterations} iterations, "
          f"{result.wall_time:.3g} s ({result.solver}); {result.message}")
    print(f"wrote {len(files)} files to {outdir}")
    return EXIT_CODES[result.status]


def cmd_check(args: argparse.Namespace) -> int:
    from .planning.planner import analyse, check_reach, check_task, effort_limits
    from .planning.task import load_task, task_models

    task = load_task(resolve_task(args.task))
    robot, _ = task_models(task)
    check_task(task, robot)
    effort = effort_limits(task, robot)
    check_reach(task, robot, effort)
    diagnosis = analyse(task, robot, effort, _progress(args))
    print(diagnosis.message())
    return 0 if diagnosis.feasible else 1


def cmd_add_fictitious(args: argparse.Namespace) -> int:
    from .robot.urdf_fictitious import add_fictitious_file

    requests = _requests(args.fictitious)
    check_writable(args.output)
    add_fictitious_file(resolve_model(args.urdf), requests, args.output,
                        lock=tuple(args.lock or ()), keep=tuple(args.keep) if args.keep else None)
    print(f"wrote {args.output} with fictitious joints at "
          f"{', '.join(r.at for r in requests)}")
    return 0


def add_sweep_parser(sub: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` command to the ``fictload`` subparsers; returns its parser."""
    import textwrap

    from .sweep.cluster import CONNECT_TIMEOUT, RETRIES, WAIT_WORKERS

    paragraphs = [
        SUMMARY_HELP,
        "exit codes: 0 every case optimal, 1 some case not optimal, 2 bad input or a cluster "
        "unusable before anything ran (nothing written), 3 the sweep stopped part way (all "
        "workers or the scheduler lost; finished cases kept, rerun to resume), 130 "
        "interrupted (partial summary.csv, unfinished cases 'not run').",
        f"deadlines: connect {CONNECT_TIMEOUT:g} s (--connect-timeout), a first worker "
        f"{WAIT_WORKERS:g} s (--wait-workers); a case whose workers died is retried "
        f"{RETRIES} times (retries) before it counts as error."]
    sw = sub.add_parser(
        "sweep", help="plan a task for many parameter values, in parallel",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Plan TASK once per case (combination of --set values) in this process, on "
            "local worker processes or on a Dask cluster. Each case's outputs come back as "
            "data and this process alone writes OUTDIR: case_XXX/ (the plan outputs, "
            "written atomically), cases.json, summary.csv, sweep.png. A rerun into the same "
            "OUTDIR skips the finished cases.", 79),
        epilog="\n\n".join(textwrap.fill(text, 79, break_on_hyphens=False) for text in paragraphs))
    sw.add_argument("task", help="task file (YAML) or a bundled task's name")
    required = _required(sw)
    required.add_argument("--set", "-s", action="append", required=True, metavar="PATH=VALUES",
                          help="sweep a task field: PATH like loads[0].force[0], duration, "
                               "torque_limits.j1; VALUES a comma list (-1,-1000) or an "
                               "inclusive range start:stop:count; repeatable (Cartesian "
                               "product)")
    sw.add_argument("--zip", action="store_true",
                    help="pair the --set lists element by element instead of the product")
    required.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                          help="output folder")
    sw.add_argument("--workers", "-j", type=int, metavar="N",
                    help="local worker processes, long-lived (default: CPU count; 1: in this "
                         "process); not with --scheduler")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on an existing Dask cluster (tcp://host:port; needs the sweep "
                         "extra: pip install 'fictload[sweep]'); the workers need the same "
                         "fictload, no shared file system")
    sw.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="SECONDS",
                    help="deadline to reach the scheduler and hear it answer as one, "
                         f"whatever listens at the address (default {CONNECT_TIMEOUT:g})")
    sw.add_argument("--wait-workers", type=float, default=WAIT_WORKERS, metavar="SECONDS",
                    help="deadline for a first worker, and to get one back when all are "
                         f"lost (default {WAIT_WORKERS:g})")
    sw.add_argument("--force", action="store_true",
                    help="replace the case folders of a different sweep in OUTDIR")
    sw.add_argument("--solver", choices=("sqp", "slsqp"), help="override the task's solver")
    sw.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    sw.add_argument("--no-check", action="store_true",
                    help="optimise even if the static feasibility check fails")
    sw.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    sw.set_defaults(func=cmd_sweep)
    return sw


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``fictload sweep``; returns 0 (all optimal), 1 (some not) or 3 (stopped).

    Raises:
        FictloadError: Bad input (the CLI maps it to exit code 2).
    """
    if args.scheduler:
        require_extra("sweep", "fictload sweep --scheduler")
    from .exceptions import SweepStopped
    from .sweep import case_label, run_sweep

    try:
        result = run_sweep(resolve_task(args.task), args.set, args.output,
                           workers=args.workers, scheduler=args.scheduler,
                           solver=args.solver, plots=not args.no_plots,
                           progress=not args.quiet, combine="zip" if args.zip else "product",
                           check_first=not args.no_check, force=args.force,
                           wait_workers=args.wait_workers,
                           connect_timeout=args.connect_timeout,
                           log=lambda line: print(line, file=sys.stderr, flush=True))
    except SweepStopped as exc:
        print(f"fictload: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 3
    for row in result.failed:
        error = " ".join(str(row["error"]).split())
        if not error.startswith(row["status"]):
            error = f"{row['status']}: {error}"
        print(f"{row['folder']} ({case_label(row['values'])}): {error}")
    counts: dict[str, int] = {}
    for row in result.rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    kept = f", {len(result.resumed)} of them from an earlier run" if result.resumed else ""
    print(f"{len(result.rows)} cases: " + ", ".join(f"{n} {s}" for s, n in counts.items())
          + f"; wrote {result.summary_csv}, {result.cases_json}"
          + (f", {result.plot}" if result.plot else "") + f"; {len(result.folders)} case "
          f"folders in {result.outdir}{kept}")
    return result.exit_code


def _listing(names: dict[str, Path]) -> None:
    """One entry a name: the description's first sentence, whole, wrapped under itself."""
    import shutil
    import textwrap

    from .models.bundled import description

    width = max(map(len, names), default=0)
    columns = max(60, shutil.get_terminal_size((100, 24)).columns)
    for name, path in names.items():
        text = textwrap.fill(description(path), columns - 1, initial_indent=" " * (width + 4),
                             subsequent_indent=" " * (width + 4))
        print(f"  {name:<{width}}  {text.lstrip()}")


def cmd_models(args: argparse.Namespace) -> int:
    print("bundled models (give the name wherever a model file is expected):")
    _listing(bundled_models())
    from .names import example_robots_dir

    try:
        robots = str(example_robots_dir())
    except FileNotFoundError:
        robots = "not installed (pip install example-robot-data)"
    print(f"example-robot-data URDFs: example-robot-data:<path under {robots}>")
    return 0


def cmd_tasks(args: argparse.Namespace) -> int:
    print("bundled tasks (give the name wherever a task file is expected):")
    _listing(bundled_tasks())
    return 0


def positive_seconds(text: str) -> float:
    """argparse type: a finite duration > 0 [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite duration > 0 s, got {text!r}")
    return value


def sample_count(text: str) -> int:
    """argparse type: an integer number of time samples >= 2."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 2 <= value <= 100_000:
        raise argparse.ArgumentTypeError(f"expected 2 to 100000 samples, got {value}")
    return value


def _required(parser: argparse.ArgumentParser) -> Any:
    """The parser's "required options" group: argparse lists every option as optional."""
    for group in parser._action_groups:
        if group.title == "required options":
            return group
    return parser.add_argument_group("required options")


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line like every other fictload error."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"fictload: error: {self.prog}: {message} (see {self.prog} --help)\n")


def _add_model_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", help="DH table file (YAML or JSON) or a bundled model's "
                                      "name (fictload models)")
    parser.add_argument("--strict", action="store_true",
                        help="reject inertias that break the triangle inequality")


DEFAULT_SAMPLES = 41  # time samples of verify's test motion on a model

FICT_UNLESS = ("required unless the model already records fictitious joints (a URDF written "
               "by add-fictitious or dh2urdf -f, or a table written by extend)")

FICT_HELP = ("fictitious joints at JOINT: JOINT[:c1,c2,...[:parent|child]] with components "
             "from fx fy fz mx my mz (default: the five constraint components, child side); "
             "repeatable")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``fictload`` command."""
    parser = _Parser(
        prog="fictload",
        description="Joint constraint loads of serial chains in DH notation via fictitious "
                    "joints.")
    parser.add_argument("--version", action="version", version=f"fictload {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    show = sub.add_parser("show", help="print a DH table or URDF: joints, masses, limits, "
                                       "fictitious joints")
    show.add_argument("model", help="DH table (YAML/JSON), URDF, a bundled model's name or "
                                    "example-robot-data:<path>")
    show.add_argument("--strict", action="store_true",
                      help="reject inertias that break the triangle inequality")
    show.set_defaults(func=cmd_show)

    sub.add_parser("models", help="list the bundled models and where example-robot-data "
                                  "is").set_defaults(func=cmd_models)
    sub.add_parser("tasks", help="list the bundled tasks").set_defaults(func=cmd_tasks)

    ext = sub.add_parser("extend", help="insert fictitious joints into a DH table")
    _add_model_args(ext)
    _required(ext).add_argument("--fictitious", "-f", action="append", metavar="SPEC",
                                required=True, help=FICT_HELP)
    ext.add_argument("-o", "--output", help="write the extended table here (YAML or .json); "
                                            "without it, print it")
    ext.set_defaults(func=cmd_extend)

    conv = sub.add_parser("dh2urdf", help="convert a DH table to URDF")
    _add_model_args(conv)
    conv.add_argument("--fictitious", "-f", action="append", metavar="SPEC", help=FICT_HELP)
    _required(conv).add_argument("-o", "--output", required=True, help="URDF file to write")
    conv.set_defaults(func=cmd_dh2urdf)

    add = sub.add_parser("add-fictitious", help="insert fictitious joints into any URDF")
    add.add_argument("urdf", help="input URDF, or example-robot-data:<path>")
    required = _required(add)
    required.add_argument("--fictitious", "-f", action="append", metavar="SPEC", required=True,
                          help=FICT_HELP)
    required.add_argument("-o", "--output", required=True, help="URDF file to write (self-"
                          "contained: it records its fictitious joints)")
    add.add_argument("--lock", action="append", metavar="JOINT",
                     help="lock this joint at 0 (reduce the model); repeatable")
    add.add_argument("--keep", action="append", metavar="JOINT",
                     help="keep only these joints, lock all others at 0; repeatable")
    add.set_defaults(func=cmd_add_fictitious)

    ver = sub.add_parser("verify", help="check constraint loads against independent oracles")
    ver.add_argument("file", help="task file or name; or a model (DH table, URDF, bundled "
                                  "name, example-robot-data:<path>) with --fictitious unless "
                                  "it already has fictitious joints")
    ver.add_argument("--fictitious", "-f", action="append", metavar="SPEC",
                     help=FICT_HELP + "; " + FICT_UNLESS)
    ver.add_argument("--result", metavar="OUTDIR", help="verify a planned result (fictload "
                                                        "plan's output folder)")
    ver.add_argument("--duration", type=positive_seconds, default=2.0,
                     help="test motion length for a model [s] (default 2; a task uses its "
                          "own duration)")
    ver.add_argument("--samples", type=sample_count, default=None,
                     help=f"time samples (default: the task's samples, {DEFAULT_SAMPLES} for "
                          "a model)")
    ver.add_argument("--strict", action="store_true", help=argparse.SUPPRESS)
    ver.set_defaults(func=cmd_verify)

    pl = sub.add_parser("plan", help="plan the optimal motion of a task",
                        epilog="exit codes: 0 optimal, 1 infeasible (phase-1 certificate), "
                               "2 bad input, 3 iteration_limit, 4 error")
    pl.add_argument("task", help="task file (YAML) or a bundled task's name (fictload tasks)")
    _required(pl).add_argument("-o", "--output", required=True, metavar="OUTDIR",
                               help="output folder")
    pl.add_argument("--solver", choices=("sqp", "slsqp", "ipopt"),
                    help="override the task's solver")
    pl.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    pl.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    pl.add_argument("--no-check", action="store_true",
                    help="skip the static screen (zero acceleration); verdicts are the "
                         "same, a flagged task is always tried dynamically")
    pl.add_argument("--view", action="store_true",
                    help="also write OUTDIR/view.html, the 3-D view (see fictload view; "
                         "needs the view extra)")
    pl.set_defaults(func=cmd_plan)

    ch = sub.add_parser("check", help="static screen of a task along its path (zero "
                                      "acceleration: a diagnosis, not a verdict)")
    ch.add_argument("task", help="task file (YAML) or a bundled task's name")
    ch.add_argument("--quiet", "-q", action="store_true", help="no per-sample lines")
    ch.set_defaults(func=cmd_check)

    add_sweep_parser(sub)
    _add_view_parser(sub)
    _add_loads_parser(sub)
    _add_export_osim_parser(sub)
    return parser


def cmd_export_osim(args: argparse.Namespace) -> int:
    from .osim.export import export_osim

    kind, path = _verify_kind(args.model)
    done = export_osim(path, args.output, task=kind == "task", loads_file=args.loads,
                       actuators=not args.no_actuators, gravity=args.gravity)
    joints = done.export.joints
    moving = sum(kind != "WeldJoint" for _, kind in joints)
    print(f"wrote {done.model} ({len(done.export.bodies)} bodies, {moving} coordinates, "
          f"{len(joints) - moving} welds)"
          + (f", {done.loads[0]} and {done.loads[1]}" if done.loads else ""))
    return 0


def _add_export_osim_parser(sub) -> None:
    ex = sub.add_parser("export-osim", help="write a model (and a task's loads) as OpenSim "
                                            "files", description="See docs/opensim.md.")
    ex.add_argument("model", help="DH table, extended table, URDF, a bundled name, "
                                  "example-robot-data:<path>, or a task (its model and loads)")
    ex.add_argument("-o", "--output", required=True, metavar="MODEL.osim",
                    help="the .osim to write; loads go to MODEL_loads.xml and .mot")
    ex.add_argument("--loads", metavar="YAML", help="external loads for a model: a YAML "
                                                   "file with 'loads:' as in a task file")
    ex.add_argument("--no-actuators", action="store_true",
                    help="no CoordinateActuator per coordinate")
    ex.add_argument("--gravity", type=float, nargs=3, metavar=("GX", "GY", "GZ"),
                    help="gravity [m/s^2] (default: the model's)")
    ex.set_defaults(func=cmd_export_osim)


def cmd_view(args: argparse.Namespace) -> int:
    require_extra("view", "fictload view")
    from .view import write_view

    outdir = Path(args.outdir)
    if not outdir.is_dir():
        raise UsageError(f"{outdir}: not a fictload result folder (no such folder)")
    out = check_writable(args.output if args.output else outdir / "view.html")
    write_view(outdir, out)
    print(f"wrote {out} (open it in a browser; it needs no network)")
    return 0


def _add_view_parser(sub) -> None:
    view = sub.add_parser("view", help="3-D view of a result: one self-contained HTML file "
                                       "(needs pip install 'fictload[view]')")
    view.add_argument("outdir", help="output folder of fictload plan or fictload loads")
    view.add_argument("-o", "--output", help="HTML file to write (default OUTDIR/view.html)")
    view.set_defaults(func=cmd_view)


def cmd_loads(args: argparse.Namespace) -> int:
    from .planning.outputs import write_loads_csv, write_loads_outputs
    from .planning.recorded import motion_loads, read_loads, read_motion, revolute_mask
    from .robot.loading import load_models

    requests = _requests(args.fictitious)
    out = Path(args.output)
    check_writable(out, folder=out.suffix.lower() != ".csv")
    if args.view and out.suffix.lower() != ".csv":
        require_extra("view", "fictload loads --view")
    path = resolve_model(args.model)
    extended, original = load_models(path, requests, gravity=args.gravity)
    if not extended.fictitious:
        raise UsageError(f"{args.model}: no fictitious joints to measure the loads with; give "
                         "--fictitious JOINT[:components[:side]] (or a URDF written by "
                         "add-fictitious)")
    real = [extended.names[i] for i in extended.real_indices]
    recording = read_motion(args.motion, real, revolute_mask(extended, real))
    loads = read_loads(args.loads) if args.loads else ()
    result = motion_loads(extended, original, recording, loads, smoothing=args.smoothing,
                          strict=args.strict)
    print(f"motion: {len(recording.times)} samples over {result.duration:g} s from "
          f"{args.motion}; {result.profiles.method}")
    if out.suffix.lower() == ".csv":
        files = [write_loads_csv(result, out)]
    else:
        files = write_loads_outputs(result, out, plots=not args.no_plots)
        if args.view:
            from .view import write_view

            files.append(write_view(out, out / "view.html"))
    print(f"wrote {', '.join(str(f) for f in files[:3])}"
          + (f" and {len(files) - 3} more" if len(files) > 3 else ""))
    if args.verify:
        checks = result.verify(samples=args.samples)
        for check in checks:
            print(check.line())
        failed = [c.name for c in checks if not c.passed]
        print("all checks passed" if not failed else f"FAILED: {', '.join(failed)}")
        return 1 if failed else 0
    return 0


def _add_loads_parser(sub) -> None:
    lo = sub.add_parser("loads", help="constraint loads along a recorded motion (CSV)")
    lo.add_argument("model", help="DH table, URDF, a bundled model's name, or "
                                  "example-robot-data:<path>")
    required = _required(lo)
    required.add_argument("--motion", required=True, metavar="FILE",
                          help="CSV: t and one column per real joint (<joint> or q:<joint>) "
                               "[rad or m], optional qd:<joint>, qdd:<joint>; or an OpenSim "
                               ".mot/.sto (coordinates named as the joints, inDegrees "
                               "honoured)")
    lo.add_argument("--fictitious", "-f", action="append", metavar="SPEC",
                    help=FICT_HELP + "; " + FICT_UNLESS)
    lo.add_argument("--strict", action="store_true",
                    help="a recorded value outside its joint's limits is an error (default: "
                         "a warning naming the joint, time and value)")
    lo.add_argument("--loads", metavar="YAML",
                    help="external loads: a YAML file with 'loads:' as in a task file")
    lo.add_argument("--smoothing", type=float, metavar="LAMBDA",
                    help="without qd/qdd columns: smoothing [s^5] of the quintic smoothing "
                         "spline (weight of the integral of the squared third derivative; "
                         "default: chosen by generalised cross-validation; 0 interpolates)")
    lo.add_argument("--gravity", type=float, nargs=3, metavar=("GX", "GY", "GZ"),
                    help="gravity [m/s^2] (default: the table's; URDF: 0 0 -9.81)")
    required.add_argument("-o", "--output", required=True,
                          help="a .csv file (torques, loads and their split at the recorded "
                               "times) or an output folder like fictload plan's")
    lo.add_argument("--no-plots", action="store_true", help="folder output: skip the figures")
    lo.add_argument("--view", action="store_true", help="folder output: also write view.html "
                                                        "(needs the view extra)")
    lo.add_argument("--verify", action="store_true",
                    help="run fictload verify's independent checks on the motion")
    lo.add_argument("--samples", type=int, default=41, help="verification samples (41)")
    lo.set_defaults(func=cmd_loads)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = args.func(args)
            sys.stdout.flush()
        except FictloadError as exc:
            _flush_warnings(caught)
            print(f"fictload: error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("fictload: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            # The reader (| head) has gone: stop quietly, and keep Python's exit-time
            # flush of stdout from raising again.
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 141
    _flush_warnings(caught)
    return code


def _flush_warnings(caught: list[warnings.WarningMessage]) -> None:
    for w in caught:
        print(f"fictload: warning: {w.message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
