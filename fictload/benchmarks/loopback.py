"""A real Dask cluster as processes on 127.0.0.1 only: ``dask scheduler`` and one-thread
``dask worker`` processes (no nanny), for the sweep benchmark and tests.

Every wait is bounded and every process runs in its own process group, stopped by
:meth:`LoopbackCluster.stop` (SIGTERM, then SIGKILL).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

LOOPBACK = "127.0.0.1"
START_DEADLINE = 60.0  # [s] for a scheduler or worker to come up on a busy machine


def free_port() -> int:
    """A TCP port free on 127.0.0.1 at the time of the call."""
    with socket.socket() as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def wait_until(condition: Callable[[], Any], deadline: float, what: str,
               poll: float = 0.05) -> Any:
    """Poll ``condition()`` until it returns a true value, at most ``deadline`` [s].

    Raises:
        TimeoutError: Naming ``what`` was awaited.
    """
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise TimeoutError(f"timed out after {deadline:g} s waiting for {what}")


class LoopbackCluster:
    """A scheduler and workers as child processes, logs in ``root``.

    Attributes:
        root: Folder of the logs, the scheduler file and the workers' working folders.
        address: The scheduler's address once started.
        workers: The worker processes started.
    """

    def __init__(self, root: Path, env: dict[str, str] | None = None) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1",
                    **(env or {})}
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        self.address = ""

    def _start(self, argv: list[str], cwd: Path, log: str,
               env: dict[str, str] | None = None) -> subprocess.Popen:
        cwd.mkdir(parents=True, exist_ok=True)
        with (self.root / f"{log}.log").open("wb") as out:
            proc = subprocess.Popen([sys.executable, "-m", *argv], cwd=cwd,
                                    env={**self.env, **(env or {})}, stdout=out,
                                    stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append(proc)
        return proc

    def start_scheduler(self) -> str:
        """Start ``dask scheduler`` on a free port; returns its address."""
        info = self.root / "scheduler.json"
        proc = self._start(["distributed.cli.dask_scheduler", "--host", LOOPBACK, "--port",
                            str(free_port()), "--dashboard-address", f"{LOOPBACK}:0",
                            "--scheduler-file", str(info)], self.root / "scheduler",
                           "scheduler")

        def ready() -> str | None:
            if proc.poll() is not None:
                raise RuntimeError(f"dask scheduler exited: {self.log('scheduler')}")
            if not info.exists():
                return None
            try:
                return json.loads(info.read_text()).get("address")
            except ValueError:  # being written
                return None

        self.address = wait_until(ready, START_DEADLINE, "the dask scheduler")
        return self.address

    def start_worker(self, name: str, preload: Path | None = None,
                     env: dict[str, str] | None = None) -> subprocess.Popen:
        """Start a one-thread worker without nanny in ``root/name`` (its working folder)."""
        cwd = self.root / name
        argv = ["distributed.cli.dask_worker", self.address, "--nthreads", "1",
                "--no-nanny", "--host", LOOPBACK, "--no-dashboard", "--name", name,
                "--local-directory", str(cwd / "dask")]
        if preload is not None:
            argv += ["--preload", str(preload)]
        proc = self._start(argv, cwd, name, env)
        self.workers.append(proc)
        return proc

    def client(self) -> Any:
        """A ``distributed.Client`` of the scheduler (close it)."""
        from distributed import Client

        return Client(self.address, timeout=START_DEADLINE, set_as_default=False)

    def wait_workers(self, count: int) -> None:
        """Wait until ``count`` workers are connected (bounded)."""
        with self.client() as client:
            client.wait_for_workers(count, timeout=START_DEADLINE)

    def log(self, name: str) -> str:
        """The end of process ``name``'s log."""
        path = self.root / f"{name}.log"
        return path.read_text(errors="replace")[-3000:] if path.exists() else ""

    @staticmethod
    def kill(proc: subprocess.Popen) -> None:
        """SIGKILL ``proc``'s process group and reap it."""
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)

    def stop(self) -> None:
        """Stop every process started (SIGTERM, then SIGKILL after 10 s)."""
        for proc in self.procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in self.procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill(proc)

    def __enter__(self) -> LoopbackCluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
