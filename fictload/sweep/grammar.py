"""The ``--set PATH=VALUES`` grammar of sweeps and the expansion into cases.

See :mod:`fictload.sweep` for the grammar in words.
"""

from __future__ import annotations

import copy
import itertools
import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..exceptions import TaskError

COMBINE = ("product", "zip")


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


def parse_sets(sets: Iterable[str | SweepParameter]) -> list[SweepParameter]:
    """Parse every ``--set`` (strings or parsed); at least one, each path once."""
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
    params = parse_sets(sets)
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
    return ", ".join(f"{k}={value_text(v)}" for k, v in values.items())


def value_text(value: Any) -> str:
    """A swept value as written in messages and summary.csv."""
    if isinstance(value, str):
        return value
    if isinstance(value, float):
        return f"{value:.10g}"
    return json.dumps(value)
