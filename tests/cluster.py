"""The sweep tests' real Dask cluster (:class:`fictload.benchmarks.loopback.LoopbackCluster`:
``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 only), plus a worker *fenced*
off a folder, as on a cluster without a shared file system: the preload
``worker_fence.py`` installs an audit hook that refuses every open, listing, creation,
rename or removal of a path inside the folder.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from fictload.benchmarks.loopback import LoopbackCluster, wait_until

__all__ = ["Cluster", "group_alive", "listing", "wait_until"]

FENCE = Path(__file__).with_name("worker_fence.py")


class Cluster(LoopbackCluster):
    """:class:`LoopbackCluster` whose workers can be fenced off a folder."""

    def start_worker(self, name: str, fence: Path | None = None,
                     preload: Path | None = None) -> subprocess.Popen:
        if fence is None:
            return super().start_worker(name, preload=preload)
        return super().start_worker(name, preload=FENCE,
                                    env={"FICTLOAD_TEST_FENCE": str(fence)})


def group_alive(pgid: int) -> bool:
    """Whether any process of process group ``pgid`` is still running (zombies aside)."""
    import psutil

    for proc in psutil.process_iter(["pid", "status"]):
        try:
            if os.getpgid(proc.pid) == pgid and proc.status() != psutil.STATUS_ZOMBIE:
                return True
        except (ProcessLookupError, psutil.Error):
            continue
    return False


def listing(folder: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``folder`` with its size and modification time [ns]."""
    return {p.relative_to(folder).as_posix(): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*"))}
