"""Dask worker preload for the sweep tests: no access to the folder in
``FICTLOAD_TEST_FENCE``, as on a cluster without a shared file system.

An audit hook (PEP 578) refuses with ``PermissionError`` every open, listing, stat-free
creation, rename or removal of a path inside the folder, from any code in the worker.
"""

from __future__ import annotations

import os
import sys

FENCED = os.path.realpath(os.environ["FICTLOAD_TEST_FENCE"])
_EVENTS = {"open", "os.listdir", "os.scandir", "os.mkdir", "os.rename", "os.remove",
           "os.rmdir", "os.chmod", "os.symlink", "os.link", "os.truncate", "shutil.rmtree",
           "shutil.copyfile", "shutil.move", "os.utime", "os.chdir"}


def _inside(path: object) -> bool:
    if isinstance(path, int) or path is None:
        return False
    try:
        text = os.path.realpath(os.fsdecode(path))
    except (TypeError, ValueError):
        return False
    return text == FENCED or text.startswith(FENCED + os.sep)


def _hook(event: str, args: tuple) -> None:
    if event in _EVENTS and args and any(_inside(a) for a in args[:2]
                                         if isinstance(a, str | bytes | os.PathLike)):
        raise PermissionError(f"fenced off (another machine's disk): {args[0]}")


sys.addaudithook(_hook)


def dask_setup(worker) -> None:  # the preload entry point; the hook is already on
    worker.fenced = FENCED
