"""The ``fictload`` command line: a thin layer over the Python API.

Exit codes: 0 on success, 2 on bad input (one line on stderr, no output file written).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .dh import DHTable, dump_table, load_table
from .exceptions import FictloadError
from .fictitious import FictitiousRequest, extend, parse_request
from .report import format_dh_table, format_limits, format_mapping
from .urdf import table_to_urdf_string


class UsageError(FictloadError):
    """Bad command-line usage that argparse cannot detect."""


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file, so nothing is left half-written."""
    path = Path(path)
    if not path.parent.exists():
        raise UsageError(f"{path}: folder {path.parent} does not exist")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
    text = table_to_urdf_string(table)
    # Parse once with Pinocchio before writing: a file that does not load is never left.
    from .model import model_from_table

    model_from_table(table)
    write_atomic(Path(args.output), text)
    print(f"wrote {args.output} ({table.dof} joints, {len(table.fictitious_joints)} fictitious)")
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

    return parser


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
