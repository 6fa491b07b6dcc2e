"""Shared pytest setup: the test helpers' import path, the repository's paths, fixtures.

``helpers``, ``oracles`` and ``strategies`` are plain modules beside the tests; they are put
on ``sys.path`` here, explicitly, rather than relying on pytest's rootdir insertion.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

from helpers import MODELS, ROOT, TASKS  # noqa: E402  (needs the path above)

SLOW_TIMEOUT = 1800
"""Per-test limit [s] of tests marked slow (the fast ones get pyproject's ``timeout``)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Give slow tests a longer per-test limit than the fast suite's, unless they set one."""
    for item in items:
        if item.get_closest_marker("slow") and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(SLOW_TIMEOUT))


@pytest.hookimpl(tryfirst=True)
def pytest_sessionfinish(session: pytest.Session) -> None:
    """Under coverage, in a pytest-xdist worker: save the worker's data before it reports
    that it has finished.

    The controller kills a worker that has not exited 10 s after that report, and on a
    loaded machine coverage's own save at exit took longer: that worker's data was lost
    (measured: ``view/browser.py`` at 29 % instead of 88 %)."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    try:
        import coverage
    except ImportError:
        return
    current = coverage.Coverage.current()
    if current is not None:
        current.save()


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
