"""Pinocchio's URDF parser (urdfdom) with its console messages turned into our errors.

urdfdom reports what is wrong (``Joint [j] is of type REVOLUTE but it does not specify
limits``) on the process's stderr, in two C++ lines per problem, and Pinocchio then raises
only "does not contain a valid URDF model". :func:`build_model` captures file descriptor 2
during the parse and leads the :class:`~fictload.exceptions.ConversionError` with urdfdom's
first message, in one line.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import threading

import pinocchio as pin

from ..exceptions import ConversionError, FileError
from ..files import read_text

_LOCK = threading.Lock()  # fd 2 is process-wide
_MESSAGE = re.compile(r"^Error:\s*(.*?)\s*$")


def _capture_stderr(call):
    """Run ``call()`` with fd 2 redirected; returns (result or exception, captured text)."""
    with _LOCK, tempfile.TemporaryFile(mode="w+b") as sink:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            try:
                outcome = call()
            except (RuntimeError, ValueError) as exc:
                outcome = exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        sink.seek(0)
        return outcome, sink.read().decode("utf-8", "replace")


def urdfdom_messages(text: str) -> list[str]:
    """urdfdom's ``Error:`` messages in captured console text, without the C++ locations."""
    return [m.group(1) for line in text.splitlines() if (m := _MESSAGE.match(line))]


def build_model(urdf_text: str, source: str) -> pin.Model:
    """``pinocchio.buildModelFromXML`` with urdfdom's messages in the error.

    Raises:
        ConversionError: ``<source>: not a valid URDF: <urdfdom's first message>``.
    """
    outcome, console = _capture_stderr(lambda: pin.buildModelFromXML(urdf_text))
    if not isinstance(outcome, Exception):
        if console.strip():  # warnings on an accepted model: pass them on
            sys.stderr.write(console)
        return outcome
    messages = urdfdom_messages(console) or urdfdom_messages(str(outcome))
    detail = messages[0] if messages else " ".join(str(outcome).split())
    raise ConversionError(f"{source}: not a valid URDF: {detail}", source=source)


def read_urdf_text(path: str | os.PathLike) -> str:
    """The text of a URDF file.

    Raises:
        ConversionError: Missing, unreadable or not UTF-8 (the message names the file).
    """
    try:
        return read_text(path)
    except FileError as exc:
        raise ConversionError(str(exc), source=exc.source) from None
