"""Exceptions raised by fictload.

Every error the library raises on purpose derives from :class:`FictloadError`, so a
caller (and the CLI, which maps them to exit code 2) can catch them in one place.
Each subclass carries the context a user needs to fix the input: the file, the joint,
the field, and what was expected.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def closest(word: str, options: Iterable[str]) -> str | None:
    """The option closest to ``word`` (a typo or an abbreviation of it), or ``None``."""
    word, options = str(word), [str(o) for o in options]
    close = difflib.get_close_matches(word, options, n=1)
    if not close and len(word) >= 3:  # abbreviations difflib misses: tol -> tolerance
        close = [o for o in options if o.startswith(word)][:1]
    return close[0] if close else None


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``options`` to ``word``, or ``""``."""
    close = closest(word, options)
    return f" (did you mean '{close}'?)" if close else ""


class FictloadError(Exception):
    """Base class of all fictload errors.

    Attributes:
        source: The file (or other input) the error is about, if known.
        field: The offending field of that input, if known.
    """

    source: str | None = None
    field: str | None = None

    def __init__(self, message: str = "", *, source: str | None = None,
                 field: str | None = None) -> None:
        super().__init__(message)
        if source is not None:
            self.source = source
        if field is not None:
            self.field = field


class FileError(FictloadError):
    """A file cannot be read (missing, not text, not UTF-8, bad syntax) or written.

    Attributes:
        source: The file.
        reason: What is wrong.
    """

    def __init__(self, source: str, reason: str) -> None:
        super().__init__(f"{source}: {reason}", source=source)
        self.reason = reason


class MissingFileError(FileError):
    """A model or task given by a name or path that is neither a file nor a bundled name.

    Attributes:
        source: What was given.
        reason: What is wrong, with the nearest existing name or file if any.
        bundled: The bundled name with the same file stem, when the path points at a
            bundled file that is not there (``../models/planar3r.yaml`` -> ``planar3r``).
    """

    def __init__(self, source: str, reason: str, bundled: str | None = None) -> None:
        super().__init__(source, reason)
        self.bundled = bundled


class MissingExtraError(FictloadError):
    """An optional part of fictload is used without its extra installed.

    Attributes:
        extra: The extra to install (``view``, ``sweep``, ``bench``, ``opensim``).
        module: The missing module.
    """

    def __init__(self, what: str, module: str, extra: str) -> None:
        super().__init__(f"{what} needs {module}, which is not installed: "
                         f"pip install 'fictload[{extra}]'")
        self.extra = extra
        self.module = module


class TableError(FictloadError):
    """A DH table file or mapping is invalid.

    Attributes:
        source: File the table came from (or ``"<dict>"``).
        joint: Name (or ``#index``) of the offending joint row, if any.
        field: Offending field, if any.
        reason: What is wrong and what was expected.
    """

    def __init__(
        self,
        source: str,
        reason: str,
        joint: str | None = None,
        field: str | None = None,
    ) -> None:
        where = source
        if joint is not None:
            where += f": joint {joint}"
        if field is not None:
            where += f": field '{field}'"
        super().__init__(f"{where}: {reason}", source=source, field=field)
        self.joint = joint
        self.reason = reason


class ExtensionError(FictloadError):
    """A fictitious-joint request cannot be realised (unknown joint, bad component, ...)."""


class ConversionError(FictloadError):
    """A model could not be converted to or loaded from URDF."""


class ModelError(FictloadError):
    """A model (URDF, frame, joint) lookup or construction failed."""


class TaskError(FictloadError):
    """A task file is invalid or inconsistent with its model.

    The message leads with ``<task file>: field '<field>':`` when both are known; the
    same are in ``source`` and ``field``.
    """


class SolverError(FictloadError):
    """A numerical solver failed in a way that is not a property of the problem.

    Raised when a solver cannot run (solver ``ipopt`` without CasADi installed) or breaks
    down (ProxSuite reporting success with a non-finite solution). A problem the solver
    could not solve (infeasible, iteration cap, line-search failure) is no exception but
    the result's ``status``.
    """


class UsageError(FictloadError):
    """Bad command-line usage that argparse cannot detect."""


class SweepError(FictloadError):
    """A sweep cannot run: bad output folder, unreachable scheduler, bad options."""


class SweepStopped(SweepError):
    """A sweep that had started stopped part way: every worker lost, or the scheduler.

    The finished cases are kept in OUTDIR with a partial ``summary.csv`` (the others
    ``not run``); rerunning the same command resumes. ``fictload sweep`` exits 3.

    Attributes:
        finished: Cases finished (this run and earlier ones).
        total: Cases of the sweep.
    """

    def __init__(self, message: str, *, finished: int = 0, total: int = 0) -> None:
        super().__init__(message)
        self.finished = finished
        self.total = total
