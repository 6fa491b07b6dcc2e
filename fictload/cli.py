"""The ``fictload`` command line: a thin layer over the Python API.

Exit codes: 0 on success, 2 on bad input (one line on stderr, no output file written).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .exceptions import FictloadError, UsageError
from .files import write_text_atomic
from .robot.dh import DHTable, dump_table, load_table
from .robot.fictitious import FictitiousRequest, extend, parse_request
from .robot.report import format_dh_table, format_limits, format_mapping


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file, so nothing is left half-written."""
    path = Path(path)
    if not path.parent.exists():
        raise UsageError(f"{path}: folder {path.parent} does not exist")
    write_text_atomic(path, text)


def _requests(values: Sequence[str] | None) -> list[FictitiousRequest]:
    return [parse_request(v) for v in values or ()]


def _table(args: argparse.Namespace) -> DHTable:
    return load_table(args.model, strict=args.strict)


def cmd_show(args: argparse.Namespace) -> int:
    table = _table(args)
    print(format_dh_table(table))
    print()
    print(format_limits(table))
    if table.fictitious_joints:
        print()
        print(format_mapping(table))
    return 0


def cmd_extend(args: argparse.Namespace) -> int:
    table = _table(args)
    requests = _requests(args.fictitious)
    if not requests:
        raise UsageError("extend needs at least one --fictitious JOINT[:components[:side]]")
    extended = extend(table, requests)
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


def cmd_verify(args: argparse.Namespace) -> int:
    from .mechanics.verify import Verifier, sine_motion
    from .planning.task import load_task, task_models
    from .robot.dh import read_structured_file
    from .robot.loading import load_models

    path = Path(args.file)
    data = read_structured_file(path) if path.suffix.lower() != ".urdf" else None
    if isinstance(data, dict) and "joints" in data:
        requests = _requests(args.fictitious)
        if not requests:
            raise UsageError("verify MODEL needs --fictitious (or give a task file)")
        extended, original = load_models(path, requests, strict=args.strict)
        loads, duration, motion = (), args.duration, None
    else:
        task = load_task(path)
        if args.fictitious:
            raise UsageError("--fictitious comes from the task file; edit its 'fictitious'")
        extended, original = task_models(task)
        if not extended.fictitious:
            raise UsageError(f"{path}: the task has no fictitious joints to verify")
        loads, duration, motion = task.loads, task.duration, None
        if args.result:
            motion = _planned_motion(Path(args.result), extended, original)
    if motion is None:
        motion = sine_motion(original.lower, original.upper, duration)
        print(f"motion: smooth test motion inside the joint limits, {duration:g} s")
    else:
        print(f"motion: planned result in {args.result}")
    checks = Verifier(original, extended, loads).run(motion, duration, args.samples)
    for check in checks:
        print(check.line())
    failed = [c.name for c in checks if not c.passed]
    print("all checks passed" if not failed else f"FAILED: {', '.join(failed)}")
    return 1 if failed else 0


def _planned_motion(outdir: Path, extended, original):
    import json

    import numpy as np

    from .planning.bspline import BSplineBasis

    summary = outdir / "summary.json"
    try:
        spline = json.loads(summary.read_text())["spline"]
    except (OSError, KeyError, json.JSONDecodeError) as exc:
        raise UsageError(f"{summary}: not a planning result ({exc})") from None
    P = np.array(spline["values"])
    if P.shape[1] != extended.nv:
        raise UsageError(f"{summary}: {P.shape[1]} joints in the result, the task's model "
                         f"has {extended.nv}")
    basis = BSplineBasis(degree=spline["degree"], n_control=spline["control_points"],
                         duration=spline["duration"])
    real = extended.real_indices

    def motion(t):
        B0, B1, B2 = basis.matrices(np.asarray(t, dtype=float))
        return B0 @ P[:, real], B1 @ P[:, real], B2 @ P[:, real]

    return motion


def cmd_plan(args: argparse.Namespace) -> int:
    from .planning.outputs import write_outputs
    from .planning.planner import plan
    from .planning.task import load_task

    task = load_task(args.task)
    outdir = Path(args.output)
    if outdir.exists() and not outdir.is_dir():
        raise UsageError(f"{outdir}: exists and is not a folder")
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
    return 0 if result.status == "optimal" else 1


