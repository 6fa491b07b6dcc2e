"""Shared pytest setup: the test helpers' import path, the repository's paths, fixtures.

``helpers``, ``oracles`` and ``strategies`` are plain modules beside the tests; they are put
on ``sys.path`` here, explicitly, rather than relying on pytest's rootdir insertion.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

from helpers import MODELS, ROOT, TASKS  # noqa: E402  (needs the path above)


@pytest.fixture
def root() -> Path:
    """The repository's top folder."""
    return ROOT


@pytest.fixture
def tasks_dir() -> Path:
    """The bundled task files (``fictload/tasks``)."""
    return TASKS


@pytest.fixture
def models_dir() -> Path:
    """The bundled DH tables (``fictload/models``)."""
    return MODELS
