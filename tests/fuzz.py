"""Mutations of valid inputs for the fuzz tests: drop, rename and retype keys, bad
numbers (NaN, inf, huge), wrong encodings and truncation; for mappings and URDF text."""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import yaml
from hypothesis import strategies as st
from lxml import etree

BAD_VALUES = (None, True, False, "x", "", -1, 0, 1, 10**30, -1e308, 1e308, math.nan,
              math.inf, -math.inf, [], {}, [1, 2], [[1]], {"a": 1}, "1.5", 1e-320)
"""Values that have broken naive readers: wrong types, non-finite and extreme numbers."""

BAD_TEXT = ("nan", "inf", "-inf", "1e400", "x", "", "1 2", "0 0", "1e-400", "-0")
"""Attribute values for URDF mutations."""


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key / index path into a nested mapping-and-list structure."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*prefix, i))
    return out


def _parent(data: Any, path: tuple) -> Any:
    node = data
    for key in path[:-1]:
        node = node[key]
    return node


@st.composite
def mutated_mapping(draw, valid: dict[str, Any], max_edits: int = 3) -> dict[str, Any]:
    """``valid`` with 1..max_edits edits: a key dropped, renamed, or its value retyped."""
    data = copy.deepcopy(valid)
    for _ in range(draw(st.integers(1, max_edits))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(data, path), path[-1]
        action = draw(st.sampled_from(("drop", "rename", "retype", "retype")))
        if action == "drop":
            del parent[key]
        elif action == "rename" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = parent.pop(key)
        else:
            parent[key] = draw(st.one_of(st.sampled_from(BAD_VALUES),
                                         st.floats(allow_nan=True, allow_infinity=True),
                                         st.integers(-10**12, 10**12)))
    return data


def dump(data: Any, fmt: str) -> str:
    """YAML or JSON text (JSON with NaN/Infinity literals, as Python writes them)."""
    if fmt == "json":
        return json.dumps(data)
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


@st.composite
def damaged_bytes(draw, text: str) -> bytes:
    """The UTF-8 ``text`` truncated, with bytes flipped, or re-encoded as Latin-1/UTF-16."""
    data = text.encode("utf-8")
    action = draw(st.sampled_from(("truncate", "flip", "latin-1", "utf-16", "nul")))
    if action == "truncate":
        return data[:draw(st.integers(0, len(data)))]
    if action == "flip":
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        return data[:at] + bytes([draw(st.integers(0, 255))]) + data[at + 1:]
    if action == "latin-1":
        return (text + "  # Gelenkwinkel für die Hand: ±π\n").encode("latin-1", "replace")
    if action == "utf-16":
        return text.encode("utf-16")
    at = draw(st.integers(0, len(data)))
    return data[:at] + b"\x00" + data[at:]


@st.composite
def mutated_urdf(draw, text: str, max_edits: int = 3) -> str:
    """URDF text with elements dropped or renamed, or attributes dropped or set to bad
    values (NaN, inf, 1e400, words, wrong counts)."""
    root = etree.fromstring(text.encode())
    for _ in range(draw(st.integers(1, max_edits))):
        elements = [e for e in root.iter() if isinstance(e.tag, str)]
        element = draw(st.sampled_from(elements))
        action = draw(st.sampled_from(("drop", "rename", "attr", "attr", "unset")))
        if action == "drop" and element is not root:
            element.getparent().remove(element)
        elif action == "rename":
            element.tag = draw(st.sampled_from(("joint", "link", "limit", "origin", "foo")))
        elif element.attrib:
            name = draw(st.sampled_from(sorted(element.attrib)))
            if action == "unset":
                del element.attrib[name]
            else:
                element.set(name, draw(st.one_of(st.sampled_from(BAD_TEXT),
                                                 st.text(max_size=6).filter(
                                                     lambda s: "\x00" not in s and all(
                                                         c.isprintable() for c in s)))))
    return etree.tostring(root, encoding="unicode")
