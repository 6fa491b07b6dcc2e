"""Exceptions raised by fictload.

Every error the library raises on purpose derives from :class:`FictloadError`, so a
caller (and the CLI, which maps them to exit code 2) can catch them in one place.
Each subclass carries the context a user needs to fix the input: the file, the joint,
the field, and what was expected.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``options`` to ``word``, or ``""``."""
    close = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


class FictloadError(Exception):
    """Base class of all fictload errors."""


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
        self.source = source
        self.joint = joint
        self.field = field
        self.reason = reason
        where = source
        if joint is not None:
            where += f": joint {joint}"
        if field is not None:
            where += f": field '{field}'"
        super().__init__(f"{where}: {reason}")


class ExtensionError(FictloadError):
    """A fictitious-joint request cannot be realised (unknown joint, bad component, ...)."""


class ConversionError(FictloadError):
    """A model could not be converted to or loaded from URDF."""


class ModelError(FictloadError):
    """A model (URDF, frame, joint) lookup or construction failed."""


class TaskError(FictloadError):
    """A task file is invalid or inconsistent with its model."""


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