def cmd_check(args: argparse.Namespace) -> int:
    from .planning.planner import analyse, check_task, effort_limits
    from .planning.task import load_task, task_models

    task = load_task(args.task)
    robot, _ = task_models(task)
    check_task(task, robot)
    diagnosis = analyse(task, robot, effort_limits(task, robot), _progress(args))
    print(diagnosis.message())
    return 0 if diagnosis.feasible else 1


def cmd_add_fictitious(args: argparse.Namespace) -> int:
    from .robot.urdf_fictitious import add_fictitious_file

    requests = _requests(args.fictitious)
    if not requests:
        raise UsageError("add-fictitious needs at least one --fictitious JOINT[:components[:side]]")
    add_fictitious_file(args.urdf, requests, args.output, lock=tuple(args.lock or ()),
                        keep=tuple(args.keep) if args.keep else None)
    print(f"wrote {args.output} with fictitious joints at "
          f"{', '.join(r.at for r in requests)}")
    return 0


def _add_model_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", help="DH table file (YAML or JSON)")
    parser.add_argument("--strict", action="store_true",
                        help="reject inertias that break the triangle inequality")


FICT_HELP = ("fictitious joints at JOINT: JOINT[:c1,c2,...[:parent|child]] with components "
             "from fx fy fz mx my mz (default: the five constraint components, child side); "
             "repeatable")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``fictload`` command."""
    parser = argparse.ArgumentParser(
        prog="fictload",
        description="Joint constraint loads of serial chains in DH notation via fictitious "
                    "joints.")
    parser.add_argument("--version", action="version", version=f"fictload {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    show = sub.add_parser("show", help="print a DH table, masses and limits")
    _add_model_args(show)
    show.set_defaults(func=cmd_show)

    ext = sub.add_parser("extend", help="insert fictitious joints into a DH table")
    _add_model_args(ext)
    ext.add_argument("--fictitious", "-f", action="append", metavar="SPEC", help=FICT_HELP)
    ext.add_argument("-o", "--output", help="write the extended table here (YAML or .json); "
                                            "without it, print it")
    ext.set_defaults(func=cmd_extend)

    conv = sub.add_parser("dh2urdf", help="convert a DH table to URDF")
    _add_model_args(conv)
    conv.add_argument("--fictitious", "-f", action="append", metavar="SPEC", help=FICT_HELP)
    conv.add_argument("-o", "--output", required=True, help="URDF file to write")
    conv.set_defaults(func=cmd_dh2urdf)

    add = sub.add_parser("add-fictitious", help="insert fictitious joints into any URDF")
    add.add_argument("urdf", help="input URDF")
    add.add_argument("--fictitious", "-f", action="append", metavar="SPEC", help=FICT_HELP)
    add.add_argument("--lock", action="append", metavar="JOINT",
                     help="lock this joint at 0 (reduce the model); repeatable")
    add.add_argument("--keep", action="append", metavar="JOINT",
                     help="keep only these joints, lock all others at 0; repeatable")
    add.add_argument("-o", "--output", required=True, help="URDF file to write")
    add.set_defaults(func=cmd_add_fictitious)

    ver = sub.add_parser("verify", help="check constraint loads against independent oracles")
    ver.add_argument("file", help="DH table (with --fictitious) or task file")
    ver.add_argument("--fictitious", "-f", action="append", metavar="SPEC", help=FICT_HELP)
    ver.add_argument("--result", metavar="OUTDIR", help="verify a planned result (fictload "
                                                        "plan's output folder)")
    ver.add_argument("--duration", type=float, default=2.0, help="test motion length [s]")
    ver.add_argument("--samples", type=int, default=41, help="time samples (default 41)")
    ver.add_argument("--strict", action="store_true", help=argparse.SUPPRESS)
    ver.set_defaults(func=cmd_verify)

    pl = sub.add_parser("plan", help="plan the optimal motion of a task")
    pl.add_argument("task", help="task file (YAML)")
    pl.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    pl.add_argument("--solver", choices=("sqp", "slsqp"), help="override the task's solver")
    pl.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    pl.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    pl.add_argument("--no-check", action="store_true",
                    help="optimise even if the static feasibility check fails")
    pl.add_argument("--view", action="store_true",
                    help="also write OUTDIR/view.html, the 3-D view (see fictload view)")
    pl.set_defaults(func=cmd_plan)

    ch = sub.add_parser("check", help="static feasibility of a task along its path")
    ch.add_argument("task", help="task file (YAML)")
    ch.add_argument("--quiet", "-q", action="store_true", help="no per-sample lines")
    ch.set_defaults(func=cmd_check)

    from .sweep import add_sweep_parser

    add_sweep_parser(sub)
    _add_view_parser(sub)
    _add_loads_parser(sub)
    return parser


def cmd_view(args: argparse.Namespace) -> int:
    from .view import write_view

    outdir = Path(args.outdir)
    if not outdir.is_dir():
        raise UsageError(f"{outdir}: not a fictload result folder (no such folder)")
    out = Path(args.output) if args.output else outdir / "view.html"
    if not out.parent.exists():
        raise UsageError(f"{out}: folder {out.parent} does not exist")
    write_view(outdir, out)
    print(f"wrote {out} (open it in a browser; it needs no network)")
    return 0


def _add_view_parser(sub) -> None:
    view = sub.add_parser("view", help="3-D view of a result: one self-contained HTML file")
    view.add_argument("outdir", help="output folder of fictload plan or fictload loads")
    view.add_argument("-o", "--output", help="HTML file to write (default OUTDIR/view.html)")
    view.set_defaults(func=cmd_view)


def cmd_loads(args: argparse.Namespace) -> int:
    from .planning.outputs import write_loads_csv, write_loads_outputs
    from .planning.recorded import motion_loads, read_loads, read_motion
    from .robot.loading import load_models

    requests = _requests(args.fictitious)
    if not requests:
        raise UsageError("loads needs at least one --fictitious JOINT[:components[:side]]")
    extended, original = load_models(args.model, requests, gravity=args.gravity)
    real = [extended.names[i] for i in extended.real_indices]
    recording = read_motion(args.motion, real)
    loads = read_loads(args.loads) if args.loads else ()
    result = motion_loads(extended, original, recording, loads, smoothing=args.smoothing)
    print(f"motion: {len(recording.times)} samples over {result.duration:g} s from "
          f"{args.motion}; {result.profiles.method}")
    out = Path(args.output)
    if out.suffix.lower() == ".csv":
        if not out.parent.exists():
            raise UsageError(f"{out}: folder {out.parent} does not exist")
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
    lo.add_argument("model", help="DH table, URDF, or example-robot-data:<path>")
    lo.add_argument("--motion", required=True, metavar="CSV",
                    help="t and one column per real joint (<joint> or q:<joint>) [rad or m]; "
                         "optional qd:<joint>, qdd:<joint>")
    lo.add_argument("--fictitious", "-f", action="append", metavar="SPEC", help=FICT_HELP)
    lo.add_argument("--loads", metavar="YAML",
                    help="external loads: a YAML file with 'loads:' as in a task file")
    lo.add_argument("--smoothing", type=float, metavar="LAMBDA",
                    help="without qd/qdd columns: smoothing [s^5] of the quintic smoothing "
                         "spline (weight of the integral of the squared third derivative; "
                         "default: chosen by generalised cross-validation; 0 interpolates)")
    lo.add_argument("--gravity", type=float, nargs=3, metavar=("GX", "GY", "GZ"),
                    help="gravity [m/s^2] (default: the table's; URDF: 0 0 -9.81)")
    lo.add_argument("-o", "--output", required=True,
                    help="a .csv file (torques, loads and their split at the recorded times) "
                         "or an output folder like fictload plan's")
    lo.add_argument("--no-plots", action="store_true", help="folder output: skip the figures")
    lo.add_argument("--view", action="store_true", help="folder output: also write view.html")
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
        except FictloadError as exc:
            _flush_warnings(caught)
            print(f"fictload: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("fictload: interrupted", file=sys.stderr)
            return 130
    _flush_warnings(caught)
    return code


def _flush_warnings(caught: list[warnings.WarningMessage]) -> None:
    for w in caught:
        print(f"fictload: warning: {w.message}", file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
