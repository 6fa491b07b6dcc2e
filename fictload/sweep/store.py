"""A sweep's OUTDIR, written by the client alone: cases.json, per-case completion markers,
atomic case folders, stale folders, resumption.

A case folder appears complete or not at all: its files are written into a hidden
temporary folder ``OUTDIR/.case_NNN.XXXX.tmp`` and renamed into place, the completion
marker :data:`MARKER` (the case's summary row and the sweep's key) written last. A case
folder without a marker, or with another sweep's key, is not finished.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from ..exceptions import FileError, SweepError
from ..files import write_text_atomic

MARKER = "sweep_case.json"  # written last into a case folder: the case is finished
CASES_JSON = "cases.json"
SWEEP_FILES = (CASES_JSON, "summary.csv", "sweep.png")
_CASE = re.compile(r"case_\d{3,}")
_TEMPORARY = re.compile(r"\.case_\d{3,}\..*\.tmp")


def case_folder(index: int, count: int) -> str:
    """Folder name of case ``index`` of ``count``: ``case_007`` (wider for > 1000)."""
    return f"case_{index:0{max(3, len(str(count - 1)))}d}"


def sweep_key(record: Mapping[str, Any]) -> str:
    """The sweep's identity: a SHA-256 of ``record`` (task mapping, swept values, combine,
    options, model contents) as canonical JSON. Two runs with the same key compute the
    same cases."""
    text = json.dumps(record, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class Resumption:
    """What :func:`prepare_outdir` found in OUTDIR.

    Attributes:
        finished: Rows (the markers' contents) of the cases already finished, by case.
        removed: Folders removed: stale case folders (unfinished, or not in this sweep)
            and temporary folders left by an interrupted write.
        replaced: OUTDIR held another sweep, replaced because of ``force``.
    """

    finished: Mapping[int, dict[str, Any]]
    removed: tuple[str, ...]
    replaced: bool = False


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def prepare_outdir(outdir: Path, key: str, folders: Sequence[str], force: bool,
                   apply: bool = True) -> Resumption:
    """Make OUTDIR ready for the sweep ``key`` and find the cases already finished.

    * A new or empty OUTDIR: nothing finished.
    * OUTDIR of the same sweep (``cases.json`` with the same key): the cases whose folder
      holds a marker with the key are finished; unfinished case folders, case folders
      not in the sweep and temporary folders are removed (and listed).
    * OUTDIR of another sweep (another key, or case folders without ``cases.json``):
      refused unless ``force``, which removes its case folders and sweep files. Other
      files are left alone.

    With ``apply`` false nothing is created or removed (``removed`` lists what would be).

    Raises:
        SweepError: OUTDIR holds another sweep and ``force`` is false; OUTDIR cannot be
            created or cleaned.
    """
    if not apply and not outdir.is_dir():
        return Resumption(finished={}, removed=())
    try:
        if apply:
            outdir.mkdir(parents=True, exist_ok=True)
        entries = sorted(p.name for p in outdir.iterdir())
    except OSError as exc:
        raise SweepError(f"{outdir}: cannot create or list the folder ({exc.strerror})",
                         source=str(outdir)) from None
    cases = [n for n in entries if _CASE.fullmatch(n)]
    temporary = [n for n in entries if _TEMPORARY.fullmatch(n)]
    previous = _read_json(outdir / CASES_JSON) if CASES_JSON in entries else None
    same = isinstance(previous, dict) and previous.get("key") == key
    removed: list[str] = []
    replaced = False
    try:
        if not same and (cases or CASES_JSON in entries):
            if not force:
                what = (f"a different sweep (its {CASES_JSON}: task "
                        f"{previous.get('task', '?')}, parameters "
                        f"{', '.join(map(str, previous.get('parameters', [])))})"
                        if isinstance(previous, dict) else
                        f"{len(cases)} case folders and no readable {CASES_JSON}")
                raise SweepError(f"{outdir}: holds {what}; give another -o folder, or "
                                 "--force to replace its case folders", source=str(outdir))
            for name in [*cases, *temporary, *(n for n in SWEEP_FILES if n in entries)]:
                if apply:
                    _remove(outdir / name)
            replaced = True
            return Resumption(finished={}, removed=(), replaced=replaced)
        wanted = {name: index for index, name in enumerate(folders)}
        finished: dict[int, dict[str, Any]] = {}
        for name in cases:
            marker = _read_json(outdir / name / MARKER) if name in wanted else None
            if (isinstance(marker, dict) and marker.get("key") == key
                    and marker.get("row", {}).get("case") == wanted[name]):
                finished[wanted[name]] = marker["row"]
            else:
                removed.append(name)
        removed += temporary
        for name in removed if apply else ():
            _remove(outdir / name)
    except OSError as exc:
        raise SweepError(f"{outdir}: cannot clean the folder ({exc.strerror}: "
                         f"{exc.filename})", source=str(outdir)) from None
    return Resumption(finished=finished, removed=tuple(removed), replaced=replaced)


def write_cases_json(outdir: Path, record: Mapping[str, Any]) -> Path:
    """Write ``OUTDIR/cases.json`` atomically; returns its path."""
    return write_text_atomic(outdir / CASES_JSON, json.dumps(record, indent=2) + "\n")


def _relative(name: str) -> PurePosixPath:
    rel = PurePosixPath(name)
    if rel.is_absolute() or not rel.parts or ".." in rel.parts or rel.name == MARKER:
        raise SweepError(f"a worker returned a file named {name!r}: expected a relative "
                         "path inside the case folder")
    return rel


def write_case(outdir: Path, folder: str, key: str, row: Mapping[str, Any],
               files: Mapping[str, bytes]) -> Path:
    """Write one finished case atomically: ``files`` (relative path -> bytes) and the
    marker into a temporary folder, renamed to ``OUTDIR/folder`` (replacing an
    unfinished one). Returns the case folder.

    Raises:
        SweepError: A file name outside the folder, or the folder cannot be written.
    """
    target = outdir / folder
    names = {name: _relative(name) for name in files}
    try:
        tmp = Path(tempfile.mkdtemp(dir=outdir, prefix=f".{folder}.", suffix=".tmp"))
    except OSError as exc:
        raise SweepError(f"{outdir}: cannot write case {folder} ({exc.strerror})") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        for name, rel in names.items():
            path = tmp.joinpath(*rel.parts)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(files[name])
        (tmp / MARKER).write_text(json.dumps({"key": key, "row": row}, indent=1) + "\n",
                                  encoding="utf-8")
        if target.exists():
            _remove(target)
        os.rename(tmp, target)
    except OSError as exc:
        raise SweepError(f"{target}: cannot write the case folder ({exc.strerror})") from None
    finally:
        with contextlib.suppress(OSError):
            if tmp.exists():
                shutil.rmtree(tmp)
    return target


def write_summary(path: Path, text: str) -> Path:
    """Write ``summary.csv`` atomically (see :func:`fictload.files.write_text_atomic`)."""
    try:
        return write_text_atomic(path, text)
    except FileError as exc:
        raise SweepError(str(exc), source=exc.source) from None
