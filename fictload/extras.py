"""fictload's optional parts (the ``pip install 'fictload[...]'`` extras) and their check.

The core install computes models, loads and plans. Each extra brings the packages of one
optional part; using that part without them raises
:class:`~fictload.exceptions.MissingExtraError`, one line naming the command to run,
before any work is done (``fictload plan --view`` says so before it plans).
"""

from __future__ import annotations

import importlib.util

from .exceptions import MissingExtraError

__all__ = ["EXTRAS", "has_extra", "require_extra"]

EXTRAS: dict[str, tuple[str, ...]] = {
    "view": ("meshcat",),
    "sweep": ("dask", "distributed"),
    "bench": ("casadi",),
    "docs": ("mkdocs", "mkdocstrings"),
    "opensim": ("opensim",),
}
"""Extra -> the modules it must make importable (pyproject.toml's optional-dependencies)."""


def _missing(extra: str) -> str | None:
    for module in EXTRAS[extra]:
        if importlib.util.find_spec(module) is None:
            return module
    return None


def has_extra(extra: str) -> bool:
    """Whether every module of ``extra`` (a key of :data:`EXTRAS`) is installed."""
    return _missing(extra) is None


def require_extra(extra: str, what: str) -> None:
    """Check that ``extra`` is installed, without importing it.

    Args:
        extra: A key of :data:`EXTRAS`.
        what: The part that needs it, as the message's subject (``"fictload view"``).

    Raises:
        MissingExtraError: A module of the extra is missing.
    """
    module = _missing(extra)
    if module is not None:
        raise MissingExtraError(what, module, extra)
