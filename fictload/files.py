"""Reading and writing files: UTF-8 text, YAML/JSON without surprises, nothing half-written.

Every failure is a :class:`~fictload.exceptions.FileError` naming the file: a missing or
unreadable file, bytes that are not UTF-8, a syntax error or a duplicate key (with its
line), an output path that is a folder or under a file. Written files get the mode any
other program would give them (``0o666`` minus the umask, or the mode of the file they
replace), not ``mkstemp``'s private ``0o600``.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import yaml

from .exceptions import FileError


def read_text(path: str | os.PathLike) -> str:
    """The text of a UTF-8 file.

    Raises:
        FileError: Missing, a folder, unreadable, or not UTF-8 (with the line of the
            first bad byte).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise FileError(str(path), "is a folder, not a file") from None
    except OSError as exc:
        raise FileError(str(path), f"cannot read file ({exc.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise FileError(str(path), f"not UTF-8 text (byte 0x{data[exc.start]:02x} on line "
                                   f"{line}); save it as UTF-8") from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, but a key given twice in one mapping is an error.

    Plain PyYAML keeps the last value silently, so a repeated ``duration:`` would make the
    first one dead text nobody notices.
    """


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode,
                    deep: bool = False) -> dict[Any, Any]:
    first: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            seen = key in first
        except TypeError:  # unhashable key: construct_mapping reports it
            continue
        if seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first given on line {first[key]})",
                key_node.start_mark)
        first[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _unique_mapping)


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _yaml_reason(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    text = f"{context}, {problem}" if context and "duplicate key" not in problem else problem
    where = f" on line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return f"not valid YAML: {' '.join(text.split())}{where}"


def parse_structured(text: str, source: str, json_format: bool = False) -> Any:
    """Parse YAML (or JSON) text, rejecting duplicate keys.

    Raises:
        FileError: Syntax error or duplicate key, with the line where known.
    """
    try:
        if json_format:
            return json.loads(text, object_pairs_hook=_unique_pairs)
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass: safe
    except json.JSONDecodeError as exc:
        raise FileError(source, f"not valid JSON: {exc.msg} on line {exc.lineno}, "
                                f"column {exc.colno}") from None
    except ValueError as exc:  # _unique_pairs
        raise FileError(source, f"not valid JSON: {exc}") from None
    except yaml.YAMLError as exc:
        raise FileError(source, _yaml_reason(exc)) from None
    except RecursionError:
        raise FileError(source, "nested too deeply to parse") from None


def read_structured_file(path: str | os.PathLike) -> Any:
    """Parse a YAML or JSON file (JSON by the ``.json`` suffix).

    Raises:
        FileError: See :func:`read_text` and :func:`parse_structured`.
    """
    path = Path(path)
    return parse_structured(read_text(path), str(path), path.suffix.lower() == ".json")


def check_writable(path: str | os.PathLike, folder: bool = False) -> Path:
    """Check, without writing anything, that ``path`` can be written (created if needed).

    Args:
        path: An output file, or with ``folder`` an output folder.
        folder: ``path`` is a folder that will be created (with its parents) if missing.

    Raises:
        FileError: The path (or a parent) is a file where a folder is needed, a file
            path is an existing folder, or the nearest existing folder is not writable.
    """
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise FileError(str(path), "exists and is not a folder")
    if not folder and path.is_dir():
        raise FileError(str(path), "is a folder; give a file name")
    existing = path if folder else path.parent
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    existing = existing if str(existing) else Path(".")
    if existing.exists() and not existing.is_dir():
        raise FileError(str(path), f"cannot write there: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise FileError(str(path), f"cannot write there: folder {existing} is not writable")
    return path


def _new_file_mode(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder.

    The file appears complete or not at all (``os.replace`` is atomic on POSIX), with the
    mode of the file it replaces or, for a new file, ``0o666`` minus the umask.

    Raises:
        FileError: The path cannot be written (a folder, a missing or read-only folder,
            a parent that is a file, a full disk).
    """
    path = Path(path)
    check_writable(path)
    if not path.parent.is_dir():
        raise FileError(str(path), f"cannot write there: folder {path.parent} does not exist")
    mode = _new_file_mode(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise FileError(str(path), f"cannot write ({exc.strerror})") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise FileError(str(path), f"cannot write ({exc.strerror})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
