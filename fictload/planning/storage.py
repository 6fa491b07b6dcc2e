"""OpenSim Storage files (``.sto``, ``.mot``): joint motions in, motions and loads out.

The format (OpenSim's ``Storage`` / ``STOFileAdapter``): header lines, the last one
``endheader``; then a tab-separated table whose first column is ``time`` [s]. Header lines
``key=value`` carry metadata; ``inDegrees=yes`` says that rotational coordinates are in
degrees (OpenSim's inverse kinematics writes them so), ``no`` (or absent) radians.

Reading a motion (``fictload loads --motion FILE.mot``): a column is a *coordinate* when
its label is a bare name (``elbow_flex``, as inverse kinematics writes it) or a state path
``/jointset/<joint>/<coordinate>/value`` (as OpenSim 4 writes states). Every coordinate
must be one of the model's real joints (fictload's joint names are the exported model's
coordinate names, :mod:`fictload.osim`), and every real joint must be there; speeds
(``.../speed``) and the states of other components (``/forceset/...``) are not
coordinates and are skipped: the velocities and accelerations come from the smoothing
spline of :mod:`fictload.planning.recorded`.

Writing: :func:`write_storage` writes any columns with every digit (``repr`` of the
floats), version 1 header, so that OpenSim's GUI and ``opensim.TimeSeriesTable`` read
them back bit for bit.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..exceptions import UsageError
from ..files import write_text_atomic

STORAGE_SUFFIXES = (".sto", ".mot")
"""File name suffixes read as OpenSim Storage files."""


def is_storage(path: str | Path) -> bool:
    """Whether ``path`` names an OpenSim Storage file (by its suffix)."""
    return Path(path).suffix.lower() in STORAGE_SUFFIXES


def read_storage(path: str | Path) -> tuple[dict[str, str], list[str], np.ndarray]:
    """The header, the column labels and the data of a Storage file.

    Returns:
        ``(header, labels, data)``: ``key=value`` header lines (keys lower-cased, the
        first line without ``=`` under ``name``), the labels (``time`` first) and the
        table, shape (N, len(labels)).

    Raises:
        UsageError: Unreadable file, no ``endheader``, no ``time`` column, ragged or
            non-numeric rows.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise UsageError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise UsageError(f"{path}: not an OpenSim Storage file (no 'endheader' line)") from None
    header: dict[str, str] = {}
    for k, line in enumerate(lines[:end]):
        if "=" in line:
            key, value = line.split("=", 1)
            header[key.strip().lower()] = value.strip()
        elif k == 0 and line.strip():
            header["name"] = line.strip()
    # (line number, text) of the non-blank lines: an error names the line in the file.
    body = [(number, line) for number, line in enumerate(lines[end + 1:], start=end + 2)
            if line.strip()]
    if len(body) < 3:
        raise UsageError(f"{path}: needs a column header and at least two rows after "
                         "'endheader'")
    labels = [label.strip() for label in body[0][1].split("\t")]
    if len(labels) == 1:  # some writers separate by spaces
        labels = body[0][1].split()
    if labels[0].lower() != "time":
        raise UsageError(f"{path}: the first column is '{labels[0]}', expected 'time'")
    rows = []
    for number, line in body[1:]:
        values = line.split()
        if len(values) != len(labels):
            raise UsageError(f"{path}: line {number} has {len(values)} values, the header "
                             f"{len(labels)} columns")
        try:
            rows.append([float(v) for v in values])
        except ValueError as exc:
            raise UsageError(f"{path}: line {number}: not a number ({exc})") from None
    return header, labels, np.array(rows, dtype=float)


def coordinate_name(label: str) -> str | None:
    """The coordinate a column holds: a bare label, or ``/jointset/J/C/value``; ``None``
    for time, speeds and other components' states."""
    if not label.startswith("/"):
        return None if label.lower() == "time" else label
    parts = label.strip("/").split("/")
    if len(parts) == 4 and parts[0] == "jointset" and parts[3] == "value":
        return parts[2]
    return None


def read_storage_motion(path: str | Path, joints: Sequence[str],
                        rotational: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    """Times and joint values of a Storage motion, in the order of ``joints``.

    Args:
        path: A ``.mot`` or ``.sto`` file.
        joints: Real joint names of the model, length n.
        rotational: For each joint, whether it is revolute (converted from degrees when
            the file says ``inDegrees=yes``), length n.

    Returns:
        ``(times, q)``: shapes (N,) [s] and (N, n) [rad or m].

    Raises:
        UsageError: A coordinate that is no joint of the model (the message names it and
            the nearest joint), a joint without a column, or a malformed file.
    """
    header, labels, data = read_storage(path)
    columns: dict[str, int] = {}
    for index, label in enumerate(labels):
        name = coordinate_name(label)
        if name is None:
            continue
        if name not in joints:
            close = difflib.get_close_matches(name, list(joints), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise UsageError(f"{path}: coordinate '{name}' (column {index + 1}) is no joint "
                             f"of the model{hint}; its joints: {', '.join(joints)}")
        if name in columns:
            raise UsageError(f"{path}: coordinate '{name}' appears twice (columns "
                             f"{columns[name] + 1} and {index + 1})")
        columns[name] = index
    missing = [j for j in joints if j not in columns]
    if missing:
        raise UsageError(f"{path}: no column for joint{'s' if len(missing) > 1 else ''} "
                         f"{', '.join(missing)} (the file's coordinates: "
                         f"{', '.join(columns) or 'none'})")
    degrees = header.get("indegrees", "no").lower()
    if degrees not in ("yes", "no"):
        raise UsageError(f"{path}: inDegrees={header['indegrees']}, expected yes or no")
    q = data[:, [columns[j] for j in joints]]
    if degrees == "yes":
        q[:, np.asarray(rotational, dtype=bool)] *= np.pi / 180.0
    return data[:, 0], q


def storage_text(columns: Mapping[str, np.ndarray], name: str,
                 in_degrees: bool = False) -> str:
    """Text of a Storage file: ``time`` then the other columns, every digit kept.

    Args:
        columns: ``"time"`` first, then label -> values, each shape (N,) or (N, 1).
        name: The first header line (OpenSim shows it as the table's name).
        in_degrees: Value of the ``inDegrees`` header line.
    """
    labels = list(columns)
    if not labels or labels[0] != "time":
        raise ValueError("the first column of a Storage file must be 'time'")
    data = np.column_stack([np.asarray(v, dtype=float).reshape(-1) for v in columns.values()])
    lines = [name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}",
             f"inDegrees={'yes' if in_degrees else 'no'}", "endheader", "\t".join(labels)]
    lines += ["\t".join(repr(float(v)) for v in row) for row in data]
    return "\n".join(lines) + "\n"


def write_storage(path: str | Path, columns: Mapping[str, np.ndarray], name: str,
                  in_degrees: bool = False) -> Path:
    """Write :func:`storage_text` to ``path`` atomically; returns the path."""
    return write_text_atomic(Path(path), storage_text(columns, name, in_degrees))
